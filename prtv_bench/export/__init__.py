"""Helpers of the exporters and the HTML report: tolerant value readers, parameter
columns, failure reasons, writing an output file.

The results folder itself is read by :func:`prtv_bench.results.folder.load_results` (one
reader for every command); nothing here depends on the runner's code.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench.errors import ConfigError

#: Prefixes a runner may put in front of parameter columns.
PARAM_PREFIXES = ("param.", "params.", "parameters.", "param_", "p_")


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


__all__ = ["PARAM_PREFIXES", "as_bool", "as_float", "as_int", "condition_of",
           "failure_reason", "is_missing", "parameter_columns", "write_output"]
