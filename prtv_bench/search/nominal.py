"""Nominal-length schedule between stopovers: Algorithm 4 and eqs. (6), (7).

Where the paper is silent (written down here, with the reason):

- *Adjust* (Algorithm 4 line 5) moves L̂ toward L̂_des,i-1 by the eq. (6) ratio computed once
  for the segment, from the segment's initial L̂ to L̂_des,i-1, and stops exactly at the
  target. A ratio recomputed from the remaining gap at every step would approach the target
  only asymptotically.
- The transition (lines 7-11) multiplies by r and is clamped so that it *reaches* L̂_des,i
  rather than overshooting it; from then on L̂ tracks L̂_des,i.
- Every step is finally clamped into the open ratio band of eq. (6) and into
  [L̂_min, L̂_max], so the invariant "consecutive nominal lengths differ by a ratio inside the
  band" holds whatever the starting state.
- With ``executable_steps`` (the default) the band of eq. (6) is narrowed to the ratios the
  gait can roll, and each step is further clamped to the ratio the member-length limit
  allows at its size (:class:`~prtv_bench.locomotion.step_limits.StepLimits`): a step near
  L̂_max grows or shrinks less than a step of a small truss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prtv_bench.locomotion.step_limits import StepLimits

#: Fraction by which the band's ends are pulled in, so clamped ratios stay strictly inside.
_BAND_EPS = 1e-9
#: relative slack within which a clamped step may still land on its target
_SNAP = 0.01


def calculate_ratio(l_des_i: float, l_des_prev: float, n_step_initial: int = 6,
                    ratio_band: tuple[float, float] = (0.75, 1.25)) -> tuple[float, int]:
    """CalculateRatio (Algorithm 4 line 1), eq. (6).

    r = (L̂_des,i / L̂_des,i-1)^(1/N_step), with N_step starting at ``n_step_initial`` and
    increased until r lies in the open interval ``ratio_band``. Returns (r, N_step).

    >>> r, n = calculate_ratio(2.5, 1.25)
    >>> n, round(r, 6)
    (6, 1.122462)
    """
    if l_des_i <= 0 or l_des_prev <= 0:
        raise ValueError("nominal lengths must be positive")
    lo, hi = ratio_band
    log_q = math.log(l_des_i / l_des_prev)
    n = int(n_step_initial)
    # smallest N >= n0 with lo < exp(log_q / N) < hi, computed directly then verified
    if log_q > 0:
        n = max(n, math.floor(log_q / math.log(hi)) + 1)
    elif log_q < 0:
        n = max(n, math.floor(log_q / math.log(lo)) + 1)
    r = math.exp(log_q / n)
    while not lo < r < hi:  # guard against rounding at the band's edge
        n += 1
        r = math.exp(log_q / n)
    return r, n


def centre_displacement(r: float, n_step: int, l_des_prev: float) -> float:
    """d_C of eq. (7): displacement of the polygon centre over N_step steps of ratio r.

    d_C = ¼ (1 + r) (r^N − 1)/(r − 1) · L̂_des,i-1, whose limit for r → 1 is N·L̂/2.
    """
    if abs(r - 1.0) < 1e-12:
        geometric = float(n_step)
    else:
        geometric = (r ** n_step - 1.0) / (r - 1.0)
    return 0.25 * (1.0 + r) * geometric * l_des_prev


def threshold_distance(r: float, n_step: int, l_des_prev: float, k: float = 1.5) -> float:
    """CalculateThresholdDistance (Algorithm 4 line 2): d_thr = k · d_C (eq. 7)."""
    return k * centre_displacement(r, n_step, l_des_prev)


def adjust(l_pre: float, target: float, r_adjust: float) -> float:
    """Adjust (Algorithm 4 line 5): one step of ratio ``r_adjust`` toward ``target``,
    stopping exactly on it."""
    if r_adjust > 1.0:
        return min(l_pre * r_adjust, target) if l_pre < target else target
    if r_adjust < 1.0:
        return max(l_pre * r_adjust, target) if l_pre > target else target
    return l_pre


@dataclass(frozen=True)
class SegmentSchedule:
    """Everything Algorithm 4 needs for the segment from S_i-1 to S_i, computed once.

    ``r``/``n_step``: eq. (6) from L̂_des,i-1 to L̂_des,i; ``d_thr``: eq. (7) times k;
    ``r_adjust``: eq. (6) from the segment's initial L̂ to L̂_des,i-1 (the Adjust case).
    """

    stopover: np.ndarray
    l_des_i: float
    l_des_prev: float
    r: float
    n_step: int
    d_thr: float
    r_adjust: float
    ratio_band: tuple[float, float]
    l_min: float
    l_max: float
    step_limits: StepLimits | None = None

    @classmethod
    def create(cls, stopover: np.ndarray, l_des_i: float, l_des_prev: float,
               l_initial: float, *, n_step_initial: int, ratio_band: tuple[float, float],
               k: float, l_min: float, l_max: float,
               step_limits: StepLimits | None = None) -> SegmentSchedule:
        r, n_step = calculate_ratio(l_des_i, l_des_prev, n_step_initial, ratio_band)
        r_adj, _ = calculate_ratio(l_des_prev, l_initial, n_step_initial, ratio_band)
        return cls(np.asarray(stopover, dtype=float), float(l_des_i), float(l_des_prev), r,
                   n_step, threshold_distance(r, n_step, l_des_prev, k), r_adj,
                   ratio_band, l_min, l_max, step_limits)

    def next_nominal_length(self, l_pre: float, center: np.ndarray) -> float:
        """NextNominalLength (Algorithm 4) for a polygon of nominal length ``l_pre`` whose
        centre is ``center``."""
        return next_nominal_length(l_pre, center, self)


def next_nominal_length(l_pre: float, center: np.ndarray, seg: SegmentSchedule) -> float:
    """Algorithm 4.

    Far from S_i (distance ≥ d_thr, line 4) L̂ keeps tracking L̂_des,i-1 through Adjust
    (line 5). Closer, L̂ is multiplied by r each step (line 10) until it reaches L̂_des,i,
    then tracks L̂_des,i (line 8).
    """
    dist = float(np.hypot(*(np.asarray(center, dtype=float) - seg.stopover)))
    if dist >= seg.d_thr:
        new = adjust(l_pre, seg.l_des_prev, seg.r_adjust)
    else:
        growing, shrinking = seg.r > 1.0, seg.r < 1.0
        reached = ((growing and l_pre >= seg.l_des_i) or (shrinking and l_pre <= seg.l_des_i)
                   or not (growing or shrinking))
        if reached:
            new = seg.l_des_i
        else:
            new = seg.r * l_pre
            new = min(new, seg.l_des_i) if growing else max(new, seg.l_des_i)
    return clamp_step(l_pre, new, seg.ratio_band, seg.l_min, seg.l_max, seg.step_limits)


def clamp_step(l_pre: float, l_new: float, ratio_band: tuple[float, float],
               l_min: float, l_max: float, step_limits: StepLimits | None = None) -> float:
    """Clamp one nominal-length step into the open ratio band and into [L̂_min, L̂_max]
    (as far as the band allows); with ``step_limits`` also into the ratios the gait can
    roll from ``l_pre``."""
    lo, hi = ratio_band
    if step_limits is not None:
        lo = max(lo, step_limits.min_ratio(l_pre) - _BAND_EPS)
        hi = min(hi, step_limits.max_ratio(l_pre) + _BAND_EPS)
        # a target within 1 % of the allowed step is reached in that step (the keyframe
        # margin, 2 % of the member limit, covers it): without this, L̂ would creep toward
        # L̂_max by ever smaller steps, since the member limit binds exactly there
        want = l_new / l_pre
        if hi < want <= min(hi * (1 + _SNAP), ratio_band[1]):
            hi = want + _BAND_EPS
        if max(lo * (1 - _SNAP), ratio_band[0]) <= want < lo:
            lo = want - _BAND_EPS
    lo_s, hi_s = lo + _BAND_EPS, hi - _BAND_EPS
    ratio = min(max(l_new / l_pre, lo_s), hi_s)
    new = l_pre * ratio
    bounded = min(max(new, l_min), l_max)
    ratio_b = bounded / l_pre
    if lo_s <= ratio_b <= hi_s:
        new = bounded
    return new
