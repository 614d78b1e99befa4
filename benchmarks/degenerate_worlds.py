"""Degenerate and extreme worlds through every paper planner (robustness to hostile input).

Usage: python benchmarks/degenerate_worlds.py [--time-limit 3] [--seed 0] [--only TEXT]

The worlds are those of tests/hostile/worlds.py: malformed ones the loader must refuse,
and degenerate ones (start equal to goal, sealed goal, tiny/overlapping/outside obstacles,
a 1 km world, 2,000 obstacles, a 0.3 m gap everywhere, ...) that each planner must solve
(basic plan invariants checked) or end with a clear status within its time limit plus one
second. Every run is a forked child killed at limit + 1 s + --patience (default 1 s), so
a hang shows up as HUNG instead of stalling the table. Prints one row per (world, planner)
and the breaches; exit code 1 when any run breaks the contract.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "hostile"))

from worlds import PLANNERS, guarded_run, worlds  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=3.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", default="", help="Only worlds whose name contains this.")
    ap.add_argument("--patience", type=float, default=1.0,
                    help="Seconds past limit + 1 s before a run is killed as HUNG (raise it "
                         "to measure how long a hung run really takes).")
    args = ap.parse_args()
    rows = []
    print(f"time limit {args.time_limit:g} s (+1 s allowed), seed {args.seed}")
    head = f"{'world':42s} {'planner':13s} {'status':9s} {'wall s':>7s} {'steps':>6s}  " \
           f"{'ok':3s} reason"
    print(head)
    print("-" * len(head))
    for world in worlds():
        if args.only and args.only not in world.name:
            continue
        planners = ("prt-v",) if world.expect == "rejected" else PLANNERS
        for planner in planners:
            row = guarded_run(world, planner, args.time_limit, args.seed,
                              kill_slack_s=args.patience)
            rows.append(row)
            shown = "-" if world.expect == "rejected" else planner
            ok = "yes" if not row["problems"] else "NO"
            reason = " ".join(str(row["reason"]).split())
            print(f"{world.name[:42]:42s} {shown:13s} {row['status']:9s} "
                  f"{row['wall_s']:7.2f} {row['steps']:6d}  {ok:3s} {reason[:90]}",
                  flush=True)
    bad = [r for r in rows if r["problems"]]
    print(f"\n{len(rows)} runs, {len(bad)} breaking the contract")
    for r in bad:
        print(f"  {r['world']} / {r['planner']}: {'; '.join(r['problems'])}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
