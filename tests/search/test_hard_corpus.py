"""Every planner on the hard corpus (workspaces/hard): plan invariants, reachability agrees.

CI runs instance 0 of every family; ``pytest -m slow`` runs all twelve of configs/hard.yaml.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from plan_checks import assert_valid_plan

from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.workspace.loader import load_workspace
from prtv_bench.workspace.reachability import goal_reachable, reachability_radius_m

HARD = Path(__file__).resolve().parents[2] / "workspaces" / "hard"
FAMILIES = sorted(p.stem for p in HARD.glob("*.yaml"))
PLANNERS = ("prt", "prt-stopover", "prt-v", "prt-va")
P = PlannerParams()
#: the fixed-size planners may search long in slaloms and mazes: a short limit keeps CI fast
LIMIT_S = {"prt": 8.0, "prt-stopover": 8.0, "prt-v": 30.0, "prt-va": 30.0}


def _check(family: str, condition: int) -> None:
    ws = load_workspace(HARD / f"{family}.yaml", condition=condition)
    reachable = goal_reachable(ws, reachability_radius_m(P)).reachable
    for planner in PLANNERS:
        plan = run_planner(ws, planner, P, np.random.default_rng([condition]), seed=0,
                           time_limit_s=LIMIT_S[planner])
        if plan.success:
            assert reachable, f"{family} {condition}: {planner} solved an 'unreachable' world"
            assert_valid_plan(plan, ws, P)
        elif not reachable:
            assert plan.reason == "goal unreachable", (planner, plan.reason)


def test_the_corpus_has_every_family_the_study_needs():
    assert set(FAMILIES) >= {"pocket_start", "pocket_goal", "slalom", "maze", "forest",
                             "keyhole", "pebble", "sealed_goal"}


@pytest.mark.parametrize("family", FAMILIES)
def test_instance_0_of_every_family(family):
    _check(family, 0)


def test_sealed_goals_are_unreachable_and_the_others_reachable():
    for family in FAMILIES:
        for c in range(12):
            ws = load_workspace(HARD / f"{family}.yaml", condition=c)
            verdict = goal_reachable(ws, reachability_radius_m(P))
            assert verdict.reachable == (family != "sealed_goal"), (family, c)


def test_prt_va_on_a_slalom_is_the_same_plan_for_the_same_seed():
    ws = load_workspace(HARD / "slalom.yaml", condition=1)
    a, b = (run_planner(ws, "prt-va", P, np.random.default_rng(3), seed=3) for _ in range(2))
    assert a.success
    assert [p.feet.tolist() for p in a.polygons] == [p.feet.tolist() for p in b.polygons]


@pytest.mark.slow
@pytest.mark.parametrize("condition", range(1, 12))
@pytest.mark.parametrize("family", FAMILIES)
def test_every_instance_of_the_corpus(family, condition):
    _check(family, condition)
