"""Non-impact rolling along support-polygon plans (simulate_plan)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from prtv_bench.errors import PlanFileError
from prtv_bench.locomotion import CONSTRAINTS, PHASES, LocomotionParams, simulate_plan
from prtv_bench.locomotion.rolling import step_labels
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.locomotion.truss import ANTIPODE, member_lengths
from prtv_bench.plan import Plan, SupportPolygon
from prtv_bench.workspace import Bounds, Circle, Workspace

SHAPE_PULL = LocomotionParams(gait="shape_pull")
LANDING = PHASES.index("landing")
TRANSFER = PHASES.index("transfer")


def _violated(result) -> set[str]:
    return {name for name, count in result.violations.items() if count}


# ---------------------------------------------------------------------------- labelling
def test_node_labels_follow_the_shared_feet(straight_plan):
    first, labels = step_labels(straight_plan.polygons)
    assert first.tolist() == [0, 1, 2]
    assert len(labels) == len(straight_plan.polygons) - 1
    ground = {0, 1, 2}
    for k, lab in enumerate(labels):
        assert {lab.a, lab.b, lab.rear} == ground
        assert lab.front == ANTIPODE[lab.rear]
        np.testing.assert_array_equal(lab.new_foot, _new_foot(straight_plan, k))
        ground = {lab.a, lab.b, lab.front}


def _new_foot(plan, k):
    old = plan.polygons[k].feet.tolist()
    return np.array([f for f in plan.polygons[k + 1].feet.tolist() if f not in old][0])


# ---------------------------------------------------------------------------- straight strip
def test_straight_strip_rolls_without_violation(straight_result):
    res = straight_result
    assert res.feasible
    assert res.violations == {name: 0 for name in CONSTRAINTS}
    assert res.events == []
    report = res.report()
    assert report["feasible"] is True and report["landings"] == 9
    assert report["steps_simulated"] == 10
    row = res.row()
    assert row["locomotion_feasible"] is True and row["locomotion_violations"] == ""
    assert row["locomotion_time_s"] == pytest.approx(report["locomotion_time_s"], rel=1e-8)
    assert report["locomotion_time_s"] > 0 and report["member_travel_m"] > 0
    assert report["max_member_speed_m_s"] <= 0.05 + 1e-12


def test_com_always_inside_the_support_polygon(straight_result):
    s = straight_result.series
    assert len(s) == straight_result.metrics["time_steps"] + 1  # every instant recorded
    l_hat = 1.25
    assert (s.stability_margin_m >= 0.08 * l_hat).all()
    for i in range(len(s)):  # independent check with shapely
        support = shapely.MultiPoint(s.poses[i, s.ground[i], :2]).convex_hull
        com = shapely.Point(s.com_xy[i])
        assert support.contains(com)
        assert support.exterior.distance(com) >= 0.08 * l_hat - 1e-9


def test_each_landing_is_within_5_mm_of_its_planned_foot(straight_plan, straight_result):
    res = straight_result
    assert len(res.landing_errors_m) == 9
    assert (res.landing_errors_m <= 0.005).all()
    s = res.series
    _, labels = step_labels(straight_plan.polygons)
    for k, lab in enumerate(labels):
        # the last landing instant: the front node stands on its planned foot
        last = np.nonzero((s.step == k) & (s.phase == LANDING))[0][-1]
        foot = np.append(_new_foot(straight_plan, k), 0.0)
        assert np.linalg.norm(s.poses[last, lab.front] - foot) <= 0.005
        assert s.ground[last, lab.front]
        # during the transfer the four contacts are exactly the feet of polygons k and k+1
        transfer = np.nonzero((s.step == k) & (s.phase == TRANSFER))[0]
        assert len(transfer) > 0
        feet = {tuple(f) for f in straight_plan.polygons[k].feet.tolist()}
        feet |= {tuple(f) for f in straight_plan.polygons[k + 1].feet.tolist()}
        for i in transfer:
            contacts = {tuple(p) for p in s.poses[i, s.ground[i], :2].tolist()}
            assert contacts == feet
            np.testing.assert_array_equal(s.poses[i, s.ground[i], 2], 0.0)


def test_ground_nodes_do_not_move_and_phases_run_in_order(straight_result):
    s = straight_result.series
    both = s.ground[1:] & s.ground[:-1]
    moved = np.linalg.norm(s.poses[1:] - s.poses[:-1], axis=2)
    # in contact at both instants: fixed (the landing instant itself is the front's touchdown)
    assert moved[both].max() == 0.0
    for k in range(9):
        phases = s.phase[s.step == k]
        order = [p for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]]
        assert [PHASES[p] for p in order] == ["moving", "landing", "transfer", "lift"] or (
            k == 0 and [PHASES[p] for p in order] == ["start", "moving", "landing",
                                                       "transfer", "lift"])
    # the truss ends on the last polygon's centroid
    last = straight_result.polygons[-1]
    np.testing.assert_allclose(s.com_xy[-1], last.center, atol=1e-9)


def test_plan_with_too_long_members_is_infeasible():
    res = simulate_plan(make_plan(strip([4.0] * 4)))
    assert not res.feasible
    assert res.violations["member_length"] > 0
    report = res.report()
    assert report["feasible"] is False
    assert report["violations"]["member_length"] == res.violations["member_length"]
    assert report["violation_events"][0]["constraint"] == "member_length"
    assert report["violation_events"][0]["limit"] == 3.5
    assert report["longest_member_m"] > 3.5


# ---------------------------------------------------------------------------- size change
def test_narrow_passage_plan_shrinks_and_grows_back(passage_plan, passage_result,
                                                    passage_nominal_lengths):
    lengths = np.array(passage_nominal_lengths)
    ratios = lengths[1:] / lengths[:-1]
    assert ((ratios >= 0.8 - 1e-12) & (ratios <= 1.25 + 1e-12)).all()
    assert lengths.min() == pytest.approx(0.45)
    res = passage_result
    s = res.series
    # step k rolls from polygon k to k+1: its members follow the nominal length between
    # L̂_k and L̂_{k+1}, down to the passage size and back up
    for k in range(len(lengths) - 1):
        median = np.median(s.member_lengths_m[s.step == k])
        low, high = sorted(lengths[k:k + 2])
        assert 0.9 * low <= median <= 1.1 * high, (k, median, low, high)
    squeeze = np.isin(s.step, np.nonzero(lengths == lengths.min())[0])
    assert np.median(s.member_lengths_m[squeeze]) == pytest.approx(0.45, rel=0.1)
    assert s.member_lengths_m[squeeze].max() < 0.45 * 1.8 < 1.25 * 0.65
    np.testing.assert_allclose(np.median(member_lengths(s.poses[-1])), 1.25, rtol=0.1)
    np.testing.assert_allclose(np.median(member_lengths(s.poses[0])), 1.25, rtol=1e-9)
    assert res.metrics["shortest_member_m"] < 0.45 < 1.25 < res.metrics["longest_member_m"]
    # shrinking by 0.8 per step is close to the 25° node-angle limit (the four-contact
    # transfer leaves a thin face at the rear node); nothing else may be violated
    assert _violated(res) <= {"node_angle"}
    assert res.metrics["min_node_angle_deg"] > 23.0


def test_planner_like_distortion_at_fixed_size_is_walkable():
    res = simulate_plan(make_plan(strip([1.25] * 12, distortion=0.12, seed=5)))
    assert res.feasible, res.report()["violation_summary"]
    assert (res.landing_errors_m <= 0.005).all()


# ---------------------------------------------------------------------------- obstacles
def _world(*obstacles):
    return Workspace(name="w", bounds=Bounds(-5, 20, -5, 5), start=(0.0, 0.0),
                     goal=(10.0, 0.0), obstacles=tuple(obstacles))


@pytest.mark.parametrize("gap, hit", [(1.0, True), (1.25, False)])
def test_members_projected_into_an_obstacle_are_reported(straight_plan, gap, hit):
    """The shape-pull gait's top face overhangs the footprint (the keyframe gait keeps its
    shadows inside: tests/locomotion/test_gait.py)."""
    # the feet of the strip stay within y <= 0.722; the planner's footprint (grown by
    # 0.1·L̂ = 0.125 m) ends at y = 0.847, but top nodes project up to 0.29·L̂ further out
    circle = Circle((3.0, gap + 0.3), 0.3)
    res = simulate_plan(straight_plan, SHAPE_PULL, workspace=_world(circle))
    assert ("obstacle" in _violated(res)) is hit
    if hit:
        event = next(e for e in res.events if e.constraint == "obstacle")
        assert event.value == 0.0 and event.where.startswith("member ")
    else:
        assert res.metrics["min_obstacle_clearance_m"] > 0


def test_workspace_comes_from_the_plan_spec(straight_plan):
    spec = {"bounds": {"x": [-5, 20], "y": [-5, 5]}, "start": [0, 0], "goal": [10, 0],
            "obstacles": [{"type": "circle", "center": [3.0, 0.3], "radius": 0.3}]}
    plan = make_plan(list(straight_plan.polygons), workspace_spec=spec)
    res = simulate_plan(plan)
    assert res.workspace is not None and len(res.workspace.obstacles) == 1
    assert res.violations["obstacle"] > 0


# ---------------------------------------------------------------------------- bookkeeping
def test_report_is_strict_json_with_the_required_fields(straight_result):
    report = straight_result.report()
    text = json.dumps(report, allow_nan=False)
    back = json.loads(text)
    for key in ("feasible", "violations", "violation_events", "locomotion_time_s",
                "landings", "member_travel_m", "longest_member_m", "shortest_member_m",
                "steps_simulated"):
        assert key in back
    assert set(back["violations"]) == set(CONSTRAINTS)


def test_record_every_thins_the_series_only(straight_plan, straight_result):
    thin = simulate_plan(straight_plan, record_every=7)
    assert len(thin.series) < len(straight_result.series) / 6
    assert thin.series.time_s[-1] == straight_result.series.time_s[-1]
    assert thin.violations == straight_result.violations
    for key in ("locomotion_time_s", "member_travel_m", "min_node_angle_deg"):
        assert thin.metrics[key] == straight_result.metrics[key]
    with pytest.raises(ValueError):
        simulate_plan(straight_plan, record_every=0)


def test_violation_events_carry_step_time_and_value():
    params = LocomotionParams(min_node_angle_deg=40.0, max_violation_events=5,
                              gait="shape_pull")
    res = simulate_plan(make_plan(strip([1.25] * 3)), params)
    assert res.violations["node_angle"] > 5
    assert len(res.events) == 5
    times = [e.time_s for e in res.events]
    assert times == sorted(times)
    for e in res.events:
        assert e.constraint == "node_angle" and e.value < 40.0 and e.limit == 40.0
        assert 0 <= e.step < 3 and e.phase in PHASES
    summary = res.report()["violation_summary"]["node_angle"]
    assert summary["count"] == res.violations["node_angle"]


def test_a_phase_that_cannot_finish_is_a_stall():
    res = simulate_plan(make_plan(strip([1.25] * 3)),
                        LocomotionParams(max_phase_steps=3, gait="shape_pull"))
    assert res.violations["stall"] > 0 and not res.feasible
    assert any(e.constraint == "stall" for e in res.events)


def test_single_polygon_plan():
    res = simulate_plan(make_plan(strip([1.25])))
    assert res.feasible and res.metrics["landings"] == 0
    assert res.metrics["locomotion_time_s"] == 0.0


def test_member_mass_model_runs():
    masses = [3.0] * 3 + [1.0] * 9  # heavy bottom members at the start
    params = LocomotionParams(mass_model="members", member_masses_kg=tuple(masses))
    res = simulate_plan(make_plan(strip([1.25] * 3)), params)
    assert res.metrics["landings"] == 2
    assert res.metrics["min_stability_margin_ratio"] >= 0.08


def test_unsimulatable_plans_are_input_errors():
    with pytest.raises(PlanFileError, match="no support polygons"):
        simulate_plan(make_plan([]))
    a = SupportPolygon(np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]]), 1.0)
    b = SupportPolygon(np.array([[5.0, 0.0], [6.0, 0.0], [5.5, 0.8]]), 1.0)
    with pytest.raises(PlanFileError) as info:
        simulate_plan(make_plan([a, b]))
    assert info.value.field == "polygons[1]"
    assert isinstance(make_plan([a]), Plan)


_CORRUPTIONS = {
    "nan": ("feet", lambda poly: SupportPolygon(np.where([[True, False], [False, False],
                                                          [False, False]], np.nan,
                                                         poly.feet), poly.nominal_length_m)),
    "far": ("feet", lambda poly: SupportPolygon(poly.feet + 2e9, poly.nominal_length_m)),
    "tiny": ("nominal_length", lambda poly: SupportPolygon(poly.feet, 1e-9)),
    "wrong size": ("nominal_length",
                   lambda poly: SupportPolygon(poly.feet, 4.0 * poly.nominal_length_m)),
}


@settings(max_examples=30, deadline=None)
@given(first=st.integers(0, 7), kind=st.sampled_from(sorted(_CORRUPTIONS)),
       second=st.one_of(st.none(), st.integers(0, 7)),
       other=st.sampled_from(sorted(_CORRUPTIONS)))
def test_the_first_bad_polygon_of_a_plan_is_named(first, kind, second, other):
    """A plan with one or two bad polygons (a NaN or far foot, a size below the smallest or
    4x its edges): the error names the first of them, whichever checks they fail, as
    checking the polygons one by one in order does."""
    plan = make_plan(strip([1.0] * 8, seed=1))
    polygons = list(plan.polygons)
    field, corrupt = _CORRUPTIONS[kind]
    polygons[first] = corrupt(polygons[first])
    bad = {first: field}
    if second is not None and second != first:
        field2, corrupt2 = _CORRUPTIONS[other]
        polygons[second] = corrupt2(polygons[second])
        bad[second] = field2
    with pytest.raises(PlanFileError) as info:
        simulate_plan(make_plan(polygons))
    k = min(bad)
    assert info.value.field == f"polygons[{k}].{bad[k]}"


# ---------------------------------------------------------------------------- invariants
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000),
       ratios=st.lists(st.floats(0.8, 1.25), min_size=5, max_size=5),
       distortion=st.floats(0.0, 0.12), start=st.floats(0.3, 2.0))
def test_invariants_on_planner_like_strips(seed, ratios, distortion, start):
    lengths = [start]
    for r in ratios:
        lengths.append(float(np.clip(lengths[-1] * r, 0.2, 2.5)))
    try:
        polygons = strip(lengths, distortion=distortion, seed=seed)
    except ValueError:  # an apex does not exist for this size change
        assume(False)
    # the shape-pull gait's invariants on any strip, rollable or not (the keyframe gait's,
    # on the steps the planner makes, are in test_gait.py)
    res = simulate_plan(make_plan(polygons), SHAPE_PULL)
    assert res.violations["member_speed"] == 0  # the QP enforces the bound
    assert res.violations["stability"] == 0 and res.violations["stall"] == 0
    assert res.violations["ground"] == 0
    assert (res.landing_errors_m <= 0.005).all() and len(res.landing_errors_m) == 5
    s = res.series
    both = s.ground[1:] & s.ground[:-1]
    assert np.linalg.norm(s.poses[1:] - s.poses[:-1], axis=2)[both].max() == 0.0
