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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench.errors import ConfigError
from prtv_bench.results.layout import (
    CSV_FILE,
    EXTRA_COLUMNS,
    FIGURES_DIR,
    FLOAT_COLUMNS,
    FORMAT_COLUMNS,
    INT_COLUMNS,
    PARQUET_FILE,
    RECORDS_FILE,
    REQUIRED_COLUMNS,
    STR_COLUMNS,
    TABLE_CSV_FILE,
    TABLE_MD_FILE,
)
from prtv_bench.results.meta import Meta, read_meta, write_meta
from prtv_bench.results.store import atomic_output, atomic_write_text, read_records
from prtv_bench.results.tables import format_summary, is_sweep, summarize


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
                         meta: Meta, *, figures: bool = True) -> pd.DataFrame:
    """Write runs.parquet, runs.csv, table1.csv, table1.md, figures/ and meta.json (with
    ``figures`` set to what was drawn)."""
    out = Path(out_dir)
    df = rows_to_frame(rows)
    with atomic_output(out / PARQUET_FILE) as tmp:
        df.to_parquet(tmp, index=False)
    atomic_write_text(out / CSV_FILE, df.to_csv(index=False, lineterminator="\n"))
    summary = summarize(df)
    atomic_write_text(out / TABLE_CSV_FILE, format_summary(summary, "csv"))
    atomic_write_text(out / TABLE_MD_FILE, format_summary(
        summary, "markdown", time_limit_s=meta.time_limit_s,
        locomotion=meta.config.get("locomotion")))
    if figures and len(df):
        import dataclasses

        from prtv_bench.plots.results import write_figures

        meta = dataclasses.replace(meta)
        meta.figures = [_relative(p, out) for p in write_figures(out, df, summary, meta)]
    write_meta(out, meta)
    return df


def _relative(path: str | os.PathLike[str], folder: Path) -> str:
    """``path`` relative to ``folder``, whichever of them is relative or absolute (the plan
    pictures come back resolved, the others under ``folder`` as given)."""
    try:
        return str(Path(path).resolve().relative_to(folder.resolve()))
    except ValueError:  # pragma: no cover - a figure outside the folder
        return str(path)


@dataclass
class Results:
    """One results folder as every reader sees it: its runs (one row per run, every §5
    column present), its ``meta.json`` (:class:`Meta`; all defaults when absent) and the
    file the runs were read from."""

    folder: Path
    runs: pd.DataFrame
    meta: Meta = field(default_factory=Meta)
    source: str = ""
    has_meta: bool = False
    #: records of runs the folder's last config no longer holds (``meta.json`` ``run_ids``),
    #: left out of :attr:`runs` as they are of the tables a batch writes
    left_out: int = 0

    @property
    def figures(self) -> list[Path]:
        folder = self.folder / FIGURES_DIR
        return sorted(folder.rglob("*.png")) if folder.is_dir() else []

    @property
    def config(self) -> dict[str, Any]:
        return self.meta.config

    @property
    def time_limit_s(self) -> float | None:
        return self.meta.time_limit_s

    @property
    def locomotion(self) -> dict[str, Any] | None:
        """The config's ``locomotion:`` overrides (the limits Table I's note names)."""
        return self.config.get("locomotion")


def load_results(path: str | os.PathLike[str], *, allow_empty: bool = True,
                 current_only: bool = True) -> Results:
    """Read the results folder ``path``: the runs from runs.jsonl (the durable record), else
    runs.parquet, else runs.csv, and meta.json. The runs are those of the folder's last
    config (``meta.json`` ``run_ids``, as in the tables its batch wrote); the records of
    runs it no longer holds are counted in :attr:`Results.left_out` (kept with
    ``current_only=False``: ``show`` finds any recorded run). ConfigError (naming
    the folder or the file) when it is not a results folder, a column the runs need is
    missing, ``meta.json`` is unreadable, or (``allow_empty=False``) it holds no runs."""
    folder = Path(path)
    where = str(path)
    if not folder.exists():
        raise ConfigError("not a results folder (no such directory)", file=where)
    if not folder.is_dir():
        raise ConfigError("not a results folder (it is a file)", file=where)
    runs, source = _read_runs(folder, where)
    missing = [c for c in REQUIRED_COLUMNS if c not in runs.columns]
    if missing:
        raise ConfigError(f"missing column(s) {', '.join(missing)} (docs/formats.md §5)",
                          file=str(folder / source))
    meta = read_meta(folder)
    left_out = 0
    if (current_only and meta is not None and meta.run_ids is not None
            and "run_id" in runs.columns):
        current = runs["run_id"].isin(set(map(str, meta.run_ids)))
        left_out = int((~current).sum())
        runs = runs[current]
    if not allow_empty and runs.empty:
        raise ConfigError(f"{source} holds no runs" + (
            f" of the last config ({left_out} of earlier ones)" if left_out else ""),
            file=where)
    return Results(folder=folder, runs=normalise_runs(runs), meta=meta or Meta(),
                   source=source, has_meta=meta is not None, left_out=left_out)


def folder_notes(res: Results) -> list[str]:
    """What a reader of ``res`` should be told about what its tables stand on, one line
    each (the CLI prints them as notes): records left out because the last config no longer
    holds their runs, and a batch that did not finish (interrupted, still running or run
    with ``--only``), with how many of its runs are recorded."""
    notes = []
    where = str(res.folder)
    if res.left_out:
        notes.append(f"{where}: {res.left_out} recorded run(s) are not in the folder's last "
                     f"config and are left out ({RECORDS_FILE} keeps them)")
    status = res.meta.status
    if status in ("running", "interrupted", "incomplete"):
        expected = res.meta.runs_expected
        of = f" of {expected}" if isinstance(expected, int) else ""
        state = "still running, or was killed" if status == "running" else status
        notes.append(f"{where}: its batch is {state}: {len(res.runs)}{of} runs recorded")
    return notes


def _read_runs(folder: Path, where: str) -> tuple[pd.DataFrame, str]:
    problems: list[str] = []
    if (folder / RECORDS_FILE).is_file():
        try:
            _, rows = read_records(folder)
            return rows_to_frame(rows), RECORDS_FILE
        except Exception as err:  # noqa: BLE001 - any reader failure: fall back, then report
            problems.append(f"{RECORDS_FILE} unreadable ({type(err).__name__})")
    if (folder / PARQUET_FILE).is_file():
        try:
            return pd.read_parquet(folder / PARQUET_FILE), PARQUET_FILE
        except Exception as err:  # noqa: BLE001
            problems.append(f"{PARQUET_FILE} unreadable ({type(err).__name__})")
    if (folder / CSV_FILE).is_file():
        try:
            df = pd.read_csv(folder / CSV_FILE, keep_default_na=True)
        except Exception as err:  # noqa: BLE001
            problems.append(f"{CSV_FILE} unreadable ({type(err).__name__}: {err})")
        else:
            for c in STR_COLUMNS:
                if c in df:
                    df[c] = df[c].astype(object).where(df[c].notna(), "").astype(str)
            return df, CSV_FILE
    if problems:
        raise ConfigError("; ".join(problems), file=where)
    raise ConfigError(f"not a results folder (no {RECORDS_FILE}, {PARQUET_FILE} or "
                      f"{CSV_FILE})", file=where)


def normalise_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """A copy with every §5 column present (missing ones all-NA; ``success`` from the
    status when absent), ``status`` lower-case text, ``planner`` / ``workspace`` text."""
    df = runs.copy()
    for col in FORMAT_COLUMNS:
        if col not in df.columns:
            df[col] = pd.NA
    for col in ("planner", "workspace", "status"):
        df[col] = df[col].astype("string").fillna("")
    df["status"] = df["status"].str.strip().str.lower()
    if df["success"].isna().all():  # a runner that only wrote the status
        df["success"] = df["status"] == "solved"
    return df.reset_index(drop=True)


__all__ = ["Results", "load_results", "normalise_runs", "rows_to_frame",
           "write_results_folder", "is_sweep"]
