"""Summarise a run of ``configs/hard.yaml`` against the targets of the hard corpus.

    python benchmarks/hard_corpus.py [RESULTS]      # default: results/hard

Prints, per family (workspace) and planner: success ratio with its 95 % Wilson interval,
median steps of the solved runs, median and largest plan time; then, over the *solvable*
instances (those some planner solved), each planner's success, the families where
``prt-va`` succeeds less often than a paper planner, and the time every planner took to
report the sealed goals (target ≤ 2 s) and PRT-V's time on the first-segment case
(``pocket_start``: solved or a clear reason, target ≤ 10 s).
"""

from __future__ import annotations

import sys

from prtv_bench.results.folder import load_results
from prtv_bench.results.tables import wilson_interval


def main(path: str = "results/hard") -> None:
    runs = load_results(path, allow_empty=False).runs
    runs["instance"] = runs["workspace"].astype(str) + "/c" + runs["condition"].astype(str)
    labels = list(dict.fromkeys(runs["planner"].astype(str)))
    print(f"{path}: {len(runs)} runs, planners {', '.join(labels)}\n")
    print(f"{'family':13s} {'planner':13s} {'success':>8s} {'Wilson 95 %':>14s} "
          f"{'med steps':>9s} {'med t (s)':>9s} {'max t (s)':>9s}")
    for ws, block in runs.groupby("workspace", sort=False):
        for planner in labels:
            sub = block[block["planner"] == planner]
            k, n = int(sub["success"].sum()), len(sub)
            lo, hi = wilson_interval(k, n)
            steps = sub.loc[sub["success"], "steps"].astype(float)
            t = sub["plan_time_s"].astype(float)
            print(f"{ws:13s} {planner:13s} {k:3d}/{n:<4d} [{lo:5.1%}, {hi:5.1%}] "
                  f"{steps.median() if len(steps) else float('nan'):9.1f} "
                  f"{t.median():9.2f} {t.max():9.2f}")
    solvable = set(runs.loc[runs["success"], "instance"])
    print(f"\nsolvable instances (solved by some planner): {len(solvable)} of "
          f"{runs['instance'].nunique()}")
    on = runs[runs["instance"].isin(solvable)]
    for planner in labels:
        sub = on[on["planner"] == planner]
        k, n = int(sub["success"].sum()), len(sub)
        lo, hi = wilson_interval(k, n)
        print(f"  {planner:13s} {k}/{n} = {k / n:.1%} [{lo:.1%}, {hi:.1%}]")
    if "prt-va" in labels:
        rate = runs.groupby(["workspace", "planner"])["success"].mean().unstack()
        worse = [(ws, p) for ws in rate.index for p in labels
                 if p != "prt-va" and rate.loc[ws, "prt-va"] < rate.loc[ws, p]]
        print("  families where prt-va succeeds less often than a paper planner: "
              + (", ".join(f"{ws} ({p})" for ws, p in worse) or "none"))
    sealed = runs[runs["workspace"] == "sealed_goal"]
    if len(sealed):
        print("\nsealed goals: status / reason / largest plan time per planner")
        for planner in labels:
            sub = sealed[sealed["planner"] == planner]
            print(f"  {planner:13s} {dict(sub['status'].value_counts())} "
                  f"{sorted(set(sub['reason']))} plan time max {sub['plan_time_s'].max():.3f} s"
                  f", wall max {sub['wall_time_s'].astype(float).max():.3f} s")
    pocket = runs[(runs["workspace"] == "pocket_start") & (runs["planner"] == "prt-v")]
    if len(pocket):
        print("\nPRT-V on pocket_start (first segment): "
              f"{dict(pocket['status'].value_counts())}, reasons "
              f"{sorted(set(pocket['reason']) - {''})}, plan time max "
              f"{pocket['plan_time_s'].max():.2f} s")


if __name__ == "__main__":
    if any(arg in ("-h", "--help") for arg in sys.argv[1:]):
        print(__doc__)
        sys.exit(0)
    from prtv_bench.errors import PrtvBenchError

    try:
        main(*sys.argv[1:2])
    except PrtvBenchError as err:
        sys.exit(f"error: {err}")
