"""Locomotion figures: time series ticks only where a panel's limit is broken and legends
for phases and members; the GIF's size, equal 3-D aspect and violation marks; the
paper-style strip of 3-4 snapshots."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from prtv_bench.plots.animation import (
    GIF_SIZE,
    animate,
    frame_instants,
    plot_strip,
    strip_path,
    write_strip,
)
from prtv_bench.plots.locomotion import plot_time_series, series_violations


def _ticks(ax) -> list:
    return [line for line in ax.get_lines() if line.get_gid() == "violation-ticks"]


def _three_d(fig) -> list:
    return [ax for ax in fig.axes if ax.name == "3d"]


def _assert_equal_aspect(ax) -> None:
    ranges = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
    box = np.asarray(ax._box_aspect, dtype=float)
    np.testing.assert_allclose(box / box[0], ranges / ranges[0], rtol=1e-6)
    assert ax.get_aspect() == "equal"


def test_time_series_of_a_feasible_run_has_no_violation_ticks(feasible_result):
    assert feasible_result.feasible
    fig = plot_time_series(Figure(figsize=(9, 11), layout="constrained"), feasible_result)
    assert len(fig.axes) == 4
    assert not any(_ticks(ax) for ax in fig.axes)


def test_time_series_ticks_only_the_violated_panel_and_names_phases_and_members(
        infeasible_result):
    viol = series_violations(infeasible_result)
    assert viol and not infeasible_result.feasible
    # the gait keeps members inside their limits: the angles break, the lengths do not
    assert "node_angle" in viol and "member_length" not in viol
    fig = plot_time_series(Figure(figsize=(9, 11), layout="constrained"), infeasible_result)
    lengths, margin, angles, manip, raster = fig.axes[:5]
    ticked = {}
    for ax, names in ((lengths, ("member_length",)), (margin, ("stability",)),
                      (angles, ("node_angle", "face_angle")), (manip, ("manipulability",))):
        ticked[ax.get_ylabel()] = bool(_ticks(ax))
        assert bool(_ticks(ax)) == any(n in viol for n in names), ax.get_ylabel()
    assert ticked["angle [deg]"] and not ticked["member length [m]"]
    # the raster rows every violated constraint
    rows = [t.get_text() for t in raster.get_yticklabels()]
    assert rows == [n.replace("_", " ") for n in viol]
    members = [t.get_text() for t in lengths.get_legend().get_texts()]
    assert {"1-2", "2-3", "3-1", "4-5", "1-5", "3-5"} <= set(members)
    phases = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"moving", "landing"} <= set(phases)


@pytest.mark.parametrize("which", ["feasible_result", "infeasible_result"])
def test_gif_has_the_chosen_size_and_equal_3d_aspect(which, request, tmp_path):
    result = request.getfixturevalue(which)
    path = tmp_path / "run.gif"
    fig = animate(result, path, frames=4)
    with Image.open(path) as im:
        assert im.size == GIF_SIZE and GIF_SIZE[0] >= 1000
        assert im.n_frames == len(frame_instants(result, 4)) == 4
        # not mostly white: the views fill the frame
        im.seek(1)
        pixels = np.asarray(im.convert("RGB"), dtype=int)
    assert (pixels.sum(axis=2) < 3 * 250).mean() > 0.08
    (ax3d,) = _three_d(fig)
    _assert_equal_aspect(ax3d)
    # cropped to the truss' neighbourhood, not the whole plan
    s = result.series
    assert np.ptp(ax3d.get_xlim()) < 4 * float(s.support_length_m.max())
    text = fig._suptitle.get_text()
    if which == "infeasible_result":
        assert any(np.asarray(result.series.violated)[frame_instants(result, 4)])
        assert "VIOLATED" in text or not result.series.violated[-1]
    else:
        assert "VIOLATED" not in text


def test_violating_instants_get_frames(infeasible_result):
    flagged = np.asarray(infeasible_result.series.violated)
    picks = frame_instants(infeasible_result, 6)
    assert flagged[picks].any()


@pytest.mark.parametrize("panels", [3, 4])
def test_strip_has_a_row_of_three_or_four_equal_aspect_panels(panels, feasible_result,
                                                                 tmp_path):
    fig = plot_strip(feasible_result, panels=panels)
    axes = _three_d(fig)
    assert len(axes) == panels
    assert [ax.get_title()[:3] for ax in axes] == [f"({c})" for c in "abcd"[:panels]]
    spans = {round(float(np.ptp(ax.get_xlim())), 6) for ax in axes}
    assert len(spans) == 1                               # one scale for every panel
    for ax in axes:
        _assert_equal_aspect(ax)
    times = [float(ax.get_title().split("t = ")[1].split(" s")[0]) for ax in axes]
    assert times == sorted(times) and times[0] < times[-1]
    out = write_strip(feasible_result, strip_path(tmp_path / "run.gif"))
    assert out == tmp_path / "run_strip.png"
    with Image.open(out) as im:
        assert im.size[0] > 2 * im.size[1]               # a row, for a paper
