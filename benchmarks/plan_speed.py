"""Plan speed of the three planners on workspace 1 (the plan-speed targets).

Usage: python benchmarks/plan_speed.py [--conditions 10] [--seed 0]

Runs every planner once per condition of workspaces/ws1_random_circles.yaml in this process
(one core) and prints per planner: success, median and mean plan time, median steps.
Targets: PRT-V median <= 0.5 s, PRT (0.2 m) median <= 5 s.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np

from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.workspace.loader import load_workspace

ROOT = Path(__file__).resolve().parent.parent
PAPER = {"prt": (268.3, 548.9), "prt-stopover": (237.2, 576.3), "prt-v": (128.2, 91.0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--conditions", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=120.0)
    args = ap.parse_args()
    ws_file = ROOT / "workspaces" / "ws1_random_circles.yaml"
    params = PlannerParams()
    print(f"workspace 1, {args.conditions} conditions, one core")
    print(f"{'planner':14s} {'success':>8s} {'median s':>9s} {'mean s':>8s} {'max s':>7s} "
          f"{'median steps':>13s} {'paper mean s':>13s} {'paper steps':>12s}")
    for planner in ("prt-v", "prt-stopover", "prt"):
        times, steps, ok = [], [], 0
        for c in range(args.conditions):
            ws = load_workspace(ws_file, condition=c)
            rng = np.random.default_rng([args.seed, c])
            plan = run_planner(ws, planner, params, rng, seed=args.seed,
                               time_limit_s=args.time_limit)
            times.append(plan.plan_time_s)
            if plan.success:
                ok += 1
                steps.append(plan.steps)
        med_steps = statistics.median(steps) if steps else float("nan")
        p_time, p_steps = PAPER[planner]
        print(f"{planner:14s} {ok:>4d}/{args.conditions:<3d} {statistics.median(times):9.3f} "
              f"{statistics.mean(times):8.3f} {max(times):7.3f} {med_steps:13.1f} "
              f"{p_time:13.1f} {p_steps:12.1f}")


if __name__ == "__main__":
    main()
