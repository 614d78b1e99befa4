"""Plan pictures as a reader of the paper sees them: who/where/which run in the title, the
OMPL peer's path drawn, the goal visible above the stopovers, no empty half figure, and the
results folder's pictures drawn from its saved plan files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from prtv_bench.plots.plan_pictures import (
    designated_runs,
    draw_plan_pictures,
    plan_picture,
    read_plan_file,
)
from prtv_bench.plots.results import write_figures
from prtv_bench.plots.roadmap import plan_figure, plot_plan
from prtv_bench.results.folder import load_results

from .conftest import GOAL, ompl_plan, truss_plan


def _texts(fig: Figure) -> str:
    parts = [fig._suptitle.get_text() if fig._suptitle else ""]
    parts += [ax.get_title() for ax in fig.axes]
    return "\n".join(parts)


@pytest.mark.parametrize("make", [truss_plan, ompl_plan])
def test_every_plan_figure_names_planner_workspace_condition_and_seed(make, workspace):
    plan = make(condition=3, seed=7)
    for fig in (plan_picture(plan, workspace),                  # the two-argument call
                plan_picture(plan, workspace, label="My label", grid_point="alpha=0.3")):
        text = _texts(fig)
        assert plan.planner in text and "strip" in text
        assert "condition 3" in text and "seed 7" in text
    assert "My label" in text and "alpha=0.3" in text
    fig = Figure()
    plot_plan(fig.add_subplot(), make(condition=None, seed=2), workspace)
    assert "condition –" in fig.axes[0].get_title() and "seed 2" in fig.axes[0].get_title()


def test_an_ompl_plan_is_drawn_with_its_path_through_the_waypoints(tmp_path, workspace):
    path = tmp_path / "ompl.json"
    path.write_text(json.dumps(ompl_plan().to_dict()))
    plan = read_plan_file(path)            # a plan file keeps the waypoints
    np.testing.assert_allclose(plan.waypoints, ompl_plan().waypoints)
    fig = plan_picture(plan, workspace)
    paths = [line for ax in fig.axes for line in ax.get_lines()
             if len(line.get_xydata()) == len(plan.waypoints)
             and np.allclose(line.get_xydata(), plan.waypoints)]
    assert paths, "no line through the OMPL waypoints"
    assert paths[0].get_linestyle() == "-" and "waypoints" in paths[0].get_label()
    assert "4 waypoints" in _texts(fig)


def test_goal_is_drawn_above_the_stopovers_and_polygons(workspace):
    plan = truss_plan()
    assert np.allclose(plan.stopovers[-1].point, GOAL)       # the goal is a stopover
    fig = Figure()
    ax = fig.add_subplot()
    plot_plan(ax, plan, workspace)
    lines = {line.get_label(): line for line in ax.get_lines()}
    goal, stops = lines["goal"], lines["stopovers"]
    assert goal.get_zorder() > stops.get_zorder()
    assert goal.get_marker() != stops.get_marker()
    assert goal.get_markersize() > stops.get_markersize()
    polys = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert polys and goal.get_zorder() > max(c.get_zorder() for c in polys)


def test_a_plan_without_roadmap_fills_its_figure(workspace):
    """PRT and OMPL plans have no d_min profile: one panel, no empty half."""
    for plan in (ompl_plan(), truss_plan(planner="prt")):
        plan.stopovers = []
        fig = plan_figure(plan, workspace)
        assert len([ax for ax in fig.axes if ax.get_label() != "<colorbar>"]) == 1
        ax = fig.axes[0]
        b = workspace.bounds
        x0, x1 = ax.get_xlim()
        assert x0 >= b.x_min - 0.05 * (b.x_max - b.x_min) and x1 <= b.x_max + 0.05 * (
            b.x_max - b.x_min)
    # a constant size (PRT) gets a legend entry, not a colour bar of a meaningless range
    assert not [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert any("L̂ = 1.25 m" in t.get_text() for t in fig.axes[0].get_legend().get_texts())


def test_results_folder_pictures_come_from_the_saved_plan_files(results_folder):
    res = load_results(results_folder)
    chosen = designated_runs(res.runs)
    assert set(chosen) == {"strip"}
    assert chosen["strip"]["planner"] == "prt-v"        # PRT-V before the OMPL peer
    picture = results_folder / "figures" / "plan_strip.png"
    assert picture.read_bytes()[:4] == b"\x89PNG"        # written by write_results_folder
    picture.unlink()
    written = write_figures(results_folder, res.runs, None, res.meta)
    assert picture in written and picture.is_file()
    # an OMPL-only folder pictures the OMPL plan
    only = res.runs[res.runs["planner"] == "ompl-rrtconnect"]
    assert designated_runs(only)["strip"]["planner"] == "ompl-rrtconnect"
    assert draw_plan_pictures(results_folder, only) == [picture]
