"""The Fig. 2/3/6-style plan pictures of a results folder, drawn from its saved plan files.

One picture per workspace, ``figures/plan_<workspace>.png``: the *designated* run of that
workspace, which is the first solved run (canonical order: first grid point, condition and
seed first) of the first planner in this order of preference: a planner based on ``prt-v``
(the paper's pictures), then any other truss planner, then an OMPL peer. Its plan file
(``plans/<run>.json``) is read back; an OMPL peer's file keeps its waypoints and disk radius
(:class:`~prtv_bench.peers.ompl.plan.OmplPlan`), and a stopover plan gets its roadmap
analysis recomputed (it is deterministic: no random numbers) for the Voronoi diagram and
the d_min profile.

The batch no longer draws these in its workers: :func:`draw_plan_pictures` is the only path.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from prtv_bench.results.store import FIGURES_DIR, path_inside, saved_plan_path

log = logging.getLogger(__name__)


def plan_picture(plan: Any, workspace: Any, *, label: str | None = None,
                 grid_point: str | None = None) -> Figure:
    """The Fig. 2/3/6-style picture of one plan (:func:`prtv_bench.plots.roadmap.plan_figure`):
    workspace, Voronoi diagram and path coloured by d_min, stopovers, polygons (or an OMPL
    peer's waypoints), d_min profile when there is one; titled with planner, workspace,
    condition and seed."""
    from prtv_bench.plots.roadmap import plan_figure

    return plan_figure(plan, workspace, label=label, grid_point=grid_point)


def read_plan_file(path: str | Path) -> Any:
    """A plan file as :func:`prtv_bench.plan.read_plan` reads it (an OMPL peer's as an
    :class:`~prtv_bench.peers.ompl.plan.OmplPlan`, with its waypoints)."""
    from prtv_bench.plan import read_plan

    return read_plan(path)


def attach_roadmap(plan: Any, workspace: Any) -> None:
    """A plan read from JSON has no roadmap analysis; it is deterministic (no random
    numbers), so recompute it for the picture (Voronoi diagram, d_min profile). Only for
    plans with stopovers (PRT-V, PRT with stopovers): PRT and OMPL peers use no roadmap."""
    if getattr(plan, "roadmap", None) is not None or not plan.stopovers:
        return
    try:
        from prtv_bench.params import PlannerParams
        from prtv_bench.search.prtv import analyse_workspace

        params = PlannerParams().with_overrides(
            {k: v for k, v in plan.parameters.items() if k in PlannerParams.names()})
        plan.roadmap = analyse_workspace(workspace, params)
    except Exception as err:  # noqa: BLE001 - the picture just has less in it
        log.warning("no roadmap for the picture of %s: %s", plan.planner, err)


def load_plan_for_picture(path: str | Path, *, source: str = "") -> tuple[Any, Any]:
    """``(plan, workspace)`` of a plan file, with the roadmap attached."""
    from prtv_bench.workspace.loader import workspace_from_spec

    plan = read_plan_file(path)
    workspace = workspace_from_spec(plan.workspace_spec, source=source or str(path))
    attach_roadmap(plan, workspace)
    return plan, workspace


def _text(df: pd.DataFrame, col: str, default: str = "") -> pd.Series:
    if col not in df:
        return pd.Series([default] * len(df), index=df.index, dtype=object)
    return df[col].astype(object).where(df[col].notna(), default).astype(str)


def _cell(row: pd.Series, key: str) -> str:
    value = row.get(key)
    return "" if value is None or (not isinstance(value, str) and pd.isna(value)) \
        else str(value)


def _preference(name: str, base: str) -> int:
    if base == "prt-v":
        return 0
    if not (base.startswith("ompl-") or name.startswith("ompl-")):
        return 1
    return 2


def designated_runs(df: pd.DataFrame) -> dict[str, pd.Series]:
    """The run whose plan is pictured for each workspace (module docstring), as its row;
    workspaces without any saved solved plan are left out."""
    if df.empty or "plan_file" not in df:
        return {}
    names = _text(df, "planner")
    bases = _text(df, "planner_base").where(_text(df, "planner_base").ne(""), names)
    order = list(dict.fromkeys(names))
    rank = {n: (_preference(n, b), order.index(n)) for n, b in zip(names, bases, strict=True)}
    solved = (_text(df, "status") == "solved") & _text(df, "plan_file").ne("")
    out: dict[str, pd.Series] = {}
    workspaces = _text(df, "workspace")
    for ws in dict.fromkeys(workspaces):
        cand = df[solved & (workspaces == ws)]
        if not len(cand):
            continue
        best = min(dict.fromkeys(_text(cand, "planner")), key=lambda n: rank[n])
        out[ws] = cand[_text(cand, "planner") == best].iloc[0]
    return out


def picture_path(out_dir: str | Path, workspace: str) -> Path:
    """``figures/plan_<workspace>.png`` inside ``out_dir`` (name sanitised)."""
    return path_inside(Path(out_dir), FIGURES_DIR, name=f"plan_{workspace}", suffix=".png")


def draw_plan_pictures(out_dir: str | Path, df: pd.DataFrame) -> list[Path]:
    """Draw ``figures/plan_<workspace>.png`` for every workspace with a saved solved plan,
    from the designated run's plan file; returns the paths written. A plan file that
    cannot be read or drawn is logged and skipped (pictures are best effort)."""
    from prtv_bench.plots.results import save_figure

    out = Path(out_dir)
    written: list[Path] = []
    for ws, row in designated_runs(df).items():
        target = picture_path(out, ws)
        path = saved_plan_path(out, row["plan_file"])
        if path is None:
            log.warning("not drawing %s: plan_file %r is not a plans/*.json file of %s",
                        target.name, row["plan_file"], out)
            continue
        try:
            plan, workspace = load_plan_for_picture(path, source=ws)
            label = _cell(row, "planner_label") or None
            grid = _cell(row, "grid_point") or None
            written.append(save_figure(plan_picture(plan, workspace, label=label,
                                                    grid_point=grid), target))
        except Exception as err:  # noqa: BLE001 - pictures are best effort
            log.warning("could not draw %s from %s: %s", target.name, row["plan_file"], err)
    return written


__all__ = ["attach_roadmap", "designated_runs", "draw_plan_pictures", "load_plan_for_picture",
           "picture_path", "plan_picture", "read_plan_file"]
