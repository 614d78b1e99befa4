"""Shared helpers of the planner tests: small worlds built from the model dataclasses and
independent checks of a support-polygon plan (docs/formats.md §4).

The checks recompute what a plan promises from the plan and the workspace alone, with
shapely and plain arithmetic; they never call the planner's own collision checker,
clearance or eq. (5) code.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely

from prtv_bench.params import PlannerParams
from prtv_bench.plan import Plan
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace

#: model.py promises that circles are polygonised for intersection tests with an error below
#: 0.1 % of the radius; the exact-circle check below allows exactly that much.
CIRCLE_TOLERANCE_RATIO = 1e-3
TOL = 1e-9


# ---------------------------------------------------------------- worlds
ROOT = Path(__file__).resolve().parents[1]
SHIPPED_WORKSPACES = ROOT / "workspaces"

WS1_START = (2.0, 1.0)
WS1_GOAL = (36.0, 38.0)


def make_ws1_like(condition: int) -> Workspace:
    """The paper's workspace 1: 40 circles, centres uniform in [0, 40] x [15, 25], radii
    uniform in [0.8, 2.0], drawn from ``default_rng(condition)``; a circle that would cover
    (or come within 1 m of) the start or the goal is re-drawn."""
    rng = np.random.default_rng(condition)
    circles: list[Circle] = []
    while len(circles) < 40:
        x, y, r = rng.uniform(0, 40), rng.uniform(15, 25), rng.uniform(0.8, 2.0)
        if all(math.hypot(x - p[0], y - p[1]) > r + 1.0 for p in (WS1_START, WS1_GOAL)):
            circles.append(Circle(center=(float(x), float(y)), radius_m=float(r)))
    return Workspace(name=f"ws1_like_c{condition}", bounds=Bounds(0, 40, 0, 40),
                     start=WS1_START, goal=WS1_GOAL, obstacles=tuple(circles),
                     condition=condition)


def make_wall_with_gap(gap_width: float, *, start=(2.0, 3.0), goal=(18.0, 5.0),
                       wall_top: float = 17.0) -> Workspace:
    """20 x 20 world cut by a 2 m thick wall x in [9, 11] from y = 0 up to ``wall_top``, with
    a gap of ``gap_width`` centred on y = 10. Above ``wall_top`` there is a wide detour. The
    default start and goal do not see each other through the gap."""
    h = gap_width / 2
    return Workspace(name=f"gap_{gap_width:g}", bounds=Bounds(0, 20, 0, 20), start=start,
                     goal=goal, obstacles=(Rectangle((9.0, 0.0), (11.0, 10.0 - h)),
                                           Rectangle((9.0, 10.0 + h), (11.0, wall_top))))


def make_sealed_goal() -> Workspace:
    """20 x 20 world whose goal (15, 15) is walled in by a closed ring of rectangles."""
    ring = (Rectangle((12.0, 12.0), (18.0, 12.5)), Rectangle((12.0, 17.5), (18.0, 18.0)),
            Rectangle((12.0, 12.0), (12.5, 18.0)), Rectangle((17.5, 12.0), (18.0, 18.0)))
    return Workspace(name="sealed", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                     goal=(15.0, 15.0), obstacles=ring)


def make_narrow_passage() -> Workspace:
    """40 x 20 world split by a wall x in [19, 21] with one 1 m passage, y in [9.5, 10.5]."""
    return Workspace(name="passage", bounds=Bounds(0, 40, 0, 20), start=(3.0, 4.0),
                     goal=(37.0, 16.0),
                     obstacles=(Rectangle((19.0, 0.0), (21.0, 9.5)),
                                Rectangle((19.0, 10.5), (21.0, 20.0))))


# ---------------------------------------------------------------- checks


def exact_clearance(workspace: Workspace, point) -> float:
    """d_min(p, Q) by shapely: exact for circles (centre distance minus radius)."""
    p = shapely.Point(float(point[0]), float(point[1]))
    best = math.inf
    for ob in workspace.obstacles:
        if isinstance(ob, Circle):
            d = max(p.distance(shapely.Point(ob.center)) - ob.radius_m, 0.0)
        else:
            d = p.distance(ob.geometry())
        best = min(best, d)
    return best


def eq5(d_min: float, params: PlannerParams) -> float:
    """Eq. (5) clamped to [L̂_min, L̂_max]: min(α·√3·d_min, L̂_max), at least L̂_min."""
    raw = params.alpha * math.sqrt(3.0) * d_min
    return min(max(raw, params.min_nominal_length_m), params.max_nominal_length_m)


def footprint_violations(workspace: Workspace, feet: np.ndarray, nominal_length: np.ndarray,
                         params: PlannerParams) -> list[str]:
    """(polygon, obstacle) pairs where the triangle grown by clearance_margin_ratio·L̂ (minus
    1e-9) touches the obstacle. ``feet`` (n, 3, 2), ``nominal_length`` (n,). Exact shapely
    distances: a circle is its centre point and radius, not a polygonised disc."""
    feet = np.asarray(feet, dtype=float).reshape(-1, 3, 2)
    tris = shapely.polygons(feet)
    margin = params.clearance_margin_ratio * np.asarray(nominal_length, dtype=float)
    bad = []
    for k, ob in enumerate(workspace.obstacles):
        if isinstance(ob, Circle):
            d = shapely.distance(tris, shapely.Point(ob.center)) - ob.radius_m
            allowed = margin - TOL - CIRCLE_TOLERANCE_RATIO * ob.radius_m
        else:
            d = shapely.distance(tris, ob.geometry())
            allowed = margin - TOL
        for i in np.flatnonzero(d <= allowed):
            bad.append(f"polygon {i} (L̂={nominal_length[i]:.6g}) touches obstacle {k} ({ob}): "
                       f"distance {d[i]:.6g} <= margin {margin[i]:.6g}")
    return bad


def _foot_set(feet: np.ndarray) -> set[tuple[float, float]]:
    return {(float(x), float(y)) for x, y in feet}


def hull_footprint_violations(workspace: Workspace, polys, params: PlannerParams) -> list[str]:
    """Steps whose rolling footprint (the hull of both polygons' feet, grown by the
    clearance of the larger) touches an obstacle; exact distances as above."""
    bad = []
    for i in range(1, len(polys)):
        pts = np.vstack([polys[i - 1].feet, polys[i].feet])
        hull = shapely.MultiPoint(pts).convex_hull
        margin = params.clearance_margin_ratio * max(polys[i - 1].nominal_length_m,
                                                     polys[i].nominal_length_m)
        for k, ob in enumerate(workspace.obstacles):
            if isinstance(ob, Circle):
                d = hull.distance(shapely.Point(ob.center)) - ob.radius_m
                allowed = margin - TOL - CIRCLE_TOLERANCE_RATIO * ob.radius_m
            else:
                d = hull.distance(ob.geometry())
                allowed = margin - TOL
            if d <= allowed:
                bad.append(f"step {i}: hull touches obstacle {k}: {d:.6g} <= {margin:.6g}")
    return bad


def assert_executable_steps(polys, params: PlannerParams, limits) -> None:
    """The guarantees of ``executable_steps``: no outward foot (at most the inward limit),
    size changes within the gait's ratios at each size."""
    for i in range(1, len(polys)):
        prev, cur = polys[i - 1], polys[i]
        shared = [f for f in np.asarray(prev.feet, float)
                  if any(np.array_equal(f, g) for g in np.asarray(cur.feet, float))]
        new = [g for g in np.asarray(cur.feet, float)
               if not any(np.array_equal(g, f) for f in shared)][0]
        third = [f for f in np.asarray(prev.feet, float)
                 if not any(np.array_equal(f, g) for g in shared)][0]
        p1, p2 = shared
        edge = p2 - p1
        normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
        if (0.5 * (p1 + p2) - third) @ normal < 0:
            normal = -normal
        apex = math.sqrt(cur.nominal_length_m ** 2 - (np.linalg.norm(edge) / 2) ** 2)
        depth = float((new - p1) @ normal)
        inward = params.max_inward_distortion_ratio * cur.nominal_length_m
        assert depth <= apex + 1e-9, f"step {i}: new foot {depth - apex:.3g} m outward"
        assert depth >= apex - inward - 1e-9, f"step {i}: new foot {apex - depth:.3g} m inward"
        ratio = cur.nominal_length_m / prev.nominal_length_m
        # a step may land on its target when that is within 1 % of the limit (nominal.py)
        lo = limits.min_ratio(prev.nominal_length_m) * 0.99
        hi = limits.max_ratio(prev.nominal_length_m) * 1.01
        assert lo - 1e-6 <= ratio <= hi + 1e-6, \
            f"step {i}: ratio {ratio:.4f} outside the gait's [{lo:.4f}, {hi:.4f}]"


def assert_valid_plan(plan: Plan, workspace: Workspace, params: PlannerParams) -> None:
    """Every promise docs/formats.md §4 and docs/planner.md make about a solved plan, and with
    ``executable_steps`` the guarantees the gait relies on (L̂_max is then the derived one)."""
    from prtv_bench.search.prtv import executable_limits

    limits, params = executable_limits(params)
    assert plan.success is True, f"plan not solved: {plan.status} ({plan.reason})"
    assert plan.status == "solved"
    polys = plan.polygons
    assert polys, "a solved plan has polygons"
    assert plan.steps == len(polys)
    b = workspace.bounds
    lo_band, hi_band = params.ratio_band

    for i, poly in enumerate(polys):
        feet = np.asarray(poly.feet, dtype=float)
        L = float(poly.nominal_length_m)
        assert feet.shape == (3, 2), f"polygon {i}: feet shape {feet.shape}"
        assert np.isfinite(feet).all() and math.isfinite(L) and L > 0
        assert len(_foot_set(feet)) == 3, f"polygon {i}: repeated foot"
        # inside the bounds
        assert (feet[:, 0] >= b.x_min).all() and (feet[:, 0] <= b.x_max).all(), \
            f"polygon {i} leaves the bounds in x: {feet.tolist()}"
        assert (feet[:, 1] >= b.y_min).all() and (feet[:, 1] <= b.y_max).all(), \
            f"polygon {i} leaves the bounds in y: {feet.tolist()}"
        # a real triangle
        assert shapely.Polygon(feet).area > 1e-6 * L * L, f"polygon {i} is degenerate"

    # footprints clear of obstacles
    all_feet = np.array([np.asarray(p.feet, dtype=float) for p in polys])
    all_lengths = np.array([float(p.nominal_length_m) for p in polys])
    bad = footprint_violations(workspace, all_feet, all_lengths, params)
    assert not bad, f"{len(bad)} footprint collisions, e.g. {bad[:3]}"

    # first polygon centred on the start, last covers the goal
    c0 = np.asarray(polys[0].feet, dtype=float).mean(axis=0)
    assert np.allclose(c0, workspace.start, atol=1e-9), f"first centre {c0} != start"
    last = shapely.Polygon(np.asarray(polys[-1].feet, dtype=float))
    assert last.buffer(1e-9).covers(shapely.Point(workspace.goal)), "last polygon misses goal"

    for i in range(1, len(polys)):
        prev, cur = polys[i - 1], polys[i]
        shared = _foot_set(prev.feet) & _foot_set(cur.feet)
        assert len(shared) == 2, (f"polygons {i - 1} and {i} share {len(shared)} feet "
                                  f"bit-identically, not 2")
        ratio = cur.nominal_length_m / prev.nominal_length_m
        assert lo_band < ratio < hi_band, f"step {i}: ratio {ratio} outside {lo_band, hi_band}"
        # the new foot is the MakeFoots apex (two sides of L̂) moved by at most the
        # distortion margin
        new = [tuple(map(float, f)) for f in cur.feet if tuple(map(float, f)) not in shared]
        assert len(new) == 1
        m = params.distortion_margin_ratio * cur.nominal_length_m
        for s in shared:
            side = math.dist(new[0], s)
            assert cur.nominal_length_m - m - 1e-9 <= side <= cur.nominal_length_m + m + 1e-9, \
                f"polygon {i}: side {side} vs L̂ {cur.nominal_length_m} ± {m}"

    if limits is not None:
        bad = hull_footprint_violations(workspace, polys, params)
        assert not bad, f"{len(bad)} rolling footprints collide, e.g. {bad[:3]}"
        assert_executable_steps(polys, params, limits)

    lengths = [float(p.nominal_length_m) for p in polys]
    if plan.planner in ("prt", "prt-stopover"):
        assert all(L == params.fixed_nominal_length_m for L in lengths), \
            f"{plan.planner} lengths not all {params.fixed_nominal_length_m}: {set(lengths)}"
    if plan.planner in ("prt-v", "prt-va"):
        assert min(lengths) >= params.min_nominal_length_m - 1e-12
        assert max(lengths) <= params.max_nominal_length_m + 1e-12
    if plan.planner in ("prt-stopover", "prt-v", "prt-va"):
        assert plan.stopovers, f"{plan.planner} has no stopovers"
        assert np.array_equal(np.asarray(plan.stopovers[-1].point, float),
                              np.asarray(workspace.goal, float)), "last stopover is not goal"
        vpath = np.asarray(plan.voronoi_path, dtype=float)
        assert np.allclose(vpath[0], workspace.start) and np.allclose(vpath[-1], workspace.goal)
    if plan.planner == "prt-v":
        for j, s in enumerate(plan.stopovers):
            want = eq5(exact_clearance(workspace, s.point), params)
            assert math.isclose(s.desired_nominal_length_m, want, rel_tol=1e-9, abs_tol=1e-12), \
                f"stopover {j} at {s.point}: L̂_des {s.desired_nominal_length_m} != eq. 5 {want}"


def comparable(plan_dict: dict) -> dict:
    """A plan's to_dict without the fields that measure wall-clock time."""
    d = dict(plan_dict)
    d.pop("plan_time_s", None)
    d.pop("stage_times_s", None)
    return d
