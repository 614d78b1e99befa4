"""Figures of a results folder: the Table I comparison, per-planner distributions of time and
steps, success vs time budget, sweep heat maps, and one Fig. 2/3/6-style picture per
workspace (:mod:`.plan_pictures`, from the saved plan files).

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
from prtv_bench.plots.plan_pictures import draw_plan_pictures, plan_picture  # noqa: E402
from prtv_bench.results.store import FIGURES_DIR, path_inside  # noqa: E402
from prtv_bench.results.tables import grid_values, summarize  # noqa: E402

__all__ = ["mean_std_bars", "plan_picture", "plot_distributions", "plot_success_vs_time",
           "plot_sweep_heatmaps", "plot_table1", "run_groups", "save_figure",
           "write_figures"]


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
#: the time panel switches to a log axis when the largest mean is this many times the
#: smallest (PRT's seconds beside PRT-V's tenths would otherwise be invisible)
LOG_SPREAD = 30.0


def mean_std_bars(mean: np.ndarray, std: np.ndarray, *, floor: float = 0.0) -> np.ndarray:
    """Asymmetric error bars (2, n) of mean ± std whose lower end stops at ``floor`` (0 on a
    linear axis, the axis' bottom on a log axis): a running time or a step count is never
    negative, so a bar reaching below it would mislead."""
    mean = np.asarray(mean, dtype=float)
    std = np.nan_to_num(np.asarray(std, dtype=float))
    lower = np.where(np.isfinite(mean), np.minimum(std, np.maximum(mean - floor, 0.0)), 0.0)
    upper = np.where(np.isfinite(mean), std, 0.0)
    return np.vstack([lower, upper])


def plot_table1(summary: pd.DataFrame, axes: Sequence[Axes] | None = None) -> Figure:
    """Three panels: success ratio (95 % Wilson interval), mean running time and mean total
    steps (mean ± std over the solved runs, bars clipped at 0; the time axis is
    logarithmic when the means span more than :data:`LOG_SPREAD`); planners on x, one bar
    per workspace."""
    ax_s, ax_t, ax_n = _axes(axes, 3, size=(4.6, 3.8))
    labels = _ordered(summary["label"].astype(str))
    workspaces = _ordered(summary["workspace"].astype(str))
    width = 0.8 / max(1, len(workspaces))
    x = np.arange(len(labels))
    means = pd.to_numeric(summary["time_mean_s"], errors="coerce").to_numpy(dtype=float)
    positive = means[np.isfinite(means) & (means > 0)]
    log_time = len(positive) > 1 and positive.max() / positive.min() > LOG_SPREAD
    time_floor = float(positive.min()) / 4.0 if log_time else 0.0
    for j, (ws, color) in enumerate(zip(workspaces, _colors(len(workspaces)), strict=True)):
        sub = summary[summary["workspace"].astype(str) == ws].set_index("label")
        sub = sub.reindex(labels)
        pos = x - 0.4 + width * (j + 0.5)
        sr = sub["success_ratio"].to_numpy(dtype=float)
        lo = sr - sub["success_ci_low"].to_numpy(dtype=float)
        hi = sub["success_ci_high"].to_numpy(dtype=float) - sr
        ax_s.bar(pos, sr, width, yerr=np.nan_to_num([lo, hi]), capsize=3, color=color,
                 label=ws)
        for ax, m, s, floor in ((ax_t, "time_mean_s", "time_std_s", time_floor),
                                (ax_n, "steps_mean", "steps_std", 0.0)):
            mean = sub[m].to_numpy(dtype=float)
            ax.bar(pos, mean, width, yerr=mean_std_bars(mean, sub[s].to_numpy(dtype=float),
                                                        floor=floor),
                   capsize=3, color=color, label=ws)
    for ax, title, ylabel in ((ax_s, "Success ratio", "solved / runs (95 % Wilson)"),
                              (ax_t, "Running time", "seconds, mean ± std"),
                              (ax_n, "Total steps", "steps, mean ± std")):
        ax.set_xticks(x, labels, rotation=20, ha="right")
        ax.set_title(title)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    ax_s.set_ylim(0, 1.05)
    if log_time:
        ax_t.set_yscale("log")
        ax_t.set_ylim(bottom=time_floor)
        ax_t.set_title("Running time (log axis)")
    else:
        ax_t.set_ylim(bottom=0)
    ax_n.set_ylim(bottom=0)
    fig = ax_s.figure
    if len(workspaces) > 1:
        handles, names = ax_s.get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncols=len(workspaces),
                   fontsize=8)
    fig.suptitle("Table I: comparison of the planners (time and steps over the solved "
                 "runs; steps are waypoints for OMPL peers)", fontsize=10)
    return fig


# =================================================================== runs per group
def run_groups(df: pd.DataFrame) -> tuple[pd.Series, list[str]]:
    """The group of every run for the distribution plots, and the groups in order: the
    planner label, or in a sweep ``label`` plus the grid point (one group per grid point
    and planner), so that a sweep is not pooled into one box per planner."""
    labels = df.get("planner_label", df["planner"]).astype(str)
    labels = labels.where(labels.ne("") & labels.ne("nan"), df["planner"].astype(str))
    grid = _grid_text(df)
    if not grid.ne("").any():
        return labels, _ordered(labels)
    single = len(set(labels)) == 1
    text = grid.map(lambda g: "\n".join(f"{k}={repr_value(v)}"
                                         for k, v in grid_values(g).items()) or g)
    groups = text if single else labels + "\n" + text
    return groups, _ordered(groups)


def _grid_text(df: pd.DataFrame) -> pd.Series:
    """The grid point of every run as text ('' outside a sweep or when missing)."""
    if "grid_point" not in df:
        return pd.Series([""] * len(df), index=df.index, dtype=object)
    g = df["grid_point"].astype(object)
    return g.where(g.notna(), "").astype(str).replace("nan", "")


def _who(df: pd.DataFrame) -> str:
    """The planner label when every run has the same one (a one-planner sweep), else ''."""
    labels = set(df.get("planner_label", df["planner"]).astype(str))
    return labels.pop() if len(labels) == 1 else ""


def plot_distributions(df: pd.DataFrame, axes: Any = None) -> Figure:
    """Box plots of running time and total steps per planner (per grid point and planner
    in a sweep; solved runs), one row of two panels per workspace."""
    workspaces = _ordered(df["workspace"].astype(str))
    groups, names = run_groups(df)
    sweep = bool(_grid_text(df).ne("").any())
    lines = max((n.count("\n") + 1 for n in names), default=1)
    upright = len(names) <= 6
    width = max(4.2, (0.95 if upright else 0.32) * len(names) + 1.4)
    height = 3.2 + (0.16 * lines if upright else 0.09 * max(map(len, names), default=0))
    axs = _axes(axes, 2 * len(workspaces), ncols=2 if upright else 1, size=(width, height))
    who = _who(df) if sweep else ""
    for i, ws in enumerate(workspaces):
        mask = (df["workspace"].astype(str) == ws) & (df["status"] == "solved")
        sub, grp = df[mask], groups[mask]
        for ax, col, ylabel in ((axs[2 * i], "plan_time_s", "running time [s]"),
                                (axs[2 * i + 1], "steps", "total steps")):
            data = [pd.to_numeric(sub.loc[grp == g, col], errors="coerce").dropna()
                    .to_numpy(dtype=float) for g in names]
            if any(len(d) for d in data):
                ax.boxplot([d if len(d) else [np.nan] for d in data], tick_labels=names,
                           showmeans=True)
                if col == "plan_time_s":
                    vals = np.concatenate([d for d in data if len(d)])
                    if len(vals) and vals.min() > 0 and vals.max() / vals.min() > 50:
                        ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "no solved runs", ha="center", transform=ax.transAxes)
            title = (f"{who + ' on ' if who else ''}{ws}\n{ylabel} per grid point"
                     if sweep else f"{ws}: {ylabel}")
            ax.set_title(title, fontsize=9)
            ax.set_ylabel(ylabel)
            ax.tick_params(axis="x", labelrotation=0 if upright else 90,
                           labelsize=8 if upright else 7)
            ax.grid(axis="y", alpha=0.3)
    return axs[0].figure


def plot_success_vs_time(df: pd.DataFrame, axes: Any = None, *,
                         time_limit_s: float | None = None) -> Figure:
    """Fraction of runs solved within a time budget t, per planner (per grid point and
    planner in a sweep; one panel per workspace): the empirical distribution of solve times
    over all runs."""
    workspaces = _ordered(df["workspace"].astype(str))
    groups, names = run_groups(df)
    sweep = bool(_grid_text(df).ne("").any())
    who = _who(df) if sweep else ""
    many = len(names) > 8
    axs = _axes(axes, len(workspaces), ncols=min(3, len(workspaces)),
                size=(6.4 if many else 4.6, 3.8))
    cmap = matplotlib.colormaps["viridis"]
    colors = dict(zip(names, _colors(len(names)) if len(names) <= 10 else
                      [cmap(i / max(len(names) - 1, 1)) for i in range(len(names))],
                      strict=True))
    times_all = pd.to_numeric(df["plan_time_s"], errors="coerce")
    limit = time_limit_s or (float(np.nanmax(df["time_limit_s"]))
                             if "time_limit_s" in df and df["time_limit_s"].notna().any()
                             else float(np.nanmax(times_all)) if times_all.notna().any()
                             else 1.0)
    t_min = max(1e-3, float(np.nanmin(times_all[times_all > 0])) if (times_all > 0).any()
                else 1e-3)
    for ax, ws in zip(axs, workspaces, strict=True):
        in_ws = df["workspace"].astype(str) == ws
        for g in names:
            runs = df[in_ws & (groups == g)]
            if not len(runs):
                continue
            t = np.sort(pd.to_numeric(runs.loc[runs["status"] == "solved", "plan_time_s"],
                                      errors="coerce").dropna().to_numpy(dtype=float))
            frac = np.arange(1, len(t) + 1) / len(runs)
            xs = np.concatenate([[t_min], t, [limit]])
            ys = np.concatenate([[0.0], frac, [frac[-1] if len(frac) else 0.0]])
            ax.step(xs, ys, where="post", color=colors[g], label=g.replace("\n", ", "))
        ax.axvline(limit, color="0.5", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("time budget t [s]")
        ax.set_ylabel("fraction solved within t")
        ax.set_title(f"{who} on {ws}, per grid point" if who else ws, fontsize=9)
        ax.grid(alpha=0.3)
        if many:
            ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.01, 0.5))
        else:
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
# ``plan_picture(plan, workspace)`` lives in :mod:`.plan_pictures` (imported above).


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


def write_figures(out_dir: str | os.PathLike[str], df: pd.DataFrame,
                  summary: pd.DataFrame | None = None,
                  meta: dict[str, Any] | None = None) -> list[Path]:
    """All figures of a results folder into ``out_dir/figures`` (PNG); returns the paths.

    The plan pictures (``plan_<workspace>.png``) are drawn here, from the plan files in
    ``out_dir/plans`` (:func:`.plan_pictures.draw_plan_pictures`); the batch's workers
    draw none. ``meta`` is the folder's :class:`~prtv_bench.results.meta.Meta` or a
    mapping (only ``time_limit_s`` is read)."""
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
    written += draw_plan_pictures(out, df)
    return written
