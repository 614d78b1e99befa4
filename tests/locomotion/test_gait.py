"""The keyframe gait enforces the robot's limits (executable plans)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prtv_bench.locomotion import LocomotionParams, simulate_plan
from prtv_bench.locomotion.rolling import roll
from prtv_bench.locomotion.step_limits import step_limits
from prtv_bench.locomotion.synthetic import equilateral, make_plan, strip
from prtv_bench.locomotion.truss import member_lengths
from prtv_bench.plan import SupportPolygon
from prtv_bench.search.polygons import distort_foot

DEFAULTS = LocomotionParams()
LIMITS = step_limits()


def _violated(result) -> set[str]:
    return {name for name, count in result.violations.items() if count}


def planner_strip(lengths, objectives, distortion=0.12, inward=0.03):
    """Polygons as the planner makes them with ``executable_steps``: each new foot is the
    apex on the edge that advances most along +x, distorted toward an objective point into
    the region the planner allows (sideways, at most ``inward``·L̂ inward, never out)."""
    feet = equilateral((0.0, 0.0), lengths[0])
    polygons = [SupportPolygon(feet, float(lengths[0]))]
    entry = None
    for length, obj in zip(lengths[1:], objectives, strict=False):
        best = None
        for e in ((0, 1), (1, 2), (2, 0)):
            if entry is not None and set(e) == entry:
                continue
            p1, p2, third = feet[e[0]], feet[e[1]], feet[3 - e[0] - e[1]]
            mid = 0.5 * (p1 + p2)
            d = p2 - p1
            n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
            if (mid - third) @ n < 0:
                n = -n
            half = 0.5 * np.linalg.norm(d)
            apex = mid + math.sqrt(length ** 2 - half ** 2) * n
            if best is None or apex[0] > best[0][0]:
                best = (apex, e, n)
        apex, e, n = best
        foot = distort_foot(apex, apex + np.asarray(obj) * length, distortion * length, n,
                            inward * length)
        feet = np.array([feet[e[0]], feet[e[1]], foot])
        entry = {0, 1}
        polygons.append(SupportPolygon(feet, float(length)))
    return polygons


# ------------------------------------------------------------------ limits enforced
def test_a_245_m_strip_the_old_gait_overstretches_rolls_cleanly():
    plan = make_plan(strip([2.45] * 6))
    old = simulate_plan(plan, LocomotionParams(gait="shape_pull"))
    assert "member_length" in _violated(old)         # the shape pull stretches to ~1.6·L̂
    new = simulate_plan(plan)
    assert new.feasible, new.violations
    assert new.metrics["longest_member_m"] <= DEFAULTS.max_member_length_m
    assert new.metrics["infeasible_steps"] == []


def test_obstacle_beside_the_strip_is_avoided_by_the_new_gait_only():
    """An obstacle 0.12·L̂ from the polygons: the regular octahedron's top face shadow
    (0.29·L̂ past the support edges) crosses it, the keyframe gait's shadows do not."""
    from prtv_bench.workspace import Bounds, Circle, Workspace

    length = 1.0
    polygons = strip([length] * 8, start=(5.0, 5.0))
    feet = np.vstack([p.feet for p in polygons])
    top = feet[:, 1].max()
    radius = 1.0
    centre = (float(feet[:, 0].mean()), float(top + 0.12 * length + radius))
    ws = Workspace(name="beside", bounds=Bounds(0, 20, 0, 20), start=(5.0, 5.0),
                   goal=(15.0, 5.0), obstacles=(Circle(center=centre, radius_m=radius),))
    plan = make_plan(polygons, workspace_spec=ws.to_spec())
    old = simulate_plan(plan, LocomotionParams(gait="shape_pull"), workspace=ws)
    assert "obstacle" in _violated(old)
    new = simulate_plan(plan, workspace=ws)
    assert new.feasible, new.violations
    assert new.metrics["min_obstacle_clearance_m"] > 0.0


def test_growth_by_1_5_at_the_member_limit_is_reported_infeasible_at_that_step():
    plan = make_plan(strip([2.2, 2.2, 3.3, 3.3]))
    res = simulate_plan(plan)
    assert not res.feasible
    steps = res.metrics["infeasible_steps"]
    assert steps, "the infeasible step is named"
    assert steps[0]["step"] == 1                     # polygon 1 -> 2 is the ×1.5 step
    assert "member_length" in steps[0]["constraints"]
    assert "member_length" in _violated(res)
    assert res.summary["member_length"]["first_step"] == 1


def test_the_fastest_member_runs_at_the_speed_limit():
    res = simulate_plan(make_plan(strip([1.25] * 5)))
    lengths = res.series.member_lengths_m
    rates = np.abs(np.diff(lengths, axis=0)).max(axis=1) / np.diff(res.series.time_s)
    moving = rates > 0
    v = DEFAULTS.max_member_speed_m_s
    assert rates.max() <= v * (1 + 1e-9)
    assert np.allclose(rates[moving], DEFAULTS.pace_fraction * v, rtol=1e-6)


def test_ground_nodes_never_move_and_landings_are_exact():
    plan = make_plan(strip([1.0, 1.05, 1.1, 1.1, 1.05]))
    traj = roll(plan.polygons, DEFAULTS)
    for t in range(1, len(traj.time_s)):
        still = traj.ground[t] & traj.ground[t - 1]
        np.testing.assert_array_equal(traj.poses[t, still], traj.poses[t - 1, still])
        assert (traj.poses[t, traj.ground[t], 2] == 0.0).all()
    # every planned foot is stood on exactly
    for poly in plan.polygons:
        on = [np.any(np.all(traj.poses[traj.ground[:, n], n, :2] == f, axis=1))
              for f in poly.feet for n in range(6)]
        assert sum(on) >= 3


def test_old_gait_stays_available_and_documented_default_is_keyframe():
    assert DEFAULTS.gait == "keyframe"
    res = simulate_plan(make_plan(strip([1.25] * 3)), LocomotionParams(gait="shape_pull"))
    assert res.metrics["gait"] == "shape_pull"


# ------------------------------------------------------------------ random rollable steps
@st.composite
def rollable_strips(draw):
    """3 steps from a size in [0.3, 2.2] m, each ratio inside the derived band at its
    size, new feet anywhere the planner may put them."""
    length = draw(st.floats(0.3, 2.2))
    lengths = [length]
    for _ in range(3):
        lo, hi = LIMITS.min_ratio(lengths[-1]), LIMITS.max_ratio(lengths[-1])
        lengths.append(lengths[-1] * draw(st.floats(lo, hi)))
    objectives = [(draw(st.floats(-1, 1)), draw(st.floats(-1, 1))) for _ in range(3)]
    return lengths, objectives


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(rollable_strips())
def test_random_steps_inside_the_derived_band_roll_without_violation(case):
    lengths, objectives = case
    res = simulate_plan(make_plan(planner_strip(lengths, objectives)))
    assert res.feasible, (lengths, res.violations, res.metrics["infeasible_steps"])


# ------------------------------------------------------------------ derived limits
def test_derived_limits_follow_the_member_limit():
    assert LIMITS.shrink_ratio < 1.0 < LIMITS.growth_ratio
    assert LIMITS.max_nominal_length_m * LIMITS.stretch_at(1.0) <= LIMITS.max_member_m + 1e-9
    # the bigger the truss, the smaller the size change it may make
    assert LIMITS.max_ratio(2.3) < LIMITS.max_ratio(1.0)
    assert LIMITS.min_ratio(2.45) >= LIMITS.min_ratio(1.0)
    # a longer member limit allows a larger truss
    longer = step_limits(DEFAULTS.replace(max_member_length_m=4.5))
    assert longer.max_nominal_length_m > LIMITS.max_nominal_length_m


def test_steady_step_at_the_derived_maximum_size_rolls():
    top = LIMITS.max_nominal_length_m * 0.999
    res = simulate_plan(make_plan(planner_strip([top] * 5, [(0.0, 1.0), (0.0, -1.0)] * 2)))
    assert res.feasible, (res.violations, res.metrics["infeasible_steps"])
    assert res.metrics["longest_member_m"] <= DEFAULTS.max_member_length_m


@pytest.mark.slow
def test_shipped_default_table_asks_no_more_than_the_gait_rolls():
    """The planner's guarantee: every ratio of the shipped band rolls with the gait as it is
    now, and needs no longer members than the table says (a gait change that rolls less
    must regenerate the table; one that rolls more may keep it, and plans stay the same)."""
    from prtv_bench.locomotion.step_limits import DEFAULT_TABLE, derive_step_limits

    fresh = derive_step_limits()
    assert fresh.shrink_ratio <= DEFAULT_TABLE.shrink_ratio
    assert fresh.growth_ratio >= DEFAULT_TABLE.growth_ratio
    assert fresh.max_member_m == pytest.approx(DEFAULT_TABLE.max_member_m)
    needed = dict(fresh.stretch)
    for ratio, stretch in DEFAULT_TABLE.stretch:
        assert needed[ratio] <= stretch + 1e-3, (ratio, needed[ratio], stretch)


def test_keyframe_poses_stay_short_at_touchdown():
    """The touchdown pose of a steady step needs far less than the shape-pull gait's
    1.5-1.8·L̂ (docs/locomotion.md measures ~1.22-1.28·L̂ for an ideal pose)."""
    plan = make_plan(strip([1.0] * 4))
    traj = roll(plan.polygons, DEFAULTS)
    assert member_lengths(traj.poses).max() <= 1.35


# ------------------------------------------------------------------ cheap repairs
def test_small_truss_rolls_over_its_feet_on_arches_not_solved_via_poses():
    """At the fixed 0.2 m of PRT the minimum member length is half of L̂: a top node moving
    straight past a foot dips below it. The gait raises the node on the way (an arch)
    instead of solving via poses, and the plan rolls cleanly."""
    polygons = planner_strip([0.2] * 40, [(1.0, 0.4 * (-1) ** k) for k in range(39)],
                             distortion=0.12)
    res = simulate_plan(make_plan(polygons))
    assert res.feasible, res.violations
    assert res.metrics["shortest_member_m"] >= DEFAULTS.min_member_length_m
    assert res.metrics["arched_moves"] > 0
    assert res.metrics["repairs"] <= 2


def test_steps_without_an_admissible_pose_are_not_repaired():
    """A ×1.5 growth has no touchdown pose: the gait names the step and moves on rather
    than searching for via poses that cannot exist (most of the cost of such plans)."""
    plan = make_plan(strip([2.2, 2.2, 3.3, 3.3, 3.3]))
    res = simulate_plan(plan)
    bad = {s["step"] for s in res.metrics["infeasible_steps"]}
    assert 1 in bad
    assert res.metrics["repairs"] <= 2 * len(bad)


def _stand_keyframe():
    """(problem(fraction), feet, the top nodes' guess) of a stand keyframe on the first
    polygon of a 1 m strip: the three top nodes free, x_C with the 0.09 margin, shadows in
    the polygon grown by 30 %; ``problem(None)`` has the solver's tightened limits."""
    from prtv_bench.locomotion.keyframes import KeyframeProblem, Limits, halfplanes
    from prtv_bench.locomotion.rolling import _node_weights

    poly = strip([1.0, 1.0])
    feet = np.asarray(poly[0].feet)
    base = np.zeros((6, 3))
    base[:3, :2] = feet
    weights = _node_weights(poly, DEFAULTS)
    region = halfplanes(np.vstack([feet, feet.mean(axis=0) + 0.3 * (feet - feet.mean(0))]))
    support = halfplanes(feet)

    def problem(fraction):
        return KeyframeProblem(base, [3, 4, 5], weights,
                               Limits.from_params(DEFAULTS, 1.0, 0.09, fraction), support,
                               region, 1.0, 1.0)

    guess = base.copy()
    guess[3:] = [[0.5, 0.3, 0.8], [0.2, 0.6, 0.8], [0.8, 0.6, 0.8]]
    return problem, feet, guess


def test_a_template_pushed_just_past_a_margin_is_projected_back():
    from prtv_bench.locomotion.keyframes import solve_keyframe

    problem, feet, guess = _stand_keyframe()
    tight, true, accept = problem(None), problem(0.0), problem(0.01)
    first = solve_keyframe(tight, [guess], true, accept)
    assert first.feasible
    # slide the top nodes toward an edge until x_C is just past its margin
    toward = 0.5 * (feet[0] + feet[1]) - feet.mean(axis=0)
    toward /= np.linalg.norm(toward)
    for shift in np.arange(0.01, 0.5, 0.01):
        nudged = first.pose.copy()
        nudged[3:, :2] += shift * toward
        if accept.values(nudged[None])[0].min() < 0:         # not taken as it is
            break
    assert accept.values(nudged[None])[0].min() > -0.05
    again = solve_keyframe(tight, [nudged], true, accept)
    assert again.feasible and again.solved
    assert np.abs(again.pose - nudged).max() < 0.1   # a small correction, not a new pose


def test_an_optimum_that_misses_its_bounds_by_rounding_is_polished_not_dropped():
    """SLSQP reports success with active bounds missed by a few 1e-7; such a point moves
    onto them by about as much as it missed."""
    from prtv_bench.locomotion.keyframes import _polish, solve_keyframe

    problem, _, guess = _stand_keyframe()
    tight = problem(None)
    sol = solve_keyframe(tight, [guess], problem(0.0), problem(0.01))
    assert sol.feasible
    x = tight.encode(sol.pose)
    eye = 1e-6 * np.eye(len(x))
    # along a line out of the admissible set, the point where the first bound is missed
    # by 5e-7 (units of L̂), found by bisection
    direction = np.random.default_rng(0).standard_normal(len(x))

    def worst_at(t):
        return float(tight.values(tight.poses(x + t * direction))[0].min())

    lo, hi = 0.0, 1.0
    # the optimum is on or inside its bounds (an active bound can sit at -1e-13 by rounding)
    assert worst_at(lo) > -1e-9 and worst_at(hi) < -5e-7
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if worst_at(mid) > -5e-7 else (lo, mid)
    missed = x + hi * direction
    worst = worst_at(hi)
    assert -6e-7 < worst < -4e-7
    polished, after = _polish(tight, missed, eye, worst)
    assert after >= -1e-7 and tight.values(tight.poses(polished))[0].min() >= -1e-7
    assert np.abs(polished - missed).max() < 1e-5


@pytest.mark.slow
def test_table1_prt_plan_whose_last_transfer_swept_members_through_each_other_rolls():
    """PRT on workspace 1, condition 0, seed 3 of configs/table1.yaml (635 polygons): its
    last lift-off pose, placed from an earlier step's template, sat on the far side of the
    top nodes, and no via pose mended the transfer to it (node angle, member distance). A
    lift-off solved from the touchdown pose itself rolled it; since the lift heights are
    chosen per step the chain of poses no longer leads there (0 lift-offs replaced), and
    the plan must still roll."""
    from pathlib import Path

    from prtv_bench.params import PlannerParams
    from prtv_bench.planners import run_planner
    from prtv_bench.seeding import run_generator
    from prtv_bench.workspace.loader import load_workspace

    root = Path(__file__).resolve().parents[2]
    ws = load_workspace(root / "workspaces" / "ws1_random_circles.yaml", condition=0)
    rng = run_generator(0, (3788578579, 2863771448, 1, 3, 0))
    plan = run_planner(ws, "prt", PlannerParams(), rng, seed=3)
    assert plan.steps == 635
    res = simulate_plan(plan, workspace=ws)
    assert res.feasible, (res.violations, res.metrics["infeasible_steps"])


# ------------------------------------------------------------------ hover, named moves, retry
def test_a_hover_pose_that_raising_the_front_node_alone_would_break_is_solved():
    """At hover_height_ratio 0.9 raising the front node of the touchdown pose alone closes
    a node angle (the first version of this gait rolled this strip with 3 such instants
    and named no step); the two top nodes of the hover pose are solved instead."""
    plan = make_plan(strip([1.25] * 5, distortion=0.1, seed=1))
    res = simulate_plan(plan, LocomotionParams(hover_height_ratio=0.9))
    assert res.feasible, res.violations
    assert res.metrics["infeasible_steps"] == []


def test_every_step_with_a_violated_limit_is_named_in_the_report():
    """With no via poses allowed (max_repair_depth 0) a step of this strip keeps a
    violation in one of its moves (a node angle in the transfer of step 3, with the compiled
    solver and with SLSQP alike): the report must name that step and the constraint (it
    used to list only steps whose keyframes had no pose)."""
    plan = make_plan(strip([1.0, 1.2, 1.45, 1.2, 1.0], distortion=0.15, seed=1))
    res = simulate_plan(plan, LocomotionParams(max_repair_depth=0))
    assert not res.feasible
    violated_steps = {e.step for e in res.events if e.constraint != "obstacle"}
    named = {item["step"]: item for item in res.metrics["infeasible_steps"]}
    assert violated_steps and violated_steps <= set(named)
    for step in violated_steps:
        assert set(named[step]["constraints"]) & {e.constraint for e in res.events
                                                  if e.step == step}


def test_a_plan_failing_at_few_steps_is_rolled_again_with_deeper_margins():
    from prtv_bench.locomotion.gait import KeyframeGait
    from prtv_bench.locomotion.rolling import _node_weights, _retry_deeper, step_labels

    polygons = strip([1.25] * 5, distortion=0.1, seed=1)
    weights = _node_weights(polygons, DEFAULTS)
    nodes0, labels = step_labels(polygons)
    out = KeyframeGait(list(polygons), DEFAULTS, weights, labels).run(nodes0)
    assert out.infeasible_steps == []
    assert _retry_deeper(out, polygons, DEFAULTS, weights, labels, nodes0) is None
    # as if two steps had failed: the deeper roll (which fails nowhere) is taken
    out.infeasible_steps = [{"step": 1, "keyframe": "transfer move", "constraints": ["x"]},
                            {"step": 2, "keyframe": "touchdown", "constraints": ["x"]}]
    again = _retry_deeper(out, polygons, DEFAULTS, weights, labels, nodes0)
    assert again is not None and again.infeasible_steps == []
    # more failing steps than retry_max_steps, margins already deep, or retries off: none
    many = [{"step": s, "keyframe": "touchdown", "constraints": ["x"]} for s in range(4)]
    out.infeasible_steps = many
    assert _retry_deeper(out, polygons, DEFAULTS, weights, labels, nodes0) is None
    out.infeasible_steps = many[:1]
    deep = LocomotionParams(touchdown_margin_ratio=0.09, liftoff_margin_ratio=0.09)
    assert _retry_deeper(out, polygons, deep, weights, labels, nodes0) is None
    off = LocomotionParams(retry_margin_ratio=0)
    assert _retry_deeper(out, polygons, off, weights, labels, nodes0) is None


def _table1_prtv_plan(condition: int, seed: int):
    """The workspace and the PRT-V plan of Table I's run (workspace 1, ``condition``,
    ``seed``) on which a gait problem was found, as that study planned it: saved in
    ``data/`` (written by the planner of commit 7b9de49, whose roadmap used Qhull's diagram;
    its triangulation-based successor plans these runs with feet a little apart, and
    condition 9 seed 2 in 240 polygons), so that these regressions hold the gait to the
    plans that showed the problem, whatever later changes to the planner do."""
    from pathlib import Path

    from prtv_bench.plan import read_plan
    from prtv_bench.workspace.loader import load_workspace

    root = Path(__file__).resolve().parents[2]
    ws = load_workspace(root / "workspaces" / "ws1_random_circles.yaml", condition=condition)
    plan = read_plan(Path(__file__).with_name("data")
                     / f"table1_prtv_ws1_c{condition}_s{seed}.json")
    return ws, plan


@pytest.mark.slow
def test_table1_prtv_plan_whose_hover_pose_broke_a_node_angle_rolls():
    """PRT-V on workspace 1, condition 12, seed 3 of configs/table1.yaml (123 polygons):
    with the 0.0816 x_C margins its hover pose at step 116 had a 24.99° node angle, and
    the landing from it could not be mended (12 instants violated, no step named)."""
    ws, plan = _table1_prtv_plan(12, 3)
    assert plan.steps == 123
    res = simulate_plan(plan, workspace=ws)
    assert res.feasible, (res.violations, res.metrics["infeasible_steps"])


@pytest.mark.slow
def test_table1_prtv_plan_that_needed_deeper_margins_rolls_at_the_first_try():
    """PRT-V on workspace 1, condition 3, seed 1 of configs/table1.yaml (115 polygons):
    two steps failed at the 0.0816 x_C margins and only the retry at 0.09 rolled the plan;
    with the x_C margin of each keyframe taken from its own polygon's L̂ and the 0.5·L̂
    shortest keyframe member it rolls at the first try (the retry itself is tested on a
    strip above)."""
    ws, plan = _table1_prtv_plan(3, 1)
    assert plan.steps == 115
    res = simulate_plan(plan, workspace=ws)
    assert res.feasible, (res.violations, res.metrics["infeasible_steps"])
    assert res.metrics["deeper_margin_roll"] == 0


def test_table1_prtv_plan_whose_carried_over_touchdowns_led_nowhere_rolls():
    """PRT-V on workspace 1, condition 9, seed 2 of configs/table1.yaml (245 polygons):
    the touchdowns of its ×1.147 growth steps 226, 228 and 231 (0.4-1.2 m) had no pose
    within the limits from the carried-over guesses (member distance, stability); solved
    again from the fresh guess without the gait's shortest-member preference, they do."""
    ws, plan = _table1_prtv_plan(9, 2)
    assert plan.steps == 245
    res = simulate_plan(plan, workspace=ws, record_every=50)
    assert res.feasible, (res.violations, res.metrics["infeasible_steps"])


def test_the_lift_height_chosen_per_step_is_never_slower_than_the_fixed_one(monkeypatch):
    """The direct lift takes the fastest rise height whose move keeps every limit, so a
    plan rolls at least as fast as with the single height lift_height_ratio, and as
    cleanly."""
    from prtv_bench.locomotion import gait

    plan = make_plan(strip([1.25, 1.25, 1.35, 1.45, 1.45, 1.3, 1.2], distortion=0.1, seed=3))
    chosen = simulate_plan(plan)
    monkeypatch.setattr(gait, "DIRECT_LIFT_HEIGHTS", ())
    fixed = simulate_plan(plan)
    assert chosen.feasible and fixed.feasible
    assert chosen.metrics["direct_lifts"] >= fixed.metrics["direct_lifts"]
    assert chosen.metrics["locomotion_time_s"] < 0.99 * fixed.metrics["locomotion_time_s"]


# ------------------------------------------------------------------ pace at every size
def test_a_steady_strip_takes_the_same_time_per_metre_at_every_size():
    """Poses and moves scale with L̂, so the time per metre should not depend on the size.
    It did: at 0.2 m the 0.1 m member limit (half of L̂) kept the solver's poses away from
    a tucked-in top node that it chose at every larger size, and the larger truss rolled
    14 % slower per L̂ (28.7 against 25.1 s per step per metre of L̂);
    keyframe_min_member_ratio (0.5·L̂) makes the 0.2 m poses the poses of every size."""
    per_length = []
    for length in (0.2, 1.0, 2.4):
        res = simulate_plan(make_plan(strip([length] * 12)))
        assert res.feasible
        per_length.append(res.metrics["locomotion_time_s"] / length)
    assert max(per_length) < 1.01 * min(per_length), per_length
    off = simulate_plan(make_plan(strip([2.4] * 12)),
                        LocomotionParams(keyframe_min_member_ratio=0.0))
    assert off.metrics["locomotion_time_s"] / 2.4 > 1.05 * per_length[-1]


def test_a_growing_step_lands_with_x_c_at_the_margin_of_its_own_polygon():
    """A touchdown pose is solved at the larger L̂ of its step, but x_C is then in the old
    polygon, whose stability limit is 0.08 of the old L̂: on a ×1.2 step x_C used to stop
    0.098·L̂_old inside it (the margin of the new size), and the transfer carried it that
    much farther."""
    from prtv_bench.locomotion.trajectory import LANDING

    lengths = [1.0, 1.0, 1.2, 1.2, 1.2]
    polygons = strip(lengths)
    res = simulate_plan(make_plan(polygons))
    assert res.feasible
    s = res.series
    step = 1                                        # the ×1.2 step
    end = np.nonzero((s.step == step) & (s.phase == LANDING))[0][-1]
    new = np.asarray(polygons[step + 1].feet)
    a, b = [f for f in np.asarray(polygons[step].feet)
            if np.isclose(np.abs(new - f).sum(axis=1), 0).any()]
    normal = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)
    depth = abs(float((s.com_xy[end] - a) @ normal)) / lengths[step]
    assert DEFAULTS.stability_margin_ratio <= depth < 0.085


# ------------------------------------------------------------------ guesses on demand
def test_later_guesses_are_built_only_when_the_first_misses_and_the_roll_is_the_same(
        monkeypatch):
    """Keyframes take the template of a step of the same shape as it is where it fits; the
    other templates and the balanced guess are then never built. And a plan rolls to the
    same instants as when every guess is built up front, in the documented order (the
    template of the step's shape, the last template of the kind both shifted and as it
    is, the balanced guess) and checked in one batch: on a distorted strip, whose rolls
    change when that order does."""
    from prtv_bench.locomotion import gait
    from prtv_bench.locomotion.guesses import LazyGuesses, Templates

    steady = make_plan(strip([1.25] * 14, distortion=0.0, seed=5))
    built = {"rest": 0, "lazy": 0}
    lazy_groups = gait.guess_groups

    def counting(guesses):
        if isinstance(guesses, LazyGuesses):
            built["lazy"] += 1
            rest = guesses.rest
            guesses = LazyGuesses(guesses.first, lambda: (built.__setitem__(
                "rest", built["rest"] + 1), rest())[1])
        yield from lazy_groups(guesses)

    monkeypatch.setattr(gait, "guess_groups", counting)
    assert simulate_plan(steady).feasible
    assert built["rest"] < built["lazy"] // 2       # most keyframes took the first guess

    def up_front(self, key, shape, frame, base, free, fallback):
        return LazyGuesses([], lambda: (self.same_shape(key, shape, frame, base, free)
                                        + self.last(key, frame, base, free) + [fallback()]))

    distorted = make_plan(strip([1.25] * 12, distortion=0.1, seed=1))
    lazy = simulate_plan(distorted)
    monkeypatch.setattr(Templates, "guesses", up_front)
    reference = simulate_plan(distorted)
    assert lazy.feasible and reference.feasible
    for name, series in vars(lazy.series).items():
        if isinstance(series, np.ndarray):
            np.testing.assert_array_equal(series, getattr(reference.series, name),
                                          err_msg=name)
