"""FindStopoverPoints (Algorithm 2), RemoveClosePoint and DesiredNominalLengths (eq. 5) on
synthetic d_min profiles with hand-known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.params import PlannerParams
from prtv_bench.roadmap.stopovers import (
    desired_nominal_lengths,
    find_stopover_points,
    remove_close_points,
)

P = PlannerParams()
SPACING = 0.25                       # the default resample spacing


def straight_profile(d_min_of_delta, length: float = 30.0):
    """A straight path along x, sampled every 0.25 m, with d_min given as a function of δ."""
    delta = np.arange(0.0, length + 1e-9, SPACING)
    points = np.column_stack([delta, np.zeros_like(delta)])
    return points, delta, np.asarray(d_min_of_delta(delta), dtype=float)


def stopover_deltas(d_min_of_delta, params=P, length: float = 30.0) -> list[float]:
    points, delta, d = straight_profile(d_min_of_delta, length)
    idx = find_stopover_points(points, delta, d, params)
    assert idx == sorted(set(idx)), "indices must be increasing and unique"
    return [float(delta[i]) for i in idx]


def cosine(delta):
    """d_min = 2 + 1.5 cos(2π δ / 10): maxima (3.5 m) at δ = 0, 10, 20, 30, minima (0.5 m)
    at δ = 5, 15, 25."""
    return 2.0 + 1.5 * np.cos(2 * np.pi * delta / 10.0)


# ---------------------------------------------------------------- Algorithm 2
def test_cosine_profile_stopovers_at_its_extrema():
    # by hand, threshold = max(2 d_min, 1): 1 m at a minimum (0.5 m), 7 m at a maximum (3.5)
    #   δ=5  min: 5 - δ(V_Temp=0) = 5 >= 1  -> add V_Temp (δ 0, already S_0) and δ 5
    #   δ=10 max: 10 - 5 = 5 < 7            -> not added; V_Temp = 10
    #   δ=15 min: 15 - 10 = 5 >= 1          -> add δ 10 and δ 15
    #   δ=20 max: not added; δ=25 min: add δ 20 and δ 25. The end (δ 30) is not a sign change.
    assert stopover_deltas(cosine) == [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]


def test_monotone_profile_has_only_the_start():
    assert stopover_deltas(lambda d: 1.0 + 0.1 * d) == [0.0]
    assert stopover_deltas(lambda d: 4.0 - 0.1 * d) == [0.0]


def test_threshold_grows_with_clearance():
    # same extrema spacing (5 m), but 2.5 m deeper clearance: minima d_min = 3 -> threshold
    # 6 m, maxima 6 m -> 12 m. No pair of extrema is far enough apart: only S_0.
    assert stopover_deltas(lambda d: cosine(d) + 2.5) == [0.0]


@pytest.mark.parametrize("threshold_min, expected", [
    (5.0, [0.0, 5.0, 10.0, 15.0, 20.0, 25.0]),   # 5 m apart >= 5 m: added (line 6 is >=)
    (5.25, [0.0]),                               # 5 m apart < 5.25 m: none added
])
def test_extrema_closer_than_threshold_are_not_added(threshold_min, expected):
    params = P.replace(stopover_threshold_factor=1e-3,
                                 stopover_threshold_min_m=threshold_min)
    assert stopover_deltas(cosine, params) == expected


def zigzag(delta):
    """Extrema at every sample: 2 ± 0.3 m alternating."""
    return 2.0 + 0.3 * (-1.0) ** np.round(delta / SPACING)


def test_zigzag_below_threshold_adds_nothing():
    # extrema every sample (0.25 m) with smoothing off: every pair is closer than 1 m
    params = P.replace(profile_smoothing_m=0.0)
    assert stopover_deltas(zigzag, params) == [0.0]
    # ... unless the threshold is below the spacing
    tiny = params.replace(stopover_threshold_factor=1e-3,
                               stopover_threshold_min_m=0.2)
    assert len(stopover_deltas(zigzag, tiny)) > 100


def jittery(delta):
    """The cosine plus a ±0.1 m zigzag of period 0.5 m (two samples): smaller than the 1 m
    smoothing window, larger than the cosine's slope over most of the profile."""
    return cosine(delta) + 0.1 * (-1.0) ** np.round(delta / SPACING)


def test_jitter_smaller_than_smoothing_window_gives_no_spurious_stopovers():
    clean = stopover_deltas(cosine)
    noisy = stopover_deltas(jittery)
    assert len(noisy) == len(clean)
    for a, b in zip(clean, noisy, strict=True):
        assert abs(a - b) <= 0.5
    # the jitter is really there: without smoothing it moves/adds stopovers far from
    # every true extremum
    raw = stopover_deltas(jittery, P.replace(profile_smoothing_m=0.0))
    assert any(min(abs(r - c) for c in clean) > 0.5 for r in raw)


def test_short_paths():
    pts = np.array([[0.0, 0.0], [0.25, 0.0]])
    assert find_stopover_points(pts, np.array([0.0, 0.25]), np.array([1.0, 2.0]), P) == [0]


# ---------------------------------------------------------------- RemoveClosePoint
# Shrinking from L̂_des = 2.5 to 0.2: r = 0.08^(1/9) = 0.755303, N = 9,
# d_C = 1/4 (1 + r)(r^9 - 1)/(r - 1) 2.5 = 4.124686, d_thr = 1.5 d_C = 6.187030 m.
D_THR_2_5_TO_0_2 = 6.18703


@pytest.mark.parametrize("gap, keep", [
    (6.0, [True, False, True, True]),            # 6.0 < 6.187: the earlier point S_1 goes
    (6.4, [True, True, True, True]),             # 6.4 > 6.187: both stay
])
def test_remove_close_points_drops_the_earlier_of_a_shrinking_pair(gap, keep):
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0 + gap, 0.0], [40.0, 0.0]])
    l_des = np.array([1.0, 2.5, 0.2, 2.5])
    assert remove_close_points(pts, l_des, P).tolist() == keep


def test_remove_close_points_threshold_is_eq7():
    def pts(gap):
        return np.array([[0.0, 0.0], [10.0, 0.0], [10.0 + gap, 0.0], [40.0, 0.0]])

    l_des = np.array([1.0, 2.5, 0.2, 2.5])
    assert not remove_close_points(pts(D_THR_2_5_TO_0_2 - 1e-4), l_des, P)[1]
    assert remove_close_points(pts(D_THR_2_5_TO_0_2 + 1e-4), l_des, P)[1]
    # distance measured in the plane, not along x only
    diag = np.array([[0.0, 0.0], [10.0, 0.0], [10.0 + 4.0, 4.0], [40.0, 0.0]])  # 5.657 m
    assert not remove_close_points(diag, l_des, P)[1]


def test_growing_pair_is_never_removed():
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.5, 0.0], [40.0, 0.0]])
    l_des = np.array([1.0, 0.2, 2.5, 2.5])
    assert remove_close_points(pts, l_des, P).all()


def test_first_and_last_are_never_removed():
    # S_0 (2.5 m) right next to a 0.2 m stopover: S_0 is the start, it stays
    pts = np.array([[0.0, 0.0], [0.1, 0.0], [20.0, 0.0]])
    assert remove_close_points(pts, np.array([2.5, 0.2, 0.2]), P).tolist() == [True] * 3
    # the goal (0.2 m) 1 m after a 2.5 m stopover: the stopover goes, the goal stays
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [11.0, 0.0]])
    assert remove_close_points(pts, np.array([1.0, 2.5, 0.2]), P).tolist() == [True, False,
                                                                              True]


def test_removal_repeats_until_stable():
    # S_1 2.5 -> S_2 1.25 (d_thr 8.124 m for 2.5 -> 1.25, eq. 7), 4 m apart: S_1 goes.
    # Then S_2 1.25 -> S_3 0.2 (0.16^(1/6) = 0.737 < 0.75, so N = 7, r = 0.16^(1/7) = 0.7697,
    # d_thr = 3.025 m),
    # 2 m apart: S_2 goes too.
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [14.0, 0.0], [16.0, 0.0], [40.0, 0.0]])
    l_des = np.array([2.5, 2.5, 1.25, 0.2, 2.5])
    assert remove_close_points(pts, l_des, P).tolist() == [True, False, False, True, True]


# ---------------------------------------------------------------- eq. (5)
def test_desired_nominal_lengths_is_eq5_clamped():
    # α √3 = 0.866025: d 0 -> 0 -> L̂_min 0.2; 0.1 -> 0.0866 -> 0.2; 0.5 -> 0.433013;
    # 1 -> 0.866025; 2.5/0.866025 = 2.886751 -> 2.5; 10 -> 8.66 -> L̂_max 2.5; inf -> 2.5
    d = np.array([0.0, 0.1, 0.5, 1.0, 2.5 / (0.5 * math.sqrt(3)), 10.0, np.inf])
    want = [0.2, 0.2, 0.4330127019, 0.8660254038, 2.5, 2.5, 2.5]
    assert desired_nominal_lengths(d, P) == pytest.approx(want, rel=1e-9)


def test_desired_nominal_lengths_follows_alpha_and_limits():
    params = P.replace(alpha=0.4, min_nominal_length_m=0.1,
                                 max_nominal_length_m=3.0)
    # 0.4 √3 = 0.692820
    got = desired_nominal_lengths(np.array([0.1, 1.0, 10.0]), params)
    assert got == pytest.approx([0.1, 0.6928203230, 3.0], rel=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 50.0), min_size=1, max_size=20))
def test_desired_nominal_lengths_property(d):
    got = desired_nominal_lengths(np.array(d), P)
    for di, gi in zip(d, got, strict=True):
        assert gi == pytest.approx(min(max(0.5 * math.sqrt(3) * di, 0.2), 2.5), rel=1e-12)
