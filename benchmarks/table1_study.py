"""Wall time of the Table I study, as `prtv-bench run` runs it (target: "the whole Table I
study in three minutes on two cores").

    python benchmarks/table1_study.py [--config configs/table1.yaml] [--out DIR] [--jobs N]

The study runs in two stages into one results folder, each one ``prtv-bench run`` process
timed as a whole (wall clock, and the CPU time of it and its workers):

1. **the 400 runs of the original target**: the config when the three-minute target was set had four
   planners (PRT, PRT w/ stopover, PRT-V, PRT-V with ``prune_narrow`` off) on workspace 1
   (20 conditions x 5 seeds); this stage runs the current config's entries of those four
   labels on workspace 1 only (a config derived from ``--config``, written to a temporary
   folder);
2. **the rest of the current config**: ``prtv-bench run`` of ``--config`` itself on the same
   folder, which resumes and runs only the runs stage 1 did not (workspaces 2 and 3, the
   paper-rules PRT-V and ``prt-va``, added with the executable step rules).

Printed: each stage's runs, wall and CPU time, the load average before and after, the
total, and the verdict against 180 s for stage 1 (the original target's study) and for the total.
The results folder (``--out``, default a temporary one that is removed) holds the whole
study, the same rows as one ``prtv-bench run`` of the config (a run's result does not
depend on which other runs a config holds), so ``prtv-bench compare`` can check it against
``results/table1``. This machine's speed drifts by up to 1.9x between runs; the load
average says whether others shared it.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
#: the planners of configs/table1.yaml when the three-minute target was set (commit 5d24503)
TARGET400_LABELS = ("PRT", "PRT w/ stopover", "PRT-V", "PRT-V (prune_narrow off)")
TARGET400_WORKSPACE = "ws1_random_circles"
TARGET_S = 180.0


def target400_config(config: Path, folder: Path) -> Path:
    """The part of ``config`` the original target timed, as a config file in ``folder``."""
    data = yaml.safe_load(config.read_text())
    base = config.parent
    workspaces = []
    for entry in data["workspaces"]:
        entry = dict(entry) if isinstance(entry, dict) else {"path": entry}
        entry["path"] = str((base / entry["path"]).resolve())
        if TARGET400_WORKSPACE in Path(entry["path"]).name:
            workspaces.append(entry)
    planners = [p for p in data["planners"] if p.get("label") in TARGET400_LABELS]
    if len(planners) != len(TARGET400_LABELS) or not workspaces:
        raise SystemExit(f"{config}: expected the planners {TARGET400_LABELS} and "
                         f"{TARGET400_WORKSPACE}; found {[p.get('label') for p in planners]}")
    data.update(workspaces=workspaces, planners=planners, name=f"{data['name']}-target400")
    out = folder / "target400.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def timed_run(config: Path, out: Path, jobs: int | None, force: bool) -> tuple[float, float]:
    """(wall s, CPU s of the process and its workers) of one ``prtv-bench run``."""
    cmd = [sys.executable, "-m", "prtv_bench", "run", str(config), "--out", str(out), "-q"]
    if jobs:
        cmd += ["--jobs", str(jobs)]
    if force:
        cmd.append("--force")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def count_runs(out: Path) -> int:
    import pandas as pd

    return len(pd.read_parquet(out / "runs.parquet"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "table1.yaml")
    ap.add_argument("--out", type=Path, help="results folder to keep (default: temporary)")
    ap.add_argument("--jobs", type=int, help="worker processes (default: the config's)")
    args = ap.parse_args(argv)
    config = args.config.resolve()
    with tempfile.TemporaryDirectory(prefix="table1-study-") as tmp:
        folder = Path(tmp)
        out = args.out.resolve() if args.out else folder / "results"
        print(f"{config.name}: {os.cpu_count()} cores, load average "
              f"{os.getloadavg()[0]:.2f}", flush=True)
        wall1, cpu1 = timed_run(target400_config(config, folder), out, args.jobs, force=True)
        n1 = count_runs(out)
        print(f"stage 1, the {n1} runs of the original target: wall {wall1:.1f} s, "
              f"CPU {cpu1:.1f} s; "
              f"target {TARGET_S:.0f} s {'met' if wall1 <= TARGET_S else 'NOT met'}",
              flush=True)
        wall2, cpu2 = timed_run(config, out, args.jobs, force=False)
        n2 = count_runs(out) - n1
        print(f"stage 2, the other {n2} runs of {config.name}: wall {wall2:.1f} s, "
              f"CPU {cpu2:.1f} s", flush=True)
        total = wall1 + wall2
        print(f"whole study ({n1 + n2} runs): wall {total:.1f} s ({int(total // 60)} min "
              f"{total % 60:.0f} s), CPU {cpu1 + cpu2:.1f} s; target {TARGET_S:.0f} s "
              f"{'met' if total <= TARGET_S else 'NOT met'}; load average after "
              f"{os.getloadavg()[0]:.2f}")
        if args.out is None:
            shutil.rmtree(out, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
