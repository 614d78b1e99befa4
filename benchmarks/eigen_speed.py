"""The manipulability's eigenvalues: LAPACK's ``eigvalsh`` against the compiled extreme
eigenvalues of ``prtv_bench/locomotion/spectrum.py``, per 12×12 Gram matrix RRᵀ.

    python benchmarks/eigen_speed.py [--poses 20000] [--repeats 5] [--baseline REF]
                                     [--plan PLAN.json]

The matrices are those of random poses about the regular octahedron (node spreads of 0.01,
0.1 and 0.3·L̂, a third each), built once, or with ``--plan`` those of every instant of
rolling that plan (what the gait's checks meet); both are timed as compiled loops over all of
them (numba: ``np.linalg.eigvalsh`` calls LAPACK's ``dsyevd``), alternating, ``--repeats``
times. Printed: the median time per matrix of each, their ratio, the largest difference
of the extremes relative to the largest eigenvalue, and how many matrices the compiled
routine handed to LAPACK (it does when it does not settle). ``--baseline REF`` also times
``spectrum.py`` as it is at git revision REF (``git show``, compiled the same way) in the
same alternation, prints its median and the ratio, and whether both give the same extremes
to the bit. Also printed: the mean number of pivot passes (Laguerre steps, each one pass
over the tridiagonal matrix) per matrix, counted in the plain-Python code on up to 2000 of
the matrices, for this code and the baseline.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--baseline", metavar="REF", help="also time spectrum.py of revision REF")
    ap.add_argument("--plan", help="the Gram matrices of the instants of rolling this plan")
    args = ap.parse_args(argv)

    import numba

    from prtv_bench.locomotion import kernels
    from prtv_bench.locomotion.truss import MEMBERS, regular_octahedron

    if kernels.backend() != "numba":
        raise SystemExit("numba is not available: nothing compiled to time")
    extremes = kernels._extremes_jit

    if args.plan:
        poses = _rolled_poses(args.plan)
    else:
        rng = np.random.default_rng(0)
        spread = np.repeat([0.01, 0.1, 0.3], -(-args.poses // 3))[: args.poses]
        poses = regular_octahedron(1.0)[None] + spread[:, None, None] * rng.standard_normal(
            (args.poses, 6, 3))
    vec = poses[:, MEMBERS[:, 1]] - poses[:, MEMBERS[:, 0]]
    unit = vec / np.linalg.norm(vec, axis=-1, keepdims=True)
    grams = np.ascontiguousarray(np.einsum("kic,kjc->kij", unit, unit) * kernels._SIGN)

    @numba.njit(cache=False)
    def lapack(grams, out):
        for k in range(grams.shape[0]):
            eig = np.linalg.eigvalsh(grams[k])
            out[k, 0] = eig[0]
            out[k, 1] = eig[-1]

    compiled = _extremes_loop(numba, extremes)

    want = np.empty((len(grams), 2))
    got = np.empty((len(grams), 2))
    lapack(grams[:2], want[:2])
    compiled(grams[:2], got[:2])
    times: dict[str, list[float]] = {"LAPACK dsyevd": [], "spectrum.py": []}
    old = old_got = None
    if args.baseline:
        old = _baseline_loop(args.baseline, numba)
        old_got = np.empty((len(grams), 2))
        old(grams[:2], old_got[:2])
        times[f"{args.baseline}"] = []
    handed = 0
    for _ in range(args.repeats):
        t = time.perf_counter()
        lapack(grams, want)
        times["LAPACK dsyevd"].append(time.perf_counter() - t)
        t = time.perf_counter()
        handed = compiled(grams, got)
        times["spectrum.py"].append(time.perf_counter() - t)
        if old is not None:
            t = time.perf_counter()
            old(grams, old_got)
            times[f"{args.baseline}"].append(time.perf_counter() - t)
    per = {name: 1e6 * statistics.median(ts) / len(grams) for name, ts in times.items()}
    error = float((np.abs(got - want) / want[:, 1:]).max())
    source = f"the instants of {args.plan}" if args.plan else "random poses"
    print(f"{len(grams)} Gram matrices of {source}, {args.repeats} alternating rounds")
    for name, us in per.items():
        print(f"  {name:>14}: {us:.2f} us per matrix (median)")
    print(f"  ratio spectrum.py / LAPACK: {per['spectrum.py'] / per['LAPACK dsyevd']:.2f}")
    print(f"  largest difference of the extremes / largest eigenvalue: {error:.1e} "
          f"({error / np.finfo(float).eps:.0f} roundings); handed to LAPACK: {handed}")
    if old is not None:
        ratio = per["spectrum.py"] / per[args.baseline]
        print(f"  ratio spectrum.py / {args.baseline}'s: {ratio:.2f}; the same extremes to the "
              f"bit: {bool(np.array_equal(got, old_got))}")
    sample = grams[:: max(1, len(grams) // 2000)]
    counts = {"spectrum.py": _mean_passes(_spectrum_source(None), sample)}
    if args.baseline:
        counts[args.baseline] = _mean_passes(_spectrum_source(args.baseline), sample)
    print(f"  pivot passes per matrix (mean of {len(sample)}): "
          + ", ".join(f"{name} {value:.2f}" for name, value in counts.items()))
    return 0


def _rolled_poses(path: str) -> np.ndarray:
    """(T, 6, 3) poses of every instant of rolling the plan at ``path``."""
    from prtv_bench.locomotion import LocomotionParams
    from prtv_bench.locomotion.rolling import roll
    from prtv_bench.plan import read_plan

    return roll(list(read_plan(path).polygons), LocomotionParams()).poses


def _spectrum_source(ref: str | None) -> str:
    """spectrum.py's text at git revision ``ref``, or in this checkout (None)."""
    root = Path(__file__).resolve().parent.parent
    if ref is None:
        return (root / "prtv_bench" / "locomotion" / "spectrum.py").read_text()
    return subprocess.run(["git", "-C", str(root), "show",
                           f"{ref}:prtv_bench/locomotion/spectrum.py"],
                          capture_output=True, text=True, check=True).stdout


def _mean_passes(source: str, grams: np.ndarray) -> float:
    """Mean calls of ``_pivot_sums`` per matrix, the module ``source`` run as plain Python."""
    namespace: dict = {"__name__": "spectrum_counted"}
    exec(compile(source, "spectrum_counted", "exec"), namespace)  # noqa: S102 - our own file
    inner = namespace["_pivot_sums"]
    calls = [0]

    def counted(*args):
        calls[0] += 1
        return inner(*args)

    namespace["_pivot_sums"] = counted
    a, rows = np.empty((12, 12)), np.empty((4, 12))
    for gram in grams:
        namespace["extreme_eigenvalues"](gram, a, rows[0], rows[1], rows[2], rows[3])
    return calls[0] / len(grams)


def _baseline_loop(ref: str, numba):
    """The loop of ``compiled`` over spectrum.py as it is at git revision ``ref``."""
    source = _spectrum_source(ref)
    path = Path(tempfile.mkdtemp(prefix="eigen-speed-")) / "spectrum_baseline.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("spectrum_baseline", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["spectrum_baseline"] = module
    spec.loader.exec_module(module)
    for name in ("_pivot_sums", "_tridiagonalize", "_laguerre"):      # callees first
        setattr(module, name, numba.njit(cache=False)(getattr(module, name)))
    return _extremes_loop(numba, numba.njit(cache=False)(module.extreme_eigenvalues))


def _extremes_loop(numba, extremes):
    """A compiled loop over the Gram matrices: the extremes from ``extremes`` (LAPACK where
    it does not settle) into ``out``; returns how many it handed to LAPACK."""

    @numba.njit(cache=False)
    def loop(grams, out):
        scratch = np.empty((12, 12))
        rows = np.empty((4, 12))
        handed = 0
        for k in range(grams.shape[0]):
            low, high, ok = extremes(grams[k], scratch, rows[0], rows[1], rows[2], rows[3])
            if not ok:
                handed += 1
                eig = np.linalg.eigvalsh(grams[k])
                low, high = eig[0], eig[-1]
            out[k, 0] = low
            out[k, 1] = high
        return handed

    return loop


if __name__ == "__main__":
    raise SystemExit(main())
