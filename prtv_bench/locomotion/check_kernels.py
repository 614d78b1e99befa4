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
_ground_margin = None
_circles = None
_margin_of_jit = None   # the compiled _margin_of_py, which the margin loops call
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


def _support_margin_py(point, support, out):
    """:func:`.truss.support_margin` of (T, 2) points in the hulls of (T, K, 2) contacts."""
    for t in range(support.shape[0]):
        out[t] = _margin_of_jit(point[t, 0], point[t, 1], support[t], support.shape[1])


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
    global _margin, _ground_margin, _circles, _state, _margin_of_jit
    if numba_disabled():
        _state = "off"
        return
    try:
        _margin_of_jit = njit(_margin_of_py)        # callee first (a module global)
        margin = njit(_support_margin_py)
        ground_margin = njit(_ground_margin_py)
        circles = njit(_circle_clearance_py)
        margin(np.zeros((1, 2)), np.eye(3)[:, :2].reshape(1, 3, 2).copy(), np.empty(1))
        ground_margin(np.zeros((1, 2)), np.zeros((1, 6, 3)), np.ones((1, 6), dtype=np.bool_),
                      np.empty(1))
        circles(np.zeros((1, 12, 2)), np.ones((1, 12, 2)), np.zeros((1, 2)), np.ones(1),
                np.full((1, 12), np.inf))
        _margin, _ground_margin, _circles = margin, ground_margin, circles
        _state = "numba"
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
