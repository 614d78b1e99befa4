"""Fixtures of the peers / export / report tests.

A tiny results folder (docs/formats.md §5) is built by hand, so that the export and report tests do
not depend on the runner: 3 instances (ws1 conditions 0 and 1, ws2) x 3 planners x 3 seeds,
with a timeout, two failures and two errors, a meta.json, table1.csv/md and matplotlib PNGs.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

PLANNERS = ("prt", "prt-v", "ompl-rrtconnect")
SEEDS = (0, 1, 2)
#: (workspace, condition): ws1 is generated (conditions 0 and 1), ws2 is not
INSTANCES = (("ws1_random_circles", 0), ("ws1_random_circles", 1), ("ws2_zigzag", None))


def make_runs(*, sweep: bool = False) -> pd.DataFrame:
    rng = np.random.default_rng(7)
    rows = []
    alphas = (0.3, 0.5) if sweep else (0.5,)
    for ws, cond in INSTANCES:
        for planner in PLANNERS:
            for alpha in alphas:
                for seed in SEEDS:
                    ompl = planner.startswith("ompl-")
                    status, reason, error = "solved", "", ""
                    if planner == "prt" and ws == "ws2_zigzag" and seed == 1:
                        status, reason = "timeout", "time limit exceeded"
                    if planner == "prt" and cond == 1 and seed == 2:
                        status, reason = "failed", "no roadmap path"
                    if planner == "prt-v" and cond == 0 and seed == 2:
                        status, error = "error", "RuntimeError: worker killed; a = b; c"
                    ok = status == "solved"
                    steps = int(rng.integers(4, 9) if ompl else rng.integers(50, 600))
                    rows.append({
                        "run_id": f"{planner}/{ws}/{cond}/{seed}/{alpha}",
                        "planner": planner, "workspace": ws, "condition": cond, "seed": seed,
                        "status": status, "success": ok,
                        "plan_time_s": float(rng.uniform(0.01, 0.2) if ompl
                                             else rng.uniform(0.02, 3.0)),
                        "steps": steps if ok else 0,
                        "iterations": int(rng.integers(100, 5000)),
                        "tree_size": int(rng.integers(10, 900)),
                        "resets": 0 if ompl else int(rng.integers(0, 3)),
                        "backtracks": 0,
                        "n_stopovers": 0 if ompl or planner == "prt" else 5,
                        "min_nominal_length": None if ompl else 0.2,
                        "max_nominal_length": None if ompl else (0.2 if planner == "prt"
                                                                  else 2.5),
                        "path_length_m": float(rng.uniform(50, 70)) if ok else 0.0,
                        "locomotion_time_s": None if ompl or not ok else float(steps * 2.0),
                        "locomotion_feasible": None if ompl or not ok else True,
                        "error": error, "reason": reason,
                        "alpha": alpha, "mixing_factor": 0.3,
                        "disk_radius_m": 0.1355 if ompl else None,
                    })
    return pd.DataFrame(rows)


def make_results_folder(folder: Path, *, sweep: bool = False, csv_only: bool = False,
                        figures: bool = True) -> Path:
    """Write runs.parquet (unless ``csv_only``), runs.csv, meta.json, table1.* and PNGs."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    runs = make_runs(sweep=sweep)
    if not csv_only:
        runs.to_parquet(folder / "runs.parquet")
    runs.to_csv(folder / "runs.csv", index=False)
    meta = {
        "config": {"name": "tiny", "time_limit_s": 60.0, "seeds": list(SEEDS),
                   "planners": [{"name": p} for p in PLANNERS],
                   "workspaces": ["ws1_random_circles.yaml", "ws2_zigzag.yaml"],
                   **({"sweep": {"alpha": [0.3, 0.5]}} if sweep else {})},
        "version": "0.1.0", "seeds": list(SEEDS),
        "machine": {"hostname": "test host", "cpu_count": 2, "python": "3.11"},
        "created": "2025-01-02T03:04:05+00:00",
    }
    (folder / "meta.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
    table = (runs.groupby("planner", sort=False)
             .agg(success_ratio=("success", "mean"), time_mean=("plan_time_s", "mean"),
                  steps_mean=("steps", "mean")).reset_index())
    table.to_csv(folder / "table1.csv", index=False)
    (folder / "table1.md").write_text(table.to_markdown(index=False) if _has_tabulate()
                                      else table.to_string(index=False), encoding="utf-8")
    if figures:
        fig_dir = folder / "figures"
        fig_dir.mkdir(exist_ok=True)
        names = ["table1_comparison", "time_distribution"]
        if sweep:
            names.append("sweep_alpha_mixing_factor_heatmap")
        for name in names:
            fig, ax = plt.subplots(figsize=(3, 2))
            ax.bar(list(PLANNERS), [1, 2, 3])
            ax.set_title(name)
            fig.savefig(fig_dir / f"{name}.png", dpi=60)
            plt.close(fig)
    return folder


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture
def results_dir(tmp_path: Path) -> Path:
    return make_results_folder(tmp_path / "results")


@pytest.fixture
def sweep_results_dir(tmp_path: Path) -> Path:
    return make_results_folder(tmp_path / "sweep", sweep=True)


@pytest.fixture
def build_results():
    """The folder builder itself, for tests that need a variant."""
    return make_results_folder


def benchmark_statistics_command() -> list[str]:
    """OMPL's ompl_benchmark_statistics: the console script the ompl wheel installs next to
    this Python, else the same module run with it."""
    script = Path(sys.executable).with_name("ompl_benchmark_statistics")
    if script.exists():
        return [str(script)]
    found = shutil.which("ompl_benchmark_statistics")
    if found:
        return [found]
    return [sys.executable, "-m", "ompl.ompl_benchmark_statistics"]


#: CI sets this to 1 so that a missing ompl fails the OMPL tests instead of skipping them
REQUIRE_OMPL = os.environ.get("PRTV_BENCH_REQUIRE_OMPL") == "1"


def need_ompl() -> None:
    """Skip without the ompl extra, or fail when PRTV_BENCH_REQUIRE_OMPL=1."""
    if REQUIRE_OMPL:
        import ompl  # noqa: F401  (ImportError fails the test / the collection)
    else:
        pytest.importorskip("ompl")


@pytest.fixture
def ompl_benchmark_statistics():
    """Run ``ompl_benchmark_statistics -d DB LOG...``; returns the CompletedProcess."""
    need_ompl()

    def run(db: Path, *logs: Path) -> subprocess.CompletedProcess:
        cmd = [*benchmark_statistics_command(), "-d", str(db), *map(str, logs)]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)

    return run
