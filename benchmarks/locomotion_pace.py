"""Where PRT-V's and PRT's locomotion time goes: time per step and metre of L̂, by kind of step.

    python benchmarks/locomotion_pace.py [--conditions 0 2 5 9 13 17] [--seed 1]
                                         [--set keyframe_min_member_ratio=0 ...]
    python benchmarks/locomotion_pace.py --results results/table1 [--reference PRT]

Plans PRT-V and PRT on workspace 1 (the given generator conditions, one planner seed),
rolls every plan with the keyframe gait (``--set`` overrides a LocomotionParams field, to
measure a gait choice against the default on the very same plans) and prints per planner:

- the mean locomotion time and how many plans rolled;
- the time of a step divided by the larger L̂ of its two polygons, by kind of step
  (steady, growing by at most ×1.1 or more, shrinking), and its phases;
- the centre path (polygon centroid to centroid), Σ L̂ over the steps, and the centre
  path gained per step and metre of L̂.

Under the member speed limit a step of a truss twice as large takes twice as long and goes
twice as far, so "time per step and metre of L̂" is what the gait decides and "Σ L̂" what
the planner decides; their product is the locomotion time.

``--results DIR`` makes the same split for a finished study instead (a results folder whose
runs were simulated, with its plan files): per workspace and planner label, over the
locomotion-feasible runs, the mean locomotion time, centre path, Σ L̂ (each step at the
larger of its two sizes, as above) and the time per metre of L̂. The last column is a
bound: the planner's Σ L̂ with each step at the *smaller* of its two sizes, times the
``--reference`` planner's time per metre of L̂, i.e. the mean locomotion time the planner
would have if its steps cost no more per metre of L̂ than the reference's and every size
change were free. For PRT-V against PRT (a fixed size, so both sums agree), a bound above
PRT's own time means no gait that rolls PRT-V's steps as fast as PRT's gets PRT-V below PRT
on those plans.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np

from prtv_bench.cli._options import parse_set_options
from prtv_bench.locomotion import PHASES, LocomotionParams, simulate_plan
from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.workspace.loader import load_workspace

ROOT = Path(__file__).resolve().parents[1]
WS1 = ROOT / "workspaces" / "ws1_random_circles.yaml"


def step_kind(l_old: float, l_new: float) -> str:
    ratio = l_new / l_old
    if abs(ratio - 1.0) < 1e-9:
        return "steady"
    if ratio > 1.0:
        return "grow <=1.1" if ratio <= 1.1 else "grow >1.1"
    return "shrink"


def pace(planner: str, conditions: list[int], seed: int, params: LocomotionParams) -> None:
    times, rolled = [], 0
    per_kind: dict[str, list[float]] = defaultdict(list)
    phases: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    path = lengths = 0.0
    for condition in conditions:
        ws = load_workspace(WS1, condition=condition)
        plan = run_planner(ws, planner, PlannerParams(), np.random.default_rng([seed, condition]),
                           seed=seed)
        if not plan.success:
            print(f"  {planner} condition {condition}: {plan.status}")
            continue
        res = simulate_plan(plan, params, workspace=ws)
        rolled += bool(res.feasible)
        times.append(res.metrics["locomotion_time_s"])
        s = res.series
        dt = np.diff(s.time_s, prepend=s.time_s[0])
        nominal = [p.nominal_length_m for p in plan.polygons]
        centres = np.array([np.asarray(p.feet).mean(axis=0) for p in plan.polygons])
        path += float(np.linalg.norm(np.diff(centres, axis=0), axis=1).sum())
        for k in range(len(nominal) - 1):
            span = max(nominal[k], nominal[k + 1])
            lengths += span
            mine = s.step == k
            kind = step_kind(nominal[k], nominal[k + 1])
            per_kind[kind].append(float(dt[mine].sum()) / span)
            for code in np.unique(s.phase[mine]):
                phases[kind][PHASES[code]] += float(dt[mine & (s.phase == code)].sum()) / span
    n = max(len(times), 1)
    print(f"{planner}: mean locomotion time {np.mean(times):,.0f} s over {len(times)} plans, "
          f"{rolled} rolled without violation")
    print(f"  centre path {path / n:.1f} m per plan, sum of L^ {lengths / n:.1f} m per plan, "
          f"path per step and metre of L^ {path / max(lengths, 1e-12):.3f}")
    for kind in ("steady", "grow <=1.1", "grow >1.1", "shrink"):
        values = per_kind.get(kind)
        if not values:
            continue
        split = ", ".join(f"{name} {total / len(values):.2f}"
                          for name, total in phases[kind].items() if name != "start")
        print(f"  {kind:10s} {len(values):5d} steps: {np.mean(values):6.2f} s per step and "
              f"metre of L^ ({split})")


def study_split(folder: Path, reference: str) -> None:
    """The time split of a finished study (``--results``), from its rows and plan files."""
    from prtv_bench.plan import read_plan
    from prtv_bench.results.folder import load_results
    from prtv_bench.results.store import saved_plan_path

    runs = load_results(folder, allow_empty=False).runs
    ok = runs[runs["locomotion_feasible"].fillna(False).astype(bool)]
    rows, unsaved = [], 0
    for run in ok.itertuples():
        path = saved_plan_path(folder, run.plan_file)
        if path is None or not path.is_file():
            unsaved += 1            # save_plans: false, or the plan file was not written
            continue
        nominal = np.array([p.nominal_length_m for p in read_plan(path).polygons])
        rows.append((run.workspace, run.planner_label, float(run.locomotion_time_s),
                     float(run.path_length_m),
                     float(np.maximum(nominal[:-1], nominal[1:]).sum()),
                     float(np.minimum(nominal[:-1], nominal[1:]).sum())))
    if unsaved:
        print(f"({unsaved} feasible runs without a saved plan file left out)")
    header = (f"{'workspace':20s} {'planner':26s} {'runs':>4s} {'time s':>7s} {'path m':>6s} "
              f"{'sum L^ m':>8s} {'s/m of L^':>9s} {'sum smaller L^':>14s} {'bound s':>7s}")
    for workspace in sorted({r[0] for r in rows}):
        mine = [r for r in rows if r[0] == workspace]
        labels = list(dict.fromkeys(r[1] for r in mine))
        table = {label: np.array([r[2:] for r in mine if r[1] == label]) for label in labels}
        cost = {label: sel[:, 0].sum() / sel[:, 2].sum() for label, sel in table.items()}
        print(header)
        for label, sel in table.items():
            bound = (f"{sel[:, 3].mean() * cost[reference]:7,.0f}" if reference in cost
                     else "")
            print(f"{workspace:20s} {label:26s} {len(sel):4d} {sel[:, 0].mean():7,.0f} "
                  f"{sel[:, 1].mean():6.1f} {sel[:, 2].mean():8.1f} {cost[label]:9.2f} "
                  f"{sel[:, 3].mean():14.1f} {bound}")
        print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--conditions", type=int, nargs="+", default=[0, 2, 5, 9, 13, 17])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--planners", nargs="+", default=["prt-v", "prt"])
    ap.add_argument("--set", dest="sets", action="append", default=[],
                    metavar="NAME=VALUE", help="override a LocomotionParams field")
    ap.add_argument("--results", type=Path, help="split a finished study's time instead")
    ap.add_argument("--reference", default="PRT",
                    help="planner label whose time per metre of L^ the bound uses")
    args = ap.parse_args()
    if args.results is not None:
        from prtv_bench.errors import PrtvBenchError

        try:
            study_split(args.results, args.reference)
        except PrtvBenchError as err:
            raise SystemExit(f"error: {err} (--results wants the folder of a finished "
                             "`prtv-bench run` with simulate: true)") from None
        return
    params = LocomotionParams().with_overrides(parse_set_options(tuple(args.sets)),
                                               where="--set")
    for planner in args.planners:
        pace(planner, args.conditions, args.seed, params)


if __name__ == "__main__":
    main()
