"""The Voronoi diagram of the reference points, from GEOS's Delaunay triangulation.

The Voronoi diagram of a point set is the dual of its Delaunay triangulation (Aurenhammer,
"Voronoi diagrams - a survey of a fundamental geometric data structure", ACM Computing
Surveys 23(3), 1991, Sec. 3): every Delaunay triangle gives a Voronoi vertex, the centre of
its circumcircle, and every Delaunay edge shared by two triangles gives the finite Voronoi
ridge between their two centres, the set of points equidistant from the edge's two ends.
An edge of the convex hull belongs to one triangle only; its ridge runs to infinity and the
roadmap, which keeps only ridges with both ends inside the virtual border, has no use for
it, so it is not returned.

Why not ``scipy.spatial.Voronoi`` (Qhull), which the roadmap used before: ``import
scipy.spatial`` also loads ``scipy.sparse`` and ``scipy.linalg``, 0.3-0.6 s on this
project's 2-core machine, and that was most of the start-up of every ``prtv-bench plan``;
the triangulation GEOS computes through shapely (already loaded for the obstacles) is
faster, too: ``python benchmarks/roadmap_scaling.py --diagram --repeat 9`` printed 4.0
against Qhull's 4.8 ms on the 1,021 reference points of workspace 1, 36 against 66 ms on
the 8,057 of 400 circles, 164 against 375 ms on 20,000 random points (the two alternating
in one process, this diagram whole: triangulation, centres, contraction).

Degenerate input: four or more reference points on one circle (the corner of a border
sampled every 0.5 m, two walls sampled at the same positions) have several valid
triangulations, and GEOS picks one: their triangles share one circumcentre up to rounding,
joined by ridges of (nearly) zero length. Those ridges are contracted
(:func:`_merge_cocircular`), so the group is one Voronoi vertex, as Qhull returns it.
Voronoi vertices are computed here, so they differ from Qhull's in the last bits: the
roadmap's paths had the same nodes on the shipped worlds, at most 6.0e-14 m apart, and on
the hard and random worlds of 40-400 circles, at most 3.6e-13 m (docs/planner.md;
``tests/roadmap/test_diagram.py`` checks 7 of those worlds).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.errors import GEOSException

log = logging.getLogger(__name__)


class DiagramError(ValueError):
    """The points have no Voronoi diagram with a finite ridge (collinear, or too few)."""


class TriangulationFailed(DiagramError):
    """GEOS could not triangulate the points (its own error, not a property of them)."""


@dataclass(frozen=True)
class VoronoiDiagram:
    """Voronoi vertices and finite ridges of a point set (what the roadmap reads of it)."""

    vertices: np.ndarray        # (t, 2) circumcentres, one per Delaunay triangle
    ridge_vertices: np.ndarray  # (m, 2) vertex numbers of each finite ridge
    ridge_points: np.ndarray    # (m, 2) the two input points each ridge separates


def delaunay_triangles(points: np.ndarray) -> np.ndarray:
    """(t, 3) input-point numbers of the Delaunay triangles of ``points`` (n, 2); GEOS's
    triangulation (``shapely.delaunay_triangles``, tolerance 0).

    GEOS returns the triangles as polygons of the input coordinates themselves; each corner
    is mapped back to its point number by an exact lookup. A point given twice is one
    point to GEOS, and its corners get the lower of its numbers (the roadmap's reference
    points are distinct anyway). Raises :class:`DiagramError` when there is no triangle
    (fewer than three points, or all collinear), for non-finite coordinates and when GEOS
    itself fails.
    """
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 3:
        raise DiagramError(f"{len(pts)} points have no triangulation")
    if not np.isfinite(pts).all():
        raise DiagramError("non-finite coordinates")
    try:
        parts = shapely.get_parts(shapely.delaunay_triangles(shapely.multipoints(pts)))
    except GEOSException as err:
        raise TriangulationFailed(f"the triangulation failed ({err})") from None
    if not len(parts):
        raise DiagramError("the points are collinear: no triangle")
    corners = shapely.get_coordinates(parts).reshape(len(parts), 4, 2)[:, :3]
    # complex keys sort like (x, y) pairs, so one searchsorted maps every corner
    keys = pts[:, 0] + 1j * pts[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    wanted = (corners[..., 0] + 1j * corners[..., 1]).ravel()
    at = np.minimum(np.searchsorted(sorted_keys, wanted), len(pts) - 1)
    if not (sorted_keys[at] == wanted).all():
        raise DiagramError("the triangulation returned a point that is not an input point")
    return order[at].reshape(-1, 3)


def circumcentres(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(t, 2) centres of the circumcircles of ``triangles`` (t, 3) over ``points``.

    With b' = b - a and c' = c - a: centre = a + (c'_y|b'|² - b'_y|c'|², b'_x|c'|² -
    c'_x|b'|²) / (2 (b'_x c'_y - b'_y c'_x)); relative to a corner, so that the rounding
    is that of the triangle's size, not of its distance from the origin. A degenerate
    (zero-area) triangle gets a non-finite centre.
    """
    a = points[triangles[:, 0]]
    b = points[triangles[:, 1]] - a
    c = points[triangles[:, 2]] - a
    b2 = (b * b).sum(axis=1)
    c2 = (c * c).sum(axis=1)
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (c[:, 1] * b2 - b[:, 1] * c2) / d
        uy = (b[:, 0] * c2 - c[:, 0] * b2) / d
    return a + np.column_stack([ux, uy])


def voronoi_diagram(points: np.ndarray) -> VoronoiDiagram:
    """The Voronoi diagram of ``points`` (n, 2): its vertices and its finite
    ridges, in the order of the Delaunay edges (by their smaller, then larger point number).

    When GEOS itself fails on points that do have a triangulation (JTS, which GEOS ports,
    has a report of a "could not locate vertex" failure on finite input at tolerance 0;
    none was met here in 3,000 fuzzed inputs), Qhull's diagram is used instead, through
    ``scipy.spatial`` (loaded only then), with a warning: a plan of such a world still gets
    its roadmap, the same one on every run. Raises :class:`DiagramError` as
    :func:`delaunay_triangles` does otherwise.
    """
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    try:
        tri = delaunay_triangles(pts)
    except TriangulationFailed as err:
        log.warning("%s; the roadmap uses Qhull's Voronoi diagram instead", err)
        return qhull_diagram(pts)
    vertices = circumcentres(pts, tri)
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    owner = np.tile(np.arange(len(tri)), 3)
    lo, hi = edges.min(axis=1), edges.max(axis=1)
    key = lo.astype(np.int64) * len(pts) + hi
    order = np.argsort(key, kind="stable")
    key, owner, lo, hi = key[order], owner[order], lo[order], hi[order]
    shared = np.flatnonzero(key[1:] == key[:-1])    # an edge is in one or two triangles
    ridges = np.column_stack([owner[shared], owner[shared + 1]])
    sites = np.column_stack([lo[shared], hi[shared]])
    finite = np.isfinite(vertices).all(axis=1)
    keep = finite[ridges[:, 0]] & finite[ridges[:, 1]]
    ridges, sites = ridges[keep], sites[keep]
    ridges, sites = _merge_cocircular(vertices, ridges, sites, pts)
    return VoronoiDiagram(vertices=vertices, ridge_vertices=ridges, ridge_points=sites)


def qhull_diagram(points: np.ndarray) -> VoronoiDiagram:
    """Qhull's Voronoi diagram of ``points`` (``scipy.spatial.Voronoi``): its vertices
    and finite ridges, the form :func:`voronoi_diagram` returns (Qhull merges cocircular
    groups itself). Raises :class:`DiagramError` when Qhull fails."""
    from scipy.spatial import QhullError, Voronoi

    try:
        vor = Voronoi(points)
    except (QhullError, ValueError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise DiagramError(f"Qhull failed: {first}") from None
    ridges = np.asarray(vor.ridge_vertices, dtype=np.int64).reshape(-1, 2)
    finite = (ridges >= 0).all(axis=1)
    return VoronoiDiagram(vertices=vor.vertices, ridge_vertices=ridges[finite],
                          ridge_points=np.asarray(vor.ridge_points, dtype=np.int64)[finite])


#: a ridge shorter than this fraction of the distance between the two points it separates
#: joins two triangles of one (co)circle: its ends are one Voronoi vertex
MERGE_RATIO = 1e-9


def _merge_cocircular(vertices: np.ndarray, ridges: np.ndarray, sites: np.ndarray,
                      points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ridges with the ends of every (nearly) zero-length ridge made one vertex, the
    lowest-numbered of its group, and the zero-length ridges dropped.

    Four or more points on one circle (exactly, as the corner of a border sampled every
    0.5 m is) are one Voronoi vertex, which Qhull returns once; a triangulation splits them
    into triangles whose centres agree to rounding. Left apart, those copies would crowd
    the ``_CONNECT_K`` nearest vertices that start and goal connect to (a goal in the corner
    of the mixed example world lost its shortest link so), and lengthen the graph.
    """
    seg = vertices[ridges]
    length = np.hypot(*(seg[:, 1] - seg[:, 0]).T)
    span = np.hypot(*(points[sites[:, 1]] - points[sites[:, 0]]).T)
    short = length <= MERGE_RATIO * span
    if not short.any():
        return ridges, sites
    a, b = ridges[short, 0], ridges[short, 1]
    label = np.arange(len(vertices))
    while True:     # every group settles on its lowest vertex number (connected components
        la, lb = label[a], label[b]                 # by hooking roots, then shortcutting)
        if np.array_equal(la, lb):
            break
        low = np.minimum(la, lb)
        np.minimum.at(label, la, low)               # a root takes the lower root it meets
        np.minimum.at(label, lb, low)
        while True:
            jumped = label[label]
            if np.array_equal(jumped, label):
                break
            label = jumped
    ridges = label[ridges[~short]]
    sites = sites[~short]
    apart = ridges[:, 0] != ridges[:, 1]
    return ridges[apart], sites[apart]
