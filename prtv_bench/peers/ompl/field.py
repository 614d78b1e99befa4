"""The fast state and motion validity checks of the disk robot: a precomputed clearance
field answered by one index lookup, with the exact check only where the field cannot decide.

Why: through shapely one exact check costs 10-40 µs, and it was 70-90 % of an OMPL peer's
plan time, so PRT-V vs OMPL measured our callback, not OMPL. OMPL calls Python once per
state (about 0.4 µs of that is the call itself), so the check behind the call must be a
lookup.

The field. ``d(p)`` (:meth:`~prtv_bench.workspace.Workspace.distance_to_obstacles`) is
1-Lipschitz, so for every point ``p`` of a square cell of centre ``c`` and half-diagonal
``R``: ``|d(p) - d(c)| <= R``. A cell is *free* when ``d(c) - R > required`` (every state in
it is valid), *blocked* when ``d(c) + R <= required`` (every state in it is invalid), and
*unsure* otherwise (it lies within one half-diagonal of the level set ``d = required``). The
field is built coarse to fine (a quadtree over a grid of cell ``cell_m``): only unsure cells
are split and only their children's centres are measured, in one vectorised exact distance
query per level, so the cost follows the length of the level set, not the area. Inside an
obstacle ``d(c) = 0`` says nothing about the neighbours, so there the field uses minus the
depth of ``c`` in an obstacle that contains it (:func:`_depth`, a signed distance that is
also 1-Lipschitz on that side), which blocks whole coarse cells deep inside walls. ``R``
carries an absolute slack (:data:`SLACK`) far above the rounding of the distances and of the
index arithmetic, so a cell's verdict holds for every state the lookup puts in it.

The check (:class:`FieldValidity`) is then: the same bounds comparisons as the exact check,
one lookup, and for an unsure cell the exact check itself. Its answer is therefore the
exact check's answer, state by state (``tests/peers/test_ompl_field.py`` proves it with
hypothesis over random worlds and points). The motion validator
(:meth:`FieldValidity.motion_valid`, installed as an OMPL ``MotionValidator`` for the
planners of :data:`~prtv_bench.peers.ompl.catalog.OMPL_PLANNERS` with
``python_motions``) answers what OMPL's ``DiscreteMotionValidator`` answers (``s2``, and
``s1 + (s2 - s1)·j/n`` for ``j = 1..n-1``, ``n = validSegmentCount``, all valid) in one
Python call per motion: from ``s1`` it steps along the motion by the *free radius* of the
cell it is in (a FREE cell's ``d(C) - R - required``: every point that close to the cell is
valid, so are the states passed over), and looks up the states beyond the last step one by
one or in one vectorised lookup, with OMPL's arithmetic for each state (the exact check of
an unsure state sees the very state OMPL would have checked).

The field depends on the workspace, the required clearance and the cell only, so it is
built once per (workspace object, required clearance, bounds, cell) in a process and
reused, as the workspace's own STRtree and KD-tree are (:func:`clearance_field`); the run
that builds it pays for it (``stage_times_s["field"]``; 20-40 ms at the default 0.1 m cell
on the paper's 40 x 40 m worlds, 1-2 % of the cells unsure).
"""

from __future__ import annotations

import math
import time
import weakref
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prtv_bench.workspace import Circle, Workspace

#: absolute slack (m) added to every cell's half-diagonal: covers the rounding of the exact
#: distances (~1e-15 relative) and of the lookup's index arithmetic (a state on a cell
#: border may be put in the neighbour), with many orders of magnitude to spare
SLACK = 1e-9
#: the field's coarsest cell is about this size (m); finer levels halve it down to ``cell_m``
COARSE_CELL_M = 1.6
#: cell codes
BLOCKED, FREE, UNSURE = 0, 1, 2
#: an unsure cell is split into REFINE x REFINE sub-cells the first time a state falls in
#: it (a power of two, so the sub-cell index needs no clipping)
REFINE = 8
#: the motion validator stops stepping by free radii when a step would pass over fewer
#: states than this (sphere tracing converges slowly towards an obstacle)
TRACE_MIN_STATES = 8.0
#: motions with at most this many intermediate states are checked state by state in Python
#: (cheaper than the numpy set-up for a handful of states); longer ones vectorised
SMALL_MOTION = 12


@dataclass(frozen=True)
class ClearanceField:
    """Cell verdicts of the disk robot's centre on a grid over the shrunk bounds.

    ``codes[i * ny + j]`` is :data:`FREE`, :data:`BLOCKED` or :data:`UNSURE` for the cell
    ``[x0 + i·cell, x0 + (i+1)·cell) × [y0 + j·cell, ...)``; the grid covers
    ``[x0, high_x] × [y0, high_y]`` with at least one spare cell on the high sides, so no
    index of a state inside the bounds needs clipping. ``free_radius`` (float64, same
    layout) is, for a FREE cell, a radius ``m > 0`` such that every point within ``m`` of
    any point of the cell is valid (``d(C) - R - required`` of the cell, or of the coarser
    cell, of centre ``C`` and half-diagonal ``R``, that decided it), and 0 elsewhere; the
    motion validator steps along a motion by it.
    """

    x0: float
    y0: float
    cell_m: float
    nx: int
    ny: int
    required_m: float
    slack: float
    codes: bytes
    free_radius: bytes
    evaluations: int
    build_time_s: float
    #: the workspace, weakly (the field is cached per workspace, so it must not keep it)
    workspace_ref: Callable[[], Workspace | None] = field(default=lambda: None, repr=False,
                                                          compare=False)
    #: sub-cell verdicts (REFINE x REFINE bytes) of the unsure cells refined so far, by
    #: cell index; filled lazily by :meth:`refine` and kept with the field
    refined: dict[int, bytes] = field(default_factory=dict, repr=False, compare=False)

    @property
    def array(self) -> np.ndarray:
        """The codes as a flat ``uint8`` array (a view, for the vectorised lookups)."""
        return np.frombuffer(self.codes, dtype=np.uint8)

    def fraction(self, code: int) -> float:
        """Share of the grid's cells with verdict ``code``."""
        return float(np.count_nonzero(self.array == code)) / float(self.nx * self.ny)

    def refine(self, index: int) -> bytes:
        """The sub-cell verdicts of the unsure cell ``index`` (computed on first use by
        the rule of the cells, one vectorised distance query of REFINE² centres): near the
        boundary the band left to the exact check gets REFINE times thinner."""
        sub = self.refined.get(index)
        if sub is not None:
            return sub
        i, j = divmod(index, self.ny)
        size = self.cell_m / REFINE
        a, b = np.divmod(np.arange(REFINE * REFINE), REFINE)
        centres = np.column_stack((self.x0 + i * self.cell_m + (a + 0.5) * size,
                                   self.y0 + j * self.cell_m + (b + 0.5) * size))
        workspace = self.workspace_ref()
        if workspace is None:
            raise RuntimeError("the clearance field's workspace is gone")
        codes, _ = _verdicts(workspace, centres, size, self.required_m, self.slack)
        sub = self.refined[index] = codes.astype(np.uint8).tobytes()
        return sub


def _cells(span: float, h: float) -> int:
    """Cells along a side: floor + 1, so that a state at the high bound still falls in a cell
    of the grid. The floor is taken of span/h and of span·(1/h), the product the lookup
    computes: the two can round to either side of an integer (11.2/0.05 = 223.99999999999997
    but 11.2·(1/0.05) = 224.0; with the first alone a state at the high bound
    indexed one cell past the grid, which hypothesis found)."""
    return int(math.floor(max(span / h, span * (1.0 / h)))) + 1


def build_clearance_field(workspace: Workspace, required_m: float,
                          low: tuple[float, float], high: tuple[float, float],
                          cell_m: float) -> ClearanceField:
    """Build the field of ``workspace`` for ``d > required_m`` over ``[low, high]``, with
    finest cell ``cell_m`` (see the module notes for the rule and why it is exact)."""
    t0 = time.perf_counter()
    h = float(cell_m)
    levels = max(0, int(math.floor(math.log2(max(1.0, COARSE_CELL_M / h)))))
    block = 1 << levels
    span_x, span_y = float(high[0] - low[0]), float(high[1] - low[1])
    nx = _round_up(_cells(span_x, h), block)
    ny = _round_up(_cells(span_y, h), block)
    scale = max(1.0, abs(low[0]), abs(low[1]), abs(high[0]), abs(high[1]))
    slack = SLACK * scale
    required = float(required_m)
    codes = np.full((nx // block, ny // block), UNSURE, dtype=np.uint8)
    free = np.zeros(codes.shape)
    evaluations = 0
    for level in range(levels, -1, -1):
        size = h * (1 << level)
        if level != levels:  # children of unsure cells are measured, the others inherit
            codes = np.repeat(np.repeat(codes, 2, axis=0), 2, axis=1)
            free = np.repeat(np.repeat(free, 2, axis=0), 2, axis=1)
        ii, jj = np.nonzero(codes == UNSURE)
        if len(ii) == 0:
            continue
        centres = np.column_stack((low[0] + (ii + 0.5) * size, low[1] + (jj + 0.5) * size))
        codes[ii, jj], free[ii, jj] = _verdicts(workspace, centres, size, required, slack)
        evaluations += len(ii)
    return ClearanceField(x0=float(low[0]), y0=float(low[1]), cell_m=h, nx=nx, ny=ny,
                          required_m=required, slack=slack,
                          codes=np.ascontiguousarray(codes).tobytes(),
                          free_radius=np.ascontiguousarray(free, dtype=np.float64).tobytes(),
                          evaluations=evaluations, build_time_s=time.perf_counter() - t0,
                          workspace_ref=weakref.ref(workspace))


def _verdicts(workspace: Workspace, centres: np.ndarray, size: float, required: float,
              slack: float) -> tuple[np.ndarray, np.ndarray]:
    """(codes, free radii) of square cells of side ``size`` centred at ``centres``: the
    Lipschitz rule of the module notes, with the signed distance (minus the depth inside
    obstacles)."""
    d = workspace.distance_to_obstacles(centres)
    inside = np.flatnonzero(d <= 0.0)
    if len(inside):  # signed: minus the depth inside the obstacles
        d[inside] = -_depth(workspace, centres[inside])
    reach = size * math.sqrt(0.5) + slack
    margin = d - reach - required
    codes = np.where(margin > 0.0, FREE, np.where(d + reach <= required, BLOCKED, UNSURE))
    return codes, np.maximum(margin, 0.0)


def _depth(workspace: Workspace, points: np.ndarray) -> np.ndarray:
    """For (n, 2) ``points`` inside obstacles: a lower bound on the depth, the largest
    distance from the point to the boundary of one obstacle that contains it (the disk of
    that radius lies inside the obstacles, so every state within ``R`` of the point is at
    most ``R - depth`` from them). 0 where no obstacle contains the point strictly.

    Only the field's BLOCKED verdicts deep inside obstacles use it: without it a cell
    inside a wall stays unsure until its half-diagonal drops below the required
    clearance, and the interiors were 45-80 % of the build's distance queries.
    """
    import shapely

    depth = np.zeros(len(points))
    x, y = points[:, 0], points[:, 1]
    for obstacle, geom in zip(workspace.obstacles, workspace.geometries, strict=True):
        if isinstance(obstacle, Circle):
            inner = obstacle.radius_m - np.hypot(x - obstacle.center[0],
                                                 y - obstacle.center[1])
            np.maximum(depth, inner, out=depth)
            continue
        x_min, y_min, x_max, y_max = geom.bounds
        near = np.flatnonzero((x > x_min) & (x < x_max) & (y > y_min) & (y < y_max))
        if len(near) == 0:
            continue
        inside = near[shapely.contains_xy(geom, x[near], y[near])]
        if len(inside):
            d = shapely.distance(geom.boundary, shapely.points(points[inside]))
            depth[inside] = np.maximum(depth[inside], d)
    return depth


def _round_up(n: int, block: int) -> int:
    return -(-n // block) * block


#: fields per workspace object (weakly: a workspace that goes away takes its fields along)
_FIELDS: weakref.WeakKeyDictionary[Workspace, dict[tuple, ClearanceField]] = (
    weakref.WeakKeyDictionary())


def clearance_field(workspace: Workspace, required_m: float, low: tuple[float, float],
                    high: tuple[float, float], cell_m: float) -> tuple[ClearanceField, bool]:
    """``(field, built)``: the process's field for these arguments, built now
    (``built``) or reused from an earlier run on the same workspace object."""
    key = (float(required_m), tuple(map(float, low)), tuple(map(float, high)), float(cell_m))
    per_ws = _FIELDS.setdefault(workspace, {})
    field = per_ws.get(key)
    if field is not None:
        return field, False
    if len(per_ws) >= 8:  # a sweep over radii: keep the memory bounded
        per_ws.clear()
    field = per_ws[key] = build_clearance_field(workspace, required_m, low, high, cell_m)
    return field, True


class FieldValidity:
    """The disk robot's validity by the clearance field, for one run.

    :attr:`state_valid` is OMPL's state validity checker and :attr:`motion_valid` the body
    of the motion validator; both are closures (no attribute look-ups on the hot path) and
    give the exact check's answer (``exact(x, y)``, the shrunk-bounds test and
    ``d > required``). They count states decided (:attr:`calls`), states the field could
    not decide (:attr:`exact_calls`) and motions (:attr:`motions`); with ``timed`` they
    also add up the time spent inside them (:attr:`callback_s`). An exception inside is
    kept in :attr:`error` and answered False (it must not cross into OMPL's C++).
    """

    def __init__(self, field: ClearanceField, low: tuple[float, float],
                 high: tuple[float, float], exact: Callable[[float, float], bool], *,
                 timed: bool = False):
        self.field = field
        self.error: BaseException | None = None
        counts = [0, 0, 0, 0.0]  # states, exact, motions, seconds
        self._counts = counts
        lx, ly = float(low[0]), float(low[1])
        hx, hy = float(high[0]), float(high[1])
        x0, y0, ny = field.x0, field.y0, field.ny
        inv = 1.0 / field.cell_m
        codes = field.codes
        codes_np = field.array
        refined, refine = field.refined, field.refine
        radius = array("d")
        radius.frombytes(field.free_radius)

        def point(x: float, y: float) -> bool:
            # the exact check's bounds comparisons, then one lookup
            if not (lx <= x <= hx and ly <= y <= hy):
                return False
            fx, fy = (x - x0) * inv, (y - y0) * inv
            i, j = int(fx), int(fy)
            code = codes[i * ny + j]
            if code == 2:  # UNSURE: the sub-cell, then maybe the exact check
                sub = refined.get(i * ny + j) or refine(i * ny + j)
                code = sub[int((fx - i) * REFINE) * REFINE + int((fy - j) * REFINE)]
                if code == 2:
                    counts[1] += 1
                    return exact(x, y)
            return code == 1  # FREE

        def state_valid(state: Any) -> bool:
            counts[0] += 1
            try:  # point(), inlined: this is the hot path
                x, y = state[0], state[1]
                if not (lx <= x <= hx and ly <= y <= hy):
                    return False
                fx, fy = (x - x0) * inv, (y - y0) * inv
                i, j = int(fx), int(fy)
                code = codes[i * ny + j]
                if code == 2:  # UNSURE: the sub-cell, then maybe the exact check
                    sub = refined.get(i * ny + j) or refine(i * ny + j)
                    code = sub[int((fx - i) * REFINE) * REFINE + int((fy - j) * REFINE)]
                    if code == 2:
                        counts[1] += 1
                        return exact(x, y)
                return code == 1  # FREE
            except BaseException as err:  # never let an exception cross into OMPL's C++
                if self.error is None:
                    self.error = err
                return False

        def states_valid(x1: float, y1: float, dx: float, dy: float, j0: int,
                         n: int) -> bool:
            """All of ``(x1 + dx·j/n, y1 + dy·j/n)``, ``j = j0..n-1``, valid (each as OMPL
            computes it); one by one when few, else in one vectorised lookup."""
            if n - j0 <= SMALL_MOTION:
                for j in range(j0, n):
                    counts[0] += 1
                    t = j / n
                    if not point(x1 + dx * t, y1 + dy * t):
                        return False
                return True
            counts[0] += n - j0
            t = np.arange(j0, n, dtype=float) / float(n)
            xs = x1 + dx * t
            ys = y1 + dy * t
            # the cell of each state (the index arithmetic may differ from the states' by
            # rounding; the cells' slack covers it)
            cells = ((x1 - x0) * inv + (dx * inv) * t).astype(np.intp) * ny
            cells += ((y1 - y0) * inv + (dy * inv) * t).astype(np.intp)
            c = codes_np[cells]
            if c.min() == 0:  # a BLOCKED state: the motion is invalid
                return False
            if c.max() == 1:  # all FREE
                return True
            unsure = np.flatnonzero(c == 2)
            return all(point(x, y) for x, y in zip(xs[unsure].tolist(), ys[unsure].tolist(),
                                                    strict=True))

        def motion_valid(s1: Any, s2: Any, n: int) -> bool:
            """What DiscreteMotionValidator::checkMotion(s1, s2) answers: s2 valid and every
            ``s1 + (s2 - s1)·j/n``, ``j = 1..n-1``, valid (s1 is valid by contract).

            From s1 it first steps along the motion by the free radius of the cell it is in
            (every state within that radius is valid), as long as the steps are longer
            than the states' spacing; the states beyond the last step are looked up."""
            counts[2] += 1
            try:
                x2, y2 = s2[0], s2[1]
                counts[0] += 1
                if not point(x2, y2):
                    return False
                if n < 2:
                    return True
                x1, y1 = s1[0], s1[1]
                dx, dy = x2 - x1, y2 - y1
                # the states are monotone in j (rounding is monotone): the first and the
                # last are the extremes, so four comparisons are the bounds test
                ta, tb = 1 / n, (n - 1) / n
                xa, xb, ya, yb = x1 + dx * ta, x1 + dx * tb, y1 + dy * ta, y1 + dy * tb
                if not (lx <= xa <= hx and lx <= xb <= hx and ly <= ya <= hy
                        and ly <= yb <= hy):
                    return False
                if not (lx <= x1 <= hx and ly <= y1 <= hy):  # s1 off the grid: no steps
                    return states_valid(x1, y1, dx, dy, 1, n)
                length = math.sqrt(dx * dx + dy * dy)
                t = 0.0
                while True:
                    m = radius[int((x1 + dx * t - x0) * inv) * ny
                               + int((y1 + dy * t - y0) * inv)]
                    step = m / length
                    if step * n < TRACE_MIN_STATES:  # cheaper to look the states up
                        break
                    t += step  # the states before the new t are within m: valid
                    if t >= 1.0:
                        counts[0] += n - 1
                        return True
                # the states j < t·n - 1 lie before t (one state of margin for rounding)
                j0 = max(1, int(t * n) - 1)
                counts[0] += j0 - 1
                return states_valid(x1, y1, dx, dy, j0, n)
            except BaseException as err:
                if self.error is None:
                    self.error = err
                return False

        if timed:
            clock = time.perf_counter

            def timed_state(state: Any) -> bool:
                t = clock()
                ok = state_valid(state)
                counts[3] += clock() - t
                return ok

            def timed_motion(s1: Any, s2: Any, n: int) -> bool:
                t = clock()
                ok = motion_valid(s1, s2, n)
                counts[3] += clock() - t
                return ok

            self.state_valid, self.motion_valid = timed_state, timed_motion
        else:
            self.state_valid, self.motion_valid = state_valid, motion_valid
        self.point_valid = point

    @property
    def calls(self) -> int:
        """States decided: by the state checker, and inside the motion validator the states
        of a motion decided by a lookup or by a free-radius step."""
        return int(self._counts[0])

    @property
    def exact_calls(self) -> int:
        """States the field left to the exact check."""
        return int(self._counts[1])

    @property
    def motions(self) -> int:
        """Motions checked by :attr:`motion_valid`."""
        return int(self._counts[2])

    @property
    def callback_s(self) -> float:
        """Time spent inside the checks (``timed`` only; 0 otherwise)."""
        return float(self._counts[3])


_MOTION_VALIDATOR_CLASS: list[type] = []


def motion_validator(ob: Any, si: Any, space: Any, checks: FieldValidity) -> Any:
    """An ``ompl.base.MotionValidator`` for ``si`` whose ``checkMotion(s1, s2)`` is
    :meth:`FieldValidity.motion_valid` with OMPL's own ``validSegmentCount``. The class is
    made once per process (the bindings are imported lazily)."""
    if not _MOTION_VALIDATOR_CLASS:
        class FieldMotionValidator(ob.MotionValidator):
            """OMPL motion validator answered by a :class:`FieldValidity`."""

            def __init__(self, si: Any, space: Any, checks: FieldValidity):
                super().__init__(si)
                self._count = space.validSegmentCount
                self._motion = checks.motion_valid

            def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 (OMPL's name)
                return self._motion(s1, s2, self._count(s1, s2))

        _MOTION_VALIDATOR_CLASS.append(FieldMotionValidator)
    return _MOTION_VALIDATOR_CLASS[0](si, space, checks)
