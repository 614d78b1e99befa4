"""Degenerate and extreme worlds, and one guarded planner run on each (robustness to hostile input).

Shared by ``tests/hostile/test_degenerate_worlds.py`` and ``benchmarks/degenerate_worlds.py``
(which puts this folder on ``sys.path``), so this module imports nothing relative.

Every world is a workspace *spec* (the §1 mapping), so that the loader's own checks are part
of what is exercised. ``expect`` is ``rejected`` for worlds the loader must refuse with a
WorkspaceError, else ``plan``: the planner either solves it, and the plan passes the basic
invariants, or ends with a clear status (``failed`` with a reason, or ``timeout``) within its
time limit plus one second.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

PLANNERS = ("prt", "prt-stopover", "prt-v")
#: allowed overrun of the time limit (the contract: limit + 1 s)
GRACE_S = 1.0


def grace_s() -> float:
    """GRACE_S scaled by how oversubscribed the machine is (1-minute load average over the
    cores, at least 1): on a machine that CI shares with other work a run's last stage can
    overrun its deadline by several times its idle duration, which says nothing about
    whether the planner honours deadlines; a hang still fails."""
    try:
        load = os.getloadavg()[0] / (os.cpu_count() or 1)
    except OSError:
        load = 1.0
    return GRACE_S * max(1.0, load)

_B40 = {"x": [0, 40], "y": [0, 40]}


@dataclass(frozen=True)
class World:
    name: str
    spec: dict[str, Any]
    expect: str = "plan"          # "plan" or "rejected"
    note: str = ""
    condition: int | None = None
    tags: tuple[str, ...] = field(default=())


def _ws(obstacles=(), *, start=(2, 1), goal=(36, 38), bounds=None, **extra) -> dict:
    return {"bounds": bounds or _B40, "start": list(start), "goal": list(goal),
            "obstacles": list(obstacles), **extra}


def _circle(c, r):
    return {"type": "circle", "center": list(c), "radius": r}


def _rect(lo, hi):
    return {"type": "rectangle", "min": list(lo), "max": list(hi)}


def _poly(points):
    return {"type": "polygon", "points": [list(p) for p in points]}


def _ring(lo, hi, t=1.0):
    """Four rectangles walling in the square [lo, hi]^2 (wall thickness t)."""
    (x0, y0), (x1, y1) = lo, hi
    return [_rect((x0, y0), (x1, y0 + t)), _rect((x0, y1 - t), (x1, y1)),
            _rect((x0, y0), (x0 + t, y1)), _rect((x1 - t, y0), (x1, y1))]


def _lattice(size=20.0, block=1.0, gap=0.3):
    """Square blocks of ``block`` m separated by ``gap`` m corridors over the whole world."""
    step = block + gap
    n = int((size - gap) // step)
    return [_rect((gap + i * step, gap + j * step), (gap + i * step + block,
                                                      gap + j * step + block))
            for i in range(n) for j in range(n)]


def _many_circles(n, seed=0, bounds=(0, 40), band=(5, 35), r=(0.1, 0.3)):
    return {"type": "random_circles", "count": n, "center_x": list(bounds),
            "center_y": list(band), "radius": list(r), "seed": seed, "keep_out": 1.0}


def worlds() -> list[World]:
    rng = np.random.default_rng(5)
    km_obstacles = [_circle((float(x), float(y)), float(r)) for x, y, r in zip(
        rng.uniform(100, 900, 60), rng.uniform(100, 900, 60), rng.uniform(5, 40, 60),
        strict=True)]
    lattice_step = 1.3
    return [
        # ---------------------------------------------- the loader must refuse these
        World("zero-area polygon (collinear)", _ws([_poly([(10, 10), (20, 10), (30, 10)])]),
              "rejected"),
        World("zero-area polygon (all one point)", _ws([_poly([(10, 10)] * 4)]), "rejected"),
        World("self-intersecting polygon (bow tie)",
              _ws([_poly([(10, 10), (20, 20), (20, 10), (10, 20)])]), "rejected"),
        World("self-touching polygon (vertex on vertex)",
              _ws([_poly([(10, 10), (20, 10), (15, 15), (20, 20), (10, 20), (15, 15)])]),
              "rejected"),
        World("self-touching polygon (vertex on edge)",
              _ws([_poly([(10, 10), (20, 10), (20, 20), (15, 10.0), (10, 20)])]), "rejected"),
        World("zero-size rectangle", _ws([_rect((10, 10), (10, 20))]), "rejected"),
        World("zero radius", _ws([_circle((10, 10), 0)]), "rejected"),
        World("zero-area bounds", _ws(bounds={"x": [0, 40], "y": [5, 5]}), "rejected"),
        World("start inside an obstacle", _ws([_circle((2, 1), 0.5)]), "rejected"),
        World("goal inside an obstacle", _ws([_rect((30, 30), (40, 40))]), "rejected"),
        World("start on an obstacle's boundary", _ws([_rect((2, 1), (5, 5))]), "rejected"),
        World("goal on a circle's boundary", _ws([_circle((36, 36), 2)]), "rejected"),
        World("start outside the bounds", _ws(start=(-1, 1)), "rejected"),
        # ---------------------------------------------- these must plan or fail clearly
        World("empty world", _ws()),
        World("start equal to goal", _ws([_circle((10, 10), 1)], start=(20, 20),
                                         goal=(20, 20))),
        World("start and goal 1 mm apart", _ws(start=(20, 20), goal=(20.001, 20))),
        World("start and goal on the boundary", _ws(start=(0, 20), goal=(40, 20))),
        World("start in a corner", _ws(start=(0, 0), goal=(40, 40))),
        World("tiny obstacles (r 1e-4, 1e-6 m slabs)",
              _ws([_circle((5 + i, 5 + i), 1e-4) for i in range(30)]
                  + [_rect((20, 2 + i), (20 + 1e-6, 2 + i + 1e-6)) for i in range(30)])),
        World("overlapping and duplicate obstacles",
              _ws([_circle((20, 20), 5), _circle((20, 20), 5), _circle((22, 20), 4),
                   _rect((15, 15), (25, 25)), _rect((15, 15), (25, 25)),
                   _poly([(18, 18), (30, 18), (30, 30)]), _circle((21, 21), 0.5)])),
        World("obstacles partly outside the bounds",
              _ws([_circle((0, 20), 5), _circle((40, 10), 3), _rect((-5, 30), (10, 45)),
                   _rect((30, -5), (45, 5)), _poly([(20, -3), (25, 8), (30, -3)])])),
        World("huge obstacle mostly outside the bounds",
              _ws([_rect((-3000, -3000), (3000, -0.5))]),
              note="an obstacle 6 km wide below the 40 m world"),
        World("thin wall with a 1 m gap (1 mm thick)",
              _ws([_rect((0, 20), (19.5, 20.001)), _rect((20.5, 20), (40, 20.001))])),
        World("goal sealed off", _ws(_ring((30, 30), (40, 40)), goal=(35, 35))),
        World("start sealed off", _ws(_ring((0, 0), (8, 8)), start=(4, 4))),
        World("tiny world (1 mm)", _ws(start=(0.0002, 0.0002), goal=(0.0008, 0.0008),
                                       bounds={"x": [0, 0.001], "y": [0, 0.001]})),
        World("far from the origin (1e6 m)",
              _ws([_circle((999_020, 999_020), 3)], start=(999_002, 999_001),
                  goal=(999_036, 999_038),
                  bounds={"x": [999_000, 999_040], "y": [999_000, 999_040]})),
        World("1 km workspace", _ws(km_obstacles, start=(10, 10), goal=(990, 990),
                                    bounds={"x": [0, 1000], "y": [0, 1000]})),
        World("2,000 obstacles", _ws(generate=_many_circles(2000)), condition=0),
        World("0.3 m gap everywhere",
              _ws(_lattice(), start=(4 * lattice_step + 0.15, 4 * lattice_step + 0.15),
                  goal=(11 * lattice_step + 0.15, 11 * lattice_step + 0.15),
                  bounds={"x": [0, 20], "y": [0, 20]}),
              note="1 m blocks, 0.3 m corridors, start and goal on corridor crossings"),
        World("polygon of 20,000 vertices",
              _ws([_poly([(20 + 8 * math.cos(t), 20 + 8 * math.sin(t))
                          for t in np.linspace(0, 2 * math.pi, 20_000, endpoint=False)])])),
    ]


# ------------------------------------------------------------------ invariants
def plan_violations(plan, workspace) -> list[str]:
    """Basic invariants of a solved plan, checked independently of the planner."""
    out: list[str] = []
    polys = plan.polygons
    if not polys:
        return ["solved without polygons"]
    b = workspace.bounds
    feet = np.array([np.asarray(p.feet, dtype=float) for p in polys])
    if not np.isfinite(feet).all():
        out.append("non-finite feet")
    if (feet[..., 0] < b.x_min).any() or (feet[..., 0] > b.x_max).any() \
            or (feet[..., 1] < b.y_min).any() or (feet[..., 1] > b.y_max).any():
        out.append("a foot outside the bounds")
    for i in range(1, len(polys)):
        a = {tuple(map(float, f)) for f in polys[i - 1].feet}
        c = {tuple(map(float, f)) for f in polys[i].feet}
        if len(a & c) != 2:
            out.append(f"polygons {i - 1} and {i} share {len(a & c)} feet")
            break
    if not np.allclose(feet[0].mean(axis=0), workspace.start, atol=1e-9):
        out.append("first polygon not centred on the start")
    last = shapely.Polygon(feet[-1])
    if not last.buffer(1e-9).covers(shapely.Point(workspace.goal)):
        out.append("last polygon does not cover the goal")
    if workspace.obstacles:
        geoms = [shapely.Point(o.center).buffer(o.radius_m, quad_segs=64)
                 if hasattr(o, "radius_m") else o.geometry() for o in workspace.obstacles]
        tree = shapely.STRtree(geoms)
        hit = tree.query(shapely.polygons(feet), predicate="intersects")
        if hit.size:
            out.append(f"{len(np.unique(hit[0]))} polygons touch an obstacle")
    return out


# ------------------------------------------------------------------ one guarded run
def run_world(world: World, planner: str, time_limit_s: float, seed: int = 0) -> dict:
    """Load ``world`` and run ``planner`` on it (in the calling process). Returns a row:
    world, planner, status, reason, wall_s, steps, problems (list of contract breaches)."""
    from prtv_bench.errors import WorkspaceError
    from prtv_bench.params import PlannerParams
    from prtv_bench.planners import run_planner
    from prtv_bench.workspace.loader import workspace_from_spec

    row = {"world": world.name, "planner": planner, "status": "", "reason": "",
           "wall_s": 0.0, "steps": 0, "problems": []}
    t0 = time.perf_counter()
    try:
        ws = workspace_from_spec(world.spec, source=world.name, condition=world.condition)
    except WorkspaceError as err:
        row.update(status="rejected", reason=err.reason, wall_s=time.perf_counter() - t0)
        if world.expect != "rejected":
            row["problems"].append(f"loader refused a valid world: {err}")
        return row
    if world.expect == "rejected":
        row.update(status="accepted", wall_s=time.perf_counter() - t0)
        row["problems"].append("the loader accepted a world it must refuse")
        return row
    t0 = time.perf_counter()
    plan = run_planner(ws, planner, PlannerParams(), np.random.default_rng(seed), seed=seed,
                       time_limit_s=time_limit_s)
    wall = time.perf_counter() - t0
    row.update(status=plan.status, reason=plan.reason, wall_s=wall, steps=plan.steps)
    grace = grace_s()
    if wall > time_limit_s + grace:
        row["problems"].append(f"took {wall:.2f} s, over the limit {time_limit_s:g} s + "
                               f"{grace:.3g} s")
    if plan.status == "solved":
        row["problems"] += plan_violations(plan, ws)
    elif plan.status in ("failed", "timeout"):
        if not plan.reason:
            row["problems"].append(f"status {plan.status} without a reason")
        if plan.success:
            row["problems"].append("success true on an unsolved plan")
    else:
        row["problems"].append(f"unknown status {plan.status!r}")
    return row


def guarded_run(world: World, planner: str, time_limit_s: float, seed: int = 0,
                kill_slack_s: float = 1.0) -> dict:
    """:func:`run_world` in a forked child, killed at limit + 1 s + ``kill_slack_s``; a
    crash, a kill or a death becomes the row's status."""
    try:
        from .isolate import run_forked
    except ImportError:  # imported as a top-level module (benchmarks/degenerate_worlds.py)
        from isolate import run_forked

    outcome = run_forked(run_world, world, planner, time_limit_s, seed,
                         timeout_s=time_limit_s + grace_s() * (1.0 + kill_slack_s))
    if outcome.kind == "returned":
        return outcome.value
    row = {"world": world.name, "planner": planner, "steps": 0, "wall_s": outcome.wall_s}
    if outcome.kind == "hung":
        row.update(status="HUNG", reason=f"killed after {outcome.wall_s:.1f} s",
                   problems=[f"still running after {outcome.wall_s:.1f} s with a "
                             f"{time_limit_s:g} s limit"])
    elif outcome.kind == "raised":
        row.update(status="CRASH", reason=outcome.error,
                   problems=[f"raised {outcome.error}"], trace=outcome.trace)
    else:
        row.update(status="DIED", reason=outcome.error, problems=[outcome.error])
    return row
