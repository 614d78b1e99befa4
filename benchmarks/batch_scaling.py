"""Parallel scaling of the batch runner: wall time of the quick config with --jobs 1 and
--jobs 2, in one invocation, printed as a ratio (target >= 1.7x on 2 cores).

    python benchmarks/batch_scaling.py [CONFIG] [--figures] [--repeat N]

Each measurement is a full `run_study` into a fresh temporary folder (worker start-up,
planning, simulation, the durable record and the results files; figures only with
--figures, since drawing is serial and the same for both). The loky pool is shut down
before each measurement so that neither reuses the other's warm workers.

Besides the wall times it prints, per measurement, the sum of the runs' own times (it grows
when other processes compete for the cores), the longest run, and the best wall time two
workers could reach for that work (max(sum / 2, longest run)), plus the load average before
it started: on a shared machine a low ratio with an inflated sum is contention, not the
runner.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path


def _measure(config, jobs: int, figures: bool) -> dict:
    from joblib.externals import loky

    from prtv_bench.study import run_study

    loky.get_reusable_executor().shutdown(wait=True, kill_workers=True)
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix=f"prtv-scaling-j{jobs}-") as tmp:
        t0 = time.perf_counter()
        result = run_study(config, out=Path(tmp) / "out", jobs=jobs, figures=figures)
        wall = time.perf_counter() - t0
    times = [r["wall_time_s"] for r in result.rows]
    return {"wall": wall, "sum": sum(times), "longest": max(times), "load": load,
            "counts": result.counts()}


def _line(jobs: int, m: dict) -> str:
    ideal = max(m["sum"] / jobs, m["longest"])
    return (f"--jobs {jobs}: {m['wall']:6.1f} s wall | runs {m['sum']:6.1f} s in all, "
            f"longest {m['longest']:5.1f} s, best possible {ideal:5.1f} s | load before "
            f"{m['load']:.2f} | {m['counts']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", nargs="?", default=None,
                        help="run config (default: the packaged quick config)")
    parser.add_argument("--figures", action="store_true", help="also draw the figures")
    parser.add_argument("--repeat", type=int, default=1, help="measure N times each")
    args = parser.parse_args()

    from prtv_bench.runner.config import load_run_config

    config = load_run_config(args.config)
    print(f"config {config.name}: {config.n_runs()} runs, time limit "
          f"{config.time_limit_s:g} s, {os.cpu_count()} CPUs")
    ratios = []
    for _ in range(max(1, args.repeat)):
        one = _measure(config, 1, args.figures)
        print(_line(1, one))
        two = _measure(config, 2, args.figures)
        print(_line(2, two))
        ratios.append(one["wall"] / two["wall"])
        print(f"speed-up jobs 1 -> 2: {ratios[-1]:.2f}x (target >= 1.7x)")
    if len(ratios) > 1:
        print(f"best {max(ratios):.2f}x, median {statistics.median(ratios):.2f}x")


if __name__ == "__main__":
    main()
