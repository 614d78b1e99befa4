"""The results folder of docs/formats.md §5: write it from the recorded rows, read it back.

``runs.parquet`` / ``runs.csv`` hold one row per run in the canonical run order, docs/formats.md §5
columns first, then the runner's bookkeeping (run id, seed entropy and spawn key, grid
point, timing), then ``param_<name>`` for every planner parameter used. Every file is
written atomically (temporary file + rename), so a crash never leaves a half-written one.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench.errors import ConfigError
from prtv_bench.results.tables import format_summary, is_sweep, summarize
from prtv_bench.runner.store import (
    RECORDS_FILE,
    atomic_output,
    atomic_write_text,
    json_default,
    read_records,
)

#: docs/formats.md §5 columns, in this order, first.
FORMAT_COLUMNS = [
    "planner", "workspace", "condition", "seed", "status", "success", "plan_time_s", "steps",
    "iterations", "tree_size", "resets", "backtracks", "n_stopovers", "min_nominal_length",
    "max_nominal_length", "path_length_m", "locomotion_time_s", "locomotion_feasible",
    "error",
]
EXTRA_COLUMNS = [
    "reason", "planner_label", "planner_base", "grid_point", "run_id", "run_index",
    "time_limit_s", "seed_entropy", "spawn_key", "locomotion_violations",
    "locomotion_landings", "locomotion_violated", "locomotion_member_travel_m",
    "locomotion_time_per_m", "locomotion_error", "plan_file", "wall_time_s",
    "simulate_time_s", "worker_pid", "finished_at",
]
INT_COLUMNS = ["condition", "seed", "steps", "iterations", "tree_size", "resets", "backtracks",
               "n_stopovers", "run_index", "locomotion_violations", "locomotion_landings",
               "worker_pid"]
FLOAT_COLUMNS = ["plan_time_s", "min_nominal_length", "max_nominal_length", "path_length_m",
                 "locomotion_time_s", "locomotion_member_travel_m", "locomotion_time_per_m",
                 "time_limit_s", "wall_time_s", "simulate_time_s"]
STR_COLUMNS = ["planner", "workspace", "status", "error", "reason", "planner_label",
               "planner_base", "grid_point", "run_id", "spawn_key", "locomotion_error",
               "locomotion_violated", "plan_file", "finished_at"]


def rows_to_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Rows (as recorded) -> a typed DataFrame in a fixed column order."""
    records = []
    for r in rows:
        r = dict(r)
        key = r.get("spawn_key")
        if isinstance(key, (list, tuple)):
            r["spawn_key"] = ",".join(str(int(k)) for k in key)
        records.append(r)
    df = pd.DataFrame.from_records(records)
    for col in FORMAT_COLUMNS + EXTRA_COLUMNS:
        if col not in df:
            df[col] = None
    params = sorted(c for c in df.columns if c.startswith("param_"))
    for c in params:  # list-valued parameters (ratio_band) as JSON text
        if df[c].map(lambda v: isinstance(v, (list, tuple))).any():
            df[c] = df[c].map(lambda v: json.dumps(list(v)) if isinstance(v, (list, tuple))
                              else v)
    rest = [c for c in df.columns if c not in FORMAT_COLUMNS + EXTRA_COLUMNS + params]
    df = df[FORMAT_COLUMNS + EXTRA_COLUMNS + params + rest]
    for c in INT_COLUMNS:
        df[c] = pd.array([None if _missing(v) else int(v) for v in df[c]], dtype="Int64")
    for c in FLOAT_COLUMNS:
        df[c] = pd.to_numeric(df[c], errors="coerce").astype("float64")
    for c in STR_COLUMNS:
        df[c] = df[c].map(lambda v: "" if _missing(v) else str(v)).astype(object)
    df["success"] = df["success"].map(lambda v: bool(v) if not _missing(v) else False)
    df["seed_entropy"] = df["seed_entropy"].map(lambda v: None if _missing(v) else str(v))
    df["locomotion_feasible"] = pd.array(
        [None if _missing(v) else bool(v) for v in df["locomotion_feasible"]],
        dtype="boolean")
    if "run_index" in df and df["run_index"].notna().all():
        df = df.sort_values("run_index", kind="stable")
    return df.reset_index(drop=True)


def _missing(v: Any) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA


def write_results_folder(out_dir: str | os.PathLike[str], rows: list[dict[str, Any]],
                         meta: dict[str, Any], *, figures: bool = True) -> pd.DataFrame:
    """Write runs.parquet, runs.csv, table1.csv, table1.md, meta.json and figures/."""
    out = Path(out_dir)
    df = rows_to_frame(rows)
    with atomic_output(out / "runs.parquet") as tmp:
        df.to_parquet(tmp, index=False)
    atomic_write_text(out / "runs.csv", df.to_csv(index=False, lineterminator="\n"))
    summary = summarize(df)
    limit = meta.get("time_limit_s")
    atomic_write_text(out / "table1.csv", format_summary(summary, "csv"))
    locomotion = (meta.get("config") or {}).get("locomotion")
    atomic_write_text(out / "table1.md", format_summary(summary, "markdown",
                                                        time_limit_s=limit,
                                                        locomotion=locomotion))
    if figures and len(df):
        from prtv_bench.plots.results import write_figures

        meta = dict(meta)
        meta["figures"] = [_relative(p, out) for p in write_figures(out, df, summary, meta)]
    atomic_write_text(out / "meta.json", json.dumps(meta, indent=1, default=json_default)
                      + "\n")
    return df


def _relative(path: str | os.PathLike[str], folder: Path) -> str:
    """``path`` relative to ``folder``, whichever of them is relative or absolute (the plan
    pictures come back resolved, the others under ``folder`` as given)."""
    try:
        return str(Path(path).resolve().relative_to(folder.resolve()))
    except ValueError:  # pragma: no cover - a figure outside the folder
        return str(path)


def load_results(path: str | os.PathLike[str]) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The runs of a results folder (runs.parquet, else runs.csv, else the durable
    runs.jsonl of a batch that was interrupted) and its meta.json (or {})."""
    folder = Path(path)
    if not folder.is_dir():
        raise ConfigError("not a results folder (no such directory)", file=str(path))
    meta: dict[str, Any] = {}
    if (folder / "meta.json").is_file():
        try:
            meta = json.loads((folder / "meta.json").read_text(encoding="utf-8"))
        except ValueError:
            meta = {}
    try:
        if (folder / RECORDS_FILE).is_file():
            _, rows = read_records(folder)
            df = rows_to_frame(rows)
        elif (folder / "runs.parquet").is_file():
            df = pd.read_parquet(folder / "runs.parquet")
        elif (folder / "runs.csv").is_file():
            df = pd.read_csv(folder / "runs.csv", keep_default_na=True)
            for c in STR_COLUMNS:
                if c in df:
                    df[c] = df[c].fillna("").astype(str)
        else:
            raise ConfigError("not a results folder (no runs.jsonl, runs.parquet or "
                              "runs.csv)", file=str(path))
    except (OSError, ValueError) as err:
        raise ConfigError(f"cannot read the runs: {err}", file=str(path)) from None
    for col in ("planner", "workspace", "status", "plan_time_s", "steps"):
        if col not in df:
            raise ConfigError(f"the runs table has no column {col!r}", file=str(path))
    return df, meta


__all__ = ["load_results", "rows_to_frame", "write_results_folder", "is_sweep"]
