"""The planners benchmarked by prtv-bench, all over one polygon search.

=================  ===================  ==========================================
name               stopovers            nominal length
=================  ===================  ==========================================
``prt``            goal only            fixed (``fixed_nominal_length_m``, 0.2 m)
``prt-stopover``   Voronoi stopovers    fixed
``prt-v``          Voronoi stopovers    variable: eq. (5) at stopovers, Algorithm 4
``prt-va``         guides along the     variable: eq. (5) profile along the path,
                   Voronoi path         rate-limited (beyond the paper,
                                        :mod:`prtv_bench.search.adaptive`)
=================  ===================  ==========================================

Before any search the paper planners and ``prt-va`` check that the goal is reachable at all
(``check_reachability``, :mod:`prtv_bench.workspace.reachability`).

:func:`run_planner` is the one entry point the CLI and the batch runner call. It never raises
for a run that merely fails: the returned :class:`~prtv_bench.plan.Plan` says ``solved``,
``timeout`` or ``failed`` with a reason. Extra planners (tests, OMPL peers) register
themselves with :func:`register_planner`.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from prtv_bench.errors import ConfigError, PlanningTimeout
from prtv_bench.params import PlannerParams
from prtv_bench.plan import FAILED, SOLVED, TIMEOUT, Plan
from prtv_bench.search.prtv import prtv_plan
from prtv_bench.workspace import Workspace

log = logging.getLogger(__name__)

PlannerFunc = Callable[..., Plan]


@dataclass(frozen=True)
class PlannerSpec:
    """How one of the paper's planners configures Algorithm 1."""

    name: str
    use_stopovers: bool
    variable_size: bool
    description: str
    adaptive: bool = False


PAPER_PLANNERS: dict[str, PlannerSpec] = {
    "prt": PlannerSpec("prt", False, False, "PRT: fixed nominal length, goal only"),
    "prt-stopover": PlannerSpec("prt-stopover", True, False,
                                "PRT with Voronoi stopovers, fixed nominal length"),
    "prt-v": PlannerSpec("prt-v", True, True,
                         "PRT-V: Voronoi stopovers and variable nominal length"),
}
#: planners of prtv-bench's own over the same polygon search (not the paper's)
OWN_PLANNERS: dict[str, PlannerSpec] = {
    "prt-va": PlannerSpec("prt-va", True, True,
                          "adaptive PRT-V: size profile and guide targets along the "
                          "Voronoi path (beyond the paper)", adaptive=True),
}
POLYGON_PLANNERS: dict[str, PlannerSpec] = {**PAPER_PLANNERS, **OWN_PLANNERS}

_EXTRA: dict[str, PlannerFunc] = {}


def register_planner(name: str, func: PlannerFunc) -> None:
    """Register an extra planner ``func(workspace, params, rng, *, seed, time_limit_s)``."""
    _EXTRA[name] = func


def planner_names() -> list[str]:
    """Every planner name a config may use: the paper's, the OMPL peers (optional extra,
    dispatched lazily so worker processes need no registration) and registered extras."""
    from prtv_bench.peers.ompl import OMPL_PLANNERS

    return [*POLYGON_PLANNERS, *OMPL_PLANNERS, *_EXTRA]


def run_planner(workspace: Workspace, planner: str, params: PlannerParams,
                rng: np.random.Generator, *, seed: int | None = None,
                time_limit_s: float | None = None, ompl_params=None,
                locomotion=None) -> Plan:
    """Plan from ``workspace.start`` to ``workspace.goal`` with the named planner.

    ``time_limit_s`` is a cooperative deadline checked in every stage (roadmap, search);
    past it the plan comes back with status ``timeout``. ``ompl_params``
    (:class:`prtv_bench.peers.ompl.OmplParams`) configures the ``ompl-*`` peers;
    ``locomotion`` (:class:`prtv_bench.locomotion.params.LocomotionParams`) the robot whose
    limits ``executable_steps`` plans for.
    """
    if planner.startswith("ompl-"):
        from prtv_bench.peers.ompl import plan_ompl

        return plan_ompl(workspace, planner, params, rng, seed=seed,
                         time_limit_s=time_limit_s, ompl_params=ompl_params)
    if planner in _EXTRA:
        return _EXTRA[planner](workspace, params, rng, seed=seed, time_limit_s=time_limit_s)
    try:
        spec = POLYGON_PLANNERS[planner]
    except KeyError:
        raise ConfigError(f"unknown planner {planner!r} (known: {', '.join(planner_names())})",
                          field="planner") from None
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + float(time_limit_s)
    plan = Plan(planner=planner, workspace=workspace.name, seed=seed, success=False,
                status=FAILED, plan_time_s=0.0, workspace_spec=workspace.to_spec(),
                parameters=params.to_dict(), condition=workspace.condition)
    try:
        if params.check_reachability and not _reachable(workspace, params, plan):
            pass
        else:
            prtv_plan(workspace, spec, params, rng, plan, deadline=deadline,
                      locomotion=locomotion)
    except PlanningTimeout:
        plan.status, plan.reason, plan.success = TIMEOUT, "time limit exceeded", False
        plan.polygons = []
    plan.plan_time_s = time.perf_counter() - t0
    if plan.status == SOLVED:
        plan.success = True
    log.info("%s on %s: %s in %.2f s, %d steps", planner, workspace.name, plan.status,
             plan.plan_time_s, plan.steps)
    return plan


def _reachable(workspace: Workspace, params: PlannerParams, plan: Plan) -> bool:
    """The reachability check; marks ``plan`` failed ("goal unreachable") when it fails."""
    from prtv_bench.workspace.reachability import goal_reachable, reachability_radius_m

    t0 = time.perf_counter()
    verdict = goal_reachable(workspace, reachability_radius_m(params))
    plan.stage_times_s["reachability"] = time.perf_counter() - t0
    if verdict.reachable:
        return True
    plan.status, plan.reason = FAILED, "goal unreachable"
    log.info("%s: goal unreachable (%s, obstacles grown by %.3f m)", workspace.name,
             verdict.why, verdict.radius_m)
    return False
