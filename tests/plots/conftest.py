"""Fixtures of the figure and report tests: a small strip world, a truss plan and an OMPL
disk-robot plan in it, their locomotion, and a results folder written by the results
layer itself (``write_results_folder``) with plan files, so that the figures are drawn the
way a batch draws them: from ``plans/``."""

from __future__ import annotations

import numpy as np
import pytest

from prtv_bench.locomotion import LocomotionParams, simulate_plan
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.peers.ompl.plan import OmplPlan
from prtv_bench.plan import Stopover, write_plan
from prtv_bench.results.folder import write_results_folder
from prtv_bench.results.meta import Meta
from prtv_bench.workspace.loader import workspace_from_spec

SPEC = {"name": "strip", "bounds": {"x": [-2, 10], "y": [-3, 3]}, "start": [0, 0],
        "goal": [4.4, 0], "obstacles": [{"type": "circle", "center": [2.0, 2.3],
                                         "radius": 0.5}]}
GOAL = np.array(SPEC["goal"], dtype=float)


def truss_plan(condition: int | None = 3, seed: int | None = 7, planner: str = "prt-v"):
    """Five 1.25 m polygons along x, two stopovers, the last one on the goal."""
    plan = make_plan(strip([1.25] * 5), workspace_spec=SPEC, planner=planner)
    plan.workspace, plan.condition, plan.seed = "strip", condition, seed
    plan.stopovers = [Stopover(np.array([2.0, 0.0]), 1.25), Stopover(GOAL.copy(), 1.25)]
    plan.voronoi_path = np.array([[0.0, 0.0], [2.0, 0.0], GOAL])
    return plan


def ompl_plan(condition: int | None = 3, seed: int | None = 7) -> OmplPlan:
    base = truss_plan(condition, seed, planner="ompl-rrtconnect")
    values = {k: getattr(base, k) for k in ("planner", "workspace", "seed", "success",
                                             "status", "plan_time_s", "workspace_spec",
                                             "parameters", "condition")}
    return OmplPlan(**values, waypoints=np.array([[0.0, 0.0], [1.5, -1.0], [3.0, -0.5],
                                                  GOAL]), disk_radius_m=0.1355)


@pytest.fixture
def workspace():
    return workspace_from_spec(SPEC, source="test")


@pytest.fixture(scope="session")
def feasible_result():
    plan = truss_plan()
    return simulate_plan(plan, LocomotionParams(), workspace_from_spec(SPEC, source="t"))


@pytest.fixture(scope="session")
def infeasible_result():
    """Members capped at 1.5 m: the 1.25 m polygons cannot be rolled (member_length)."""
    plan = truss_plan()
    return simulate_plan(plan, LocomotionParams().with_overrides(
        {"max_member_length_m": 1.5}, where="test"), workspace_from_spec(SPEC, source="t"))


def build_folder(out, *, sweep: bool = False, figures: bool = True):
    """A results folder of prt-v and ompl-rrtconnect on the strip world (conditions 0, 1,
    seeds 0, 1; a sweep: two alpha values), every run solved and its plan saved; the
    first prt-v run infeasible to roll."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "plans").mkdir()
    rows = []
    grid = ["alpha=0.3", "alpha=0.5"] if sweep else [""]
    for gp in grid:
        for name, label, base in (("prt-v", "PRT-V", "prt-v"),
                                  ("ompl-rrtconnect", "OMPL RRT-Connect", "ompl-rrtconnect")):
            for cond in (0, 1):
                for seed in (0, 1):
                    ompl = name.startswith("ompl")
                    plan = ompl_plan(cond, seed) if ompl else truss_plan(cond, seed)
                    rid = f"{name}|strip|c{cond}|s{seed}" + (f"|{gp}" if gp else "")
                    rel = f"plans/{name}_strip_c{cond}_s{seed}{'_' + gp if gp else ''}.json"
                    write_plan(plan, out / rel)
                    first = not ompl and cond == 0 and seed == 0
                    rows.append({
                        "run_id": rid, "run_index": len(rows), "planner": name,
                        "planner_label": label, "planner_base": base, "workspace": "strip",
                        "condition": cond, "seed": seed, "grid_point": gp,
                        "status": "solved", "success": True,
                        "plan_time_s": 0.05 + 0.01 * len(rows), "steps": plan.steps,
                        "path_length_m": plan.path_length_m, "plan_file": rel,
                        "time_limit_s": 10.0,
                        "locomotion_feasible": None if ompl else not first,
                        "locomotion_violated": "member_length:12" if first else "",
                        "locomotion_time_s": None if ompl else 100.0,
                    })
    meta = Meta(config={"name": "strip-study", "time_limit_s": 10.0}, time_limit_s=10.0,
                status="complete")
    write_results_folder(out, rows, meta, figures=figures)
    return out


@pytest.fixture
def results_folder(tmp_path):
    return build_folder(tmp_path / "results")
