"""The results folder's layout (docs/formats.md §5): its file names and its columns, in one
place. Every module that writes or reads a results folder takes the names from here.

    OUT/
      runs.jsonl          the durable record (:mod:`prtv_bench.results.store`)
      runs.parquet        one row per run, rebuilt from runs.jsonl
      runs.csv            the same as CSV
      meta.json           :class:`prtv_bench.results.meta.Meta`
      table1.csv .md      Table I (:mod:`prtv_bench.results.tables`)
      figures/            PNGs (:mod:`prtv_bench.plots.results`)
      plans/              plan files of solved runs (docs/formats.md §4)
      .prtv-bench/        lock file and the watchdog's "last will" records
"""

from __future__ import annotations

RECORDS_FILE = "runs.jsonl"
RECORD_FORMAT = "prtv-bench-runs/1"
PARQUET_FILE = "runs.parquet"
CSV_FILE = "runs.csv"
META_FILE = "meta.json"
TABLE_CSV_FILE = "table1.csv"
TABLE_MD_FILE = "table1.md"
TABLE_TEX_FILE = "table1.tex"
REPORT_FILE = "report.html"
PLANS_DIR = "plans"
FIGURES_DIR = "figures"
STATE_DIR = ".prtv-bench"

#: Where the runs are read from, first found first: the durable record is the source of
#: truth (the derived files may be missing or stale after an interruption).
RUNS_SOURCES = (RECORDS_FILE, PARQUET_FILE, CSV_FILE)

#: Files ``--force`` may delete: only what prtv-bench itself writes.
DERIVED_FILES = (PARQUET_FILE, CSV_FILE, META_FILE, TABLE_CSV_FILE, TABLE_MD_FILE,
                 TABLE_TEX_FILE)

# ---------------------------------------------------------------------------- columns
#: docs/formats.md §5 columns, in this order, first.
FORMAT_COLUMNS = [
    "planner", "workspace", "condition", "seed", "status", "success", "plan_time_s", "steps",
    "iterations", "tree_size", "resets", "backtracks", "n_stopovers", "min_nominal_length",
    "max_nominal_length", "path_length_m", "locomotion_time_s", "locomotion_feasible",
    "error",
]
#: then the runner's bookkeeping; then one ``param_<name>`` column per planner parameter.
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
#: Without these a table of runs cannot be read as runs at all.
REQUIRED_COLUMNS = ("planner", "workspace", "status")
#: Run statuses (docs/formats.md §5).
STATUSES = ("solved", "timeout", "failed", "error")


def record_problem(rec: dict) -> str | None:
    """Why a run record read from ``runs.jsonl`` cannot be a record prtv-bench wrote, or
    None: a count or time of the wrong kind or below zero (``"steps": "abc"`` crashed the
    tables after a batch, ``"plan_time_s": -5`` reached Table I), a status not in
    :data:`STATUSES`, a ``success`` that is not true or false. The readers treat such a
    line like an unreadable one (the store discards it, and the run is run again)."""
    import math

    for col in INT_COLUMNS + FLOAT_COLUMNS:
        value = rec.get(col)
        if value is None:
            continue
        is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not is_number:
            return f"{col}: not a number ({value!r:.30})"
        if isinstance(value, float) and math.isnan(value):
            continue
        in_range = abs(value) < 2 ** 63 if isinstance(value, int) \
            else math.isfinite(value) and abs(value) < 2 ** 63
        if not in_range:                # Infinity, 1e300, 10**30: no count or time
            return f"{col}: not a finite number in range ({value!r:.30})"
        if col in INT_COLUMNS and value != int(value):
            return f"{col}: not an integer ({value!r})"
        if value < 0:
            return f"{col}: below zero ({value!r})"
    if "status" in rec and rec["status"] not in STATUSES:
        return f"status: {rec['status']!r:.30} is not one of {', '.join(STATUSES)}"
    for col in ("success", "locomotion_feasible"):
        if rec.get(col) is not None and not isinstance(rec.get(col), bool):
            return f"{col}: not true or false ({rec.get(col)!r:.30})"
    for col in ("planner", "workspace"):
        if col in rec and not isinstance(rec[col], str):
            return f"{col}: not a string"
    return None
