"""Analytic footprint-obstacle tests of :class:`~.polygons.CollisionChecker` (no shapely).

Each obstacle is described once (:func:`_describe`): a circle by the two radii between
which its shapely outline lies, a rectangle or convex polygon by its vertices. A candidate
footprint gets a verdict: hit, free, or unsure when it is within ``_BAND_M`` of deciding
(the checker then asks shapely, so every verdict equals the shapely one).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from prtv_bench.workspace import Circle, PolygonObstacle, Rectangle

#: metres within which the analytic footprint-obstacle distance is not trusted to decide
#: "within the clearance" the way GEOS does (both are exact to ~1e-14 m at these
#: coordinates); inside the band the candidate goes to the shapely query
_BAND_M = 1e-9
_HIT, _FREE, _UNSURE = 0, 1, 2


def _hull(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Convex hull of a few points, counter-clockwise, no repeated point (Andrew's
    monotone chain); fewer than 3 vertices for collinear input."""
    pts = sorted(set(pts))
    if len(pts) < 3:
        return pts

    def turn(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and turn(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and turn(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def _point_segment_sq(px: float, py: float, ax: float, ay: float, bx: float,
                      by: float) -> float:
    """Squared distance from (px, py) to the segment (a, b)."""
    vx, vy = bx - ax, by - ay
    wx, wy = px - ax, py - ay
    vv = vx * vx + vy * vy
    t = (wx * vx + wy * vy) / vv if vv > 0.0 else 0.0
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    dx, dy = wx - t * vx, wy - t * vy
    return dx * dx + dy * dy


def _point_hull_sq(px: float, py: float, hull: list[tuple[float, float]]) -> float:
    """Squared distance from a point to a counter-clockwise convex hull (0 inside)."""
    n = len(hull)
    inside = n >= 3
    best = math.inf
    for i in range(n):
        ax, ay = hull[i]
        bx, by = hull[(i + 1) % n]
        if (bx - ax) * (py - ay) - (by - ay) * (px - ax) < 0.0:
            inside = False
        d = _point_segment_sq(px, py, ax, ay, bx, by)
        if d < best:
            best = d
    return 0.0 if inside else best


def _verdict(d: float, c: float) -> int:
    if d < c - _BAND_M:
        return _HIT
    if d > c + _BAND_M:
        return _FREE
    return _UNSURE


def _convex_verdict(hull: list[tuple[float, float]], ring: list[tuple[float, float]],
                    c: float) -> int:
    """Is the convex ``hull`` within ``c`` of the convex counter-clockwise polygon
    ``ring``? Separating axes decide whether they overlap (distance 0); disjoint convex
    polygons are nearest at a vertex of one and an edge of the other."""
    if len(hull) < 3:
        return _UNSURE          # a degenerate footprint: leave it to GEOS
    for poly, other in ((hull, ring), (ring, hull)):
        n = len(poly)
        separated = False
        for i in range(n):
            ax, ay = poly[i]
            bx, by = poly[(i + 1) % n]
            ex, ey = bx - ax, by - ay
            if all(ex * (qy - ay) - ey * (qx - ax) < 0.0 for qx, qy in other):
                separated = True
                break
        if not separated:
            continue
        best = math.inf
        for pts, poly2 in ((hull, ring), (ring, hull)):
            m = len(poly2)
            for qx, qy in pts:
                for i in range(m):
                    ax, ay = poly2[i]
                    bx, by = poly2[(i + 1) % m]
                    d = _point_segment_sq(qx, qy, ax, ay, bx, by)
                    if d < best:
                        best = d
        return _verdict(math.sqrt(best), c)
    return _HIT                  # no separating axis: they overlap


class _Obstacle:
    """One obstacle as the fast check sees it: its bounding box and either a circle
    (centre and the radii between which its polygonised ring lies), an axis-aligned box,
    a convex counter-clockwise ring, or nothing (left to shapely)."""

    __slots__ = ("kind", "box", "data")

    def __init__(self, kind: str, box: tuple[float, float, float, float], data):
        self.kind, self.box, self.data = kind, box, data


def _describe(obstacle, geom) -> _Obstacle:
    """The :class:`_Obstacle` of a workspace obstacle, from the shapely geometry the
    STRtree holds (so the fast check and GEOS test the same shape)."""
    box = tuple(float(v) for v in geom.bounds)
    if geom.geom_type != "Polygon" or len(geom.interiors):
        return _Obstacle("other", box, None)
    ring = np.asarray(geom.exterior.coords, dtype=float)[:-1]
    if isinstance(obstacle, Circle):
        cx, cy = (float(v) for v in obstacle.center)
        r_out = float(np.hypot(ring[:, 0] - cx, ring[:, 1] - cy).max())
        # the outline's distance to the centre: its nearest point on any of its edges
        # (vectorised; a last-bit difference from a scalar loop cannot change a verdict,
        # which is left to shapely within _BAND_M of deciding)
        edge = np.roll(ring, -1, axis=0) - ring
        rel = np.array([cx, cy]) - ring
        t = np.clip((rel * edge).sum(axis=1) / np.maximum((edge * edge).sum(axis=1), 1e-300),
                    0.0, 1.0)
        r_in = float(np.hypot(*(rel - t[:, None] * edge).T).min())
        return _Obstacle("circle", box, (cx, cy, r_in, r_out))
    if isinstance(obstacle, Rectangle):
        return _Obstacle("box", box, box)
    if isinstance(obstacle, PolygonObstacle) and geom.is_valid:
        pts = [tuple(p) for p in ring.tolist()]
        hull = _hull(pts)
        if len(hull) >= 3 and abs(shapely.Polygon(hull).area - geom.area) \
                <= 1e-12 * max(geom.area, 1.0):
            return _Obstacle("convex", box, hull)
    return _Obstacle("other", box, None)


def _box_verdict(hull: list[tuple[float, float]], box: tuple[float, float, float, float],
                 c: float) -> int:
    """Is the convex ``hull`` within ``c`` of the axis-aligned ``box``?"""
    x0, y0, x1, y1 = box
    best = math.inf
    for px, py in hull:                                   # hull vertices to the box
        dx = x0 - px if px < x0 else (px - x1 if px > x1 else 0.0)
        dy = y0 - py if py < y0 else (py - y1 if py > y1 else 0.0)
        d = dx * dx + dy * dy
        if d < best:
            best = d
    if math.sqrt(best) < c - _BAND_M:
        return _HIT
    ring = [(x1, y0), (x1, y1), (x0, y1), (x0, y0)]
    return _convex_verdict(hull, ring, c)


def _box_verdict_points(pts: list[tuple[float, float]], px0: float, px1: float,
                        py0: float, py1: float, box: tuple[float, float, float, float],
                        c: float) -> int:
    """The cases of :func:`_box_verdict` that need no hull (``_UNSURE`` for the others):
    a footprint vertex within the clearance of the box, or a footprint whose bounding box
    [px0, px1] x [py0, py1] is apart from the box along x or y (then the two are disjoint
    and nearest at a footprint vertex, or at a box corner, which is checked to be
    farther than the clearance from the footprint's bounding box)."""
    x0, y0, x1, y1 = box
    best = math.inf
    for px, py in pts:
        dx = x0 - px if px < x0 else (px - x1 if px > x1 else 0.0)
        dy = y0 - py if py < y0 else (py - y1 if py > y1 else 0.0)
        d = dx * dx + dy * dy
        if d < best:
            best = d
    d = math.sqrt(best)
    if d < c - _BAND_M:
        return _HIT
    if not (px1 < x0 or px0 > x1 or py1 < y0 or py0 > y1):
        return _UNSURE
    reach = c + 2.0 * _BAND_M
    for qx, qy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        ddx = px0 - qx if qx < px0 else (qx - px1 if qx > px1 else 0.0)
        ddy = py0 - qy if qy < py0 else (qy - py1 if qy > py1 else 0.0)
        if ddx * ddx + ddy * ddy <= reach * reach:
            return _UNSURE
    return _verdict(d, c)
