"""Figures of a results folder: the Table I comparison, per-planner distributions of time and
steps, success vs time budget, sweep heat maps, and one Fig. 2/3/6-style picture per
workspace.

Every plotting function takes Axes (or creates its own :class:`~matplotlib.figure.Figure`
when given none) and returns the Figure; nothing calls ``plt.show()``. Figures are made
with the object-oriented API (no pyplot state) and rendered by Agg.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from prtv_bench.fileio import atomic_output  # noqa: E402
from prtv_bench.results.store import FIGURES_DIR, path_inside  # noqa: E402
from prtv_bench.results.tables import grid_values, summarize  # noqa: E402


def _axes(axes: Any, n: int, *, ncols: int | None = None, size=(4.2, 3.4)) -> list[Axes]:
    if axes is not None:
        flat = list(np.ravel(axes))
        if len(flat) < n:
            raise ValueError(f"need {n} axes, got {len(flat)}")
        return flat[:n]
    ncols = ncols or n
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(size[0] * ncols, size[1] * nrows), layout="constrained")
    return list(np.ravel(fig.subplots(nrows, ncols, squeeze=False)))[:n]


def _ordered(values) -> list:
    return list(dict.fromkeys(values))


def _colors(n: int) -> list:
    cmap = matplotlib.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


# =================================================================== Table I
def plot_table1(summary: pd.DataFrame, axes: Sequence[Axes] | None = None) -> Figure:
    """Three panels: success ratio (95 % Wilson interval), mean running time and mean total
    steps (± std, solved runs); planners on x, one bar per workspace."""
    ax_s, ax_t, ax_n = _axes(axes, 3)
    labels = _ordered(summary["label"].astype(str))
    workspaces = _ordered(summary["workspace"].astype(str))
    width = 0.8 / max(1, len(workspaces))
    x = np.arange(len(labels))
    for j, (ws, color) in enumerate(zip(workspaces, _colors(len(workspaces)), strict=True)):
        sub = summary[summary["workspace"].astype(str) == ws].set_index("label")
        sub = sub.reindex(labels)
        pos = x - 0.4 + width * (j + 0.5)
        sr = sub["success_ratio"].to_numpy(dtype=float)
        lo = sr - sub["success_ci_low"].to_numpy(dtype=float)
        hi = sub["success_ci_high"].to_numpy(dtype=float) - sr
        ax_s.bar(pos, sr, width, yerr=np.nan_to_num([lo, hi]), capsize=3, color=color,
                 label=ws)
        for ax, m, s in ((ax_t, "time_mean_s", "time_std_s"), (ax_n, "steps_mean",
                                                                "steps_std")):
            ax.bar(pos, sub[m].to_numpy(dtype=float), width,
                   yerr=np.nan_to_num(sub[s].to_numpy(dtype=float)), capsize=3, color=color,
                   label=ws)
    for ax, title, ylabel in ((ax_s, "Success ratio", "solved / runs (95 % Wilson)"),
                              (ax_t, "Running time", "seconds, mean ± std (solved)"),
                              (ax_n, "Total steps", "polygons or waypoints, mean ± std")):
        ax.set_xticks(x, labels, rotation=20, ha="right")
        ax.set_title(title)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    ax_s.set_ylim(0, 1.05)
    if len(workspaces) > 1:
        handles, names = ax_s.get_legend_handles_labels()
        ax_s.figure.legend(handles, names, loc="outside lower center", ncols=len(workspaces),
                           fontsize=8)
    ax_s.figure.suptitle("Table I: comparison of the planners")
    return ax_s.figure


def plot_distributions(df: pd.DataFrame, axes: Any = None) -> Figure:
    """Box plots of running time and total steps per planner (solved runs), one row of two
    panels per workspace."""
    workspaces = _ordered(df["workspace"].astype(str))
    axs = _axes(axes, 2 * len(workspaces), ncols=2)
    labels_all = _ordered(df.get("planner_label", df["planner"]).astype(str))
    for i, ws in enumerate(workspaces):
        sub = df[(df["workspace"].astype(str) == ws) & (df["status"] == "solved")]
        lab = sub.get("planner_label", sub["planner"]).astype(str)
        for ax, col, ylabel in ((axs[2 * i], "plan_time_s", "running time [s]"),
                                (axs[2 * i + 1], "steps", "total steps")):
            data = [pd.to_numeric(sub.loc[lab == p, col], errors="coerce").dropna()
                    .to_numpy(dtype=float) for p in labels_all]
            if any(len(d) for d in data):
                ax.boxplot([d if len(d) else [np.nan] for d in data],
                           tick_labels=labels_all, showmeans=True)
                if col == "plan_time_s":
                    vals = np.concatenate([d for d in data if len(d)])
                    if len(vals) and vals.min() > 0 and vals.max() / vals.min() > 50:
                        ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "no solved runs", ha="center", transform=ax.transAxes)
            ax.set_title(f"{ws}: {ylabel}", fontsize=9)
            ax.set_ylabel(ylabel)
            ax.tick_params(axis="x", labelrotation=20)
            ax.grid(axis="y", alpha=0.3)
    return axs[0].figure


def plot_success_vs_time(df: pd.DataFrame, axes: Any = None, *,
                         time_limit_s: float | None = None) -> Figure:
    """Fraction of runs solved within a time budget t, per planner (one panel per
    workspace): the empirical distribution of solve times over all runs."""
    workspaces = _ordered(df["workspace"].astype(str))
    axs = _axes(axes, len(workspaces), ncols=min(3, len(workspaces)), size=(4.6, 3.6))
    labels = _ordered(df.get("planner_label", df["planner"]).astype(str))
    colors = dict(zip(labels, _colors(len(labels)), strict=True))
    times_all = pd.to_numeric(df["plan_time_s"], errors="coerce")
    limit = time_limit_s or (float(np.nanmax(df["time_limit_s"]))
                             if "time_limit_s" in df and df["time_limit_s"].notna().any()
                             else float(np.nanmax(times_all)) if times_all.notna().any()
                             else 1.0)
    t_min = max(1e-3, float(np.nanmin(times_all[times_all > 0])) if (times_all > 0).any()
                else 1e-3)
    for ax, ws in zip(axs, workspaces, strict=True):
        sub = df[df["workspace"].astype(str) == ws]
        lab = sub.get("planner_label", sub["planner"]).astype(str)
        for p in labels:
            runs = sub[lab == p]
            if not len(runs):
                continue
            t = np.sort(pd.to_numeric(runs.loc[runs["status"] == "solved", "plan_time_s"],
                                      errors="coerce").dropna().to_numpy(dtype=float))
            frac = np.arange(1, len(t) + 1) / len(runs)
            xs = np.concatenate([[t_min], t, [limit]])
            ys = np.concatenate([[0.0], frac, [frac[-1] if len(frac) else 0.0]])
            ax.step(xs, ys, where="post", color=colors[p], label=p)
        ax.axvline(limit, color="0.5", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("time budget t [s]")
        ax.set_ylabel("fraction solved within t")
        ax.set_title(ws, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    return axs[0].figure


# =================================================================== sweeps
def _grid_table(summary: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    vals = [grid_values(g) for g in summary["grid_point"]]
    names = _ordered(k for v in vals for k in v)
    table = summary.copy()
    for n in names:
        table[n] = [repr_value(v.get(n)) for v in vals]
    return table, names


def repr_value(v: Any) -> Any:
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) + "]"
    return v


def plot_sweep_heatmaps(summary: pd.DataFrame, planner: str, axes: Any = None) -> Figure:
    """Success ratio, mean time and mean steps of one planner over the grid. Two or more
    grid parameters: heat maps over the first two (averaged over the others, if any); one
    parameter: line plots."""
    table, names = _grid_table(summary[summary["label"].astype(str) == planner])
    axs = _axes(axes, 3, size=(4.4, 3.6))
    metrics = (("success_ratio", "success ratio", "viridis"),
               ("time_mean_s", "mean running time [s]", "magma_r"),
               ("steps_mean", "mean total steps", "cividis_r"))
    if len(names) >= 2:
        a, b = names[0], names[1]
        xs, ys = _ordered(table[a]), _ordered(table[b])
        for ax, (col, title, cmap) in zip(axs, metrics, strict=True):
            grid = table.pivot_table(index=b, columns=a, values=col, aggfunc="mean",
                                     sort=False).reindex(index=ys, columns=xs)
            data = grid.to_numpy(dtype=float)
            im = ax.imshow(data, origin="lower", aspect="auto", cmap=cmap,
                           vmin=0 if col == "success_ratio" else None,
                           vmax=1 if col == "success_ratio" else None)
            for (i, j), v in np.ndenumerate(data):
                if math.isfinite(v):
                    red, green, blue, _ = im.cmap(im.norm(v))
                    light = 0.2126 * red + 0.7152 * green + 0.0722 * blue > 0.5
                    ax.text(j, i, f"{v:.2f}" if col == "success_ratio" else f"{v:.3g}",
                            ha="center", va="center", fontsize=7,
                            color="black" if light else "white")
            ax.set_xticks(range(len(xs)), [str(x) for x in xs])
            ax.set_yticks(range(len(ys)), [str(y) for y in ys])
            ax.set_xlabel(a)
            ax.set_ylabel(b)
            ax.set_title(title, fontsize=9)
            ax.figure.colorbar(im, ax=ax, shrink=0.8)
        extra = f" (mean over {', '.join(names[2:])})" if len(names) > 2 else ""
    else:
        a = names[0] if names else "grid point"
        xs = _ordered(table[a]) if names else list(range(len(table)))
        for ax, (col, title, _cmap) in zip(axs, metrics, strict=True):
            ax.plot(range(len(xs)), table[col].to_numpy(dtype=float), "o-")
            ax.set_xticks(range(len(xs)), [str(x) for x in xs])
            ax.set_xlabel(a)
            ax.set_title(title, fontsize=9)
            ax.grid(alpha=0.3)
        axs[0].set_ylim(0, 1.05)
        extra = ""
    axs[0].figure.suptitle(f"Sweep of {planner}{extra}")
    return axs[0].figure


# =================================================================== one plan
def plan_picture(plan: Any, workspace: Any) -> Figure:
    """The Fig. 2/3/6-style picture of one plan: ``prtv_bench.plots.roadmap.plan_figure``
    when available (Voronoi diagram, path coloured by d_min, stopovers, polygons, d_min
    profile), else a plain drawing of the workspace, path and polygons."""
    try:
        from prtv_bench.plots.roadmap import plan_figure
    except ImportError:
        plan_figure = None
    if plan_figure is not None:
        return plan_figure(plan, workspace)
    fig = Figure(figsize=(7, 7), layout="constrained")  # pragma: no cover - fallback
    ax = fig.add_subplot()
    for geom in workspace.geometries:
        for poly in getattr(geom, "geoms", [geom]):
            ax.fill(*poly.exterior.xy, color="black", lw=0)
    if len(plan.voronoi_path) > 1:
        ax.plot(*np.asarray(plan.voronoi_path).T, color="tab:blue")
    for p in plan.polygons:
        ax.fill(*np.vstack([p.feet, p.feet[:1]]).T, alpha=0.4, ec="k", lw=0.2)
    ax.plot(*workspace.start, "o", color="tab:red")
    ax.plot(*workspace.goal, "o", color="tab:blue")
    ax.set_aspect("equal")
    ax.set_title(f"{plan.planner} on {plan.workspace}: {plan.status}")
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 120) -> Path:
    """Save as PNG atomically and release the figure (also a pyplot one)."""
    path = Path(path)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)
    except Exception:  # noqa: BLE001, S110 - a Figure made without pyplot
        pass
    return path


def _fallback_plan_pictures(out: Path, df: pd.DataFrame, meta: dict[str, Any]) -> list[Path]:
    """For a workspace whose designated run left no picture, draw a saved solved plan."""
    written = []
    if "plan_file" not in df:
        return written
    for ws in _ordered(df["workspace"].astype(str)):
        target = path_inside(out, FIGURES_DIR, name=f"plan_{ws}", suffix=".png")
        if target.exists():
            written.append(target)
            continue
        cand = df[(df["workspace"].astype(str) == ws) & (df["status"] == "solved")
                  & df["plan_file"].astype(str).ne("")]
        if not len(cand):
            continue
        if "planner_base" in cand and cand["planner_base"].eq("prt-v").any():
            cand = cand[cand["planner_base"] == "prt-v"]        # the paper's pictures
        try:
            from prtv_bench.plan import read_plan
            from prtv_bench.workspace.loader import workspace_from_spec

            plan = read_plan(out / str(cand["plan_file"].iloc[0]))
            workspace = workspace_from_spec(plan.workspace_spec, source=str(ws))
            _attach_roadmap(plan, workspace)
            written.append(save_figure(plan_picture(plan, workspace), target))
        except Exception:  # noqa: BLE001, S112 - pictures are best effort
            continue
    return written


def _attach_roadmap(plan: Any, workspace: Any) -> None:
    """A plan read from JSON has no roadmap analysis; it is deterministic (no random
    numbers), so recompute it for the picture (Voronoi diagram, d_min profile)."""
    if getattr(plan, "roadmap", None) is not None or not plan.stopovers:
        return
    try:
        from prtv_bench.params import PlannerParams
        from prtv_bench.search.prtv import analyse_workspace

        params = PlannerParams().with_overrides(
            {k: v for k, v in plan.parameters.items() if k in PlannerParams.names()})
        plan.roadmap = analyse_workspace(workspace, params)
    except Exception:  # noqa: BLE001, S110 - the picture just has less in it
        pass


def write_figures(out_dir: str | os.PathLike[str], df: pd.DataFrame,
                  summary: pd.DataFrame | None = None,
                  meta: dict[str, Any] | None = None) -> list[Path]:
    """All figures of a results folder into ``out_dir/figures`` (PNG); returns the paths."""
    out = Path(out_dir)
    meta = meta or {}
    summary = summarize(df) if summary is None else summary
    written: list[Path] = []
    fig_dir = out / FIGURES_DIR
    sweep = summary["grid_point"].astype(str).ne("").any()
    if not sweep:
        written.append(save_figure(plot_table1(summary), fig_dir / "table1_comparison.png"))
    else:
        for planner in _ordered(summary["label"].astype(str)):
            written.append(save_figure(plot_sweep_heatmaps(summary, planner),
                                       path_inside(out, FIGURES_DIR, name=f"sweep_{planner}",
                                                   suffix=".png")))
    written.append(save_figure(plot_distributions(df), fig_dir / "distributions.png"))
    written.append(save_figure(plot_success_vs_time(df, time_limit_s=meta.get("time_limit_s")),
                               fig_dir / "success_vs_time.png"))
    written += _fallback_plan_pictures(out, df, meta)
    return written
