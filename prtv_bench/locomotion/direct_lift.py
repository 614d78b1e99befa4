"""The rise heights of the keyframe gait's direct lift B_k → A'_{k+1} (:mod:`.gait`),
ordered by the time of their move.

After the transfer of step k the rear node rises straight up off its foot by h·L̂ and then
every node moves straight to the hover pose of step k+1 (h = 0: straight from the lift-off
pose). The gait tries the heights fastest first and takes the first whose move keeps every
limit, so only the moves it checks need their instants: the times come from the largest
member change between consecutive instants (what :func:`~.rolling.roll_keyframes` paces),
which the compiled loop of :func:`.kernels.lift_changes` computes for all heights in one call
without building the instants (the same floats as the numpy code below, which is the
fallback).
"""

from __future__ import annotations

import numpy as np

from prtv_bench.locomotion.kernels import lift_changes
from prtv_bench.locomotion.keyframes import straight_samples
from prtv_bench.locomotion.truss import member_lengths


def lift_candidates(lift: np.ndarray, hover: np.ndarray, rear: int, length_m: float,
                    heights: list[float], res: float,
                    max_steps: int) -> list[tuple[float, float, np.ndarray]]:
    """(time, h, raised pose) for every rise height h (× ``length_m``) of node ``rear``,
    fastest first (equal times: the lower h). A candidate's time is the sum over its
    instants of the largest member change (in metres; the pace turns it into seconds):
    the rise ``lift`` → raised pose (none for h = 0), then raised pose → ``hover``, with
    instants at most ``res`` apart and at most ``max_steps`` per move."""
    out = []
    compiled = lift_changes(lift, hover, rear, length_m, heights, res, max_steps)
    for q, h in enumerate(heights):
        raised = lift.copy()
        raised[rear, 2] = h * length_m
        if compiled is not None:
            changes = compiled[0][compiled[1][q]:compiled[1][q + 1]]
        else:
            moves = ([(lift, raised)] if h > 0 else []) + [(raised, hover)]
            instants = np.concatenate([lift[None]] + [straight_samples(p0, p1, res, max_steps)
                                                      for p0, p1 in moves])
            changes = np.abs(np.diff(member_lengths(instants), axis=0)).max(axis=1)
        out.append((float(changes.sum()), h, raised))
    out.sort(key=lambda item: item[:2])
    return out
