"""d_min of the roadmap (roadmap.voronoi.clearance): a KD-tree over the circle centres at
every world size, bit for bit the brute-force minimum over all circles."""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.roadmap.voronoi import ClearanceIndex, clearance, clearance_index
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace


def brute_force(workspace: Workspace, points: np.ndarray) -> np.ndarray:
    """Every point against every obstacle: circles analytically (‖p - c‖ - r, clamped at
    0), other obstacles by shapely's exact distance; ``inf`` without obstacles."""
    out = np.full(len(points), np.inf)
    circles = [o for o in workspace.obstacles if isinstance(o, Circle)]
    if circles:
        c = np.array([o.center for o in circles], dtype=float)
        r = np.array([o.radius_m for o in circles], dtype=float)
        d = np.linalg.norm(points[:, None, :] - c[None, :, :], axis=2) - r
        out = np.maximum(d.min(axis=1), 0.0)
    others = [o.geometry() for o in workspace.obstacles if not isinstance(o, Circle)]
    if others:
        geoms = shapely.points(points)
        d_other = np.min([shapely.distance(g, geoms) for g in others], axis=0)
        out = np.minimum(out, d_other)
    return out


def world(seed: int, n_circles: int, n_rects: int, side: float, *,
          radius=(0.1, 3.0), log_radius: bool = False) -> Workspace:
    """``n_circles`` circles and ``n_rects`` rectangles, uniform in a ``side`` square; radii
    uniform in ``radius``, or log-uniform (``log_radius``: a big circle behind many small
    ones is nearer than their centres, which a KD-tree of centres must not miss)."""
    rng = np.random.default_rng(seed)
    if log_radius:
        radii = np.exp(rng.uniform(np.log(radius[0]), np.log(radius[1]), n_circles))
    else:
        radii = rng.uniform(*radius, n_circles)
    circles = [Circle(center=(float(x), float(y)), radius_m=float(r)) for x, y, r in
               zip(rng.uniform(0, side, n_circles), rng.uniform(0, side, n_circles),
                   radii, strict=True)]
    rects = []
    for _ in range(n_rects):
        x, y = rng.uniform(0, side, 2)
        w, h = rng.uniform(0.2, 4.0, 2)
        rects.append(Rectangle((float(x), float(y)), (float(x + w), float(y + h))))
    return Workspace(name=f"w{seed}", bounds=Bounds(0, side, 0, side), start=(0.0, 0.0),
                     goal=(side, side), obstacles=(*circles, *rects))


def query_points(seed: int, n: int, side: float) -> np.ndarray:
    """Points in and around the world (a third up to two sides outside, where the nearest
    circles are nearly equidistant and the KD-tree must widen its search)."""
    rng = np.random.default_rng(seed + 10_000)
    inner = rng.uniform(0, side, (n, 2))
    far = rng.uniform(-2 * side, 3 * side, (n // 2, 2))
    return np.vstack([inner, far])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n_circles=st.integers(0, 600),
       n_rects=st.integers(0, 6), side=st.floats(5.0, 200.0),
       radii=st.sampled_from(["small", "ws1", "log"]))
def test_clearance_is_the_brute_force_bit_for_bit(seed, n_circles, n_rects, side, radii):
    radius = {"small": (0.01, 0.3), "ws1": (0.8, 2.0), "log": (0.01, 10.0)}[radii]
    ws = world(seed, n_circles, n_rects, side, radius=radius, log_radius=radii == "log")
    pts = query_points(seed, 300, side)
    got = clearance(ws, pts)
    want = brute_force(ws, pts)
    assert np.array_equal(got, want)
    # and the workspace's own d_min (brute force up to 256 circles, its KD-tree above)
    assert np.array_equal(got, ws.distance_to_obstacles(pts))


def test_clearance_of_points_on_and_inside_circles():
    ws = world(3, 300, 0, 60.0)
    c = np.array([o.center for o in ws.obstacles])
    r = np.array([o.radius_m for o in ws.obstacles])
    ang = np.linspace(0, 2 * np.pi, len(c))
    on_edge = c + r[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    pts = np.vstack([c, on_edge, 0.5 * (c[:-1] + c[1:])])
    got = clearance(ws, pts)
    assert np.array_equal(got, brute_force(ws, pts))
    assert (got[: len(c)] == 0.0).all()                      # the centres are inside
    assert got[len(c): 2 * len(c)].max() < 1e-12             # the circles' edges


def test_signed_distance_is_negative_inside_and_the_brute_minimum():
    ws = world(5, 400, 0, 80.0, radius=(0.01, 10.0), log_radius=True)
    pts = query_points(5, 2000, 80.0)
    index = clearance_index(ws)
    c, r = index.centers, index.radii
    want = (np.linalg.norm(pts[:, None, :] - c[None], axis=2) - r).min(axis=1)
    assert np.array_equal(index.circle_signed_distance(pts), want)
    assert (index.circle_signed_distance(c) < 0).all()          # each centre is inside


def test_surely_inside_means_inside_the_obstacle_polygon():
    # points just within the inscribed fraction are inside the shapely polygon, points
    # just outside the circle are never called inside
    ws = world(7, 50, 0, 40.0, radius=(0.5, 2.0))
    index = clearance_index(ws)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-2, 42, (20_000, 2))
    signed = index.circle_signed_distance(pts)
    inside = index.surely_inside_circle(signed)
    assert inside.sum() > 1000
    union = shapely.union_all(ws.geometries)
    assert shapely.contains_xy(union, pts[inside, 0], pts[inside, 1]).all()
    # the polygons' edge midpoints (nearest the centre), nudged out by 1e-7 r, are outside
    # the obstacle although inside the true circle: never "surely inside"
    checked = 0
    for ob, geom in zip(ws.obstacles, ws.geometries, strict=True):
        ring = shapely.get_coordinates(geom.exterior)
        c = np.asarray(ob.center)
        mid = c + (0.5 * (ring[:-1] + ring[1:]) - c) * (1 + 1e-7)
        assert (np.hypot(*(mid - c).T) < ob.radius_m).all()
        free = mid[~shapely.contains_xy(union, mid[:, 0], mid[:, 1])]   # not in a neighbour
        assert not index.surely_inside_circle(index.circle_signed_distance(free)).any()
        checked += len(free)
    assert checked > 1000
    # the bound is tight: 1 - f of the largest radius is under a millimetre
    assert index.r_max * (1 - math.cos(math.pi / 128)) < 1e-3


def test_empty_world_and_empty_query():
    ws = Workspace(name="e", bounds=Bounds(0, 10, 0, 10), start=(1.0, 1.0), goal=(9.0, 9.0))
    assert np.isinf(clearance(ws, np.array([[5.0, 5.0], [0.0, 0.0]]))).all()
    busy = world(1, 20, 2, 20.0)
    assert clearance(busy, np.zeros((0, 2))).shape == (0,)


def test_one_circle_and_rectangles_only():
    one = Workspace(name="one", bounds=Bounds(0, 10, 0, 10), start=(1.0, 1.0),
                    goal=(9.0, 9.0), obstacles=(Circle((5.0, 5.0), 1.0),))
    assert clearance(one, np.array([[8.0, 5.0]]))[0] == 2.0
    rects = world(2, 0, 5, 30.0)
    pts = query_points(2, 200, 30.0)
    assert np.array_equal(clearance(rects, pts), brute_force(rects, pts))


def test_index_is_built_once_per_workspace():
    ws = world(4, 10, 0, 20.0)
    assert clearance_index(ws) is clearance_index(ws)
    assert isinstance(clearance_index(ws), ClearanceIndex)
    assert clearance_index(world(4, 10, 0, 20.0)) is not clearance_index(ws)


def test_workspace_distance_with_one_large_circle_among_many_small_is_the_brute_force():
    """Above 256 circles the workspace's own d_min picks candidates from a KD-tree; one
    large circle among small ones leaves most points unsure of their k nearest, and those
    are asked again with more centres: still the brute force's floats."""
    rng = np.random.default_rng(5)
    circles = [Circle((float(x), float(y)), 0.3) for x, y in rng.uniform(5, 95, (400, 2))]
    circles.append(Circle((50.0, 50.0), 12.0))
    ws = Workspace(name="one large", bounds=Bounds(0, 100, 0, 100), start=(1.0, 1.0),
                   goal=(99.0, 99.0), obstacles=tuple(circles))
    pts = rng.uniform(0, 100, (5000, 2))
    centres = np.array([c.center for c in circles])
    radii = np.array([c.radius_m for c in circles])
    brute = np.maximum((np.linalg.norm(pts[:, None, :] - centres[None], axis=2)
                        - radii).min(axis=1), 0.0)
    assert np.array_equal(ws.distance_to_obstacles(pts), brute)
