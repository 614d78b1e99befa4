"""VoronoiPath (Algorithm 1 line 1): a rough trajectory along the generalized Voronoi diagram.

Following Sec. III-B and docs/planner.md:

1. Reference points are spaced (``boundary_spacing_m``) along every obstacle boundary and
   along the *virtual border*: the convex hull of start, goal and the obstacles' bounding box
   padded by ``border_margin_m``, clipped to the workspace bounds (the robot can never use
   space outside the bounds, so the border never lies outside them).
2. ``scipy.spatial.Voronoi`` on them; finite ridges with both ends inside the border and no
   intersection with an obstacle become graph edges weighted by their length.
3. With ``prune_narrow`` the edges whose clearance is below what L̂_min needs under eq. (5),
   L̂_min / (α·√3), are dropped too, so Dijkstra routes around gaps the robot cannot pass.
4. Start and goal connect to up to ``_CONNECT_K`` nearest vertices they see without crossing
   an obstacle; Dijkstra (networkx) gives the path. No path raises :class:`NoRoadmapPath`.

Clearance d_min(V, Q) is the distance to the nearest obstacle, as in the paper; the
workspace boundary is not an obstacle for eq. (5) (the virtual border already keeps the
Voronoi path away from it, and the search keeps every foot inside the bounds). A world
without obstacles has infinite clearance, so eq. (5) gives L̂_max.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import networkx as nx
import numpy as np
import shapely
from scipy.spatial import QhullError, Voronoi
from shapely.geometry.base import BaseGeometry

from prtv_bench.errors import PlanningError, PlanningTimeout
from prtv_bench.params import PlannerParams
from prtv_bench.workspace import Workspace

log = logging.getLogger(__name__)

_CONNECT_K = 8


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


def clearance(workspace: Workspace, points: np.ndarray) -> np.ndarray:
    """d_min(p, Q): distance of each point to the nearest obstacle (see module doc)."""
    return workspace.distance_to_obstacles(np.atleast_2d(np.asarray(points, dtype=float)))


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


def _boundary_samples(geom: BaseGeometry, spacing: float) -> np.ndarray:
    """Points every ``spacing`` metres along the boundary of ``geom`` (at least 8)."""
    boundary = geom.boundary
    length = boundary.length
    n = max(8, math.ceil(length / spacing))
    dists = np.linspace(0.0, length, n, endpoint=False)
    return shapely.get_coordinates(shapely.line_interpolate_point(boundary, dists))


#: more reference points than this make Qhull's run time unbounded by any deadline
MAX_REFERENCE_POINTS = 400_000


def reference_points(workspace: Workspace, border: BaseGeometry,
                     spacing_m: float, *, margin_m: float = 2.0) -> np.ndarray:
    """Reference points on every obstacle boundary and on the virtual border.

    Obstacles are clipped to the bounds grown by ``margin_m`` + 4 spacings first: the
    robot never leaves the bounds, and an obstacle kilometres long outside them would
    otherwise put millions of collinear points into Qhull (minutes, past any deadline).
    Obstacles inside that region, i.e. every shipped workspace, are sampled unchanged.
    """
    region = workspace.bounds.polygon.buffer(margin_m + 4 * spacing_m, join_style="mitre")
    shapely.prepare(region)
    chunks = [_boundary_samples(border, spacing_m)]
    total = len(chunks[0])
    for g in workspace.geometries:
        if not shapely.contains(region, g):
            g = shapely.intersection(g, region)
            if g.is_empty:
                continue
        total += max(8, math.ceil(g.boundary.length / spacing_m))
        if total > MAX_REFERENCE_POINTS:
            raise NoRoadmapPath(f"workspace too detailed for the roadmap (over "
                                f"{MAX_REFERENCE_POINTS:,} reference points at "
                                f"{spacing_m:g} m spacing)")
        chunks.append(_boundary_samples(g, spacing_m))
    pts = np.concatenate(chunks)
    return np.unique(np.round(pts, 9), axis=0)


def _check_deadline(deadline: float | None, stage: str) -> None:
    if deadline is not None and time.perf_counter() > deadline:
        raise PlanningTimeout(f"time limit exceeded during {stage}")


def voronoi_path(workspace: Workspace, params: PlannerParams, *,
                 deadline: float | None = None) -> Roadmap:
    """VoronoiPath(Q): the shortest start-goal path on the pruned Voronoi graph."""
    border = virtual_border(workspace, params.border_margin_m)
    points = reference_points(workspace, border, params.boundary_spacing_m,
                              margin_m=params.border_margin_m)
    _check_deadline(deadline, "roadmap reference points")
    if len(points) < 4:
        raise NoRoadmapPath("too few reference points for a Voronoi diagram")
    try:
        vor = Voronoi(points)
    except (QhullError, ValueError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise NoRoadmapPath(f"Voronoi diagram failed: {first}") from None
    _check_deadline(deadline, "Voronoi diagram")
    verts = vor.vertices
    ridges = np.array([r for r in vor.ridge_vertices if -1 not in r], dtype=int).reshape(-1, 2)
    shapely.prepare(border)
    inside = shapely.contains_xy(border, verts[:, 0], verts[:, 1])
    keep = inside[ridges[:, 0]] & inside[ridges[:, 1]]
    ridges = ridges[keep]
    segs = verts[ridges]                                    # (m, 2, 2)
    lines = shapely.linestrings(segs)
    bad = np.zeros(len(ridges), dtype=bool)
    if len(workspace.geometries) and len(ridges):
        hit, _ = workspace.tree.query(lines, predicate="intersects")
        bad[np.unique(hit)] = True
    _check_deadline(deadline, "Voronoi pruning")
    vert_clear = clearance(workspace, verts)
    if params.prune_narrow:
        need = params.min_nominal_length_m / (params.alpha * math.sqrt(3.0))
        mid_clear = clearance(workspace, segs.mean(axis=1))
        edge_clear = np.minimum(np.minimum(vert_clear[ridges[:, 0]], vert_clear[ridges[:, 1]]),
                                mid_clear)
        bad |= edge_clear < need
    removed = segs[bad]
    ridges = ridges[~bad]
    lengths = np.linalg.norm(segs[~bad, 1] - segs[~bad, 0], axis=1)

    graph = nx.Graph()
    graph.add_weighted_edges_from(
        (int(a), int(b), float(w)) for (a, b), w in zip(ridges, lengths, strict=True))
    used = np.unique(ridges)
    _connect(graph, "start", np.asarray(workspace.start, float), used, verts, workspace)
    _connect(graph, "goal", np.asarray(workspace.goal, float), used, verts, workspace)
    _check_deadline(deadline, "roadmap graph")
    # the straight line joins the graph too when it is as clear as a kept Voronoi edge
    # (an empty world has no Voronoi edge between start and goal at all)
    line_pts, _ = resample_path(np.array([workspace.start, workspace.goal], float),
                                params.resample_spacing_m)
    line_clear = clearance(workspace, line_pts).min()
    need_line = (params.min_nominal_length_m / (params.alpha * math.sqrt(3.0))
                 if params.prune_narrow else 0.0)
    if line_clear > need_line:
        graph.add_edge("start", "goal",
                       weight=float(np.hypot(*np.subtract(workspace.goal, workspace.start))))
    try:
        nodes = nx.dijkstra_path(graph, "start", "goal", weight="weight")
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        raise NoRoadmapPath("no roadmap path from start to goal") from None
    path = np.array([workspace.start if n == "start" else workspace.goal if n == "goal"
                     else verts[n] for n in nodes], dtype=float)
    log.debug("Voronoi: %d points, %d vertices, %d edges kept, path of %d nodes",
              len(points), len(used), len(ridges), len(path))
    return Roadmap(vertices=verts, edges=ridges, removed_edges=removed, path=path,
                   border=border)


def _connect(graph: nx.Graph, name: str, point: np.ndarray, used: np.ndarray,
             verts: np.ndarray, workspace: Workspace) -> None:
    """Join ``point`` to its nearest graph vertices that it sees without crossing obstacles."""
    graph.add_node(name)
    if not len(used):
        return
    d = np.linalg.norm(verts[used] - point, axis=1)
    order = np.argsort(d)[: 4 * _CONNECT_K]
    cand = used[order]
    lines = shapely.linestrings(np.stack([np.broadcast_to(point, (len(cand), 2)),
                                          verts[cand]], axis=1))
    blocked = np.zeros(len(cand), dtype=bool)
    if len(workspace.geometries):
        hit, _ = workspace.tree.query(lines, predicate="intersects")
        blocked[np.unique(hit)] = True
    for v, dist in list(zip(cand[~blocked], d[order][~blocked], strict=True))[:_CONNECT_K]:
        graph.add_edge(name, int(v), weight=float(dist))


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
