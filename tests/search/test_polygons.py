"""Support-polygon geometry: MakeFoots, the distortion disc, the initial polygon,
contains_point and CollisionFree."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from prtv_bench.search.polygons import (
    CollisionChecker,
    contains_point,
    distort_foot,
    edge_outward_normal,
    initial_polygon,
    make_foots,
    make_polygon,
)
from prtv_bench.search.scalar import (
    contains_xy,
    distort_foot_xy,
    edge_outward_normal_xy,
    foot_alternatives,
)
from prtv_bench.workspace import Bounds, Circle, PolygonObstacle, Rectangle, Workspace

SQ3 = math.sqrt(3.0)


def side(p, q, r) -> float:
    """Sign of the cross product (q - p) x (r - p): which side of line pq the point r is."""
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])


def check_alternatives(feet: np.ndarray, L: float) -> None:
    alts, valid = make_foots(feet[None], L)
    assert alts.shape == (1, 3, 2) and valid.shape == (1, 3)
    for e in range(3):
        p1, p2, p3 = feet[e], feet[(e + 1) % 3], feet[(e + 2) % 3]
        if not valid[0, e]:
            continue
        apex = alts[0, e]
        assert math.dist(apex, p1) == pytest.approx(L, rel=1e-9)
        assert math.dist(apex, p2) == pytest.approx(L, rel=1e-9)
        # on the far side of the edge from the third vertex
        assert side(p1, p2, apex) * side(p1, p2, p3) < 0
        assert not shapely.Polygon(feet).covers(shapely.Point(apex))


# ---------------------------------------------------------------- MakeFoots
def test_equilateral_alternatives_are_reflections_of_the_opposite_vertex():
    feet = initial_polygon(np.array([0.0, 0.0]), 1.0, np.array([1.0, 0.0]))
    alts, valid = make_foots(feet[None], 1.0)
    assert valid.all()
    for e in range(3):
        p1, p2, p3 = feet[e], feet[(e + 1) % 3], feet[(e + 2) % 3]
        mirrored = p1 + p2 - p3          # reflection of p3 across the edge midpoint
        assert np.allclose(alts[0, e], mirrored, atol=1e-12)
    check_alternatives(feet, 1.0)


def test_hand_computed_apexes_of_a_right_isosceles_triangle():
    # feet (0,0), (2,0), (1,1), L = sqrt 2
    feet = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]])
    alts, valid = make_foots(feet[None], math.sqrt(2.0))
    assert valid.all()
    # edge 0: (0,0)-(2,0), third vertex above -> apex below: (1, -sqrt(2 - 1)) = (1, -1)
    assert np.allclose(alts[0, 0], [1.0, -1.0], atol=1e-12)
    # edge 1: (2,0)-(1,1), midpoint (1.5, 0.5), half-length sqrt(2)/2, height sqrt(1.5),
    # away from (0,0) along (1,1)/sqrt 2: (1.5 + sqrt(0.75), 0.5 + sqrt(0.75))
    h = math.sqrt(0.75)
    assert np.allclose(alts[0, 1], [1.5 + h, 0.5 + h], atol=1e-12)
    # edge 2: (1,1)-(0,0), mirror image of edge 1 about x = 1
    assert np.allclose(alts[0, 2], [0.5 - h, 0.5 + h], atol=1e-12)


def test_longer_nominal_length_gives_taller_apex():
    feet = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, SQ3 / 2]])
    for L in (0.6, 1.0, 2.5):
        alts, valid = make_foots(feet[None], L)
        assert valid[0, 0]
        # apex of edge 0 at (0.5, -sqrt(L^2 - 0.25))
        assert np.allclose(alts[0, 0], [0.5, -math.sqrt(L * L - 0.25)], atol=1e-12)


def test_edge_longer_than_twice_l_has_no_alternative():
    # edge 0 of length 2.2 with L = 1: no isosceles triangle with sides 1, 1, 2.2
    feet = np.array([[0.0, 0.0], [2.2, 0.0], [1.1, 0.8]])
    _, valid = make_foots(feet[None], 1.0)
    assert not valid[0, 0]
    assert valid[0, 1] and valid[0, 2]        # the two 1.36 m edges are fine
    # exactly one L too short for every edge
    _, valid = make_foots(feet[None], 0.5)
    assert not valid.any()


def test_vectorised_over_polygons_and_lengths():
    a = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, SQ3 / 2]])
    feet = np.stack([a, a + 5.0, 2 * a])
    L = np.array([1.0, 0.8, 2.0])
    alts, valid = make_foots(feet, L)
    assert alts.shape == (3, 3, 2) and valid.all()
    for k in range(3):
        one, _ = make_foots(feet[k][None], L[k])
        assert np.array_equal(alts[k], one[0])


@st.composite
def triangles(draw):
    pts = np.array([[draw(st.floats(-20, 20)), draw(st.floats(-20, 20))] for _ in range(3)])
    edges = [math.dist(pts[i], pts[(i + 1) % 3]) for i in range(3)]
    area = abs(side(pts[0], pts[1], pts[2])) / 2
    assume(min(edges) > 0.05 and area > 0.05 * max(edges) ** 2)
    L = draw(st.floats(0.55, 3.0)) * max(edges)
    return pts, L


@settings(max_examples=300, deadline=None)
@given(triangles())
def test_distorted_triangle_alternatives_are_isosceles_apexes(tri):
    feet, L = tri
    _, valid = make_foots(feet[None], L)
    assert valid.all()          # every edge < 2 L̂ here (L >= 0.55 max edge)
    check_alternatives(feet, L)
    # the same, with the feet in the opposite order (orientation does not matter)
    check_alternatives(feet[::-1].copy(), L)


def test_make_polygon_keeps_the_two_edge_feet_bit_identical():
    parent = np.array([[0.1, 0.2], [1.3, 0.25], [0.7, 1.1]])
    for e in range(3):
        child = make_polygon(parent, e, np.array([9.0, 9.0]))
        assert child[0].tobytes() == parent[e].tobytes()
        assert child[1].tobytes() == parent[(e + 1) % 3].tobytes()
        assert child[2].tolist() == [9.0, 9.0]
        child[0] += 1.0           # a copy: the parent is not changed through the child
        assert parent[e].tolist() != child[0].tolist()


# ---------------------------------------------------------------- distortion
def test_distort_foot_hand_values():
    alt = np.array([0.0, 0.0])
    # objective 5 m away along x, margin 0.15: the disc's point nearest it is (0.15, 0)
    assert np.allclose(distort_foot(alt, np.array([5.0, 0.0]), 0.15), [0.15, 0.0])
    # objective inside the disc: the objective itself
    obj = np.array([0.05, -0.03])
    assert np.array_equal(distort_foot(alt, obj, 0.15), obj)
    # zero margin: the alternative itself
    assert np.allclose(distort_foot(alt, np.array([3.0, 4.0]), 0.0), alt)


@settings(max_examples=300, deadline=None)
@given(ax=st.floats(-10, 10), ay=st.floats(-10, 10), ox=st.floats(-10, 10),
       oy=st.floats(-10, 10), margin=st.floats(0.0, 1.0))
def test_distorted_foot_is_the_disc_point_closest_to_the_objective(ax, ay, ox, oy, margin):
    alt, obj = np.array([ax, ay]), np.array([ox, oy])
    foot = distort_foot(alt, obj, margin)
    assert math.dist(foot, alt) <= margin + 1e-9
    expected = max(math.dist(alt, obj) - margin, 0.0)
    assert math.dist(foot, obj) == pytest.approx(expected, abs=1e-9)
    # no point of the disc is closer (brute force on its boundary and centre)
    t = np.linspace(0, 2 * math.pi, 72, endpoint=False)
    disc = np.vstack([alt, alt + margin * np.column_stack([np.cos(t), np.sin(t)])])
    assert np.linalg.norm(disc - obj, axis=1).min() >= math.dist(foot, obj) - 1e-9


# ---------------------------------------------------------------- initial polygon
@settings(max_examples=200, deadline=None)
@given(cx=st.floats(-20, 20), cy=st.floats(-20, 20), tx=st.floats(-20, 20),
       ty=st.floats(-20, 20), edge=st.floats(0.05, 3.0))
def test_initial_polygon_is_equilateral_centred_and_points_at_target(cx, cy, tx, ty, edge):
    c, t = np.array([cx, cy]), np.array([tx, ty])
    assume(math.dist(c, t) > 1e-3)
    feet = initial_polygon(c, edge, t)
    assert feet.shape == (3, 2)
    for i in range(3):
        assert math.dist(feet[i], feet[(i + 1) % 3]) == pytest.approx(edge, rel=1e-9)
    assert np.allclose(feet.mean(axis=0), c, atol=1e-9)
    # one vertex lies on the ray from the centre toward the target, at the circumradius
    u = (t - c) / np.linalg.norm(t - c)
    tips = [f for f in feet if np.allclose((f - c) / np.linalg.norm(f - c), u, atol=1e-9)]
    assert len(tips) == 1
    assert math.dist(tips[0], c) == pytest.approx(edge / SQ3, rel=1e-9)


def test_initial_polygon_hand_values():
    # edge sqrt 3 -> circumradius 1; toward +y: tip (0, 1), others (±sqrt3/2, -1/2)
    feet = initial_polygon(np.array([0.0, 0.0]), SQ3, np.array([0.0, 5.0]))
    got = sorted(map(tuple, np.round(feet, 12)))
    want = sorted([(0.0, 1.0), (round(SQ3 / 2, 12), -0.5), (round(-SQ3 / 2, 12), -0.5)])
    assert np.allclose(got, want, atol=1e-12)


# ---------------------------------------------------------------- contains_point
TRI = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])


@pytest.mark.parametrize("point, inside", [
    ((1.0, 1.0), True), ((0.0, 0.0), True), ((2.0, 0.0), True), ((2.0, 1.5), True),
    ((4.0, 0.0), True), ((-0.01, 1.0), False), ((2.1, 1.5), False), ((1.0, -1e-9), False),
    ((5.0, 5.0), False),
])
def test_contains_point_inside_boundary_and_outside(point, inside):
    assert contains_point(TRI, np.array(point)) is inside
    assert contains_point(TRI[::-1].copy(), np.array(point)) is inside   # clockwise too


@settings(max_examples=300, deadline=None)
@given(tri=triangles(), px=st.floats(-25, 25), py=st.floats(-25, 25))
def test_contains_point_agrees_with_shapely(tri, px, py):
    feet, _ = tri
    poly, p = shapely.Polygon(feet), shapely.Point(px, py)
    assume(poly.exterior.distance(p) > 1e-7)
    assert contains_point(feet, np.array([px, py])) == poly.contains(p)


# ---------------------------------------------------------------- CollisionFree
def test_collision_checker_bounds_and_clearance_margin():
    ws = Workspace(name="one", bounds=Bounds(0, 10, 0, 10), start=(1.0, 1.0), goal=(9.0, 9.0),
                   obstacles=(Circle((5.0, 5.0), 1.0), Rectangle((8.0, 0.0), (9.0, 3.0))))
    check = CollisionChecker(ws, 0.1)
    L = 1.0
    base = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, SQ3 / 2]])
    assert check.free(base + [1.0, 1.0], L)
    assert not check.free(base + [-0.01, 1.0], L)            # a foot left of x = 0
    assert not check.free(base + [9.5, 1.0], L)              # a foot right of x = 10
    # a triangle pointing right (+x), its tip 0.05 m / 0.15 m left of the circle
    tip_right = np.array([[0.0, -0.5], [0.0, 0.5], [SQ3 / 2, 0.0]])
    gap_05 = tip_right + [4.0 - 0.05 - SQ3 / 2, 5.0]
    gap_15 = tip_right + [4.0 - 0.15 - SQ3 / 2, 5.0]
    assert shapely.Polygon(gap_05).distance(shapely.Point(5, 5)) == pytest.approx(1.05)
    assert not check.free(gap_05, L)          # inside the 0.1 L̂ margin: collides
    assert check.free(gap_15, L)
    # 0.05 m left of the rectangle
    near_rect = base - [1.0, 0.0] + [8.0 - 0.05, 0.5]
    assert not check.free(near_rect, L)
    assert check.free(near_rect - [0.1, 0.0], L)
    # the margin scales with L̂: 0.15 m is too close for L̂ = 2 (margin 0.2)
    assert not check.free(gap_15, 2.0)


# ---------------------------------------------------------------- scalar twins
# The search loop uses scalar versions of the functions above; each must give the array
# version's floats to the last bit, or the same seed would no longer give the same plan.
def flat(feet: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(feet, dtype=float).reshape(6))


def same_bits(a, b) -> bool:
    return np.array_equal(np.asarray(a, dtype=float).view(np.int64),
                          np.asarray(b, dtype=float).view(np.int64))


@settings(max_examples=300, deadline=None)
@given(tri=triangles(), scale=st.floats(0.3, 3.0))
def test_foot_alternatives_are_make_foots_bit_for_bit(tri, scale):
    feet, L = tri
    L = L * scale                       # some edges longer than 2 L̂: invalid ones too
    alts, valid = make_foots(feet[None], L)
    got = foot_alternatives(flat(feet), L)
    assert same_bits([g[:2] for g in got], alts[0])
    assert [g[2] for g in got] == valid[0].tolist()
    assert foot_alternatives(flat(feet), L, 1) == got[1:]


@settings(max_examples=500, deadline=None)
@given(ax=st.floats(-20, 20), ay=st.floats(-20, 20), ox=st.floats(-30, 30),
       oy=st.floats(-30, 30), margin=st.floats(0.0, 0.5), angle=st.floats(0, 2 * math.pi),
       inward=st.floats(0.0, 0.3), executable=st.booleans())
def test_distort_foot_xy_is_distort_foot_bit_for_bit(ax, ay, ox, oy, margin, angle, inward,
                                                     executable):
    alt, obj = np.array([ax, ay]), np.array([ox, oy])
    if executable:
        out = np.array([math.cos(angle), math.sin(angle)])
        want = distort_foot(alt, obj, margin, out, inward * margin)
        got = distort_foot_xy(ax, ay, ox, oy, margin, (float(out[0]), float(out[1])),
                              inward * margin)
    else:
        want = distort_foot(alt, obj, margin)
        got = distort_foot_xy(ax, ay, ox, oy, margin)
    assert same_bits(got, want)


def test_distort_foot_xy_on_the_slab_edges_is_bit_for_bit():
    # objectives whose disc point lies on (or a rounding away from) the slab's sides,
    # where the plain products and numpy's fused one could disagree
    rng = np.random.default_rng(8)
    for _ in range(3000):
        alt = rng.uniform(-10, 10, 2)
        angle = rng.uniform(0, 2 * math.pi)
        out = np.array([math.cos(angle), math.sin(angle)])
        along = np.array([-out[1], out[0]])
        margin, inward = rng.uniform(0.01, 0.3), rng.uniform(0.0, 0.1)
        depth = rng.choice([0.0, -inward * margin, 1e-17, -1e-17])
        obj = alt + depth * out + rng.uniform(-1, 1) * margin * along
        want = distort_foot(alt, obj, margin, out, inward * margin)
        got = distort_foot_xy(*alt.tolist(), *obj.tolist(), margin,
                              (float(out[0]), float(out[1])), inward * margin)
        assert same_bits(got, want)


@settings(max_examples=300, deadline=None)
@given(tri=triangles(), edge=st.integers(0, 2))
def test_edge_normal_and_contains_twins_are_bit_for_bit(tri, edge):
    feet, _ = tri
    assert same_bits(edge_outward_normal_xy(flat(feet), edge),
                     edge_outward_normal(feet, edge))
    for p in (feet.mean(axis=0), feet[0], 0.5 * (feet[0] + feet[1]), feet[0] + 7.0):
        assert contains_xy(flat(feet), float(p[0]), float(p[1])) == contains_point(feet, p)


def mixed_workspace() -> Workspace:
    """One obstacle of every kind the fast check knows, and a non-convex polygon it
    leaves to shapely."""
    return Workspace(
        name="mixed", bounds=Bounds(0, 12, 0, 12), start=(1.0, 1.0), goal=(11.0, 11.0),
        obstacles=(Circle((3.0, 3.0), 1.0), Circle((3.0, 8.0), 0.4),
                   Rectangle((6.0, 1.0), (7.5, 4.0)),
                   PolygonObstacle(((8.0, 6.0), (10.0, 6.5), (9.0, 8.5))),
                   PolygonObstacle(((5.0, 7.0), (7.0, 7.0), (6.0, 8.0), (7.0, 9.0),
                                    (5.0, 9.0)))))


@pytest.mark.parametrize("rolling", [False, True])
def test_free_xy_agrees_with_the_shapely_check_near_every_obstacle(rolling):
    ws = mixed_workspace()
    fast = CollisionChecker(ws, 0.1, rolling_footprint=rolling)
    rng = np.random.default_rng(17 + rolling)
    hits = frees = 0
    centres = [(3.0, 3.0), (3.0, 8.0), (6.75, 2.5), (9.0, 7.0), (6.0, 8.0), (7.5, 4.0)]
    for _ in range(4000):
        cx, cy = centres[rng.integers(len(centres))]
        base = np.array([cx, cy]) + rng.normal(scale=1.2, size=2)
        L = rng.uniform(0.15, 1.5)
        parent = initial_polygon(base, L, base + rng.normal(size=2))
        edge = int(rng.integers(3))
        alts, _ = make_foots(parent[None], L)
        foot = alts[0, edge] + rng.normal(scale=0.1 * L, size=2)
        child = make_polygon(parent, edge, foot)
        want = fast.free(child, L, parent, L)
        got = fast.free_xy(flat(child), L, flat(parent), L)
        assert got == want
        hits += not want
        frees += want
    assert hits > 500 and frees > 500
    assert fast.shapely_checks < 0.5 * fast.checks    # most decided without shapely


def test_one_tiny_obstacle_is_checked_fast_and_right():
    """With one 2 cm circle the grid's cells are 0.6 mm (extent/64) and a footprint's box
    spanned a million of them: `plan` on such a world ran past its --time-limit 3 at 30 s.
    The scan is cut to the occupied cells; the verdicts are shapely's."""
    import time

    ws = Workspace(name="tiny", bounds=Bounds(0, 10, 0, 10), start=(2.0, 2.0),
                   goal=(8.0, 8.0), obstacles=(Circle((5.0, 5.0), 0.02),))
    check = CollisionChecker(ws, 0.1)
    rng = np.random.default_rng(3)
    started = time.process_time()
    for _ in range(300):
        L = rng.uniform(0.2, 2.0)
        tri = initial_polygon(np.array([5.0, 5.0]) + rng.normal(scale=L, size=2), L,
                              rng.normal(size=2))
        assert check.free_xy(flat(tri), L) == check.free(tri, L)
    # 300 checks took ~0.06 s with the cut and tens of seconds without it (CPU time, so a
    # loaded machine does not matter; the bound is 100x the measured time)
    assert time.process_time() - started < 6.0


def test_free_xy_agrees_with_shapely_at_the_clearance_distance():
    # triangles whose distance to the circle's ring or to the box is the clearance to
    # within 1e-12 m: the fast check must hand these to GEOS, not guess
    ws = mixed_workspace()
    check = CollisionChecker(ws, 0.1)
    L = 1.0
    tip_right = np.array([[0.0, -0.5], [0.0, 0.5], [SQ3 / 2, 0.0]])
    ring = ws.geometries[0]
    box = ws.geometries[2]
    for shift in np.linspace(-1e-9, 1e-9, 41):
        tri = tip_right + [2.0 - 0.1 - SQ3 / 2 + shift, 3.0]
        assert check.free_xy(flat(tri), L) == check.free(tri, L)
        d = shapely.Polygon(tri).distance(ring)
        assert abs(d - 0.1) < 1e-8
        tri = tip_right + [6.0 - 0.1 - SQ3 / 2 + shift, 2.5]
        assert check.free_xy(flat(tri), L) == check.free(tri, L)
        assert abs(shapely.Polygon(tri).distance(box) - 0.1) < 1e-8


def test_always_hits_only_for_alternatives_whose_every_foot_collides():
    ws = mixed_workspace()
    check = CollisionChecker(ws, 0.1, rolling_footprint=True)
    rng = np.random.default_rng(4)
    certain = 0
    for _ in range(3000):
        alt = rng.uniform(-1, 13, 2)
        L = rng.uniform(0.15, 1.0)
        reach = 0.12 * L
        if not check.always_hits(*alt.tolist(), reach, L, L):
            continue
        certain += 1
        parent = initial_polygon(alt + [0.0, -0.8 * L], L, alt)
        for _ in range(5):           # feet anywhere in the disc: every one collides
            r, a = reach * math.sqrt(rng.random()), rng.uniform(0, 2 * math.pi)
            foot = alt + r * np.array([math.cos(a), math.sin(a)])
            child = make_polygon(parent, 0, foot)
            assert not check.free(child, L, parent, L)
    assert certain > 300
