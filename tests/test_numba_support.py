"""Where the compiled loops are cached (prtv_bench.numba_support)."""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

from prtv_bench import numba_support
from prtv_bench.numba_support import COMPILED_MODULES

numba = pytest.importorskip("numba")
pytestmark = pytest.mark.skipif(numba_support.numba_disabled(),
                                reason="PRTV_BENCH_NUMBA=0: nothing is compiled")


def _compiled_probe(folder, name, source, argument):
    """Write ``source`` (one function, ``probe_py``) as ``folder/name.py``, import it,
    compile it with numba_support.njit and call it once; the result."""
    path = folder / f"{name}.py"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(f"prtv_probe_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    try:
        spec.loader.exec_module(module)
        return numba_support.njit(module.probe_py)(argument)
    finally:
        sys.modules.pop(spec.name, None)


def test_the_cache_goes_to_the_user_folder_not_next_to_the_module(tmp_path, monkeypatch):
    """An installed package must hold only what pip installed: a cache written next to its
    modules outlived `pip uninstall` and hid a later editable install."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    twice = "def probe_py(x):\n    return 2.0 * x\n"
    assert _compiled_probe(tmp_path / "pkg", "fast", twice, 1.5) == 3.0
    written = list((tmp_path / "xdg" / "prtv-bench" / "numba").rglob("fast.probe_py-*.nbi"))
    assert len(written) == 1
    assert written[0].is_relative_to(numba_support.cache_dir())
    assert not list((tmp_path / "pkg").rglob("*.nb[ic]"))
    # the setting was for that decoration only
    assert numba.core.config.CACHE_DIR == ""


def test_a_user_numba_cache_dir_is_respected(tmp_path, monkeypatch):
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    thrice = "def probe_py(x):\n    return 3.0 * x\n"
    assert _compiled_probe(tmp_path / "pkg", "fast2", thrice, 2.0) == 6.0
    assert list((tmp_path / "mine").rglob("fast2.probe_py-*.nbi"))
    assert not (tmp_path / "xdg").exists()


def test_editing_any_compiled_module_starts_a_fresh_cache(tmp_path, monkeypatch):
    """numba keys a cache to the caller's file alone; a changed callee (spectrum.py,
    move_kernels.py) must not load the old machine code."""
    copy = tmp_path / "prtv_bench"
    for name in COMPILED_MODULES:
        (copy / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(numba_support._PACKAGE / name, copy / name)
    monkeypatch.setattr(numba_support, "_PACKAGE", copy)
    numba_support._digest.cache_clear()
    try:
        before = numba_support._digest("0.0")
        assert numba_support._digest("0.1") != before          # another numba
        for name in COMPILED_MODULES:
            text = (copy / name).read_text()
            (copy / name).write_text(text + "\n# edited\n")
            numba_support._digest.cache_clear()
            assert numba_support._digest("0.0") != before, name
            (copy / name).write_text(text)
        numba_support._digest.cache_clear()
        assert numba_support._digest("0.0") == before
    finally:
        numba_support._digest.cache_clear()


def test_compiled_modules_lists_every_module_whose_code_is_compiled(monkeypatch):
    """Every function the package compiles (callees included) lives in a module of
    COMPILED_MODULES, else editing it would not refresh the cache."""
    from prtv_bench.locomotion import kernels
    from prtv_bench.search import grid_index

    compiled_from = set()

    def recording(fn):
        compiled_from.add(str(Path(sys.modules[fn.__module__].__file__).resolve()))
        return numba_support.njit(fn)

    for name in ("_seg_jit", "_metrics", "_manip_jit", "_extremes_jit", "_samples",
                 "_sample_count", "_union", "_lift_chains", "_halfplanes"):
        monkeypatch.setattr(kernels, name, getattr(kernels, name))   # restored after
    import prtv_bench.locomotion.move_kernels as moves
    import prtv_bench.locomotion.spectrum as spectrum
    for module in (moves, spectrum):
        for name, value in vars(module).copy().items():
            if callable(value) and not isinstance(value, type):
                monkeypatch.setattr(module, name, value)
    monkeypatch.setattr(kernels, "njit", recording)
    kernels._build()
    import prtv_bench.locomotion.sqp as sqp
    for name in ("_values_jit", "_qp_jit", "_relaxed_jit", "_objective_jit", "_batch_jit",
                 "_linearise_jit", "_sqp", "_project", "_state"):
        monkeypatch.setattr(sqp, name, getattr(sqp, name))   # restored after
    import prtv_bench.locomotion.dual_qp as dual_qp
    monkeypatch.setattr(dual_qp, "_qp_jit", dual_qp._qp_jit)            # restored after
    monkeypatch.setattr(sqp, "njit", recording)
    sqp._build()
    assert sqp._sqp is not None
    import prtv_bench.locomotion.check_kernels as check_kernels
    for name in ("_ground_margin", "_circles", "_polygons", "_roll_clearance", "_state",
                 "_margin_of_jit", "_point_segment_jit", "_segment_segment_jit",
                 "_ring_covers_jit", "_circle_segment_jit", "_polygon_segment_jit",
                 "_ring_boxes_jit"):
        monkeypatch.setattr(check_kernels, name, getattr(check_kernels, name))  # restored
    monkeypatch.setattr(check_kernels, "njit", recording)
    check_kernels._build()
    assert check_kernels._state == "numba"
    monkeypatch.setattr(grid_index, "njit", recording)
    monkeypatch.setattr(grid_index, "_state", "unset")
    monkeypatch.setattr(grid_index, "_compiled", None)
    monkeypatch.setattr(grid_index, "_axis_cell", grid_index._axis_cell)
    assert grid_index._functions() is not None
    package = numba_support._PACKAGE
    listed = {str(package / name) for name in COMPILED_MODULES}
    assert compiled_from, "nothing was compiled"
    assert compiled_from <= listed, sorted(compiled_from - listed)
    assert len(compiled_from) == len(listed)         # no stale entry either


def test_no_home_folder_leaves_numba_its_own_choice(tmp_path, monkeypatch):
    """Path.home() raises where HOME is unset and the UID has no passwd entry: compiling
    must still work (before, njit raised and the kernels fell back to numpy)."""
    monkeypatch.setattr(numba.core.config, "CACHE_DIR", "")
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)

    def no_home():
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.setattr(numba_support.Path, "home", staticmethod(no_home))
    half = "def probe_py(x):\n    return 0.5 * x\n"
    assert _compiled_probe(tmp_path / "pkg", "fast3", half, 4.0) == 2.0
    assert numba.core.config.CACHE_DIR == ""
