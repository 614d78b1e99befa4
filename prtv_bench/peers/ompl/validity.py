"""Where the disk robot may be: the exact state validity check and the vectorised path checks.

State space: R², bounds = workspace bounds shrunk by ``r`` (the disk stays inside them).
A state is valid when its centre is inside those bounds and
``Workspace.distance_to_obstacles(centre) > r + δ/2``, δ = ``check_resolution_m``.
Motions are checked at spacing ≤ δ (OMPL's discrete motion validator, state validity
checking resolution δ / maximum extent, or the field's motion validator, which gives its
answers for the same states). Because the distance to the obstacles is 1-Lipschitz, every point of a
checked motion lies within δ/2 of a checked state and so at more than ``r`` from every
obstacle: the continuous motion is collision-free, not just its samples (at the price of
δ/2 extra clearance; δ = 0.05 m by default). The returned path is checked again,
vectorised, at spacing δ/4 (``min_clearance_m`` of the plan; not part of the plan time).

:class:`DiskValidity` is the exact check (``checker: shapely``: one
``distance_to_obstacles`` query, analytic for circles and shapely for the other obstacles,
per state, 10-40 µs). The default ``checker: field``
(:class:`~prtv_bench.peers.ompl.field.FieldValidity`) answers the same, state by state,
from a precomputed clearance field and calls this exact check only near the boundary.

Simplification: by default OMPL's own ``PathSimplifier`` (``simplify: ompl``:
``SimpleSetup.simplifySolution()``, i.e. ``PathSimplifier::simplifyMax``, OMPL's standard
post-processing, through the run's checks). ``simplify: shortcut`` keeps the
project's earlier step, :func:`shortcut_path`: candidate points every 0.5 m along the path,
and from each kept point a straight, checked motion to the farthest candidate it reaches
(deterministic, vectorised); it was the default while every OMPL check went through
shapely and made simplifyMax cost ten times RRT-Connect's solve. ``simplify: none`` keeps
the raw path.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from prtv_bench.workspace import Workspace


class DiskValidity:
    """Validity of a disk robot's centre in ``workspace``.

    ``__call__(state)`` is OMPL's state validity checker with ``checker: shapely`` (centre
    in the shrunk bounds and ``distance_to_obstacles > radius + margin``);
    :meth:`point_valid` is the same check on coordinates (the field's fallback), and
    :meth:`points_clear`, :meth:`segment_valid` and :meth:`path_min_clearance` are the
    vectorised checks used on many states and whole paths.
    """

    def __init__(self, workspace: Workspace, radius_m: float, margin_m: float, *,
                 timed: bool = False):
        self.workspace = workspace
        self.radius_m = float(radius_m)
        self.required_m = float(radius_m) + float(margin_m)
        b = workspace.bounds
        self.low = (b.x_min + self.radius_m, b.y_min + self.radius_m)
        self.high = (b.x_max - self.radius_m, b.y_max - self.radius_m)
        self.calls = 0
        #: time spent inside :meth:`__call__` (with ``timed``; 0 otherwise)
        self.callback_s = 0.0
        self.timed = bool(timed)
        self.error: BaseException | None = None

    def point_valid(self, x: float, y: float) -> bool:
        """The exact check: ``(x, y)`` inside the shrunk bounds and
        ``distance_to_obstacles > required_m``."""
        if not (self.low[0] <= x <= self.high[0] and self.low[1] <= y <= self.high[1]):
            return False
        d = self.workspace.distance_to_obstacles(np.array([[x, y]], dtype=float))[0]
        return bool(d > self.required_m)

    def points_clear(self, points: np.ndarray) -> np.ndarray:
        """``distance_to_obstacles > required_m`` for each of the (n, 2) ``points`` (no
        bounds test), one vectorised query: the exact check of many states at once."""
        return self.workspace.distance_to_obstacles(points) > self.required_m

    def __call__(self, state: Any) -> bool:
        """OMPL's state validity checker (exact); counts calls, optionally times them."""
        self.calls += 1
        t = time.perf_counter() if self.timed else 0.0
        try:
            return self.point_valid(state[0], state[1])
        except BaseException as err:  # never let an exception cross into OMPL's C++
            if self.error is None:
                self.error = err
            return False
        finally:
            if self.timed:
                self.callback_s += time.perf_counter() - t

    @property
    def state_valid(self) -> DiskValidity:
        """The callable to give OMPL as state validity checker (this object)."""
        return self

    @property
    def exact_calls(self) -> int:
        """States checked exactly: all of them."""
        return self.calls

    @property
    def motions(self) -> int:
        """Motions checked in Python: none (OMPL's discrete motion validator calls
        :meth:`__call__` per state)."""
        return 0

    def inside_bounds(self, points: np.ndarray) -> np.ndarray:
        """Mask of the (n, 2) ``points`` inside the shrunk bounds."""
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
