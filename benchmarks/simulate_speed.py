"""Simulation time per support polygon of a ~100-polygon PRT-V plan (targets: <= 10 ms with
the gait that enforces the limits, and <= 1 ms, the speed target).

    python benchmarks/simulate_speed.py [--repeats 5] [--gait keyframe|shape_pull]
    python benchmarks/simulate_speed.py --synthetic [--polygons 100]
    python benchmarks/simulate_speed.py --plan plan.json
    python benchmarks/simulate_speed.py --baseline 97e6fda [--repeats 5]

By default the plan is PRT-V's on workspace 1 (the first condition, from 0 up, whose plan
has at least 100 polygons; seed 0), rolled by the default keyframe gait with every limit
checked at every instant. ``--synthetic`` times a planner-like strip of equilateral
1.25 m polygons instead (new feet distorted within 0.12·L̂) beside a row of circles.
Prints the median and spread over the repeats and the time per polygon.

``--baseline REF`` also rolls the same plan (written to a temporary plan file) with the
code of git revision REF, checked out in a temporary worktree; the two codes run in
alternating subprocesses (each warmed up by one untimed roll: numba's compile or cache load,
first-call costs), so both see the same machine load and the ratio is meaningful on a
shared host. The simulation's own backend is printed (``numba`` or ``numpy``, see
``prtv_bench/locomotion/kernels.py``; ``PRTV_BENCH_NUMBA=0`` times the fallback).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from prtv_bench.locomotion import LocomotionParams, simulate_plan, workspace_of
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.plan import read_plan, write_plan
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


ROOT = Path(__file__).resolve().parents[1]

#: run in a subprocess in one checkout (cwd and PYTHONPATH, so that checkout's package is
#: imported, which the subprocess checks): warm up, then time ``repeats`` rolls
_TIMER = """
import json, sys, time
import prtv_bench
from prtv_bench.locomotion import LocomotionParams, simulate_plan, workspace_of
from prtv_bench.plan import read_plan
plan = read_plan(sys.argv[1]); ws = workspace_of(plan, source=sys.argv[1])
params = LocomotionParams(gait=sys.argv[3])
result = simulate_plan(plan, params, ws)
times = []
for _ in range(int(sys.argv[2])):
    t = time.perf_counter(); result = simulate_plan(plan, params, ws)
    times.append(time.perf_counter() - t)
try:
    from prtv_bench.locomotion import kernels
    backend = kernels.backend()
except ImportError:
    backend = "numpy"
print(json.dumps({"times": times, "feasible": bool(result.feasible), "backend": backend,
                  "source": prtv_bench.__file__}))
"""


def _timed_rounds(plan_file: Path, checkouts: dict[str, Path], rounds: int,
                  gait: str) -> dict[str, dict]:
    """Alternating subprocess rounds of one timed roll per checkout; per checkout the
    times, the verdict and the backend."""
    out: dict[str, dict] = {name: {"times": []} for name in checkouts}
    for _ in range(rounds):
        for name, path in checkouts.items():
            env = {**os.environ, "PYTHONPATH": str(path)}
            done = subprocess.run([sys.executable, "-c", _TIMER, str(plan_file), "1", gait],
                                  env=env, cwd=path, capture_output=True, text=True,
                                  check=True)
            row = json.loads(done.stdout.strip().splitlines()[-1])
            out[name]["times"] += row["times"]
            out[name]["feasible"] = row["feasible"]
            out[name]["backend"] = row["backend"]
            if not Path(row["source"]).resolve().is_relative_to(path.resolve()):
                raise SystemExit(f"{name}: imported {row['source']}, not {path}")
    return out


def compare_with_baseline(plan, label: str, ref: str, rounds: int, gait: str) -> int:
    """Time ``plan`` with this checkout and with git revision ``ref``; print both."""
    with tempfile.TemporaryDirectory(prefix="simulate-speed-") as tmp:
        plan_file = Path(tmp) / "plan.json"
        write_plan(plan, plan_file)
        tree = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                        str(tree), ref], check=True)
        try:
            rows = _timed_rounds(plan_file, {"current": ROOT, ref: tree}, rounds, gait)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=False)
    n = max(len(plan.polygons), 1)
    print(f"plan: {label}, {len(plan.polygons)} polygons; {rounds} alternating rounds")
    medians = {}
    for name, row in rows.items():
        med = statistics.median(row["times"])
        medians[name] = med
        print(f"{name:>10}: median {med:.3f} s ({1000 * med / n:.1f} ms per polygon; "
              f"min {min(row['times']):.3f}, max {max(row['times']):.3f}), "
              f"feasible {row['feasible']}, backend {row['backend']}")
    print(f"ratio current / {ref}: {medians['current'] / medians[ref]:.2f}")
    per_polygon_ms = 1000 * medians["current"] / n
    print_targets(per_polygon_ms)
    return 0


#: (ms per support polygon, what it is the target of)
TARGETS_MS = ((10.0, "the executable-plans gait"), (1.0, "the speed target"))


def print_targets(per_polygon_ms: float) -> None:
    """One verdict line per target of :data:`TARGETS_MS`."""
    for limit, what in TARGETS_MS:
        verdict = "met" if per_polygon_ms <= limit else "MISSED"
        print(f"target <= {limit:g} ms per polygon ({what}): {per_polygon_ms:.2f} ms, "
              f"{verdict}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--polygons", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--gait", default="keyframe", choices=["keyframe", "shape_pull"])
    parser.add_argument("--synthetic", action="store_true", help="a synthetic strip")
    parser.add_argument("--plan", help="time this plan file")
    parser.add_argument("--baseline", metavar="REF",
                        help="also time git revision REF on the same plan (alternating)")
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
    if args.baseline:
        return compare_with_baseline(plan, label, args.baseline, args.repeats, args.gait)
    params = LocomotionParams(gait=args.gait)
    times = []
    result = None
    for _ in range(args.repeats):
        start = time.perf_counter()
        result = simulate_plan(plan, params, ws)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    m = result.metrics
    from prtv_bench.locomotion import kernels

    print(f"plan: {label}")
    print(f"backend: {kernels.backend()}")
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
    print_targets(per_polygon_ms)
    return 0


if __name__ == "__main__":
    sys.exit(main())
