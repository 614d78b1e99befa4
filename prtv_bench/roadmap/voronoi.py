"""VoronoiPath (Algorithm 1 line 1): a rough trajectory along the generalized Voronoi diagram.

Following Sec. III-B and docs/planner.md:

1. Reference points are spaced (``boundary_spacing_m``) along every obstacle boundary and
   along the *virtual border*: the convex hull of start, goal and the obstacles' bounding box
   padded by ``border_margin_m``, clipped to the workspace bounds (the robot can never use
   space outside the bounds, so the border never lies outside them).
2. In large worlds (over :data:`PRUNE_SITES_ABOVE` reference points) the points that are
   nobody's nearest one anywhere the roadmap may go are left out of the diagram
   (:func:`hidden_sites`: deep inside an obstacle, or far outside the border). This cannot
   change a kept edge (proof there); it shrinks the triangulation's input and the diagram by about a
   third in random-circle worlds at the density of workspace 1.
3. Their Voronoi diagram (:func:`~prtv_bench.roadmap.diagram.voronoi_diagram`, the dual of
   GEOS's Delaunay triangulation); finite ridges with both ends inside the border and no
   intersection with an obstacle become graph edges weighted by their length.
4. With ``prune_narrow`` the edges whose clearance is below what L̂_min needs under eq. (5),
   L̂_min / (α·√3), are dropped too, so Dijkstra routes around gaps the robot cannot pass.
5. Start and goal connect to up to ``_CONNECT_K`` nearest vertices they see without crossing
   an obstacle; Dijkstra (:func:`~prtv_bench.roadmap.graph.shortest_path`) gives the path.
   No path raises :class:`NoRoadmapPath`.

Clearance d_min(V, Q) is the distance to the nearest obstacle, as in the paper; the
workspace boundary is not an obstacle for eq. (5) (the virtual border already keeps the
Voronoi path away from it, and the search keeps every foot inside the bounds). A world
without obstacles has infinite clearance, so eq. (5) gives L̂_max. :func:`clearance`
computes it with a KD-tree over the circle centres at every world size; its values are
bit for bit those of the brute-force minimum over all circles
(:meth:`Workspace.distance_to_obstacles`), see :class:`ClearanceIndex`.

Cost per step (what it is linear in): reference points in the obstacles' perimeter; the
triangulation (n log n), the border test, the obstacle test (STRtree) and the graph in the
number of ridges (about three per reference point); clearance in the ridges it is asked for
times log(circles); Dijkstra in the kept edges times log(vertices).

No scipy on this path (docs/planner.md, "The roadmap without scipy"): ``import
scipy.spatial`` loads ``scipy.sparse`` and ``scipy.linalg`` too, 0.3-0.6 s that made up most
of a ``prtv-bench plan``; the diagram comes from GEOS (through shapely), the KD-tree from
pykdtree (:mod:`prtv_bench.kdtree`), Dijkstra from :mod:`.graph`.
"""

from __future__ import annotations

import logging
import math
import time
import weakref
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from prtv_bench.errors import PlanningError, PlanningTimeout
from prtv_bench.kdtree import KDTree, circle_signed_distance
from prtv_bench.params import PlannerParams
from prtv_bench.roadmap.diagram import DiagramError, voronoi_diagram
from prtv_bench.roadmap.graph import shortest_path
from prtv_bench.workspace import Workspace
from prtv_bench.workspace.model import CIRCLE_QUAD_SEGS, Circle

log = logging.getLogger(__name__)

_CONNECT_K = 8
#: nearest circle centres a clearance query looks at first (then 4x as many, until sure):
#: 4 is the fastest of 1-8 at 40 and at 400 circles (27 ms for the 15,000 Voronoi vertices
#: of 400 circles, 59 ms with 16)
_KDTREE_K = 4
#: a shapely circle (``Circle.geometry``: ``4 · CIRCLE_QUAD_SEGS`` chords, vertices on the
#: circle) contains the concentric disk of this fraction of its radius (its inscribed
#: circle, r·cos(π / 128)), less a 1e-9 relative margin for the vertices' rounding
INSCRIBED_FRACTION = math.cos(math.pi / (4 * CIRCLE_QUAD_SEGS)) * (1.0 - 1e-9)
#: slack (m) for the rounding of reference points to 1e-9 m and of distances, in
#: :func:`hidden_sites`
_SITE_SLACK_M = 1e-6


#: the message of :class:`NoRoadmapPath` when the graph was built and has no route (the
#: other messages say why there was no graph to search)
NO_ROUTE = "no roadmap path from start to goal"


class NoRoadmapPath(PlanningError):
    """The Voronoi roadmap has no path from start to goal."""


@dataclass(frozen=True)
class Roadmap:
    """The Voronoi diagram kept for plotting, and the path found on it."""

    vertices: np.ndarray          # (n, 2) Voronoi vertices kept as graph nodes
    edges: np.ndarray             # (m, 2) vertex index pairs kept as graph edges
    removed_edges: np.ndarray     # (k, 2, 2) finite ridges dropped (obstacle / narrow)
    path: np.ndarray              # (p, 2) start, Voronoi vertices..., goal
    border: BaseGeometry


class ClearanceIndex:
    """Exact d_min queries for one workspace.

    Circles: :func:`prtv_bench.kdtree.circle_signed_distance` from the 4 nearest centres
    first (more where they do not prove the minimum), the same floats as the brute force
    of :meth:`Workspace.distance_to_obstacles`; a point costs O(k log n) instead of O(n):
    the brute force over 160-200 circles (Voronoi vertices and ridge midpoints) was half of
    the roadmap's time.

    Other obstacles (rectangles, polygons): shapely's nearest-geometry query on an STRtree,
    as the workspace does it.
    """

    def __init__(self, workspace: Workspace) -> None:
        circles = [o for o in workspace.obstacles if isinstance(o, Circle)]
        self.centers = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
        self.radii = np.array([c.radius_m for c in circles], dtype=float)
        self.r_max = float(self.radii.max()) if len(circles) else 0.0
        self.tree = KDTree(self.centers) if len(circles) else None
        self.any_obstacle = bool(workspace.obstacles)
        others = workspace.geometries[[not isinstance(o, Circle) for o in workspace.obstacles]] \
            if workspace.obstacles else np.array([], dtype=object)
        self.others = shapely.STRtree(others) if len(others) else None

    def circle_signed_distance(self, pts: np.ndarray) -> np.ndarray:
        """min over circles of ``‖p - c‖ - r`` per point (negative inside a circle; ``inf``
        without circles): the brute force's value, found through the KD-tree."""
        pts = np.atleast_2d(np.asarray(pts, dtype=float))
        if self.tree is None or not len(pts):
            return np.full(len(pts), np.inf)
        return circle_signed_distance(self.tree, self.radii, pts, _KDTREE_K)

    def distance(self, pts: np.ndarray, signed: np.ndarray | None = None) -> np.ndarray:
        """d_min per point: 0 inside an obstacle, ``inf`` without obstacles. ``signed`` is
        :meth:`circle_signed_distance` of ``pts`` when the caller has it already."""
        pts = np.atleast_2d(np.asarray(pts, dtype=float))
        out = np.full(len(pts), np.inf)
        if not self.any_obstacle or not len(pts):
            return out
        if self.tree is not None:
            if signed is None:
                signed = self.circle_signed_distance(pts)
            out = np.maximum(signed, 0.0)
        if self.others is not None:
            idx, dist = self.others.query_nearest(shapely.points(pts), return_distance=True,
                                                  all_matches=False)
            d_other = np.full(len(pts), np.inf)
            np.minimum.at(d_other, idx[0], dist)
            out = np.minimum(out, d_other)
        return out

    def surely_inside_circle(self, signed: np.ndarray) -> np.ndarray:
        """Points (given by their :meth:`circle_signed_distance`) that lie inside the
        inscribed disk of some circle's polygon, hence inside that obstacle's geometry."""
        return signed < -self.r_max * (1.0 - INSCRIBED_FRACTION)

    def circle_depth(self, signed: np.ndarray) -> np.ndarray:
        """A lower bound of each point's distance to the boundary of a circle polygon it
        lies in (0 or negative when it lies in none): the depth in the inscribed disk of the
        nearest-edged circle, r_j·f - ‖p - c_j‖ >= -(‖p - c_j‖ - r_j) - r_max (1 - f)."""
        return -signed - self.r_max * (1.0 - INSCRIBED_FRACTION)


_INDEXES: weakref.WeakKeyDictionary[Workspace, ClearanceIndex] = weakref.WeakKeyDictionary()


def clearance_index(workspace: Workspace) -> ClearanceIndex:
    """The :class:`ClearanceIndex` of ``workspace`` (built once, dropped with it)."""
    index = _INDEXES.get(workspace)
    if index is None:
        index = _INDEXES[workspace] = ClearanceIndex(workspace)
    return index


def clearance(workspace: Workspace, points: np.ndarray) -> np.ndarray:
    """d_min(p, Q): distance of each point to the nearest obstacle (see module doc)."""
    return clearance_index(workspace).distance(points)


def virtual_border(workspace: Workspace, margin_m: float) -> BaseGeometry:
    """Convex hull of start, goal and the padded obstacle bounding box, inside the bounds."""
    pts = [workspace.start, workspace.goal]
    if len(workspace.geometries):
        x0, y0, x1, y1 = shapely.total_bounds(workspace.geometries)
        pts += [(x0 - margin_m, y0 - margin_m), (x1 + margin_m, y0 - margin_m),
                (x1 + margin_m, y1 + margin_m), (x0 - margin_m, y1 + margin_m)]
    hull = shapely.MultiPoint(pts).convex_hull.buffer(margin_m, join_style="mitre")
    border = shapely.intersection(hull, workspace.bounds.polygon)
    if border.is_empty or border.area <= 0:
        border = workspace.bounds.polygon
    return border


#: more reference points than this make the diagram's run time unbounded by any deadline (the
#: border and the obstacles together; checked before any point is sampled)
MAX_REFERENCE_POINTS = 400_000
#: above this many reference points, :func:`voronoi_path` leaves the :func:`hidden_sites`
#: out (every shipped workspace has at most 1,263: their plans stay bit for bit the same;
#: 400 random circles have ~8,000, a third of them hidden: the roadmap is 1.2x faster)
PRUNE_SITES_ABOVE = 2_000


def _boundary_samples(geoms: np.ndarray, spacing: float) -> tuple[np.ndarray, int]:
    """Points every ``spacing`` metres along the boundary of each geometry (at least 8 per
    geometry), in order, and their number. One shapely call for all geometries; the
    points are those of sampling each boundary on its own (the same distances
    ``linspace(0, length, n, endpoint=False)``, the same GEOS interpolation)."""
    boundaries = shapely.boundary(geoms)
    lengths = shapely.length(boundaries)
    counts = np.maximum(8, np.ceil(lengths / spacing)).astype(int)
    total = int(counts.sum())
    if total > MAX_REFERENCE_POINTS:
        raise NoRoadmapPath(f"workspace too detailed for the roadmap (over "
                            f"{MAX_REFERENCE_POINTS:,} reference points at "
                            f"{spacing:g} m spacing)")
    dists = np.concatenate([np.linspace(0.0, length, n, endpoint=False)
                            for length, n in zip(lengths.tolist(), counts.tolist(),
                                                 strict=True)])
    pts = shapely.line_interpolate_point(np.repeat(boundaries, counts), dists)
    return shapely.get_coordinates(pts), total


def _single_ring(geoms: np.ndarray) -> bool:
    """Every geometry is a polygon without holes: its boundary is one closed ring, so the
    samples of :func:`_boundary_samples` leave no gap longer than the spacing on it."""
    return bool(((shapely.get_type_id(geoms) == 3)
                 & (shapely.get_num_interior_rings(geoms) == 0)).all())


def sample_reference_points(workspace: Workspace, border: BaseGeometry, spacing_m: float, *,
                            margin_m: float = 2.0) -> tuple[np.ndarray, bool]:
    """:func:`reference_points`, and whether every sampled boundary (border and clipped
    obstacles) was a single ring (what :func:`hidden_sites` needs to prune safely)."""
    region = workspace.bounds.polygon.buffer(margin_m + 4 * spacing_m, join_style="mitre")
    shapely.prepare(region)
    geoms = np.asarray(workspace.geometries, dtype=object).copy()
    if len(geoms):
        for i in np.flatnonzero(~shapely.contains(region, geoms)):
            geoms[i] = shapely.intersection(geoms[i], region)
        geoms = geoms[~shapely.is_empty(geoms)]
    sampled = np.concatenate([np.array([border], dtype=object), geoms])
    pts, _ = _boundary_samples(sampled, spacing_m)
    single = _single_ring(sampled)
    return _unique(np.round(pts, 9), axis=0), single


def reference_points(workspace: Workspace, border: BaseGeometry,
                     spacing_m: float, *, margin_m: float = 2.0) -> np.ndarray:
    """Reference points on every obstacle boundary and on the virtual border.

    Obstacles are clipped to the bounds grown by ``margin_m`` + 4 spacings first: the
    robot never leaves the bounds, and an obstacle kilometres long outside them would
    otherwise put millions of collinear points into the diagram (minutes, past any deadline).
    Obstacles inside that region, i.e. every shipped workspace, are sampled unchanged.
    The points are rounded to 1e-9 m and sorted (duplicates dropped).
    """
    return sample_reference_points(workspace, border, spacing_m, margin_m=margin_m)[0]


def hidden_sites(points: np.ndarray, workspace: Workspace, border: BaseGeometry,
                 spacing_m: float) -> np.ndarray:
    """Mask of the reference points that cannot shape any edge the roadmap keeps.

    Kept edges lie in G = border minus the obstacles' interiors (both ends inside the
    convex border, no contact with an obstacle). A reference point x is *hidden* when a
    lower bound of its distance to G exceeds half the spacing (+1e-6 m of slack):

    - x lies in a circle more than ``spacing_m / 2`` from that circle polygon's boundary
      (bound: the depth in its inscribed disk, :meth:`ClearanceIndex.circle_depth`);
      the points of overlapping circles' boundaries buried in a neighbour, 25-34 % of all
      in random-circle worlds (``tests/roadmap/test_site_pruning.py`` counts them);
    - or x lies more than ``spacing_m / 2`` outside the border (parts of obstacles
      sticking out of it).

    Why removing them changes no kept edge, provided every sampled boundary is a single
    ring (the caller checks; otherwise nothing is hidden): take y in G and a hidden x; the
    segment x→y enters G at a point z of G's boundary, which lies on the border or on an
    obstacle boundary inside the bounds, hence on a sampled ring. The samples along that
    ring are at most one spacing s apart, so one sample a lies within s/2 of z, and a is
    not hidden (its distance to G is at most |a - z| <= s/2). Then
    |x - y| = |x - z| + |z - y| > s/2 + |z - y| >= |a - y|: a kept point is strictly
    nearer to y than x. So every point of G has the same nearest reference points with or
    without the hidden ones, the Voronoi diagram restricted to G is the same, and so are
    the kept edges, their vertices and the graph (its vertex numbering aside). Only the
    ridges inside obstacles, which the roadmap drops anyway, change.
    """
    pts = np.asarray(points, dtype=float)
    bound = np.zeros(len(pts))
    index = clearance_index(workspace)
    if index.tree is not None:
        bound = np.maximum(bound, index.circle_depth(index.circle_signed_distance(pts)))
    outside = ~shapely.contains_xy(border, pts[:, 0], pts[:, 1])
    if outside.any():
        bound[outside] = np.maximum(bound[outside],
                                    shapely.distance(border, shapely.points(pts[outside])))
    return bound > 0.5 * spacing_m + _SITE_SLACK_M


def _unique(values: np.ndarray, axis: int | None = None) -> np.ndarray:
    """``np.unique(values, axis=axis)``: the sorted distinct values. Asked with
    ``return_index`` because numpy 2.3 and later check ``np.ma.is_masked`` on the plain call,
    which imports ``numpy.ma`` (10 ms of every ``plan``'s start-up); the values are the
    same."""
    return np.unique(values, return_index=True, axis=axis)[0]


def _check_deadline(deadline: float | None, stage: str) -> None:
    if deadline is not None and time.perf_counter() > deadline:
        raise PlanningTimeout(f"time limit exceeded during {stage}")


def voronoi_path(workspace: Workspace, params: PlannerParams, *,
                 deadline: float | None = None, prune_sites: bool | None = None) -> Roadmap:
    """VoronoiPath(Q): the shortest start-goal path on the pruned Voronoi graph.

    ``prune_sites`` leaves the :func:`hidden_sites` out of the diagram's input (True), or not
    (False); by default (None) it does so above :data:`PRUNE_SITES_ABOVE` reference points.
    The kept edges are the same either way, but the triangulation of fewer points may name
    a triangle's corners in another order, so a vertex's coordinates may differ in the last
    bits (measured on the path: at most 4.7e-13 m on 120-400 circles; up to 2e-9 m on a
    kept edge where four reference points lie on one circle to within their 1e-9 m
    rounding, whose two triangulations are both valid), and an exact tie between two
    shortest paths may be broken the other way; small worlds therefore keep every
    point.

    The obstacle test of a ridge is skipped when an end lies surely inside a circle
    (:meth:`ClearanceIndex.surely_inside_circle`: it intersects that obstacle), and
    clearance is computed only where it is used (ends and midpoints of ridges still
    kept); both give the same kept and removed edges as testing everything.
    """
    border = virtual_border(workspace, params.border_margin_m)
    points, single = sample_reference_points(workspace, border, params.boundary_spacing_m,
                                             margin_m=params.border_margin_m)
    shapely.prepare(border)
    n_all = len(points)
    if prune_sites is None:
        prune_sites = n_all > PRUNE_SITES_ABOVE
    if prune_sites and single and len(points):
        points = points[~hidden_sites(points, workspace, border, params.boundary_spacing_m)]
    _check_deadline(deadline, "roadmap reference points")
    if len(points) < 4:
        raise NoRoadmapPath("too few reference points for a Voronoi diagram")
    try:
        vor = voronoi_diagram(points)
    except DiagramError as err:
        raise NoRoadmapPath(f"Voronoi diagram failed: {err}") from None
    _check_deadline(deadline, "Voronoi diagram")
    verts = vor.vertices
    ridges = vor.ridge_vertices                             # finite ridges
    inside = shapely.contains_xy(border, verts[:, 0], verts[:, 1])
    ridges = ridges[inside[ridges[:, 0]] & inside[ridges[:, 1]]]
    segs = verts[ridges]                                    # (m, 2, 2)
    index = clearance_index(workspace)
    bad = np.zeros(len(ridges), dtype=bool)
    ends = _unique(ridges)
    signed = np.full(len(verts), np.inf)
    if index.tree is not None and len(ends):
        signed[ends] = index.circle_signed_distance(verts[ends])
        buried = index.surely_inside_circle(signed)
        bad = buried[ridges[:, 0]] | buried[ridges[:, 1]]
    if len(workspace.geometries) and len(ridges):
        test = np.flatnonzero(~bad)
        hit, _ = workspace.tree.query(shapely.linestrings(segs[test]), predicate="intersects")
        bad[test[_unique(hit)]] = True
    _check_deadline(deadline, "Voronoi pruning")
    if params.prune_narrow:
        need = params.min_nominal_length_m / (params.alpha * math.sqrt(3.0))
        test = np.flatnonzero(~bad)
        ends = _unique(ridges[test])
        vert_clear = np.full(len(verts), np.inf)
        vert_clear[ends] = index.distance(verts[ends], signed[ends]
                                          if index.tree is not None else None)
        mid_clear = index.distance(segs[test].mean(axis=1))
        edge_clear = np.minimum(np.minimum(vert_clear[ridges[test, 0]],
                                           vert_clear[ridges[test, 1]]), mid_clear)
        bad[test[edge_clear < need]] = True
    removed = segs[bad]
    ridges = ridges[~bad]
    lengths = np.linalg.norm(segs[~bad, 1] - segs[~bad, 0], axis=1)

    used = _unique(ridges)
    n_verts = len(verts)
    start, goal = n_verts, n_verts + 1          # the two extra nodes of the graph
    extra = [(start, int(v), d) for v, d in _visible_vertices(
        np.asarray(workspace.start, float), used, verts, workspace)]
    extra += [(goal, int(v), d) for v, d in _visible_vertices(
        np.asarray(workspace.goal, float), used, verts, workspace)]
    _check_deadline(deadline, "roadmap graph")
    # the straight line joins the graph too when it is as clear as a kept Voronoi edge
    # (an empty world has no Voronoi edge between start and goal at all)
    line_pts, _ = resample_path(np.array([workspace.start, workspace.goal], float),
                                params.resample_spacing_m)
    line_clear = clearance(workspace, line_pts).min()
    need_line = (params.min_nominal_length_m / (params.alpha * math.sqrt(3.0))
                 if params.prune_narrow else 0.0)
    if line_clear > need_line:
        extra.append((start, goal,
                      float(np.hypot(*np.subtract(workspace.goal, workspace.start)))))
    heads = np.concatenate([ridges[:, 0], np.array([e[0] for e in extra], dtype=int)])
    tails = np.concatenate([ridges[:, 1], np.array([e[1] for e in extra], dtype=int)])
    weights = np.concatenate([lengths, np.array([e[2] for e in extra], dtype=float)])
    nodes = shortest_path(n_verts + 2, heads, tails, weights, start, goal)
    if nodes is None:
        raise NoRoadmapPath(NO_ROUTE)
    path = np.array([workspace.start if n == start else workspace.goal if n == goal
                     else verts[n] for n in nodes], dtype=float)
    log.debug("Voronoi: %d of %d reference points, %d vertices, %d edges kept, path of "
              "%d nodes", len(points), n_all, len(used), len(ridges), len(path))
    return Roadmap(vertices=verts, edges=ridges, removed_edges=removed, path=path,
                   border=border)


def _visible_vertices(point: np.ndarray, used: np.ndarray, verts: np.ndarray,
                      workspace: Workspace) -> list[tuple[int, float]]:
    """(vertex, distance) of up to ``_CONNECT_K`` graph vertices nearest to ``point`` that
    it sees without crossing an obstacle, nearest first: its edges into the graph."""
    if not len(used):
        return []
    d = np.linalg.norm(verts[used] - point, axis=1)
    order = np.argsort(d)[: 4 * _CONNECT_K]
    cand = used[order]
    lines = shapely.linestrings(np.stack([np.broadcast_to(point, (len(cand), 2)),
                                          verts[cand]], axis=1))
    blocked = np.zeros(len(cand), dtype=bool)
    if len(workspace.geometries):
        hit, _ = workspace.tree.query(lines, predicate="intersects")
        blocked[_unique(hit)] = True
    return [(int(v), float(dist)) for v, dist in
            list(zip(cand[~blocked], d[order][~blocked], strict=True))[:_CONNECT_K]]


def resample_path(path: np.ndarray, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample a polyline at a fixed spacing. Returns (points (n, 2), δ travel distance)."""
    path = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    if total <= 0:
        return path[:1].copy(), np.zeros(1)
    n = max(2, math.ceil(total / spacing_m) + 1)
    delta = np.linspace(0.0, total, n)
    pts = np.column_stack([np.interp(delta, cum, path[:, 0]), np.interp(delta, cum, path[:, 1])])
    return pts, delta
