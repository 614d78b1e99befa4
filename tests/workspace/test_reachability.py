"""The reachability check: sealed goals fail at once, and no solvable world is rejected."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from plan_checks import make_sealed_goal

from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace
from prtv_bench.workspace.loader import load_workspace
from prtv_bench.workspace.reachability import goal_reachable, reachability_radius_m

ROOT = Path(__file__).resolve().parents[2]
P = PlannerParams()
R = reachability_radius_m(P)


def wall_with_gap(gap: float) -> Workspace:
    """A wall across x = 10 with one gap of ``gap`` metres at y = 10."""
    return Workspace(name=f"gap{gap}", bounds=Bounds(0, 20, 0, 20), start=(3.0, 3.0),
                     goal=(17.0, 17.0),
                     obstacles=(Rectangle((9.8, 0.0), (10.2, 10.0 - gap / 2)),
                                Rectangle((9.8, 10.0 + gap / 2), (10.2, 20.0))))


def test_radius_is_half_the_clearance_of_the_smallest_robot():
    assert R == pytest.approx(0.5 * 0.1 * 0.2)
    small = P.replace(fixed_nominal_length_m=0.1, min_nominal_length_m=0.1)
    assert reachability_radius_m(small) == pytest.approx(0.005)


def test_a_sealed_goal_is_unreachable_and_every_planner_says_so_without_searching():
    ws = make_sealed_goal()
    verdict = goal_reachable(ws, R)
    assert not verdict.reachable and verdict.why == "start and goal in different free regions"
    for planner in ("prt", "prt-stopover", "prt-v", "prt-va"):
        plan = run_planner(ws, planner, P, np.random.default_rng(0), seed=0, time_limit_s=60)
        assert (plan.status, plan.reason) == ("failed", "goal unreachable")
        assert plan.iterations == 0                 # no search was started
        assert "reachability" in plan.stage_times_s


def test_the_check_is_one_switch_away():
    ws = make_sealed_goal()
    off = P.replace(check_reachability=False)
    plan = run_planner(ws, "prt-v", off, np.random.default_rng(0), seed=0, time_limit_s=60)
    assert plan.reason == "no roadmap path"


@pytest.mark.parametrize("gap", [0.03, 0.3, 1.0])
def test_any_gap_wider_than_the_grown_obstacles_counts_as_a_way(gap):
    assert goal_reachable(wall_with_gap(gap), R).reachable


def test_a_gap_closed_by_the_grown_obstacles_is_not_a_way():
    assert not goal_reachable(wall_with_gap(0.015), R).reachable


def test_goal_inside_an_island_of_circles_is_unreachable():
    ring = tuple(Circle((10 + 2.0 * np.cos(a), 10 + 2.0 * np.sin(a)), 0.4)
                 for a in np.linspace(0, 2 * np.pi, 24, endpoint=False))
    ws = Workspace(name="island", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                   goal=(10.0, 10.0), obstacles=ring)
    assert not goal_reachable(ws, R).reachable


def test_every_shipped_world_is_reachable():
    for path in sorted((ROOT / "workspaces").glob("*.yaml")):
        conditions = range(20) if "random" in path.name else [None]
        for c in conditions:
            ws = load_workspace(path, condition=c)
            assert goal_reachable(ws, R).reachable, (path.name, c)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_never_unreachable_when_a_planner_solves_it(seed):
    """Random dense circle worlds: whenever prt-va or PRT finds a plan, the check agreed."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 40))
    centres = rng.uniform([3, 3], [17, 17], size=(n, 2))
    radii = rng.uniform(0.3, 1.6, size=n)
    keep = (np.linalg.norm(centres - [2, 2], axis=1) > radii + 1.0) & \
        (np.linalg.norm(centres - [18, 18], axis=1) > radii + 1.0)
    ws = Workspace(name="dense", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                   goal=(18.0, 18.0),
                   obstacles=tuple(Circle(tuple(c), float(r))
                                   for c, r in zip(centres[keep], radii[keep], strict=True)))
    off = P.replace(check_reachability=False)
    solved = any(run_planner(ws, name, off, np.random.default_rng(seed), seed=seed,
                             time_limit_s=10).success for name in ("prt-va", "prt"))
    if solved:
        assert goal_reachable(ws, R).reachable
