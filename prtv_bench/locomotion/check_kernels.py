"""Compiled loops of the report's per-instant checks (:mod:`.checks`): the stability margin
and the clearance of the members' shadows to circular obstacles.

:func:`.checks.evaluate` measures every instant of a roll (about 40 per support polygon).
Two of its measures were numpy passes over all instants whose cost was mostly the
temporaries of small per-pair and per-circle steps: the signed distance of x_C to the
contact hull (:func:`.truss.support_margin`, a pass per pair of contacts) and the distance
of each member's shadow to each nearby circle (:func:`.truss.obstacle_clearance`, a pass per
chunk of circles). The loops here compute the same formulas, in the same order, one instant
at a time, so they give the same floats (``tests/locomotion/test_check_kernels.py``
compares them with the numpy code bit for bit). The numpy code stays the fallback: with
``PRTV_BENCH_NUMBA=0``, without numba or when a loop fails to compile, these functions
return None and the caller runs it. Compiled on first use, cached on disk like the other
kernels (:data:`prtv_bench.numba_support.COMPILED_MODULES`).
"""

from __future__ import annotations

import logging

import numpy as np

from prtv_bench.numba_support import njit, numba_disabled

log = logging.getLogger(__name__)

_EPS = 1e-12
_margin = None
_circles = None
_state = "unset"    # "unset" | "numba" | "off"


def _support_margin_py(point, support, out):
    """:func:`.truss.support_margin` of (T, 2) points in the hulls of (T, K, 2) contacts."""
    count = support.shape[0]
    k = support.shape[1]
    for t in range(count):
        best = np.inf
        for i in range(k):
            for j in range(i + 1, k):
                px, py = support[t, i, 0], support[t, i, 1]
                dx, dy = support[t, j, 0] - px, support[t, j, 1] - py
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
                    side = (support[t, m, 0] - px) * nx + (support[t, m, 1] - py) * ny
                    if side < -scale:
                        positive = False
                    if side > scale:
                        negative = False
                if not (positive or negative):
                    continue
                dist = (point[t, 0] - px) * nx + (point[t, 1] - py) * ny
                if not positive:
                    dist = -dist
                if dist < best:
                    best = dist
        out[t] = best


def _circle_clearance_py(start, end, centres, radii, per_member):
    """Lower ``per_member`` (T, 12) to each member shadow's distance (start → end, (T, 12, 2))
    to the circles (centres (K, 2), radii (K,)), 0 where it touches one (truss's
    _point_segment_distance minus the radius, at least 0)."""
    for t in range(start.shape[0]):
        for m in range(start.shape[1]):
            sx, sy = start[t, m, 0], start[t, m, 1]
            dx, dy = end[t, m, 0] - sx, end[t, m, 1] - sy
            length2 = dx * dx + dy * dy
            length2 = length2 if length2 > _EPS else _EPS
            best = per_member[t, m]
            for c in range(centres.shape[0]):
                s = ((centres[c, 0] - sx) * dx + (centres[c, 1] - sy) * dy) / length2
                s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
                ex = sx + dx * s - centres[c, 0]
                ey = sy + dy * s - centres[c, 1]
                d = np.sqrt(ex * ex + ey * ey) - radii[c]
                d = d if d > 0.0 else 0.0
                if d < best:
                    best = d
            per_member[t, m] = best


def _build() -> None:
    global _margin, _circles, _state
    if numba_disabled():
        _state = "off"
        return
    try:
        margin = njit(_support_margin_py)
        circles = njit(_circle_clearance_py)
        margin(np.zeros((1, 2)), np.eye(3)[:, :2].reshape(1, 3, 2).copy(), np.empty(1))
        circles(np.zeros((1, 12, 2)), np.ones((1, 12, 2)), np.zeros((1, 2)), np.ones(1),
                np.full((1, 12), np.inf))
        _margin, _circles, _state = margin, circles, "numba"
    except Exception as err:  # noqa: BLE001 - any failure to import or compile: numpy
        _state = "off"
        log.warning("compiled checks unavailable (%s: %s); the numpy code measures them",
                    type(err).__name__, err)


def support_margin(point: np.ndarray, support: np.ndarray) -> np.ndarray | None:
    """:func:`.truss.support_margin` of (T, 2) points and (T, K, 2) contacts from the
    compiled loop (the same floats), or None when the numpy code is in use."""
    if _state == "unset":
        _build()
    if _margin is None:
        return None
    out = np.empty(len(point))
    _margin(np.ascontiguousarray(point, dtype=np.float64),
            np.ascontiguousarray(support, dtype=np.float64), out)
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
