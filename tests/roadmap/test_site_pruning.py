"""The Voronoi input pruned (roadmap.voronoi.hidden_sites) and the ridge tests skipped for
ridges surely inside a circle: neither may change what the roadmap keeps."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st
from plan_checks import SHIPPED_WORKSPACES
from scipy.spatial import cKDTree

from prtv_bench.params import PlannerParams
from prtv_bench.roadmap.diagram import voronoi_diagram
from prtv_bench.roadmap.voronoi import (
    PRUNE_SITES_ABOVE,
    Roadmap,
    hidden_sites,
    reference_points,
    sample_reference_points,
    virtual_border,
    voronoi_path,
)
from prtv_bench.workspace import Bounds, Circle, PolygonObstacle, Rectangle, Workspace
from prtv_bench.workspace.loader import load_workspace, workspace_from_spec

P = PlannerParams()
SPACING = P.boundary_spacing_m


def ws1(condition: int) -> Workspace:
    return load_workspace(SHIPPED_WORKSPACES / "ws1_random_circles.yaml", condition=condition)


def scaled_ws1(n: int, condition: int) -> Workspace:
    """Workspace 1 with n circles at its density (lengths x sqrt(n / 40)), as in
    benchmarks/roadmap_scaling.py."""
    s = math.sqrt(n / 40.0)
    spec = {"name": f"ws1_x{n}", "bounds": {"x": [0.0, 40.0 * s], "y": [0.0, 40.0 * s]},
            "start": [2.0 * s, 1.0 * s], "goal": [36.0 * s, 38.0 * s], "obstacles": [],
            "generate": [{"type": "random_circles", "count": n, "center_x": [0.0, 40.0 * s],
                          "center_y": [15.0 * s, 25.0 * s], "radius": [0.8, 2.0],
                          "seed": 0}]}
    return workspace_from_spec(spec, source="<test>", condition=condition)


def segments(rm: Roadmap) -> np.ndarray:
    """Kept edges as (m, 4) rows, each edge's ends in lexicographic order."""
    seg = rm.vertices[rm.edges]
    flip = (seg[:, 0, 0] > seg[:, 1, 0]) | ((seg[:, 0, 0] == seg[:, 1, 0])
                                           & (seg[:, 0, 1] > seg[:, 1, 1]))
    seg[flip] = seg[flip][:, ::-1]
    return seg.reshape(-1, 4)


def assert_same_roadmap(a: Roadmap, b: Roadmap, tol: float = 1e-9) -> None:
    """Same kept edges one to one (to ``tol``: the rounding of the vertices) and the same path as a
    curve. The node lists may differ where Dijkstra meets an exact tie that rounding
    breaks either way: e.g. start, v1, v2 collinear (a start on the diagonal of a square
    world), where start→v2 and start→v1→v2 are equally long."""
    sa, sb = segments(a), segments(b)
    assert len(sa) == len(sb)
    # an edge matches in either orientation: the ends of a vertical edge are ordered by a
    # rounding difference of their x (hypothesis found seed 2**31, n 73: the same edge,
    # its ends swapped)
    tree = cKDTree(sb)
    dist, idx = tree.query(sa, distance_upper_bound=tol)
    swapped, idx_swapped = tree.query(sa[:, [2, 3, 0, 1]], distance_upper_bound=tol)
    idx = np.where(swapped < dist, idx_swapped, idx)
    dist = np.minimum(dist, swapped)
    assert np.isfinite(dist).all(), "an edge of one roadmap is missing from the other"
    assert len(np.unique(idx)) == len(idx)
    la, lb = shapely.LineString(a.path), shapely.LineString(b.path)
    assert abs(la.length - lb.length) <= tol
    assert la.hausdorff_distance(lb) <= tol


def free_space(ws: Workspace, border) -> shapely.Geometry:
    """G: the border minus the obstacles, where every kept edge lies."""
    return shapely.difference(border, shapely.union_all(ws.geometries))


# ---------------------------------------------------------------- what is hidden
@pytest.mark.parametrize("condition", [0, 1, 2])
def test_hidden_sites_are_deep_inside_and_about_a_fifth(condition):
    ws = ws1(condition)
    border = virtual_border(ws, P.border_margin_m)
    pts = reference_points(ws, border, SPACING, margin_m=P.border_margin_m)
    hidden = hidden_sites(pts, ws, border, SPACING)
    assert 0.15 < hidden.mean() < 0.45                     # measured: 25-29 %
    # every hidden point is more than half a spacing from G (exact shapely distance)
    g = free_space(ws, border)
    d = shapely.distance(g, shapely.points(pts[hidden]))
    assert d.min() > SPACING / 2
    # and a point on the edge of G is never hidden
    d_all = shapely.distance(g, shapely.points(pts))
    assert not hidden[d_all < 1e-6].any()


def test_points_far_outside_the_border_are_hidden():
    # a circle centred on the bounds' corner sticks out of the border
    ws = Workspace(name="corner", bounds=Bounds(0, 20, 0, 20), start=(5.0, 5.0),
                   goal=(15.0, 15.0), obstacles=(Circle((20.0, 20.0), 3.0),
                                                 Circle((10.0, 4.0), 1.0)))
    border = virtual_border(ws, P.border_margin_m)
    pts, single = sample_reference_points(ws, border, SPACING, margin_m=P.border_margin_m)
    assert single
    hidden = hidden_sites(pts, ws, border, SPACING)
    out = shapely.distance(border, shapely.points(pts))
    assert hidden[out > SPACING / 2 + 1e-5].all() and (out > SPACING).any()
    assert not hidden[(out == 0) & (np.hypot(*(pts - 20.0).T) > 3.0 - 1e-9)].any()


def test_an_obstacle_clipped_into_pieces_turns_pruning_off():
    # a U whose bottom lies far outside the bounds: clipped to the sampled region it is two
    # bars (a MultiPolygon), whose boundary samples leave a gap between the pieces
    u = PolygonObstacle(((5.0, 2.0), (7.0, 2.0), (7.0, 40.0), (13.0, 40.0), (13.0, 2.0),
                         (15.0, 2.0), (15.0, 42.0), (5.0, 42.0)))
    ws = Workspace(name="u", bounds=Bounds(0, 20, 0, 20), start=(2.0, 10.0),
                   goal=(18.0, 10.0), obstacles=(u, Circle((10.0, 10.0), 1.0)))
    border = virtual_border(ws, P.border_margin_m)
    _, single = sample_reference_points(ws, border, SPACING, margin_m=P.border_margin_m)
    assert not single
    forced = voronoi_path(ws, P, prune_sites=True)
    full = voronoi_path(ws, P, prune_sites=False)
    assert np.array_equal(forced.path, full.path)
    assert np.array_equal(forced.vertices, full.vertices)     # nothing was left out


# ---------------------------------------------------------------- same roadmap
@pytest.mark.parametrize("condition", [0, 1, 2])
def test_pruned_roadmap_is_the_full_one_on_ws1(condition):
    ws = ws1(condition)
    full = voronoi_path(ws, P, prune_sites=False)
    pruned = voronoi_path(ws, P, prune_sites=True)
    assert len(pruned.vertices) < 0.9 * len(full.vertices)   # the diagram did shrink
    assert_same_roadmap(full, pruned)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(5, 80), side=st.floats(12.0, 40.0),
       r_hi=st.floats(0.6, 4.0), rects=st.integers(0, 3))
@example(seed=2**31, n=73, side=28.521484375, r_hi=2.6875, rects=1)  # a vertical edge
@example(seed=14, n=14, side=15.0, r_hi=2.0, rects=0)   # a vertex 1.2e-9 m apart (below)
def test_pruned_roadmap_is_the_full_one_on_random_worlds(seed, n, side, r_hi, rects):
    # to 1e-8 m: the reference points are rounded to 1e-9 m, so four of them can be on one
    # circle to within that rounding; both diagonals of such a quadrilateral are then a valid
    # triangulation, and which one the triangulation takes depends on its input, so the
    # two circumcentres, a few 1e-9 m apart, may swap between the full and the pruned input
    # (219 random worlds of this test's kind: largest edge distance 2.05e-9 m)
    rng = np.random.default_rng(seed)
    start, goal = (1.0, 1.0), (side - 1.0, side - 1.0)
    obstacles = []
    for x, y, r in zip(rng.uniform(0, side, n), rng.uniform(0, side, n),
                       rng.uniform(0.3, r_hi, n), strict=True):
        if min(math.dist((x, y), start), math.dist((x, y), goal)) > r + 0.5:
            obstacles.append(Circle((float(x), float(y)), float(r)))
    for _ in range(rects):
        x, y = rng.uniform(2, side - 4, 2)
        obstacles.append(Rectangle((float(x), float(y)), (float(x + 2), float(y + 0.7))))
    ws = Workspace(name="r", bounds=Bounds(0, side, 0, side), start=start, goal=goal,
                   obstacles=tuple(obstacles))
    try:
        full = voronoi_path(ws, P, prune_sites=False)
    except Exception as err:                          # a sealed world: both must say so
        with pytest.raises(type(err)):
            voronoi_path(ws, P, prune_sites=True)
        return
    assert_same_roadmap(full, voronoi_path(ws, P, prune_sites=True), tol=1e-8)


def test_large_worlds_are_pruned_by_default_small_ones_not():
    small = ws1(0)
    assert len(reference_points(small, virtual_border(small, 2.0), SPACING)) \
        <= PRUNE_SITES_ABOVE
    assert np.array_equal(voronoi_path(small, P).vertices,
                          voronoi_path(small, P, prune_sites=False).vertices)
    big = scaled_ws1(160, 0)
    assert len(reference_points(big, virtual_border(big, 2.0), SPACING)) > PRUNE_SITES_ABOVE
    auto, full = voronoi_path(big, P), voronoi_path(big, P, prune_sites=False)
    assert len(auto.vertices) < 0.9 * len(full.vertices)
    assert_same_roadmap(full, auto)


# ---------------------------------------------------------------- skipped ridge tests
def reference_edges(ws: Workspace, params: PlannerParams):
    """Kept and removed ridges the plain way, every reference point into the diagram, every
    ridge tested against the obstacles and its clearance by brute force (the code before
    the KD-tree and the short cut)."""
    border = virtual_border(ws, params.border_margin_m)
    vor = voronoi_diagram(reference_points(ws, border, params.boundary_spacing_m,
                                           margin_m=params.border_margin_m))
    verts = vor.vertices
    ridges = vor.ridge_vertices
    inside = shapely.contains_xy(border, verts[:, 0], verts[:, 1])
    ridges = ridges[inside[ridges[:, 0]] & inside[ridges[:, 1]]]
    segs = verts[ridges]
    bad = np.zeros(len(ridges), dtype=bool)
    hit, _ = ws.tree.query(shapely.linestrings(segs), predicate="intersects")
    bad[np.unique(hit)] = True
    circles = [o for o in ws.obstacles if isinstance(o, Circle)]
    c = np.array([o.center for o in circles]).reshape(-1, 2)
    r = np.array([o.radius_m for o in circles])
    others = [o.geometry() for o in ws.obstacles if not isinstance(o, Circle)]

    def d_min(p):
        d = np.full(len(p), np.inf)
        if circles:
            d = np.maximum((np.linalg.norm(p[:, None] - c[None], axis=2) - r).min(axis=1), 0)
        for g in others:
            d = np.minimum(d, shapely.distance(g, shapely.points(p)))
        return d

    if params.prune_narrow:
        need = params.min_nominal_length_m / (params.alpha * math.sqrt(3.0))
        edge = np.minimum(np.minimum(d_min(segs[:, 0]), d_min(segs[:, 1])),
                          d_min(segs.mean(axis=1)))
        bad |= edge < need
    return ridges[~bad], segs[bad]


@pytest.mark.parametrize("prune_narrow", [True, False])
@pytest.mark.parametrize("world", ["ws1 0", "ws1 3", "mixed 0", "ws3"])
def test_kept_and_removed_edges_are_the_plain_computation(world, prune_narrow):
    # without prune_narrow, an edge ending just outside a circle is kept: the short cut
    # for ridges ending inside a circle must not take it for one
    ws = {"ws1 0": lambda: ws1(0), "ws1 3": lambda: ws1(3),
          "mixed 0": lambda: load_workspace(SHIPPED_WORKSPACES / "examples"
                                            / "mixed_generated.yaml", condition=0),
          "ws3": lambda: load_workspace(SHIPPED_WORKSPACES / "ws3_two_passages.yaml")}[world]()
    params = P.replace(prune_narrow=prune_narrow)
    rm = voronoi_path(ws, params, prune_sites=False)
    kept, removed = reference_edges(ws, params)
    assert np.array_equal(rm.edges, kept)                    # same edges, same order
    assert np.array_equal(rm.removed_edges, removed)


# ---------------------------------------------------------------- reference points
def plain_reference_points(ws: Workspace, border, spacing: float, margin: float):
    """The border and each obstacle (clipped to the bounds + margin + 4 spacings) sampled
    one by one, every ``length / n`` metres, n = max(8, ceil(length / spacing))."""
    region = ws.bounds.polygon.buffer(margin + 4 * spacing, join_style="mitre")
    chunks = []
    for g in [border, *ws.geometries]:
        if g is not border and not region.contains(g):
            g = g.intersection(region)
            if g.is_empty:
                continue
        length = g.boundary.length
        n = max(8, math.ceil(length / spacing))
        dists = np.linspace(0.0, length, n, endpoint=False)
        chunks.append(shapely.get_coordinates(
            shapely.line_interpolate_point(g.boundary, dists)))
    return np.unique(np.round(np.concatenate(chunks), 9), axis=0)


@pytest.mark.parametrize("make", [
    lambda: ws1(0), lambda: scaled_ws1(120, 1),
    lambda: Workspace(name="clipped", bounds=Bounds(0, 20, 0, 20), start=(2.0, 10.0),
                      goal=(18.0, 10.0), obstacles=(
                          Circle((10.0, 10.0), 1.0), Circle((200.0, 10.0), 1.0),
                          Rectangle((-50.0, 5.0), (60.0, 6.0)))),
    lambda: Workspace(name="empty", bounds=Bounds(0, 20, 0, 20), start=(2.0, 10.0),
                      goal=(18.0, 10.0)),
])
def test_reference_points_are_the_one_by_one_sampling(make):
    ws = make()
    border = virtual_border(ws, P.border_margin_m)
    got = reference_points(ws, border, SPACING, margin_m=P.border_margin_m)
    assert np.array_equal(got, plain_reference_points(ws, border, SPACING,
                                                      P.border_margin_m))
