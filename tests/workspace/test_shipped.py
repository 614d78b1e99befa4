"""The shipped workspaces match the paper (Sec. IV), and their passages are forced.

"Forced" is proved with shapely on the free space (bounds minus the obstacles, each grown
by a radius): with a thin growth start and goal are connected, with the passage filled in
they are not (every route goes through it); with a growth just below half the passage width
they stay connected, just above it they are cut (that is the width).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from prtv_bench.workspace import Circle, PolygonObstacle, Rectangle
from prtv_bench.workspace.loader import load_workspace

from .helpers import SHIPPED, WORKSPACES, WS1, WS2, WS3, connected, free_space

# the ws2 passage centreline (see the comment block of ws2_zigzag.yaml)
ZIGZAG = [(15.5, 10.0), (20.0, 16.0), (14.0, 24.0), (18.5, 30.0)]
# the ws3 gaps: (x range, wall y range)
GAP1 = shapely.box(9.5, 14.0, 10.5, 16.0)
GAP2 = shapely.box(29.5, 24.0, 30.5, 26.0)


def eq5(d_min: float) -> float:
    return min(0.5 * math.sqrt(3) * d_min, 2.5)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_paper_limits_start_and_goal(path):
    ws = load_workspace(path)
    assert ws.name == path.stem
    assert (ws.bounds.x_min, ws.bounds.x_max, ws.bounds.y_min, ws.bounds.y_max) == (0, 40, 0, 40)
    assert ws.start == (2.0, 1.0) and ws.goal == (36.0, 38.0)
    assert connected(ws, 0.05)
    assert path.read_text().startswith("# Workspace ")  # the comment block saying how


def test_every_yaml_under_workspaces_loads():
    paths = sorted(WORKSPACES.rglob("*.yaml"))
    assert len(paths) >= 3
    for path in paths:
        load_workspace(path)


# ------------------------------------------------------------------ workspace 1
def test_ws1_is_forty_random_circles_of_the_paper():
    for c in range(20):
        ws = load_workspace(WS1, condition=c)
        assert ws.condition == c and len(ws.obstacles) == 40
        centers = np.array([o.center for o in ws.obstacles])
        radii = np.array([o.radius_m for o in ws.obstacles])
        assert all(isinstance(o, Circle) for o in ws.obstacles)
        assert (centers[:, 0] >= 0).all() and (centers[:, 0] <= 40).all()
        assert (centers[:, 1] >= 15).all() and (centers[:, 1] <= 25).all()
        assert (radii >= 0.8).all() and (radii <= 2.0).all()


# ------------------------------------------------------------------ workspace 2
def test_ws2_is_two_large_obstacles():
    ws = load_workspace(WS2)
    assert len(ws.obstacles) == 2
    assert all(isinstance(o, PolygonObstacle) for o in ws.obstacles)
    assert all(g.area > 300 for g in ws.geometries)


def test_ws2_zigzag_passage_must_be_taken():
    ws = load_workspace(WS2)
    line = shapely.LineString([(15.5 - 1.5, 8.0), *ZIGZAG, (18.5 + 1.5, 32.0)])
    assert connected(ws, 0.05)
    assert not connected(ws, 0.05, fill=line.buffer(1.2))


@pytest.mark.parametrize(("grow", "open_"), [(0.9, True), (1.05, False),
                                             (0.98, True), (1.02, False)])
def test_ws2_passage_is_2m_wide(grow, open_):
    assert connected(load_workspace(WS2), grow) is open_


def test_ws2_passage_is_three_long_straight_legs_2m_wide():
    ws = load_workspace(WS2)
    legs = list(zip(ZIGZAG[:-1], ZIGZAG[1:], strict=True))
    assert [math.dist(a, b) for a, b in legs] == [7.5, 10.0, 7.5]
    for a, b in legs:
        t = np.linspace(0.15, 0.85, 30)[:, None]
        pts = np.asarray(a) + t * (np.asarray(b) - np.asarray(a))
        # every centreline point is 1 m from both walls: a straight 2 m wide leg
        assert np.allclose(ws.distance_to_obstacles(pts), 1.0, atol=1e-9)
    band = shapely.box(0, 10, 40, 30)
    corridor = band.difference(shapely.union_all(ws.geometries))
    assert corridor.geom_type == "Polygon"
    assert corridor.area == pytest.approx(2.0 * 25.0)  # 25 m long, 2 m wide
    assert eq5(1.0) == pytest.approx(0.866, abs=1e-3)


# ------------------------------------------------------------------ workspace 3
def test_ws3_is_two_walls_with_one_gap_each():
    ws = load_workspace(WS3)
    assert len(ws.obstacles) == 4 and all(isinstance(o, Rectangle) for o in ws.obstacles)
    free = free_space(ws, 0.0)
    assert not free.intersection(GAP1).is_empty and GAP1.within(free.buffer(1e-9))
    assert GAP2.within(free.buffer(1e-9))


@pytest.mark.parametrize("gap", [GAP1, GAP2], ids=["passage1", "passage2"])
def test_ws3_both_passages_must_be_taken(gap):
    ws = load_workspace(WS3)
    assert connected(ws, 0.05)
    assert not connected(ws, 0.05, fill=gap.buffer(0.2))


@pytest.mark.parametrize(("grow", "open_"), [(0.4, True), (0.55, False),
                                             (0.48, True), (0.52, False)])
def test_ws3_passages_are_1m_wide(grow, open_):
    assert connected(load_workspace(WS3), grow) is open_


def test_ws3_passages_are_20m_apart_in_x_and_10m_in_y():
    ws = load_workspace(WS3)
    free = free_space(ws, 0.0)
    centres = []
    for y in (15.0, 25.0):
        cut = free.intersection(shapely.LineString([(0, y), (40, y)]))
        assert cut.geom_type == "LineString" and cut.length == pytest.approx(1.0)
        centres.append((cut.centroid.x, y))
    (x1, y1), (x2, y2) = centres
    assert (x2 - x1, y2 - y1) == pytest.approx((20.0, 10.0))
    d = ws.distance_to_obstacles(np.array(centres))
    assert d == pytest.approx([0.5, 0.5])
    assert eq5(0.5) == pytest.approx(0.433, abs=1e-3)
