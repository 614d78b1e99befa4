"""Support-polygon geometry: MakeFoots, MakePolygon, the initial polygon and CollisionFree.

Feet are stored as (..., 3, 2) arrays. Edge ``e`` of a polygon joins feet ``e`` and
``(e + 1) % 3``; its opposite vertex is ``(e + 2) % 3``. A child made on edge ``e`` keeps
those two feet bit-identical (the same floats, copied) and puts its new foot last, so the
child's edge 0 is the edge it was entered by.

The search loop works on one polygon at a time, where numpy's per-call overhead dominated
(the search-speed work). It uses the scalar twins of these functions (:mod:`.scalar`,
bit-identical) and ``CollisionChecker.free_xy``, whose analytic obstacle tests live in
:mod:`.obstacle_tests`.

Every dot product of two 2-vectors here is written out (``u[0]*v[0] + u[1]*v[1]``), never
numpy's ``@``: ``@`` goes to the BLAS, whose kernel for the CPU at hand decides whether the
second product is fused into a multiply-add, so the same seed gave plans that differed in
the last bits (and, through the search's comparisons, in the polygons) between an Intel
(SkylakeX kernel) and an AMD (Zen kernel) machine. Written out, the products are IEEE
operations in a fixed order and a plan is the same on every machine.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from prtv_bench.search.obstacle_tests import (
    _BAND_M,
    _FREE,
    _HIT,
    _UNSURE,
    _box_verdict,
    _box_verdict_points,
    _convex_verdict,
    _describe,
    _hull,
    _Obstacle,
    _point_hull_sq,
)
from prtv_bench.search.scalar import (
    EDGE_A,
    EDGE_B,
    EDGE_OPP,
    Feet,
)
from prtv_bench.workspace import Workspace


def make_foots(feet: np.ndarray, nominal_length: np.ndarray | float) -> tuple[np.ndarray,
                                                                             np.ndarray]:
    """MakeFoots (Algorithm 3 line 14): the three foot alternatives of each polygon.

    For edge (p₁, p₂) the alternative is the apex of the isosceles triangle on the edge,
    outside the polygon, whose two new sides are L̂ long:
    ``midpoint + √(L̂² − (|p₁p₂|/2)²) · n̂`` with n̂ the unit normal pointing away from the
    third vertex (docs/planner.md).

    ``feet`` (n, 3, 2), ``nominal_length`` scalar or (n,). Returns ``(alts (n, 3, 2),
    valid (n, 3))``; an edge longer than 2·L̂ has no such apex and is marked invalid.
    """
    feet = np.asarray(feet, dtype=float).reshape(-1, 3, 2)
    length = np.broadcast_to(np.asarray(nominal_length, dtype=float), feet.shape[:1])
    p1, p2, p3 = feet[:, EDGE_A], feet[:, EDGE_B], feet[:, EDGE_OPP]
    mid = 0.5 * (p1 + p2)
    edge = p2 - p1
    half = 0.5 * np.linalg.norm(edge, axis=-1)
    normal = np.stack([-edge[..., 1], edge[..., 0]], axis=-1)
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-300)
    away = np.sign(np.einsum("nij,nij->ni", mid - p3, normal))
    away[away == 0] = 1.0
    normal *= away[..., None]
    h2 = length[:, None] ** 2 - half ** 2
    valid = h2 > (0.05 * length[:, None]) ** 2    # keep the apex clear of the edge
    height = np.sqrt(np.maximum(h2, 0.0))
    return mid + height[..., None] * normal, valid


def distort_foot(alternative: np.ndarray, objective: np.ndarray, margin_m: float,
                 outward: np.ndarray | None = None, max_inward_m: float = 0.0) -> np.ndarray:
    """The point of the disc of radius ``margin_m`` around ``alternative`` closest to the
    objective point (the distortion margin of Sec. III-C).

    With ``outward`` (the unit normal of the shared edge pointing away from the polygon;
    ``executable_steps``) the disc is cut to the slab that keeps the new foot no farther
    from the edge than the undistorted apex and at most ``max_inward_m`` nearer: the foot
    moves sideways or a little inward, never outward, so the gait's front members are not
    stretched beyond what the planner's step limits assume. The closest point of that
    convex set: the disc's closest point if it lies in the slab, else the closest point of
    the chord where the slab's violated side cuts the disc.
    """
    d = objective - alternative
    dist = math.hypot(d[0], d[1])
    foot = objective.copy() if dist <= margin_m else alternative + d * (margin_m / dist)
    if outward is None:
        return foot
    step = foot - alternative
    depth = float(step[0] * outward[0] + step[1] * outward[1])  # > 0: outward of the apex
    inward = min(max_inward_m, margin_m)
    if -inward <= depth <= 0.0:
        return foot
    level = 0.0 if depth > 0.0 else -inward
    along = np.array([-outward[1], outward[0]])
    half = math.sqrt(max(margin_m ** 2 - level ** 2, 0.0))
    t = min(max(float(d[0] * along[0] + d[1] * along[1]), -half), half)
    return alternative + level * outward + t * along


def edge_outward_normal(feet: np.ndarray, edge: int) -> np.ndarray:
    """Unit normal of ``edge`` of a polygon, pointing away from its opposite vertex."""
    p1, p2, p3 = feet[EDGE_A[edge]], feet[EDGE_B[edge]], feet[EDGE_OPP[edge]]
    d = p2 - p1
    n = np.array([-d[1], d[0]]) / max(math.hypot(d[0], d[1]), 1e-300)
    m = 0.5 * (p1 + p2) - p3
    return n if m[0] * n[0] + m[1] * n[1] >= 0 else -n


def make_polygon(parent_feet: np.ndarray, edge: int, foot: np.ndarray) -> np.ndarray:
    """MakePolygon (Algorithm 3 line 17): the parent's feet of ``edge`` plus the new foot."""
    return np.stack([parent_feet[EDGE_A[edge]].copy(), parent_feet[EDGE_B[edge]].copy(),
                     np.asarray(foot, dtype=float)])


def initial_polygon(center: np.ndarray, edge_m: float, toward: np.ndarray) -> np.ndarray:
    """Equilateral polygon of edge ``edge_m`` centred on ``center`` with one vertex pointing
    toward ``toward`` (docs/planner.md). The pointing vertex is stored last, so edge 0 (the
    back edge) faces away from the first stopover."""
    center = np.asarray(center, dtype=float)
    d = np.asarray(toward, dtype=float) - center
    theta = math.atan2(d[1], d[0]) if np.hypot(*d) > 0 else 0.0
    radius = edge_m / math.sqrt(3.0)
    angles = theta + np.array([2 * math.pi / 3, -2 * math.pi / 3, 0.0])
    return center + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def contains_point(feet: np.ndarray, point: np.ndarray) -> bool:
    """True when ``point`` lies inside or on the triangle ``feet`` (Algorithm 3 line 20)."""
    a, b, c = feet
    p = np.asarray(point, dtype=float)

    def cross(o, u, v):
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])

    d1, d2, d3 = cross(a, b, p), cross(b, c, p), cross(c, a, p)
    has_neg = d1 < 0 or d2 < 0 or d3 < 0
    has_pos = d1 > 0 or d2 > 0 or d3 > 0
    return not (has_neg and has_pos)


class CollisionChecker:
    """CollisionFree (Algorithm 3 line 18).

    A polygon is free when its three feet lie inside the workspace bounds and its
    footprint, the triangle grown by ``clearance_ratio · L̂``, touches no obstacle. The test
    asks the workspace's STRtree for obstacles within that distance of the triangle
    (``dwithin``), which equals intersecting the grown triangle without building it.

    With ``rolling_footprint`` (``executable_steps``) a child polygon's footprint is the
    convex hull of its parent's feet and its own, grown by the clearance of the larger of
    the two: the keyframe gait keeps every node and member shadow of the roll from parent
    to child inside that hull, so the obstacle limit holds by construction.

    :meth:`free_xy` (the search loop's) decides most candidates without shapely: a grid
    over the obstacles' bounding boxes names the few near the footprint, and each is
    tested analytically: circles against the two radii between which their polygonised
    ring lies, boxes and convex polygons by separating axes and vertex-edge distances.
    A candidate whose distance to some obstacle falls within ``_BAND_M`` of the clearance
    (or of the ring's two radii), or that nears an obstacle of another shape, gets the
    shapely query of :meth:`free`: the verdict is GEOS's in every case.
    """

    def __init__(self, workspace: Workspace, clearance_ratio: float,
                 rolling_footprint: bool = False):
        self.workspace = workspace
        self.clearance_ratio = clearance_ratio
        self.rolling_footprint = rolling_footprint
        self._low = workspace.bounds.low
        self._high = workspace.bounds.high
        self._lx, self._ly = float(self._low[0]), float(self._low[1])
        self._hx, self._hy = float(self._high[0]), float(self._high[1])
        self._has_obstacles = len(workspace.geometries) > 0
        self.checks = 0
        #: candidates :meth:`free_xy` passed to shapely (near an obstacle it cannot test)
        self.shapely_checks = 0
        self._grid: dict[tuple[int, int], tuple[int, ...]] = {}
        self._obstacles: list[_Obstacle] = []
        if self._has_obstacles:
            self._index_obstacles()

    def _index_obstacles(self) -> None:
        """A uniform grid (64 cells across the larger side of the obstacles' extent)
        from cell to the obstacles whose bounding box meets it."""
        self._obstacles = [_describe(o, g) for o, g in
                           zip(self.workspace.obstacles, self.workspace.geometries,
                               strict=True)]
        boxes = np.array([o.box for o in self._obstacles], dtype=float)
        self._gx, self._gy = float(boxes[:, 0].min()), float(boxes[:, 1].min())
        extent = max(float(boxes[:, 2].max()) - self._gx,
                     float(boxes[:, 3].max()) - self._gy, 1e-6)
        self._cell = extent / 64.0
        cells: dict[tuple[int, int], list[int]] = {}
        for k, (bx0, by0, bx1, by1) in enumerate(boxes.tolist()):
            for i in range(self._cell_of(bx0, self._gx), self._cell_of(bx1, self._gx) + 1):
                for j in range(self._cell_of(by0, self._gy),
                               self._cell_of(by1, self._gy) + 1):
                    cells.setdefault((i, j), []).append(k)
        self._grid = {key: tuple(v) for key, v in cells.items()}
        # the occupied index range: a footprint's cell range is cut to it, so a footprint
        # much larger than a cell (one tiny obstacle: cells of extent/64, 0.6 mm for a
        # 2 cm circle) scans at most the 65 x 65 cells that exist, not millions of empty ones
        self._imax = max(i for i, _ in self._grid)
        self._jmax = max(j for _, j in self._grid)

    def _cell_of(self, v: float, origin: float) -> int:
        return math.floor((v - origin) / self._cell)

    def free(self, feet: np.ndarray, nominal_length: float,
             parent_feet: np.ndarray | None = None, parent_length: float = 0.0) -> bool:
        """CollisionFree of ``feet``; ``parent_feet``: the polygon it is rolled from."""
        self.checks += 1
        if (feet < self._low).any() or (feet > self._high).any():
            return False
        if not self._has_obstacles:
            return True
        return self._shapely_free(feet, nominal_length, parent_feet, parent_length)

    def _shapely_free(self, feet: np.ndarray, nominal_length: float,
                      parent_feet: np.ndarray | None, parent_length: float) -> bool:
        if self.rolling_footprint and parent_feet is not None:
            shape = shapely.MultiPoint(np.vstack([parent_feet, feet])).convex_hull
            length = max(nominal_length, parent_length)
        else:
            shape = shapely.Polygon(feet)
            length = nominal_length
        hits = self.workspace.tree.query(shape, predicate="dwithin",
                                         distance=self.clearance_ratio * length)
        return hits.size == 0

    def always_hits(self, ax: float, ay: float, reach_m: float, nominal_length: float,
                    parent_length: float = 0.0) -> bool:
        """True when every polygon whose new foot lies within ``reach_m`` of (ax, ay) is
        certainly not free (:meth:`free_xy` would say so): the whole disc of feet lies
        outside one side of the bounds, or within the clearance of one circle or box
        (deeper inside it than ``reach_m`` minus the clearance). The footprint contains
        the foot, so it is then within the clearance too. ``nominal_length``/
        ``parent_length`` set the clearance as in :meth:`free_xy`. The search uses this
        to skip an alternative it keeps picking: the verdict is the same for every
        objective point, so skipping the check changes nothing but the time."""
        out = reach_m + _BAND_M
        if (ax + out < self._lx or ax - out > self._hx
                or ay + out < self._ly or ay - out > self._hy):
            return True
        if not self._has_obstacles:
            return False
        length = max(nominal_length, parent_length) if self.rolling_footprint \
            else nominal_length
        need = reach_m - self.clearance_ratio * length + _BAND_M  # depth that suffices
        gx, gy, cell = self._gx, self._gy, self._cell
        ids = self._grid.get((math.floor((ax - gx) / cell), math.floor((ay - gy) / cell)))
        if not ids:
            return False
        for k in ids:
            ob = self._obstacles[k]
            if ob.kind == "circle":
                cx, cy, r_in, _ = ob.data
                if r_in - math.sqrt((ax - cx) * (ax - cx) + (ay - cy) * (ay - cy)) >= need:
                    return True
            elif ob.kind == "box":
                x0, y0, x1, y1 = ob.data
                # inside the box, the smallest of these is the depth (outside, it is not
                # the distance: hence inside only)
                if min(ax - x0, x1 - ax, ay - y0, y1 - ay) >= max(need, 0.0):
                    return True
        return False

    def free_xy(self, feet: Feet, nominal_length: float, parent_feet: Feet | None = None,
                parent_length: float = 0.0) -> bool:
        """:meth:`free` on flat feet tuples, the same verdict."""
        self.checks += 1
        x0, y0, x1, y1, x2, y2 = feet
        lx, ly, hx, hy = self._lx, self._ly, self._hx, self._hy
        if (x0 < lx or x1 < lx or x2 < lx or y0 < ly or y1 < ly or y2 < ly
                or x0 > hx or x1 > hx or x2 > hx or y0 > hy or y1 > hy or y2 > hy):
            return False
        if not self._has_obstacles:
            return True
        px0 = x0 if x0 < x1 else x1
        px1 = x1 if x0 < x1 else x0
        py0 = y0 if y0 < y1 else y1
        py1 = y1 if y0 < y1 else y0
        px0, px1 = (x2 if x2 < px0 else px0), (x2 if x2 > px1 else px1)
        py0, py1 = (y2 if y2 < py0 else py0), (y2 if y2 > py1 else py1)
        pts = [(x0, y0), (x1, y1), (x2, y2)]
        if self.rolling_footprint and parent_feet is not None:
            for i in (0, 2, 4):
                qx, qy = parent_feet[i], parent_feet[i + 1]
                pts.append((qx, qy))
                px0, px1 = (qx if qx < px0 else px0), (qx if qx > px1 else px1)
                py0, py1 = (qy if qy < py0 else py0), (qy if qy > py1 else py1)
            length = max(nominal_length, parent_length)
        else:
            length = nominal_length
        c = self.clearance_ratio * length
        reach = c + 2.0 * _BAND_M
        bx0, bx1, by0, by1 = px0 - reach, px1 + reach, py0 - reach, py1 + reach
        gx, gy, cell, grid = self._gx, self._gy, self._cell, self._grid
        i0, i1 = max(math.floor((bx0 - gx) / cell), 0), min(math.floor((bx1 - gx) / cell),
                                                             self._imax)
        j0, j1 = max(math.floor((by0 - gy) / cell), 0), min(math.floor((by1 - gy) / cell),
                                                             self._jmax)
        if i0 > i1 or j0 > j1:
            near = ()                   # the footprint's box misses every occupied cell
        elif i0 == i1 and j0 == j1:
            near = grid.get((i0, j0), ())
        else:
            found: set[int] = set()
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    ids = grid.get((i, j))
                    if ids:
                        found.update(ids)
            near = found
        hull = None
        unsure = False
        for k in near:
            ob = self._obstacles[k]
            ox0, oy0, ox1, oy1 = ob.box
            if ox0 > bx1 or ox1 < bx0 or oy0 > by1 or oy1 < by0:
                continue
            kind = ob.kind
            if kind == "circle":
                cx, cy, r_in, r_out = ob.data
                # bounds on the centre's distance to the footprint: to its bounding box
                # (below) and to its nearest vertex (above)
                ddx = px0 - cx if cx < px0 else (cx - px1 if cx > px1 else 0.0)
                ddy = py0 - cy if cy < py0 else (cy - py1 if cy > py1 else 0.0)
                if math.sqrt(ddx * ddx + ddy * ddy) - r_out > c + _BAND_M:
                    continue
                up = min((qx - cx) * (qx - cx) + (qy - cy) * (qy - cy) for qx, qy in pts)
                if math.sqrt(up) - r_in < c - _BAND_M:
                    return False
                if hull is None:
                    hull = _hull(pts)
                d = math.sqrt(_point_hull_sq(cx, cy, hull))
                if d - r_in < c - _BAND_M:
                    return False
                verdict = _FREE if d - r_out > c + _BAND_M else _UNSURE
            elif kind == "box":
                verdict = _box_verdict_points(pts, px0, px1, py0, py1, ob.data, c)
                if verdict == _UNSURE:
                    if hull is None:
                        hull = _hull(pts)
                    verdict = _box_verdict(hull, ob.data, c)
            elif kind == "convex":
                if hull is None:
                    hull = _hull(pts)
                verdict = _convex_verdict(hull, ob.data, c)
            else:
                unsure = True
                continue
            if verdict == _HIT:
                return False
            if verdict == _UNSURE:
                unsure = True
        if not unsure:
            return True
        self.shapely_checks += 1
        child = np.array(feet, dtype=float).reshape(3, 2)
        parent = None if parent_feet is None else \
            np.array(parent_feet, dtype=float).reshape(3, 2)
        return self._shapely_free(child, nominal_length, parent, parent_length)
