"""The manipulability's eigenvalues: LAPACK's ``eigvalsh`` against the compiled extreme
eigenvalues of ``prtv_bench/locomotion/spectrum.py``, per 12×12 Gram matrix RRᵀ.

    python benchmarks/eigen_speed.py [--poses 20000] [--repeats 5]

The matrices are those of random poses about the regular octahedron (node spreads of 0.01,
0.1 and 0.3·L̂, a third each), built once; both are timed as compiled loops over all of
them (numba: ``np.linalg.eigvalsh`` calls LAPACK's ``dsyevd``), alternating, ``--repeats``
times. Printed: the median time per matrix of each, their ratio, the largest difference
of the extremes relative to the largest eigenvalue, and how many matrices the compiled
routine handed to LAPACK (it does when it does not settle).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)

    import numba

    from prtv_bench.locomotion import kernels
    from prtv_bench.locomotion.truss import MEMBERS, regular_octahedron

    if kernels.backend() != "numba":
        raise SystemExit("numba is not available: nothing compiled to time")
    extremes = kernels._extremes_jit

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

    @numba.njit(cache=False)
    def compiled(grams, out):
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

    want = np.empty((len(grams), 2))
    got = np.empty((len(grams), 2))
    lapack(grams[:2], want[:2])
    compiled(grams[:2], got[:2])
    times: dict[str, list[float]] = {"LAPACK dsyevd": [], "spectrum.py": []}
    handed = 0
    for _ in range(args.repeats):
        t = time.perf_counter()
        lapack(grams, want)
        times["LAPACK dsyevd"].append(time.perf_counter() - t)
        t = time.perf_counter()
        handed = compiled(grams, got)
        times["spectrum.py"].append(time.perf_counter() - t)
    per = {name: 1e6 * statistics.median(ts) / len(grams) for name, ts in times.items()}
    error = float((np.abs(got - want) / want[:, 1:]).max())
    print(f"{len(grams)} Gram matrices of random poses, {args.repeats} alternating rounds")
    for name, us in per.items():
        print(f"  {name:>14}: {us:.2f} us per matrix (median)")
    print(f"  ratio spectrum.py / LAPACK: {per['spectrum.py'] / per['LAPACK dsyevd']:.2f}")
    print(f"  largest difference of the extremes / largest eigenvalue: {error:.1e} "
          f"({error / np.finfo(float).eps:.0f} roundings); handed to LAPACK: {handed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
