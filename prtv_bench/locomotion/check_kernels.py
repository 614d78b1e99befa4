"""Compiled loops of the report's per-instant checks (:mod:`.checks`): the stability margin
and the clearance of the members' shadows to the obstacles.

:func:`.checks.evaluate` measures every instant of a roll (about 40 per support polygon).
Its stability margin and obstacle clearance were numpy passes whose cost was mostly
temporaries and per-call overhead: the signed distance of x_C to the contact hull
(:func:`.truss.support_margin`, a pass per pair of contacts, after sorting the instants by
their contacts) and the distance of each member's shadow to each obstacle near its move
(:func:`.truss.obstacle_clearance`, a numpy pass per block of instants for circles and a
shapely distance per shadow for polygons). The loops here compute the same formulas in the
same order, the whole roll in one call each, so they give the same floats
(``tests/locomotion/test_check_kernels.py`` compares them with the numpy code and with
``shapely.distance`` bit for bit). Polygons are measured with the formulas GEOS evaluates
(the comp.graphics.algorithms FAQ, subjects 1.02 and 1.03, in GEOS's order of operations),
and a shadow with an end inside or on a polygon is at 0.

Where the two differ, by design: within rounding of a polygon's boundary (about 1e-16 of
the coordinates). GEOS tests the containment of a line's first point only, with an exact
orientation predicate, and skips an edge whose rounded bounding-box distance exceeds the
best so far; this loop tests both ends with a floating-point cross product and skips an
edge only beyond a 1e-9 slack. So a shadow that ends on or passes through a boundary to
rounding can get 0 here and ~1e-16 from shapely, or the reverse (an adversarial review
placed shadow ends within 3 ulps of diagonal edges: 0.3 % of them differed; none of
random, grid-aligned, axis-aligned, zero-length or inside shadows did, nor any instant of
the shipped workspaces' rolls). An instant's clearance is the minimum over its members,
and each node starts one of them, so a node on a boundary mostly gives 0 either way.

The numpy code stays the
fallback: with ``PRTV_BENCH_NUMBA=0``, without numba or when a loop fails to compile, these
functions return None (or False) and the caller runs it. Compiled on first use, cached on
disk like the other kernels (:data:`prtv_bench.numba_support.COMPILED_MODULES`).
"""

from __future__ import annotations

import logging

import numpy as np

from prtv_bench.numba_support import njit, numba_disabled

log = logging.getLogger(__name__)

_EPS = 1e-12
_ground_margin = None
_circles = None
_polygons = None
_roll_clearance = None
#: the compiled callees (module globals the compiled loops read; set by _build)
_margin_of_jit = _point_segment_jit = _segment_segment_jit = _ring_covers_jit = None
_circle_segment_jit = _polygon_segment_jit = _ring_boxes_jit = None
_state = "unset"    # "unset" | "numba" | "off"


def _margin_of_py(x, y, support, k):
    """:func:`.truss.support_margin` of the point (x, y) in the hull of the first ``k``
    rows of ``support`` (k, 2)."""
    best = np.inf
    for i in range(k):
        for j in range(i + 1, k):
            px, py = support[i, 0], support[i, 1]
            dx, dy = support[j, 0] - px, support[j, 1] - py
            nx, ny = -dy, dx
            norm = np.sqrt(nx * nx + ny * ny)
            norm = norm if norm > _EPS else _EPS
            nx, ny = nx / norm, ny / norm
            scale = 1e-9 * max(max(abs(dx), abs(dy)), 1.0)
            positive = True
            negative = True
            for m in range(k):
                if m == i or m == j:
                    continue
                side = (support[m, 0] - px) * nx + (support[m, 1] - py) * ny
                if side < -scale:
                    positive = False
                if side > scale:
                    negative = False
            if not (positive or negative):
                continue
            dist = (x - px) * nx + (y - py) * ny
            if not positive:
                dist = -dist
            if dist < best:
                best = dist
    return best


def _ground_margin_py(point, poses, ground, out):
    """The report's stability margin (checks._stability) of (T, 2) points x_C: the margin
    in the hull of the nodes on the ground at each instant ((T, 6) mask; their (x, y) in
    node order, as the numpy code gathers them), -inf with fewer than three."""
    support = np.empty((6, 2))
    for t in range(poses.shape[0]):
        k = 0
        for n in range(6):
            if ground[t, n]:
                support[k, 0] = poses[t, n, 0]
                support[k, 1] = poses[t, n, 1]
                k += 1
        out[t] = -np.inf if k < 3 else _margin_of_jit(point[t, 0], point[t, 1], support, k)


def _circle_segment_py(sx, sy, ex, ey, centres, radii, best):
    """The lower of ``best`` and the distance of the shadow (sx, sy) → (ex, ey) to the
    circles (centres (K, 2), radii (K,)), 0 where it touches one (truss's
    _point_segment_distance minus the radius, at least 0)."""
    dx, dy = ex - sx, ey - sy
    length2 = dx * dx + dy * dy
    length2 = length2 if length2 > _EPS else _EPS
    for c in range(centres.shape[0]):
        s = ((centres[c, 0] - sx) * dx + (centres[c, 1] - sy) * dy) / length2
        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
        px = sx + dx * s - centres[c, 0]
        py = sy + dy * s - centres[c, 1]
        d = np.sqrt(px * px + py * py) - radii[c]
        d = d if d > 0.0 else 0.0
        if d < best:
            best = d
    return best


def _circle_clearance_py(start, end, centres, radii, per_member):
    """Lower ``per_member`` (T, 12) to each member shadow's distance (start → end, (T, 12, 2))
    to the circles (centres (K, 2), radii (K,)) (_circle_segment_py)."""
    for t in range(start.shape[0]):
        for m in range(start.shape[1]):
            per_member[t, m] = _circle_segment_jit(start[t, m, 0], start[t, m, 1],
                                                   end[t, m, 0], end[t, m, 1], centres,
                                                   radii, per_member[t, m])


def _point_segment_py(px, py, ax, ay, bx, by):
    """Distance of (px, py) to the segment a-b, by the comp.graphics.algorithms FAQ formulas
    (subject 1.02) in the order GEOS evaluates them (the same floats)."""
    if ax == bx and ay == by:
        return np.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    length2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / length2
    if r <= 0.0:
        return np.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    if r >= 1.0:
        return np.sqrt((px - bx) * (px - bx) + (py - by) * (py - by))
    s = ((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / length2
    return abs(s) * np.sqrt(length2)


def _segment_segment_py(ax, ay, bx, by, cx, cy, dx, dy):
    """Distance between the segments a-b and c-d (FAQ subject 1.03: 0 where they meet,
    else the nearest of the four end-to-segment distances), as GEOS computes it."""
    if ax == bx and ay == by:
        return _point_segment_jit(ax, ay, cx, cy, dx, dy)
    if cx == dx and cy == dy:
        return _point_segment_jit(dx, dy, ax, ay, bx, by)
    apart = (min(ax, bx) > max(cx, dx) or max(ax, bx) < min(cx, dx)
             or min(ay, by) > max(cy, dy) or max(ay, by) < min(cy, dy))
    if not apart:
        denom = (bx - ax) * (dy - cy) - (by - ay) * (dx - cx)
        if denom == 0.0:
            apart = True
        else:
            s = ((ay - cy) * (bx - ax) - (ax - cx) * (by - ay)) / denom
            r = ((ay - cy) * (dx - cx) - (ax - cx) * (dy - cy)) / denom
            apart = r < 0.0 or r > 1.0 or s < 0.0 or s > 1.0
    if not apart:
        return 0.0
    return min(_point_segment_jit(ax, ay, cx, cy, dx, dy),
               min(_point_segment_jit(bx, by, cx, cy, dx, dy),
                   min(_point_segment_jit(cx, cy, ax, ay, bx, by),
                       _point_segment_jit(dx, dy, ax, ay, bx, by))))


def _ring_covers_py(x, y, ring, lo, hi):
    """Whether (x, y) lies inside or on the closed ring ``ring[lo:hi]`` (first vertex
    repeated last): on an edge, else by the winding number."""
    winding = 0
    for j in range(lo, hi - 1):
        cx, cy, dx, dy = ring[j, 0], ring[j, 1], ring[j + 1, 0], ring[j + 1, 1]
        side = (dx - cx) * (y - cy) - (dy - cy) * (x - cx)
        if (side == 0.0 and min(cx, dx) <= x <= max(cx, dx)
                and min(cy, dy) <= y <= max(cy, dy)):
            return True
        if cy <= y < dy and side > 0.0:
            winding += 1
        elif dy <= y < cy and side < 0.0:
            winding -= 1
    return winding != 0


def _ring_boxes_py(ring, ring_lo, which):
    """(len(which), 4) bounding boxes (x min, y min, x max, y max) of the rings ``which``."""
    box = np.empty((which.shape[0], 4))
    for w in range(which.shape[0]):
        lo, hi = ring_lo[which[w]], ring_lo[which[w] + 1]
        box[w, 0], box[w, 1] = ring[lo, 0], ring[lo, 1]
        box[w, 2], box[w, 3] = ring[lo, 0], ring[lo, 1]
        for j in range(lo, hi):
            box[w, 0] = min(box[w, 0], ring[j, 0])
            box[w, 1] = min(box[w, 1], ring[j, 1])
            box[w, 2] = max(box[w, 2], ring[j, 0])
            box[w, 3] = max(box[w, 3], ring[j, 1])
    return box


def _polygon_segment_py(sx, sy, ex, ey, ring, ring_lo, which, box, best):
    """The lower of ``best`` and the distance of the shadow (sx, sy) → (ex, ey) to the
    polygons ``which`` (ring p: ``ring[ring_lo[p]:ring_lo[p + 1]]``, closed; ``box``: their
    _ring_boxes_py): 0 when an end lies inside or on one (GEOS's containment test), else
    the nearest edge (_segment_segment_py; 0 where the shadow crosses it): shapely's
    distance, but within rounding of the boundary (the module docstring)."""
    x0, x1, y0, y1 = min(sx, ex), max(sx, ex), min(sy, ey), max(sy, ey)
    for w in range(which.shape[0]):
        lo, hi = ring_lo[which[w]], ring_lo[which[w] + 1]
        # an end can only be covered where the boxes overlap; an edge whose box is farther
        # from the shadow's than the nearest edge so far (with a slack past rounding: the
        # same minimum to the bit) is not nearer
        if (x1 >= box[w, 0] and x0 <= box[w, 2] and y1 >= box[w, 1] and y0 <= box[w, 3]
                and (_ring_covers_jit(sx, sy, ring, lo, hi)
                     or _ring_covers_jit(ex, ey, ring, lo, hi))):
            d = 0.0
        else:
            d = np.inf
            for j in range(lo, hi - 1):
                cx, cy, dx, dy = ring[j, 0], ring[j, 1], ring[j + 1, 0], ring[j + 1, 1]
                gx = max(max(min(cx, dx) - x1, x0 - max(cx, dx)), 0.0)
                gy = max(max(min(cy, dy) - y1, y0 - max(cy, dy)), 0.0)
                if gx * gx + gy * gy > d * d * (1.0 + 1e-9) + 1e-300:
                    continue
                e = _segment_segment_jit(sx, sy, ex, ey, cx, cy, dx, dy)
                if e < d:
                    d = e
        if d < best:
            best = d
    return best


def _polygon_clearance_py(start, end, ring, ring_lo, which, per_member):
    """Lower ``per_member`` (T, 12) to each member shadow's distance (start → end, (T, 12, 2))
    to the polygons ``which`` (_polygon_segment_py)."""
    box = _ring_boxes_jit(ring, ring_lo, which)
    for t in range(start.shape[0]):
        for m in range(start.shape[1]):
            per_member[t, m] = _polygon_segment_jit(start[t, m, 0], start[t, m, 1],
                                                    end[t, m, 0], end[t, m, 1], ring,
                                                    ring_lo, which, box, per_member[t, m])


def _roll_clearance_py(poses, ends, block_lo, block_hi, block_horizon, boxes, is_circle,
                       centres, radii, ring, ring_lo, clearance, closest):
    """truss.obstacle_clearance of each block of instants ``block_lo[b]:block_hi[b]`` of
    (T, 6, 3) ``poses`` with horizon ``block_horizon[b]``, into ``clearance`` and ``closest``
    (T,): the obstacles whose box (``boxes`` (n, 4)) comes within the horizon of the
    block's box, circles (``is_circle``; ``centres``, ``radii`` by obstacle) and polygons
    (rings by obstacle), the nearest member (first of the minimum), inf beyond the
    horizon; the operations of the numpy code, so the same floats."""
    n = boxes.shape[0]
    near_c = np.empty(n, dtype=np.int64)
    near_p = np.empty(n, dtype=np.int64)
    for b in range(block_lo.shape[0]):
        lo, hi, h = block_lo[b], block_hi[b], block_horizon[b]
        low_x, low_y, high_x, high_y = np.inf, np.inf, -np.inf, -np.inf
        for t in range(lo, hi):
            for k in range(6):
                low_x = min(low_x, poses[t, k, 0])
                low_y = min(low_y, poses[t, k, 1])
                high_x = max(high_x, poses[t, k, 0])
                high_y = max(high_y, poses[t, k, 1])
        nc = 0
        npg = 0
        for i in range(n):
            if (boxes[i, 0] <= high_x + h and boxes[i, 2] >= low_x - h
                    and boxes[i, 1] <= high_y + h and boxes[i, 3] >= low_y - h):
                if is_circle[i]:
                    near_c[nc] = i
                    nc += 1
                else:
                    near_p[npg] = i
                    npg += 1
        if nc + npg == 0:
            for t in range(lo, hi):
                clearance[t] = np.inf
                closest[t] = 0
            continue
        c_centres = np.empty((nc, 2))
        c_radii = np.empty(nc)
        for c in range(nc):
            c_centres[c, 0] = centres[near_c[c], 0]
            c_centres[c, 1] = centres[near_c[c], 1]
            c_radii[c] = radii[near_c[c]]
        which = near_p[:npg].copy()
        pbox = np.empty((npg, 4))           # their boxes: the obstacles' (the same floats)
        for w in range(npg):
            for c in range(4):
                pbox[w, c] = boxes[which[w], c]
        for t in range(lo, hi):
            value = np.inf
            at = 0
            for m in range(12):
                sx, sy = poses[t, ends[m, 0], 0], poses[t, ends[m, 0], 1]
                ex, ey = poses[t, ends[m, 1], 0], poses[t, ends[m, 1], 1]
                d = np.inf
                if nc:
                    d = _circle_segment_jit(sx, sy, ex, ey, c_centres, c_radii, d)
                if npg:
                    d = _polygon_segment_jit(sx, sy, ex, ey, ring, ring_lo, which, pbox, d)
                if d < value or m == 0:
                    value = d
                    at = m
            clearance[t] = np.inf if value > h else value
            closest[t] = at


def _build() -> None:
    global _ground_margin, _circles, _polygons, _roll_clearance, _state
    global _margin_of_jit, _point_segment_jit, _segment_segment_jit, _ring_covers_jit
    global _circle_segment_jit, _polygon_segment_jit, _ring_boxes_jit
    if numba_disabled():
        _state = "off"
        return
    try:
        _margin_of_jit = njit(_margin_of_py)        # callees first (module globals)
        _point_segment_jit = njit(_point_segment_py)
        _segment_segment_jit = njit(_segment_segment_py)
        _ring_covers_jit = njit(_ring_covers_py)
        _circle_segment_jit = njit(_circle_segment_py)
        _polygon_segment_jit = njit(_polygon_segment_py)
        _ring_boxes_jit = njit(_ring_boxes_py)
        polygons = njit(_polygon_clearance_py)
        square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]])
        square_lo = np.array([0, 4], dtype=np.int64)
        polygons(np.zeros((1, 12, 2)), np.ones((1, 12, 2)), square, square_lo,
                 np.zeros(1, dtype=np.int64), np.full((1, 12), np.inf))
        roll_clearance = njit(_roll_clearance_py)
        one = np.zeros(1, dtype=np.int64)
        roll_clearance(np.zeros((1, 6, 3)), np.zeros((12, 2), dtype=np.int64), one, one + 1,
                       np.ones(1),
                       np.zeros((2, 4)), np.array([True, False]), np.zeros((2, 2)),
                       np.ones(2), square, np.array([0, 0, 4], dtype=np.int64),
                       np.empty(1), np.empty(1, dtype=np.int64))
        ground_margin = njit(_ground_margin_py)
        circles = njit(_circle_clearance_py)
        ground_margin(np.zeros((1, 2)), np.zeros((1, 6, 3)), np.ones((1, 6), dtype=np.bool_),
                      np.empty(1))
        circles(np.zeros((1, 12, 2)), np.ones((1, 12, 2)), np.zeros((1, 2)), np.ones(1),
                np.full((1, 12), np.inf))
        _ground_margin, _circles, _polygons = ground_margin, circles, polygons
        _roll_clearance = roll_clearance
        _state = "numba"
    except Exception as err:  # noqa: BLE001 - any failure to import or compile: numpy
        _state = "off"
        log.warning("compiled checks unavailable (%s: %s); the numpy code measures them",
                    type(err).__name__, err)


def ground_margin(point: np.ndarray, poses: np.ndarray, ground: np.ndarray
                  ) -> np.ndarray | None:
    """The stability margin of (T, 2) points x_C in the hull of each instant's contacts
    ((T, 6, 3) poses, (T, 6) ground mask; -inf with fewer than three) from the compiled
    loop (the floats of the numpy code in checks._stability), or None when that is in use."""
    if _state == "unset":
        _build()
    if _ground_margin is None:
        return None
    out = np.empty(len(point))
    _ground_margin(np.ascontiguousarray(point, dtype=np.float64),
                   np.ascontiguousarray(poses, dtype=np.float64),
                   np.ascontiguousarray(ground, dtype=np.bool_), out)
    return out


def circle_clearance(start: np.ndarray, end: np.ndarray, centres: np.ndarray,
                     radii: np.ndarray, per_member: np.ndarray) -> bool:
    """Lower ``per_member`` (T, 12, C-contiguous float64, updated in place) to the member
    shadows' clearance to the circles, from the compiled loop; False (nothing done) when
    the numpy code is in use."""
    if _state == "unset":
        _build()
    if _circles is None:
        return False
    _circles(np.ascontiguousarray(start, dtype=np.float64),
             np.ascontiguousarray(end, dtype=np.float64),
             np.ascontiguousarray(centres, dtype=np.float64).reshape(-1, 2),
             np.ascontiguousarray(radii, dtype=np.float64), per_member)
    return True


def polygon_clearance(start: np.ndarray, end: np.ndarray, ring: np.ndarray,
                      ring_lo: np.ndarray, which: np.ndarray, per_member: np.ndarray) -> bool:
    """Lower ``per_member`` (T, 12, C-contiguous float64, updated in place) to the member
    shadows' distance to the polygons ``which`` (closed rings ``ring[ring_lo[p]:ring_lo[p +
    1]]``, as :func:`.truss.obstacle_rings` builds them), from the compiled loop (the floats
    of ``shapely.distance`` but within rounding of a boundary, see the module docstring);
    False (nothing done) when the numpy code is in use."""
    if _state == "unset":
        _build()
    if _polygons is None:
        return False
    _polygons(np.ascontiguousarray(start, dtype=np.float64),
              np.ascontiguousarray(end, dtype=np.float64), ring, ring_lo,
              np.ascontiguousarray(which, dtype=np.int64), per_member)
    return True


def roll_clearance(poses: np.ndarray, ends: np.ndarray, block_lo: np.ndarray,
                   block_hi: np.ndarray, block_horizon: np.ndarray, boxes: np.ndarray,
                   is_circle: np.ndarray, centres: np.ndarray, radii: np.ndarray,
                   ring: np.ndarray, ring_lo: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray] | None:
    """(clearance, closest member) of every instant of (T, 6, 3) ``poses`` (members: the
    (12, 2) node pairs ``ends``), measured block
    by block as :func:`.truss.obstacle_clearance` measures each block (its horizon, the
    obstacles near it), in one compiled call; every obstacle must be a circle or a polygon
    with a ring (the caller checks). None when the numpy code is in use."""
    if _state == "unset":
        _build()
    if _roll_clearance is None:
        return None
    count = len(poses)
    clearance = np.empty(count)
    closest = np.empty(count, dtype=np.int64)
    f64, i64 = np.float64, np.int64
    _roll_clearance(np.ascontiguousarray(poses, dtype=f64),
                    np.ascontiguousarray(ends, dtype=i64),
                    np.ascontiguousarray(block_lo, dtype=i64),
                    np.ascontiguousarray(block_hi, dtype=i64),
                    np.ascontiguousarray(block_horizon, dtype=f64),
                    np.ascontiguousarray(boxes, dtype=f64),
                    np.ascontiguousarray(is_circle, dtype=np.bool_),
                    np.ascontiguousarray(centres, dtype=f64),
                    np.ascontiguousarray(radii, dtype=f64), ring, ring_lo, clearance, closest)
    return clearance, closest

