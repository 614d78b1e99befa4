"""OMPL peers: OMPL's sampling-based planners plan the centre of a disk robot in the same
workspace, with the same seeds and time limits, and fill the same result columns.

Optional: needs the ``ompl`` package (``pip install 'prtv-bench[ompl]'``). Without it
:func:`register_ompl_planners` logs why and registers nothing, and :func:`plan_ompl` raises
:class:`~prtv_bench.errors.ConfigError` with the install hint. The peers are entries of the
planner registry (:mod:`prtv_bench.planners`, kind ``peer``, parameter set ``ompl``) whether
or not the package is installed; the registry takes them from :func:`planner_entries` on its
first use, and nothing of this package imports the bindings before a peer plans.

=====================  ===============  ====================================================
name                   OMPL class       seeded run bit-reproducible
=====================  ===============  ====================================================
``ompl-rrtconnect``    RRTConnect       yes
``ompl-rrt``           RRT              yes
``ompl-prm``           PRM              no: OMPL grows the roadmap in a second thread
``ompl-kpiece1``       KPIECE1          yes
``ompl-bkpiece1``      BKPIECE1         yes
``ompl-lbkpiece1``     LBKPIECE1        yes
``ompl-fmt``           FMT              yes
=====================  ===============  ====================================================

All of them stop at the first exact solution (none is an anytime optimiser).

=====================  ===================================================================
module                 concern
=====================  ===================================================================
:mod:`.catalog`        the peers (:data:`OMPL_PLANNERS`), whether ``ompl`` is installed
:mod:`.params`         :class:`OmplParams`, the disk radius (:func:`disk_radius_for`)
:mod:`.validity`       the exact state validity of the disk, path checks, shortcutting
:mod:`.field`          the clearance field: the same answers by one lookup, and the
                       motion validator (the default ``checker: field``)
:mod:`.plan`           :class:`OmplPlan`, the disk robot's plan in the result columns
:mod:`.solve`          :func:`plan_ompl` (problem, seeding, solve, statuses) and
                       :class:`OmplPlannerFunc`, the registry's ``plan`` of one peer
this package           the registry entries and the registration helpers below
=====================  ===================================================================
"""

from __future__ import annotations

import logging

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl.catalog import (
    INSTALL_HINT,
    OMPL_PLANNERS,
    OmplPlannerInfo,
    ompl_available,
    ompl_planner_info,
    ompl_version,
)
from prtv_bench.peers.ompl.field import (
    ClearanceField,
    FieldValidity,
    build_clearance_field,
    clearance_field,
)
from prtv_bench.peers.ompl.params import (
    CHECKERS,
    SIMPLIFY_MODES,
    OmplParams,
    disk_radius_for,
)
from prtv_bench.peers.ompl.plan import OmplPlan
from prtv_bench.peers.ompl.solve import OmplPlannerFunc, derive_ompl_seed, plan_ompl
from prtv_bench.peers.ompl.validity import DiskValidity, resample_polyline, shortcut_path

__all__ = [
    "CHECKERS", "INSTALL_HINT", "OMPL_PLANNERS", "SIMPLIFY_MODES", "ClearanceField",
    "DiskValidity", "FieldValidity", "OmplParams", "build_clearance_field", "clearance_field",
    "OmplPlan", "OmplPlannerFunc", "OmplPlannerInfo", "check_ompl_planner",
    "derive_ompl_seed", "disk_radius_for", "disk_robot_text", "ompl_available", "ompl_planner_info",
    "ompl_version", "plan_ompl", "planner_entries", "register_ompl_planners",
    "resample_polyline", "shortcut_path",
]

log = logging.getLogger(__name__)

# The helpers below call ompl_available through this namespace, so that replacing
# ``prtv_bench.peers.ompl.ompl_available`` (as the tests without OMPL do) reaches them.


def planner_entries(ompl_params: OmplParams | None = None) -> list:
    """The peers as :class:`~prtv_bench.planners.PlannerEntry` objects, in the order of
    :data:`OMPL_PLANNERS`, planning with ``ompl_params`` when a run gives none."""
    from prtv_bench.planners import PlannerEntry  # local: the registry imports us lazily

    robot = disk_robot_text(ompl_params)
    return [PlannerEntry(info.name, f"{info.description}; {robot}", "peer",
                         OmplPlannerFunc(info.name, ompl_params), param_set="ompl")
            for info in OMPL_PLANNERS.values()]


def disk_robot_text(ompl_params: OmplParams | None = None) -> str:
    """The disk robot the peers plan for, for a planner's description: its radius, or the
    rule it is taken by when the run's parameters decide it."""
    radius = None if ompl_params is None else ompl_params.disk_radius_m
    if radius is not None:
        return f"disk robot of radius {radius:.4f} m"
    default = OmplParams().resolve_disk_radius(PlannerParams())
    return ("disk robot of radius disk_radius_m, default L_min/sqrt(3) + "
            f"clearance_margin_ratio L_min ({default:.4f} m with the default parameters)")


def check_ompl_planner(name: str) -> None:
    """Validate a configured planner name up front: known, and ompl importable."""
    ompl_planner_info(name)
    if not ompl_available():
        raise ConfigError(f"planner {name!r} needs the optional 'ompl' package; install it "
                          f"with: {INSTALL_HINT}", field="planner")


def register_ompl_planners(ompl_params: OmplParams | None = None) -> list[str]:
    """(Re-)register every ``ompl-*`` peer in the planner registry, planning with
    ``ompl_params`` when a run gives none.

    The registry holds the peers from its first use without this; returns the names
    registered. Without the ``ompl`` package it registers nothing and logs a warning with
    the install hint. Safe to call more than once, in any process.
    """
    if not ompl_available():
        log.warning("OMPL peers (%s) are not available: the 'ompl' package is not installed; "
                    "install it with: %s", ", ".join(OMPL_PLANNERS), INSTALL_HINT)
        return []
    from prtv_bench.planners import register_entry  # local: the registry imports us lazily

    for entry in planner_entries(ompl_params):
        register_entry(entry)
    return list(OMPL_PLANNERS)
