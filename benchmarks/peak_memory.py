"""Peak memory (RSS) of planner runs, one fresh process per run (robustness: memory).

Usage: python benchmarks/peak_memory.py [--time-limit 300] [--jobs 2] [--skip-quick-config]

Each run is a child interpreter (``--child``) that loads the workspace, plans (and, for a
quick-config-like PRT-V run, simulates the locomotion), then reports its own
``resource.getrusage(RUSAGE_SELF).ru_maxrss``: the high-water mark of that process, i.e.
what one batch worker needs for that run. Measured:

(a) PRT on conditions 0-19 of workspace 1 (every condition, to find the longest run);
(b) a quick-config-like set: prt, prt-stopover, prt-v on ws1 conditions 0-2, ws2 and ws3
    (PRT-V plans also simulated, as configs/quick.yaml does);
(c) when the batch runner and configs/quick.yaml exist: the real
    ``prtv-bench run configs/quick.yaml --jobs 1 --out TMP`` in a subprocess, its peak RSS
    (largest process of its tree, from RUSAGE_CHILDREN, and the sampled sum over the tree).

Target: <= 1 GiB per worker. Also prints the interpreter+imports baseline.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WS = ROOT / "workspaces"
TARGET_MIB = 1024.0


# ------------------------------------------------------------------ child side
def child(spec: dict) -> dict:
    t0 = time.perf_counter()
    import numpy as np

    from prtv_bench.params import PlannerParams
    from prtv_bench.planners import run_planner
    from prtv_bench.workspace.loader import load_workspace

    out = {**spec, "status": "", "plan_time_s": 0.0, "steps": 0, "sim_s": None}
    if spec.get("baseline"):
        import prtv_bench.locomotion.rolling  # noqa: F401 - what a worker imports
        import prtv_bench.search.prtv  # noqa: F401
    else:
        ws = load_workspace(ROOT / spec["workspace"], condition=spec.get("condition"))
        plan = run_planner(ws, spec["planner"], PlannerParams(),
                           np.random.default_rng([spec.get("seed", 0), ws.condition or 0]),
                           seed=spec.get("seed", 0), time_limit_s=spec["time_limit_s"])
        out.update(status=plan.status, plan_time_s=plan.plan_time_s, steps=plan.steps,
                   reason=plan.reason, tree_size=plan.tree_size, iterations=plan.iterations)
        if spec.get("simulate") and plan.success:
            from prtv_bench.locomotion import simulate_plan

            s0 = time.perf_counter()
            simulate_plan(plan, workspace=ws)
            out["sim_s"] = time.perf_counter() - s0
    out["maxrss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out["wall_s"] = time.perf_counter() - t0
    return out


# ------------------------------------------------------------------ parent side
def run_child(spec: dict) -> dict:
    proc = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)],
                          capture_output=True, text=True, cwd=ROOT)
    if proc.returncode != 0:
        return {**spec, "status": f"child exit {proc.returncode}",
                "reason": (proc.stderr.strip().splitlines() or [""])[-1],
                "maxrss_mib": float("nan"), "plan_time_s": float("nan"), "steps": 0}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_all(specs: list[dict], jobs: int) -> list[dict]:
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(run_child, specs))


def _label(r: dict) -> str:
    ws = Path(r["workspace"]).stem.split("_")[0]
    cond = f" c{r['condition']}" if r.get("condition") is not None else ""
    return f"{r['planner']:13s} {ws}{cond}"


def table(rows: list[dict]) -> None:
    print(f"  {'run':22s} {'status':8s} {'plan s':>8s} {'sim s':>6s} {'steps':>6s} "
          f"{'tree':>7s} {'peak RSS MiB':>13s}")
    for r in rows:
        sim = f"{r['sim_s']:6.1f}" if r.get("sim_s") is not None else "     -"
        print(f"  {_label(r):22s} {r['status']:8s} {r['plan_time_s']:8.2f} {sim} "
              f"{r['steps']:6d} {r.get('tree_size', 0):7d} {r['maxrss_mib']:13.1f}")


def _tree_rss_mib(root_pid: int) -> float:
    """Sum of RSS over ``root_pid`` and its descendants (from /proc), in MiB."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            ppid, pages = int(fields[1]), int(fields[21])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry))
        rss[int(entry)] = pages
    total, todo = 0, [root_pid]
    while todo:
        pid = todo.pop()
        total += rss.get(pid, 0)
        todo += children.get(pid, [])
    return total * os.sysconf("SC_PAGE_SIZE") / 2**20


def quick_config(jobs: int) -> dict | None:
    config = ROOT / "configs" / "quick.yaml"
    try:
        import prtv_bench.runner.batch  # noqa: F401
    except ImportError:
        return None
    if not config.is_file():
        return None
    with tempfile.TemporaryDirectory() as out:
        # a helper interpreter runs the command and reports RUSAGE_CHILDREN (the largest
        # process of the command's tree that was waited for), untouched by our own children
        helper = ("import resource, subprocess, sys, json\n"
                  "p = subprocess.Popen(sys.argv[1:])\n"
                  "print(p.pid, flush=True)\n"
                  "rc = p.wait()\n"
                  "print(json.dumps({'rc': rc, 'maxrss_mib': resource.getrusage("
                  "resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))\n")
        cmd = [sys.executable, "-c", helper, sys.executable, "-m", "prtv_bench", "run",
               str(config), "--jobs", str(jobs), "--out", out, "-q"]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, cwd=ROOT)
        pid = int(proc.stdout.readline())
        peak_tree = 0.0
        while proc.poll() is None:
            peak_tree = max(peak_tree, _tree_rss_mib(pid))
            time.sleep(0.2)
        wall = time.perf_counter() - t0
        res = json.loads(proc.stdout.read().strip().splitlines()[-1])
        n_runs = None
        runs_csv = Path(out) / "runs.csv"
        if runs_csv.is_file():
            n_runs = sum(1 for _ in runs_csv.open()) - 1
        return {**res, "wall_s": wall, "tree_peak_mib": peak_tree, "runs": n_runs,
                "jobs": jobs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--time-limit", type=float, default=300.0,
                    help="Per-run limit in seconds (default 300).")
    ap.add_argument("--jobs", type=int, default=2, help="Child processes at a time.")
    ap.add_argument("--conditions", type=int, default=20)
    ap.add_argument("--skip-quick-config", action="store_true")
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return

    ws1 = "workspaces/ws1_random_circles.yaml"
    base = run_child({"baseline": True, "workspace": ws1, "planner": "-",
                      "time_limit_s": 0})
    print(f"baseline (interpreter + prtv_bench planner and locomotion imports): "
          f"{base['maxrss_mib']:.1f} MiB\n")

    print(f"(a) PRT on workspace 1, conditions 0-{args.conditions - 1}, time limit "
          f"{args.time_limit:g} s, one process each")
    prt = run_all([{"workspace": ws1, "condition": c, "planner": "prt",
                    "time_limit_s": args.time_limit} for c in range(args.conditions)],
                  args.jobs)
    table(prt)
    longest = max(prt, key=lambda r: r["plan_time_s"])
    heaviest = max(prt, key=lambda r: r["maxrss_mib"])
    print(f"  longest PRT run: condition {longest['condition']}, {longest['status']} in "
          f"{longest['plan_time_s']:.1f} s, peak RSS {longest['maxrss_mib']:.1f} MiB")
    print(f"  largest peak RSS: condition {heaviest['condition']}, "
          f"{heaviest['maxrss_mib']:.1f} MiB\n")

    print("(b) quick-config-like set: 3 planners x (ws1 c0-2, ws2, ws3), PRT-V simulated")
    specs = []
    for planner in ("prt", "prt-stopover", "prt-v"):
        for ws, cond in ((ws1, 0), (ws1, 1), (ws1, 2), ("workspaces/ws2_zigzag.yaml", None),
                         ("workspaces/ws3_two_passages.yaml", None)):
            specs.append({"workspace": ws, "condition": cond, "planner": planner,
                          "time_limit_s": min(args.time_limit, 30.0),
                          "simulate": planner == "prt-v"})
    quick = run_all(specs, args.jobs)
    table(quick)
    top = max(quick, key=lambda r: r["maxrss_mib"])
    print(f"  largest peak RSS: {_label(top).strip()}, {top['maxrss_mib']:.1f} MiB\n")

    worst = max(r["maxrss_mib"] for r in prt + quick)
    if not args.skip_quick_config:
        res = quick_config(jobs=1)
        if res is None:
            print("(c) configs/quick.yaml or the batch runner not present: skipped\n")
        else:
            print(f"(c) prtv-bench run configs/quick.yaml --jobs 1: exit {res['rc']}, "
                  f"{res['runs']} runs in {res['wall_s']:.1f} s; peak RSS of the largest "
                  f"process {res['maxrss_mib']:.1f} MiB, sampled peak of the whole process "
                  f"tree {res['tree_peak_mib']:.1f} MiB\n")
            worst = max(worst, res["maxrss_mib"])
    verdict = "within" if worst <= TARGET_MIB else "OVER"
    print(f"worst per-process peak: {worst:.1f} MiB ({verdict} the {TARGET_MIB:.0f} MiB "
          f"per-worker target)")


if __name__ == "__main__":
    main()
