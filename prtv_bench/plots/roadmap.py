"""Figures of one plan: the workspace analysis (Figs. 2 and 6) and the d_min profile (Fig. 3).

``plot_plan`` draws the workspace, the Voronoi diagram (kept edges grey, removed edges light
red), the Voronoi path coloured by d_min, the stopover points, the support polygons
coloured by nominal length and, for an OMPL peer's disk-robot plan, its path through the
waypoints. ``plot_profile`` draws d_min and Δd_min over travel distance with the stopovers
marked. ``plan_figure`` puts both side by side (the plan alone when there is no roadmap
analysis, as for PRT or an OMPL peer), titled with the run's identity (:func:`plan_title`).

Every function takes Axes and returns the Figure; none calls ``plt.show()``.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection, PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from prtv_bench.plan import Plan  # noqa: E402
from prtv_bench.workspace import Workspace  # noqa: E402

#: z-orders: diagram < path < polygons < OMPL path < stopovers < start / goal (always seen)
Z_DIAGRAM, Z_PATH, Z_POLYGONS, Z_WAYPOINTS, Z_STOPOVERS, Z_START, Z_GOAL = 1, 3, 4, 5, 6, 9, 10
#: a constant nominal length (PRT's 0.2 m) gets a legend entry instead of a colour bar
_CONSTANT = 1e-9


def plan_title(plan: Plan, *, label: str | None = None, grid_point: str | None = None) -> str:
    """``PRT-V (prt-v) on ws1_random_circles, condition 0, seed 3`` and, on a second line,
    the outcome (``solved, 68 polygons, L̂ 1.25-2.37 m``)."""
    who = str(plan.planner)
    if label and str(label) != who:
        who = f"{label} ({who})"
    cond = "–" if plan.condition is None else str(plan.condition)
    seed = "–" if plan.seed is None else str(plan.seed)
    first = f"{who} on {plan.workspace}, condition {cond}, seed {seed}"
    if grid_point:
        first += f", {grid_point}"
    outcome = str(plan.status)
    waypoints = plan_waypoints(plan)
    if plan.success and waypoints is not None and not plan.polygons:
        outcome += f", {len(waypoints)} waypoints"
    elif plan.success:
        outcome += f", {plan.steps} polygons"
        lengths = plan.nominal_lengths
        if len(lengths):
            lo, hi = float(lengths.min()), float(lengths.max())
            outcome += (f", L̂ {lo:.2f} m" if hi - lo < _CONSTANT
                        else f", L̂ {lo:.2f}-{hi:.2f} m")
    elif plan.reason:
        outcome += f": {plan.reason}"
    return f"{first}\n{outcome}"


def plan_waypoints(plan: Any) -> np.ndarray | None:
    """The (n, 2) waypoints of an OMPL peer's disk-robot plan, else None."""
    w = getattr(plan, "waypoints", None)
    if w is None:
        return None
    w = np.asarray(w, dtype=float).reshape(-1, 2)
    return w if len(w) else None


def draw_workspace(ax: Axes, workspace: Workspace, *, pad_ratio: float = 0.02) -> None:
    """Bounds (red dotted), obstacles (black), start (red dot) and goal (blue star, drawn
    above everything else). The view is the bounds plus ``pad_ratio`` of their size:
    obstacles and the Voronoi border outside the bounds are cut off."""
    b = workspace.bounds
    ax.plot([b.x_min, b.x_max, b.x_max, b.x_min, b.x_min],
            [b.y_min, b.y_min, b.y_max, b.y_max, b.y_min], ":", color="tab:red", lw=1)
    for geom in workspace.geometries:
        for poly in getattr(geom, "geoms", [geom]):
            x, y = poly.exterior.xy
            ax.fill(x, y, color="black", lw=0)
    ax.plot(*workspace.start, "o", color="tab:red", ms=9, mec="white", mew=1.5,
            label="start", zorder=Z_START)
    ax.plot(*workspace.goal, "*", color="gold", ms=17, mec="black", mew=1.2, label="goal",
            zorder=Z_GOAL)
    ax.set_aspect("equal", adjustable="box")
    pad = pad_ratio * max(b.x_max - b.x_min, b.y_max - b.y_min)
    ax.set_xlim(b.x_min - pad, b.x_max + pad)
    ax.set_ylim(b.y_min - pad, b.y_max + pad)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def plot_plan(ax: Axes, plan: Plan, workspace: Workspace, *, show_diagram: bool = True,
              show_polygons: bool = True, label: str | None = None,
              grid_point: str | None = None, title: bool = True) -> Figure:
    """Figs. 2 and 6: workspace, Voronoi diagram and path, stopovers, support polygons; an
    OMPL plan's path through its waypoints with the disk robot at each of them."""
    draw_workspace(ax, workspace)
    analysis = plan.roadmap
    if show_diagram and analysis is not None and analysis.roadmap is not None:
        rm = analysis.roadmap
        kept = rm.vertices[rm.edges]
        ax.add_collection(LineCollection(kept, colors="0.75", lw=0.4, zorder=Z_DIAGRAM))
        if len(rm.removed_edges):
            ax.add_collection(LineCollection(rm.removed_edges, colors="#f4b6b6", lw=0.3,
                                             zorder=Z_DIAGRAM))
        x, y = shapely.get_coordinates(rm.border.boundary).T
        ax.plot(x, y, "--", color="tab:red", lw=0.6, alpha=0.6)
    if analysis is not None and len(analysis.samples) > 1:
        segs = np.stack([analysis.samples[:-1], analysis.samples[1:]], axis=1)
        lc = LineCollection(segs, cmap="Blues", lw=2.5, zorder=Z_PATH)
        lc.set_array(0.5 * (analysis.d_min[:-1] + analysis.d_min[1:]))
        ax.add_collection(lc)
        ax.figure.colorbar(lc, ax=ax, label="d_min [m]", shrink=0.7, pad=0.01)
    elif len(plan.voronoi_path) > 1:
        ax.plot(*np.asarray(plan.voronoi_path).T, color="tab:blue", lw=1.5, zorder=Z_PATH,
                label="Voronoi path")
    if show_polygons and plan.polygons:
        _draw_polygons(ax, plan)
    waypoints = plan_waypoints(plan)
    if waypoints is not None:
        _draw_waypoints(ax, plan, waypoints)
    if plan.stopovers:
        pts = np.array([s.point for s in plan.stopovers])
        ax.plot(pts[:, 0], pts[:, 1], "o", color="red", ms=5, mec="k", zorder=Z_STOPOVERS,
                label="stopovers")
    if title:
        ax.set_title(plan_title(plan, label=label, grid_point=grid_point), fontsize=10)
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    return ax.figure


def _draw_polygons(ax: Axes, plan: Plan) -> None:
    feet = np.array([p.feet for p in plan.polygons])
    lengths = plan.nominal_lengths
    constant = float(lengths.max() - lengths.min()) < _CONSTANT
    pc = PolyCollection(feet, cmap="viridis", edgecolors="k", linewidths=0.2, alpha=0.75,
                        zorder=Z_POLYGONS)
    if constant:   # PRT: one size, a colour bar would show a meaningless range
        pc.set_facecolor(matplotlib.colormaps["viridis"](0.35))
        pc.set_label(f"support polygons (L̂ = {lengths[0]:.2f} m)")
    else:
        pc.set_array(lengths)
    ax.add_collection(pc)
    if not constant:   # the legend entry in the colour of a mid-size polygon
        ax.fill([], [], color=pc.cmap(0.5), alpha=0.75, ec="k", lw=0.2,
                label="support polygons")
    if not constant:
        ax.figure.colorbar(pc, ax=ax, label="nominal length L̂ [m]", shrink=0.7, pad=0.01)


def _draw_waypoints(ax: Axes, plan: Plan, waypoints: np.ndarray) -> None:
    radius = float(getattr(plan, "disk_radius_m", 0.0) or 0.0)
    if radius > 0:
        disks = PatchCollection([Circle(tuple(p), radius) for p in waypoints],
                                facecolors="tab:orange", edgecolors="none", alpha=0.25,
                                zorder=Z_WAYPOINTS)
        ax.add_collection(disks)
    ax.plot(waypoints[:, 0], waypoints[:, 1], "-o", color="tab:orange", lw=2.0, ms=4,
            mec="k", mew=0.5, zorder=Z_WAYPOINTS,
            label=f"disk-robot path ({len(waypoints)} waypoints"
                  + (f", r = {radius:.3f} m)" if radius > 0 else ")"))


def plot_profile(axes: tuple[Axes, Axes], plan: Plan) -> Figure:
    """Fig. 3: (a) d_min and (b) Δd_min over travel distance, stopovers in red."""
    ax_d, ax_dd = axes
    analysis = plan.roadmap
    if analysis is None:
        ax_d.text(0.5, 0.5, "no roadmap for this planner", ha="center",
                  transform=ax_d.transAxes)
        return ax_d.figure
    delta, d_min = analysis.delta, analysis.d_min
    ax_d.plot(delta, d_min, color="tab:blue", lw=1)
    ax_dd.plot(delta[1:], np.diff(d_min), color="tab:blue", lw=1)
    stop_pts = analysis.stopover_points[:-1]          # the goal is not a sign change
    if len(stop_pts):
        idx = [int(np.argmin(np.linalg.norm(analysis.samples - p, axis=1))) for p in stop_pts]
        ax_d.plot(delta[idx], d_min[idx], "o", color="red", ms=5, label="stopovers")
        ax_dd.plot(delta[idx], np.diff(d_min, prepend=d_min[0])[idx], "o", color="red", ms=5)
        ax_d.legend(fontsize=7, loc="best")
    ax_d.set_ylabel("d_min [m]")
    ax_dd.set_ylabel("Δd_min [m]")
    ax_dd.set_xlabel("travel distance δ along the Voronoi path [m]")
    ax_d.set_title("(a) distance to obstacles along the path", fontsize=10)
    ax_dd.set_title("(b) its change per sample", fontsize=10)
    for ax in (ax_d, ax_dd):
        ax.grid(alpha=0.3)
    return ax_d.figure


def plan_figure(plan: Plan, workspace: Workspace, *, label: str | None = None,
                grid_point: str | None = None) -> Figure:
    """The plan (left) and the d_min profile (right, two rows) when the plan has a roadmap
    analysis; the plan alone otherwise (PRT, OMPL peers). Sized to the workspace's aspect,
    titled with planner, workspace, condition, seed and outcome."""
    b = workspace.bounds
    aspect = (b.x_max - b.x_min) / max(b.y_max - b.y_min, 1e-9)
    aspect = float(np.clip(aspect, 0.4, 2.5))
    height = 6.8
    profile = plan.roadmap is not None
    lengths = plan.nominal_lengths
    bars = int(profile and len(plan.roadmap.samples) > 1) + int(
        len(lengths) > 0 and float(lengths.max() - lengths.min()) >= _CONSTANT)
    # equal-aspect plan axes (the title and x label take ~1.2 in of the height) plus the
    # y label and one inch per colour bar: no empty bands beside the workspace
    plan_width = (height - 1.3) * aspect + 0.8 + 1.05 * bars
    if profile:
        fig = plt.figure(figsize=(plan_width + 5.2, height), layout="constrained")
        grid = fig.add_gridspec(2, 2, width_ratios=[plan_width, 5.2])
        ax = fig.add_subplot(grid[:, 0])
        plot_profile((fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])), plan)
    else:
        fig = plt.figure(figsize=(plan_width, height), layout="constrained")
        ax = fig.add_subplot()
    plot_plan(ax, plan, workspace, label=label, grid_point=grid_point, title=False)
    fig.suptitle(plan_title(plan, label=label, grid_point=grid_point), fontsize=11)
    return fig
