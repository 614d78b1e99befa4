"""FindStopoverPoints (Algorithm 2), RemoveClosePoint and DesiredNominalLengths (eq. 5).

Choices where the paper is silent (with reasons):

- Algorithm 2 runs on the Voronoi path resampled every ``resample_spacing_m`` (so sign
  changes are not an artefact of vertex spacing). A zero Δd_min continues the previous sign.
- When the sign of Δd_min changes between samples i-1 → i, the extremum of d_min is the
  sample V_{i-1}; that sample is taken as the sign-change point (the paper writes V_i, which
  is one resampling step, 0.25 m, further).
- The sign of Δd_min is taken on the d_min profile smoothed by a centred moving average of
  width ``profile_smoothing_m`` (see PlannerParams); d_min values themselves (threshold,
  eq. 5) are the raw ones.
- Threshold (line 6): max(``stopover_threshold_factor`` · d_min(V_i), ``stopover_threshold_min_m``),
  growing with d_min as the paper asks ("small when d_min is small").
- RemoveClosePoint compares consecutive stopovers S_j, S_j+1: when L̂_des,j+1 < L̂_des,j and
  their distance is below d_thr of eq. (7) for shrinking from L̂_des,j to L̂_des,j+1, S_j is
  dropped (the shrink then starts from the stopover before it). This repeats until stable;
  S_ini and S_fin are never removed.
"""

from __future__ import annotations

import math

import numpy as np

from prtv_bench.params import PlannerParams
from prtv_bench.search.nominal import calculate_ratio, threshold_distance


def desired_nominal_lengths(d_min: np.ndarray, params: PlannerParams) -> np.ndarray:
    """DesiredNominalLengths, eq. (5): L̂_des = min(α·√3·d_min, L̂_max), clamped below by
    L̂_min (docs/planner.md: a real truss has a smallest size)."""
    raw = params.alpha * math.sqrt(3.0) * np.asarray(d_min, dtype=float)
    return np.clip(raw, params.min_nominal_length_m, params.max_nominal_length_m)


def find_stopover_points(points: np.ndarray, delta: np.ndarray, d_min: np.ndarray,
                         params: PlannerParams) -> list[int]:
    """Algorithm 2 lines 1-11 on a resampled path: indices of stopover samples, in order.

    ``points`` (n, 2) resampled path from S_ini to S_fin, ``delta`` travel distance δ(V_i),
    ``d_min`` clearance at each sample. Index 0 (S_ini, line 1) is always first; the goal
    (line 13) is *not* included: the caller appends S_fin after RemoveClosePoint.
    """
    n = len(points)
    chosen = [0]
    if n < 3:
        return chosen
    diff = np.diff(smooth_profile(d_min, delta, params.profile_smoothing_m))
    temp = 0                                   # V_Temp = V_1 (line 2)
    prev_sign = 0.0
    for i in range(1, n):                      # lines 3-11
        s = float(np.sign(diff[i - 1]))
        if s == 0.0:
            continue
        if prev_sign != 0.0 and s != prev_sign:
            extremum = i - 1
            threshold = max(params.stopover_threshold_factor * d_min[extremum],
                            params.stopover_threshold_min_m)
            if delta[extremum] - delta[temp] >= threshold:   # line 6
                for idx in (temp, extremum):                 # line 7: S.AddPoint(V_i, V_Temp)
                    if idx != chosen[-1] and idx > chosen[-1]:
                        chosen.append(idx)
            temp = extremum                                   # line 9
        prev_sign = s
    return chosen


def _finite(d_min: np.ndarray) -> np.ndarray:
    """d_min with the infinite clearance of an obstacle-free world made a large finite
    number, so differences of the profile stay defined."""
    return np.nan_to_num(np.asarray(d_min, dtype=float), posinf=1e12)


def smooth_profile(d_min: np.ndarray, delta: np.ndarray, width_m: float) -> np.ndarray:
    """Centred moving average of ``d_min`` over ``width_m`` of travel (edges: shrinking
    window). Returns ``d_min`` unchanged when the window covers one sample or less."""
    d = _finite(d_min)
    if len(d) < 3 or width_m <= 0:
        return d
    spacing = (delta[-1] - delta[0]) / (len(d) - 1)
    half = int(round(0.5 * width_m / spacing)) if spacing > 0 else 0
    if half < 1:
        return d
    csum = np.concatenate([[0.0], np.cumsum(d)])
    idx = np.arange(len(d))
    lo = np.maximum(idx - half, 0)
    hi = np.minimum(idx + half + 1, len(d))
    return (csum[hi] - csum[lo]) / (hi - lo)


def remove_close_points(points: np.ndarray, l_des: np.ndarray,
                        params: PlannerParams) -> np.ndarray:
    """RemoveClosePoint (Algorithm 2 line 12): boolean keep-mask over the stopovers.

    The first (S_ini) and last (S_fin) entries are always kept.
    """
    pts = np.asarray(points, dtype=float)
    keep = np.ones(len(pts), dtype=bool)
    changed = True
    while changed:
        changed = False
        idx = np.flatnonzero(keep)
        for a, b in zip(idx[1:-1], idx[2:], strict=False):
            if l_des[b] < l_des[a]:
                r, n_step = calculate_ratio(l_des[b], l_des[a], params.n_step_initial,
                                            params.ratio_band)
                d_thr = threshold_distance(r, n_step, l_des[a], params.threshold_margin_k)
                if float(np.hypot(*(pts[b] - pts[a]))) < d_thr:
                    keep[a] = False
                    changed = True
                    break
    return keep
