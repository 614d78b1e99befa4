"""Polygon-search speed of PRT (the fixed 0.2 m planner); target on workspace 3: 0.5 s, worst 2 s.

Usage: python benchmarks/search_speed.py [--seeds 5] [--conditions 5] [--repeat 1]
                                         [--plain-rng]
       python benchmarks/search_speed.py --baseline REF [--rounds 5] [--seeds 5]
       python benchmarks/search_speed.py --index-ab [--rounds 4]

Runs ``prt`` in this process (one core) on workspace 3 (workspaces/ws3_two_passages.yaml)
for seeds 0..seeds-1 and on workspace 1 (workspaces/ws1_random_circles.yaml) for conditions
0..conditions-1 with seed 0, and prints for each run ``plan_time_s`` (wall clock, what a
plan records) and the CPU seconds of the run, then the median and the worst of each
workspace and the target verdicts:

- workspace 3: median ``plan_time_s`` <= 0.5 s and worst <= 2 s.

``--index-ab`` compares the two indexes of the open alternatives in this process, numba
loaded first (as in a batch worker): PRT and PRT w/ stopover on workspace 1 (conditions 0-9,
seeds 0 and 1) and PRT on workspace 3 (seeds 0-4), each set once with the trees moving to
the compiled grid (``tree._GRID_FROM``, the default) and once kept on the KD-tree index,
alternating round by round; it prints the median CPU seconds of each set and the ratio.

The last line times, in a fresh process, the one-time load of the compiled grid index
(``prtv_bench/search/grid_index.py``) that a search moves to once its tree is large: the
first such search of a process pays it (seed 0 in these runs; in a batch, a worker that has
already rolled a plan has numba loaded).

Each run's generator is the batch runner's (:func:`prtv_bench.seeding.run_generator` with
root seed 0), so the plans are the rows a Table I study records; ``--plain-rng`` uses
``numpy.random.default_rng(seed)`` instead. With ``--repeat N`` every run is repeated N
times and its median time is reported. The load average is printed before and after: on
a shared machine wall-clock times grow with the load while CPU times do not.

``--baseline REF`` times workspace 3's seeds with this checkout and with git revision REF
(a temporary worktree), in one subprocess per checkout and round, alternating (the order
flips every round), so both codes see the same phase of a machine whose speed drifts; it
prints each seed's median ``plan_time_s`` per checkout, the median over the seeds (the
target's figure), whether the plans are the same (steps and iterations), and the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.seeding import run_generator, spawn_key_for
from prtv_bench.workspace import Workspace
from prtv_bench.workspace.loader import load_workspace

ROOT = Path(__file__).resolve().parent.parent
PLANNER = "prt"
TARGET_MEDIAN_S = 0.5
TARGET_WORST_S = 2.0


def _rng(ws: Workspace, seed: int, plain: bool) -> np.random.Generator:
    if plain:
        return np.random.default_rng(seed)
    return run_generator(0, spawn_key_for(PLANNER, ws.name, ws.condition, seed))


def run_once(ws: Workspace, seed: int, plain: bool) -> tuple[float, float, str, int]:
    """(plan_time_s, CPU seconds, status, iterations) of one PRT run."""
    cpu0 = time.process_time()
    plan = run_planner(ws, PLANNER, PlannerParams(), _rng(ws, seed, plain), seed=seed)
    return plan.plan_time_s, time.process_time() - cpu0, plan.status, plan.iterations


def measure(label: str, ws: Workspace, seed: int, repeat: int, plain: bool
            ) -> tuple[float, float]:
    """Run ``repeat`` times, print the run's line, return its median (wall, CPU) time."""
    walls, cpus = [], []
    status, iterations = "", 0
    for _ in range(repeat):
        wall, cpu, status, iterations = run_once(ws, seed, plain)
        walls.append(wall)
        cpus.append(cpu)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    print(f"  {label:28s} {status:8s} {iterations:7d} it  plan_time_s {wall:7.3f}  "
          f"cpu {cpu:7.3f}", flush=True)
    return wall, cpu


def summary(name: str, walls: list[float], cpus: list[float]) -> tuple[float, float]:
    med, worst = statistics.median(walls), max(walls)
    print(f"  {name}: plan_time_s median {med:.3f} s, worst {worst:.3f} s "
          f"(cpu median {statistics.median(cpus):.3f} s, worst {max(cpus):.3f} s)")
    return med, worst


_CHILD = """
import json, sys
import prtv_bench
from prtv_bench.params import PlannerParams
from prtv_bench.planners import run_planner
from prtv_bench.seeding import run_generator, spawn_key_for
from prtv_bench.workspace.loader import load_workspace
ws = load_workspace("workspaces/ws3_two_passages.yaml")
rows = []
for seed in range(int(sys.argv[1])):
    rng = run_generator(0, spawn_key_for("prt", ws.name, ws.condition, seed))
    plan = run_planner(ws, "prt", PlannerParams(), rng, seed=seed)
    rows.append([plan.plan_time_s, plan.steps, plan.iterations])
print(json.dumps({"rows": rows, "source": prtv_bench.__file__}))
"""


def compare_with_baseline(ref: str, rounds: int, seeds: int) -> None:
    """Workspace 3 seeds with this checkout and with ``ref``, alternating; print both."""
    with tempfile.TemporaryDirectory(prefix="search-speed-") as tmp:
        tree = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                        str(tree), ref], check=True)
        try:
            checkouts = {"current": ROOT, ref: tree}
            got: dict[str, list[list]] = {name: [] for name in checkouts}
            for r in range(rounds):
                for name in (list(checkouts) if r % 2 == 0 else list(checkouts)[::-1]):
                    path = checkouts[name]
                    done = subprocess.run([sys.executable, "-c", _CHILD, str(seeds)],
                                          env={**os.environ, "PYTHONPATH": str(path)},
                                          cwd=path, capture_output=True, text=True,
                                          check=True)
                    row = json.loads(done.stdout.strip().splitlines()[-1])
                    if not Path(row["source"]).resolve().is_relative_to(path.resolve()):
                        raise SystemExit(f"imported {row['source']}, not {path}")
                    got[name].append(row["rows"])
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=False)
    print(f"PRT on workspace 3, seeds 0-{seeds - 1}, {rounds} alternating rounds, "
          f"load average {os.getloadavg()[0]:.2f}")
    medians = {}
    for name, runs in got.items():
        per_seed = [statistics.median(run[s][0] for run in runs) for s in range(seeds)]
        medians[name] = (statistics.median(per_seed), sum(per_seed))
        print(f"{name:>10}: per seed " + ", ".join(f"{t:.3f}" for t in per_seed)
              + f" s; median {medians[name][0]:.3f} s, sum {medians[name][1]:.3f} s")
    same = all(got["current"][0][s][1:] == got[ref][0][s][1:] for s in range(seeds))
    print(f"same plans (steps, iterations): {same}")
    worst = max(statistics.median(run[s][0] for run in got["current"]) for s in range(seeds))
    print(f"target workspace 3 worst <= {TARGET_WORST_S} s: "
          f"{'met' if worst <= TARGET_WORST_S else 'NOT met'} ({worst:.3f} s)")
    print(f"ratio current / {ref}: median {medians['current'][0] / medians[ref][0]:.2f}, "
          f"sum {medians['current'][1] / medians[ref][1]:.2f}")
    print(f"target workspace 3 median <= {TARGET_MEDIAN_S} s: "
          f"{'met' if medians['current'][0] <= TARGET_MEDIAN_S else 'NOT met'} "
          f"({medians['current'][0]:.3f} s)")
    print_grid_load()


_LOAD_CHILD = """
import time
import numpy, scipy.spatial
t = time.perf_counter()
from prtv_bench.search import grid_index
grid_index._functions()
print(time.perf_counter() - t, grid_index._state)
"""


def print_grid_load(repeats: int = 3) -> None:
    """The one-time cost, in a fresh process, of the compiled grid index that a search
    moves to once its tree is large (numba's import and cache load): the first such
    search of a process (seed 0 here) has it in its plan_time_s."""
    times, state = [], "?"
    for _ in range(repeats):
        done = subprocess.run([sys.executable, "-c", _LOAD_CHILD], cwd=ROOT,
                              capture_output=True, text=True, check=True)
        value, state = done.stdout.split()
        times.append(float(value))
    print(f"one-time load of the grid index ({state}) in a fresh process: median "
          f"{statistics.median(times):.3f} s of {repeats}; it is in the plan_time_s of the "
          "first search of a process whose tree outgrows the KD-tree index (seed 0 here)")


def index_ab(rounds: int) -> None:
    """The grid against the KD-tree index, in this process (see the module docstring)."""
    from prtv_bench.locomotion import kernels
    from prtv_bench.search import grid_index, tree

    kernels.backend()                       # numba loaded, as in a batch worker
    if grid_index._functions() is None:
        raise SystemExit("numba is off or unavailable: there is no grid to compare")
    ws1 = [load_workspace(ROOT / "workspaces" / "ws1_random_circles.yaml", condition=c)
           for c in range(10)]
    ws3 = [load_workspace(ROOT / "workspaces" / "ws3_two_passages.yaml")]
    sets = {"prt, workspace 1": ("prt", ws1, range(2)),
            "prt-stopover, workspace 1": ("prt-stopover", ws1, range(2)),
            "prt, workspace 3": ("prt", ws3, range(5))}
    default = tree._GRID_FROM
    cpu: dict[tuple[str, str], list[float]] = {}
    for r in range(rounds):
        for mode in (["grid", "kd-tree"] if r % 2 == 0 else ["kd-tree", "grid"]):
            tree._GRID_FROM = default if mode == "grid" else 1 << 62
            for name, (planner, worlds, seeds) in sets.items():
                t = time.process_time()
                for ws in worlds:
                    for seed in seeds:
                        rng = run_generator(0, spawn_key_for(planner, ws.name, ws.condition,
                                                             seed))
                        run_planner(ws, planner, PlannerParams(), rng, seed=seed)
                cpu.setdefault((name, mode), []).append(time.process_time() - t)
    tree._GRID_FROM = default
    print(f"the two indexes, {rounds} alternating rounds, numba loaded, load average "
          f"{os.getloadavg()[0]:.2f}")
    for name in sets:
        grid = statistics.median(cpu[(name, "grid")])
        kd = statistics.median(cpu[(name, "kd-tree")])
        print(f"  {name:26s} grid {grid:6.3f} s, KD-tree {kd:6.3f} s CPU; ratio {grid / kd:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="workspace 3 seeds 0..N-1")
    ap.add_argument("--conditions", type=int, default=5,
                    help="workspace 1 conditions 0..N-1 (seed 0)")
    ap.add_argument("--repeat", type=int, default=1, help="repeats per run (median)")
    ap.add_argument("--plain-rng", action="store_true",
                    help="numpy.random.default_rng(seed) instead of the batch streams")
    ap.add_argument("--baseline", metavar="REF",
                    help="also time git revision REF, alternating (workspace 3 only)")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (--baseline)")
    ap.add_argument("--index-ab", action="store_true",
                    help="the grid against the KD-tree index, in this process")
    args = ap.parse_args()
    if args.index_ab:
        index_ab(max(args.rounds, 1))
        return
    if args.baseline:
        compare_with_baseline(args.baseline, max(args.rounds, 1), max(args.seeds, 1))
        return
    print(f"PRT search speed, one core, load average {os.getloadavg()[0]:.2f}")
    ws3 = load_workspace(ROOT / "workspaces" / "ws3_two_passages.yaml")
    print("workspace 3 (two passages):")
    w3 = [measure(f"seed {s}", ws3, s, args.repeat, args.plain_rng)
          for s in range(args.seeds)]
    med3 = worst3 = float("nan")
    if w3:
        med3, worst3 = summary("workspace 3", [w for w, _ in w3], [c for _, c in w3])
    print("workspace 1 (random circles), seed 0:")
    w1 = []
    for c in range(args.conditions):
        ws1 = load_workspace(ROOT / "workspaces" / "ws1_random_circles.yaml", condition=c)
        w1.append(measure(f"condition {c}", ws1, 0, args.repeat, args.plain_rng))
    if w1:
        summary("workspace 1", [w for w, _ in w1], [c for _, c in w1])
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    if not w3:
        print("targets: workspace 3 not run")
        return
    print(f"target workspace 3 median <= {TARGET_MEDIAN_S} s: "
          f"{'met' if med3 <= TARGET_MEDIAN_S else 'NOT met'} ({med3:.3f} s)")
    print(f"target workspace 3 worst  <= {TARGET_WORST_S} s: "
          f"{'met' if worst3 <= TARGET_WORST_S else 'NOT met'} ({worst3:.3f} s)")
    print_grid_load()


if __name__ == "__main__":
    main()
