"""The Voronoi diagram from GEOS's Delaunay triangulation (roadmap.diagram), against Qhull's
(scipy.spatial.Voronoi, which the roadmap used before and which stays installed for the
simulation): the same finite ridges on random points, the same Voronoi paths on the shipped
worlds, and the degenerate inputs a roadmap meets (cocircular and collinear points)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from plan_checks import SHIPPED_WORKSPACES
from scipy.spatial import cKDTree

import prtv_bench.roadmap.voronoi as voronoi_module
from prtv_bench.params import PlannerParams
from prtv_bench.roadmap.diagram import (
    DiagramError,
    VoronoiDiagram,
    _merge_cocircular,
    circumcentres,
    delaunay_triangles,
    qhull_diagram,
    voronoi_diagram,
)
from prtv_bench.roadmap.voronoi import NoRoadmapPath, voronoi_path
from prtv_bench.workspace import Bounds, Circle, Workspace
from prtv_bench.workspace.loader import load_workspace


def ridge_segments(d: VoronoiDiagram) -> np.ndarray:
    """(m, 4) ridge end coordinates, each ridge's ends in (x, y) order."""
    seg = d.vertices[d.ridge_vertices]                          # (m, 2, 2)
    swap = (seg[:, 0, 0] > seg[:, 1, 0]) | ((seg[:, 0, 0] == seg[:, 1, 0])
                                            & (seg[:, 0, 1] > seg[:, 1, 1]))
    seg[swap] = seg[swap, ::-1]
    return seg.reshape(-1, 4)


def assert_same_ridges(a: VoronoiDiagram, b: VoronoiDiagram, tol: float) -> None:
    """Every ridge of ``a`` is one of ``b`` (ends within ``tol``) and vice versa, one to
    one, separating the same two input points."""
    sa, sb = ridge_segments(a), ridge_segments(b)
    assert len(sa) == len(sb)
    dist, idx = cKDTree(sb).query(sa)
    assert dist.max() <= tol
    assert len(np.unique(idx)) == len(idx)
    pa = np.sort(a.ridge_points, axis=1)
    pb = np.sort(b.ridge_points, axis=1)
    assert np.array_equal(pa, pb[idx])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 300),
       scale=st.sampled_from([1e-3, 1.0, 50.0, 1e4]))
def test_ridges_are_qhulls_on_random_points(seed, n, scale):
    rng = np.random.default_rng(seed)
    pts = (rng.random((n, 2)) + rng.uniform(-100, 100, size=2)) * scale
    assert_same_ridges(voronoi_diagram(pts), qhull_diagram(pts), tol=1e-7 * scale)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_circumcentre_is_equidistant_from_its_corners(seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(3, 2)) * rng.uniform(1e-3, 1e3)
    u, v = pts[1] - pts[0], pts[2] - pts[0]
    area2 = abs(u[0] * v[1] - u[1] * v[0])
    scale = np.ptp(pts, axis=0).max()
    if area2 < 1e-6 * scale * scale:
        return          # nearly collinear: the centre is far away and ill-conditioned
    c = circumcentres(pts, np.array([[0, 1, 2]]))[0]
    r = np.linalg.norm(pts - c, axis=1)
    assert np.ptp(r) <= 1e-9 * r.max()


def test_triangles_name_the_input_points():
    rng = np.random.default_rng(3)
    pts = rng.random((50, 2))
    tri = delaunay_triangles(pts)
    assert tri.min() >= 0 and tri.max() < 50
    # every point is a corner, and the triangles tile the convex hull
    assert set(tri.ravel().tolist()) == set(range(50))
    u, v = pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]]
    areas = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    assert math.isclose(areas.sum(), shapely.MultiPoint(pts).convex_hull.area, rel_tol=1e-12)


def test_cocircular_points_are_one_vertex_as_in_qhull():
    # a square lattice: every cell's four corners lie on one circle; GEOS's triangulation
    # gives two triangles with one centre, and the ridge between them is contracted
    xs, ys = np.meshgrid(np.arange(6.0), np.arange(5.0))
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    d = voronoi_diagram(pts)
    seg = d.vertices[d.ridge_vertices]
    length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    # the finite ridges: the inner lattice lines at half-integers, one unit each
    assert np.allclose(length, 1.0, rtol=1e-12)
    used = np.unique(d.ridge_vertices)
    assert len(used) == 5 * 4                                   # one per lattice cell
    assert np.allclose(d.vertices[used] % 1.0, 0.5)
    ours = shapely.union_all(shapely.linestrings(seg))
    ref = qhull_diagram(pts)
    theirs = shapely.union_all(shapely.linestrings(ref.vertices[ref.ridge_vertices]))
    assert ours.symmetric_difference(theirs).length < 1e-9
    assert math.isclose(ours.length, theirs.length, rel_tol=1e-12)


@pytest.mark.parametrize("points", [np.zeros((0, 2)), np.array([[0.0, 0.0], [1.0, 1.0]]),
                                    np.column_stack([np.arange(10.0), 2 * np.arange(10.0)]),
                                    np.array([[0.0, 0.0], [1.0, 0.0], [0.0, np.nan]]),
                                    np.array([[0.0, 0.0], [1.0, 0.0], [np.inf, 1.0]])],
                         ids=["none", "two", "collinear", "nan", "inf"])
def test_points_without_a_triangle_raise(points):
    with pytest.raises(DiagramError):
        voronoi_diagram(points)


def test_a_roadmap_on_collinear_reference_points_says_why(monkeypatch):
    # no world of the schema samples only collinear points (every border is a polygon), so
    # the sampling is replaced: the roadmap's error names the diagram's reason
    ws = Workspace(name="empty", bounds=Bounds(0, 10, 0, 10), start=(1.0, 5.0),
                   goal=(9.0, 5.0))
    monkeypatch.setattr(voronoi_module, "sample_reference_points", lambda *a, **k: (
        np.column_stack([np.arange(8.0), np.zeros(8)]), True))
    with pytest.raises(NoRoadmapPath, match="Voronoi diagram failed: the points are collinear"):
        voronoi_path(ws, PlannerParams())


WORLDS = [("ws1_random_circles.yaml", c) for c in (0, 5, 11, 13)] + [
    ("ws2_zigzag.yaml", None), ("ws3_two_passages.yaml", None),
    ("examples/mixed_generated.yaml", 0)]


@pytest.mark.parametrize("prune_narrow", [True, False])
@pytest.mark.parametrize("name, condition", WORLDS)
def test_voronoi_paths_are_those_of_qhulls_diagram(name, condition, prune_narrow, monkeypatch):
    """The same route as the roadmap on Qhull's diagram, on worlds of circles, polygons and
    rectangles: the same path nodes, each within 1e-12 m of Qhull's (6.0e-14 m measured on
    these), the same length to rounding."""
    ws = load_workspace(SHIPPED_WORKSPACES / name, condition=condition)
    params = PlannerParams(prune_narrow=prune_narrow)
    ours = voronoi_path(ws, params).path
    monkeypatch.setattr(voronoi_module, "voronoi_diagram", qhull_diagram)
    theirs = voronoi_path(ws, params).path
    assert ours.shape == theirs.shape
    assert np.abs(ours - theirs).max() <= 1e-12
    la, lb = shapely.LineString(ours), shapely.LineString(theirs)
    assert math.isclose(la.length, lb.length, rel_tol=1e-12)


def union_find_labels(n: int, pairs: np.ndarray) -> np.ndarray:
    """The lowest member of each vertex's group (groups: connected by ``pairs``)."""
    parent = list(range(n))

    def root(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b in pairs.tolist():
        ra, rb = root(a), root(b)
        parent[max(ra, rb)] = min(ra, rb)
    return np.array([root(v) for v in range(n)])


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 300))
def test_zero_length_ridges_are_contracted_to_the_lowest_vertex_of_their_group(seed, n):
    # vertices on a few points: a ridge between two vertices on one point has length 0
    rng = np.random.default_rng(seed)
    where = rng.integers(0, max(1, n // 5), n)
    vertices = np.column_stack([where.astype(float), np.zeros(n)])
    m = 3 * n
    ridges = rng.integers(0, n, (m, 2))
    ridges = ridges[ridges[:, 0] != ridges[:, 1]]
    points = np.array([[0.0, 0.0], [1.0, 0.0]])
    sites = np.tile([0, 1], (len(ridges), 1))
    got, got_sites = _merge_cocircular(vertices, ridges, sites, points)
    short = where[ridges[:, 0]] == where[ridges[:, 1]]
    label = union_find_labels(n, ridges[short])
    want = label[ridges[~short]]
    want = want[want[:, 0] != want[:, 1]]
    assert np.array_equal(got, want)
    assert len(got_sites) == len(got)


def test_a_long_chain_of_zero_length_ridges_numbered_at_random_is_one_vertex():
    # the numbering of a chain decides how many rounds label propagation takes: pushing
    # labels along ridges took 27,447 rounds (29 s) here; hooking roots and shortcutting
    # takes a dozen
    rng = np.random.default_rng(0)
    n = 100_000
    order = rng.permutation(n)
    ridges = np.column_stack([order[:-1], order[1:]])
    got, _ = _merge_cocircular(np.zeros((n, 2)), ridges, np.tile([0, 1], (n - 1, 1)),
                               np.array([[0.0, 0.0], [1.0, 0.0]]))
    assert len(got) == 0            # one vertex: every ridge is gone


@pytest.mark.parametrize("offset", [1e4, 1e5])
def test_a_world_moved_far_from_the_origin_has_the_same_voronoi_path(offset):
    # the centres are computed relative to a triangle's corner, so moving the world moves
    # the path by the same amount (Qhull's vertices drifted by decimetres there)
    ws = load_workspace(SHIPPED_WORKSPACES / "ws1_random_circles.yaml", condition=0)
    b = ws.bounds
    moved = Workspace(name="moved", bounds=Bounds(b.x_min + offset, b.x_max + offset,
                                                  b.y_min + offset, b.y_max + offset),
                      start=(ws.start[0] + offset, ws.start[1] + offset),
                      goal=(ws.goal[0] + offset, ws.goal[1] + offset),
                      obstacles=tuple(Circle((o.center[0] + offset, o.center[1] + offset),
                                             o.radius_m) for o in ws.obstacles))
    here = voronoi_path(ws, PlannerParams()).path
    there = voronoi_path(moved, PlannerParams()).path - offset
    assert here.shape == there.shape
    assert np.abs(here - there).max() <= 1e-9 * offset


def test_a_geos_failure_falls_back_to_qhulls_diagram(monkeypatch, caplog):
    """GEOS failing on points that have a triangulation (not met here, reported for JTS):
    the roadmap takes Qhull's diagram, with a warning, and plans the same path."""
    from shapely.errors import GEOSException

    import prtv_bench.roadmap.diagram as diagram

    ws = load_workspace(SHIPPED_WORKSPACES / "ws1_random_circles.yaml", condition=0)
    ours = voronoi_path(ws, PlannerParams()).path

    def fail(*args, **kwargs):
        raise GEOSException("LocateFailureException: Could not locate vertex.")

    monkeypatch.setattr(diagram.shapely, "delaunay_triangles", fail)
    with caplog.at_level("WARNING", logger="prtv_bench.roadmap.diagram"):
        fallback = voronoi_path(ws, PlannerParams()).path
    assert "Qhull's Voronoi diagram instead" in caplog.text
    assert fallback.shape == ours.shape
    assert np.abs(fallback - ours).max() <= 1e-12
