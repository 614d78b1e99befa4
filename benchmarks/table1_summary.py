"""The extended Table I of results/table1/README.md, from a results folder's runs.

    python benchmarks/table1_summary.py RESULTS [--baseline OLD_RESULTS]

Per workspace and planner (columns in the config's order): executable success with its
95 % Wilson interval, success ratio, median steps, locomotion time per metre (median),
mean locomotion time, mean path length of the polygon centres, mean landings, mean member
travel, median plan time and median simulation time, from the current rows of
``RESULTS`` (superseded rows dropped). With ``--baseline``, also the run-by-run comparison
of the two folders on the runs they share: how many plans have the same steps, and the
largest difference of locomotion time, so a refresh of the study can be checked to
reproduce the reference.
"""

from __future__ import annotations

import argparse
import math
import sys

import pandas as pd

from prtv_bench.results.store import read_records
from prtv_bench.results.tables import wilson_interval


def _rows(folder: str) -> pd.DataFrame:
    """The folder's current row of every run (a re-run replaces the row it supersedes)."""
    _, rows = read_records(folder)
    df = pd.DataFrame(rows)
    # the config's order of workspaces and planners (run_index is the canonical index)
    return df.sort_values("run_index", kind="stable") if "run_index" in df else df


def _fmt(value: float, digits: int = 1) -> str:
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def summary(df: pd.DataFrame) -> str:
    out = []
    for ws, sub in df.groupby("workspace", sort=False):
        labels, cols = [], []
        for _planner, runs in sub.groupby("planner", sort=False):
            labels.append(str(runs["planner_label"].iloc[0]))
            solved = runs[runs["status"] == "solved"]
            feasible = solved[solved["locomotion_feasible"] == True]  # noqa: E712
            n = len(runs)
            lo, hi = wilson_interval(len(feasible), n)
            simulated = solved["locomotion_feasible"].notna().any()
            cols.append([
                (f"{100 * len(feasible) / n:.1f}% [{100 * lo:.0f}, {100 * hi:.0f}]"
                 if simulated or solved.empty else "– (not simulated)"),
                f"{100 * len(solved) / n:.0f}%",
                _fmt(solved["steps"].median()),
                _fmt(solved["locomotion_time_per_m"].median()),
                _fmt(solved["locomotion_time_s"].mean(), 0),
                _fmt(solved["path_length_m"].mean()),
                _fmt(solved["locomotion_landings"].mean()),
                _fmt(solved["locomotion_member_travel_m"].mean(), 0),
                _fmt(solved["plan_time_s"].median(), 3),
                _fmt(solved["simulate_time_s"].median()),
            ])
        names = ["Executable success (95 % Wilson)", "Success ratio", "Median total steps",
                 "Locomotion time per metre, median (s/m)", "Locomotion time, mean (s)",
                 "Path length of the polygon centres, mean (m)", "Landings, mean",
                 "Member travel, mean (m)", "Median plan time (s)",
                 "Median simulation time (s)"]
        counts = sub.groupby("planner", sort=False).size()
        out.append(f"**{ws}** ({'-'.join(str(c) for c in sorted(set(counts)))} runs per "
                   "planner)\n")
        out.append("| | " + " | ".join(labels) + " |")
        out.append("|:--|" + "--:|" * len(labels))
        for i, name in enumerate(names):
            out.append(f"| {name} | " + " | ".join(c[i] for c in cols) + " |")
        out.append("")
    return "\n".join(out)


def versus(df: pd.DataFrame, old: pd.DataFrame) -> str:
    both = df.merge(old, on="run_id", suffixes=("", "_old"))
    both = both[(both["status"] == "solved") & (both["status_old"] == "solved")]
    same_steps = int((both["steps"] == both["steps_old"]).sum())
    same_verdict = int((both["locomotion_feasible"] == both["locomotion_feasible_old"]).sum())
    rel = ((both["locomotion_time_s"] - both["locomotion_time_s_old"]).abs()
           / both["locomotion_time_s_old"])
    return (f"runs solved in both: {len(both)}; same steps: {same_steps}; same "
            f"locomotion verdict: {same_verdict}; locomotion time, relative difference: "
            f"median {rel.median():.4f}, max {rel.max():.4f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--baseline", help="a results folder to compare run by run")
    args = ap.parse_args(argv)
    df = _rows(args.results)
    print(summary(df))
    if args.baseline:
        print(versus(df, _rows(args.baseline)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
