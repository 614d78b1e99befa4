"""Figures of one locomotion simulation (Fig. 7 style) and its time series.

- :func:`plot_top_view`: obstacles, support polygons, x_C trail and the truss from above.
- :func:`plot_perspective`: the truss in 3D over the nearby support polygons and obstacles.
- :func:`plot_time_series`: member lengths and stability margin (plus minimum angle and
  manipulability) over time, with their limits and the violations marked.
- :func:`animate`: a GIF of the truss rolling, top view and perspective side by side
  (matplotlib animation, Pillow writer).

Every function takes Axes (or a Figure) and returns the Figure; none calls ``plt.show()``.
"""

from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

from prtv_bench.locomotion.checks import LocomotionResult  # noqa: E402
from prtv_bench.locomotion.trajectory import PHASES  # noqa: E402
from prtv_bench.locomotion.truss import MEMBERS  # noqa: E402

_BOTTOM = "tab:blue"
_MEMBER = "0.15"
_GROUND_NODE = "tab:red"
_TOP_NODE = "tab:blue"
_PHASE_COLOURS = {"start": "0.8", "moving": "#d9ead3", "landing": "#fce5cd",
                  "transfer": "#cfe2f3", "lift": "#ead1dc"}


def _obstacle_outlines(result: LocomotionResult,
                       window: tuple[np.ndarray, float] | None = None) -> list[np.ndarray]:
    """Exterior rings of the obstacles, optionally clipped to a square window (centre, half)."""
    ws = result.workspace
    if ws is None or not ws.obstacles:
        return []
    geoms = ws.geometries
    if window is not None:
        centre, half = window
        box = shapely.box(centre[0] - half, centre[1] - half, centre[0] + half,
                          centre[1] + half)
        geoms = [g for g in shapely.intersection(geoms, box) if not g.is_empty]
    out = []
    for geom in geoms:
        for poly in getattr(geom, "geoms", [geom]):
            if getattr(poly, "exterior", None) is not None:
                out.append(np.asarray(poly.exterior.coords)[:, :2])
    return out


def _index(result: LocomotionResult, index: int | None) -> int:
    n = len(result.series)
    return n - 1 if index is None else int(np.clip(index if index >= 0 else n + index, 0, n - 1))


def plot_top_view(ax: Axes, result: LocomotionResult, index: int | None = None, *,
                  window: float | None = None) -> Figure:
    """Top view at series instant ``index`` (default: the last one).

    ``window``: half-width (m) of a view centred on the truss; default the whole plan.
    """
    s = result.series
    i = _index(result, index)
    feet = np.array([p.feet for p in result.polygons])
    ax.add_collection(PolyCollection(feet, facecolors="none", edgecolors="0.7", lw=0.5))
    outlines = _obstacle_outlines(result)
    if outlines:
        ax.add_collection(PolyCollection(outlines, facecolors="black", edgecolors="none"))
    ax.plot(s.com_xy[:i + 1, 0], s.com_xy[:i + 1, 1], "-", color="tab:green", lw=0.8,
            label="x_C")
    pose = s.poses[i]
    segs = pose[MEMBERS][:, :, :2]
    ax.add_collection(LineCollection(segs, colors=_MEMBER, lw=1.2))
    ground = s.ground[i]
    ax.plot(pose[ground, 0], pose[ground, 1], "o", color=_GROUND_NODE, ms=4)
    ax.plot(pose[~ground, 0], pose[~ground, 1], "o", color=_TOP_NODE, ms=4)
    ax.plot(*s.com_xy[i], "x", color="tab:green", ms=6)
    ax.set_aspect("equal")
    if window is None:
        pts = np.concatenate([feet.reshape(-1, 2), s.poses[:, :, :2].reshape(-1, 2)])
        low, high = pts.min(axis=0), pts.max(axis=0)
        pad = 0.05 * max(float((high - low).max()), 1.0)
        ax.set_xlim(low[0] - pad, high[0] + pad)
        ax.set_ylim(low[1] - pad, high[1] + pad)
    else:
        c = s.com_xy[i]
        ax.set_xlim(c[0] - window, c[0] + window)
        ax.set_ylim(c[1] - window, c[1] + window)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"t = {s.time_s[i]:.0f} s, step {s.step[i]}, {PHASES[s.phase[i]]}")
    return ax.figure


def plot_perspective(ax, result: LocomotionResult, index: int | None = None, *,
                     window: float | None = None) -> Figure:
    """Perspective (3D) view of the truss at ``index``; ``ax`` must be a 3D Axes."""
    s = result.series
    i = _index(result, index)
    pose = s.poses[i]
    l_hat = float(s.support_length_m[i])
    half = window if window is not None else 1.6 * l_hat
    c = s.com_xy[i]
    near = [p.feet for p in result.polygons
            if np.abs(p.feet - c).max() < 2 * half]
    if near:
        tri = [np.column_stack([f, np.zeros(3)]) for f in near]
        ax.add_collection3d(Poly3DCollection(tri, facecolors=(0.8, 0.8, 0.8, 0.25),
                                             edgecolors="0.6", linewidths=0.4))
    height = 1.2 * math.sqrt(6.0) / 3.0 * l_hat
    for outline in _obstacle_outlines(result, window=(c, half)):
        walls = [np.array([[*outline[k], 0.0], [*outline[k + 1], 0.0],
                           [*outline[k + 1], height], [*outline[k], height]])
                 for k in range(len(outline) - 1)]
        ax.add_collection3d(Poly3DCollection(walls, facecolors=(0.1, 0.1, 0.1, 0.35),
                                             edgecolors="none"))
    ax.add_collection3d(Line3DCollection(pose[MEMBERS], colors=_MEMBER, linewidths=1.5))
    ground = s.ground[i]
    ax.scatter(*pose[ground].T, color=_GROUND_NODE, s=12, depthshade=False)
    ax.scatter(*pose[~ground].T, color=_TOP_NODE, s=12, depthshade=False)
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(0.0, 2 * half * 0.6)
    try:
        ax.set_box_aspect((1.0, 1.0, 0.6))
    except AttributeError:  # pragma: no cover - old matplotlib
        pass
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=25, azim=-60)
    return ax.figure


def plot_time_series(fig: Figure, result: LocomotionResult) -> Figure:
    """Member lengths, stability margin, minimum node angle and manipulability over time."""
    s = result.series
    p = result.params
    axes = fig.subplots(4, 1, sharex=True)
    t = s.time_s
    # phase bands on every panel
    for ax in axes:
        _phase_bands(ax, s)
    ax = axes[0]
    ax.plot(t, s.member_lengths_m, lw=0.6)
    ax.plot(t, s.nominal_length_m, "k--", lw=1.0, label="nominal L̂")
    ax.axhline(p.max_member_length_m, color="tab:red", lw=0.8, ls=":")
    ax.axhline(p.min_member_length_m, color="tab:red", lw=0.8, ls=":")
    top = max(float(s.member_lengths_m.max()), float(s.nominal_length_m.max()))
    ax.set_ylim(0.0, 1.1 * max(top, p.min_member_length_m))
    ax.set_ylabel("member length [m]")
    ax.legend(loc="upper right", fontsize=7)
    ax = axes[1]
    ax.plot(t, s.stability_margin_m, color="tab:green", lw=0.8, label="margin")
    ax.plot(t, p.stability_margin_ratio * s.support_length_m, color="tab:red", lw=0.8,
            ls=":", label="limit")
    ax.set_ylabel("stability margin [m]")
    ax.legend(loc="upper right", fontsize=7)
    ax = axes[2]
    ax.plot(t, s.min_node_angle_deg, lw=0.8, label="min node angle")
    ax.plot(t, s.max_face_angle_deg, lw=0.8, label="max face angle")
    ax.axhline(p.min_node_angle_deg, color="tab:red", lw=0.8, ls=":")
    ax.axhline(p.max_face_angle_deg, color="tab:red", lw=0.8, ls=":")
    ax.set_ylabel("angle [deg]")
    ax.legend(loc="upper right", fontsize=7)
    ax = axes[3]
    ax.plot(t, s.manipulability, lw=0.8, color="tab:purple")
    ax.axhline(p.min_manipulability, color="tab:red", lw=0.8, ls=":")
    ax.set_ylabel("manipulability")
    ax.set_xlabel("time [s]")
    if s.violated.any():
        for ax in axes:
            ax.plot(t[s.violated], np.full(int(s.violated.sum()), ax.get_ylim()[0]), "|",
                    color="tab:red", ms=6)
    verdict = "feasible" if result.feasible else "infeasible: " + ", ".join(
        f"{k} {v}" for k, v in result.violations.items() if v)
    axes[0].set_title(f"locomotion over {len(result.polygons)} polygons, {verdict}",
                      fontsize=9)
    return fig


def _phase_bands(ax: Axes, s) -> None:
    if len(s.time_s) < 2:
        return
    cuts = np.nonzero(np.diff(s.phase))[0] + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, len(s.phase) - 1]
    for lo, hi in zip(starts, ends, strict=True):
        ax.axvspan(s.time_s[max(lo - 1, 0)], s.time_s[hi],
                   color=_PHASE_COLOURS.get(PHASES[s.phase[lo]], "white"), lw=0, alpha=0.6)


def animate(result: LocomotionResult, path: str | os.PathLike[str], *, frames: int = 120,
            fps: int = 10, dpi: int = 80) -> Figure:
    """Write a GIF of the rolling truss (Fig. 7 style): a top view of the whole plan, a top
    view that follows the truss, and a perspective view, side by side.

    ``frames`` instants are taken evenly over the recorded series.
    """
    s = result.series
    count = len(s)
    picks = np.unique(np.linspace(0, count - 1, max(int(frames), 1)).round().astype(int))
    fig = plt.figure(figsize=(14, 4.8))
    ax_map = fig.add_subplot(1, 3, 1)
    ax_top = fig.add_subplot(1, 3, 2)
    ax_3d = fig.add_subplot(1, 3, 3, projection="3d")
    zoom = 2.0 * float(s.support_length_m.max())

    def draw(k: int):
        for ax in (ax_map, ax_top, ax_3d):
            ax.cla()
        plot_top_view(ax_map, result, int(picks[k]))
        plot_top_view(ax_top, result, int(picks[k]), window=zoom)
        plot_perspective(ax_3d, result, int(picks[k]))
        return []

    anim = FuncAnimation(fig, draw, frames=len(picks), interval=1000 / fps, blit=False)
    anim.save(os.fspath(path), writer=PillowWriter(fps=fps), dpi=dpi)
    return fig
