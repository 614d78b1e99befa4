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
"""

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

__all__ = ["CONSTRAINTS", "PHASES", "LocomotionParams", "LocomotionResult", "LocomotionSeries",
           "ViolationEvent", "check_poses", "simulate_plan", "workspace_of"]
