"""The planner's guarantees with ``executable_steps``: where a distorted foot may go, the
rolling footprint, the derived size limits, and the paper-literal switch."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.params import PlannerParams
from prtv_bench.search.polygons import CollisionChecker, distort_foot
from prtv_bench.search.prtv import executable_limits
from prtv_bench.workspace import Bounds, Circle, Workspace

coord = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(obj=st.tuples(coord, coord), angle=st.floats(0, 2 * math.pi),
       margin=st.floats(0.01, 1.0), inward=st.floats(0.0, 1.0))
def test_distorted_foot_is_the_closest_point_of_the_allowed_region(obj, angle, margin,
                                                                     inward):
    apex = np.array([0.3, -0.2])
    out = np.array([math.cos(angle), math.sin(angle)])
    objective = np.asarray(obj, dtype=float)
    foot = distort_foot(apex, objective, margin, out, inward * margin)
    depth = (foot - apex) @ out
    assert np.linalg.norm(foot - apex) <= margin + 1e-9         # in the disc
    assert depth <= 1e-9                                        # never outward
    assert depth >= -inward * margin - 1e-9                     # at most the inward limit
    # no sampled point of the region is closer to the objective
    r = np.sqrt(np.linspace(0, 1, 40))[:, None] * margin
    phi = np.linspace(0, 2 * math.pi, 90)[None, :]
    pts = apex + np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1).reshape(-1, 2)
    d = (pts - apex) @ out
    ok = pts[(d <= 0) & (d >= -inward * margin)]
    if len(ok):
        best = np.linalg.norm(ok - objective, axis=1).min()
        assert np.linalg.norm(foot - objective) <= best + 1e-9


def test_without_the_outward_normal_the_paper_disc_is_used():
    apex = np.zeros(2)
    foot = distort_foot(apex, np.array([10.0, 0.0]), 0.5)
    np.testing.assert_allclose(foot, [0.5, 0.0])
    foot = distort_foot(apex, np.array([10.0, 0.0]), 0.5, np.array([1.0, 0.0]), 0.1)
    np.testing.assert_allclose(foot, [0.0, 0.0])                # outward is refused


def test_rolling_footprint_covers_the_hull_of_parent_and_child():
    parent = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, -0.866]])
    child = np.array([[0.0, 0.0], [1.0, 0.0], [1.6, 0.5]])     # a foot far to the side
    # a pebble in the notch between the two triangles: 0.146 m from both, so clear of
    # each triangle grown by 0.1 m, but inside their hull
    hull_gap = Circle(center=(1.1, -0.12), radius_m=0.02)
    ws = Workspace(name="pebble", bounds=Bounds(-5, 5, -5, 5), start=(0.5, -0.3),
                   goal=(0.5, 0.3), obstacles=(hull_gap,))
    plain = CollisionChecker(ws, 0.1)
    rolling = CollisionChecker(ws, 0.1, rolling_footprint=True)
    assert plain.free(child, 1.0, parent, 1.0)
    assert not rolling.free(child, 1.0, parent, 1.0)


def test_executable_limits_narrow_the_band_and_cap_the_size():
    limits, eff = executable_limits(PlannerParams())
    assert limits is not None
    lo, hi = eff.ratio_band
    assert 0.75 <= lo < 1.0 < hi <= 1.25 and (lo, hi) != (0.75, 1.25)
    assert eff.max_nominal_length_m <= 2.5
    assert eff.max_nominal_length_m == min(2.5, limits.max_nominal_length_m)
    none, same = executable_limits(PlannerParams(executable_steps=False))
    assert none is None and same == PlannerParams(executable_steps=False)


def test_paper_literal_switch_gives_the_papers_sizes():
    from plan_checks import SHIPPED_WORKSPACES

    from prtv_bench.planners import run_planner
    from prtv_bench.workspace.loader import load_workspace

    ws = load_workspace(SHIPPED_WORKSPACES / "ws2_zigzag.yaml")
    paper = run_planner(ws, "prt-v", PlannerParams(executable_steps=False),
                        np.random.default_rng(1), seed=1)
    ours = run_planner(ws, "prt-v", PlannerParams(), np.random.default_rng(1), seed=1)
    assert paper.success and ours.success
    lengths = np.array([p.nominal_length_m for p in paper.polygons])
    ratios = lengths[1:] / lengths[:-1]
    assert lengths.max() == 2.5 and ratios.max() > 1.15      # the paper's ×1.25 growth
    ours_l = np.array([p.nominal_length_m for p in ours.polygons])
    assert ours_l.max() < 2.5 and (ours_l[1:] / ours_l[:-1]).max() <= 1.15 * 1.01
