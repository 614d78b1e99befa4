"""``prtv-bench simulate`` through click's CliRunner on the real command group."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from click.testing import CliRunner
from PIL import Image

from prtv_bench.cli import cli
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.plan import write_plan
from prtv_bench.plots.animation import GIF_SIZE


@pytest.fixture
def plan_file(tmp_path):
    path = tmp_path / "plan.json"
    spec = {"name": "strip", "bounds": {"x": [-2, 10], "y": [-3, 3]}, "start": [0, 0],
            "goal": [3, 0], "obstacles": [{"type": "circle", "center": [2.0, 2.5],
                                           "radius": 0.4}]}
    write_plan(make_plan(strip([1.25] * 4), workspace_spec=spec), path)
    return path


def test_simulate_writes_report_plot_and_animation(plan_file, tmp_path):
    report, fig, gif = tmp_path / "r.json", tmp_path / "fig.png", tmp_path / "out.gif"
    result = CliRunner().invoke(cli, ["simulate", str(plan_file), "--report", str(report),
                                      "--plot", str(fig), "--animate", str(gif),
                                      "--frames", "3"])
    assert result.exit_code == 0, result.output
    assert "locomotion-feasible" in result.output
    data = json.loads(report.read_text())
    assert data["feasible"] is True and data["landings"] == 3
    assert set(data["violations"]) >= {"member_length", "obstacle", "stability"}
    assert data["locomotion_time_s"] > 0
    assert data["parameters"]["max_member_length_m"] == 3.5
    with Image.open(gif) as im:
        assert im.n_frames == 3
        assert im.size == GIF_SIZE
    with Image.open(fig) as im:
        assert im.size[0] > 500
    # the paper-style snapshot strip is written beside the GIF
    strip = tmp_path / "out_strip.png"
    assert f"snapshot strip written to {strip}" in result.output
    with Image.open(strip) as im:
        assert im.size[0] > 2 * im.size[1]


def test_simulate_reports_infeasible_plans_with_exit_0(plan_file, tmp_path):
    report = tmp_path / "r.json"
    result = CliRunner().invoke(cli, ["simulate", str(plan_file), "--report", str(report),
                                      "--set", "max_member_length_m=1.5"])
    assert result.exit_code == 0, result.output
    assert "infeasible: " in result.output
    # the keyframe gait names the step that has no pose within the 1.5 m members
    assert "step 0 (touchdown): no pose within the limits" in result.output
    data = json.loads(report.read_text())
    assert data["feasible"] is False and sum(data["violations"].values()) > 0
    assert data["infeasible_steps"][0]["step"] == 0


@pytest.mark.parametrize("content, message", [
    ("{not json", "invalid JSON"),
    (json.dumps({"planner": "prt", "workspace_spec": {}, "polygons": []}),
     "no support polygons"),
    (json.dumps({"planner": "prt", "workspace_spec": {}, "polygons": [
        {"feet": [[0, 0], [1, 0], [0.5, 0.8]], "nominal_length": 1.0},
        {"feet": [[5, 0], [6, 0], [5.5, 0.8]], "nominal_length": 1.0}]}),
     "polygons[1]: does not share exactly two feet"),
])
def test_bad_plan_files_exit_2_with_one_line(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    result = CliRunner().invoke(cli, ["simulate", str(path)])
    assert result.exit_code == 2
    assert message in result.output
    assert str(path) in result.output
    assert "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_bad_options_exit_2(plan_file, tmp_path):
    runner = CliRunner()
    result = runner.invoke(cli, ["simulate", str(plan_file), "--set", "bogus=1"])
    assert result.exit_code == 2 and "--set.bogus" in result.output
    result = runner.invoke(cli, ["simulate", str(tmp_path / "missing.json")])
    assert result.exit_code == 2 and "cannot read" in result.output
    result = runner.invoke(cli, ["simulate", str(plan_file), "--frames", "0"])
    assert result.exit_code == 2


@pytest.mark.parametrize("option, name, needle", [
    ("--animate", "out.txt", "cannot write an animation as .txt"),
    ("--animate", "out", "without an extension"),
    ("--plot", "out.xyz", "cannot write a figure as .xyz"),
])
def test_an_unknown_figure_format_is_refused_before_the_simulation(plan_file, tmp_path,
                                                                    option, name, needle):
    """It used to be a ValueError traceback (exit 1) after the whole simulation."""
    result = CliRunner().invoke(cli, ["simulate", str(plan_file), option,
                                      str(tmp_path / name)])
    assert result.exit_code == 2, result.output
    assert needle in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1      # nothing was rolled
    assert not (tmp_path / name).exists()


def test_a_nominal_length_that_does_not_describe_its_polygon_is_refused(plan_file, tmp_path):
    """0.3 m for a 1.25 m triangle was rolled at 0.3 m and reported locomotion-feasible."""
    data = json.loads(plan_file.read_text())
    data["polygons"][2]["nominal_length"] = 0.3
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    result = CliRunner().invoke(cli, ["simulate", str(bad)])
    assert result.exit_code == 2, result.output
    line = result.output.strip().splitlines()[-1]
    assert "polygons[2].nominal_length: 0.3 m, but the polygon's edges are" in line
    assert len(result.output.strip().splitlines()) == 1


def test_feet_far_beyond_any_world_are_refused_before_the_roll(plan_file, tmp_path):
    """Feet near 1e300 rolled for a while, printed a dozen numpy overflow warnings, then
    ended in a numerical breakdown; they are one line now, before the roll, from the real
    command (warnings go to the process's stderr, which CliRunner does not see)."""
    data = json.loads(plan_file.read_text())
    for polygon in data["polygons"]:
        polygon["feet"] = [[x * 1e300 for x in foot] for foot in polygon["feet"]]
        polygon["nominal_length"] = 1.25e300
    bad = tmp_path / "far.json"
    bad.write_text(json.dumps(data))
    proc = subprocess.run([sys.executable, "-m", "prtv_bench", "simulate", str(bad)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert "polygons[0].feet: coordinates beyond 1e+09 m cannot be rolled" in lines[0]


def test_help():
    result = CliRunner().invoke(cli, ["simulate", "--help"])
    assert result.exit_code == 0
    for option in ("--report", "--animate", "--frames", "--plot"):
        assert option in result.output
