"""Kinematic locomotion of the octahedral VTT along a support-polygon plan.

- :mod:`.truss`: kinematics (eqs. 1-3) and the constraint quantities, vectorised.
- :mod:`.gait`: the keyframe gait (default); :mod:`.shape_pull`: the first gait, kept to
  compare.
- :mod:`.rolling`: non-impact rolling (moving, landing, transfer, lift) and
  :func:`simulate_plan`, the library call of the ``simulate`` command and the batch runner.
- :mod:`.qp`: the per-time-step constrained least-squares solve.
- :mod:`.trajectory`: the :class:`Trajectory` a gait records and its phase codes.
- :mod:`.checks`: the per-instant checks, :class:`LocomotionResult` and its JSON report.
- :mod:`.synthetic`: hand-built support-polygon strips (tests, benchmarks).

The names below load their module on first use (PEP 562): the planner's step limits need
only :mod:`.params`, and importing the checks, the gait and the kernels' tables with them
cost every ``prtv-bench plan`` about 25 ms.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: exported name -> the submodule that defines it
_EXPORTS = {
    "CONSTRAINTS": "checks",
    "LocomotionResult": "checks",
    "LocomotionSeries": "checks",
    "ViolationEvent": "checks",
    "check_poses": "checks",
    "LocomotionParams": "params",
    "simulate_plan": "rolling",
    "workspace_of": "rolling",
    "PHASES": "trajectory",
}

__all__ = ["CONSTRAINTS", "PHASES", "LocomotionParams", "LocomotionResult", "LocomotionSeries",
           "ViolationEvent", "check_poses", "simulate_plan", "workspace_of"]

if TYPE_CHECKING:
    from prtv_bench.locomotion.checks import (
        CONSTRAINTS,
        LocomotionResult,
        LocomotionSeries,
        ViolationEvent,
        check_poses,
    )
    from prtv_bench.locomotion.params import LocomotionParams
    from prtv_bench.locomotion.rolling import simulate_plan, workspace_of
    from prtv_bench.locomotion.trajectory import PHASES


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
