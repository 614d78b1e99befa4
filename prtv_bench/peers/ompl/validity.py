"""Where the disk robot may be: OMPL's state validity checker and the vectorised path checks.

State space: R², bounds = workspace bounds shrunk by ``r`` (the disk stays inside them).
A state is valid when its centre is inside those bounds and
``Workspace.distance_to_obstacles(centre) > r + δ/2``, δ = ``check_resolution_m``.
Motions are checked by OMPL's discrete motion validator at spacing ≤ δ (state validity
checking resolution δ / maximum extent). Because the distance to the obstacles is
1-Lipschitz, every point of a checked motion lies within δ/2 of a checked state and so at
more than ``r`` from every obstacle: the continuous motion is collision-free, not just its
samples (at the price of δ/2 extra clearance; δ = 0.05 m by default). The returned path is
checked again, vectorised, at spacing δ/4 (``min_clearance_m`` of the plan).

By default the planner's path is simplified by :func:`shortcut_path`: candidate points every
0.5 m along it, and from each kept point a straight, checked motion to the farthest candidate
it reaches (deterministic, vectorised, 15-40 ms on the paper's worlds). OMPL's own
``simplifyMax`` (``simplify: ompl``) gives paths 0-3 % shorter there but costs 0.2-0.3 s,
ten times RRT-Connect's solve, through the per-state Python checker; ``simplify: none``
keeps the raw path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from prtv_bench.workspace import Workspace


class DiskValidity:
    """Validity of a disk robot's centre in ``workspace``.

    ``__call__(state)`` is OMPL's state validity checker (centre in the shrunk bounds and
    ``distance_to_obstacles > radius + margin``); :meth:`clearance` and
    :meth:`path_min_clearance` are the vectorised checks used on whole paths.
    """

    def __init__(self, workspace: Workspace, radius_m: float, margin_m: float):
        self.workspace = workspace
        self.radius_m = float(radius_m)
        self.required_m = float(radius_m) + float(margin_m)
        b = workspace.bounds
        self.low = (b.x_min + self.radius_m, b.y_min + self.radius_m)
        self.high = (b.x_max - self.radius_m, b.y_max - self.radius_m)
        self.calls = 0
        self.error: BaseException | None = None

    def point_valid(self, x: float, y: float) -> bool:
        if not (self.low[0] <= x <= self.high[0] and self.low[1] <= y <= self.high[1]):
            return False
        d = self.workspace.distance_to_obstacles(np.array([[x, y]], dtype=float))[0]
        return bool(d > self.required_m)

    def __call__(self, state: Any) -> bool:
        self.calls += 1
        try:
            return self.point_valid(state[0], state[1])
        except BaseException as err:  # never let an exception cross into OMPL's C++
            if self.error is None:
                self.error = err
            return False

    def inside_bounds(self, points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points)
        return ((p[:, 0] >= self.low[0]) & (p[:, 0] <= self.high[0])
                & (p[:, 1] >= self.low[1]) & (p[:, 1] <= self.high[1]))

    def path_min_clearance(self, waypoints: np.ndarray, spacing_m: float) -> tuple[float, bool]:
        """(minimum distance of the densely resampled path to the obstacles, whether every
        sample is inside the shrunk bounds), one vectorised query."""
        dense = resample_polyline(waypoints, spacing_m)
        if len(dense) == 0:
            return math.inf, True
        d = self.workspace.distance_to_obstacles(dense)
        return float(d.min()), bool(self.inside_bounds(dense).all())


    def segment_valid(self, a: np.ndarray, b: np.ndarray, spacing_m: float) -> bool:
        """The straight motion a -> b, checked as OMPL checks one (states at spacing <=
        ``spacing_m``, each with the validity margin), in one vectorised query."""
        pts = resample_polyline(np.array([a, b], dtype=float), spacing_m)
        if not self.inside_bounds(pts).all():
            return False
        return bool((self.workspace.distance_to_obstacles(pts) > self.required_m).all())


def shortcut_path(waypoints: np.ndarray, validity: DiskValidity, spacing_m: float, *,
                  candidate_spacing_m: float = 0.5, passes: int = 2) -> np.ndarray:
    """Deterministic shortcutting of a valid path.

    The path is resampled at ``candidate_spacing_m`` (candidate points along it, so that
    corners can be cut, not only skipped). From each kept point the farthest later candidate
    that a checked straight motion reaches is found by galloping then bisection over the
    candidates (reachability is nearly monotone along a path; every accepted segment is
    checked, so the result is valid either way), and the walk goes on from there. Repeated
    ``passes`` times on the result; the first and last point are kept.
    """
    w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    for _ in range(passes):
        if len(w) <= 2:
            break
        c = resample_polyline(w, candidate_spacing_m)
        n = len(c)
        keep = [0]
        i = 0
        while i < n - 1:
            if validity.segment_valid(c[i], c[n - 1], spacing_m):
                keep.append(n - 1)
                break
            lo, step = i + 1, 1  # c[i] -> c[i + 1] lies on the (valid) path
            hi = n - 1           # known unreachable
            while lo + step < hi and validity.segment_valid(c[i], c[lo + step], spacing_m):
                lo, step = lo + step, step * 2
            hi = min(hi, lo + step)
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if validity.segment_valid(c[i], c[mid], spacing_m):
                    lo = mid
                else:
                    hi = mid
            keep.append(lo)
            i = lo
        shorter = c[keep]
        if _length(shorter) >= _length(w) - 1e-9 and len(shorter) >= len(w):
            break
        w = shorter
    return w


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def resample_polyline(points: np.ndarray, spacing_m: float) -> np.ndarray:
    """The polyline through ``points`` sampled at spacing <= ``spacing_m`` (vertices kept)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return p
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:], strict=True):
        n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / spacing_m)))
        t = np.arange(1, n + 1, dtype=float)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)
