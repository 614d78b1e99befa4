"""CPU time of a sample of Table I's runs, this checkout against a git revision, both codes
in one process, run by run interleaved (target: the Table I study in three minutes).

    python benchmarks/table1_ab.py --baseline REF [--every 20] [--rounds 5]
                                   [--config configs/table1.yaml]
    python benchmarks/table1_ab.py --baseline REF --plan plan.json [--rounds 15]

This machine's speed swings by up to 1.9x within minutes, and even two subprocesses run at
the same time on one core each (``table1_speed.py --paired``) gave round ratios of
0.62-1.33 for the same two codes. Here the baseline's package (``git archive REF
prtv_bench``, unpacked to a temporary folder and imported as ``prtv_bench_baseline``: every
``prtv_bench`` name in its sources renamed) is loaded beside this checkout's, and each run
of the sample (every ``--every``-th run of the config's matrix in canonical order, the way
the batch worker executes it: plan, then simulate every solved plan) is executed by both
codes one right after the other (the order flips every round), so both see the same
moment of the machine. Before the rounds, each code executes the whole sample once
untimed (numba's compile or cache load, first-call costs). Printed: each round's CPU time
(process time) per code and their ratio, the median and quartiles of the ratios, the
simulation's share and time per support polygon of the current code per planner, and
whether both codes gave the same rows (steps, locomotion verdict and time).

The renaming covers the package's own imports; a config that loads plugins by entry point
would load them against the current package in both codes (``configs/table1.yaml`` has
none).

``--plan FILE`` times the simulation of one plan file instead (the default locomotion
parameters, as ``prtv-bench simulate`` rolls it), both codes one right after the other in
every round; printed the same way, with whether both codes gave the same locomotion time.
"""

from __future__ import annotations

import argparse
import importlib
import io
import os
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "prtv_bench_baseline"
_NAME = re.compile(r"\bprtv_bench\b")


def unpack_baseline(ref: str, dest: Path) -> None:
    """The package of git revision ``ref`` under ``dest`` as ``prtv_bench_baseline``."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "prtv_bench"],
                          check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(dest, filter="data")
    (dest / "prtv_bench").rename(dest / BASELINE)
    for path in (dest / BASELINE).rglob("*.py"):
        path.write_text(_NAME.sub(BASELINE, path.read_text()))


def check_sources(baseline_root: Path) -> None:
    """Exit when a module of either code was imported from the other's folder (a name the
    renaming missed would run the current code twice and time nothing)."""
    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if not path or name.split(".")[0] not in ("prtv_bench", BASELINE):
            continue
        inside = Path(path).resolve().is_relative_to(baseline_root.resolve())
        if inside != name.startswith(BASELINE):
            raise SystemExit(f"{name} was imported from {path}")


def load_code(package: str, config: Path, every: int):
    """(execute_run, the sampled run specs) of one package."""
    runner = importlib.import_module(f"{package}.runner.config")
    runs = importlib.import_module(f"{package}.runner.runs")
    worker = importlib.import_module(f"{package}.runner.worker")
    specs = runs.expand_runs(runner.load_run_config(config))[::every]
    return worker.execute_run, specs


def plan_ab(baseline: str, baseline_root: Path, plan_file: Path, rounds: int) -> int:
    """The ``--plan`` mode: one plan file rolled by both codes, interleaved."""
    codes = {}
    for name, package in (("current", "prtv_bench"), (baseline, BASELINE)):
        loc = importlib.import_module(f"{package}.locomotion")
        plan = importlib.import_module(f"{package}.plan").read_plan(plan_file)
        args = (plan, loc.LocomotionParams(), loc.workspace_of(plan, source=str(plan_file)))
        codes[name] = (loc.simulate_plan, args, loc.simulate_plan(*args))   # warm-up
    check_sources(baseline_root)
    (_, _, a), (_, _, b) = codes.values()
    names = list(codes)
    cpu: dict[str, list[float]] = {name: [] for name in names}
    for r in range(rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            simulate, args, _ = codes[name]
            t = time.process_time()
            simulate(*args)
            cpu[name].append(time.process_time() - t)
    ratios = [x / y for x, y in zip(cpu["current"], cpu[baseline], strict=True)]
    quart = statistics.quantiles(ratios, n=4) if rounds > 1 else [ratios[0]] * 3
    steps = len(codes["current"][1][0].polygons)
    print(f"{plan_file.name}: {steps} polygons, {rounds} rounds, load average "
          f"{os.getloadavg()[0]:.2f}")
    for name in names:
        med = statistics.median(cpu[name])
        print(f"{name:>10}: CPU median {med:.3f} s ({med / steps * 1e3:.2f} ms per polygon)")
    print(f"ratio current / {baseline}: median {statistics.median(ratios):.3f} (quartiles "
          f"{quart[0]:.3f}-{quart[2]:.3f})")
    print("same locomotion time and verdict:",
          a.metrics["locomotion_time_s"] == b.metrics["locomotion_time_s"]
          and a.feasible == b.feasible)
    return 0


def _same(a: dict, b: dict) -> bool:
    keys = ("success", "steps", "locomotion_feasible", "locomotion_time_s")
    return all(a.get(k) == b.get(k) or (a.get(k) != a.get(k) and b.get(k) != b.get(k))
               for k in keys)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, help="git revision to compare with")
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "table1.yaml")
    ap.add_argument("--every", type=int, default=20, help="take every N-th run (>= 1)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (>= 1)")
    ap.add_argument("--plan", type=Path, help="time the simulation of this plan file")
    args = ap.parse_args(argv)
    if args.every < 1 or args.rounds < 1:
        ap.error("--every and --rounds must be >= 1")
    config = args.config.resolve()
    with tempfile.TemporaryDirectory(prefix="table1-ab-") as tmp:
        unpack_baseline(args.baseline, Path(tmp))
        sys.path.insert(0, tmp)
        if args.plan is not None:
            return plan_ab(args.baseline, Path(tmp), args.plan.resolve(), args.rounds)
        codes = {"current": load_code("prtv_bench", config, args.every),
                 args.baseline: load_code(BASELINE, config, args.every)}
        first = {name: [run(spec) for spec in specs] for name, (run, specs) in codes.items()}
        check_sources(Path(tmp))        # after the first runs: most imports are lazy
        names = list(codes)
        count = len(codes["current"][1])
        per_round: dict[str, list[float]] = {name: [] for name in names}
        sim = defaultdict(list)          # planner -> [(simulate s, polygons)] of the current
        plan_s = sim_s = 0.0
        for r in range(args.rounds):
            cpu = dict.fromkeys(names, 0.0)
            for i in range(count):
                for name in (names if (r + i) % 2 == 0 else names[::-1]):
                    run, specs = codes[name]
                    t = time.process_time()
                    row = run(specs[i])
                    cpu[name] += time.process_time() - t
                    if name == "current" and r == 0:
                        plan_s += row.get("plan_time_s") or 0.0
                        sim_s += row.get("simulate_time_s") or 0.0
                        if row.get("simulate_time_s") and row.get("steps"):
                            sim[row["planner"]].append((row["simulate_time_s"], row["steps"]))
            for name in names:
                per_round[name].append(cpu[name])
            print(f"round {r + 1}: current {cpu['current']:.1f} s, {args.baseline} "
                  f"{cpu[args.baseline]:.1f} s CPU, ratio "
                  f"{cpu['current'] / cpu[args.baseline]:.3f}", flush=True)
    ratios = [a / b for a, b in zip(per_round["current"], per_round[args.baseline],
                                    strict=True)]
    same = sum(_same(a, b) for a, b in zip(first["current"], first[args.baseline],
                                            strict=True))
    print(f"\n{count} runs (every {args.every}th of {config.name}), {args.rounds} rounds, "
          f"load average {os.getloadavg()[0]:.2f}")
    for name in names:
        print(f"{name:>10}: CPU median {statistics.median(per_round[name]):.1f} s")
    quart = (statistics.quantiles(ratios, n=4) if len(ratios) > 1 else [ratios[0]] * 3)
    print(f"ratio current / {args.baseline}: median {statistics.median(ratios):.3f} "
          f"(quartiles {quart[0]:.3f}-{quart[2]:.3f}; rounds "
          f"{', '.join(f'{x:.3f}' for x in ratios)})")
    print(f"same rows (steps, locomotion verdict and time): {same} of {count}")
    pairs = list(zip(first["current"], first[args.baseline], strict=True))
    verdicts = sum(a.get("locomotion_feasible") == b.get("locomotion_feasible")
                   for a, b in pairs)
    changes = [a["locomotion_time_s"] / b["locomotion_time_s"] - 1 for a, b in pairs
               if (a.get("locomotion_time_s") or 0) > 0 and (b.get("locomotion_time_s") or 0) > 0]
    sizes = [abs(c) for c in changes]
    print(f"same locomotion verdict: {verdicts} of {count}"
          + (f"; locomotion time current / {args.baseline} - 1: median "
             f"{statistics.median(changes):+.4f}, |median| {statistics.median(sizes):.4f}, "
             f"largest |.| {max(sizes):.4f} ({len(changes)} rows)" if changes else ""))
    print(f"current code, round 1: planning {plan_s:.1f} s, simulation {sim_s:.1f} s")
    for planner, items in sorted(sim.items()):
        per_polygon = [t / n * 1e3 for t, n in items]
        print(f"  {planner:>28}: simulation per support polygon, median of "
              f"{len(items)} plans {statistics.median(per_polygon):.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
