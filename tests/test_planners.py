"""run_planner end to end: every plan of every planner passes the docs/formats.md §4 invariants,
PRT-V changes size with the environment, runs are reproducible, deadlines hold."""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np
import pytest
from plan_checks import (
    SHIPPED_WORKSPACES,
    assert_valid_plan,
    comparable,
    make_narrow_passage,
    make_ws1_like,
)

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.planners import PAPER_PLANNERS, planner_names, run_planner
from prtv_bench.search.prtv import executable_limits

PLANNERS = ["prt", "prt-stopover", "prt-v"]
P = PlannerParams()
#: the largest nominal length PRT-V plans with (executable_steps: what the member limit allows)
L_MAX = executable_limits(P)[1].max_nominal_length_m


def plan_with(ws, planner, seed=1, params=P, time_limit_s=60.0):
    return run_planner(ws, planner, params, np.random.default_rng(seed), seed=seed,
                       time_limit_s=time_limit_s)


def test_paper_planners_are_registered():
    assert set(PLANNERS) <= set(planner_names())
    assert set(PAPER_PLANNERS) == set(PLANNERS)


def test_unknown_planner_is_a_config_error(empty_world):
    with pytest.raises(ConfigError, match="unknown planner 'rrt'"):
        plan_with(empty_world, "rrt")


# ---------------------------------------------------------------- validity everywhere
@pytest.mark.parametrize("condition", [0, 1, 3])
@pytest.mark.parametrize("planner", PLANNERS)
def test_ws1_like_plans_are_valid(planner, condition):
    ws = make_ws1_like(condition)
    plan = plan_with(ws, planner, seed=5)
    assert_valid_plan(plan, ws, P)
    assert plan.condition == condition
    assert plan.workspace_spec == ws.to_spec()
    assert plan.parameters == P.to_dict()
    assert plan.seed == 5
    # the initial polygon: 1.25 m for PRT-V, the fixed 0.2 m otherwise, one vertex pointing
    # at the first stopover (the goal for plain PRT)
    first = plan.polygons[0]
    want = P.initial_nominal_length_m if planner == "prt-v" else P.fixed_nominal_length_m
    assert first.nominal_length_m == want
    aim = plan.stopovers[0].point if plan.stopovers else np.array(ws.goal)
    u = (aim - np.array(ws.start)) / np.linalg.norm(aim - np.array(ws.start))
    tips = [(f - first.center) / np.linalg.norm(f - first.center) for f in first.feet]
    assert max(float(t @ u) for t in tips) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("world", ["empty_world", "few_circles_world", "corridor_world",
                                   "big_obstacle_world"])
@pytest.mark.parametrize("planner", PLANNERS)
def test_small_world_plans_are_valid(planner, world, request):
    ws = request.getfixturevalue(world)
    assert_valid_plan(plan_with(ws, planner), ws, P)


# (file, planner) -> planner seed. The search time has a long tail (Table I: std about the
# mean), so each pair uses a seed whose search takes well under a second, to keep the suite
# fast; the Table I study covers the tail.
SHIPPED = {
    ("ws1_random_circles.yaml", "prt"): 5, ("ws1_random_circles.yaml", "prt-stopover"): 1,
    ("ws1_random_circles.yaml", "prt-v"): 1,
    ("ws2_zigzag.yaml", "prt"): 1, ("ws2_zigzag.yaml", "prt-stopover"): 1,
    ("ws2_zigzag.yaml", "prt-v"): 1,
    ("ws3_two_passages.yaml", "prt"): 5, ("ws3_two_passages.yaml", "prt-stopover"): 4,
    ("ws3_two_passages.yaml", "prt-v"): 1,
}


def load_shipped(name: str, condition=None):
    path = SHIPPED_WORKSPACES / name
    if not path.exists():
        pytest.skip(f"shipped workspace {path} not there yet")
    from prtv_bench.workspace.loader import load_workspace

    return load_workspace(path, condition=condition)


@pytest.mark.parametrize("name, planner", list(SHIPPED))
def test_shipped_workspace_plans_are_valid(name, planner):
    ws = load_shipped(name)
    plan = plan_with(ws, planner, seed=SHIPPED[name, planner])
    assert_valid_plan(plan, ws, P)


def test_shipped_ws1_conditions_are_different_valid_worlds():
    worlds = [load_shipped("ws1_random_circles.yaml", condition=c) for c in (0, 1)]
    assert worlds[0].obstacles != worlds[1].obstacles
    for ws in worlds:
        assert len(ws.obstacles) == 40
        assert_valid_plan(plan_with(ws, "prt-v", seed=1), ws, P)


# ---------------------------------------------------------------- PRT-V changes size
def test_prtv_shrinks_in_a_narrow_passage_and_grows_in_open_space():
    ws = make_narrow_passage()
    plan = plan_with(ws, "prt-v")
    assert_valid_plan(plan, ws, P)
    L = plan.nominal_lengths
    centres = np.array([p.center for p in plan.polygons])
    in_passage = (centres[:, 0] > 19.0) & (centres[:, 0] < 21.0)
    assert in_passage.any()
    assert L[in_passage].max() < 1.0                      # small enough for the 1 m gap
    assert L.max() == pytest.approx(L_MAX, rel=1e-9)      # full size in open space
    big = L > L_MAX - 1e-9
    # the full-size polygons are in open ground, far from the wall
    assert (np.abs(centres[big, 0] - 20.0) > 3.0).all()
    # the passage's stopover asks for eq. (5) of its 0.5 m clearance: 0.5·√3·0.5 = 0.433
    assert min(s.desired_nominal_length_m for s in plan.stopovers) == pytest.approx(
        0.4330127, rel=1e-6)


def test_prtv_starts_smaller_when_the_start_is_tighter_than_1_25_m():
    # start in a 1.2 m wide corridor (d_min 0.6 m): a 1.25 m triangle (height 1.08 m plus
    # margins) cannot stand there; PRT-V starts at eq. (5) of the start, 0.5·√3·0.6 = 0.5196
    from prtv_bench.workspace import Bounds, Rectangle, Workspace

    ws = Workspace(name="tight_start", bounds=Bounds(0, 20, 0, 10), start=(2.0, 5.0),
                   goal=(18.0, 5.0), obstacles=(Rectangle((0.0, 5.6), (10.0, 10.0)),
                                                Rectangle((0.0, 0.0), (10.0, 4.4))))
    plan = plan_with(ws, "prt-v", seed=0)
    assert_valid_plan(plan, ws, P)
    assert plan.polygons[0].nominal_length_m == pytest.approx(0.5196152423, rel=1e-9)
    assert plan.nominal_lengths.max() == pytest.approx(L_MAX)   # grows once out of it


def test_fixed_size_planners_cannot_change_size_through_the_passage():
    ws = make_narrow_passage()
    for planner in ("prt", "prt-stopover"):
        plan = plan_with(ws, planner)
        assert_valid_plan(plan, ws, P)
        assert set(plan.nominal_lengths.tolist()) == {0.2}


def test_prtv_repeats_shrink_and_grow_on_two_passages():
    ws = load_shipped("ws3_two_passages.yaml")
    plan = plan_with(ws, "prt-v", seed=1)
    assert_valid_plan(plan, ws, P)
    small = (plan.nominal_lengths < 1.0).astype(int)
    dips = int(np.sum(np.diff(small) == 1)) + int(small[0])
    assert dips == 2, "expected two separate shrink phases, one per passage"
    first_dip_end = int(np.flatnonzero(np.diff(small) == -1)[0])
    second_dip = int(np.flatnonzero(np.diff(small) == 1)[-1])
    # between the passages it grows back close to full size (the gait's growth limit
    # shrinks near L̂_max, so the 20 m between them do not quite reach it)
    assert plan.nominal_lengths[first_dip_end:second_dip].max() >= 0.95 * L_MAX


def test_prtv_needs_far_fewer_steps_than_prt():
    # Table I: total steps 548.9 (PRT) vs 91.0 (PRT-V)
    for condition in (1, 3):
        ws = make_ws1_like(condition)
        prt, prtv = plan_with(ws, "prt", seed=5), plan_with(ws, "prt-v", seed=5)
        assert prt.success and prtv.success
        assert prtv.steps < 0.5 * prt.steps


def test_parameters_change_the_plan(few_circles_world):
    ws = few_circles_world
    small = P.replace(max_nominal_length_m=1.5)
    plan = plan_with(ws, "prt-v", params=small)
    assert_valid_plan(plan, ws, small)
    assert plan.nominal_lengths.max() <= 1.5 + 1e-12
    fixed = P.replace(fixed_nominal_length_m=0.35)
    plan = plan_with(ws, "prt", params=fixed)
    assert_valid_plan(plan, ws, fixed)
    assert plan.parameters["fixed_nominal_length_m"] == 0.35


def test_no_numpy_warnings_on_an_empty_world(empty_world):
    # an obstacle-free world has d_min = inf everywhere; planning it must stay quiet
    # (a RuntimeWarning reaches the user's terminal through `prtv-bench plan`)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        plan = plan_with(empty_world, "prt-v")
    assert_valid_plan(plan, empty_world, P)


# ---------------------------------------------------------------- reproducibility
@pytest.mark.parametrize("planner", PLANNERS)
def test_same_seed_gives_identical_plan(planner):
    ws = make_ws1_like(1)
    a = plan_with(ws, planner, seed=3).to_dict()
    b = plan_with(make_ws1_like(1), planner, seed=3).to_dict()
    assert comparable(a) == comparable(b)
    assert a["polygons"] == b["polygons"]


@pytest.mark.parametrize("planner", PLANNERS)
def test_different_seeds_give_different_plans(planner):
    ws = make_ws1_like(1)
    a, b = plan_with(ws, planner, seed=3), plan_with(ws, planner, seed=4)
    assert a.success and b.success
    assert a.to_dict()["polygons"] != b.to_dict()["polygons"]
    # the roadmap is deterministic: same stopovers whatever the seed
    assert a.to_dict()["stopovers"] == b.to_dict()["stopovers"]


def test_global_numpy_seed_does_not_matter(few_circles_world):
    np.random.seed(1)  # noqa: NPY002 - the legacy global state is what must not matter
    a = plan_with(few_circles_world, "prt-v", seed=3).to_dict()
    np.random.seed(2)  # noqa: NPY002
    b = plan_with(few_circles_world, "prt-v", seed=3).to_dict()
    assert comparable(a) == comparable(b)


# ---------------------------------------------------------------- deadlines
def test_time_limit_on_a_hard_world_returns_timeout_promptly():
    ws = make_ws1_like(0)
    hard = P.replace(fixed_nominal_length_m=0.05)
    t0 = time.perf_counter()
    plan = plan_with(ws, "prt", params=hard, time_limit_s=0.2)
    elapsed = time.perf_counter() - t0
    assert plan.status == "timeout"
    assert plan.success is False and plan.polygons == []
    assert elapsed < 1.2
    assert 0.2 <= plan.plan_time_s < 1.2
    assert plan.to_dict()["status"] == "timeout"


def test_time_limit_during_roadmap_returns_timeout():
    ws = make_ws1_like(0)
    t0 = time.perf_counter()
    plan = plan_with(ws, "prt-v", time_limit_s=1e-6)
    assert time.perf_counter() - t0 < 1.2
    assert plan.status == "timeout" and plan.success is False


def test_iteration_budget_failure_is_a_failed_plan():
    ws = make_ws1_like(0)
    tight = P.replace(fixed_nominal_length_m=0.05, max_total_iterations=300)
    plan = plan_with(ws, "prt", params=tight)
    assert plan.status == "failed"
    assert plan.reason == "iteration budget"
    assert plan.success is False and plan.polygons == []


def test_goal_inside_the_initial_polygon_is_a_one_polygon_plan():
    from prtv_bench.workspace import Bounds, Circle, Workspace

    ws = Workspace(name="near", bounds=Bounds(0, 10, 0, 10), start=(5.0, 5.0), goal=(5.1, 5.0),
                   obstacles=(Circle((8.0, 8.0), 1.0),))
    for planner in PLANNERS:
        plan = plan_with(ws, planner)
        assert_valid_plan(plan, ws, P)
        assert plan.steps == 1


# Short segment limits on workspace 3 make segments run out of iterations, so the search
# resets and steps back to earlier stopovers (Sec. III-C, last paragraph).
SHORT_SEGMENTS = dict(max_iterations_per_length=1.0, max_resets=1, max_backtracks=10)


def test_plan_found_after_backtracking_is_valid():
    ws = load_shipped("ws3_two_passages.yaml")
    # 240 iterations: short enough to force resets and backtracks on this world (with the
    # executable step limits a passage takes more steps than the paper's band allows)
    params = P.replace(max_iterations_min=240, **SHORT_SEGMENTS)
    plan = plan_with(ws, "prt-v", seed=2, params=params)
    assert plan.backtracks > 0 and plan.resets > 0
    assert_valid_plan(plan, ws, params)


def test_backtrack_limit_is_a_failed_plan():
    ws = load_shipped("ws3_two_passages.yaml")
    # the paper's first-segment loop (retry it rather than restart it smaller), so the
    # search gets past the start and steps back from later segments
    params = P.replace(max_iterations_min=100, first_segment_restarts=False,
                       **SHORT_SEGMENTS)
    plan = plan_with(ws, "prt-v", seed=1, params=params)
    assert plan.status == "failed" and plan.reason == "backtrack limit"
    assert plan.backtracks == params.max_backtracks + 1
    assert plan.success is False and plan.polygons == []


# ---------------------------------------------------------------- the checks themselves
def test_plan_checks_catch_broken_plans(few_circles_world):
    """assert_valid_plan is what every test above relies on: it must reject bad plans."""
    from prtv_bench.plan import SupportPolygon

    ws = few_circles_world
    good = plan_with(ws, "prt-v")
    assert_valid_plan(good, ws, P)

    def broken(mutate):
        plan = dataclasses.replace(good, polygons=list(good.polygons),
                                   stopovers=list(good.stopovers))
        mutate(plan)
        with pytest.raises(AssertionError):
            assert_valid_plan(plan, ws, P)

    def nudge_shared_foot(plan):      # 1 ulp off: no longer bit-identical
        feet = plan.polygons[3].feet.copy()
        feet[0, 0] = np.nextafter(feet[0, 0], np.inf)
        plan.polygons[3] = SupportPolygon(feet, plan.polygons[3].nominal_length_m)

    def jump_length(plan):
        p = plan.polygons[5]
        plan.polygons[5] = SupportPolygon(p.feet, p.nominal_length_m * 1.3)

    def into_obstacle(plan):
        c = np.array(ws.obstacles[1].center)
        plan.polygons.insert(4, SupportPolygon(c + [[0, 0], [0.5, 0], [0, 0.5]], 0.5))

    def out_of_bounds(plan):
        p = plan.polygons[1]
        plan.polygons[1] = SupportPolygon(p.feet - [10.0, 0.0], p.nominal_length_m)

    def drop_last(plan):
        plan.polygons.pop()

    def wrong_stopover_length(plan):
        s = plan.stopovers[0]
        plan.stopovers[0] = dataclasses.replace(
            s, desired_nominal_length_m=s.desired_nominal_length_m * 0.9)

    for mutate in (nudge_shared_foot, jump_length, into_obstacle, out_of_bounds, drop_last,
                   wrong_stopover_length):
        broken(mutate)


@pytest.mark.parametrize("planner", sorted(PAPER_PLANNERS))
def test_a_start_in_the_corner_fails_saying_the_polygon_leaves_the_bounds(planner):
    from prtv_bench.workspace import Bounds, Workspace

    ws = Workspace("corner", Bounds(0, 10, 0, 10), (0.0, 0.0), (8.0, 8.0))
    plan = run_planner(ws, planner, PlannerParams(), np.random.default_rng(0),
                       time_limit_s=2)
    assert plan.status == "failed"
    assert plan.reason == "initial polygon leaves the bounds"
