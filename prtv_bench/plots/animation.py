"""The animation and the snapshot strip of one locomotion simulation (Fig. 7 style).

- :func:`animate`: a GIF of :data:`GIF_SIZE` pixels: an overview of the whole plan, a top
  view and an equal-aspect perspective that follow the truss (cropped to its
  neighbourhood), and a time line; instants with a violated limit have a red title naming
  the constraints, their members out of limits are red, and the time line ticks every
  violated instant.
- :func:`plot_strip`: one figure with a row of 3-4 perspective panels of the truss rolling
  along its support polygons, at the same scale, for a paper.

Both take a :class:`~prtv_bench.locomotion.checks.LocomotionResult` and return the Figure;
nothing calls ``plt.show()``.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import PillowWriter  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from prtv_bench.locomotion.checks import LocomotionResult  # noqa: E402
from prtv_bench.locomotion.trajectory import PHASES  # noqa: E402
from prtv_bench.plots.locomotion import (  # noqa: E402
    _VIOLATION,
    _obstacle_outlines,
    plot_perspective,
    plot_top_view,
    series_violations,
    truss_height,
    violation_text,
)

log = logging.getLogger(__name__)

#: figure size (inches) and resolution of the GIF: GIF_SIZE pixels
GIF_FIGSIZE = (12.0, 5.6)
GIF_DPI = 100
GIF_SIZE = (int(GIF_FIGSIZE[0] * GIF_DPI), int(GIF_FIGSIZE[1] * GIF_DPI))
#: the follow views: half-width in L̂ of the support polygon (top view, perspective) and
#: the perspective's height over its width
FOLLOW_HALF = 1.5
PERSPECTIVE_HALF = 1.2
BOX_HEIGHT = 0.45
#: default number of panels of the strip
STRIP_PANELS = 4


def frame_instants(result: LocomotionResult, frames: int) -> np.ndarray:
    """Indices of the recorded instants shown: ``frames`` evenly spaced ones, of which the
    nearest to the start of each violation episode (up to a third of them) is moved onto
    it, so that an animation of an infeasible run shows its violations."""
    count = len(result.series)
    picks = np.linspace(0, count - 1, max(min(int(frames), count), 1)).round().astype(int)
    flag = np.asarray(result.series.violated, dtype=bool)
    if flag.any() and len(picks) > 2:
        starts = np.nonzero(flag & ~np.r_[False, flag[:-1]])[0]
        moved: set[int] = set()
        for e in starts[:max(len(picks) // 3, 1)]:
            order = np.argsort(np.abs(picks - e), kind="stable")
            j = next((int(k) for k in order if int(k) not in moved), None)
            if j is not None:
                picks[j] = e
                moved.add(j)
        picks = np.sort(picks)
    return np.unique(picks)


def _follow_half(result: LocomotionResult, i: int) -> float:
    return FOLLOW_HALF * float(result.series.support_length_m[i]) + 0.05


def animate(result: LocomotionResult, path: str | os.PathLike[str], *, frames: int = 120,
            fps: int = 10, dpi: int = GIF_DPI, title: str | None = None) -> Figure:
    """Write a GIF of the rolling truss (:data:`GIF_SIZE` pixels at the default ``dpi``):
    whole-plan overview, top view and equal-aspect perspective that follow the truss, and
    a time line with the violated instants. ``frames`` instants (:func:`frame_instants`)."""
    s = result.series
    picks = frame_instants(result, frames)
    fig = plt.figure(figsize=GIF_FIGSIZE, facecolor="white")
    grid = fig.add_gridspec(2, 3, width_ratios=[0.85, 1.0, 1.3], height_ratios=[1, 0.06],
                            left=0.04, right=0.995, top=0.875, bottom=0.085, wspace=0.18,
                            hspace=0.2)
    ax_map = fig.add_subplot(grid[0, 0])
    ax_top = fig.add_subplot(grid[0, 1])
    ax_3d = fig.add_subplot(grid[0, 2], projection="3d")
    ax_time = fig.add_subplot(grid[1, :])
    cursor, marker, frame_box = _static_views(result, ax_map, ax_time)
    head = title or f"locomotion over {len(result.polygons)} polygons"
    heading = fig.suptitle(head, fontsize=11, y=0.975)
    z_ratio = BOX_HEIGHT * 2.0

    def draw(k: int) -> None:
        i = int(picks[k])
        ax_top.cla()
        ax_3d.cla()
        half = _follow_half(result, i)
        plot_top_view(ax_top, result, i, window=half)
        half_3d = PERSPECTIVE_HALF * float(s.support_length_m[i]) + 0.05
        top = max(z_ratio * half_3d, 1.1 * float(s.poses[i, :, 2].max()))
        plot_perspective(ax_3d, result, i, window=half_3d, z_top=top, zoom=0.95)
        ax_top.set_title("top view, following the truss", fontsize=9)
        ax_3d.set_title("perspective (one scale on x, y, z)", fontsize=9)
        cursor.set_xdata([s.time_s[i]])
        marker.set_data([s.com_xy[i, 0]], [s.com_xy[i, 1]])
        c = s.com_xy[i]
        frame_box.set_verts([[(c[0] - half, c[1] - half), (c[0] + half, c[1] - half),
                              (c[0] + half, c[1] + half), (c[0] - half, c[1] + half)]])
        what = violation_text(result, i)
        heading.set_text(f"{head}\nt = {s.time_s[i]:.0f} s, step {s.step[i]} of "
                         f"{max(len(result.polygons) - 1, 0)}, {PHASES[s.phase[i]]}"
                         + (f" — VIOLATED: {what}" if what else ""))
        heading.set_color(_VIOLATION if what else "black")

    # one draw per frame (FuncAnimation.save would draw each frame twice on Agg)
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, os.fspath(path), dpi):
        for k in range(len(picks)):
            draw(k)
            writer.grab_frame()
    return fig


def _static_views(result: LocomotionResult, ax_map, ax_time):
    """The overview (whole plan, x_C path) and the time line, drawn once; returns the
    artists a frame moves (time cursor, truss marker, follow window)."""
    s = result.series
    feet = np.array([p.feet for p in result.polygons])
    ax_map.add_collection(PolyCollection(feet, facecolors="none", edgecolors="0.6", lw=0.4))
    outlines = _obstacle_outlines(result)
    if outlines:
        ax_map.add_collection(PolyCollection(outlines, facecolors="black", edgecolors="none"))
    ax_map.plot(s.com_xy[:, 0], s.com_xy[:, 1], "-", color="tab:green", lw=0.7)
    flag = np.asarray(s.violated, dtype=bool)
    if flag.any():
        ax_map.plot(s.com_xy[flag, 0], s.com_xy[flag, 1], ".", color=_VIOLATION, ms=3,
                    label="violated")
        ax_map.legend(loc="best", fontsize=7)
    (marker,) = ax_map.plot([], [], "o", color="tab:orange", mec="k", ms=7, zorder=5)
    frame_box = PolyCollection([np.zeros((4, 2))], facecolors="none",
                               edgecolors="tab:orange", lw=1.2, zorder=5)
    ax_map.add_collection(frame_box)
    pts = np.concatenate([feet.reshape(-1, 2), s.com_xy])
    low, high = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(float((high - low).max()), 1.0)
    ax_map.set_xlim(low[0] - pad, high[0] + pad)
    ax_map.set_ylim(low[1] - pad, high[1] + pad)
    ax_map.set_aspect("equal")
    ax_map.set_title("whole plan", fontsize=9)
    ax_map.tick_params(labelsize=7)
    t = s.time_s
    ax_time.axhline(0.5, color="0.7", lw=3)
    viol = series_violations(result)
    for m in viol.values():
        ax_time.plot(t[m], np.full(int(m.sum()), 0.5), "|", color=_VIOLATION, ms=12)
    ax_time.set_xlim(float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0)
    ax_time.set_ylim(0, 1)
    ax_time.set_yticks([])
    ax_time.tick_params(labelsize=7)
    ax_time.set_xlabel("time [s]" + ("   (red: a limit violated)" if viol else
                                     "   (no limit violated)"), fontsize=8, labelpad=1)
    cursor = ax_time.axvline(float(t[0]), color="tab:orange", lw=2.5)
    return cursor, marker, frame_box


# ---------------------------------------------------------------------------- the strip
def strip_instants(result: LocomotionResult, panels: int = STRIP_PANELS) -> np.ndarray:
    """``panels`` recorded instants spread over the plan: the middle instant (mid-roll) of
    evenly spaced polygon steps, the first and the last step included."""
    s = result.series
    steps = np.unique(s.step)
    chosen = steps[np.linspace(0, len(steps) - 1, max(int(panels), 1)).round().astype(int)]
    out = []
    for st in chosen:
        idx = np.nonzero(s.step == st)[0]
        out.append(int(idx[len(idx) // 2]))
    return np.array(out, dtype=int)


def plot_strip(result: LocomotionResult, axes=None, *, panels: int = STRIP_PANELS,
               title: str | None = None) -> Figure:
    """A row of ``panels`` (3 or 4 for a paper) perspective snapshots of the truss rolling
    along its support polygons, all at one scale and with equal 3-D aspect, so its size
    changes show; ``axes``: that many 3-D Axes, else a new figure."""
    s = result.series
    idx = strip_instants(result, panels)
    if axes is None:
        fig = Figure(figsize=(3.9 * len(idx), 3.6), layout="constrained")
        axes = [fig.add_subplot(1, len(idx), k + 1, projection="3d") for k in range(len(idx))]
    axes = list(np.ravel(axes))[:len(idx)]
    half = PERSPECTIVE_HALF * float(s.support_length_m[idx].max()) + 0.05
    top = max(BOX_HEIGHT * 2.0 * half, 1.1 * truss_height(result))
    last = max(len(result.polygons) - 1, 0)
    for k, (ax, i) in enumerate(zip(axes, idx, strict=True)):
        plot_perspective(ax, result, int(i), window=half, z_top=top, zoom=1.1)
        what = violation_text(result, int(i))
        ax.set_title(f"({chr(ord('a') + k)}) t = {s.time_s[i]:.0f} s, step {s.step[i]} of "
                     f"{last}\nL̂ = {s.support_length_m[i]:.2f} m"
                     + (f", VIOLATED: {what}" if what else ""), fontsize=9,
                     color=_VIOLATION if what else "black")
    fig = axes[0].figure
    fig.suptitle(title or f"The truss rolling along its {len(result.polygons)} support "
                 "polygons", fontsize=11)
    return fig


def strip_path(gif_path: str | os.PathLike[str]) -> Path:
    """Where ``simulate --animate out.gif`` writes the strip: ``out_strip.png`` beside it."""
    p = Path(gif_path)
    return p.with_name(f"{p.stem}_strip.png")


def write_strip(result: LocomotionResult, path: str | os.PathLike[str], *,
                panels: int = STRIP_PANELS, dpi: int = 150,
                title: str | None = None) -> Path:
    """Draw :func:`plot_strip` and save it as a PNG (atomically); returns the path."""
    from prtv_bench.plots.results import save_figure

    return save_figure(plot_strip(result, panels=panels, title=title), path, dpi=dpi)


__all__ = ["GIF_DPI", "GIF_FIGSIZE", "GIF_SIZE", "STRIP_PANELS", "animate", "frame_instants",
           "plot_strip", "strip_instants", "strip_path", "write_strip"]
