"""The planners benchmarked by prtv-bench, and the one registry that names them.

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

Those four plan over one polygon search. Before any search the paper planners and
``prt-va`` check that the goal is reachable at all (``check_reachability``,
:mod:`prtv_bench.workspace.reachability`).

The registry
------------
Every planner a config or the CLI may name is one :class:`PlannerEntry` of one registry: the
polygon planners above (kind ``polygon``), the OMPL peers ``ompl-*`` (kind ``peer``,
:mod:`prtv_bench.peers.ompl`) and planners of plugins (kind ``plugin``, registered with
:func:`register_planner`). The peers are added on the registry's first use that needs them
(listing, registering, a name that is no polygon planner), not at import: importing this
module imports neither :mod:`prtv_bench.peers` nor the optional ``ompl`` bindings, and
listing the peers imports only the pure-Python peer package. An entry's
``param_set`` says which parameters a run config may give it (:func:`takes_ompl_params`).

:func:`run_planner` is the one entry point the CLI and the batch runner call. It looks the
name up once and never raises for a run that merely fails: the returned
:class:`~prtv_bench.plan.Plan` says ``solved``, ``timeout`` or ``failed`` with a reason.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Literal

import numpy as np

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.plan import FAILED, SOLVED, Plan
from prtv_bench.search.prtv import SearchResult, prtv_plan
from prtv_bench.workspace import Workspace

log = logging.getLogger(__name__)

#: ``plan(workspace, params, rng, *, seed, time_limit_s, **options) -> Plan``
PlannerFunc = Callable[..., Plan]
#: ``polygon``: over the polygon search; ``peer``: a peer planner (:mod:`prtv_bench.peers`);
#: ``plugin``: registered with :func:`register_planner`
PlannerKind = Literal["polygon", "peer", "plugin"]
#: the parameters a planner takes: ``planner`` (:class:`~prtv_bench.params.PlannerParams`)
#: or ``ompl`` (PlannerParams and :class:`~prtv_bench.peers.ompl.OmplParams`)
ParamSet = Literal["planner", "ompl"]


@dataclass(frozen=True)
class PlannerSpec:
    """How one of the paper's planners configures Algorithm 1."""

    name: str
    use_stopovers: bool
    variable_size: bool
    description: str
    adaptive: bool = False


@dataclass(frozen=True)
class PlannerEntry:
    """One planner of the registry.

    ``plan(workspace, params, rng, *, seed, time_limit_s, **options)`` returns the
    :class:`~prtv_bench.plan.Plan`; ``options`` are :func:`run_planner`'s keyword options
    (``ompl_params``, ``locomotion``), of which each planner takes those that apply to it.
    """

    name: str
    description: str
    kind: PlannerKind
    plan: PlannerFunc
    param_set: ParamSet = "planner"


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


def _plan_polygon(spec: PlannerSpec, workspace: Workspace, params: PlannerParams,
                  rng: np.random.Generator, *, seed: int | None = None,
                  time_limit_s: float | None = None, locomotion=None, **_options) -> Plan:
    """A polygon planner's run: reachability check, then :func:`prtv_plan` under the
    deadline; ``locomotion`` is the robot whose limits ``executable_steps`` plans for."""
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + float(time_limit_s)
    stage_times: dict[str, float] = {}
    if params.check_reachability and not _reachable(workspace, params, stage_times):
        result = SearchResult(FAILED, "goal unreachable")
    else:
        result = prtv_plan(workspace, spec, params, rng, deadline=deadline,
                           locomotion=locomotion)
    plan_time_s = time.perf_counter() - t0
    plan = _plan_of(result, spec, workspace, params, seed, plan_time_s,
                    {**stage_times, **result.stage_times_s})
    log.info("%s on %s: %s in %.2f s, %d steps", spec.name, workspace.name, plan.status,
             plan.plan_time_s, plan.steps)
    return plan


def _plan_of(result: SearchResult, spec: PlannerSpec, workspace: Workspace,
             params: PlannerParams, seed: int | None, plan_time_s: float,
             stage_times_s: dict[str, float]) -> Plan:
    """The :class:`Plan` of a polygon planner's run; ``success`` is a solved search."""
    return Plan(planner=spec.name, workspace=workspace.name, seed=seed,
                success=result.status == SOLVED, status=result.status,
                plan_time_s=plan_time_s, workspace_spec=workspace.to_spec(),
                parameters=params.to_dict(), condition=workspace.condition,
                reason=result.reason, voronoi_path=result.voronoi_path,
                stopovers=list(result.stopovers), polygons=list(result.polygons),
                iterations=result.iterations, tree_size=result.tree_size,
                resets=result.resets, backtracks=result.backtracks,
                stage_times_s=stage_times_s, roadmap=result.roadmap)


def _reachable(workspace: Workspace, params: PlannerParams,
               stage_times: dict[str, float]) -> bool:
    """The reachability check (its time in ``stage_times``)."""
    from prtv_bench.workspace.reachability import goal_reachable, reachability_radius_m

    t0 = time.perf_counter()
    verdict = goal_reachable(workspace, reachability_radius_m(params))
    stage_times["reachability"] = time.perf_counter() - t0
    if verdict.reachable:
        return True
    log.info("%s: goal unreachable (%s, obstacles grown by %.3f m)", workspace.name,
             verdict.why, verdict.radius_m)
    return False


class _PluginPlanner:
    """A plugin's ``func(workspace, params, rng, *, seed, time_limit_s)`` as an entry's
    ``plan`` (it takes none of the options)."""

    def __init__(self, func: PlannerFunc):
        self.func = func

    def __call__(self, workspace: Workspace, params: PlannerParams, rng: np.random.Generator,
                 *, seed: int | None = None, time_limit_s: float | None = None,
                 **_options) -> Plan:
        return self.func(workspace, params, rng, seed=seed, time_limit_s=time_limit_s)

    def __repr__(self) -> str:
        return f"_PluginPlanner({self.func!r})"


# ---------------------------------------------------------------------------- the registry
_REGISTRY: dict[str, PlannerEntry] = {
    spec.name: PlannerEntry(spec.name, spec.description, "polygon", partial(_plan_polygon, spec))
    for spec in (*PAPER_PLANNERS.values(), *OWN_PLANNERS.values())
}
#: the registry under its former name (tests/peers/test_ompl_params.py compares it)
_EXTRA = _REGISTRY
_peers_added = False


def _registry() -> dict[str, PlannerEntry]:
    """The registry, the OMPL peers added on first use (before any plugin registers)."""
    global _peers_added
    if not _peers_added:
        # the pure-Python peer package; the OMPL bindings only load when a peer plans
        from prtv_bench.peers.ompl import planner_entries

        for entry in planner_entries():
            _REGISTRY.setdefault(entry.name, entry)
        _peers_added = True
    return _REGISTRY


def _lookup(name: str) -> PlannerEntry | None:
    """The entry called ``name`` or None; a polygon planner's run does not load the peers."""
    entry = _REGISTRY.get(name)
    return entry if entry is not None else _registry().get(name)


def register_entry(entry: PlannerEntry) -> None:
    """Add ``entry`` to the registry (replacing an entry of the same name)."""
    _registry()[entry.name] = entry


def register_planner(name: str, func: PlannerFunc, *, description: str = "") -> None:
    """Register a plugin planner ``func(workspace, params, rng, *, seed, time_limit_s)``."""
    register_entry(PlannerEntry(name, description, "plugin", _PluginPlanner(func)))


def planner_names(kind: PlannerKind | None = None) -> list[str]:
    """Every planner name a config may use (of one ``kind`` if given): the polygon
    planners, the OMPL peers (listed whether or not the optional ``ompl`` package is
    installed) and the registered plugins, in that order."""
    return [name for name, entry in _registry().items() if kind is None or entry.kind == kind]


def planner_entry(name: str) -> PlannerEntry:
    """The entry called ``name``; :class:`ConfigError` naming the known ones (and the
    closest, for a misspelt name) otherwise."""
    entry = _lookup(name)
    if entry is None:
        known = planner_names()
        raise ConfigError(f"unknown planner {name!r} (known: {', '.join(known)})"
                          + did_you_mean(name, known), field="planner")
    return entry


def did_you_mean(name: str, known: list[str]) -> str:
    """``"; did you mean 'prt-v'?"`` for the closest of ``known``, or ``""``."""
    import difflib

    close = difflib.get_close_matches(str(name), known, n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def takes_ompl_params(name: str) -> bool:
    """Whether the planner ``name`` takes the OMPL parameters (``param_set`` ``ompl``: the
    OMPL peers); False for an unknown name."""
    entry = _lookup(name)
    return entry is not None and entry.param_set == "ompl"


def run_planner(workspace: Workspace, planner: str, params: PlannerParams,
                rng: np.random.Generator, *, seed: int | None = None,
                time_limit_s: float | None = None, ompl_params=None,
                locomotion=None) -> Plan:
    """Plan from ``workspace.start`` to ``workspace.goal`` with the named planner.

    ``time_limit_s`` is a cooperative deadline checked in every stage (roadmap, search);
    past it the plan comes back with status ``timeout``. ``ompl_params``
    (:class:`prtv_bench.peers.ompl.OmplParams`) configures the OMPL peers;
    ``locomotion`` (:class:`prtv_bench.locomotion.params.LocomotionParams`) the robot whose
    limits ``executable_steps`` plans for. An unknown name is a :class:`ConfigError`.

    This is where a run's ``success`` is decided, once, for every entry of the registry
    (paper planners, OMPL peers, plugins): a plan succeeds exactly when its status is
    ``solved``; a plugin that says otherwise is corrected here, not by each reader.
    """
    entry = planner_entry(planner)
    plan = entry.plan(workspace, params, rng, seed=seed, time_limit_s=time_limit_s,
                      ompl_params=ompl_params, locomotion=locomotion)
    plan.success = bool(plan.success) and plan.status == SOLVED
    return plan
