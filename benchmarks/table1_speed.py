"""CPU time of a sample of Table I's runs, this checkout against a git revision, in one
invocation (target: the Table I study in three minutes on two cores).

    python benchmarks/table1_speed.py --baseline REF [--every 10] [--rounds 3]
                                      [--config configs/table1.yaml] [--paired]

The whole study takes minutes and this machine's speed drifts by up to 1.9x from one run
to the next, so two studies run at different times do not compare codes. This script
takes every ``--every``-th run of the config's run matrix (in its canonical order: every
planner, workspace and condition is sampled), and executes exactly those runs the way the
batch worker does (``execute_run``: plan, then simulate every solved plan) in one
subprocess per checkout, alternating the checkouts round by round (the order flips every
round), so both codes see the same machine. Each subprocess first executes one run
untimed (imports, numba's compile or cache load). Printed per checkout: the median over
the rounds of the sample's CPU time (process time; the planning and simulation split
from the rows' own timers), the verdicts (solved, locomotion-feasible), and the ratio of
the medians, current / baseline. Multiplying a full study's wall time by that ratio
estimates the study of the other code in the same phase of the machine.

``--paired`` runs the two checkouts' subprocesses *at the same time*, each pinned to a core
of its own (the cores swap every round), and prints each round's ratio and their median:
on this machine, whose speed swings by 1.5x within minutes, one round of the alternating
mode ran 15 s and the next 26 s, while the two halves of a pair see the same moment
(needs two cores; what one process does to the other's caches is the same both ways).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CHILD = """
import json, sys, time
import prtv_bench
from prtv_bench.runner.config import load_run_config
from prtv_bench.runner.runs import expand_runs
from prtv_bench.runner.worker import execute_run
specs = expand_runs(load_run_config(sys.argv[1]))[:: int(sys.argv[2])]
execute_run(specs[0])                       # warm-up: imports, numba
t = time.process_time()
rows = [execute_run(spec) for spec in specs]
cpu = time.process_time() - t
print(json.dumps({
    "cpu": cpu, "runs": len(rows),
    "plan": sum(r.get("plan_time_s") or 0.0 for r in rows),
    "simulate": sum(r.get("simulate_time_s") or 0.0 for r in rows),
    "solved": sum(bool(r.get("success")) for r in rows),
    "feasible": sum(bool(r.get("locomotion_feasible")) for r in rows),
    "source": prtv_bench.__file__}))
"""


def _start(path: Path, config: Path, every: int, core: int | None = None):
    env = {**os.environ, "PYTHONPATH": str(path)}

    def pin():
        os.sched_setaffinity(0, {core})

    return subprocess.Popen([sys.executable, "-c", _CHILD, str(config), str(every)],
                            env=env, cwd=path, stdout=subprocess.PIPE, text=True,
                            preexec_fn=pin if core is not None else None)


def _finish(proc, path: Path) -> dict:
    out, _ = proc.communicate()
    if proc.returncode:
        raise SystemExit(f"the run of {path} failed ({proc.returncode})")
    row = json.loads(out.strip().splitlines()[-1])
    if not Path(row["source"]).resolve().is_relative_to(path.resolve()):
        raise SystemExit(f"imported {row['source']}, not the checkout {path}")
    return row


def _child(path: Path, config: Path, every: int) -> dict:
    return _finish(_start(path, config, every), path)


def _paired_round(checkouts: dict[str, Path], config: Path, every: int,
                  r: int) -> dict[str, dict]:
    """Both checkouts at once, on cores 0 and 1 (swapped on odd rounds)."""
    names = list(checkouts)
    cores = [0, 1] if r % 2 == 0 else [1, 0]
    procs = {name: _start(checkouts[name], config, every, core)
             for name, core in zip(names, cores, strict=True)}
    return {name: _finish(proc, checkouts[name]) for name, proc in procs.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, help="git revision to compare with")
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "table1.yaml")
    ap.add_argument("--every", type=int, default=10, help="take every N-th run (>= 1)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (>= 1)")
    ap.add_argument("--paired", action="store_true",
                    help="run both checkouts at the same time, one core each")
    args = ap.parse_args(argv)
    if args.every < 1 or args.rounds < 1:
        ap.error("--every and --rounds must be >= 1")
    config = args.config.resolve()
    with tempfile.TemporaryDirectory(prefix="table1-speed-") as tmp:
        tree = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                        str(tree), args.baseline], check=True)
        try:
            checkouts = {"current": ROOT, args.baseline: tree}
            rows: dict[str, list[dict]] = {name: [] for name in checkouts}
            for r in range(args.rounds):
                if args.paired:
                    pair = _paired_round(checkouts, config, args.every, r)
                    for name, row in pair.items():
                        rows[name].append(row)
                    cur, base = pair["current"]["cpu"], pair[args.baseline]["cpu"]
                    print(f"round {r + 1}: current {cur:.1f} s, {args.baseline} {base:.1f} s "
                          f"CPU at the same time, ratio {cur / base:.3f}", flush=True)
                    continue
                order = list(checkouts) if r % 2 == 0 else list(checkouts)[::-1]
                for name in order:
                    rows[name].append(_child(checkouts[name], config, args.every))
                    last = rows[name][-1]
                    print(f"round {r + 1} {name:>10}: {last['cpu']:.1f} s CPU", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=False)
    first = rows["current"][0]
    print(f"\n{first['runs']} runs (every {args.every}th of {config.name}), "
          f"{args.rounds} alternating rounds, load average {os.getloadavg()[0]:.2f}")
    medians = {}
    for name, items in rows.items():
        med = statistics.median(item["cpu"] for item in items)
        medians[name] = med
        plan = statistics.median(item["plan"] for item in items)
        sim = statistics.median(item["simulate"] for item in items)
        print(f"{name:>10}: CPU median {med:.1f} s (planning {plan:.1f} s, simulation "
              f"{sim:.1f} s); solved {items[-1]['solved']}, locomotion-feasible "
              f"{items[-1]['feasible']}")
    print(f"ratio current / {args.baseline}: {medians['current'] / medians[args.baseline]:.2f}")
    if args.paired:
        ratios = [a["cpu"] / b["cpu"] for a, b in zip(rows["current"], rows[args.baseline],
                                                        strict=True)]
        print(f"paired: median of the rounds' ratios {statistics.median(ratios):.3f} "
              f"(rounds {', '.join(f'{x:.3f}' for x in ratios)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
