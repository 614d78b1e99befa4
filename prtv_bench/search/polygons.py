"""Support-polygon geometry: MakeFoots, MakePolygon, the initial polygon and CollisionFree.

Feet are stored as (..., 3, 2) arrays. Edge ``e`` of a polygon joins feet ``e`` and
``(e + 1) % 3``; its opposite vertex is ``(e + 2) % 3``. A child made on edge ``e`` keeps
those two feet bit-identical (the same floats, copied) and puts its new foot last, so the
child's edge 0 is the edge it was entered by.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from prtv_bench.workspace import Workspace

EDGE_A = np.array([0, 1, 2])
EDGE_B = np.array([1, 2, 0])
EDGE_OPP = np.array([2, 0, 1])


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
    depth = float((foot - alternative) @ outward)      # > 0: outward of the apex
    inward = min(max_inward_m, margin_m)
    if -inward <= depth <= 0.0:
        return foot
    level = 0.0 if depth > 0.0 else -inward
    along = np.array([-outward[1], outward[0]])
    half = math.sqrt(max(margin_m ** 2 - level ** 2, 0.0))
    t = min(max(float((objective - alternative) @ along), -half), half)
    return alternative + level * outward + t * along


def edge_outward_normal(feet: np.ndarray, edge: int) -> np.ndarray:
    """Unit normal of ``edge`` of a polygon, pointing away from its opposite vertex."""
    p1, p2, p3 = feet[EDGE_A[edge]], feet[EDGE_B[edge]], feet[EDGE_OPP[edge]]
    d = p2 - p1
    n = np.array([-d[1], d[0]]) / max(math.hypot(d[0], d[1]), 1e-300)
    return n if (0.5 * (p1 + p2) - p3) @ n >= 0 else -n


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
    """

    def __init__(self, workspace: Workspace, clearance_ratio: float,
                 rolling_footprint: bool = False):
        self.workspace = workspace
        self.clearance_ratio = clearance_ratio
        self.rolling_footprint = rolling_footprint
        self._low = workspace.bounds.low
        self._high = workspace.bounds.high
        self._has_obstacles = len(workspace.geometries) > 0
        self.checks = 0

    def free(self, feet: np.ndarray, nominal_length: float,
             parent_feet: np.ndarray | None = None, parent_length: float = 0.0) -> bool:
        """CollisionFree of ``feet``; ``parent_feet``: the polygon it is rolled from."""
        self.checks += 1
        if (feet < self._low).any() or (feet > self._high).any():
            return False
        if not self._has_obstacles:
            return True
        if self.rolling_footprint and parent_feet is not None:
            shape = shapely.MultiPoint(np.vstack([parent_feet, feet])).convex_hull
            length = max(nominal_length, parent_length)
        else:
            shape = shapely.Polygon(feet)
            length = nominal_length
        hits = self.workspace.tree.query(shape, predicate="dwithin",
                                         distance=self.clearance_ratio * length)
        return hits.size == 0
