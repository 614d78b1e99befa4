"""Algorithm 4 (NextNominalLength) and eqs. (6), (7), pinned to hand-computed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.search.nominal import (
    SegmentSchedule,
    calculate_ratio,
    centre_displacement,
    next_nominal_length,
    threshold_distance,
)

BAND = (0.75, 1.25)


def schedule(l_des_i, l_des_prev, l_initial, stopover=(0.0, 0.0), *, l_min=0.2, l_max=2.5):
    return SegmentSchedule.create(np.array(stopover, float), l_des_i, l_des_prev, l_initial,
                                  n_step_initial=6, ratio_band=BAND, k=1.5,
                                  l_min=l_min, l_max=l_max)


FAR = np.array([100.0, 0.0])      # 100 m from the stopover at the origin
NEAR = np.array([0.5, 0.0])       # well inside every d_thr used below


# ---------------------------------------------------------------- eq. (6): CalculateRatio
def test_ratio_growing_1_25_to_2_5_keeps_six_steps():
    # (2.5 / 1.25)^(1/6) = 2^(1/6) = 1.122462048..., inside (0.75, 1.25) at once
    r, n = calculate_ratio(2.5, 1.25)
    assert n == 6
    assert r == pytest.approx(1.122462048309373, rel=1e-12)
    assert r ** 6 == pytest.approx(2.0, rel=1e-12)


def test_ratio_shrinking_2_5_to_0_2_grows_n_until_above_0_75():
    # q = 0.2 / 2.5 = 0.08; q^(1/N): N=6 -> 0.6564, N=7 -> 0.6971, N=8 -> 0.7293 (all <= 0.75),
    # N=9 -> 0.7553 > 0.75. So N = 9 and r = 0.08^(1/9) = 0.755302826...
    assert 0.08 ** (1 / 8) <= 0.75 < 0.08 ** (1 / 9)
    r, n = calculate_ratio(0.2, 2.5)
    assert n == 9
    assert r == pytest.approx(0.7553028260572812, rel=1e-12)


def test_ratio_growing_0_2_to_2_5_grows_n_until_below_1_25():
    # q = 12.5; 12.5^(1/11) = 1.2581 >= 1.25, 12.5^(1/12) = 1.2343 < 1.25 -> N = 12
    r, n = calculate_ratio(2.5, 0.2)
    assert n == 12
    assert r == pytest.approx(1.234267142455426, rel=1e-12)


def test_ratio_of_equal_lengths_is_one():
    assert calculate_ratio(1.25, 1.25) == (1.0, 6)


def test_ratio_respects_a_narrower_band_and_n_initial():
    # 2^(1/N) < 1.1 needs N > ln 2 / ln 1.1 = 7.27 -> N = 8
    r, n = calculate_ratio(2.5, 1.25, 6, (0.9, 1.1))
    assert n == 8 and r == pytest.approx(2 ** (1 / 8), rel=1e-12)
    # a larger N_step start is kept when the ratio is already in the band
    r, n = calculate_ratio(2.5, 1.25, 10)
    assert n == 10 and r == pytest.approx(2 ** (1 / 10), rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(a=st.floats(0.01, 100.0), b=st.floats(0.01, 100.0), n0=st.integers(1, 12))
def test_ratio_is_minimal_n_inside_open_band(a, b, n0):
    r, n = calculate_ratio(a, b, n0, BAND)
    assert BAND[0] < r < BAND[1]
    assert n >= n0
    assert r ** n == pytest.approx(a / b, rel=1e-9)
    if n > n0:   # one step fewer would leave the band (up to rounding at its edge)
        r_less = (a / b) ** (1 / (n - 1))
        assert not (BAND[0] + 1e-12 < r_less < BAND[1] - 1e-12)


# ---------------------------------------------------------------- eq. (7): d_C and d_thr
def test_centre_displacement_growing_case():
    # r = 2^(1/6): r^6 - 1 = 1, r - 1 = 0.122462048, 1 + r = 2.122462048
    # d_C = 1/4 * 2.122462048 / 0.122462048 * 1.25 = 0.3125 * 17.331590 = 5.4161220
    r = 2 ** (1 / 6)
    assert centre_displacement(r, 6, 1.25) == pytest.approx(5.416121968, rel=1e-9)
    assert threshold_distance(r, 6, 1.25, 1.5) == pytest.approx(8.124182952, rel=1e-9)


def test_centre_displacement_shrinking_case():
    # r = 0.08^(1/9) = 0.755302826, N = 9: r^9 - 1 = -0.92, r - 1 = -0.244697174
    # d_C = 1/4 * 1.755302826 * 3.759747 * 2.5 = 4.1246865;  d_thr = 1.5 d_C = 6.1870297
    r = 0.08 ** (1 / 9)
    assert centre_displacement(r, 9, 2.5) == pytest.approx(4.124686480, rel=1e-9)
    assert threshold_distance(r, 9, 2.5) == pytest.approx(6.187029720, rel=1e-9)


def test_centre_displacement_is_the_sum_of_half_steps():
    # eq. (7) is sum_{j<N} (L_j + L_{j+1}) / 4 with L_j = r^j L: check it term by term
    for r, n, L in [(2 ** (1 / 6), 6, 1.25), (0.08 ** (1 / 9), 9, 2.5), (1.1, 3, 0.7)]:
        steps = sum(0.25 * (L * r ** j + L * r ** (j + 1)) for j in range(n))
        assert centre_displacement(r, n, L) == pytest.approx(steps, rel=1e-12)


def test_centre_displacement_limit_r_to_one_is_n_l_over_2():
    # r -> 1: (r^N - 1)/(r - 1) -> N, so d_C -> 1/4 * 2 * N * L = N L / 2 = 6 * 1.25 / 2
    assert centre_displacement(1.0, 6, 1.25) == pytest.approx(3.75, rel=1e-15)
    assert threshold_distance(1.0, 6, 1.25, 1.5) == pytest.approx(5.625, rel=1e-15)
    # continuous on both sides of the limit
    for r in (1 - 1e-9, 1 + 1e-9, 1 - 1e-6, 1 + 1e-6):
        assert centre_displacement(r, 6, 1.25) == pytest.approx(3.75, rel=1e-5)


def test_schedule_uses_eq6_and_eq7():
    seg = schedule(2.5, 1.25, 1.25)
    assert seg.n_step == 6 and seg.r == pytest.approx(2 ** (1 / 6), rel=1e-12)
    assert seg.d_thr == pytest.approx(8.124182952, rel=1e-9)
    assert seg.r_adjust == 1.0


# ---------------------------------------------------------------- Algorithm 4
def test_far_from_stopover_keeps_tracking_previous_desired_length():
    seg = schedule(2.5, 1.25, 1.25)
    assert next_nominal_length(1.25, FAR, seg) == 1.25
    # exactly at d_thr is still "far" (line 4: Distance >= d_thr)
    at_thr = np.array([seg.d_thr, 0.0])
    assert next_nominal_length(1.25, at_thr, seg) == 1.25


def test_far_case_adjusts_toward_previous_desired_length():
    # segment starts at L = 1.0 but L̂_des,i-1 = 1.25: Adjust with r = 1.25^(1/6) = 1.037890
    seg = schedule(2.5, 1.25, 1.0)
    assert seg.r_adjust == pytest.approx(1.25 ** (1 / 6), rel=1e-12)
    assert next_nominal_length(1.0, FAR, seg) == pytest.approx(1.0378908, rel=1e-6)
    # stops exactly on L̂_des,i-1 instead of overshooting it
    assert next_nominal_length(1.24, FAR, seg) == 1.25
    assert next_nominal_length(1.25, FAR, seg) == 1.25


def test_adjust_when_previous_segment_did_not_reach_its_length():
    # previous segment wanted 0.5 m but the truss arrived at S_i-1 still 1.0 m long; the next
    # segment (toward L̂_des,i = 2.5) first finishes the shrink to 0.5 in ratio steps
    # r = 0.5^(1/6) = 0.890899 while it is far from S_i, then holds 0.5
    seg = schedule(2.5, 0.5, 1.0)
    assert seg.r_adjust == pytest.approx(0.5 ** (1 / 6), rel=1e-12)
    lengths = [1.0]
    for _ in range(8):
        lengths.append(next_nominal_length(lengths[-1], FAR, seg))
    assert lengths[1] == pytest.approx(0.8908987, rel=1e-6)
    assert all(b <= a for a, b in zip(lengths, lengths[1:], strict=False))
    assert lengths[6] == pytest.approx(0.5, rel=1e-12)   # six steps of 0.5^(1/6)
    assert lengths[-1] == 0.5 and lengths[-2] == 0.5     # then exactly tracks 0.5


def test_near_stopover_multiplies_by_r():
    seg = schedule(2.5, 1.25, 1.25)
    # 1.25 * 2^(1/6) = 1.403077560
    assert next_nominal_length(1.25, NEAR, seg) == pytest.approx(1.40307756, rel=1e-8)
    shrink = schedule(0.2, 2.5, 2.5)
    # 2.5 * 0.08^(1/9) = 1.888257065
    assert next_nominal_length(2.5, NEAR, shrink) == pytest.approx(1.888257065, rel=1e-8)


def test_near_stopover_reaches_target_in_n_steps_then_tracks_it():
    seg = schedule(2.5, 1.25, 1.25)
    lengths = [1.25]
    for _ in range(9):
        lengths.append(next_nominal_length(lengths[-1], NEAR, seg))
    for k in range(6):
        assert lengths[k] == pytest.approx(1.25 * 2 ** (k / 6), rel=1e-9)
    assert lengths[6] == pytest.approx(2.5, rel=1e-12)
    assert lengths[7:] == [2.5, 2.5, 2.5]


def test_near_stopover_clamps_at_target_instead_of_overshooting():
    seg = schedule(2.5, 1.25, 1.25)
    # 2.4 * 1.1225 = 2.694 would overshoot 2.5
    assert next_nominal_length(2.4, NEAR, seg) == 2.5
    shrink = schedule(0.2, 2.5, 2.5)
    # 0.25 * 0.7553 = 0.189 would undershoot 0.2
    assert next_nominal_length(0.25, NEAR, shrink) == pytest.approx(0.2, rel=1e-12)


def test_after_reaching_target_tracks_it():
    seg = schedule(2.5, 1.25, 1.25)
    assert next_nominal_length(2.5, NEAR, seg) == 2.5
    # overshot (grown past 2.5 by an earlier state): tracks L̂_des,i back, one band step
    assert next_nominal_length(2.6, NEAR, seg) == 2.5
    shrink = schedule(0.5, 2.5, 2.5)
    assert next_nominal_length(0.5, NEAR, shrink) == pytest.approx(0.5, rel=1e-12)
    assert next_nominal_length(0.45, NEAR, shrink) == pytest.approx(0.5, rel=1e-12)


def test_equal_lengths_segment_holds_the_length_everywhere():
    seg = schedule(1.25, 1.25, 1.25)
    assert next_nominal_length(1.25, NEAR, seg) == 1.25
    assert next_nominal_length(1.25, FAR, seg) == 1.25


length_st = st.floats(0.1, 5.0)
coords = st.floats(-30.0, 30.0)


@settings(max_examples=500, deadline=None)
@given(l_pre=length_st, l_des_i=length_st, l_des_prev=length_st, l_initial=length_st,
       cx=coords, cy=coords, sx=coords, sy=coords)
def test_every_step_ratio_is_strictly_inside_the_band(l_pre, l_des_i, l_des_prev, l_initial,
                                                      cx, cy, sx, sy):
    seg = schedule(l_des_i, l_des_prev, l_initial, (sx, sy), l_min=0.1, l_max=5.0)
    new = next_nominal_length(l_pre, np.array([cx, cy]), seg)
    assert math.isfinite(new)
    ratio = new / l_pre
    assert BAND[0] < ratio < BAND[1]
    # a length inside [L̂_min, L̂_max] stays inside
    assert 0.1 - 1e-12 <= new <= 5.0 + 1e-12


@settings(max_examples=200, deadline=None)
@given(l_des_i=st.floats(0.2, 2.5), l_des_prev=st.floats(0.2, 2.5))
def test_approach_to_stopover_converges_to_its_length(l_des_i, l_des_prev):
    # walking toward S_i from far away, L̂ goes from L̂_des,i-1 to L̂_des,i exactly, each
    # step inside the band, in at most N_step steps after entering d_thr
    seg = schedule(l_des_i, l_des_prev, l_des_prev)
    L = l_des_prev
    assert next_nominal_length(L, FAR, seg) == pytest.approx(l_des_prev, rel=1e-12)
    for _ in range(seg.n_step):
        new = next_nominal_length(L, NEAR, seg)
        assert BAND[0] < new / L < BAND[1]
        L = new
    assert L == pytest.approx(l_des_i, rel=1e-9)
