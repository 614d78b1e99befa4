"""Simulation time per support polygon of a ~100-polygon PRT-V plan (target: <= 10 ms).

    python benchmarks/simulate_speed.py [--repeats 5] [--gait keyframe|shape_pull]
    python benchmarks/simulate_speed.py --synthetic [--polygons 100]
    python benchmarks/simulate_speed.py --plan plan.json

By default the plan is PRT-V's on workspace 1 (the first condition, from 0 up, whose plan
has at least 100 polygons; seed 0), rolled by the default keyframe gait with every limit
checked at every instant. ``--synthetic`` times a planner-like strip of equilateral
1.25 m polygons instead (new feet distorted within 0.12·L̂) beside a row of circles.
Prints the median and spread over the repeats and the time per polygon.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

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


def prtv_plan(min_polygons: int) -> tuple:
    from prtv_bench.params import PlannerParams
    from prtv_bench.planners import run_planner
    from prtv_bench.workspace.loader import load_workspace

    path = Path(__file__).resolve().parents[1] / "workspaces" / "ws1_random_circles.yaml"
    for condition in range(20):
        ws = load_workspace(path, condition=condition)
        plan = run_planner(ws, "prt-v", PlannerParams(),
                           np.random.default_rng([0, condition]), seed=0)
        if plan.success and plan.steps >= min_polygons:
            return plan, ws, f"PRT-V on workspace 1, condition {condition}, seed 0"
    raise SystemExit("no PRT-V plan of workspace 1 has that many polygons")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--polygons", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--gait", default="keyframe", choices=["keyframe", "shape_pull"])
    parser.add_argument("--synthetic", action="store_true", help="a synthetic strip")
    parser.add_argument("--plan", help="time this plan file")
    args = parser.parse_args(argv)
    if args.plan:
        plan = read_plan(args.plan)
        ws = workspace_of(plan, source=args.plan)
        label = args.plan
    elif args.synthetic:
        plan, ws = synthetic(args.polygons)
        label = f"synthetic strip, {args.polygons} polygons of 1.25 m, distortion 0.12"
    else:
        plan, ws, label = prtv_plan(args.polygons)
    params = LocomotionParams(gait=args.gait)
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
    per_polygon_ms = 1000 * median / max(len(plan.polygons), 1)
    print(f"gait {args.gait}: keyframes solved {m.get('keyframes_solved', '-')}, "
          f"taken from a template {m.get('keyframes_reused', '-')}, "
          f"repairs {m.get('repairs', '-')}")
    print(f"target <= 10 ms per polygon: {per_polygon_ms:.1f} ms, "
          f"{'met' if per_polygon_ms <= 10.0 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
