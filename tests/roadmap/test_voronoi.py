"""VoronoiPath (Algorithm 1 line 1): the rough trajectory on the pruned Voronoi graph."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from plan_checks import make_sealed_goal, make_wall_with_gap
from wallclock import cpu_s

from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.roadmap.voronoi import NoRoadmapPath, resample_path, voronoi_path
from prtv_bench.workspace.loader import workspace_from_spec

P = PlannerParams()
NEED_WIDTH = 2 * P.min_nominal_length_m / (P.alpha * math.sqrt(3))   # 0.4619 m


def path_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def assert_path_clear(path: np.ndarray, workspace) -> None:
    """Every segment of the path is obstacle-free (shapely, exact geometry)."""
    assert np.array_equal(path[0], workspace.start) and np.array_equal(path[-1], workspace.goal)
    for a, b in zip(path[:-1], path[1:], strict=True):
        seg = shapely.LineString([a, b])
        for ob in workspace.obstacles:
            assert not seg.intersects(ob.geometry()), f"segment {a}->{b} crosses {ob}"


def test_path_goes_around_a_big_obstacle(big_obstacle_world):
    ws = big_obstacle_world
    rm = voronoi_path(ws, P)
    assert_path_clear(rm.path, ws)
    # the straight line is blocked: the path swings more than the radius (4 m) off y = 10
    assert np.abs(rm.path[:, 1] - 10.0).max() > 4.0
    assert path_length(rm.path) > 16.0
    # and it is still a shortest-path-like detour, not a tour of the world
    assert path_length(rm.path) < 2 * 16.0
    # every path point has clearance
    samples, _ = resample_path(rm.path, 0.1)
    circle = shapely.Point(10, 10)
    assert min(circle.distance(shapely.Point(p)) for p in samples) > 4.0


def test_path_threads_a_few_circles(few_circles_world):
    rm = voronoi_path(few_circles_world, P)
    assert_path_clear(rm.path, few_circles_world)


def test_path_in_a_corridor_of_rectangles(corridor_world):
    rm = voronoi_path(corridor_world, P)
    assert_path_clear(rm.path, corridor_world)
    assert path_length(rm.path) > math.dist(corridor_world.start, corridor_world.goal)


def test_ws1_like_paths_are_clear(ws1_like):
    for condition in range(3):
        ws = ws1_like(condition)
        rm = voronoi_path(ws, P)
        assert_path_clear(rm.path, ws)


def test_empty_world_uses_the_direct_edge(empty_world):
    rm = voronoi_path(empty_world, P)
    assert np.array_equal(rm.path[0], empty_world.start)
    assert np.array_equal(rm.path[-1], empty_world.goal)
    assert path_length(rm.path) == pytest.approx(math.dist(empty_world.start,
                                                          empty_world.goal), rel=1e-12)


def test_sealed_goal_raises_no_roadmap_path_quickly():
    ws = make_sealed_goal()
    t0 = cpu_s()                      # work, not wall time (tests/README.md): ~0.015 s
    with pytest.raises(NoRoadmapPath, match="no roadmap path"):
        voronoi_path(ws, P)
    assert cpu_s() - t0 < 1.0


@pytest.mark.parametrize("planner", ["prt-v", "prt-stopover"])
def test_sealed_goal_run_fails_with_no_roadmap_path(planner):
    """Without the reachability check the roadmap itself finds no way."""
    ws = make_sealed_goal()
    t0 = cpu_s()                      # work, not wall time: ~0.015 s, no search at all
    params = P.replace(check_reachability=False)
    plan = run_planner(ws, planner, params, np.random.default_rng(0), seed=0, time_limit_s=30)
    assert cpu_s() - t0 < 1.0
    assert plan.status == "failed"
    assert plan.reason == "no roadmap path"
    assert plan.success is False and plan.polygons == []
    assert plan.to_dict()["success"] is False


# ---------------------------------------------------------------- prune_narrow
def crosses_gap(path: np.ndarray, gap_width: float) -> bool:
    gap = shapely.box(9.0, 10.0 - gap_width / 2, 11.0, 10.0 + gap_width / 2)
    return shapely.LineString(path).intersects(gap)


def test_prune_narrow_drops_a_gap_too_narrow_for_l_min():
    # a 0.30 m gap: clearance 0.15 m < L̂_min / (α√3) = 0.2309 m (width 0.4619 m)
    ws = make_wall_with_gap(0.30)
    assert 0.30 < NEED_WIDTH
    pruned = voronoi_path(ws, P)
    assert_path_clear(pruned.path, ws)
    assert not crosses_gap(pruned.path, 0.30)
    assert pruned.path[:, 1].max() > 17.0                  # detour over the wall's top
    # the dropped edges are reported (for the plot)
    assert len(pruned.removed_edges) > 0


def test_prune_narrow_off_keeps_the_narrow_gap():
    ws = make_wall_with_gap(0.30)
    literal = voronoi_path(ws, P.replace(prune_narrow=False))
    assert_path_clear(literal.path, ws)
    assert crosses_gap(literal.path, 0.30)
    assert literal.path[:, 1].max() < 12.0


def test_prune_narrow_threshold_scales_with_l_min():
    # L̂_min = 0.05 m needs only 0.115 m of width: the 0.30 m gap is usable again
    ws = make_wall_with_gap(0.30)
    small = voronoi_path(ws, P.replace(min_nominal_length_m=0.05))
    assert crosses_gap(small.path, 0.30)


def test_prune_narrow_keeps_a_wide_enough_gap():
    ws = make_wall_with_gap(0.80)
    rm = voronoi_path(ws, P)
    assert_path_clear(rm.path, ws)
    assert crosses_gap(rm.path, 0.80)


def test_prune_narrow_seals_a_world_whose_only_gap_is_too_narrow():
    # the wall reaches the top: the narrow gap is the only way, and pruning removes it
    ws = make_wall_with_gap(0.30, wall_top=20.0)
    with pytest.raises(NoRoadmapPath):
        voronoi_path(ws, P)
    assert crosses_gap(voronoi_path(ws, P.replace(prune_narrow=False)).path, 0.3)


def test_resample_path_spacing_and_travel_distance():
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    pts, delta = resample_path(path, 0.25)
    assert delta[0] == 0.0 and delta[-1] == pytest.approx(7.0)
    assert np.allclose(np.diff(delta), 0.25)
    assert np.array_equal(pts[0], path[0]) and np.allclose(pts[-1], path[-1])
    assert np.allclose(pts[12], [3.0, 0.0])               # δ = 3 is the corner


def test_a_world_too_large_for_the_roadmap_says_so_in_the_reason():
    """A 100 km empty world: the border alone needs 400,000 reference points; the plan
    said only "no roadmap path"."""
    ws = workspace_from_spec({"name": "huge", "bounds": {"x": [0, 1e5], "y": [0, 1e5]},
                              "start": [10, 10], "goal": [99990, 99990], "obstacles": []},
                             source="test")
    plan = run_planner(ws, "prt-v", P, np.random.default_rng(0), seed=0, time_limit_s=30)
    assert plan.status == "failed"
    assert plan.reason.startswith("no roadmap path: workspace too detailed for the roadmap "
                                  "(over 400,000 reference points"), plan.reason
