"""Figures of one locomotion simulation (Fig. 7 style) and its time series.

- :func:`plot_top_view`: obstacles, support polygons, x_C trail and the truss from above
  (the whole plan, or a window that follows the truss).
- :func:`plot_perspective`: the truss in 3D over the nearby support polygons and obstacles,
  with an equal aspect on all three axes.
- :func:`plot_time_series`: member lengths and stability margin (plus angles and
  manipulability) over time, with their limits, the gait's phases and the instants where a
  panel's own limit is violated; a raster of every violated constraint.
- :func:`series_violations` / :func:`violated_members`: which constraint (and which member)
  is violated at each recorded instant, for the figures and the animation.
- :mod:`.animation` writes the GIF and the snapshot strip (``animate`` is re-exported here).

Every function takes Axes (or a Figure) and returns the Figure; none calls ``plt.show()``.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

from prtv_bench.locomotion.checks import LocomotionResult  # noqa: E402
from prtv_bench.locomotion.trajectory import PHASES  # noqa: E402
from prtv_bench.locomotion.truss import MEMBERS, member_label  # noqa: E402

_MEMBER = "0.15"
_VIOLATION = "#d62728"
_GROUND_NODE = "tab:red"
_TOP_NODE = "tab:blue"
_PHASE_COLOURS = {"start": "0.8", "moving": "#d9ead3", "landing": "#fce5cd",
                  "transfer": "#cfe2f3", "lift": "#ead1dc"}
#: member colours of the time series: bottom triangle blues, top triangle greens, sides
#: oranges/reds/purples (12 distinct colours, tab20 pairs)
_MEMBER_COLOURS = [matplotlib.colormaps["tab20"](i) for i in
                   (0, 1, 18, 4, 5, 19, 2, 3, 6, 7, 8, 9)]
#: the constraints each panel of the time series shows
_PANEL_CONSTRAINTS = (("member_length",), ("stability",), ("node_angle", "face_angle"),
                      ("manipulability",))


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


# ---------------------------------------------------------------------------- violations
def series_violations(result: LocomotionResult) -> dict[str, np.ndarray]:
    """Per violated constraint, a (T,) mask of the recorded instants that break it.

    The checks' own flag (``series.violated``, any constraint) is the authority; the
    constraint is told from the recorded values with the same limits as
    :mod:`prtv_bench.locomotion.checks`. Instants flagged for a constraint the series does
    not record (member speed, ground contact) are under ``other``. Empty for a feasible
    run."""
    s, p = result.series, result.params
    flag = np.asarray(s.violated, dtype=bool)
    if not flag.any():
        return {}
    lengths = s.member_lengths_m
    masks = {
        "member_length": ((lengths < p.min_member_length_m)
                          | (lengths > p.max_member_length_m)).any(axis=1),
        "node_angle": s.min_node_angle_deg < p.min_node_angle_deg,
        "face_angle": s.max_face_angle_deg > p.max_face_angle_deg,
        "manipulability": s.manipulability < p.min_manipulability,
        "member_distance": s.min_member_distance_m
        < p.min_member_distance_ratio * s.support_length_m,
        "stability": s.stability_margin_m < p.stability_margin_ratio * s.support_length_m,
        "obstacle": s.obstacle_clearance_m <= p.min_obstacle_clearance_m,
    }
    out = {k: m & flag for k, m in masks.items() if (m & flag).any()}
    known = np.zeros_like(flag)
    for m in out.values():
        known |= m
    if (flag & ~known).any():
        out["other"] = flag & ~known
    return out


def violated_members(result: LocomotionResult) -> np.ndarray:
    """(T, 12) bool: members outside their length limits at each recorded instant."""
    s, p = result.series, result.params
    lengths = s.member_lengths_m
    return ((lengths < p.min_member_length_m) | (lengths > p.max_member_length_m)) \
        & np.asarray(s.violated, dtype=bool)[:, None]


def violation_text(result: LocomotionResult, index: int) -> str:
    """The constraints violated at instant ``index`` ('' when none)."""
    return ", ".join(k for k, m in series_violations(result).items() if m[index])


# ---------------------------------------------------------------------------- views
def plot_top_view(ax: Axes, result: LocomotionResult, index: int | None = None, *,
                  window: float | None = None) -> Figure:
    """Top view at series instant ``index`` (default: the last one).

    ``window``: half-width (m) of a view centred on x_C; default the whole plan. Members
    outside their length limits are drawn red and the title says what is violated.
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
    bad = violated_members(result)[i]
    segs = pose[MEMBERS][:, :, :2]
    ax.add_collection(LineCollection(segs, colors=[_VIOLATION if b else _MEMBER for b in bad],
                                     lw=[2.4 if b else 1.2 for b in bad]))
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
    what = violation_text(result, i)
    ax.set_title(f"t = {s.time_s[i]:.0f} s, step {s.step[i]}, {PHASES[s.phase[i]]}"
                 + (f"\nVIOLATED: {what}" if what else ""), fontsize=9,
                 color=_VIOLATION if what else "black")
    return ax.figure


def truss_height(result: LocomotionResult) -> float:
    """The highest node over the whole recorded motion (m)."""
    return float(max(result.series.poses[..., 2].max(), 1e-3))


def plot_perspective(ax, result: LocomotionResult, index: int | None = None, *,
                     window: float | None = None, z_top: float | None = None,
                     polygons: bool = True, zoom: float = 1.0) -> Figure:
    """Perspective (3D) view of the truss at ``index``; ``ax`` must be a 3D Axes.

    ``window``: half-width (m) of the view around x_C (default 1.6 L̂ of the support
    polygon); ``z_top``: top of the view (default 1.15 x the highest node of the motion).
    The three axes have the same scale (``set_aspect("equal")``), so a tall or a flat
    truss looks as it is. Members outside their length limits are red."""
    s = result.series
    i = _index(result, index)
    pose = s.poses[i]
    l_hat = float(s.support_length_m[i])
    half = window if window is not None else 1.6 * l_hat
    top = z_top if z_top is not None else 1.15 * truss_height(result)
    c = s.com_xy[i]
    if polygons:
        near = [(p.feet, p.nominal_length_m) for p in result.polygons
                if np.abs(p.feet - c).max() < 2 * half]
        if near:
            tri = [np.column_stack([f, np.zeros(3)]) for f, _ in near]
            ax.add_collection3d(Poly3DCollection(tri, facecolors=(0.55, 0.75, 0.55, 0.22),
                                                 edgecolors="0.55", linewidths=0.4))
    height = min(1.2 * math.sqrt(6.0) / 3.0 * l_hat, top)
    for outline in _obstacle_outlines(result, window=(c, half)):
        walls = [np.array([[*outline[k], 0.0], [*outline[k + 1], 0.0],
                           [*outline[k + 1], height], [*outline[k], height]])
                 for k in range(len(outline) - 1)]
        ax.add_collection3d(Poly3DCollection(walls, facecolors=(0.1, 0.1, 0.1, 0.35),
                                             edgecolors="none"))
    trail = s.com_xy[:i + 1]
    trail = trail[np.abs(trail - c).max(axis=1) < half]
    if len(trail) > 1:
        ax.plot(trail[:, 0], trail[:, 1], np.zeros(len(trail)), color="tab:green", lw=0.8)
    bad = violated_members(result)[i]
    ax.add_collection3d(Line3DCollection(pose[MEMBERS],
                                         colors=[_VIOLATION if b else _MEMBER for b in bad],
                                         linewidths=[3.0 if b else 1.6 for b in bad]))
    ground = s.ground[i]
    ax.scatter(*pose[ground].T, color=_GROUND_NODE, s=14, depthshade=False)
    ax.scatter(*pose[~ground].T, color=_TOP_NODE, s=14, depthshade=False)
    set_equal_3d(ax, (c[0] - half, c[0] + half), (c[1] - half, c[1] + half), (0.0, top),
                 zoom=zoom)
    ax.set_xlabel("x [m]", fontsize=8, labelpad=-2)
    ax.set_ylabel("y [m]", fontsize=8, labelpad=-2)
    ax.set_zlabel("z [m]", fontsize=8, labelpad=-4)
    ax.tick_params(labelsize=7, pad=0)
    ax.view_init(elev=28, azim=-60)
    return ax.figure


def set_equal_3d(ax, xlim: tuple[float, float], ylim: tuple[float, float],
                 zlim: tuple[float, float], *, zoom: float = 1.0) -> None:
    """Limits and a box whose sides are proportional to them: one metre is as long on x, y
    and z (``zoom`` enlarges the box inside its Axes)."""
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_zlim(*zlim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_box_aspect((xlim[1] - xlim[0], ylim[1] - ylim[0], zlim[1] - zlim[0]), zoom=zoom)


# ---------------------------------------------------------------------------- time series
def plot_time_series(fig: Figure, result: LocomotionResult) -> Figure:
    """Member lengths, stability margin, node / face angles and manipulability over time.

    Every panel shows its limits (red dotted) and, as red ticks on its bottom edge, only
    the instants where its own limit is violated; a last panel rows every violated
    constraint (also those without a panel) over time. The legends name the gait's phases
    (background bands) and the twelve members (node pairs, 1-based as in the paper)."""
    s = result.series
    p = result.params
    viol = series_violations(result)
    rows = 5 if viol else 4
    axes = fig.subplots(rows, 1, sharex=True,
                        height_ratios=[1.4, 1, 1, 1] + ([0.25 + 0.12 * len(viol)] if viol
                                                       else []))
    t = s.time_s
    for ax in axes[:4]:
        _phase_bands(ax, s)
    ax = axes[0]
    for k in range(s.member_lengths_m.shape[1]):
        ax.plot(t, s.member_lengths_m[:, k], lw=0.6, color=_MEMBER_COLOURS[k % 12],
                label=member_label(k))
    ax.plot(t, s.nominal_length_m, "k--", lw=1.0, label="nominal L̂")
    ax.axhline(p.max_member_length_m, color="tab:red", lw=0.8, ls=":")
    ax.axhline(p.min_member_length_m, color="tab:red", lw=0.8, ls=":", label="limits")
    top = max(float(s.member_lengths_m.max()), float(s.nominal_length_m.max()),
              p.max_member_length_m)
    ax.set_ylim(0.0, 1.08 * max(top, p.min_member_length_m))
    ax.set_ylabel("member length [m]")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7, ncols=1,
              title="members", title_fontsize=7, handlelength=1.2)
    ax = axes[1]
    ax.plot(t, s.stability_margin_m, color="tab:green", lw=0.8, label="x_C margin")
    ax.plot(t, p.stability_margin_ratio * s.support_length_m, color="tab:red", lw=0.8,
            ls=":", label="limit")
    ax.set_ylabel("stability margin [m]")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    ax = axes[2]
    ax.plot(t, s.min_node_angle_deg, lw=0.8, label="min node angle")
    ax.plot(t, s.max_face_angle_deg, lw=0.8, label="max face angle")
    ax.axhline(p.min_node_angle_deg, color="tab:red", lw=0.8, ls=":", label="limits")
    ax.axhline(p.max_face_angle_deg, color="tab:red", lw=0.8, ls=":")
    ax.set_ylabel("angle [deg]")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    ax = axes[3]
    ax.plot(t, s.manipulability, lw=0.8, color="tab:purple", label="manipulability")
    ax.axhline(p.min_manipulability, color="tab:red", lw=0.8, ls=":", label="limit")
    ax.set_ylabel("manipulability")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)
    for ax, names in zip(axes[:4], _PANEL_CONSTRAINTS, strict=True):
        mask = np.zeros(len(t), dtype=bool)
        for name in names:
            mask |= viol.get(name, np.zeros(len(t), dtype=bool))
        if mask.any():
            ax.plot(t[mask], np.full(int(mask.sum()), ax.get_ylim()[0]), "|",
                    color=_VIOLATION, ms=8, mew=1.2, clip_on=False,
                    label="violated", gid="violation-ticks")
    if viol:
        ax = axes[4]
        names = list(viol)
        for row, name in enumerate(names):
            m = viol[name]
            ax.plot(t[m], np.full(int(m.sum()), row), "|", color=_VIOLATION, ms=7)
        ax.set_yticks(range(len(names)), [n.replace("_", " ") for n in names], fontsize=7)
        ax.set_ylim(-0.6, len(names) - 0.4)
        ax.set_ylabel("violated", fontsize=8)
        ax.grid(axis="x", alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    phases = [Patch(color=_PHASE_COLOURS[name], alpha=0.6, label=name)
              for name in PHASES if (s.phase == PHASES.index(name)).any()]
    extra = [Line2D([], [], ls="none", marker="|", color=_VIOLATION, ms=8,
                    label="limit violated")] if viol else []
    fig.legend(handles=phases + extra, loc="outside lower center", ncols=len(phases) + 1,
               fontsize=8, title="gait phase (background)", title_fontsize=8)
    verdict = "feasible" if result.feasible else "infeasible: " + ", ".join(
        f"{k} {v}" for k, v in result.violations.items() if v)
    fig.suptitle(f"Locomotion over {len(result.polygons)} polygons, {verdict}", fontsize=10)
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


def animate(result: LocomotionResult, path, **options) -> Figure:
    """The GIF of :func:`prtv_bench.plots.animation.animate` (kept importable here)."""
    from prtv_bench.plots.animation import animate as _animate

    return _animate(result, path, **options)


__all__ = ["animate", "plot_perspective", "plot_time_series", "plot_top_view",
           "series_violations", "set_equal_3d", "truss_height", "violated_members",
           "violation_text"]
