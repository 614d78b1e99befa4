"""PRT-V, Algorithm 1: VoronoiPath → FindStopoverPoints → DesiredNominalLengths →
PolygonSearch (Algorithm 3), and the variants PRT and PRT with stopovers.

The search loop follows Algorithm 3 line by line; what the paper omits "for simplicity" is
here too: when a segment exceeds its iteration limit its tree is reset from the segment's
initial polygon, and after ``max_resets`` resets the search goes back to the previous
stopover and re-plans that segment (last paragraph of Sec. III-C). An alternative that
produced a polygon is closed (expanding it again would only add a near-copy of that
polygon); an alternative that collided stays open, as in the paper.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass

import numpy as np

from prtv_bench.errors import PlanningTimeout
from prtv_bench.params import PlannerParams
from prtv_bench.plan import FAILED, SOLVED, Plan, Stopover, SupportPolygon
from prtv_bench.roadmap.stopovers import (
    desired_nominal_lengths,
    find_stopover_points,
    remove_close_points,
)
from prtv_bench.roadmap.voronoi import NoRoadmapPath, clearance, resample_path, voronoi_path
from prtv_bench.search.nominal import SegmentSchedule
from prtv_bench.search.polygons import (
    CollisionChecker,
    contains_point,
    distort_foot,
    edge_outward_normal,
    initial_polygon,
    make_polygon,
)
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
    params = dataclasses.replace(params, max_nominal_length_m=l_max, ratio_band=band,
                                 min_nominal_length_m=min(params.min_nominal_length_m, l_max))
    return limits, params


def prtv_plan(workspace: Workspace, spec, params: PlannerParams, rng: np.random.Generator,
              plan: Plan, *, deadline: float | None = None, locomotion=None) -> None:
    """Fill ``plan`` by running Algorithm 1 with the planner ``spec`` (see planners.py).

    ``locomotion`` (:class:`~prtv_bench.locomotion.params.LocomotionParams`, default the
    documented robot) sets the limits ``executable_steps`` derives its step rules from.
    """
    t0 = time.perf_counter()
    limits, params = executable_limits(params, locomotion)
    if limits is not None and not spec.variable_size and \
            params.fixed_nominal_length_m > limits.max_nominal_length_m:
        plan.status = FAILED
        plan.reason = (f"fixed nominal length {params.fixed_nominal_length_m:g} m is more "
                       f"than the gait can roll ({limits.max_nominal_length_m:.3f} m)")
        return
    start = np.asarray(workspace.start, dtype=float)
    goal = np.asarray(workspace.goal, dtype=float)
    if spec.use_stopovers:
        try:
            analysis = analyse_workspace(workspace, params, deadline=deadline)
        except NoRoadmapPath as err:
            plan.status, plan.reason = FAILED, "no roadmap path"
            log.info("%s: %s", workspace.name, err)
            plan.stage_times_s["roadmap"] = time.perf_counter() - t0
            return
        plan.voronoi_path = analysis.path
        plan.stopovers = [Stopover(p, float(length)) for p, length in
                          zip(analysis.stopover_points, analysis.l_des, strict=True)]
        plan.roadmap = analysis
        targets = analysis.stopover_points
        l_des = analysis.l_des
        l_des_start = analysis.l_des_start
    else:
        targets = goal[None, :]
        l_des = np.array([params.fixed_nominal_length_m])
        l_des_start = params.fixed_nominal_length_m
    plan.stage_times_s["roadmap"] = time.perf_counter() - t0

    if spec.variable_size:
        l_init = params.initial_nominal_length_m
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
        plan.status = FAILED
        plan.reason = ("initial polygon collides" if inside
                       else "initial polygon leaves the bounds")
        return
    t1 = time.perf_counter()
    search = _PolygonSearch(workspace, spec.variable_size, params, rng, checker, deadline,
                            limits)
    try:
        polygons = search.run(root, l_init, targets, l_des, l_des_start)
        plan.status = SOLVED
        plan.polygons = [SupportPolygon(f, float(L)) for f, L in polygons]
    except SearchFailed as err:
        plan.status, plan.reason = FAILED, str(err)
    finally:
        plan.iterations = search.iterations
        plan.resets = search.resets
        plan.backtracks = search.backtracks
        plan.tree_size = search.tree_size
        plan.stage_times_s["search"] = time.perf_counter() - t1


class _PolygonSearch:
    """Algorithm 3 (PolygonSearch) with resets and backtracking."""

    def __init__(self, workspace: Workspace, variable_size: bool, params: PlannerParams,
                 rng: np.random.Generator, checker: CollisionChecker,
                 deadline: float | None, step_limits=None):
        self.ws = workspace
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
            l_des_start: float) -> list[tuple[np.ndarray, float]]:
        # segment_paths[i]: polygons of segment i, its root first (the previous end)
        segment_paths: list[list[tuple[np.ndarray, float]]] = []
        sizes: list[int] = []
        i = 0
        while i < len(targets):
            seg_root, seg_len = (root, l_init) if i == 0 else segment_paths[i - 1][-1]
            l_prev = l_des_start if i == 0 else float(l_des[i - 1])
            result = self._segment(seg_root, seg_len, targets[i], float(l_des[i]), l_prev,
                                   root_entered=i > 0)
            if result is None:                    # repeated resets: step back (Sec. III-C)
                if i == 0:
                    continue                      # nothing to go back to: keep trying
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
        if schedule is None:
            return lambda _l, _c: fixed
        return schedule.next_nominal_length

    def _segment(self, root: np.ndarray, root_len: float, target: np.ndarray, l_des_i: float,
                 l_des_prev: float, *, root_entered: bool):
        """Grow T_i until a polygon covers ``target``; None after too many resets."""
        p = self.p
        if self.variable:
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
        rng, mixing = self.rng, p.mixing_factor
        for _attempt in range(p.max_resets + 1):
            tree = PolygonTree(root, root_len, next_len, root_entered_by_edge0=root_entered)
            for it in range(max_iter):
                self.iterations += 1
                if it % _DEADLINE_EVERY == 0:
                    self._check_budgets()
                # lines 6-10: objective point
                if rng.random() >= mixing:
                    obj = rng.uniform(self.low, self.high)
                else:
                    obj = target
                k = tree.nearest_alternative(obj)          # lines 11-16
                if k < 0:
                    break                                  # every alternative used: reset
                parent, edge = divmod(k, 3)
                length = float(tree.child_length[parent])
                if self.step_limits is None:
                    foot = distort_foot(tree.alts[k], obj, p.distortion_margin_ratio * length)
                elif length < float(tree.length[parent]) * (1 - 1e-12):
                    foot = tree.alts[k].copy()  # a shrink step: the undistorted apex
                else:                  # sideways or a little inward, never outward
                    foot = distort_foot(tree.alts[k], obj, p.distortion_margin_ratio * length,
                                        edge_outward_normal(tree.feet[parent], edge),
                                        p.max_inward_distortion_ratio * length)
                feet = make_polygon(tree.feet[parent], edge, foot)   # line 17
                if self.checker.free(feet, length, tree.feet[parent],
                                     float(tree.length[parent])):     # line 18
                    tree.alt_open[k] = False
                    if len(tree) >= p.max_tree_size:
                        break
                    idx = tree.add(feet, length, parent)              # line 19
                    if contains_point(feet, target):                  # lines 20-21
                        path = [(tree.feet[j].copy(), float(tree.length[j]))
                                for j in tree.path_to(idx)]
                        path[0] = (root, root_len)   # the root itself, bit-identical
                        return path, len(tree)
            self.resets += 1
            log.debug("segment to %s: reset after %d iterations", target, max_iter)
        return None

    def _check_budgets(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise PlanningTimeout("time limit exceeded during polygon search")
        if self.iterations > self.p.max_total_iterations:
            raise SearchFailed("iteration budget")


