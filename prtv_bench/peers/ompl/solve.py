"""Planning with OMPL: :func:`plan_ompl` builds, seeds and solves one run's problem and
returns its :class:`~prtv_bench.peers.ompl.plan.OmplPlan`; :class:`OmplPlannerFunc` is that
call as the planner registry's ``plan`` of one peer.

``plan_time_s`` is the wall time of planning: building the problem (and the clearance
field, in the run that builds it), solving and simplifying, the span PRT-V's
``plan_time_s`` covers. Reading the planner's tree size and the final dense clearance check
of the returned path (``min_clearance_m``) come after the clock stops: they are this
project's bookkeeping, not planning (``stage_times_s["verify"]``). The time limit goes to
``solve()``; without one, ``max_time_s``.

Checks: with ``checker: field`` (default) OMPL's state validity checker is
:class:`~prtv_bench.peers.ompl.field.FieldValidity` and, for the planners whose
:attr:`~prtv_bench.peers.ompl.catalog.OmplPlannerInfo.python_motions` is set, so is the
motion validator (one Python call per motion instead of one per state); ``checker:
shapely`` keeps the exact per-state check and OMPL's discrete motion validator. Both give
the same answers, so the same seed plans the same path with either. ``time_callbacks=True``
also times every call into Python (``callback_time_s`` of the plan; it costs about 0.1 µs a
call, so plan times measured with it are a little longer).

Reproducibility
---------------
OMPL has one process-global seed generator: every ``ompl::RNG`` created draws its seed from
it, and ``RNG.setSeed`` is meant to be called before the first one exists. A joblib worker
plans many runs in one process, so a seed set once at start-up would make run k depend on
all runs before it. What OMPL 2.0's ``RNG.setSeed`` does when generation has already begun
is log "Random number generation already started" and *still re-seed the generator*; only
RNGs that already exist keep their state. :func:`plan_ompl` therefore

1. derives the run's OMPL seed from the run's ``rng`` (one draw in [1, 2³¹-1), recorded in
   the plan as ``ompl_seed``),
2. calls ``RNG.setSeed(ompl_seed)`` (silencing that expected message), and
3. then creates every OMPL object of the run (space, setup, planner, samplers, simplifier)
   afresh, so that each RNG the run uses is seeded from that seed, in a fixed order.

Nothing OMPL survives between runs. A module lock serialises OMPL runs of one process, so
threads cannot interleave seed draws. The result: the same workspace, parameters and seed
give the identical path whatever ran before in the process, and the same path as in a fresh
process (tests/peers/test_ompl_planners.py checks both). Two limits: a run stopped by its
time limit depends on timing, and ``ompl-prm`` is not bit-reproducible because OMPL's PRM
grows its roadmap in a second thread while the first checks for a solution every
millisecond, so where it stops depends on scheduling (it is still seeded).
"""

from __future__ import annotations

import logging
import threading
import time

import numpy as np

from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl.catalog import (
    OmplPlannerInfo,
    import_ompl,
    ompl_planner_info,
    ompl_version,
)
from prtv_bench.peers.ompl.field import FieldValidity, clearance_field, motion_validator
from prtv_bench.peers.ompl.params import OmplParams
from prtv_bench.peers.ompl.plan import OmplPlan
from prtv_bench.peers.ompl.validity import DiskValidity, shortcut_path
from prtv_bench.plan import FAILED, SOLVED, TIMEOUT, Plan
from prtv_bench.workspace import Workspace

#: the package's logger (``prtv_bench.peers.ompl``), as before the split into modules
log = logging.getLogger(__package__)

#: OMPL seeds must be positive; they are drawn from the run's generator in [1, 2**31 - 1).
_SEED_HIGH = 2**31 - 1
#: one OMPL run at a time per process: seeding + construction must not interleave
_OMPL_LOCK = threading.RLock()


def derive_ompl_seed(rng: np.random.Generator) -> int:
    """The run's OMPL seed: one draw from the run's generator, in [1, 2**31 - 1)."""
    return int(rng.integers(1, _SEED_HIGH))


def _ompl_log_level(ou):
    if log.isEnabledFor(logging.DEBUG):
        return ou.LOG_INFO
    if log.isEnabledFor(logging.INFO):
        return ou.LOG_WARN
    return ou.LOG_ERROR


def _reseed(ou, seed: int) -> None:
    """Re-seed OMPL's global seed generator. After the first OMPL RNG of the process OMPL
    logs "Random number generation already started" but re-seeds all the same; only RNGs
    that already exist keep their state, and plan_ompl creates all of its own afterwards."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def plan_ompl(workspace: Workspace, planner_name: str, params: PlannerParams,
              rng: np.random.Generator, *, seed: int | None = None,
              time_limit_s: float | None = None,
              ompl_params: OmplParams | None = None,
              time_callbacks: bool = False) -> OmplPlan:
    """Plan the disk robot from ``workspace.start`` to ``workspace.goal`` with the OMPL
    planner ``planner_name`` (``ompl-rrtconnect``, ...).

    Like :func:`prtv_bench.planners.run_planner` it does not raise for a run that merely
    fails: the plan says ``solved``, ``timeout`` or ``failed`` with a reason. Unknown names
    and a missing ``ompl`` package raise :class:`ConfigError`. ``time_callbacks`` times the
    Python checks (``callback_time_s``).
    """
    info = ompl_planner_info(planner_name)
    modules = import_ompl()
    op = ompl_params if ompl_params is not None else OmplParams()
    t0 = time.perf_counter()
    radius = op.resolve_disk_radius(params)
    ompl_seed = derive_ompl_seed(rng)
    limit = op.max_time_s if time_limit_s is None else float(time_limit_s)
    parameters = {**params.to_dict(), **{f"ompl_{k}": v for k, v in op.to_dict().items()},
                  "disk_radius_m": radius, "ompl_planner": info.ompl_class,
                  "ompl_version": ompl_version()}
    plan = OmplPlan(planner=planner_name, workspace=workspace.name, seed=seed, success=False,
                    status=FAILED, plan_time_s=0.0, workspace_spec=workspace.to_spec(),
                    parameters=parameters, condition=workspace.condition,
                    disk_radius_m=radius, ompl_seed=ompl_seed,
                    disk_radius_rule=radius_rule(op, params))
    with _OMPL_LOCK:
        _solve(modules, info, workspace, op, radius, ompl_seed, limit, t0, plan,
               bool(time_callbacks))
    if plan.plan_time_s == 0.0:  # stopped before planning ended
        plan.plan_time_s = time.perf_counter() - t0
    plan.success = plan.status == SOLVED
    log.info("%s on %s: %s in %.3f s, %d waypoints, %.2f m (disk r=%.4f m, %s; checker %s, "
             "simplify %s; ompl seed %d)", planner_name, workspace.name, plan.status,
             plan.plan_time_s, plan.steps, plan.path_length_m, radius, plan.disk_radius_rule,
             op.checker, op.simplify, ompl_seed)
    return plan


def radius_rule(op: OmplParams, params: PlannerParams) -> str:
    """Where the run's disk radius comes from, for the plan's description."""
    if op.disk_radius_m is not None:
        return "disk_radius_m"
    return (f"L_min/sqrt(3) + {params.clearance_margin_ratio:g} L_min, "
            f"L_min = {params.min_nominal_length_m:g} m")


def _checks(info: OmplPlannerInfo, workspace: Workspace, op: OmplParams,
            exact: DiskValidity, plan: OmplPlan, timed: bool) -> DiskValidity | FieldValidity:
    """The run's state checks: the exact ones, or the clearance field's (built or reused;
    its build time is the plan's ``field`` stage)."""
    if op.checker == "shapely":
        return exact
    t = time.perf_counter()
    field, built = clearance_field(workspace, exact.required_m, exact.low, exact.high,
                                   op.field_cell_m)
    plan.stage_times_s["field"] = time.perf_counter() - t
    plan.field_built = built
    return FieldValidity(field, exact.low, exact.high, exact.point_valid, timed=timed)


def _solve(modules, info: OmplPlannerInfo, workspace: Workspace, op: OmplParams,
           radius: float, ompl_seed: int, limit: float, t0: float, plan: OmplPlan,
           timed: bool) -> None:
    ob, og, ou = modules
    ou.setLogLevel(_ompl_log_level(ou))
    delta = op.check_resolution_m
    exact = DiskValidity(workspace, radius, delta / 2.0, timed=timed)
    if exact.low[0] >= exact.high[0] or exact.low[1] >= exact.high[1]:
        plan.reason = f"the workspace is too small for a disk of radius {radius:.3f} m"
        return
    for what, point in (("start", workspace.start), ("goal", workspace.goal)):
        if not exact.point_valid(*point):
            plan.reason = (f"{what} {list(point)} is not free for a disk of radius "
                           f"{radius:.3f} m (+{delta / 2:.3f} m check margin)")
            return
    checks = _checks(info, workspace, op, exact, plan, timed)

    _reseed(ou, ompl_seed)  # before any OMPL object of this run exists
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for i in range(2):
        bounds.setLow(i, exact.low[i])
        bounds.setHigh(i, exact.high[i])
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(checks.state_valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(delta / space.getMaximumExtent())
    if isinstance(checks, FieldValidity) and info.python_motions:
        si.setMotionValidator(motion_validator(ob, si, space, checks))
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = float(workspace.start[0]), float(workspace.start[1])
    goal[0], goal[1] = float(workspace.goal[0]), float(workspace.goal[1])
    ss.setStartAndGoalStates(start, goal)
    planner = getattr(og, info.ompl_class)(si)
    if info.has_range and op.range_m is not None:
        planner.setRange(float(op.range_m))
    ss.setPlanner(planner)
    ss.setup()
    t_setup = time.perf_counter()
    plan.stage_times_s["setup"] = t_setup - t0
    remaining = limit - (t_setup - t0)
    if remaining <= 0:
        plan.status, plan.reason = TIMEOUT, "time limit exceeded"
        return
    status = ss.solve(remaining)
    t_solve = time.perf_counter()
    plan.stage_times_s["solve"] = t_solve - t_setup
    code = status.getStatus()
    kind = ob.PlannerStatus.PlannerStatusType
    solved = code == kind.EXACT_SOLUTION and ss.haveExactSolutionPath()
    if solved and op.simplify == "ompl":
        ss.simplifySolution()  # duration 0: simplifyMax, deterministic, runs to completion
    if solved:
        path = ss.getSolutionPath()
        waypoints = np.array([[s[0], s[1]] for s in path.getStates()],
                             dtype=float).reshape(-1, 2)
        if op.simplify == "shortcut":
            waypoints = shortcut_path(waypoints, exact, delta)
        plan.waypoints = waypoints
        if op.simplify != "none":
            plan.stage_times_s["simplify"] = time.perf_counter() - t_solve
    # the clock stops here: what follows is bookkeeping and verification
    t_planned = time.perf_counter()
    plan.plan_time_s = t_planned - t0
    _finish_counts(plan, checks, exact, timed)
    for error in (checks.error, exact.error):
        if error is not None:
            raise error
    pd = ob.PlannerData(si)
    ss.getPlannerData(pd)
    plan.tree_size = int(pd.numVertices())
    if not solved:
        text = status.asString()
        if code in (kind.TIMEOUT, kind.APPROXIMATE_SOLUTION) or t_solve - t_setup >= remaining:
            plan.status = TIMEOUT
            plan.reason = "time limit exceeded" + (
                " (approximate solution only)" if code == kind.APPROXIMATE_SOLUTION else "")
        else:
            plan.status, plan.reason = FAILED, f"OMPL: {text}"
        return
    clearance, inside = exact.path_min_clearance(plan.waypoints, delta / 4.0)
    plan.stage_times_s["verify"] = time.perf_counter() - t_planned
    plan.min_clearance_m = clearance
    if clearance <= radius or not inside:  # cannot happen (see the module notes)
        plan.status = FAILED
        plan.reason = (f"path check failed: clearance {clearance:.4f} m for a disk of "
                       f"radius {radius:.4f} m" + ("" if inside else ", leaves the bounds"))
        return
    plan.status, plan.reason = SOLVED, ""


def _finish_counts(plan: OmplPlan, checks: DiskValidity | FieldValidity,
                   exact: DiskValidity, timed: bool) -> None:
    """Copy the run's check counters (and with ``timed`` the callback time) to the plan."""
    plan.validity_checks = checks.calls
    plan.iterations = checks.calls
    plan.exact_checks = checks.exact_calls
    plan.motion_checks = checks.motions
    if timed:
        plan.callback_time_s = checks.callback_s


class OmplPlannerFunc:
    """One peer as the planner registry's ``plan``: a picklable
    ``func(workspace, params, rng, *, seed, time_limit_s, ompl_params=None, **options)``
    (joblib workers unpickle it). The call's ``ompl_params``, else the ones it was made
    with, else the defaults; the other options (a truss robot's ``locomotion``) do not
    apply to a disk robot."""

    def __init__(self, planner_name: str, ompl_params: OmplParams | None = None):
        ompl_planner_info(planner_name)
        self.planner_name = planner_name
        self.ompl_params = ompl_params

    def __call__(self, workspace: Workspace, params: PlannerParams, rng: np.random.Generator,
                 *, seed: int | None = None, time_limit_s: float | None = None,
                 ompl_params: OmplParams | None = None, **_options) -> Plan:
        return plan_ompl(workspace, self.planner_name, params, rng, seed=seed,
                         time_limit_s=time_limit_s,
                         ompl_params=self.ompl_params if ompl_params is None else ompl_params)

    def __repr__(self) -> str:
        return f"OmplPlannerFunc({self.planner_name!r}, {self.ompl_params!r})"
