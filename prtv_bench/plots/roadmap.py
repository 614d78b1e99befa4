"""Figures of one plan: the workspace analysis (Figs. 2 and 6) and the d_min profile (Fig. 3).

``plot_plan`` draws the workspace, the Voronoi diagram (kept edges grey, removed edges light
red), the Voronoi path coloured by d_min, the stopover points and the support polygons
coloured by nominal length. ``plot_profile`` draws d_min and Δd_min over travel distance with
the stopovers marked.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import shapely  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from prtv_bench.plan import Plan  # noqa: E402
from prtv_bench.workspace import Workspace  # noqa: E402


def draw_workspace(ax: Axes, workspace: Workspace) -> None:
    """Bounds (red dotted), obstacles (black), start (red dot) and goal (blue dot)."""
    b = workspace.bounds
    ax.plot([b.x_min, b.x_max, b.x_max, b.x_min, b.x_min],
            [b.y_min, b.y_min, b.y_max, b.y_max, b.y_min], ":", color="tab:red", lw=1)
    for geom in workspace.geometries:
        for poly in getattr(geom, "geoms", [geom]):
            x, y = poly.exterior.xy
            ax.fill(x, y, color="black", lw=0)
    ax.plot(*workspace.start, "o", color="tab:red", ms=6, label="start", zorder=5)
    ax.plot(*workspace.goal, "o", color="tab:blue", ms=6, label="goal", zorder=5)
    ax.set_aspect("equal")
    ax.set_xlim(b.x_min - 0.5, b.x_max + 0.5)
    ax.set_ylim(b.y_min - 0.5, b.y_max + 0.5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def plot_plan(ax: Axes, plan: Plan, workspace: Workspace, *, show_diagram: bool = True,
              show_polygons: bool = True) -> Figure:
    """Figs. 2 and 6: workspace, Voronoi diagram and path, stopovers, support polygons."""
    draw_workspace(ax, workspace)
    analysis = plan.roadmap
    if show_diagram and analysis is not None and analysis.roadmap is not None:
        rm = analysis.roadmap
        kept = rm.vertices[rm.edges]
        ax.add_collection(LineCollection(kept, colors="0.75", lw=0.4, zorder=1))
        if len(rm.removed_edges):
            ax.add_collection(LineCollection(rm.removed_edges, colors="#f4b6b6", lw=0.3,
                                             zorder=1))
        x, y = shapely.get_coordinates(rm.border.boundary).T
        ax.plot(x, y, "--", color="tab:red", lw=0.6, alpha=0.6)
    if analysis is not None and len(analysis.samples) > 1:
        segs = np.stack([analysis.samples[:-1], analysis.samples[1:]], axis=1)
        lc = LineCollection(segs, cmap="Blues", lw=2.5, zorder=3)
        lc.set_array(0.5 * (analysis.d_min[:-1] + analysis.d_min[1:]))
        ax.add_collection(lc)
        ax.figure.colorbar(lc, ax=ax, label="d_min [m]", shrink=0.7)
    elif len(plan.voronoi_path) > 1:
        ax.plot(*np.asarray(plan.voronoi_path).T, color="tab:blue", lw=1.5)
    if show_polygons and plan.polygons:
        feet = np.array([p.feet for p in plan.polygons])
        pc = PolyCollection(feet, cmap="viridis", edgecolors="k", linewidths=0.2,
                            alpha=0.75, zorder=4)
        pc.set_array(plan.nominal_lengths)
        ax.add_collection(pc)
        ax.figure.colorbar(pc, ax=ax, label="nominal length L̂ [m]", shrink=0.7)
    if plan.stopovers:
        pts = np.array([s.point for s in plan.stopovers])
        ax.plot(pts[:, 0], pts[:, 1], "o", color="red", ms=5, mec="k", zorder=6,
                label="stopovers")
    title = f"{plan.planner} on {plan.workspace}: {plan.status}"
    if plan.success:
        title += f", {plan.steps} steps"
    ax.set_title(title)
    ax.legend(loc="lower right", fontsize=7)
    return ax.figure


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
        ax_d.plot(delta[idx], d_min[idx], "o", color="red", ms=5)
        ax_dd.plot(delta[idx], np.diff(d_min, prepend=d_min[0])[idx], "o", color="red", ms=5)
    ax_d.set_ylabel("d_min [m]")
    ax_dd.set_ylabel("Δd_min [m]")
    ax_dd.set_xlabel("travel distance δ along the Voronoi path [m]")
    ax_d.set_title("Minimum distance from obstacles along the Voronoi path")
    return ax_d.figure


def plan_figure(plan: Plan, workspace: Workspace) -> Figure:
    """One figure with the plan (left) and the d_min profile (right, two rows)."""
    fig = plt.figure(figsize=(13, 6.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=[1.25, 1])
    plot_plan(fig.add_subplot(grid[:, 0]), plan, workspace)
    plot_profile((fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])), plan)
    return fig
