"""Simulation time of a 100-polygon plan (issue 4 target: <= 5 s on the dev machine).

    python benchmarks/simulate_speed.py [--polygons 100] [--repeats 5] [--plan plan.json]

Without ``--plan`` the plan is a planner-like synthetic strip: equilateral 1.25 m polygons
whose new feet are distorted within 0.12·L̂ (the planner's distortion margin), next to a row
of circular obstacles so that the obstacle check has work to do. Prints the median over the
repeats (and the per-polygon cost); the constraints are checked at every instant.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from prtv_bench.locomotion import LocomotionParams, simulate_plan, workspace_of
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.plan import read_plan
from prtv_bench.workspace import Bounds, Circle, Workspace


def synthetic(count: int) -> tuple:
    plan = make_plan(strip([1.25] * count, distortion=0.12, seed=0))
    feet = np.concatenate([p.feet for p in plan.polygons])
    low, high = feet.min(axis=0), feet.max(axis=0)
    xs = np.linspace(low[0], high[0], 20)
    circles = tuple(Circle((float(x), float(high[1] + 1.5)), 0.5) for x in xs)
    ws = Workspace(name="bench", bounds=Bounds(low[0] - 5, high[0] + 5, low[1] - 5,
                                               high[1] + 5),
                   start=tuple(plan.polygons[0].center), goal=tuple(plan.polygons[-1].center),
                   obstacles=circles)
    return plan, ws


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--polygons", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--plan", help="time this plan file instead of the synthetic strip")
    args = parser.parse_args(argv)
    if args.plan:
        plan = read_plan(args.plan)
        ws = workspace_of(plan, source=args.plan)
        label = args.plan
    else:
        plan, ws = synthetic(args.polygons)
        label = f"synthetic strip, {args.polygons} polygons of 1.25 m, distortion 0.12"
    params = LocomotionParams()
    times = []
    result = None
    for _ in range(args.repeats):
        start = time.perf_counter()
        result = simulate_plan(plan, params, ws)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    m = result.metrics
    print(f"plan: {label}")
    print(f"polygons {len(plan.polygons)}, instants {m['time_steps'] + 1}, "
          f"feasible {result.feasible}")
    print(f"simulate_plan: median {median:.3f} s over {args.repeats} repeats "
          f"(min {min(times):.3f} s, max {max(times):.3f} s), "
          f"{1000 * median / max(len(plan.polygons), 1):.1f} ms per polygon, "
          f"checks {m['check_time_s']:.3f} s of the last run")
    per_100 = median * 100 / max(len(plan.polygons), 1)
    print(f"target <= 5.0 s per 100 polygons: {per_100:.3f} s, "
          f"{'met' if per_100 <= 5.0 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
