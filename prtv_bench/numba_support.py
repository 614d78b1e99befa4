"""Whether and how the package compiles its inner loops with numba.

numba is an ordinary dependency, but every compiled loop has a plain-Python or numpy twin
that gives the same answers, so the package also runs without it:
``PRTV_BENCH_NUMBA=0`` (or ``false``, ``no``, ``off``) in the environment selects the twins,
as does a numba that fails to import or to compile. numba itself is imported on first use
only (about 0.4 s of start-up), so commands that never need a compiled loop do not pay for
it.

**Where the compiled code is cached.** numba's ``cache=True`` writes next to the module
(``__pycache__/*.nbi``, ``*.nbc``) by default. prtv-bench sends it to a per-user folder
instead, ``<user cache>/prtv-bench/numba/<digest>`` (``$XDG_CACHE_HOME`` or ``~/.cache`` on
Linux; :func:`cache_dir`), for two reasons:

- files written into an installed package are not in pip's record of it: after
  ``pip install .`` and a run, ``pip install -e .`` left ``site-packages/prtv_bench/`` holding
  only those caches, an implicit namespace package that hid the editable install (every
  test failed to import ``prtv_bench``);
- numba keys a cache to the file of the compiled function alone, while the kernels call
  compiled functions of other modules (:mod:`.locomotion.spectrum`,
  :mod:`.locomotion.move_kernels`): after an edit of a callee only, numba loaded the stale
  machine code. The folder's ``<digest>`` is a hash of every module in
  :data:`COMPILED_MODULES` and of numba's version, so any edit of them starts a fresh cache.

``NUMBA_CACHE_DIR`` set by the user is respected as it is. Where the folder cannot be
created, numba's own choice applies (next to the module, or compiled anew in each process
where that is read-only). Old digests stay until removed (a few MiB each); deleting the
folder is always safe.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import threading
from pathlib import Path

#: the modules (relative to the package) whose functions are compiled, callees included:
#: the cache folder's digest covers exactly these (a test checks the list is complete)
COMPILED_MODULES = ("locomotion/kernels.py", "locomotion/move_kernels.py", "locomotion/sqp.py",
                    "locomotion/dual_qp.py", "locomotion/check_kernels.py",
                    "locomotion/spectrum.py", "search/grid_index.py")

_PACKAGE = Path(__file__).resolve().parent
_DECORATING = threading.Lock()


def numba_disabled() -> bool:
    """True when ``PRTV_BENCH_NUMBA`` asks for the uncompiled code."""
    value = os.environ.get("PRTV_BENCH_NUMBA", "1").strip().lower()
    return value in ("0", "false", "no", "off")


def numba_loaded() -> bool:
    """Whether numba is already imported in this process (compiling more costs little)."""
    return "numba" in sys.modules


def user_cache_root() -> Path:
    """The per-user cache folder of the platform: ``%LOCALAPPDATA%`` on Windows,
    ``~/Library/Caches`` on macOS, else ``$XDG_CACHE_HOME`` or ``~/.cache``."""
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        return Path(os.environ["LOCALAPPDATA"])
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"


@functools.cache
def _digest(numba_version: str) -> str:
    sha = hashlib.sha256(numba_version.encode())
    for name in COMPILED_MODULES:
        sha.update(name.encode() + b"\0")
        try:
            sha.update((_PACKAGE / name).read_bytes())
        except OSError:
            sha.update(b"<missing>")
    return sha.hexdigest()[:16]


def cache_dir() -> Path:
    """``<user cache>/prtv-bench/numba/<digest of COMPILED_MODULES and numba's version>``."""
    import numba

    return user_cache_root() / "prtv-bench" / "numba" / _digest(numba.__version__)


def njit(fn):
    """``numba.njit(cache=True, nogil=True)(fn)``, cached in :func:`cache_dir` (unless
    ``NUMBA_CACHE_DIR`` is set); without the on-disk cache where no cache folder can be
    written (numba then compiles anew in each process)."""
    import numba
    from numba.core import config

    with _DECORATING:       # config is process-wide: one decoration at a time (dask threads)
        saved = config.CACHE_DIR
        try:
            if not saved:
                # numba reads the folder once, when the cached function is created: set
                # for this decoration only, so numba code elsewhere is not affected
                try:
                    config.CACHE_DIR = str(cache_dir())
                except Exception:  # noqa: BLE001 - no home folder: numba's own choice
                    pass
            try:
                return numba.njit(cache=True, nogil=True)(fn)
            except RuntimeError:        # no cache locator (no writable folder)
                return numba.njit(cache=False, nogil=True)(fn)
        finally:
            config.CACHE_DIR = saved
