"""PRT-V plan time from 40 to 400 random circles at equal density (target exponent 1.1).

Usage: python benchmarks/roadmap_scaling.py [--sizes 40 80 160 400] [--seeds 5]
                                            [--repeat 1] [--profile N] [--diagram]

World of n circles: workspace 1 (``workspaces/ws1_random_circles.yaml``) with every length
scaled by s = sqrt(n / 40): bounds [0, 40 s]^2, start (2 s, 1 s), goal (36 s, 38 s), centres
uniform in [0, 40 s] x [15 s, 25 s], radii [0.8, 2.0] m unscaled (the circles are the same
size, their band is s times longer and wider, so n / area stays 40 / 400 m^2). The worlds
come from the project's own ``random_circles`` generator (through ``workspace_from_spec``):
condition c of size n is the generator's stream [0, c], the same on every machine.

For each n and condition c = 0 .. seeds-1, PRT-V runs through ``run_planner`` with
``default_rng([0, c])``, seed 0, in this process (one core). Printed per n: solved runs,
the median plan time (``plan.plan_time_s``, wall clock, of all runs), the median CPU time
of the same runs (``time.process_time``: what the run itself cost, steadier than the wall
clock when other processes share the cores) and the median roadmap stage time
(``stage_times_s["roadmap"]``, Voronoi path + stopovers, wall clock) with its share.
``--repeat R`` runs every (n, c) R times and keeps the per-run median first. Then the
growth exponents: least-squares slopes of log(median) against log(n), of the plan time
(the target: <= 1.1, the verdict), the CPU time and the roadmap time. ``--profile N``
instead prints a cProfile (CPU time, ``time.process_time``) of conditions 0 .. seeds-1 at
N circles: the top 25 functions by cumulative time.

``--diagram`` times the Voronoi diagram alone, this project's (``roadmap/diagram.py``: the
dual of GEOS's Delaunay triangulation) against Qhull's (``scipy.spatial.Voronoi``, which the
roadmap used before), the two alternating in this process, median of ``--repeat`` (>= 5)
calls each: on uniform random points (1,000, 5,000 and 20,000) and on the reference points
of the scaled worlds of ``--sizes`` (condition 0, every point); then the whole roadmap stage
(``voronoi_path``) of those worlds with each diagram plugged in, and whether the two give
the same path nodes (and how far apart their vertices are).
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import statistics
import time
from typing import Any

import numpy as np

from prtv_bench.params import PlannerParams
from prtv_bench.plan import Plan
from prtv_bench.planners import run_planner
from prtv_bench.workspace import Workspace
from prtv_bench.workspace.loader import workspace_from_spec

TARGET_EXPONENT = 1.1


def scaled_ws1(n: int, condition: int) -> Workspace:
    """Workspace 1 with ``n`` circles at the density of its 40 (lengths scaled by
    sqrt(n / 40), see the module docstring), condition ``condition``."""
    s = math.sqrt(n / 40.0)
    spec: dict[str, Any] = {
        "name": f"ws1_scaled_{n}",
        "bounds": {"x": [0.0, 40.0 * s], "y": [0.0, 40.0 * s]},
        "start": [2.0 * s, 1.0 * s],
        "goal": [36.0 * s, 38.0 * s],
        "obstacles": [],
        "generate": [{"type": "random_circles", "count": n, "center_x": [0.0, 40.0 * s],
                      "center_y": [15.0 * s, 25.0 * s], "radius": [0.8, 2.0], "seed": 0,
                      "keep_out": 1.0}],
    }
    return workspace_from_spec(spec, source=f"<scaled ws1, {n} circles>", condition=condition)


def plan_once(ws: Workspace, condition: int, time_limit_s: float) -> Plan:
    """One PRT-V run: rng [0, condition], seed 0."""
    return run_planner(ws, "prt-v", PlannerParams(), np.random.default_rng([0, condition]),
                       seed=0, time_limit_s=time_limit_s)


def growth_exponent(sizes: list[int], medians: list[float]) -> float:
    """Least-squares slope of log(median) against log(n)."""
    slope, _ = np.polyfit(np.log(np.asarray(sizes, float)), np.log(np.asarray(medians)), 1)
    return float(slope)


def profile(n: int, seeds: int, time_limit_s: float) -> None:
    """cProfile (CPU time) of the PRT-V runs on conditions 0 .. ``seeds`` - 1 at ``n``
    circles (worlds built outside the profile)."""
    plan_once(scaled_ws1(40, 0), 0, time_limit_s)     # warm up (imports, first calls)
    prof = cProfile.Profile(time.process_time)
    for c in range(seeds):
        ws = scaled_ws1(n, c)
        prof.enable()
        plan = plan_once(ws, c, time_limit_s)
        prof.disable()
        print(f"{n} circles, condition {c}: {plan.status}, {plan.iterations} iterations, "
              "stages (wall) " + ", ".join(f"{k} {v:.3f} s"
                                         for k, v in plan.stage_times_s.items()))
    pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


def _alternating_medians(fns: list, repeat: int) -> list[float]:
    """Median wall time of each of ``fns`` over ``repeat`` rounds, one call of each per
    round (so that both codes see the same moments of a shared machine)."""
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, out in zip(fns, times, strict=True):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def diagram_ab(sizes: list[int], repeat: int) -> None:
    """The diagram, and the roadmap stage, with GEOS's triangulation and with Qhull."""
    import prtv_bench.roadmap.voronoi as voronoi
    from prtv_bench.roadmap.diagram import qhull_diagram as _qhull_diagram
    from prtv_bench.roadmap.diagram import voronoi_diagram

    repeat = max(repeat, 5)
    ours_fn = voronoi.voronoi_diagram
    print(f"Voronoi diagram, median of {repeat} calls each (ms), the two codes alternating")
    print(f"{'input':>28s} {'GEOS (ours)':>12s} {'Qhull':>8s} {'ratio':>6s}")
    rng = np.random.default_rng(0)
    inputs = [(f"{n:,} random points", rng.random((n, 2)) * 100.0)
              for n in (1000, 5000, 20000)]
    params = PlannerParams()
    worlds = [(n, scaled_ws1(n, 0)) for n in sizes]
    for n, ws in worlds:
        border = voronoi.virtual_border(ws, params.border_margin_m)
        pts = voronoi.reference_points(ws, border, params.boundary_spacing_m,
                                       margin_m=params.border_margin_m)
        inputs.append((f"{n} circles: {len(pts):,} points", pts))
    for name, pts in inputs:
        _qhull_diagram(pts), voronoi_diagram(pts)             # first calls, not timed
        ours, theirs = _alternating_medians([lambda p=pts: voronoi_diagram(p),
                                             lambda p=pts: _qhull_diagram(p)], repeat)
        print(f"{name:>28s} {1e3 * ours:12.2f} {1e3 * theirs:8.2f} {ours / theirs:6.2f}")
    print(f"roadmap stage (voronoi_path, median of {repeat}, ms) with each diagram")
    print(f"{'world':>12s} {'GEOS (ours)':>12s} {'Qhull':>8s} {'ratio':>6s} "
          "same path nodes (largest vertex distance)")
    for n, ws in worlds:
        times: dict[str, list[float]] = {"ours": [], "qhull": []}
        paths = {}
        for _ in range(repeat):
            for key, fn in (("ours", ours_fn), ("qhull", _qhull_diagram)):
                voronoi.voronoi_diagram = fn
                try:
                    t0 = time.perf_counter()
                    paths[key] = voronoi.voronoi_path(ws, params).path
                    times[key].append(time.perf_counter() - t0)
                finally:
                    voronoi.voronoi_diagram = ours_fn
        ours, theirs = statistics.median(times["ours"]), statistics.median(times["qhull"])
        same = paths["ours"].shape == paths["qhull"].shape
        gap = (f"yes ({np.abs(paths['ours'] - paths['qhull']).max():.1e} m)" if same
               else f"no ({len(paths['ours'])} against {len(paths['qhull'])} nodes)")
        print(f"{n:>4d} circles {1e3 * ours:12.1f} {1e3 * theirs:8.1f} {ours / theirs:6.2f} "
              f"{gap}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[40, 80, 160, 400])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--profile", type=int, default=0, metavar="N")
    ap.add_argument("--diagram", action="store_true",
                    help="time the Voronoi diagram, ours against Qhull's")
    args = ap.parse_args()
    if args.diagram:
        diagram_ab(args.sizes, args.repeat)
        return
    if args.profile:
        profile(args.profile, args.seeds, args.time_limit)
        return
    plan_once(scaled_ws1(40, 0), 0, args.time_limit)    # warm-up, not timed
    print(f"PRT-V, ws1 scaled to n circles at equal density, conditions 0..{args.seeds - 1}, "
          f"{args.repeat} repeat(s), one core")
    print(f"{'n':>5s} {'solved':>7s} {'median plan s':>14s} {'median CPU s':>13s} "
          f"{'median roadmap s':>17s} {'roadmap share':>14s}")
    medians: dict[str, list[float]] = {"plan": [], "cpu": [], "roadmap": []}
    for n in args.sizes:
        plan_t, cpu_t, road_t, solved = [], [], [], 0
        for c in range(args.seeds):
            ws = scaled_ws1(n, c)
            runs, cpus = [], []
            for _ in range(args.repeat):
                t0 = time.process_time()
                runs.append(plan_once(ws, c, args.time_limit))
                cpus.append(time.process_time() - t0)
            solved += runs[0].status == "solved"
            plan_t.append(statistics.median(p.plan_time_s for p in runs))
            cpu_t.append(statistics.median(cpus))
            road_t.append(statistics.median(p.stage_times_s.get("roadmap", math.nan)
                                            for p in runs))
        med = {"plan": statistics.median(plan_t), "cpu": statistics.median(cpu_t),
               "roadmap": statistics.median(road_t)}
        for key, value in med.items():
            medians[key].append(value)
        print(f"{n:5d} {solved:>3d}/{args.seeds:<3d} {med['plan']:14.3f} {med['cpu']:13.3f} "
              f"{med['roadmap']:17.3f} {med['roadmap'] / med['plan']:13.0%}")
    exp = {key: growth_exponent(args.sizes, values) for key, values in medians.items()}
    verdict = "PASS" if exp["plan"] <= TARGET_EXPONENT else "FAIL"
    print(f"growth exponent (log median vs log n): plan time {exp['plan']:.2f}, "
          f"CPU time {exp['cpu']:.2f}, roadmap {exp['roadmap']:.2f}")
    print(f"plan time exponent {exp['plan']:.2f}, target <= {TARGET_EXPONENT}: {verdict}")


if __name__ == "__main__":
    main()
