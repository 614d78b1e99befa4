"""One run of a results folder, as ``prtv-bench show`` tells it: its row, its files and
why it ended the way it did."""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench.errors import ConfigError
from prtv_bench.results.folder import Results
from prtv_bench.results.layout import FIGURES_DIR
from prtv_bench.results.store import saved_plan_path

#: how a run id is written (docs/formats.md §5)
RUN_ID_FORMAT = "PLANNER|WORKSPACE|cCONDITION|sSEED[|GRID_POINT] (c- without conditions)"


def find_run(results: Results, run_id: str) -> pd.Series:
    """The row of ``run_id``; a :class:`ConfigError` naming the id format and the closest
    recorded ids when there is none."""
    runs = results.runs
    if "run_id" not in runs:
        raise ConfigError("has no run_id column (written by another tool?)",
                          file=str(results.folder))
    hit = runs[runs["run_id"].astype(str) == run_id]
    if len(hit):
        return hit.iloc[-1]
    ids = runs["run_id"].astype(str).tolist()
    close = difflib.get_close_matches(run_id, ids, n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else (
        f"; e.g. {ids[0]!r}" if ids else "")
    raise ConfigError(f"no run {run_id!r} in this folder ({len(ids)} runs; a run id is "
                      f"{RUN_ID_FORMAT}){hint}", file=str(results.folder))


def value_of(row: pd.Series, key: str) -> Any:
    """A cell of a run row, None when it is missing or NaN."""
    v = row.get(key)
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return None
    return v


def plan_path(results: Results, row: pd.Series) -> Path | None:
    """The saved plan file of the run, if it has one and it exists."""
    path = saved_plan_path(results.folder, value_of(row, "plan_file"))
    return path if path is not None and path.is_file() else None


def describe_run(results: Results, row: pd.Series) -> list[str]:
    """The lines ``show`` prints: status and reason, plan numbers, seed and spawn key,
    locomotion and its violations by constraint, files, parameters."""
    def v(key: str) -> Any:
        return value_of(row, key)

    lines = [f"run {v('run_id')}: {v('status')}" + (f" ({v('reason')})" if v("reason") else "")]
    if v("error"):
        lines.append(f"  error: {v('error')}")
    label = v("planner_label") or v("planner")
    lines.append(f"  planner {v('planner')} ({label}; algorithm {v('planner_base') or '?'}), "
                 f"workspace {v('workspace')}, condition "
                 f"{'-' if v('condition') is None else v('condition')}, seed {v('seed')}"
                 + (f", grid point {v('grid_point')}" if v("grid_point") else ""))
    numbers = []
    for key, fmt in (("plan_time_s", "plan time {:.3g} s"), ("time_limit_s", "limit {:g} s"),
                     ("steps", "{} steps"), ("iterations", "{} iterations"),
                     ("resets", "{} resets"), ("backtracks", "{} backtracks"),
                     ("path_length_m", "path {:.2f} m")):
        if v(key) is not None:
            numbers.append(fmt.format(v(key)))
    low, high = v("min_nominal_length"), v("max_nominal_length")
    if low is not None and high is not None:
        numbers.append(f"L̂ {low:.3g} m" if f"{low:.3g}" == f"{high:.3g}"
                       else f"L̂ {low:.3g}-{high:.3g} m")
    lines.append("  " + ", ".join(numbers))
    lines.append(f"  random stream: root seed {v('seed_entropy')}, spawn key "
                 f"({v('spawn_key')})")
    feasible = v("locomotion_feasible")
    if feasible is not None:
        what = "locomotion-feasible" if bool(feasible) else "not locomotion-feasible"
        lines.append(f"  locomotion: {what}, {v('locomotion_time_s') or float('nan'):.0f} s, "
                     f"{v('locomotion_landings')} landings, member travel "
                     f"{v('locomotion_member_travel_m') or float('nan'):.1f} m")
        violated = v("locomotion_violated")
        if violated:
            pairs = [p.split(":") for p in str(violated).split(";") if ":" in p]
            lines.append("  violations by constraint (instants): "
                         + ", ".join(f"{k} {n}" for k, n in pairs))
    elif v("locomotion_error"):
        lines.append(f"  locomotion: {v('locomotion_error')}")
    elif v("status") == "solved":
        lines.append("  locomotion: not simulated (the config's `simulate:` leaves this "
                     "planner out)")
    plan = plan_path(results, row)
    if plan is not None:
        lines.append(f"  plan file: {plan}")
    elif saved_plan_path(results.folder, v("plan_file")) is not None:
        lines.append(f"  plan file: {results.folder / str(v('plan_file'))} (missing)")
    elif v("plan_file"):
        lines.append(f"  plan file: {v('plan_file')!r} (not a plans/*.json file of this "
                     "folder: not read)")
    figure = results.folder / FIGURES_DIR / f"plan_{v('workspace')}.png"
    if figure.is_file():
        lines.append(f"  workspace figure: {figure}")
    params = {c[len("param_"):]: value_of(row, c) for c in row.index if c.startswith("param_")}
    params = {k: p for k, p in params.items() if p is not None}
    if params:
        lines.append("  parameters: " + ", ".join(f"{k}={p}" for k, p in sorted(params.items())))
    return lines


__all__ = ["RUN_ID_FORMAT", "describe_run", "find_run", "plan_path", "value_of"]
