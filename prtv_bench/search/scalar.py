"""Scalar twins of the support-polygon geometry of :mod:`.polygons`, bit for bit.

The search loop works on one polygon at a time, where numpy's per-call overhead dominated
(issue 13). These functions take feet as flat 6-tuples ``(x0, y0, x1, y1, x2, y2)`` and
perform the same IEEE operations in the same order as their array versions in
:mod:`.polygons`, so their results are the same to the last bit
(tests/search/test_polygons.py checks this on random input); the one operation numpy does
differently, the 2-vector ``@`` (BLAS fuses one multiply-add), is reproduced exactly by
:func:`dot2`.
"""

from __future__ import annotations

import math

import numpy as np

#: edge e of a polygon joins feet EDGE_A[e] and EDGE_B[e]; EDGE_OPP[e] is the opposite one
EDGE_A = np.array([0, 1, 2])
EDGE_B = np.array([1, 2, 0])
EDGE_OPP = np.array([2, 0, 1])

#: a polygon's feet as a flat tuple (x0, y0, x1, y1, x2, y2)
Feet = tuple[float, float, float, float, float, float]
_SPLIT = 134217729.0        # 2**27 + 1: Dekker's splitting constant


def _fused(a: float, b: float, c: float) -> float:
    """``a*b + c`` rounded once: Dekker's exact two-product ``a*b = p + e``, then
    ``math.fsum``'s correctly rounded sum of p, e and c."""
    p = a * b
    t = _SPLIT * a
    ah = t - (t - a)
    al = a - ah
    t = _SPLIT * b
    bh = t - (t - b)
    bl = b - bh
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return math.fsum((p, e, c))


def _numpy_dot(a0: float, a1: float, b0: float, b1: float) -> float:
    return float(np.array((a0, a1)) @ np.array((b0, b1)))


def _fused_dot(a0: float, a1: float, b0: float, b1: float) -> float:
    p = a0 * b0
    if not (1e-280 < abs(p) < 1e280 and 1e-140 < abs(a1) < 1e140
            and 1e-140 < abs(b1) < 1e140):
        return _numpy_dot(a0, a1, b0, b1)   # outside the range Dekker's split is exact
    return _fused(a1, b1, p)


def _plain_dot(a0: float, a1: float, b0: float, b1: float) -> float:
    return a0 * b0 + a1 * b1


def _pick_dot():
    """The scalar function that gives ``np.array((a0, a1)) @ np.array((b0, b1))`` to the
    last bit on this machine. The BLAS behind numpy's ``@`` fuses the second product
    into a multiply-add (one rounding less than ``a0*b0 + a1*b1``, a different result in
    a quarter of cases); a BLAS that does not is detected here, on fixed random input,
    and the plain or (if neither matches) numpy's own product is used instead."""
    rng = np.random.default_rng(20260113)
    a = rng.normal(size=(512, 2)) * rng.uniform(1e-3, 50.0, size=(512, 1))
    b = rng.normal(size=(512, 2))
    want = [float(x @ y) for x, y in zip(a, b, strict=True)]
    for candidate in (_fused_dot, _plain_dot):
        got = [candidate(float(x[0]), float(x[1]), float(y[0]), float(y[1]))
               for x, y in zip(a, b, strict=True)]
        if got == want:
            return candidate
    return _numpy_dot


#: ``dot2(a0, a1, b0, b1)``: numpy's ``@`` of two 2-vectors, bit for bit
dot2 = _pick_dot()


def foot_alternatives(feet: Feet, nominal_length: float, first_edge: int = 0
                      ) -> list[tuple[float, float, bool]]:
    """:func:`make_foots` of one polygon: ``[(x, y, valid) for edges first_edge..2]``,
    the same floats as the array version (same operations in the same order)."""
    pts = ((feet[0], feet[1]), (feet[2], feet[3]), (feet[4], feet[5]))
    length = float(nominal_length)
    h2_min = (0.05 * length) * (0.05 * length)
    out = []
    for e in range(first_edge, 3):
        (x1, y1), (x2, y2), (x3, y3) = pts[e], pts[(e + 1) % 3], pts[(e + 2) % 3]
        mx, my = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
        ex, ey = x2 - x1, y2 - y1
        norm = math.sqrt(ex * ex + ey * ey)
        half = 0.5 * norm
        scale = max(math.sqrt(ey * ey + ex * ex), 1e-300)
        nx, ny = -ey / scale, ex / scale
        side = (mx - x3) * nx + (my - y3) * ny
        if side < 0:
            nx, ny = -nx, -ny
        h2 = length * length - half * half
        height = math.sqrt(h2) if h2 > 0.0 else 0.0
        out.append((mx + height * nx, my + height * ny, h2 > h2_min))
    return out


def distort_foot_xy(ax: float, ay: float, ox: float, oy: float, margin_m: float,
                    outward: tuple[float, float] | None = None,
                    max_inward_m: float = 0.0) -> tuple[float, float]:
    """:func:`distort_foot` on scalars: alternative (ax, ay), objective (ox, oy)."""
    dx, dy = ox - ax, oy - ay
    dist = math.hypot(dx, dy)
    if dist <= margin_m:
        fx, fy = ox, oy
    else:
        s = margin_m / dist
        fx, fy = ax + dx * s, ay + dy * s
    if outward is None:
        return fx, fy
    ux, uy = outward
    inward = min(max_inward_m, margin_m)
    # depth (numpy's (foot - alternative) @ outward) only goes into comparisons: the plain
    # products decide them unless depth is within rounding of 0 or -inward
    ex, ey = fx - ax, fy - ay
    depth = ex * ux + ey * uy
    slack = 1e-12 * (abs(ex * ux) + abs(ey * uy)) + 1e-300
    if abs(depth) <= slack or abs(depth + inward) <= slack + 1e-12 * inward:
        depth = dot2(ex, ey, ux, uy)
    if -inward <= depth <= 0.0:
        return fx, fy
    level = 0.0 if depth > 0.0 else -inward
    half = math.sqrt(max(margin_m ** 2 - level ** 2, 0.0))
    t = dx * -uy + dy * ux
    slack = 1e-12 * (abs(dx * uy) + abs(dy * ux)) + 1e-300
    if t > half + slack:
        t = half
    elif t < -half - slack:
        t = -half
    else:
        t = min(max(dot2(dx, dy, -uy, ux), -half), half)
    return (ax + level * ux) + t * -uy, (ay + level * uy) + t * ux


def edge_outward_normal_xy(feet: Feet, edge: int) -> tuple[float, float]:
    """:func:`edge_outward_normal` on a flat feet tuple."""
    a, b, c = 2 * int(EDGE_A[edge]), 2 * int(EDGE_B[edge]), 2 * int(EDGE_OPP[edge])
    x1, y1, x2, y2, x3, y3 = feet[a], feet[a + 1], feet[b], feet[b + 1], feet[c], feet[c + 1]
    dx, dy = x2 - x1, y2 - y1
    h = max(math.hypot(dx, dy), 1e-300)
    nx, ny = -dy / h, dx / h
    mx, my = 0.5 * (x1 + x2) - x3, 0.5 * (y1 + y2) - y3
    side = mx * nx + my * ny            # only its sign matters: exact unless near 0
    if abs(side) <= 1e-12 * (abs(mx * nx) + abs(my * ny)) + 1e-300:
        side = dot2(mx, my, nx, ny)
    if side >= 0:
        return nx, ny
    return -nx, -ny


def contains_xy(feet: Feet, px: float, py: float) -> bool:
    """:func:`contains_point` on a flat feet tuple."""
    ax, ay, bx, by, cx, cy = feet
    d1 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    d2 = (cx - bx) * (py - by) - (cy - by) * (px - bx)
    d3 = (ax - cx) * (py - cy) - (ay - cy) * (px - cx)
    has_neg = d1 < 0 or d2 < 0 or d3 < 0
    has_pos = d1 > 0 or d2 > 0 or d3 > 0
    return not (has_neg and has_pos)
