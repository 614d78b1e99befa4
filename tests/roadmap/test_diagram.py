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
from scipy.spatial import Voronoi, cKDTree

import prtv_bench.roadmap.voronoi as voronoi_module
from prtv_bench.params import PlannerParams
from prtv_bench.roadmap.diagram import (
    DiagramError,
    VoronoiDiagram,
    circumcentres,
    delaunay_triangles,
    voronoi_diagram,
)
from prtv_bench.roadmap.voronoi import NoRoadmapPath, voronoi_path
from prtv_bench.workspace import Bounds, Workspace
from prtv_bench.workspace.loader import load_workspace


def qhull_diagram(points: np.ndarray) -> VoronoiDiagram:
    """Qhull's finite ridges in the form of voronoi_diagram (the reference)."""
    vor = Voronoi(points)
    ridges = np.array(vor.ridge_vertices, dtype=int).reshape(-1, 2)
    finite = (ridges >= 0).all(axis=1)
    return VoronoiDiagram(vor.vertices, ridges[finite],
                          np.asarray(vor.ridge_points)[finite])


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
                                    np.column_stack([np.arange(10.0), 2 * np.arange(10.0)])],
                         ids=["none", "two", "collinear"])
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
    """The same route as the roadmap on Qhull's diagram: the same length to rounding and
    the same curve (Hausdorff distance), on worlds of circles, polygons and rectangles."""
    ws = load_workspace(SHIPPED_WORKSPACES / name, condition=condition)
    params = PlannerParams(prune_narrow=prune_narrow)
    ours = voronoi_path(ws, params).path
    monkeypatch.setattr(voronoi_module, "voronoi_diagram", qhull_diagram)
    theirs = voronoi_path(ws, params).path
    la, lb = shapely.LineString(ours), shapely.LineString(theirs)
    assert math.isclose(la.length, lb.length, rel_tol=1e-12)
    assert la.hausdorff_distance(lb) <= 1e-9
