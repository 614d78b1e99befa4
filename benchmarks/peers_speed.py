"""PRT-V beside OMPL RRT-Connect, in one run on the same workspaces (a fair validity check).

Usage: python benchmarks/peers_speed.py [--conditions 5] [--seeds 5] [--time-limit 60]
                                        [--checker both|field|shapely]
                                        [--simplify ompl|shortcut|none]
                                        [--disk-radius prtv|default] [--out DIR]

For every instance (workspace 1 conditions 0..N-1, workspaces 2 and 3) and seed it runs
PRT-V and then OMPL RRT-Connect with each selected state checker, in this process (one
core), with the same run generator ``numpy.random.default_rng([seed, condition])``:
``field`` (the clearance field, the default) and ``shapely`` (the exact check per state, as
before the clearance field); ``--checker both`` measures both in one run. Each OMPL run is planned
twice with the same seed (the same path): once as in a batch, for the plan time, and once
with ``time_callbacks=True``, for the share of its plan time spent inside the Python checks
(timing every call costs about 0.1 µs a call, so it is kept out of the plan times).

The disk robot's radius is by default the circumradius of the smallest support
polygon that PRT-V run used plus its clearance margin (``--disk-radius default``: the L̂_min
disk, 0.1355 m, for every run); the output states the radii used. The clearance field is
built once per workspace and radius in the process (as the workspace's STRtree is), and the
run that builds it counts the build in its plan time; its median is printed too.

Prints per checker, per workspace and overall: runs, solved, the median plan time of each
planner and the ratio median(PRT-V) / median(RRT-Connect) over the runs both made, and for
RRT-Connect the median share of its plan time inside the Python checks, the checks per run
(states looked up / checked exactly / motions checked in one call). ``--out DIR`` also
writes a results folder (runs.parquet, runs.csv, meta.json, figures/) that ``prtv-bench
report`` and ``prtv-bench export`` read (the shapely runs as planner
``ompl-rrtconnect[shapely]``). Needs the ompl extra.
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
PEER = "ompl-rrtconnect"


def peer_name(checker: str) -> str:
    """The planner column of a peer run: the field runs are the peer itself."""
    return PEER if checker == "field" else f"{PEER}[{checker}]"


def row_of(plan, time_limit: float) -> dict:
    """The result row of one plan (the columns of a results folder, plus the peer's
    check counters)."""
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
    for name in ("disk_radius_m", "ompl_checker", "ompl_simplify", "ompl_field_cell_m"):
        if name in plan.parameters:  # as the runner names them (param_*)
            row[f"param_{name}"] = plan.parameters[name]
    stages = d.get("stage_times_s") or {}
    row.update(validity_checks=d.get("validity_checks"), exact_checks=d.get("exact_checks"),
               motion_checks=d.get("motion_checks"), field_s=stages.get("field"),
               field_built=getattr(plan, "field_built", None),
               description=d.get("description"))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--conditions", type=int, default=5, help="conditions of workspace 1")
    ap.add_argument("--seeds", type=int, default=5, help="planner seeds per instance")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--checker", choices=("both", "field", "shapely"), default="both",
                    help="the OMPL state checker(s) to measure")
    ap.add_argument("--simplify", choices=("ompl", "shortcut", "none"), default="ompl",
                    help="the OMPL peer's path simplification (default: OMPL's own)")
    ap.add_argument("--disk-radius", choices=("prtv", "default"), default="prtv")
    ap.add_argument("--out", type=Path, default=None, help="also write a results folder")
    args = ap.parse_args()
    if not ompl_available():
        sys.exit("the ompl package is not installed: pip install 'prtv-bench[ompl]'")
    checkers = ("shapely", "field") if args.checker == "both" else (args.checker,)
    params = PlannerParams()
    rows, timed = [], []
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
                for checker in checkers:
                    op = OmplParams(disk_radius_m=radius, checker=checker,
                                    simplify=args.simplify)
                    peer = plan_ompl(ws, PEER, params, np.random.default_rng(key),
                                     seed=seed, time_limit_s=args.time_limit, ompl_params=op)
                    row = row_of(peer, args.time_limit)
                    row["planner"] = peer_name(checker)
                    again = plan_ompl(ws, PEER, params, np.random.default_rng(key),
                                      seed=seed, time_limit_s=args.time_limit,
                                      ompl_params=op, time_callbacks=True)
                    row["callback_share"] = (again.callback_time_s / again.plan_time_s
                                             if again.plan_time_s > 0 else float("nan"))
                    row["same_path_timed"] = bool(np.array_equal(again.waypoints,
                                                                 peer.waypoints))
                    rows.append(row)
                    timed.append(row)
    wall = time.perf_counter() - t_start
    runs = pd.DataFrame(rows)
    peers = runs[runs.planner.str.startswith(PEER)]
    print(f"PRT-V vs OMPL RRT-Connect: workspace 1 x {args.conditions} conditions, workspaces "
          f"2 and 3; {args.seeds} seeds; one core; OMPL simplify: {args.simplify}; "
          f"ompl {_ompl_version()}")
    print(f"disk robot of the OMPL peer: {args.disk_radius} radius, "
          f"r = {_radii(peers)} (L_min/sqrt(3) + {params.clearance_margin_ratio:g} L_min"
          + (" of each PRT-V run's smallest polygon)" if args.disk_radius == "prtv" else
             f", L_min = {params.min_nominal_length_m:g} m)"))
    for checker in checkers:
        name = peer_name(checker)
        sub = runs[(runs.planner == "prt-v") | (runs.planner == name)]
        print(f"\n[checker {checker}] {'workspace':20s} {'runs':>5s} {'PRT-V ok':>9s} "
              f"{'RRTC ok':>8s} {'PRT-V med s':>12s} {'RRTC med s':>11s} {'ratio':>7s} "
              f"{'in Python':>9s} {'checks':>8s} {'exact':>7s} {'motions':>7s}")
        for ws_name in [*WORKSPACES, None]:
            comp = compare_planners(sub, b=name, workspace=ws_name)
            mine = sub[(sub.planner == name)
                       & ((sub.workspace == ws_name) if ws_name else True)]
            label = ws_name or "all"
            print(f"{'':17s}{label:20s} {comp.matched_runs:5d} {comp.solved_a:9d} "
                  f"{comp.solved_b:8d} {comp.median_a_s:12.4f} {comp.median_b_s:11.4f} "
                  f"{comp.ratio:7.3f} {mine.callback_share.median():9.0%} "
                  f"{mine.validity_checks.median():8.0f} {mine.exact_checks.median():7.0f} "
                  f"{mine.motion_checks.median():7.0f}")
        comp = compare_planners(sub, b=name)
        built = runs[(runs.planner == name) & runs.field_built.eq(True)]
        field = (f"; field built {len(built)} times, median {built.field_s.median():.4f} s "
                 "(in those runs' plan time)" if len(built) else "")
        print(f"median plan time PRT-V / OMPL RRT-Connect ({checker}) = {comp.median_a_s:.4f} "
              f"s / {comp.median_b_s:.4f} s = {comp.ratio:.3f} ({comp.matched_runs} runs "
              f"each); median share of RRT-Connect's plan time in the Python checks "
              f"{runs[runs.planner == name].callback_share.median():.0%}{field}")
    if len(checkers) == 2:
        a, b = (runs[runs.planner == peer_name(ck)].reset_index() for ck in checkers)
        same = [np.isclose(x, y) for x, y in zip(a.path_length_m, b.path_length_m,
                                                  strict=True)]
        print(f"\nfield vs shapely: same path length in {sum(same)} of {len(same)} runs; "
              f"median RRT-Connect plan time shapely / field = "
              f"{a.plan_time_s.median() / b.plan_time_s.median():.1f}x")
    print(f"timed re-runs gave the same path in {sum(r['same_path_timed'] for r in timed)} of "
          f"{len(timed)}; wall {wall:.1f} s")
    if args.out is not None:
        write_folder(args, runs, wall)
        print(f"results folder: {args.out}")


def _radii(peers: pd.DataFrame) -> str:
    """The disk radii of the peer runs, as one value or a range."""
    r = peers.disk_radius_m.astype(float)
    lo, hi = r.min(), r.max()
    return f"{lo:.4f} m" if hi - lo < 1e-12 else f"{lo:.4f}-{hi:.4f} m (median {r.median():.4f})"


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
                                    *({"name": peer_name(ck), "checker": ck,
                                       "simplify": args.simplify,
                                       "disk_radius": args.disk_radius}
                                      for ck in (("shapely", "field")
                                                 if args.checker == "both"
                                                 else (args.checker,)))],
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
        names = list(dict.fromkeys(runs.planner))
        data = [runs[(runs.planner == p) & runs.success][col] for p in names]
        ax.boxplot(data, tick_labels=[p.replace("ompl-rrtconnect", "RRT-Connect")
                                      for p in names])
        ax.set_ylabel(label)
        if col == "plan_time_s":
            ax.set_yscale("log")
    fig.suptitle("PRT-V vs OMPL RRT-Connect, same workspaces and seeds")
    fig.tight_layout()
    fig.savefig(out / "figures" / "peers_time_and_length.png", dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
