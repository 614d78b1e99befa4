"""PRT-V, Algorithm 1: VoronoiPath → FindStopoverPoints → DesiredNominalLengths →
PolygonSearch (Algorithm 3), and the variants PRT and PRT with stopovers.

The search loop follows Algorithm 3 line by line; what the paper omits "for simplicity" is
here too: when a segment exceeds its iteration limit its tree is reset from the segment's
initial polygon, and after ``max_resets`` resets the search goes back to the previous
stopover and re-plans that segment (last paragraph of Sec. III-C). An alternative that
produced a polygon is closed (expanding it again would only add a near-copy of that
polygon); an alternative that collided stays open, as in the paper.

How the loop is made fast without changing a plan: the objective points are drawn a
window of iterations ahead (:class:`~prtv_bench.search.draws.ObjectiveDraws`, the same
doubles in the same order), so the nearest-alternative queries of the window are answered
by one batched KD-tree query plus running bests
(:class:`~prtv_bench.search.tree.OpenAlternatives`), or, once the tree is large, by the
compiled grid in chunks (:mod:`~prtv_bench.search.grid_index`); the
geometry runs on Python floats through bit-identical scalar twins (polygons.py); and two
kinds of iteration skip the polygon they would only find colliding: an alternative every
foot of whose distortion disc collides (``CollisionChecker.always_hits``), and an
alternative whose polygon toward the goal point already collided (the goal recurs, and the
same alternative and objective give the same polygon). Such an alternative stays open and
the iteration still counts. tests/search/test_pinned_plans.py pins plans bit for bit.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from prtv_bench.errors import PlanningTimeout
from prtv_bench.params import PlannerParams
from prtv_bench.plan import FAILED, SOLVED, TIMEOUT, Stopover, SupportPolygon
from prtv_bench.roadmap.stopovers import (
    desired_nominal_lengths,
    find_stopover_points,
    remove_close_points,
)
from prtv_bench.roadmap.voronoi import (
    NO_ROUTE,
    NoRoadmapPath,
    clearance,
    resample_path,
    voronoi_path,
)
from prtv_bench.search.adaptive import (
    ProfileSchedule,
    guide_targets,
    size_profile,
    step_band,
)
from prtv_bench.search.draws import ObjectiveDraws
from prtv_bench.search.nominal import SegmentSchedule
from prtv_bench.search.polygons import CollisionChecker, contains_point, initial_polygon
from prtv_bench.search.scalar import contains_xy, distort_foot_xy, edge_outward_normal_xy
from prtv_bench.search.tree import PolygonTree
from prtv_bench.workspace import Workspace

log = logging.getLogger(__name__)

_DEADLINE_EVERY = 32


class SearchFailed(Exception):
    """Internal: the polygon search gave up (reason in args[0])."""


@dataclass(frozen=True)
class RoadmapAnalysis:
    """What the workspace analysis produced (kept on the plan for plotting)."""

    path: np.ndarray            # Voronoi path, start → goal
    samples: np.ndarray         # resampled path
    delta: np.ndarray           # travel distance δ of each sample
    d_min: np.ndarray           # clearance of each sample
    stopover_points: np.ndarray  # S_1..S_n (S_n = goal), S_ini excluded
    l_des: np.ndarray           # L̂_des,1..n
    l_des_start: float          # L̂_des,0
    roadmap: object | None = None


def analyse_workspace(workspace: Workspace, params: PlannerParams, *,
                      deadline: float | None = None) -> RoadmapAnalysis:
    """Algorithm 1 lines 1-3: VoronoiPath, FindStopoverPoints (Algorithm 2) and
    DesiredNominalLengths (eq. 5)."""
    roadmap = voronoi_path(workspace, params, deadline=deadline)
    samples, delta = resample_path(roadmap.path, params.resample_spacing_m)
    d_min = clearance(workspace, samples)
    idx = find_stopover_points(samples, delta, d_min, params)
    goal = np.asarray(workspace.goal, dtype=float)
    pts = np.vstack([samples[idx], goal[None, :]])            # line 13: S.Add(S_fin)
    d_all = np.concatenate([d_min[idx], clearance(workspace, goal[None, :])])
    l_des = desired_nominal_lengths(d_all, params)
    keep = remove_close_points(pts, l_des, params)            # line 12
    pts, l_des = pts[keep], l_des[keep]
    return RoadmapAnalysis(path=roadmap.path, samples=samples, delta=delta, d_min=d_min,
                           stopover_points=pts[1:], l_des=l_des[1:],
                           l_des_start=float(l_des[0]), roadmap=roadmap)


def adaptive_targets(analysis: RoadmapAnalysis, goal: np.ndarray, params: PlannerParams):
    """``prt-va``: the size profile along the Voronoi path, the guide targets (+ the goal),
    their desired sizes and each segment's window of path samples (from the previous
    target's sample to the next target's, a few samples beyond on each side so a polygon
    that overshoots a bend still finds its place)."""
    profile = size_profile(analysis.samples, analysis.delta, analysis.d_min, params)
    guides = guide_targets(profile, params)
    n = len(profile.samples)
    idx = [*guides.tolist(), n - 1]
    targets = np.vstack([profile.samples[guides], goal[None, :]])
    l_des = profile.length_m[idx].astype(float)
    pad = 4
    windows = []
    prev = 0
    for k in idx:
        windows.append((max(prev - pad, 0), min(k + pad, n - 1)))
        prev = k
    return profile, targets, l_des, windows


def first_segment_sizes(analysis: RoadmapAnalysis | None, target: np.ndarray,
                        l_init: float, params: PlannerParams) -> list[float]:
    """Sizes the first segment restarts from (``first_segment_restarts``): the smallest
    eq. (5) size along the Voronoi path up to the first target, then L̂_min; each smaller
    than the one before. Reason: the pocket around the start decides how small the truss
    must be to get out, and shrinking by Algorithm 4's steps inside the pocket may need more
    room than it has."""
    sizes = []
    if analysis is not None and len(analysis.samples):
        k = int(np.argmin(np.linalg.norm(analysis.samples - target, axis=1)))
        ahead = desired_nominal_lengths(analysis.d_min[: k + 1], params)
        sizes.append(float(ahead.min()))
    sizes.append(params.min_nominal_length_m)
    out = []
    for size in sizes:
        if size < (out[-1] if out else l_init) * (1 - 1e-9):
            out.append(size)
    return out


def executable_limits(params: PlannerParams, locomotion=None):
    """The gait's step limits for ``params`` (None with ``executable_steps`` off) and the
    parameters with L̂_max capped to what the member limit allows."""
    if not params.executable_steps:
        return None, params
    from prtv_bench.locomotion.step_limits import step_limits

    limits = step_limits(locomotion, params.distortion_margin_ratio,
                         params.max_inward_distortion_ratio)
    l_max = min(params.max_nominal_length_m, limits.max_nominal_length_m)
    lo, hi = params.ratio_band
    band = (max(lo, limits.shrink_ratio), min(hi, limits.growth_ratio))
    if band[0] >= 1.0 or band[1] <= 1.0:
        band = params.ratio_band  # the gait rolls no size change: keep eq. (6) defined
    # eq. (5) caps at the derived L̂_max; eq. (6) and RemoveClosePoint's d_thr use the
    # ratios the gait rolls, so stopovers stay far enough apart for the slower changes
    params = params.replace(max_nominal_length_m=l_max, ratio_band=band,
                            min_nominal_length_m=min(params.min_nominal_length_m, l_max))
    return limits, params


@dataclass(frozen=True)
class SearchResult:
    """What one run of Algorithm 1 found; :mod:`prtv_bench.planners` makes the
    :class:`~prtv_bench.plan.Plan` of it.

    ``status`` is ``solved``, ``failed`` or ``timeout`` (the deadline passed in the roadmap
    or the search), ``reason`` why it did not solve. What a stage produced stays on a
    result that failed or timed out later (the Voronoi path and stopovers, the counters and
    stage times of the search so far); the polygons are only those of a solved search.
    """

    status: str
    reason: str = ""
    polygons: tuple[SupportPolygon, ...] = ()
    #: the stopovers the search aimed at (``prt-va``: its guide targets)
    stopovers: tuple[Stopover, ...] = ()
    voronoi_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    roadmap: RoadmapAnalysis | None = None
    iterations: int = 0
    tree_size: int = 0
    resets: int = 0
    backtracks: int = 0
    #: seconds per stage run, in order (``roadmap``, ``search``)
    stage_times_s: Mapping[str, float] = field(
        default_factory=lambda: MappingProxyType({}))


_TIMED_OUT = "time limit exceeded"


def prtv_plan(workspace: Workspace, spec, params: PlannerParams, rng: np.random.Generator,
              *, deadline: float | None = None, locomotion=None) -> SearchResult:
    """Algorithm 1 with the planner ``spec`` (see planners.py), to ``deadline``.

    ``locomotion`` (:class:`~prtv_bench.locomotion.params.LocomotionParams`, default the
    documented robot) sets the limits ``executable_steps`` derives its step rules from.
    Never raises for a run that merely fails or passes its deadline: the result says so.
    """
    t0 = time.perf_counter()
    times: dict[str, float] = {}
    limits, params = executable_limits(params, locomotion)
    if limits is not None and not spec.variable_size and \
            params.fixed_nominal_length_m > limits.max_nominal_length_m:
        return SearchResult(
            FAILED, f"fixed nominal length {params.fixed_nominal_length_m:g} m is more "
                    f"than the gait can roll ({limits.max_nominal_length_m:.3f} m)")
    start = np.asarray(workspace.start, dtype=float)
    goal = np.asarray(workspace.goal, dtype=float)
    analysis = None
    if spec.use_stopovers:
        try:
            analysis = _analyse(workspace, spec, params, deadline)
        except NoRoadmapPath as err:
            log.info("%s: %s", workspace.name, err)
            times["roadmap"] = time.perf_counter() - t0
            return SearchResult(FAILED, _no_roadmap_reason(err),
                                stage_times_s=_frozen(times))
        except PlanningTimeout:
            return SearchResult(TIMEOUT, _TIMED_OUT)
        targets = analysis.stopover_points
        l_des = analysis.l_des
        l_des_start = analysis.l_des_start
        found = {"voronoi_path": analysis.path, "roadmap": analysis}
    else:
        targets = goal[None, :]
        l_des = np.array([params.fixed_nominal_length_m])
        l_des_start = params.fixed_nominal_length_m
        found = {}
    times["roadmap"] = time.perf_counter() - t0

    profile = None
    windows = None
    if getattr(spec, "adaptive", False):
        profile, targets, l_des, windows = adaptive_targets(analysis, goal, params)
        l_des_start = float(profile.length_m[0])
    if spec.use_stopovers:
        found["stopovers"] = tuple(Stopover(pt, float(length)) for pt, length in
                                   zip(targets, l_des, strict=True))
    found["stage_times_s"] = _frozen(times)
    if spec.variable_size:
        l_init = params.initial_nominal_length_m
        if profile is not None:
            l_init = min(l_init, l_des_start)
    else:
        l_init = params.fixed_nominal_length_m
        l_des = np.full(len(targets), params.fixed_nominal_length_m)
        l_des_start = params.fixed_nominal_length_m
    checker = CollisionChecker(workspace, params.clearance_margin_ratio,
                               rolling_footprint=limits is not None)
    root = initial_polygon(start, l_init, targets[0])
    if not checker.free(root, l_init) and spec.variable_size:
        # a start tighter than the initial size: begin at the start's own eq. (5) size
        l_init = min(l_init, l_des_start)
        root = initial_polygon(start, l_init, targets[0])
    if not checker.free(root, l_init):
        inside = workspace.bounds.contains(root).all()
        return SearchResult(FAILED, "initial polygon collides" if inside
                            else "initial polygon leaves the bounds", **found)
    restarts = None          # the paper's loop: retry the first segment until the budgets
    if spec.variable_size and params.first_segment_restarts:
        restarts = [(initial_polygon(start, size, targets[0]), size)
                    for size in first_segment_sizes(analysis, targets[0], l_init, params)]
    t1 = time.perf_counter()
    search = _PolygonSearch(workspace, spec.variable_size, params, rng, checker, deadline,
                            limits, profile=profile, windows=windows)
    status, reason, polygons = FAILED, "", ()
    try:
        path = search.run(root, l_init, targets, l_des, l_des_start, restarts=restarts)
        status, polygons = SOLVED, tuple(SupportPolygon(f, float(L)) for f, L in path)
    except SearchFailed as err:
        reason = str(err)
    except PlanningTimeout:
        status, reason = TIMEOUT, _TIMED_OUT
    times["search"] = time.perf_counter() - t1
    found["stage_times_s"] = _frozen(times)
    return SearchResult(status, reason, polygons, iterations=search.iterations,
                        tree_size=search.tree_size, resets=search.resets,
                        backtracks=search.backtracks, **found)


def _no_roadmap_reason(err: NoRoadmapPath) -> str:
    """The plan's reason for a roadmap without a path: ``no roadmap path`` when the graph
    has no route, followed by the cause when there was no graph to search (too many
    reference points for the diagram, too few, no triangle among them): a 100 km world said only
    "no roadmap path" and hid that its border alone needed 400,000 points."""
    detail = str(err)
    if not detail or detail == NO_ROUTE:
        return "no roadmap path"
    return f"no roadmap path: {detail}"


def _analyse(workspace: Workspace, spec, params: PlannerParams,
             deadline: float | None) -> RoadmapAnalysis:
    """:func:`analyse_workspace`; ``prt-va`` with ``prune_narrow`` falls back to the unpruned
    roadmap when the pruned one has no path."""
    try:
        return analyse_workspace(workspace, params, deadline=deadline)
    except NoRoadmapPath:
        if not (getattr(spec, "adaptive", False) and params.prune_narrow):
            raise
        # prt-va: a gap narrower than L̂_min's Voronoi clearance may still let the
        # smallest truss through (the fixed-size PRT passes such gaps): follow the
        # unpruned roadmap rather than give up
        return analyse_workspace(workspace, params.replace(prune_narrow=False),
                                 deadline=deadline)


def _frozen(times: dict[str, float]) -> Mapping[str, float]:
    return MappingProxyType(dict(times))


#: iterations whose objective points are drawn (and whose nearest-alternative queries
#: are planned) at once
_WINDOW = 1024


class _PolygonSearch:
    """Algorithm 3 (PolygonSearch) with resets and backtracking."""

    def __init__(self, workspace: Workspace, variable_size: bool, params: PlannerParams,
                 rng: np.random.Generator, checker: CollisionChecker,
                 deadline: float | None, step_limits=None, *, profile=None,
                 windows: list[tuple[int, int]] | None = None):
        self.ws = workspace
        self.profile = profile          # prt-va: the size profile and each segment's
        self.windows = windows          # window of path samples
        self.step_limits = step_limits
        self.variable = variable_size
        self.p = params
        self.rng = rng
        self.checker = checker
        self.deadline = deadline
        self.low = workspace.bounds.low
        self.high = workspace.bounds.high
        self.iterations = 0
        self.resets = 0
        self.backtracks = 0
        self.tree_size = 0

    def run(self, root: np.ndarray, l_init: float, targets: np.ndarray, l_des: np.ndarray,
            l_des_start: float, *, restarts: list | None = None
            ) -> list[tuple[np.ndarray, float]]:
        """Segments in turn, stepping back on repeated resets. ``restarts``: (root, size)
        pairs the first segment restarts from, in turn, when it exhausts its resets (None:
        the paper's loop, retrying until the budgets end it)."""
        # segment_paths[i]: polygons of segment i, its root first (the previous end)
        self._draws = ObjectiveDraws(self.rng, self.p.mixing_factor)
        try:
            return self._run(root, l_init, targets, l_des, l_des_start, restarts)
        finally:
            self._draws.sync()

    def _run(self, root: np.ndarray, l_init: float, targets: np.ndarray,
             l_des: np.ndarray, l_des_start: float, restarts: list | None
             ) -> list[tuple[np.ndarray, float]]:
        segment_paths: list[list[tuple[np.ndarray, float]]] = []
        sizes: list[int] = []
        tried = [l_init]
        pending = list(restarts) if restarts is not None else None
        i = 0
        while i < len(targets):
            seg_root, seg_len = (root, l_init) if i == 0 else segment_paths[i - 1][-1]
            l_prev = l_des_start if i == 0 else float(l_des[i - 1])
            result = self._segment(seg_root, seg_len, targets[i], float(l_des[i]), l_prev,
                                   root_entered=i > 0, segment=i)
            if result is None:                    # repeated resets: step back (Sec. III-C)
                if i == 0:
                    if pending is None:
                        continue                  # the paper: nothing to go back to, retry
                    if not pending:
                        raise SearchFailed(
                            "no way out of the start (first segment failed at sizes "
                            + ", ".join(f"{s:.2f}" for s in tried) + " m)")
                    root, l_init = pending.pop(0)
                    tried.append(l_init)
                    log.debug("first segment: restart at %.3f m", l_init)
                    continue
                self.backtracks += 1
                if self.backtracks > self.p.max_backtracks:
                    raise SearchFailed("backtrack limit")
                log.debug("back to stopover %d after %d resets", i - 1, self.p.max_resets)
                segment_paths.pop()
                sizes.pop()
                i -= 1
                continue
            path, size = result
            segment_paths.append(path)
            sizes.append(size)
            i += 1
        self.tree_size = int(sum(sizes))
        out = list(segment_paths[0])
        for seg in segment_paths[1:]:
            out.extend(seg[1:])
        return out

    def _next_length_fn(self, schedule: SegmentSchedule | None, fixed: float):
        """NextNominalLength for the tree: the schedule's, or the fixed length itself."""
        if schedule is None:
            return float(fixed)
        return schedule.next_nominal_length

    def _segment(self, root: np.ndarray, root_len: float, target: np.ndarray, l_des_i: float,
                 l_des_prev: float, *, root_entered: bool, segment: int = 0):
        """Grow T_i until a polygon covers ``target``; None after too many resets."""
        p = self.p
        if self.profile is not None:
            lo, hi = self.windows[segment]
            schedule = ProfileSchedule(self.profile, lo, hi, step_band(p),
                                       p.min_nominal_length_m, p.max_nominal_length_m,
                                       self.step_limits)
        elif self.variable:
            schedule = SegmentSchedule.create(
                target, l_des_i, l_des_prev, root_len, n_step_initial=p.n_step_initial,
                ratio_band=p.ratio_band, k=p.threshold_margin_k,
                l_min=p.min_nominal_length_m, l_max=p.max_nominal_length_m,
                step_limits=self.step_limits)
        else:
            schedule = None
        next_len = self._next_length_fn(schedule, root_len)
        if contains_point(root, target):
            return [(root, root_len)], 1
        dist = float(np.hypot(*(root.mean(axis=0) - target)))
        scale = min(root_len, l_des_i) if self.variable else root_len
        max_iter = int(max(p.max_iterations_min, p.max_iterations_per_length * dist / scale))
        low, high = self.low, self.high
        if self.profile is not None and p.va_sampling_margin_ratio > 0:
            # prt-va: objective points near this segment's stretch of the Voronoi path
            lo_i, hi_i = self.windows[segment]
            window = self.profile.samples[lo_i: hi_i + 1]
            pad = p.va_sampling_margin_ratio * float(
                self.profile.length_m[lo_i: hi_i + 1].max())
            low = np.maximum(window.min(axis=0) - pad, self.low)
            high = np.minimum(window.max(axis=0) + pad, self.high)
        # the loop works on Python floats and flat feet tuples: the scalar twins of the
        # geometry (polygons.py) give the same floats as the array versions, and
        # rng.random() per coordinate gives exactly rng.uniform(low, high)'s values
        lx, ly = float(low[0]), float(low[1])
        sx, sy = float(high[0]) - lx, float(high[1]) - ly
        tx, ty = float(target[0]), float(target[1])
        margin_ratio = p.distortion_margin_ratio
        inward_ratio = p.max_inward_distortion_ratio
        executable = self.step_limits is not None
        free = self.checker.free_xy
        draws = self._draws
        for _attempt in range(p.max_resets + 1):
            tree = PolygonTree(root, root_len, next_len, root_entered_by_edge0=root_entered,
                               back_when_resized=self.profile is not None
                               and p.va_in_place_steps, box=(lx, ly, lx + sx, ly + sy))
            feet_of, length_of, child_length = tree.feet, tree.length, tree.child_length
            alt_x, alt_y = tree.alt_x, tree.alt_y
            # verdicts known without building the polygon (nothing but time is saved):
            # doomed[k] 1: every foot alternative k can produce collides (always_hits),
            # 2: not known; goal_blocked: alternatives whose polygon toward the goal point
            # (an objective that recurs, the same polygon each time) collided
            doomed = bytearray()
            goal_blocked: set[int] = set()
            it = 0
            stop = False                    # every alternative used, or the tree is full
            while it < max_iter and not stop:
                # lines 6-10, for a window of iterations: their objective points
                records = draws.peek(min(_WINDOW, max_iter - it))
                qx = [tx if r is None else lx + sx * r[0] for r in records]
                qy = [ty if r is None else ly + sy * r[1] for r in records]
                tree.plan_queries(np.array(qx), np.array(qy), [r is None for r in records])
                ran = 0
                try:
                    for j in range(len(records)):
                        self.iterations += 1
                        if it % _DEADLINE_EVERY == 0:
                            self._check_budgets()
                        it += 1
                        ran += 1
                        ox, oy = qx[j], qy[j]
                        k = tree.next_nearest()                 # lines 11-16
                        if k < 0:
                            stop = True                         # reset
                            break
                        to_goal = records[j] is None
                        if to_goal and k in goal_blocked:
                            continue                            # collides, as before
                        parent, edge = divmod(k, 3)
                        length = child_length[parent]
                        parent_length = length_of[parent]
                        ax, ay = alt_x[k], alt_y[k]
                        if k >= len(doomed):
                            doomed.extend(bytes(len(alt_x) - len(doomed)))
                        if not doomed[k]:
                            shrink = executable and length < parent_length * (1 - 1e-12)
                            reach = 0.0 if shrink else margin_ratio * length
                            doomed[k] = 1 if self.checker.always_hits(
                                ax, ay, reach, length, parent_length) else 2
                        if doomed[k] == 1:
                            continue                            # line 18 would fail
                        parent_feet = feet_of[parent]
                        if not executable:
                            fx, fy = distort_foot_xy(ax, ay, ox, oy, margin_ratio * length)
                        elif length < parent_length * (1 - 1e-12):
                            fx, fy = ax, ay     # a shrink step: the undistorted apex
                        else:          # sideways or a little inward, never outward
                            fx, fy = distort_foot_xy(
                                ax, ay, ox, oy, margin_ratio * length,
                                edge_outward_normal_xy(parent_feet, edge),
                                inward_ratio * length)
                        a, b = 2 * edge, 2 * ((edge + 1) % 3)      # line 17: MakePolygon
                        feet = (parent_feet[a], parent_feet[a + 1], parent_feet[b],
                                parent_feet[b + 1], fx, fy)
                        if not free(feet, length, parent_feet, parent_length):  # line 18
                            if to_goal:
                                goal_blocked.add(k)
                        else:
                            tree.close(k)
                            if len(tree) >= p.max_tree_size:
                                stop = True
                                break
                            idx = tree.add(feet, length, parent)              # line 19
                            if contains_xy(feet, tx, ty):                     # lines 20-21
                                path = [(tree.feet_array(i), length_of[i])
                                        for i in tree.path_to(idx)]
                                path[0] = (root, root_len)  # the root, bit-identical
                                return path, len(tree)
                finally:
                    draws.take(ran)
            self.resets += 1
            log.debug("segment to %s: reset after %d iterations", target, max_iter)
        return None

    def _check_budgets(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise PlanningTimeout("time limit exceeded during polygon search")
        if self.iterations > self.p.max_total_iterations:
            raise SearchFailed("iteration budget")


