"""PRT-V beside OMPL RRT-Connect, in one run on the same workspaces (issue 6).

Usage: python benchmarks/peers_speed.py [--conditions 10] [--seeds 3] [--time-limit 60]
                                        [--disk-radius prtv|default] [--out DIR]

For every instance (workspace 1 conditions 0..N-1, workspaces 2 and 3) and seed it runs
PRT-V and then OMPL RRT-Connect in this process (one core), with the same run generator
``numpy.random.default_rng([seed, condition])``. The disk robot's radius is by default the
issue's: the circumradius of the smallest support polygon that PRT-V run used plus its
clearance margin (``--disk-radius default``: the L̂_min disk, 0.1355 m, for every run).

Prints per workspace and overall: runs, solved, median plan time of each planner, and the
ratio median(PRT-V) / median(RRT-Connect) over the runs both made. ``--out DIR`` also writes
a results folder (runs.parquet, runs.csv, meta.json, figures/) that ``prtv-bench report`` and
``prtv-bench export`` read. Needs the ompl extra.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from prtv_bench import __version__
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams, disk_radius_for, ompl_available, plan_ompl
from prtv_bench.planners import run_planner
from prtv_bench.report.html import compare_planners
from prtv_bench.workspace.loader import load_workspace

ROOT = Path(__file__).resolve().parent.parent
WORKSPACES = ("ws1_random_circles", "ws2_zigzag", "ws3_two_passages")


def row_of(plan, time_limit: float) -> dict:
    d = plan.to_dict()
    row = {k: d.get(k) for k in ("planner", "workspace", "condition", "seed", "status",
                                 "success", "plan_time_s", "steps", "iterations",
                                 "tree_size", "resets", "backtracks", "path_length_m",
                                 "min_nominal_length", "max_nominal_length", "reason")}
    row.update(n_stopovers=len(d.get("stopovers") or []), locomotion_time_s=None,
               locomotion_feasible=None, error="", time_limit_s=time_limit,
               disk_radius_m=getattr(plan, "disk_radius_m", None))
    for name in ("alpha", "mixing_factor", "min_nominal_length_m", "clearance_margin_ratio"):
        row[name] = plan.parameters.get(name)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--conditions", type=int, default=10, help="conditions of workspace 1")
    ap.add_argument("--seeds", type=int, default=3, help="planner seeds per instance")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--disk-radius", choices=("prtv", "default"), default="prtv")
    ap.add_argument("--out", type=Path, default=None, help="also write a results folder")
    args = ap.parse_args()
    if not ompl_available():
        sys.exit("the ompl package is not installed: pip install 'prtv-bench[ompl]'")
    params = PlannerParams()
    rows = []
    t_start = time.perf_counter()
    for ws_name in WORKSPACES:
        conditions = range(args.conditions) if ws_name.startswith("ws1") else [None]
        for c in conditions:
            ws = load_workspace(ROOT / "workspaces" / f"{ws_name}.yaml", condition=c)
            for seed in range(args.seeds):
                key = [seed, 0 if c is None else c]
                prtv = run_planner(ws, "prt-v", params, np.random.default_rng(key),
                                   seed=seed, time_limit_s=args.time_limit)
                rows.append(row_of(prtv, args.time_limit))
                radius = None
                if args.disk_radius == "prtv" and prtv.success:
                    radius = disk_radius_for(float(prtv.nominal_lengths.min()),
                                             params.clearance_margin_ratio)
                peer = plan_ompl(ws, "ompl-rrtconnect", params, np.random.default_rng(key),
                                 seed=seed, time_limit_s=args.time_limit,
                                 ompl_params=OmplParams(disk_radius_m=radius))
                rows.append(row_of(peer, args.time_limit))
    wall = time.perf_counter() - t_start
    runs = pd.DataFrame(rows)
    print(f"PRT-V vs OMPL RRT-Connect: workspace 1 x {args.conditions} conditions, workspaces "
          f"2 and 3; {args.seeds} seeds; one core; disk radius: {args.disk_radius}; "
          f"ompl {_ompl_version()}")
    print(f"{'workspace':20s} {'runs':>5s} {'PRT-V ok':>9s} {'RRTC ok':>8s} "
          f"{'PRT-V med s':>12s} {'RRTC med s':>11s} {'ratio':>7s}")
    for ws_name in [*WORKSPACES, None]:
        c = compare_planners(runs, workspace=ws_name)
        label = ws_name or "all"
        print(f"{label:20s} {c.matched_runs:5d} {c.solved_a:9d} {c.solved_b:8d} "
              f"{c.median_a_s:12.4f} {c.median_b_s:11.4f} {c.ratio:7.3f}")
    c = compare_planners(runs)
    r = runs[runs.planner == "ompl-rrtconnect"]
    print(f"median plan time PRT-V / OMPL RRT-Connect = {c.median_a_s:.4f} s / "
          f"{c.median_b_s:.4f} s = {c.ratio:.3f}  ({c.matched_runs} runs each; disk radius "
          f"{r.disk_radius_m.min():.3f}-{r.disk_radius_m.max():.3f} m; wall {wall:.1f} s)")
    if args.out is not None:
        write_folder(args, runs, wall)
        print(f"results folder: {args.out}")


def _ompl_version() -> str:
    from prtv_bench.peers.ompl import ompl_version
    return ompl_version() or "?"


def write_folder(args: argparse.Namespace, runs: pd.DataFrame, wall: float) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: Path = args.out
    (out / "figures").mkdir(parents=True, exist_ok=True)
    runs.to_parquet(out / "runs.parquet")
    runs.to_csv(out / "runs.csv", index=False)
    meta = {"config": {"name": "peers-speed", "time_limit_s": args.time_limit,
                       "seeds": list(range(args.seeds)), "conditions": args.conditions,
                       "planners": [{"name": "prt-v"},
                                    {"name": "ompl-rrtconnect",
                                     "disk_radius": args.disk_radius}],
                       "workspaces": [f"workspaces/{w}.yaml" for w in WORKSPACES]},
            "version": __version__, "seeds": list(range(args.seeds)),
            "machine": {"hostname": platform.node(), "platform": platform.platform(),
                        "python": platform.python_version(), "ompl": _ompl_version()},
            "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "wall_time_s": wall, "written_by": "benchmarks/peers_speed.py"}
    (out / "meta.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    for ax, col, label in ((axes[0], "plan_time_s", "plan time (s)"),
                           (axes[1], "path_length_m", "path length (m)")):
        data = [runs[(runs.planner == p) & runs.success][col] for p in ("prt-v",
                                                                         "ompl-rrtconnect")]
        ax.boxplot(data, tick_labels=["PRT-V", "OMPL RRT-Connect"])
        ax.set_ylabel(label)
        if col == "plan_time_s":
            ax.set_yscale("log")
    fig.suptitle("PRT-V vs OMPL RRT-Connect, same workspaces and seeds")
    fig.tight_layout()
    fig.savefig(out / "figures" / "peers_time_and_length.png", dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
