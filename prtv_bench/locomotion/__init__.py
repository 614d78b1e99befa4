"""Kinematic locomotion of the octahedral VTT along a support-polygon plan (issue 4).

- :mod:`.truss`: kinematics (eqs. 1-3) and the constraint quantities, vectorised.
- :mod:`.rolling`: non-impact rolling (moving, landing, transfer, lift) and
  :func:`simulate_plan`, the library call of the ``simulate`` command and the batch runner.
- :mod:`.qp`: the per-time-step constrained least-squares solve.
- :mod:`.report`: the per-instant checks, :class:`LocomotionResult` and its JSON report.
- :mod:`.synthetic`: hand-built support-polygon strips (tests, benchmarks).
"""

from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.report import (
    CONSTRAINTS,
    LocomotionResult,
    LocomotionSeries,
    ViolationEvent,
    check_poses,
)
from prtv_bench.locomotion.rolling import PHASES, simulate_plan, workspace_of

__all__ = ["CONSTRAINTS", "PHASES", "LocomotionParams", "LocomotionResult", "LocomotionSeries",
           "ViolationEvent", "check_poses", "simulate_plan", "workspace_of"]
