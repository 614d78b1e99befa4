"""The compiled per-instant checks give the numpy code's floats, and the numpy code takes over
where they are not compiled."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.locomotion import LocomotionParams, check_kernels, kernels, simulate_plan
from prtv_bench.locomotion import truss as T
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.workspace import Bounds, Circle, PolygonObstacle, Rectangle, Workspace

needs_numba = pytest.mark.skipif(kernels.backend() != "numba",
                                 reason="numba is not available (the numpy code is in use)")


@needs_numba
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.sampled_from([3, 4]),
       spread=st.sampled_from([1e-6, 1.0, 1e3]))
def test_the_compiled_support_margin_is_the_numpy_one_bit_for_bit(seed, k, spread):
    """x_C's margin in the hull of k contacts, repeated and collinear ones included."""
    rng = np.random.default_rng(seed)
    support = rng.normal(scale=spread, size=(300, k, 2))
    support[:20, 2] = support[:20, 0]                  # repeated and collinear contacts
    support[20:40, 2] = 0.5 * (support[20:40, 0] + support[20:40, 1])
    point = rng.normal(scale=spread, size=(300, 2))
    poses = rng.normal(scale=spread, size=(300, 6, 3))
    poses[:, :k, :2] = support                         # the contacts are nodes 1..k
    ground = np.zeros((300, 6), dtype=bool)
    ground[:, :k] = True
    compiled = check_kernels.ground_margin(point, poses, ground)
    assert compiled is not None
    assert np.array_equal(compiled, T.support_margin(point, support))


@needs_numba
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), spread=st.sampled_from([1e-6, 1.0, 1e3]))
def test_the_compiled_ground_margin_is_the_report_s_numpy_margin_bit_for_bit(seed, spread):
    """The report's stability margin gathers each instant's contacts itself in the compiled
    loop: the same floats as the numpy code, which sorts them out per contact count, for 0
    to 6 contacts (fewer than three: -inf)."""
    from prtv_bench.locomotion import checks

    rng = np.random.default_rng(seed)
    poses = rng.normal(scale=spread, size=(200, 6, 3))
    ground = rng.random((200, 6)) < rng.uniform(0.2, 0.9, (200, 1))
    ground[:5] = [True, True, True, False, False, False]
    ground[5:10] = [True, True, True, True, False, False]
    com = rng.normal(scale=spread, size=(200, 2))
    compiled = checks._stability(com, poses, ground)
    assert compiled is not None and np.isneginf(compiled[ground.sum(axis=1) < 3]).all()
    reference = _numpy_stability(checks, com, poses, ground)
    assert np.array_equal(compiled, reference)


def _numpy_stability(checks, com, poses, ground):
    saved = check_kernels._ground_margin
    check_kernels._ground_margin = None
    try:
        return checks._stability(com, poses, ground)
    finally:
        check_kernels._ground_margin = saved


@needs_numba
def test_the_compiled_circle_clearance_is_the_numpy_one_bit_for_bit(circle_field,
                                                                   monkeypatch):
    ws = circle_field
    rng = np.random.default_rng(3)
    poses = T.regular_octahedron(1.2)[None] + np.concatenate(
        [rng.uniform(-6, 6, (60, 1, 2)), rng.uniform(0, 0.3, (60, 1, 1))], axis=2)
    for horizon in (np.inf, 0.8):
        compiled = T.obstacle_clearance(poses, ws, horizon=horizon)
        monkeypatch.setattr(check_kernels, "_circles", None)      # the numpy code
        reference = T.obstacle_clearance(poses, ws, horizon=horizon)
        monkeypatch.undo()
        assert np.array_equal(compiled[0], reference[0])
        assert np.array_equal(compiled[1], reference[1])


def _star(rng, cx: float, cy: float, n: int) -> tuple:
    """A simple star-shaped polygon (non-convex) of n vertices about (cx, cy)."""
    angles = (np.arange(n) + rng.uniform(-0.3, 0.3, n)) * (2.0 * np.pi / n)
    radii = rng.uniform(0.3, 1.5, n)
    return tuple((float(cx + r * np.cos(a)), float(cy + r * np.sin(a)))
                 for a, r in zip(angles, radii, strict=True))


def _polygon_world(rng) -> Workspace:
    """Rectangles, random star polygons and ws2's zigzag-like notch, side by side."""
    obstacles = (Rectangle((0.0, 0.0), (2.0, 1.0)), Rectangle((3.0, -1.0), (3.5, 4.0)),
                 PolygonObstacle(_star(rng, -2.0, 2.0, 7)),
                 PolygonObstacle(_star(rng, 1.0, -3.0, 12)),
                 PolygonObstacle(((0.0, 5.0), (2.0, 5.0), (2.0, 7.0), (1.0, 6.0), (0.0, 7.0))))
    return Workspace(name="p", bounds=Bounds(-10, 10, -10, 10), start=(0, 0), goal=(1, 1),
                     obstacles=obstacles)


@needs_numba
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_compiled_polygon_distance_is_shapely_s_bit_for_bit(seed):
    """Member shadows against rectangles and simple polygons, measured by the compiled
    loop (GEOS's formulas): the floats of shapely.distance, on random shadows, shadows on a
    half-metre grid (ends on edges and vertices, collinear with edges), shadows of zero
    length and shadows inside; 0 exactly where shapely says they touch. (Within rounding
    of a diagonal edge the two may differ by ~1e-16: see check_kernels' docstring.)"""
    import shapely

    rng = np.random.default_rng(seed)
    ws = _polygon_world(rng)
    poses = np.concatenate([rng.uniform(-5, 6, (400, 6, 2)), np.zeros((400, 6, 1))], axis=2)
    poses[:100] = np.round(poses[:100] * 2) / 2
    poses[100:140, :, :2] = poses[100:140, :1, :2]
    poses[140:160, :, :2] = rng.uniform(0.2, 0.8, (20, 6, 2))    # inside the first box
    start, end = poses[:, T.MEMBERS[:, 0], :2], poses[:, T.MEMBERS[:, 1], :2]
    ring, ring_lo, measured = T.obstacle_rings(ws)
    assert measured.all()
    got = np.full((len(poses), 12), np.inf)
    assert check_kernels.polygon_clearance(start, end, ring, ring_lo,
                                           np.arange(len(ws.obstacles)), got)
    lines = shapely.linestrings(np.stack([start, end], axis=-2).reshape(-1, 2, 2))
    want = np.full(len(lines), np.inf)
    for geom in ws.geometries:
        want = np.minimum(want, shapely.distance(lines, geom))
    want = want.reshape(-1, 12)
    assert (want == 0).any() and (want > 0).any()
    assert np.array_equal(got, want)


@needs_numba
def test_a_roll_s_clearance_in_one_compiled_call_is_the_per_block_one(monkeypatch):
    """The report measures a roll's clearance in one compiled call: the same clearance as
    obstacle_clearance block by block, and the same closest member wherever the clearance
    is finite, beside circles and polygons; an invalid polygon (which the compiled loop
    does not measure) leaves the roll to the per-block code and shapely."""
    from prtv_bench.locomotion import checks
    from prtv_bench.locomotion.rolling import roll

    plan = make_plan(strip([1.25] * 6, distortion=0.1, seed=2))
    feet = np.concatenate([p.feet for p in plan.polygons])
    low, high = feet.min(axis=0), feet.max(axis=0)
    circles = tuple(Circle((float(x), float(high[1] + 0.9)), 0.5)
                    for x in np.linspace(low[0], high[0], 4))
    notch = PolygonObstacle(((float(low[0]), float(low[1] - 0.5)),
                             (float(high[0]), float(low[1] - 0.5)),
                             (float(high[0]), float(low[1] - 2.0)),
                             (float(0.5 * (low[0] + high[0])), float(low[1] - 1.0)),
                             (float(low[0]), float(low[1] - 2.0))))
    ws = Workspace(name="w", bounds=Bounds(low[0] - 5, high[0] + 5, low[1] - 5, high[1] + 5),
                   start=tuple(plan.polygons[0].center), goal=tuple(plan.polygons[-1].center),
                   obstacles=circles + (notch,))
    traj = roll(list(plan.polygons), LocomotionParams())
    compiled = checks._clearance(traj, ws)
    monkeypatch.setattr(check_kernels, "_roll_clearance", None)
    blocks = checks._clearance(traj, ws)
    finite = np.isfinite(blocks[0])
    assert finite.any() and np.array_equal(compiled[0], blocks[0])
    assert np.array_equal(compiled[1][finite], blocks[1][finite])
    bowtie = PolygonObstacle(((float(low[0]), float(high[1] + 3)),
                              (float(high[0]), float(high[1] + 4)),
                              (float(high[0]), float(high[1] + 3)),
                              (float(low[0]), float(high[1] + 4))))
    bad = Workspace(name="b", bounds=ws.bounds, start=ws.start, goal=ws.goal,
                    obstacles=ws.obstacles + (bowtie,))
    assert not T.obstacle_rings(bad)[2][-1]
    monkeypatch.undo()
    assert checks._compiled_clearance(traj.poses, bad, np.zeros(1, dtype=np.int64),
                                      np.ones(1, dtype=np.int64), np.ones(len(traj.poses)),
                                      T.obstacle_boxes(bad), T.obstacle_rings(bad)) is None
    assert np.array_equal(checks._clearance(traj, bad)[0], blocks[0])


def test_a_roll_reports_the_same_without_the_compiled_checks(monkeypatch):
    """The report of a strip between circles and a wall, with the compiled checks and with
    the numpy code and shapely (as PRTV_BENCH_NUMBA=0 or a failed compile leaves it): the
    same margins and clearances, to the last bit."""
    plan = make_plan(strip([1.25] * 6, distortion=0.1, seed=2))
    feet = np.concatenate([p.feet for p in plan.polygons])
    low, high = feet.min(axis=0), feet.max(axis=0)
    circles = tuple(Circle((float(x), float(high[1] + 0.9)), 0.5)
                    for x in np.linspace(low[0], high[0], 8))
    wall = Rectangle((float(low[0]), float(low[1] - 1.5)), (float(high[0]), float(low[1] - 0.6)))
    ws = Workspace(name="w", bounds=Bounds(low[0] - 5, high[0] + 5, low[1] - 5, high[1] + 5),
                   start=tuple(plan.polygons[0].center), goal=tuple(plan.polygons[-1].center),
                   obstacles=circles + (wall,))
    first = simulate_plan(plan, LocomotionParams(), ws)
    monkeypatch.setattr(check_kernels, "_ground_margin", None)
    monkeypatch.setattr(check_kernels, "_circles", None)
    monkeypatch.setattr(check_kernels, "_polygons", None)
    monkeypatch.setattr(check_kernels, "_roll_clearance", None)
    monkeypatch.setattr(check_kernels, "_state", "off")
    second = simulate_plan(plan, LocomotionParams(), ws)
    assert np.array_equal(first.series.stability_margin_m, second.series.stability_margin_m)
    assert np.array_equal(first.series.obstacle_clearance_m,
                          second.series.obstacle_clearance_m)
    assert first.metrics["min_obstacle_clearance_m"] == second.metrics[
        "min_obstacle_clearance_m"]
    assert np.isfinite(first.series.obstacle_clearance_m).any()


def test_without_numba_the_compiled_checks_step_aside(monkeypatch):
    monkeypatch.setenv("PRTV_BENCH_NUMBA", "0")
    monkeypatch.setattr(check_kernels, "_state", "unset")
    for name in ("_ground_margin", "_circles", "_polygons", "_roll_clearance"):
        monkeypatch.setattr(check_kernels, name, None)
    assert check_kernels.ground_margin(np.zeros((1, 2)), np.zeros((1, 6, 3)),
                                       np.ones((1, 6), dtype=bool)) is None
    assert not check_kernels.circle_clearance(np.zeros((1, 12, 2)), np.ones((1, 12, 2)),
                                              np.zeros((1, 2)), np.ones(1),
                                              np.full((1, 12), np.inf))
    assert check_kernels._state == "off"
