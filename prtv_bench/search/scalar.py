"""Scalar twins of the support-polygon geometry of :mod:`.polygons`, bit for bit.

The search loop works on one polygon at a time, where numpy's per-call overhead dominated
(the search-speed work). These functions take feet as flat 6-tuples ``(x0, y0, x1, y1, x2, y2)`` and
perform the same IEEE operations in the same order as their array versions in
:mod:`.polygons`, so their results are the same to the last bit
(tests/search/test_polygons.py checks this on random input). Neither version uses numpy's
``@`` (the BLAS kernel of the CPU decides its rounding): a 2-vector product is :func:`dot2`
here and the same written-out expression there, so plans are the same on every machine.
"""

from __future__ import annotations

import math

import numpy as np

#: edge e of a polygon joins feet EDGE_A[e] and EDGE_B[e]; EDGE_OPP[e] is the opposite one
EDGE_A = np.array([0, 1, 2])
EDGE_B = np.array([1, 2, 0])
EDGE_OPP = np.array([2, 0, 1])

#: per edge, the flat-tuple offsets of its two feet and of the opposite one (EDGE_A, EDGE_B,
#: EDGE_OPP times 2, as Python ints: indexing the arrays cost more than the arithmetic)
_EDGE_OFFSETS = tuple((2 * int(a), 2 * int(b), 2 * int(c))
                      for a, b, c in zip(EDGE_A, EDGE_B, EDGE_OPP, strict=True))

#: a polygon's feet as a flat tuple (x0, y0, x1, y1, x2, y2)
Feet = tuple[float, float, float, float, float, float]


def dot2(a0: float, a1: float, b0: float, b1: float) -> float:
    """The dot product of (a0, a1) and (b0, b1) as :mod:`.polygons` writes it out:
    ``a0*b0 + a1*b1``, two roundings of the products and one of the sum, in that order."""
    return a0 * b0 + a1 * b1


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
        scale = max(norm, 1e-300)   # make_foots' sqrt(ey² + ex²): a sum is commutative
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
    depth = dot2(fx - ax, fy - ay, ux, uy)      # > 0: outward of the apex
    if -inward <= depth <= 0.0:
        return fx, fy
    level = 0.0 if depth > 0.0 else -inward
    half = math.sqrt(max(margin_m ** 2 - level ** 2, 0.0))
    t = min(max(dot2(dx, dy, -uy, ux), -half), half)
    return (ax + level * ux) + t * -uy, (ay + level * uy) + t * ux


def edge_outward_normal_xy(feet: Feet, edge: int) -> tuple[float, float]:
    """:func:`edge_outward_normal` on a flat feet tuple."""
    a, b, c = _EDGE_OFFSETS[edge]
    x1, y1, x2, y2, x3, y3 = feet[a], feet[a + 1], feet[b], feet[b + 1], feet[c], feet[c + 1]
    dx, dy = x2 - x1, y2 - y1
    h = max(math.hypot(dx, dy), 1e-300)
    nx, ny = -dy / h, dx / h
    mx, my = 0.5 * (x1 + x2) - x3, 0.5 * (y1 + y2) - y3
    if dot2(mx, my, nx, ny) >= 0:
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
