"""Reading a results folder (docs/formats.md §5) for the exporters and the HTML report.

:func:`load_results` reads ``runs.parquet`` (falling back to ``runs.csv``, then to the
runner's durable ``runs.jsonl`` of an interrupted batch) and ``meta.json``. A folder that is
not a results folder raises :class:`~prtv_bench.errors.ConfigError` naming it (exit 2).
Nothing here depends on the runner's code: only on the column contract.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench.errors import ConfigError

#: The columns docs/formats.md §5 promises in runs.parquet / runs.csv.
RUN_COLUMNS = (
    "planner", "workspace", "condition", "seed", "status", "success", "plan_time_s", "steps",
    "iterations", "tree_size", "resets", "backtracks", "n_stopovers", "min_nominal_length",
    "max_nominal_length", "path_length_m", "locomotion_time_s", "locomotion_feasible", "error",
)
#: Without these a table of runs cannot be read as runs at all.
REQUIRED_COLUMNS = ("planner", "workspace", "status")
#: Run statuses (docs/formats.md §5).
STATUSES = ("solved", "timeout", "failed", "error")
#: Prefixes a runner may put in front of parameter columns.
PARAM_PREFIXES = ("param.", "params.", "parameters.", "param_", "p_")


@dataclass
class Results:
    """One results folder: its runs (one row per run, every §5 column present), its
    ``meta.json`` (empty when absent) and where the runs were read from."""

    folder: Path
    runs: pd.DataFrame
    meta: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    @property
    def figures(self) -> list[Path]:
        folder = self.folder / "figures"
        return sorted(folder.rglob("*.png")) if folder.is_dir() else []

    @property
    def config(self) -> dict[str, Any]:
        cfg = self.meta.get("config")
        return cfg if isinstance(cfg, dict) else {}


def load_results(folder: str | Path, *, allow_empty: bool = True) -> Results:
    """Read the results folder ``folder``; ConfigError (file=folder) when it is not one."""
    path = Path(folder)
    where = str(folder)
    if not path.exists():
        raise ConfigError("no such results folder", file=where)
    if not path.is_dir():
        raise ConfigError("not a results folder (it is a file)", file=where)
    runs, source = _read_runs(path, where)
    missing = [c for c in REQUIRED_COLUMNS if c not in runs.columns]
    if missing:
        raise ConfigError(f"missing column(s) {', '.join(missing)} (docs/formats.md §5)",
                          file=str(path / source))
    if not allow_empty and runs.empty:
        raise ConfigError(f"{source} holds no runs", file=where)
    meta = _read_meta(path)
    return Results(folder=path, runs=normalise_runs(runs), meta=meta, source=source)


def _read_runs(path: Path, where: str) -> tuple[pd.DataFrame, str]:
    problems: list[str] = []
    parquet, csv, jsonl = path / "runs.parquet", path / "runs.csv", path / "runs.jsonl"
    if parquet.is_file():
        try:
            return pd.read_parquet(parquet), parquet.name
        except Exception as err:  # noqa: BLE001 - any reader failure: fall back, then report
            problems.append(f"runs.parquet unreadable ({type(err).__name__})")
    if csv.is_file():
        try:
            return pd.read_csv(csv), csv.name
        except Exception as err:  # noqa: BLE001
            problems.append(f"runs.csv unreadable ({type(err).__name__}: {err})")
    if jsonl.is_file():
        try:
            from prtv_bench.runner.store import read_records
            _, rows = read_records(path)
            return pd.DataFrame(rows), jsonl.name
        except Exception as err:  # noqa: BLE001
            problems.append(f"runs.jsonl unreadable ({type(err).__name__})")
    if problems:
        raise ConfigError("; ".join(problems), file=where)
    raise ConfigError("not a results folder: no runs.parquet, runs.csv or runs.jsonl",
                      file=where)


def _read_meta(path: Path) -> dict[str, Any]:
    meta = path / "meta.json"
    if not meta.is_file():
        return {}
    try:
        data = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ConfigError(f"unreadable meta.json: {err}", file=str(meta)) from None
    if not isinstance(data, dict):
        raise ConfigError("meta.json must hold a JSON object", file=str(meta))
    return data


def normalise_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """A copy with every §5 column present (missing ones all-NA; ``success`` from the
    status when absent), ``status`` lower-case text, ``planner`` / ``workspace`` text."""
    df = runs.copy()
    for col in RUN_COLUMNS:
        if col not in df.columns:
            df[col] = pd.NA
    for col in ("planner", "workspace", "status"):
        df[col] = df[col].astype("string").fillna("")
    df["status"] = df["status"].str.strip().str.lower()
    if df["success"].isna().all():  # a runner that only wrote the status
        df["success"] = df["status"] == "solved"
    return df.reset_index(drop=True)


def write_output(path: str | os.PathLike[str], text: str) -> Path:
    """Write an output file atomically, readable by others (0644: a report is meant to be
    shared), creating its folder; ConfigError naming the file when it cannot be written."""
    from prtv_bench.fileio import atomic_write_text

    out = Path(path)
    if out.is_dir():
        raise ConfigError("is a folder; give a file name", file=str(out))
    try:
        atomic_write_text(out, text)
        os.chmod(out, 0o644)
    except OSError as err:
        raise ConfigError(f"cannot write: {err.strerror or err}", file=str(out)) from None
    return out


# ---------------------------------------------------------------------------- values
def is_missing(value: Any) -> bool:
    if value is None or value is pd.NA:
        return True
    try:
        return bool(pd.isna(value))
    except (TypeError, ValueError):
        return False


def as_float(value: Any) -> float | None:
    """A finite float, or None for missing / non-numeric / non-finite values."""
    if is_missing(value) or isinstance(value, str) and not value.strip():
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None


def as_int(value: Any) -> int | None:
    f = as_float(value)
    return None if f is None else int(round(f))


def as_bool(value: Any) -> bool | None:
    if is_missing(value):
        return None
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("true", "1", "yes", "t", "y"):
            return True
        if text in ("false", "0", "no", "f", "n"):
            return False
        return None
    try:
        return bool(value)
    except (TypeError, ValueError):
        return None


def condition_of(value: Any) -> int | None:
    """The condition of a row (None for a workspace that is not generated)."""
    return as_int(value)


def parameter_columns(columns: Iterable[str]) -> dict[str, str]:
    """Map of column -> parameter name for the parameter columns among ``columns``: the
    names of PlannerParams and of the OMPL peers' parameters, bare or with a prefix."""
    from prtv_bench.params import PlannerParams
    from prtv_bench.peers.ompl import OmplParams  # pure Python; does not import ompl

    known = set(PlannerParams.names()) | {"disk_radius_m", "ompl_planner"}
    known |= {f"ompl_{n}" for n in OmplParams.names()}
    out: dict[str, str] = {}
    for col in columns:
        name = str(col)
        for prefix in PARAM_PREFIXES:
            if name.startswith(prefix) and name[len(prefix):] in known:
                name = name[len(prefix):]
                break
        if name in known:
            out[str(col)] = name
    return out


def failure_reason(row: pd.Series) -> str:
    """Why a run did not succeed: its ``reason`` or ``error`` text, else its status."""
    for col in ("reason", "error"):
        if col in row.index and not is_missing(row[col]) and str(row[col]).strip():
            return str(row[col]).strip()
    return str(row.get("status", "")) or "unknown"


__all__ = ["PARAM_PREFIXES", "REQUIRED_COLUMNS", "RUN_COLUMNS", "Results", "STATUSES",
           "as_bool", "as_float", "as_int", "condition_of", "failure_reason", "is_missing",
           "load_results", "normalise_runs", "parameter_columns", "write_output"]
