"""The clearance field answers exactly what the exact check answers (state by state and motion
by motion), and with OMPL it plans the same paths as the shapely checker, faster.

The first part needs no OMPL: states are plain (x, y) tuples, as OMPL's states index."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from prtv_bench.errors import ConfigError
from prtv_bench.peers.ompl import (
    DiskValidity,
    FieldValidity,
    OmplParams,
    OmplPlan,
    build_clearance_field,
    clearance_field,
)
from prtv_bench.peers.ompl.field import BLOCKED, FREE, UNSURE
from prtv_bench.workspace import Bounds, Circle, PolygonObstacle, Rectangle, Workspace

SIZE = 12.0


@st.composite
def worlds(draw) -> Workspace:
    """A 12 x 12 m world with 0-6 circles, rectangles and (possibly concave) polygons."""
    obstacles = []
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.sampled_from(("circle", "rectangle", "polygon")))
        cx = draw(st.floats(-1.0, SIZE + 1.0))
        cy = draw(st.floats(-1.0, SIZE + 1.0))
        if kind == "circle":
            obstacles.append(Circle((cx, cy), draw(st.floats(0.05, 3.0))))
        elif kind == "rectangle":
            w, h = draw(st.floats(0.05, 5.0)), draw(st.floats(0.05, 5.0))
            obstacles.append(Rectangle((cx, cy), (cx + w, cy + h)))
        else:  # a star-shaped polygon: valid, often concave
            n = draw(st.integers(3, 8))
            radii = draw(st.lists(st.floats(0.2, 3.0), min_size=n, max_size=n))
            pts = tuple((cx + r * math.cos(2 * math.pi * k / n),
                         cy + r * math.sin(2 * math.pi * k / n))
                        for k, r in enumerate(radii))
            obstacles.append(PolygonObstacle(pts))
    return Workspace(name="random", bounds=Bounds(0.0, SIZE, 0.0, SIZE), start=(0.5, 0.5),
                     goal=(SIZE - 0.5, SIZE - 0.5), obstacles=tuple(obstacles))


def checks(ws: Workspace, radius: float, margin: float, cell: float
           ) -> tuple[DiskValidity, FieldValidity]:
    exact = DiskValidity(ws, radius, margin)
    field = build_clearance_field(ws, exact.required_m, exact.low, exact.high, cell)
    return exact, FieldValidity(field, exact.low, exact.high, exact.point_valid)


def near_boundary(ws: Workspace, exact: DiskValidity, rng: np.random.Generator,
                  n: int) -> np.ndarray:
    """Points at about the required clearance from an obstacle: the hard cases, inside one
    cell of the level set where the field must leave the answer to the exact check."""
    pts = []
    for o in ws.obstacles:
        g = o.geometry()
        ring = g.exterior
        t = rng.uniform(0, ring.length, n)
        for s, off in zip(t, rng.uniform(-0.3, 0.3, n), strict=True):
            p = np.array(ring.interpolate(s).coords[0])
            c = np.array(g.centroid.coords[0])
            u = (p - c) / max(np.linalg.norm(p - c), 1e-12)
            pts.append(p + u * (exact.required_m + off))
    return np.array(pts, dtype=float).reshape(-1, 2)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ws=worlds(), radius=st.floats(0.05, 0.8), margin=st.floats(0.0, 0.1),
       cell=st.sampled_from((0.05, 0.1, 0.23, 0.5)), seed=st.integers(0, 2**32 - 1))
# a state at the high bound indexed one cell past the grid: 11.2/0.05 rounds below 224,
# 11.2·(1/0.05) does not (hypothesis found it)
@example(ws=Workspace(name="random", bounds=Bounds(0.0, SIZE, 0.0, SIZE), start=(0.5, 0.5),
                      goal=(11.5, 11.5), obstacles=()),
         radius=0.4, margin=0.0, cell=0.05, seed=0)
def test_field_answers_exactly_what_the_exact_check_answers(ws, radius, margin, cell, seed):
    exact, fast = checks(ws, radius, margin, cell)
    if exact.low[0] >= exact.high[0]:
        return
    rng = np.random.default_rng(seed)
    pts = np.concatenate([rng.uniform(-0.5, SIZE + 0.5, (400, 2)),   # also off the bounds
                          near_boundary(ws, exact, rng, 40),
                          np.array([exact.low, exact.high, [exact.low[0], exact.high[1]]])])
    want = [exact.point_valid(float(x), float(y)) for x, y in pts]
    got = [fast.state_valid((float(x), float(y))) for x, y in pts]
    assert got == want
    assert fast.calls == len(pts) and fast.error is None
    assert fast.exact_calls <= fast.calls


def discrete_motion(exact: DiskValidity, a: tuple, b: tuple, n: int) -> bool:
    """OMPL's DiscreteMotionValidator::checkMotion(a, b) with the exact check: b, then
    a + (b - a)·j/n for j = 1..n-1."""
    if not exact.point_valid(*b):
        return False
    return all(exact.point_valid(a[0] + (b[0] - a[0]) * (j / n), a[1] + (b[1] - a[1]) * (j / n))
               for j in range(1, n))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ws=worlds(), radius=st.floats(0.05, 0.6), cell=st.sampled_from((0.05, 0.1, 0.3)),
       seed=st.integers(0, 2**32 - 1))
def test_motion_check_answers_what_the_discrete_validator_answers(ws, radius, cell, seed):
    exact, fast = checks(ws, radius, 0.025, cell)
    if exact.low[0] >= exact.high[0]:
        return
    rng = np.random.default_rng(seed)
    lo, hi = np.array(exact.low), np.array(exact.high)
    for _ in range(60):
        a = tuple(map(float, rng.uniform(lo, hi)))
        # short and long motions: both the per-state and the vectorised branch
        b = tuple(map(float, np.clip(np.array(a) + rng.normal(0, rng.choice([0.3, 4.0]), 2),
                                     lo - 0.2, hi + 0.2)))
        n = max(1, math.ceil(math.dist(a, b) / 0.05))
        assert fast.motion_valid(a, b, n) == discrete_motion(exact, a, b, n), (a, b, n)
    assert fast.motions == 60 and fast.error is None


def test_field_verdicts_hold_for_every_point_of_their_cell():
    """FREE cells are free and BLOCKED cells blocked at many points of each cell, and the
    unsure cells are a thin band: about 1.5 % of the grid at 0.1 m on a circles world."""
    ws = Workspace(name="c", bounds=Bounds(0, 20, 0, 20), start=(1, 1), goal=(19, 19),
                   obstacles=(Circle((10.0, 10.0), 3.0), Rectangle((2.0, 14.0), (8.0, 15.0))))
    exact, fast = checks(ws, 0.1355, 0.025, 0.1)
    f = fast.field
    codes = f.array.reshape(f.nx, f.ny)
    rng = np.random.default_rng(3)
    for code in (FREE, BLOCKED):
        ii, jj = np.nonzero(codes == code)
        pick = rng.choice(len(ii), 300)
        u = rng.uniform(0, 1, (300, 2))
        x = f.x0 + (ii[pick] + u[:, 0]) * f.cell_m
        y = f.y0 + (jj[pick] + u[:, 1]) * f.cell_m
        inside = exact.inside_bounds(np.column_stack((x, y)))
        clear = exact.points_clear(np.column_stack((x, y)))
        assert (clear[inside] == (code == FREE)).all()
    assert 0 < f.fraction(UNSURE) < 0.03
    # the field leaves few states to the exact check: states at the required clearance
    # from the circle, the worst case, fall in unsure cells; their sub-cells decide most
    angle = rng.uniform(0, 2 * np.pi, 4000)
    dist = 3.0 + exact.required_m + rng.uniform(-0.1, 0.1, 4000)
    pts = np.column_stack((10 + dist * np.cos(angle), 10 + dist * np.sin(angle)))
    want = [exact.point_valid(x, y) for x, y in pts]
    assert [fast.state_valid((x, y)) for x, y in pts] == want
    assert fast.field.refined  # unsure cells were split on first use
    assert 0 < fast.exact_calls < 0.15 * fast.calls


def test_an_exception_inside_the_check_is_kept_and_answered_false():
    ws = Workspace(name="c", bounds=Bounds(0, 10, 0, 10), start=(1, 1), goal=(9, 9))
    _, fast = checks(ws, 0.2, 0.0, 0.1)
    assert fast.state_valid(("a", 1.0)) is False
    assert isinstance(fast.error, TypeError)


def test_fields_are_reused_per_workspace_object():
    ws = Workspace(name="c", bounds=Bounds(0, 10, 0, 10), start=(1, 1), goal=(9, 9),
                   obstacles=(Circle((5.0, 5.0), 1.0),))
    a, built_a = clearance_field(ws, 0.2, (0.1, 0.1), (9.9, 9.9), 0.1)
    b, built_b = clearance_field(ws, 0.2, (0.1, 0.1), (9.9, 9.9), 0.1)
    c, built_c = clearance_field(ws, 0.3, (0.1, 0.1), (9.9, 9.9), 0.1)
    assert built_a and not built_b and built_c and a is b and c is not a


def test_checker_parameter():
    assert OmplParams().checker == "field" and OmplParams().simplify == "ompl"
    assert OmplParams(checker="shapely").checker == "shapely"
    with pytest.raises(ConfigError) as err:
        OmplParams(checker="fcl")
    assert err.value.field == "checker"
    with pytest.raises(ConfigError) as err:
        OmplParams(field_cell_m=0)
    assert err.value.field == "field_cell_m"


def test_peer_descriptions_state_the_disk_radius():
    from prtv_bench.peers.ompl import planner_entries

    entries = planner_entries()
    assert all("disk robot of radius disk_radius_m" in e.description
               and "0.1355 m with the default parameters" in e.description for e in entries)
    fixed = planner_entries(OmplParams(disk_radius_m=0.25))
    assert all(e.description.endswith("; disk robot of radius 0.2500 m") for e in fixed)


# ------------------------------------------------------------------------- with OMPL
def need_ompl():
    if os.environ.get("PRTV_BENCH_REQUIRE_OMPL") == "1":
        import ompl  # noqa: F401
    else:
        pytest.importorskip("ompl")


def walls() -> Workspace:
    return Workspace(name="walls", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                     goal=(18.0, 18.0),
                     obstacles=(Rectangle((0.0, 6.0), (14.0, 7.0)),
                                PolygonObstacle(((6.0, 13.0), (20.0, 13.0), (20.0, 14.5),
                                                 (9.0, 14.0))),
                                Circle((10.0, 10.0), 1.5)))


def plan(name: str, ws: Workspace, seed: int = 2, **ompl):
    from prtv_bench.params import PlannerParams
    from prtv_bench.peers.ompl import plan_ompl

    return plan_ompl(ws, name, PlannerParams(), np.random.default_rng([seed, 0]), seed=seed,
                     time_limit_s=20.0, ompl_params=OmplParams(**ompl))


@pytest.mark.parametrize("name", ["ompl-rrtconnect", "ompl-rrt", "ompl-kpiece1",
                                  "ompl-lbkpiece1", "ompl-fmt"])
def test_field_and_shapely_plan_the_same_path(name):
    """Same answers, so the same seed gives the same raw and simplified path; the field's
    motion validator is used exactly where the catalog allows it."""
    need_ompl()
    from prtv_bench.peers.ompl import OMPL_PLANNERS

    ws = walls()
    for simplify in ("none", "ompl"):
        old = plan(name, ws, checker="shapely", simplify=simplify)
        new = plan(name, ws, checker="field", simplify=simplify)
        assert old.status == new.status == "solved", (old.reason, new.reason)
        assert np.array_equal(old.waypoints, new.waypoints), (name, simplify)
        assert old.exact_checks == old.validity_checks and old.motion_checks == 0
        assert new.exact_checks < 0.05 * new.validity_checks
        assert (new.motion_checks > 0) == OMPL_PLANNERS[name].python_motions


def test_ompls_discrete_validator_checks_the_states_we_compute():
    """The motion validator's premise: OMPL checks s2 and s1 + (s2 - s1)·j/n, bit for bit."""
    need_ompl()
    from ompl import base as ob
    from ompl import geometric as og

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(20.0)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    seen: list[tuple[float, float]] = []
    ss.setStateValidityChecker(lambda s: seen.append((s[0], s[1])) or True)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.05 / space.getMaximumExtent())
    a, b = space.allocState(), space.allocState()
    a[0], a[1], b[0], b[1] = 0.1, 0.2, 0.3, 0.4
    ss.setStartAndGoalStates(a, b)
    ss.setup()
    rng = np.random.default_rng(5)
    for _ in range(50):
        p, q = rng.uniform(0, 20, 2), rng.uniform(0, 20, 2)
        a[0], a[1], b[0], b[1] = float(p[0]), float(p[1]), float(q[0]), float(q[1])
        seen.clear()
        assert si.checkMotion(a, b)
        n = space.validSegmentCount(a, b)
        ours = {(b[0], b[1])} | {(a[0] + (b[0] - a[0]) * (j / n), a[1] + (b[1] - a[1]) * (j / n))
                                 for j in range(1, n)}
        assert set(seen) == ours and len(seen) == n


def test_plan_states_its_radius_times_its_callbacks_and_simplifies_with_ompl():
    need_ompl()
    ws = walls()
    raw = plan("ompl-rrtconnect", ws, simplify="none")
    p = plan("ompl-rrtconnect", ws)  # defaults: field checker, OMPL's simplifier
    assert p.status == "solved" and "simplify" in p.stage_times_s
    assert p.path_length_m <= raw.path_length_m + 1e-9 and p.steps <= raw.steps
    d = p.to_dict()
    assert d["robot"]["radius_m"] == pytest.approx(0.135470, abs=1e-6)
    assert "L_min/sqrt(3)" in d["disk_radius_rule"]
    assert OmplPlan.from_dict(d).disk_radius_rule == d["disk_radius_rule"]
    assert "disk robot of radius 0.1355 m" in d["description"]
    assert d["parameters"]["ompl_checker"] == "field"
    assert plan("ompl-rrt", ws, disk_radius_m=0.3).description.startswith(
        "ompl-rrt: disk robot of radius 0.3000 m (disk_radius_m)")
    # the plan clock stops before the verification of the returned path
    assert "verify" in p.stage_times_s and p.min_clearance_m > p.disk_radius_m
    assert p.callback_time_s is None
    from prtv_bench.params import PlannerParams
    from prtv_bench.peers.ompl import plan_ompl

    for checker in ("field", "shapely"):
        t = plan_ompl(ws, "ompl-rrtconnect", PlannerParams(), np.random.default_rng([2, 0]),
                      seed=2, time_limit_s=20, time_callbacks=True,
                      ompl_params=OmplParams(checker=checker))
        assert 0 < t.callback_time_s < t.plan_time_s
        assert np.array_equal(t.waypoints, p.waypoints)
