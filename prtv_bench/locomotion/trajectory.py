"""What a simulation records at every instant: the :class:`Trajectory` a gait produces
(:mod:`.rolling`, :mod:`.gait`) and :mod:`.checks` checks, the keyframe gait's raw
:class:`GaitOutput`, and the phase codes of its instants."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Phase codes of the recorded instants.
PHASES = ("start", "moving", "landing", "transfer", "lift")
START, MOVING, LANDING, TRANSFER, LIFT = range(len(PHASES))


@dataclass
class Trajectory:
    """Every simulated instant (what :mod:`.checks` checks)."""

    time_s: np.ndarray            # (T,)
    poses: np.ndarray             # (T, 6, 3)
    phase: np.ndarray             # (T,) codes of PHASES
    step: np.ndarray              # (T,) polygon step k (rolling k → k+1; last: final phase)
    ground: np.ndarray            # (T, 6) bool, the nodes in contact
    support_length_m: np.ndarray  # (T,) L̂ of the support polygon (scales the ratio limits)
    target_length_m: np.ndarray   # (T,) L̂ that Δx_des pulls toward
    weights: np.ndarray           # (6,) node weights of x_C
    landings: int
    landing_errors_m: np.ndarray  # (landings,) distance to the planned foot before the snap
    stalls: list[tuple[int, int, float, int]] = field(default_factory=list)
    # (step, phase, time, time steps) of phases forced to end after max_phase_steps
    qp_iterations: int = 0
    #: keyframe gait: the plan steps with no admissible pose ({step, keyframe, constraints})
    infeasible_steps: list[dict] = field(default_factory=list)
    #: keyframe gait: keyframes solved / taken from a template, mid-move repairs
    gait_stats: dict[str, int] = field(default_factory=dict)
    #: (T,) manipulability the gait's own checks computed per instant (NaN: not computed),
    #: or None; the checks take it instead of computing it again
    manipulability: np.ndarray | None = None


@dataclass
class GaitOutput:
    """Instants of the keyframe gait, in the order they happen."""

    poses: list[np.ndarray]     # blocks of instants, (k, 6, 3) each
    phase: list[int]            # per block (as step, support, target: see counts)
    step: list[int]
    ground: list[int]           # the blocks' ground contacts, node bit masks (bit n: node n)
    support: list[float]
    target: list[float]
    infeasible_steps: list[dict]
    keyframes_solved: int
    keyframes_reused: int
    repairs: int
    direct: int = 0
    arches: int = 0
    liftoffs_replaced: int = 0
    #: keyframes whose node shadows could not all be kept inside the hull of the triangles
    #: in use (+ shadow margin): every limit holds, the exact obstacle check decides
    unguarded_steps: list = field(default_factory=list)
    #: per block, the manipulability of its instants the gait's own check computed (NaN:
    #: not computed); checks.evaluate takes it instead of solving the same eigenvalue
    #: problem again
    manip: list = field(default_factory=list)
    #: the number of instants of each block
    counts: list = field(default_factory=list)
    #: per block, the contacts of its last instant where they differ from the block's
    #: (a landing ends on four feet; a node bit mask), else -1
    ground_last: list = field(default_factory=list)

    def ground_mask(self) -> np.ndarray:
        """(T, 6) ground contacts of every instant, from the blocks' bit masks."""
        counts = np.array(self.counts, dtype=np.int64)
        bits = np.array(self.ground, dtype=np.int64)
        mask = ((np.repeat(bits, counts)[:, None] >> np.arange(6)) & 1).astype(bool)
        last = np.array(self.ground_last, dtype=np.int64)
        ends = np.cumsum(counts) - 1
        changed = last >= 0
        mask[ends[changed]] = ((last[changed][:, None] >> np.arange(6)) & 1).astype(bool)
        return mask
