"""``prtv-bench export RESULTS --ompl-log FILE``: the runs as OMPL benchmark logs.

OMPL's ``ompl_benchmark_statistics -d db.sqlite LOG...`` (installed with the ``ompl``
package) turns the logs into the SQLite database that Planner Arena shows. Its parser reads
**one experiment per log file**, so one log is written per experiment:

- ``experiments="condition"`` (default): one experiment per (workspace, condition), i.e.
  per problem instance, as OMPL benchmarks are organised; the planner seeds are its runs;
- ``"workspace"``: one per workspace (its conditions and seeds together);
- ``"all"``: one experiment for the whole folder.

With one experiment the log is ``FILE`` itself; with several they are ``FILE``'s stem plus
``-<experiment>`` plus its suffix, side by side (:func:`export_ompl_log` returns them).

Inside an experiment there is one planner block per planner (per planner and grid point of
a sweep: parameters that vary inside the experiment are put in the block's name, e.g.
``prt-v [alpha=0.3, mixing_factor=0.5]``); the parameters that are constant go in the
block's common properties. Per-run properties (one line per run):

======================  =======  ===================================================
property (column)       type     from
======================  =======  ===================================================
time                    REAL     plan_time_s
solved                  BOOLEAN  success
status                  ENUM     status, in OMPL's own ``status`` enum (solved ->
                                 Exact solution, timeout -> Timeout, error -> Crash,
                                 failed -> Unknown status / Approximate solution /
                                 Invalid start / Invalid goal by its reason)
run status (run_status) ENUM     status: solved | timeout | failed | error
steps                   INTEGER  steps (support polygons; waypoints for ompl-*)
path length             REAL     path_length_m
min / max nominal       REAL     min_nominal_length, max_nominal_length
length
locomotion feasible     BOOLEAN  locomotion_feasible
locomotion time         REAL     locomotion_time_s
iterations, tree size,  INTEGER  iterations, tree_size, resets, backtracks, n_stopovers
resets, backtracks,
stopovers
seed, condition         INTEGER  seed, condition
======================  =======  ===================================================

Missing values are written ``nan`` (NULL in the database). Keeping OMPL's ``status`` enum
means logs of OMPL's own benchmarks and these can share one database: the enums table
keeps the first definition of each enum name it sees.
"""

from __future__ import annotations

import json
import math
import platform
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench import __version__
from prtv_bench.errors import ConfigError
from prtv_bench.export import (
    as_bool,
    as_float,
    as_int,
    condition_of,
    failure_reason,
    is_missing,
    parameter_columns,
    write_output,
)
from prtv_bench.results.folder import Results, load_results
from prtv_bench.results.meta import Meta
from prtv_bench.results.tables import runs_per_planner

EXPERIMENT_MODES = ("condition", "workspace", "all")

#: OMPL's ``status`` enum as its Benchmark class writes it (PlannerStatus 0..TYPE_COUNT-1,
#: OMPL 2.0; ABORT and INFEASIBLE print as "Unknown status" there).
OMPL_STATUS_ENUM = ("Unknown status", "Invalid start", "Invalid goal",
                    "Unrecognized goal type", "Timeout", "Approximate solution",
                    "Exact solution", "Crash", "Unknown status", "Unknown status")
RUN_STATUS_ENUM = ("solved", "timeout", "failed", "error")


def ompl_status_index(status: str, reason: str = "") -> int:
    """Our run status (and its reason) in OMPL's ``status`` enum."""
    text = reason.lower()
    if status == "solved":
        return 6
    if status == "timeout":
        return 5 if "approximate" in text else 4
    if status == "error":
        return 7
    if "approximate" in text:
        return 5
    if "start" in text and ("invalid" in text or "not free" in text):
        return 1
    if "goal" in text and ("invalid" in text or "not free" in text):
        return 2
    return 0


def _run_status_index(status: str) -> float:
    return RUN_STATUS_ENUM.index(status) if status in RUN_STATUS_ENUM else math.nan


@dataclass(frozen=True)
class RunProperty:
    """One per-run property: its name in the log (spaces become ``_`` in the database),
    its SQL type, and how to get it from a row."""

    name: str
    sql_type: str
    value: Callable[[pd.Series], Any]


def _col(name: str, conv: Callable[[Any], Any]) -> Callable[[pd.Series], Any]:
    return lambda row: conv(row.get(name))


RUN_PROPERTIES: tuple[RunProperty, ...] = (
    RunProperty("time", "REAL", _col("plan_time_s", as_float)),
    RunProperty("solved", "BOOLEAN", _col("success", as_bool)),
    RunProperty("status", "ENUM",
                lambda r: ompl_status_index(str(r.get("status", "")),
                                            failure_reason(r) if str(r.get("status")) != "solved"
                                            else "")),
    RunProperty("run status", "ENUM", lambda r: _run_status_index(str(r.get("status", "")))),
    RunProperty("steps", "INTEGER", _col("steps", as_int)),
    RunProperty("path length", "REAL", _col("path_length_m", as_float)),
    RunProperty("min nominal length", "REAL", _col("min_nominal_length", as_float)),
    RunProperty("max nominal length", "REAL", _col("max_nominal_length", as_float)),
    RunProperty("locomotion feasible", "BOOLEAN", _col("locomotion_feasible", as_bool)),
    RunProperty("locomotion time", "REAL", _col("locomotion_time_s", as_float)),
    RunProperty("iterations", "INTEGER", _col("iterations", as_int)),
    RunProperty("tree size", "INTEGER", _col("tree_size", as_int)),
    RunProperty("resets", "INTEGER", _col("resets", as_int)),
    RunProperty("backtracks", "INTEGER", _col("backtracks", as_int)),
    RunProperty("stopovers", "INTEGER", _col("n_stopovers", as_int)),
    RunProperty("seed", "INTEGER", _col("seed", as_int)),
    RunProperty("condition", "INTEGER", _col("condition", as_int)),
)


@dataclass(frozen=True)
class ExportedLog:
    path: Path
    experiment: str
    runs: int
    planners: int


# ---------------------------------------------------------------------------- public API
def export_ompl_log(results: str | Path | Results, out_file: str | Path, *,
                    experiments: str = "condition") -> list[ExportedLog]:
    """Write the runs of the results folder ``results`` as OMPL benchmark log(s).

    Returns one :class:`ExportedLog` per file written. Raises ConfigError for a folder
    that is not a results folder or holds no runs, and for an unwritable ``out_file``.
    """
    if experiments not in EXPERIMENT_MODES:
        raise ConfigError(f"must be one of {', '.join(EXPERIMENT_MODES)}, got {experiments!r}",
                          field="experiments")
    res = results if isinstance(results, Results) else load_results(results, allow_empty=False)
    if res.runs.empty:
        raise ConfigError(f"{res.source} holds no runs", file=str(res.folder))
    groups = group_experiments(res, experiments)
    out = Path(out_file)
    if out.exists() and out.is_dir():
        raise ConfigError("is a folder; give a log file name", file=str(out))
    written: list[ExportedLog] = []
    used: set[str] = set()
    for name, rows in groups:
        if len(groups) == 1:
            path = out
        else:
            stem = f"{out.stem}-{_file_part(name)}"
            while stem in used:  # two experiment names that sanitise alike
                stem += "_"
            used.add(stem)
            path = out.with_name(stem + (out.suffix or ".log"))
        text, n_planners = format_experiment(res, name, rows)
        write_output(path, text)
        written.append(ExportedLog(path, name, len(rows), n_planners))
    return written


def group_experiments(res: Results, mode: str) -> list[tuple[str, pd.DataFrame]]:
    """[(experiment name, its rows)], in a stable order (workspace, condition)."""
    df = res.runs.copy()
    df["_cond"] = [condition_of(v) for v in df["condition"]]
    if mode == "all":
        name = _experiment_token(str(res.config.get("name") or res.folder.resolve().name))
        return [(name, df)]
    out = []
    keys = ["workspace"] if mode == "workspace" else ["workspace", "_cond"]
    for key, rows in df.groupby(keys, sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        ws = str(key[0]) or "workspace"
        cond = key[1] if len(key) > 1 else None
        name = ws if cond is None or is_missing(cond) else f"{ws}-c{int(cond)}"
        out.append((_experiment_token(name), rows))
    return out


def format_experiment(res: Results, name: str, rows: pd.DataFrame) -> tuple[str, int]:
    """The text of one log file holding the experiment ``name`` (and its planner count)."""
    blocks = planner_blocks(rows)
    lines: list[str] = [f"prtv-bench version {__version__}", f"Experiment {name}"]
    props = _experiment_properties(res, rows)
    lines.append(f"{len(props)} experiment properties")
    lines += [f"{k} {t} = {v}" for k, t, v in props]
    lines.append(f"Running on {_token(_hostname(res.meta))}")
    lines.append(f"Starting at {_date(res)}")
    lines += ["<<<|", *_multiline(_setup_text(res, name, rows, blocks)), "|>>>"]
    lines += ["<<<|", *_multiline(_machine_text(res.meta)), "|>>>"]
    seeds = [s for s in (as_int(v) for v in rows["seed"]) if s is not None]
    lines.append(f"{min(seeds) if seeds else 0} is the random seed")
    lines.append(f"{_num(_time_limit(res, rows))} seconds per run")
    lines.append("nan MB per run")  # no memory limit
    lines.append(runs_per_planner(max((len(b) for _, _, b in blocks), default=0)))
    total = sum(t for t in (as_float(v) for v in rows["plan_time_s"]) if t is not None)
    lines.append(f"{_num(total)} seconds spent to collect the data")
    lines.append("2 enum types")
    lines.append("|".join(("status", *OMPL_STATUS_ENUM)))
    lines.append("|".join(("run_status", *RUN_STATUS_ENUM)))
    lines.append(f"{len(blocks)} planners")
    for block_name, common, block in blocks:
        lines.append(block_name)
        lines.append(f"{len(common)} common properties")
        lines += [f"{_one_line(k)} = {_one_line(v)}" for k, v in common]
        lines.append(f"{len(RUN_PROPERTIES)} properties for each run")
        lines += [f"{p.name} {p.sql_type}" for p in RUN_PROPERTIES]
        lines.append(f"{len(block)} runs")
        for _, row in block.iterrows():
            lines.append("".join(f"{_value(p.value(row), p.sql_type)}; "
                                 for p in RUN_PROPERTIES))
        lines.append(".")
    return "\n".join(lines) + "\n", len(blocks)


def planner_blocks(rows: pd.DataFrame) -> list[tuple[str, list[tuple[str, str]],
                                                     pd.DataFrame]]:
    """[(block name, common properties, rows)] of one experiment: one block per planner,
    split further by the parameters that vary inside the experiment (sweep grid points)."""
    params = parameter_columns(rows.columns)
    out = []
    planners = list(dict.fromkeys(rows["planner"]))  # order of first appearance
    for planner in planners:
        prow = rows[rows["planner"] == planner]
        varying = [c for c in params
                   if prow[c].map(_param_text).nunique(dropna=False) > 1]
        if varying:
            keys = prow[varying].map(_param_text)
            groups = [(tuple(k) if isinstance(k, tuple) else (k,), g)
                      for k, g in prow.groupby([keys[c] for c in varying], sort=True)]
        else:
            groups = [((), prow)]
        for key, g in groups:
            label = ", ".join(f"{params[c]}={v}" for c, v in zip(varying, key, strict=True))
            name = f"{planner} [{label}]" if label else planner
            common = []
            for c in params:
                values = g[c].map(_param_text)
                if values.nunique(dropna=False) == 1 and values.iloc[0] != "":
                    common.append((params[c], values.iloc[0]))
            g = (g.assign(_s=[as_int(v) for v in g["seed"]],
                          _c=[condition_of(v) for v in g["condition"]])
                 .sort_values(["_s", "_c"], kind="stable", na_position="last")
                 .drop(columns=["_s", "_c"]))
            out.append((_one_line(name), common, g))
    return out


# ---------------------------------------------------------------------------- helpers
def _param_text(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_param_text(v) for v in value) + "]"
    if hasattr(value, "tolist") and not isinstance(value, str):
        return _param_text(value.tolist())
    if is_missing(value):
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _value(value: Any, sql_type: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "nan"
    if sql_type == "BOOLEAN":
        return "1" if value else "0"
    if sql_type in ("INTEGER", "ENUM"):
        return str(int(value))
    return repr(float(value))


def _num(value: float | None) -> str:
    return "nan" if value is None or not math.isfinite(value) else repr(float(value))


_NON_TOKEN = re.compile(r"\s+")


def _token(text: str) -> str:
    """One whitespace-free token (OMPL's parser takes the last token of such lines)."""
    return _NON_TOKEN.sub("_", str(text).strip()) or "unknown"


def _experiment_token(text: str) -> str:
    return _token(text)


def _file_part(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._-") or "experiment"


def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def _multiline(text: str) -> list[str]:
    # a line starting with |>>> would end the block early; none of ours can, but be safe
    return [("  " + ln if ln.startswith("|>>>") else ln) for ln in text.splitlines()]


def _experiment_properties(res: Results, rows: pd.DataFrame) -> list[tuple[str, str, str]]:
    props = []
    workspaces = sorted({str(w) for w in rows["workspace"]})
    if len(workspaces) == 1:
        props.append(("workspace", "VARCHAR(512)", _one_line(workspaces[0])))
    conds = {condition_of(v) for v in rows["condition"]}
    if len(conds) == 1 and None not in conds:
        props.append(("condition", "INTEGER", str(conds.pop())))
    cfg_name = res.config.get("name")
    if cfg_name:
        props.append(("config", "VARCHAR(512)", _one_line(cfg_name)))
    props.append(("results", "VARCHAR(512)", _one_line(res.folder.resolve().name)))
    return [(k, t, v.replace(" = ", " ")) for k, t, v in props]


def _hostname(meta: Meta) -> str:
    machine = meta.machine
    if isinstance(machine, dict):
        for key in ("hostname", "host", "node"):
            if machine.get(key):
                return str(machine[key])
    for key in ("hostname", "host"):
        if meta.get(key):
            return str(meta[key])
    return platform.node() or "unknown"


def _date(res: Results) -> str:
    # started is what prtv-bench writes; the others are keys of foreign folders
    for key in ("started", "created", "start_time", "date", "finished"):
        value = res.meta.get(key)
        if value:
            try:
                return datetime.fromisoformat(str(value)).strftime("%Y-%m-%d %H:%M:%S")
            except ValueError:
                return _one_line(value)
    src = res.folder / res.source
    stamp = src.stat().st_mtime if src.exists() else datetime.now(timezone.utc).timestamp()
    return datetime.fromtimestamp(stamp, timezone.utc).strftime("%Y-%m-%d %H:%M:%S")


def _time_limit(res: Results, rows: pd.DataFrame) -> float | None:
    for source in (res.config, res.meta):
        for key in ("time_limit_s", "time_limit"):
            value = as_float(source.get(key))
            if value is not None:
                return value
    for col in ("time_limit_s", "time_limit"):
        if col in rows.columns:
            values = [v for v in (as_float(x) for x in rows[col]) if v is not None]
            if values:
                return max(values)
    return None


def _setup_text(res: Results, name: str, rows: pd.DataFrame,
                blocks: Sequence[tuple[str, Any, pd.DataFrame]]) -> str:
    lines = [f"prtv-bench {__version__}: results folder {res.folder.resolve().name} "
             f"({res.source}), experiment {name}",
             "workspaces: " + ", ".join(sorted({str(w) for w in rows["workspace"]})),
             "planners: " + ", ".join(b[0] for b in blocks),
             "PRT / PRT-V plan support polygons of the VTT (steps = polygons); ompl-* plan "
             "the centre of a disk robot (steps = waypoints)."]
    if res.config:
        lines.append("config:")
        lines += json.dumps(res.config, indent=1, sort_keys=True, default=str).splitlines()
    return "\n".join(lines)


def _machine_text(meta: Meta) -> str:
    machine = meta.machine
    if isinstance(machine, dict) and machine:
        return json.dumps(machine, indent=1, sort_keys=True, default=str)
    return f"{platform.platform()} {platform.machine()} {platform.processor()}".strip()


__all__ = ["EXPERIMENT_MODES", "ExportedLog", "OMPL_STATUS_ENUM", "RUN_PROPERTIES",
           "RUN_STATUS_ENUM", "export_ompl_log", "format_experiment", "group_experiments",
           "ompl_status_index", "planner_blocks"]
