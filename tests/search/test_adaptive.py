"""prt-va: the size profile, the guide targets, and the worlds it was built for."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from plan_checks import assert_valid_plan

from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.search.adaptive import guide_targets, size_profile
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace

P = PlannerParams()


def pocket_world(gap: float = 0.6, goal=(17.0, 17.0)) -> Workspace:
    """The start in a 3.5 m walled pocket whose only exit is one gap in its east wall."""
    t, x0, y0, x1, y1 = 0.2, 1.0, 1.0, 4.5, 4.5
    mid = 2.75
    walls = (Rectangle((x0 - t, y0 - t), (x1 + t, y0)), Rectangle((x0 - t, y1), (x1 + t, y1 + t)),
             Rectangle((x0 - t, y0), (x0, y1)), Rectangle((x1, y0), (x1 + t, mid - gap / 2)),
             Rectangle((x1, mid + gap / 2), (x1 + t, y1)))
    return Workspace(name=f"pocket{gap}", bounds=Bounds(0, 20, 0, 20), start=(mid, mid),
                     goal=goal, obstacles=walls)


def pebble_pair() -> tuple[Workspace, Workspace]:
    far = (Circle((12.0, 14.0), 1.0), Circle((6.0, 15.0), 0.8))
    base = dict(bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0), goal=(18.0, 18.0))
    return (Workspace(name="open", obstacles=far, **base),
            Workspace(name="pebble", obstacles=(*far, Circle((2.5, 2.5), 0.25)), **base))


# ------------------------------------------------------------------ the profile
@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.05, 5.0), min_size=3, max_size=80))
def test_the_profile_never_exceeds_eq5_and_changes_no_faster_than_steps_can(d_min):
    d = np.array(d_min)
    delta = 0.25 * np.arange(len(d))
    samples = np.column_stack([delta, np.zeros_like(delta)])
    prof = size_profile(samples, delta, d, P)
    assert (prof.length_m <= prof.raw_m + 1e-12).all()
    assert (prof.length_m >= P.min_nominal_length_m - 1e-12).all()
    lo, hi = P.ratio_band
    a = P.va_step_advance_ratio
    for i in range(len(d) - 1):
        grow = prof.length_m[i + 1] / prof.length_m[i]
        assert grow <= math.exp(math.log(hi) * 0.25 / (a * prof.length_m[i])) * (1 + 1e-9)
        shrink = prof.length_m[i] / prof.length_m[i + 1]
        assert shrink <= math.exp(math.log(1 / lo) * 0.25 / (a * prof.length_m[i + 1])) \
            * (1 + 1e-9)


def test_the_profile_shrinks_before_a_bottleneck_and_regrows_after_it():
    delta = 0.25 * np.arange(200)
    d = np.full(200, 3.0)
    d[100] = 0.3                                   # one tight spot half-way
    samples = np.column_stack([delta, np.zeros_like(delta)])
    prof = size_profile(samples, delta, d, P).length_m
    assert prof[100] == pytest.approx(max(P.alpha * math.sqrt(3) * 0.3, P.min_nominal_length_m))
    assert prof[96] < prof[0]                      # already smaller a metre before it
    assert prof[110] > 2 * prof[100]               # and larger again 2.5 m after it
    assert prof[-1] == pytest.approx(P.max_nominal_length_m)


def test_guides_sit_at_turns_and_are_never_far_apart():
    # an L-shaped path: 10 m east, then 10 m north
    leg = np.linspace(0, 10, 41)
    samples = np.vstack([np.column_stack([leg, 0 * leg]),
                         np.column_stack([0 * leg[1:] + 10, leg[1:]])])
    delta = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(samples, axis=0), axis=1))])
    prof = size_profile(samples, delta, np.full(len(delta), 0.6), P)
    guides = guide_targets(prof, P)
    corner = 40
    assert np.min(np.abs(guides - corner)) <= 1
    gaps = np.diff(np.concatenate([[0.0], delta[guides], [delta[-1]]]))
    assert gaps.max() <= P.va_guide_spacing_ratio * prof.length_m.max() + 0.25 + 1e-9


# ------------------------------------------------------------------ the worlds
def test_a_pocket_start_is_left_by_prt_va_and_by_prt_v_after_restarting_smaller():
    ws = pocket_world(0.6)
    for planner in ("prt-va", "prt-v"):
        plan = run_planner(ws, planner, P, np.random.default_rng(0), seed=0, time_limit_s=60)
        assert plan.status == "solved", (planner, plan.reason)
        assert_valid_plan(plan, ws, P)


def test_prt_v_reports_a_start_it_cannot_leave_instead_of_spinning():
    """An exit too narrow for the smallest truss, with the roadmap kept through it: PRT-V
    restarts smaller and then fails with a reason that says so."""
    ws = pocket_world(0.12, goal=(8.0, 2.75))
    params = P.replace(prune_narrow=False, max_iterations_per_length=20.0)
    plan = run_planner(ws, "prt-v", params, np.random.default_rng(0), seed=0, time_limit_s=120)
    assert plan.status == "failed"
    assert plan.reason.startswith("no way out of the start")
    assert "0.20" in plan.reason                     # the sizes it tried, down to L̂_min
    paper = params.replace(first_segment_restarts=False, max_total_iterations=30000)
    plan = run_planner(ws, "prt-v", paper, np.random.default_rng(0), seed=0, time_limit_s=120)
    assert plan.reason == "iteration budget"          # the paper's loop, one switch away


def test_a_pebble_near_the_start_costs_prt_va_at_most_a_fifth_more_steps():
    open_ws, pebble_ws = pebble_pair()
    steps = {}
    for ws in (open_ws, pebble_ws):
        runs = [run_planner(ws, "prt-va", P, np.random.default_rng([s]), seed=s)
                for s in range(3)]
        assert all(r.success for r in runs)
        steps[ws.name] = float(np.median([r.steps for r in runs]))
    assert steps["pebble"] <= 1.2 * steps["open"]


def test_prt_va_plans_are_valid_and_reproducible(few_circles_world):
    a = run_planner(few_circles_world, "prt-va", P, np.random.default_rng(5), seed=5)
    b = run_planner(few_circles_world, "prt-va", P, np.random.default_rng(5), seed=5)
    assert_valid_plan(a, few_circles_world, P)
    assert [p.feet.tolist() for p in a.polygons] == [p.feet.tolist() for p in b.polygons]


def test_paper_planners_ignore_the_prt_va_parameters(few_circles_world):
    odd = P.replace(va_guide_spacing_ratio=0.7, va_step_advance_ratio=3.0,
                    va_in_place_steps=False, va_sampling_margin_ratio=0.0)
    for planner in ("prt", "prt-v"):
        a = run_planner(few_circles_world, planner, P, np.random.default_rng(1), seed=1)
        b = run_planner(few_circles_world, planner, odd, np.random.default_rng(1), seed=1)
        assert [p.feet.tolist() for p in a.polygons] == [p.feet.tolist() for p in b.polygons]
