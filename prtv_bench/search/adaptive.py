"""``prt-va`` (adaptive PRT-V): the size planned continuously along the Voronoi path.

PRT-V (Algorithm 1) gives the truss a desired size only at the stopover points, and
Algorithm 4 changes the size only within d_thr (eq. 7) of the next stopover. In worlds the
paper does not try, that leaves the truss too small after a bottleneck until the next
stopover (a pebble near the start doubles the steps), too large in a pocket whose exit it
cannot shrink for, and pulled against the walls of corridors and slaloms by goal-biased
samples (constant-width corridors have no Δd_min sign changes, hence few stopovers).

``prt-va`` keeps PRT-V's polygon tree (Algorithm 3), its foot rules and its size step rules
(eq. 6 band, the executable-step limits), and changes three things, each a named parameter
of :class:`~prtv_bench.params.PlannerParams`:

1. **A size profile** L̂(δ) along the Voronoi path (:func:`size_profile`): eq. (5) applied
   to d_min at every path sample, then limited so that consecutive steps can follow it —
   going forward L̂ may grow by at most the band's growth ratio per step, going backward it
   may shrink by at most the band's shrink ratio per step, a step advancing
   ``va_step_advance_ratio``·L̂ along the path. The backward pass makes the truss shrink
   *before* a bottleneck; after it the profile regrows at once.
2. **Guide targets** (:func:`guide_targets`): the segment targets are points of the Voronoi
   path at every turn sharper than ``va_turn_angle_deg`` (over a window of
   ``va_turn_window_m``) and at most ``va_guide_spacing_ratio``·L̂(δ) apart, plus the goal;
   the paper's stopovers are not used. Goal-biased samples then pull toward the next bend of
   the corridor, not against its wall.
3. **Sizes by position** (:class:`ProfileSchedule`): each new polygon takes the profile's size
   at the nearest path sample of its segment (clamped into the step rules and within
   ×``va_max_step_ratio`` per step), instead of Algorithm 4's schedule; with
   ``va_in_place_steps`` a polygon may also roll back over the edge it came in by when its
   children shrink (a step in place), so a truss with no room to move can still shrink.

The start size is min(``initial_nominal_length_m``, L̂(0)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from prtv_bench.kdtree import KDTree
from prtv_bench.params import PlannerParams
from prtv_bench.roadmap.stopovers import desired_nominal_lengths
from prtv_bench.search.nominal import clamp_step


@dataclass(frozen=True)
class SizeProfile:
    """L̂(δ) at the resampled Voronoi path's samples."""

    samples: np.ndarray     # (n, 2)
    delta: np.ndarray       # (n,) travel distance along the path, m
    raw_m: np.ndarray       # (n,) eq. (5) at every sample
    length_m: np.ndarray    # (n,) after the rate limits (what the planner follows)


def size_profile(samples: np.ndarray, delta: np.ndarray, d_min: np.ndarray,
                 params: PlannerParams) -> SizeProfile:
    """Eq. (5) at every sample, limited to what steps of the ratio band can follow.

    With a step advancing a = ``va_step_advance_ratio``·L̂ along the path, growing by at
    most g per step means d(ln L̂)/dδ ≤ ln g / (a·L̂); shrinking by at most s per step
    means −d(ln L̂)/dδ ≤ ln(1/s) / (a·L̂). A forward pass applies the first, a backward pass
    the second (the profile is lowered, never raised, so every bound of eq. 5 still holds).
    """
    raw = desired_nominal_lengths(d_min, params)
    lo, hi = step_band(params)
    a = params.va_step_advance_ratio
    prof = raw.astype(float).copy()
    for i in range(1, len(prof)):                       # growth limit, forward
        step = delta[i] - delta[i - 1]
        prof[i] = min(prof[i], prof[i - 1] * math.exp(math.log(hi) * step / (a * prof[i - 1])))
    for i in range(len(prof) - 2, -1, -1):              # shrink limit, backward
        step = delta[i + 1] - delta[i]
        prof[i] = min(prof[i],
                      prof[i + 1] * math.exp(math.log(1 / lo) * step / (a * prof[i + 1])))
    return SizeProfile(np.asarray(samples, dtype=float), np.asarray(delta, dtype=float),
                       raw, prof)


def step_band(params: PlannerParams) -> tuple[float, float]:
    """The size ratios per step ``prt-va`` plans with: the ratio band of eq. (6) (already
    narrowed to what the gait rolls with ``executable_steps``), further within
    [1/``va_max_step_ratio``, ``va_max_step_ratio``]. Reason: the gait's derived limits
    (×1.15 growth) are measured on canonical steps; the profile asks for its largest
    change step after step where the clearance opens, and such runs of limit-sized steps,
    distorted and turning, were the prt-va plans the gait could not roll."""
    lo, hi = params.ratio_band
    cap = params.va_max_step_ratio
    return max(lo, 1.0 / cap), min(hi, cap)


def guide_targets(profile: SizeProfile, params: PlannerParams) -> np.ndarray:
    """Indices of the guide samples (increasing; the last sample excluded: the caller
    appends the goal). A sample is a guide when the path turns there by more than
    ``va_turn_angle_deg`` between the points ``va_turn_window_m`` before and after it
    (the sharpest sample of each turn), or when the travel since the last guide reaches
    ``va_guide_spacing_ratio``·L̂ at that sample."""
    pts, delta, size = profile.samples, profile.delta, profile.length_m
    n = len(pts)
    if n < 3:
        return np.zeros(0, dtype=int)
    w = params.va_turn_window_m
    before = np.searchsorted(delta, delta - w, side="left")
    after = np.minimum(np.searchsorted(delta, delta + w, side="right") - 1, n - 1)
    u = pts - pts[before]
    v = pts[after] - pts
    nu = np.linalg.norm(u, axis=1)
    nv = np.linalg.norm(v, axis=1)
    ok = (nu > 1e-9) & (nv > 1e-9)
    cos = np.ones(n)
    cos[ok] = (u[ok] * v[ok]).sum(axis=1) / (nu[ok] * nv[ok])
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    sharp = turn > params.va_turn_angle_deg
    # one guide per turn: the sample of largest turn in each run of sharp samples
    turns = []
    i = 0
    while i < n:
        if sharp[i]:
            j = i
            while j + 1 < n and sharp[j + 1]:
                j += 1
            turns.append(i + int(np.argmax(turn[i:j + 1])))
            i = j + 1
        else:
            i += 1
    is_turn = np.zeros(n, dtype=bool)
    is_turn[turns] = True
    guides = []
    last = 0.0
    for i in range(1, n - 1):
        if is_turn[i] or delta[i] - last >= params.va_guide_spacing_ratio * size[i]:
            if delta[i] - last >= 0.5 * size[i] or is_turn[i]:
                guides.append(i)
                last = delta[i]
    # the goal follows: drop a guide too close to the end to matter
    while guides and delta[-1] - delta[guides[-1]] < 0.5 * size[guides[-1]]:
        guides.pop()
    return np.asarray(guides, dtype=int)


@dataclass
class ProfileSchedule:
    """NextNominalLength of ``prt-va``: the profile's size at the nearest path sample of
    the segment's window, clamped into the step rules (same signature as
    :class:`~prtv_bench.search.nominal.SegmentSchedule.next_nominal_length`)."""

    profile: SizeProfile
    lo_index: int
    hi_index: int
    ratio_band: tuple[float, float]
    l_min: float
    l_max: float
    step_limits: object | None = None

    def __post_init__(self) -> None:
        window = self.profile.samples[self.lo_index: self.hi_index + 1]
        self._tree = KDTree(window)
        self._sizes = self.profile.length_m[self.lo_index: self.hi_index + 1]

    def desired(self, center: np.ndarray) -> float:
        return float(self._sizes[self._tree.nearest(center)])

    def next_nominal_length(self, l_pre: float, center: np.ndarray) -> float:
        want = min(max(self.desired(center), self.l_min), self.l_max)
        return clamp_step(l_pre, want, self.ratio_band, self.l_min, self.l_max,
                          self.step_limits)

    def shrinks(self, l_pre: float, l_next: float) -> bool:
        return l_next < l_pre * (1 - 1e-9)
