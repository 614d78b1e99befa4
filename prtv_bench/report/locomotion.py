"""The locomotion part of the HTML report: can the truss roll the plans?

- :func:`locomotion_tables`: per workspace, one table with a column per simulated planner
  and the rows simulated runs, locomotion-feasible, executable success and, per violated
  constraint, how many runs broke it. The ratios and the per-constraint counts are Table
  I's (:func:`prtv_bench.results.tables.summarize`), not computed again here.
- :func:`representative_run` and :func:`locomotion_media`: one representative solved,
  simulated run (the median number of steps of the pictured planner, a feasible run when
  there is one) rolled again from its plan file, as a GIF and a snapshot strip
  (:mod:`prtv_bench.plots.animation`). Cheap by design: at most
  :data:`MAX_MEDIA_POLYGONS` polygons, :data:`MEDIA_FRAMES` frames, every second instant
  recorded; anything that fails just leaves the media out, with the reason.
"""

from __future__ import annotations

import logging
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from prtv_bench.results.store import saved_plan_path

log = logging.getLogger(__name__)

#: a plan with more polygons is not animated by the report (simulate it by hand)
MAX_MEDIA_POLYGONS = 400
MEDIA_FRAMES = 24
MEDIA_RECORD_EVERY = 2


def _text(df: pd.DataFrame, col: str) -> pd.Series:
    if col not in df:
        return pd.Series([""] * len(df), index=df.index, dtype=object)
    return df[col].astype(object).where(df[col].notna(), "").astype(str)


def simulated_mask(runs: pd.DataFrame) -> pd.Series:
    """Solved runs whose plan was rolled (``locomotion_feasible`` set)."""
    if "locomotion_feasible" not in runs:
        return pd.Series(False, index=runs.index)
    return runs["locomotion_feasible"].notna() & (_text(runs, "status") == "solved")


def parse_violated_runs(text: Any) -> dict[str, int]:
    """``"node_angle 3, stability 1"`` (Table I's ``locomotion_violated_runs``) -> counts."""
    out: dict[str, int] = {}
    for part in str(text or "").split(","):
        bits = part.strip().rsplit(" ", 1)
        if len(bits) == 2 and bits[1].isdigit():
            out[bits[0]] = int(bits[1])
    return out


def _pct(x: Any) -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "–"
    return "–" if not math.isfinite(v) else f"{100 * v:.0f}%"


def locomotion_tables(runs: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """``[(workspace, table)]``: rows are the locomotion measures, columns the planners
    with at least one simulated run on that workspace (a sweep: one table per workspace
    over all its grid points). Every figure comes from
    :func:`prtv_bench.results.tables.run_stats`, the statistics of Table I."""
    from prtv_bench.results.tables import run_stats

    sim = simulated_mask(runs)
    if not sim.any():
        return []
    labels_of = _text(runs, "planner_label").where(_text(runs, "planner_label").ne(""),
                                                     _text(runs, "planner"))
    out = []
    for ws in dict.fromkeys(_text(runs, "workspace")):
        in_ws = _text(runs, "workspace") == ws
        cols: dict[str, dict[str, str]] = {}
        constraints: list[str] = []
        for label in dict.fromkeys(labels_of[in_ws]):
            sub = runs[in_ws & (labels_of == label)]
            n_sim = int(simulated_mask(sub).sum())
            if not n_sim:
                continue
            st = run_stats(sub)
            counts = parse_violated_runs(st["locomotion_violated_runs"])
            constraints += [c for c in counts if c not in constraints]
            feasible = round(st["locomotion_feasible_ratio"] * n_sim)
            cols[label] = {
                "simulated runs (solved)": f"{n_sim} of {st['runs']}",
                "locomotion-feasible (of simulated)":
                    f"{_pct(st['locomotion_feasible_ratio'])} ({feasible})",
                "executable success (of all runs)": _pct(st["executable_ratio"]),
                **{f"runs violating {c}": str(v) for c, v in counts.items()},
            }
        if not cols:
            continue
        index = ["simulated runs (solved)", "locomotion-feasible (of simulated)",
                 "executable success (of all runs)"] + \
            [f"runs violating {c}" for c in constraints]
        table = pd.DataFrame({label: [v.get(i, "0") for i in index]
                              for label, v in cols.items()}, index=index)
        table.index.name = ""
        out.append((ws, table.reset_index()))
    return out


@dataclass
class Media:
    """A representative run's animation and strip (bytes), or why there are none."""

    run: pd.Series | None
    gif: bytes | None = None
    strip: bytes | None = None
    note: str = ""
    feasible: bool | None = None


def representative_run(runs: pd.DataFrame) -> pd.Series | None:
    """The solved, simulated run with a plan file whose number of steps is the median of
    its planner's (the pictured planner: PRT-V first, then any truss planner), preferring
    locomotion-feasible runs; None when there is none."""
    from prtv_bench.plots.plan_pictures import designated_runs

    if "plan_file" not in runs:
        return None
    ok = simulated_mask(runs) & _text(runs, "plan_file").ne("")
    cand = runs[ok]
    if cand.empty:
        return None
    pictured = designated_runs(cand)
    planner = (str(next(iter(pictured.values()))["planner"]) if pictured
               else str(cand["planner"].iloc[0]))
    cand = cand[_text(cand, "planner") == planner]
    feasible = cand[cand["locomotion_feasible"].astype("boolean").fillna(False).astype(bool)]
    pool = feasible if len(feasible) else cand
    steps = pd.to_numeric(pool["steps"], errors="coerce").fillna(0).to_numpy(dtype=float)
    pos = int(np.argmin(np.abs(steps - np.median(steps))))
    return pool.iloc[pos]


def locomotion_media(folder: Path, runs: pd.DataFrame,
                     locomotion: dict[str, Any] | None = None) -> Media:
    """Roll the representative run's plan again, with the robot limits of the folder's
    config (``locomotion``: its ``locomotion:`` overrides), and draw its GIF and strip (in
    a temporary folder; the bytes are embedded in the page)."""
    row = representative_run(runs)
    if row is None:
        return Media(None, note="no solved, simulated run with a saved plan file")
    path = saved_plan_path(folder, row["plan_file"])
    if path is None:
        return Media(row, note=f"plan_file {row['plan_file']!r} is not a plans/*.json file of "
                               "the folder (not read)")
    try:
        from prtv_bench.locomotion import LocomotionParams, simulate_plan, workspace_of
        from prtv_bench.plan import read_plan
        from prtv_bench.plots.animation import animate, write_strip

        plan = read_plan(path)
        if len(plan.polygons) > MAX_MEDIA_POLYGONS:
            return Media(row, note=f"{len(plan.polygons)} polygons: more than the report "
                                   f"animates ({MAX_MEDIA_POLYGONS})")
        params = LocomotionParams().with_overrides(dict(locomotion or {}),
                                                   where="locomotion")
        workspace = workspace_of(plan, source=str(path))
        result = simulate_plan(plan, params, workspace, record_every=MEDIA_RECORD_EVERY)
        title = (f"{row.get('planner_label') or plan.planner} on {plan.workspace}, condition "
                 f"{'–' if plan.condition is None else plan.condition}, seed {plan.seed}")
        with tempfile.TemporaryDirectory(prefix="prtv-report-") as tmp:
            gif, strip = Path(tmp) / "run.gif", Path(tmp) / "run_strip.png"
            fig = animate(result, gif, frames=MEDIA_FRAMES, title=title)
            _close(fig)
            write_strip(result, strip, title=f"{title}: the truss rolling along its "
                                             f"{len(plan.polygons)} support polygons",
                        dpi=110)
            return Media(row, gif=gif.read_bytes(), strip=strip.read_bytes(),
                         feasible=bool(result.feasible))
    except Exception as err:  # noqa: BLE001 - the page goes on without the media
        log.warning("no locomotion animation for %s: %s", path, err)
        return Media(row, note=f"could not animate {row['plan_file']}: {err}")


def _close(fig: Any) -> None:
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)
    except Exception:  # noqa: BLE001, S110
        pass


__all__ = ["MAX_MEDIA_POLYGONS", "MEDIA_FRAMES", "Media", "locomotion_media",
           "locomotion_tables", "parse_violated_runs", "representative_run",
           "simulated_mask"]
