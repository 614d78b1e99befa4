"""The ``family`` generator: the hard worlds of ``workspaces/hard/`` (docs/formats.md §1).

For every family and conditions 0..11: the file loads, one condition is one exact world,
conditions differ, start and goal are free with room for the initial triangle, every
obstacle is inside the bounds, and start and goal are joined by free space >= 0.35 m wide
(``sealed_goal``: never). Plus what each family says about itself, hypothesis over
conditions and over other bounds/start/goal, and the schema's one-line errors.
"""

from __future__ import annotations

import functools
import math
import typing

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prtv_bench.errors import WorkspaceError
from prtv_bench.workspace import Circle, PolygonObstacle, Rectangle, Workspace
from prtv_bench.workspace import families as fam
from prtv_bench.workspace.generators import rng_for
from prtv_bench.workspace.loader import load_workspace, workspace_from_spec
from prtv_bench.workspace.schema import FamilyName

from .helpers import WORKSPACES, connected, load_text

HARD = WORKSPACES / "hard"
FAMILIES = typing.get_args(FamilyName)
CONDITIONS = range(12)
#: the robot needs a corridor this wide: obstacles grown by half of it must leave a way
WIDTH = 0.35
GROW = 0.17  # < WIDTH / 2: the buffered polygons are inscribed, a hair smaller than exact
#: circumradius of the 1.25 m initial triangle, plus the 0.1 m margin
TRIANGLE_CLEAR = 1.25 / math.sqrt(3) + 0.1


@functools.cache
def world(family: str, condition: int) -> Workspace:
    return load_workspace(HARD / f"{family}.yaml", condition=condition)


def test_one_file_per_family_and_every_name_is_registered():
    assert set(FAMILIES) == set(fam.FAMILIES)
    assert sorted(p.stem for p in HARD.glob("*.yaml")) == sorted(FAMILIES)
    seeds = set()
    for name in FAMILIES:
        text = (HARD / f"{name}.yaml").read_text()
        assert text.startswith("# ") and "--condition 3" in text
        assert "obstacles:" not in text
        ws = world(name, 0)
        assert ws.name == name and ws.condition == 0
        assert (ws.bounds.x_max - ws.bounds.x_min, ws.bounds.y_max - ws.bounds.y_min) == (20, 20)
        gen = yaml.safe_load(text)["generate"]
        assert set(gen) == {"type", "family", "seed"} and gen["family"] == name
        seeds.add(gen["seed"])
    assert len(seeds) == len(FAMILIES)


@pytest.mark.parametrize("name", FAMILIES)
def test_deterministic_and_conditions_differ(name):
    seen = set()
    for c in CONDITIONS:
        a = world(name, c)
        b = load_workspace(HARD / f"{name}.yaml", condition=c)
        assert a.obstacles == b.obstacles and a is not b
        assert a.obstacles
        seen.add(a.obstacles)
    assert len(seen) == len(CONDITIONS)


def test_draws_only_from_the_documented_stream():
    """The family function fed ``rng_for(seed, c)`` gives exactly the loaded obstacles, and
    the legacy global numpy state does not matter."""
    for name, seed in (("keyhole", 106), ("maze", 104), ("pebble", 107)):
        ws = world(name, 5)
        site = fam.Site(ws.bounds, ws.start, ws.goal)
        np.random.seed(3)  # noqa: NPY002 - the global state must not matter
        assert tuple(fam.build(name, rng_for(seed, 5), site)) == ws.obstacles
        assert load_workspace(HARD / f"{name}.yaml", condition=5).obstacles == ws.obstacles


def _clearance(ws: Workspace, p) -> float:
    return float(ws.distance_to_obstacles(np.array([p]))[0])


def _triangle_fits(ws: Workspace, p) -> bool:
    """A 1.25 m equilateral triangle centred at ``p``, grown by 0.1 m, hits no obstacle
    (in each of 12 orientations)."""
    for turn in np.linspace(0, 2 * math.pi / 3, 12, endpoint=False):
        ang = turn + np.arange(3) * 2 * math.pi / 3
        tri = shapely.Polygon(np.column_stack([np.cos(ang), np.sin(ang)]) * 1.25 / math.sqrt(3)
                              + np.asarray(p)).buffer(0.1)
        if any(tri.intersects(g) for g in ws.geometries):
            return False
    return True


@pytest.mark.parametrize("name", FAMILIES)
def test_start_and_goal_free_with_room_for_the_initial_triangle(name):
    for c in CONDITIONS:
        ws = world(name, c)
        assert ws.point_free(ws.start) and ws.point_free(ws.goal)
        assert _clearance(ws, ws.goal) >= fam.FREE_AROUND_M - 1e-9
        assert _triangle_fits(ws, ws.goal)
        if name == "pebble":
            assert _clearance(ws, ws.start) >= 0.25 - 1e-9
        else:
            assert _clearance(ws, ws.start) >= fam.FREE_AROUND_M - 1e-9
            assert _triangle_fits(ws, ws.start)


@pytest.mark.parametrize("name", FAMILIES)
def test_obstacles_inside_the_bounds(name):
    for c in CONDITIONS:
        ws = world(name, c)
        b = ws.bounds
        for o in ws.obstacles:
            if isinstance(o, Circle):
                x0, y0 = o.center[0] - o.radius_m, o.center[1] - o.radius_m
                x1, y1 = o.center[0] + o.radius_m, o.center[1] + o.radius_m
            else:
                x0, y0, x1, y1 = o.geometry().bounds
                assert o.geometry().is_valid and o.geometry().area > 0
            assert b.x_min - 1e-9 <= x0 and x1 <= b.x_max + 1e-9
            assert b.y_min - 1e-9 <= y0 and y1 <= b.y_max + 1e-9


@pytest.mark.parametrize("name", FAMILIES)
def test_connectivity(name):
    for c in CONDITIONS:
        ws = world(name, c)
        site = fam.Site(ws.bounds, ws.start, ws.goal)
        if name == "sealed_goal":
            # not even a point robot gets through: the walls themselves close the ring
            assert not connected(ws, 0.0)
            assert not fam.start_goal_connected(site, ws.obstacles, 0.0)
        else:
            assert connected(ws, GROW), f"{name} condition {c} is blocked"
            assert fam.start_goal_connected(site, ws.obstacles, WIDTH)


# ------------------------------------------------------------------ what each family says
def _polys(ws):
    return [o for o in ws.obstacles if isinstance(o, PolygonObstacle)]


@pytest.mark.parametrize("name", ["pocket_start", "pocket_goal"])
def test_pocket_has_one_exit_of_0_5_to_0_9_m(name):
    for c in CONDITIONS:
        ws = world(name, c)
        walls = _polys(ws)
        assert len(walls) == 5
        assert all(isinstance(o, Circle) for o in ws.obstacles[5:])
        assert 4 <= len(ws.obstacles) - 5 <= 8
        # the exit is the gap between the two pieces of the split side: the narrowest
        # space between walls (a piece's free end is >= exit + 0.2 m from the next side)
        widths = sorted(walls[i].geometry().distance(walls[j].geometry())
                        for i in range(5) for j in range(i + 1, 5))
        exit_w = [w for w in widths if w > 1e-9]
        assert 0.5 <= exit_w[0] <= 0.9 and exit_w[1] >= exit_w[0] + 0.2 - 1e-9
        pocket = shapely.MultiPolygon([w.geometry() for w in walls]).convex_hull
        inside = ws.start if name == "pocket_start" else ws.goal
        outside = ws.goal if name == "pocket_start" else ws.start
        assert pocket.contains(shapely.Point(inside))
        assert pocket.distance(shapely.Point(outside)) >= 1.0
        assert 2.2 + 2 * 0.15 <= pocket.length / 2 <= 2 * (3.4 + 2 * 0.25) + 1e-9
        # the exit is the only way: grown past half its width, the pocket is closed
        assert not connected(ws, exit_w[0] / 2 + 0.01)


def test_slalom_walls_and_openings():
    for c in CONDITIONS:
        ws = world("slalom", c)
        assert all(isinstance(o, Rectangle) for o in ws.obstacles)
        assert len(ws.obstacles) % 2 == 0 and 3 <= len(ws.obstacles) // 2 <= 5
        walls = [ws.obstacles[i:i + 2] for i in range(0, len(ws.obstacles), 2)]
        ends = []
        for a, b in walls:
            assert a.min[0] == b.min[0] and a.max[0] == b.max[0]     # across x = 2..18
            assert 0.2 <= a.max[0] - a.min[0] <= 0.3 + 1e-9
            assert a.min[1] == 0 and b.max[1] == 20                # full width
            assert 1.0 <= b.min[1] - a.max[1] <= 1.8 + 1e-9         # the opening
            ends.append(a.max[1] < 10)
            assert 3.2 <= a.min[0] and a.max[0] <= 16.8
        assert all(x != y for x, y in zip(ends, ends[1:], strict=False))         # alternating ends
        xs = [(a.min[0] + a.max[0]) / 2 for a, _ in walls]
        assert all(x1 - x0 >= 1.3 - 1e-9 for x0, x1 in zip(xs, xs[1:], strict=False))
        # every opening is needed: grown past its width, the slalom is closed
        assert not connected(ws, 0.91)


def test_maze_is_a_perfect_maze_of_2_5_to_3_5_m_cells():
    for c in CONDITIONS:
        ws = world("maze", c)
        assert all(isinstance(o, Rectangle) for o in ws.obstacles)
        thick = {round(min(o.max[0] - o.min[0], o.max[1] - o.min[1]), 12)
                 for o in ws.obstacles}
        assert len(thick) == 1 and 0.2 <= thick.pop() <= 0.3
        vertical = [(o.min[0] + o.max[0]) / 2 for o in ws.obstacles
                    if o.max[1] - o.min[1] > o.max[0] - o.min[0]]
        # every wall lies on a grid line of one cell size n in {6, 7, 8} cells per side
        fits = [n for n in (6, 7, 8)
                if all(abs(x * n / 20 - round(x * n / 20)) < 1e-9 for x in vertical)]
        assert len(fits) == 1 and 2.5 <= 20 / fits[0] <= 3.5
        free = ws.bounds.polygon.difference(shapely.union_all(list(ws.geometries)))
        # one piece without holes: every wall hangs on the boundary, the routes form a tree
        assert free.geom_type == "Polygon" and len(free.interiors) == 0


def test_forest_is_dense_with_gaps_of_half_a_metre_and_more():
    medians = []
    for c in CONDITIONS:
        ws = world("forest", c)
        assert all(isinstance(o, Circle) for o in ws.obstacles) and len(ws.obstacles) >= 90
        centers = np.array([o.center for o in ws.obstacles])
        radii = np.array([o.radius_m for o in ws.obstacles])
        assert radii.min() >= 0.2 and radii.max() <= 0.8
        gaps = np.linalg.norm(centers[:, None] - centers[None], axis=2) - radii[:, None] - radii
        np.fill_diagonal(gaps, np.inf)
        assert gaps.min() >= fam.MIN_GAP_M - 1e-9
        medians.append(np.median(gaps.min(axis=1)))
    assert 0.5 <= np.median(medians) <= 1.5


def test_keyhole_gap_is_0_35_to_0_7_m_and_forced():
    for c in CONDITIONS:
        ws = world("keyhole", c)
        a, b = ws.obstacles[:2]
        assert isinstance(a, Rectangle) and isinstance(b, Rectangle)
        assert a.min[1] == 0 and b.max[1] == 20 and a.min[0] == b.min[0]
        assert 9.0 - 0.15 <= a.min[0] and a.max[0] <= 11.0 + 0.15
        gap = b.min[1] - a.max[1]
        assert 0.35 <= gap <= 0.7
        assert 3 <= len(ws.obstacles) - 2 <= 6
        assert connected(ws, GROW)
        assert not connected(ws, gap / 2 + 0.005)


def test_pebble_is_the_smallest_obstacle_and_its_twin_is_open():
    for c in CONDITIONS:
        ws = world("pebble", c)
        assert all(isinstance(o, Circle) for o in ws.obstacles)
        pebble = min(ws.obstacles, key=lambda o: o.radius_m)
        assert pebble is ws.obstacles[0]
        assert 0.1 <= pebble.radius_m <= 0.25
        assert sorted(o.radius_m for o in ws.obstacles)[1] >= 0.5     # the only small one
        assert 0.5 <= math.dist(pebble.center, ws.start) <= 1.0
        assert 3 <= len(ws.obstacles) - 1 <= 6
        spec = ws.to_spec()
        spec["obstacles"] = [o.to_spec() for o in ws.obstacles if o is not pebble]
        twin = workspace_from_spec(spec, source="twin")
        assert len(twin.obstacles) == len(ws.obstacles) - 1
        assert _clearance(twin, twin.start) >= 3.0 - 1e-9
        assert connected(twin, GROW)


def test_sealed_goal_ring_is_3_to_5_m_across_and_closed():
    for c in CONDITIONS:
        ws = world("sealed_goal", c)
        walls = _polys(ws)
        assert len(walls) == len(ws.obstacles) and 6 <= len(walls) <= 9
        ring = shapely.union_all([w.geometry() for w in walls])
        hole = [shapely.Polygon(h) for h in ring.interiors]
        assert ring.geom_type == "Polygon" and len(hole) == 1
        assert hole[0].contains(shapely.Point(ws.goal))
        x0, y0, x1, y1 = ring.bounds
        assert 3.0 <= max(x1 - x0, y1 - y0) and min(x1 - x0, y1 - y0) <= 5.8
        assert _clearance(ws, ws.start) > 5


# ------------------------------------------------------------------ hypothesis
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(["keyhole", "pocket_start", "pocket_goal", "slalom", "pebble",
                             "sealed_goal"]),
       condition=st.integers(0, 2**63 - 1))
def test_every_condition_is_a_valid_world(name, condition):
    ws = load_workspace(HARD / f"{name}.yaml", condition=condition)
    assert ws.condition == condition
    assert ws.point_free(ws.start) and ws.point_free(ws.goal)
    assert _clearance(ws, ws.goal) >= fam.FREE_AROUND_M - 1e-9
    site = fam.Site(ws.bounds, ws.start, ws.goal)
    assert fam.start_goal_connected(site, ws.obstacles, WIDTH) == (name != "sealed_goal")
    assert load_workspace(HARD / f"{name}.yaml", condition=condition).obstacles == ws.obstacles


@st.composite
def sites(draw):
    x0 = draw(st.floats(-30, 30))
    y0 = draw(st.floats(-30, 30))
    w = draw(st.floats(3, 40))
    h = draw(st.floats(3, 40))
    start = [x0 + w * draw(st.floats(0, 1)), y0 + h * draw(st.floats(0, 1))]
    goal = [x0 + w * draw(st.floats(0, 1)), y0 + h * draw(st.floats(0, 1))]
    return {"bounds": {"x": [x0, x0 + w], "y": [y0, y0 + h]}, "start": start, "goal": goal}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(FAMILIES), site=sites(), condition=st.integers(0, 2**40))
def test_other_bounds_start_goal_load_or_say_why(name, site, condition):
    spec = {**site, "generate": {"type": "family", "family": name, "seed": 7}}
    try:
        ws = workspace_from_spec(spec, source="gen", condition=condition)
    except WorkspaceError as err:
        assert err.field == "generate" and err.reason.startswith(f"family {name}: ")
        assert "\n" not in str(err)
        return
    assert ws.point_free(ws.start) and ws.point_free(ws.goal)
    b = ws.bounds
    for g in ws.geometries:
        x0, y0, x1, y1 = g.bounds
        assert b.x_min - 1e-6 <= x0 and x1 <= b.x_max + 1e-6
        assert b.y_min - 1e-6 <= y0 and y1 <= b.y_max + 1e-6
    site_ = fam.Site(ws.bounds, ws.start, ws.goal)
    if name == "sealed_goal":
        assert not fam.start_goal_connected(site_, ws.obstacles, 0.0)
    elif not (name == "pebble" and _near_edge(ws)):
        assert fam.start_goal_connected(site_, ws.obstacles, WIDTH)


def _near_edge(ws: Workspace) -> bool:
    """A start within 0.35 m of the bounds edge may be squeezed by its own pebble; the
    family promises nothing about start positions the robot could not stand on anyway."""
    b, (x, y) = ws.bounds, ws.start
    return min(x - b.x_min, b.x_max - x, y - b.y_min, b.y_max - y) < WIDTH


# ------------------------------------------------------------------ file errors
HEAD = "bounds: {x: [0, 20], y: [0, 20]}\nstart: [2, 10]\ngoal: [18, 10]\n"

BAD = [
    ("{type: family, family: labyrinth, seed: 1}", "generate[0].family",
     "must be 'pocket_start', 'pocket_goal', 'slalom', 'maze', 'forest', 'keyhole', "
     "'pebble' or 'sealed_goal', got 'labyrinth' (a string)"),
    ("{type: family, family: maze, seed: 1, size: 3}", "generate[0].size",
     "unknown key (allowed: type, family, seed)"),
    ("{type: family, family: maze, seed: 1, count: 3}", "generate[0].count",
     "unknown key (allowed: type, family, seed)"),
    ("{type: family, seed: 1}", "generate[0].family", "missing required key"),
    ("{type: family, family: maze}", "generate[0].seed", "missing required key"),
    ("{type: family, family: maze, seed: -2}", "generate[0].seed", "must be >= 0"),
    ("{type: family, family: maze, seed: 1.5}", "generate[0].seed", "must be an integer"),
    ("{type: family, family: true, seed: 1}", "generate[0].family", "got true (a boolean)"),
    ("{type: familly, family: maze, seed: 1}", "generate[0].type",
     "unknown type 'familly' (expected one of: 'random_circles', 'family')"),
]


@pytest.mark.parametrize(("entry", "field", "reason"), BAD, ids=[f for _, f, _ in BAD])
def test_schema_errors_are_one_line_naming_the_field(write_ws, entry, field, reason):
    path = write_ws(HEAD + f"generate:\n  - {entry}\n")
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    err = info.value
    assert err.field == field and reason in err.reason, str(err)
    assert str(err) == f"{path}: {field}: {err.reason}" and "\n" not in str(err)


def test_family_under_obstacles_says_where_it_belongs():
    with pytest.raises(WorkspaceError) as info:
        load_text(HEAD + "obstacles:\n  - {type: family, family: maze, seed: 1}\n")
    assert info.value.field == "obstacles[0].type"
    assert "'family' belongs under 'generate:'" in info.value.reason


@pytest.mark.parametrize(("site", "needs"), [
    ("bounds: {x: [0, 20], y: [0, 20]}\nstart: [2, 10]\ngoal: [8, 10]\n",
     "family slalom: needs the start and the goal at least 10.2 m apart"),
    ("bounds: {x: [0, 200], y: [0, 20]}\nstart: [2, 10]\ngoal: [180, 10]\n",
     "family slalom: is designed for bounds of at most 100 m a side"),
])
def test_a_site_without_room_for_the_family_is_refused(site, needs):
    with pytest.raises(WorkspaceError) as info:
        load_text(site + "generate: {type: family, family: slalom, seed: 1}\n")
    assert info.value.field == "generate" and needs in info.value.reason


def test_family_combines_with_explicit_obstacles_and_random_circles():
    text = HEAD + ("obstacles:\n  - {type: circle, center: [10, 18], radius: 0.5}\n"
                   "generate:\n  - {type: family, family: keyhole, seed: 1}\n"
                   "  - {type: random_circles, count: 2, center_x: [3, 17], center_y: [1, 4],"
                   " radius: [0.2, 0.3], seed: 2}\n")
    ws = load_text(text, condition=4)
    alone = load_text(HEAD + "generate: {type: family, family: keyhole, seed: 1}\n",
                      condition=4).obstacles
    assert ws.obstacles[0] == Circle(center=(10.0, 18.0), radius_m=0.5)
    assert ws.obstacles[1:1 + len(alone)] == alone and len(ws.obstacles) == len(alone) + 3

