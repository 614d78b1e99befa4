"""`prtv-bench plan` through click's CliRunner (docs/formats.md §3 and §4)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from plan_checks import SHIPPED_WORKSPACES, assert_valid_plan

from prtv_bench import __version__
from prtv_bench.cli import cli
from prtv_bench.params import PlannerParams
from prtv_bench.plan import read_plan
from prtv_bench.workspace.loader import load_workspace, workspace_from_spec

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

WS_TEXT = """\
name: three_circles
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 2]
goal: [18, 18]
obstacles:
  - {type: circle, center: [10, 10], radius: 2}
  - {type: circle, center: [5, 12], radius: 1.2}
  - {type: rectangle, min: [12, 3], max: [14, 8]}
"""

SEALED_TEXT = """\
bounds: {x: [0, 20], y: [0, 20]}
start: [2, 2]
goal: [15, 15]
obstacles:
  - {type: rectangle, min: [12, 12], max: [18, 12.5]}
  - {type: rectangle, min: [12, 17.5], max: [18, 18]}
  - {type: rectangle, min: [12, 12], max: [12.5, 18]}
  - {type: rectangle, min: [17.5, 12], max: [18, 18]}
"""


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


@pytest.fixture
def ws_file(tmp_path) -> Path:
    path = tmp_path / "ws.yaml"
    path.write_text(WS_TEXT, encoding="utf-8")
    return path


def invoke(runner, *args):
    return runner.invoke(cli, [str(a) for a in args])


def assert_bad_input(result, *needles):
    """Exit 2, one line of error, no traceback."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def test_plan_writes_plan_and_figure(runner, ws_file, tmp_path):
    out, fig = tmp_path / "p.json", tmp_path / "f.png"
    result = invoke(runner, "plan", ws_file, "--planner", "prt-v", "--seed", 1,
                    "--out", out, "--plot", fig)
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["planner"] == "prt-v" and data["seed"] == 1 and data["success"] is True
    assert data["workspace"] == "three_circles"
    assert fig.read_bytes()[:8] == PNG_MAGIC
    assert fig.stat().st_size > 10_000
    # the written plan is valid on its own (its workspace_spec and parameters)
    plan = read_plan(out)
    ws = workspace_from_spec(plan.workspace_spec, source=str(out))
    assert_valid_plan(plan, ws, PlannerParams().with_overrides(plan.parameters))
    assert "solved" in result.stdout


@pytest.mark.parametrize("planner", ["prt", "prt-stopover"])
def test_plan_other_planners(runner, ws_file, tmp_path, planner):
    out = tmp_path / "p.json"
    result = invoke(runner, "plan", ws_file, "--planner", planner, "--seed", 2, "--out", out)
    assert result.exit_code == 0, result.output
    plan = read_plan(out)
    assert plan.planner == planner and plan.success
    assert set(plan.nominal_lengths.tolist()) == {0.2}


def test_same_seed_same_file(runner, ws_file, tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        assert invoke(runner, "plan", ws_file, "--seed", 4, "--out", out).exit_code == 0
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    assert da["polygons"] == db["polygons"] and da["stopovers"] == db["stopovers"]


def test_set_overrides_a_parameter(runner, ws_file, tmp_path):
    out = tmp_path / "p.json"
    result = invoke(runner, "plan", ws_file, "--set", "alpha=0.4",
                    "--set", "max_nominal_length_m=2.0", "--out", out)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["parameters"]["alpha"] == 0.4
    assert data["parameters"]["max_nominal_length_m"] == 2.0
    assert max(p["nominal_length"] for p in data["polygons"]) <= 2.0 + 1e-12


def test_condition_of_the_shipped_generated_workspace(runner, tmp_path):
    ws1 = SHIPPED_WORKSPACES / "ws1_random_circles.yaml"
    if not ws1.exists():
        pytest.skip(f"shipped workspace {ws1} not there yet")
    out = tmp_path / "p.json"
    result = invoke(runner, "plan", ws1, "--condition", 3, "--seed", 1, "--out", out)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["condition"] == 3
    assert data["workspace_spec"] == load_workspace(ws1, condition=3).to_spec()
    assert data["workspace_spec"] != load_workspace(ws1, condition=4).to_spec()


def test_unreachable_goal_exits_0_with_success_false(runner, tmp_path):
    ws = tmp_path / "sealed.yaml"
    ws.write_text(SEALED_TEXT)
    out, fig = tmp_path / "p.json", tmp_path / "f.png"
    result = invoke(runner, "plan", ws, "--planner", "prt-v", "--out", out, "--plot", fig)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["success"] is False
    assert data["status"] == "failed" and data["reason"] == "goal unreachable"
    assert data["polygons"] == []
    assert fig.read_bytes()[:8] == PNG_MAGIC


def test_timeout_exits_0_and_says_timeout(runner, ws_file, tmp_path):
    out = tmp_path / "p.json"
    result = invoke(runner, "plan", ws_file, "--planner", "prt", "--time-limit", "1e-6",
                    "--out", out)
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["success"] is False and data["status"] == "timeout"


# ---------------------------------------------------------------- bad input: exit 2
def test_bad_workspace_file(runner, tmp_path):
    ws = tmp_path / "bad.yaml"
    ws.write_text(WS_TEXT.replace("radius: 2", "radius: -2"))
    out = tmp_path / "p.json"
    result = invoke(runner, "plan", ws, "--out", out)
    assert_bad_input(result, "bad.yaml", "obstacles[0].radius")
    assert not out.exists()


def test_workspace_yaml_syntax_error(runner, tmp_path):
    ws = tmp_path / "syntax.yaml"
    ws.write_text("bounds: {x: [0, 20], y: [0, 20]\nstart: [2, 2]\n")
    assert_bad_input(invoke(runner, "plan", ws, "--out", tmp_path / "p.json"), "syntax.yaml",
                     "line")


def test_missing_workspace_file(runner, tmp_path):
    assert_bad_input(invoke(runner, "plan", tmp_path / "none.yaml", "--out",
                            tmp_path / "p.json"), "none.yaml")


def test_unknown_planner(runner, ws_file, tmp_path):
    out = tmp_path / "p.json"
    line = assert_bad_input(invoke(runner, "plan", ws_file, "--planner", "astar", "--out", out),
                            "astar")
    assert "prt-v" in line                           # says what is known
    assert not out.exists()


@pytest.mark.parametrize("setting, needle", [
    ("alpha=abc", "alpha"),
    ("alpha", "--set"),
    ("no_such_parameter=1", "no_such_parameter"),
    ("mixing_factor=1.5", "mixing_factor"),
    ("ratio_band=[1.2, 0.8]", "ratio_band"),
])
def test_bad_set_value(runner, ws_file, tmp_path, setting, needle):
    out = tmp_path / "p.json"
    assert_bad_input(invoke(runner, "plan", ws_file, "--set", setting, "--out", out), needle)
    assert not out.exists()


@pytest.mark.parametrize("args", [
    ["--time-limit", "0"], ["--time-limit", "-1"], ["--seed", "x"],
])
def test_bad_option_values_are_usage_errors(runner, ws_file, tmp_path, args):
    result = invoke(runner, "plan", ws_file, *args, "--out", tmp_path / "p.json")
    assert result.exit_code == 2 and "Traceback" not in result.output


@pytest.mark.parametrize("args, needle", [
    (["--seed", "-1"], "--seed: must be a non-negative integer, got -1"),
    (["--root-seed", "-5"], "--root-seed: must be a non-negative integer"),
    (["--time-limit", "nan"], "--time-limit: must be a finite number of seconds"),
    (["--time-limit", "inf"], "--time-limit: must be a finite number of seconds"),
    (["--plot", "fig.txt"], "cannot write a figure as .txt"),
])
def test_bad_option_values_are_one_line_before_planning(runner, ws_file, tmp_path, args,
                                                         needle):
    """A negative seed was a numpy traceback (exit 1); NaN turned the deadline off."""
    args = [str(tmp_path / a) if a.endswith(".txt") else a for a in args]
    result = invoke(runner, "plan", ws_file, *args, "--out", tmp_path / "p.json")
    assert_bad_input(result, needle)
    assert not (tmp_path / "p.json").exists()


def test_out_is_required(runner, ws_file):
    result = invoke(runner, "plan", ws_file)
    assert result.exit_code == 2 and "--out" in result.output


# ---------------------------------------------------------------- --version / --help
def test_version(runner):
    result = invoke(runner, "--version")
    assert result.exit_code == 0
    assert __version__ in result.output and "prtv-bench" in result.output


def test_help(runner):
    result = invoke(runner, "--help")
    assert result.exit_code == 0 and "plan" in result.output
    result = invoke(runner, "plan", "--help")
    assert result.exit_code == 0
    for option in ("--planner", "--seed", "--condition", "--out", "--plot", "--time-limit",
                   "--set"):
        assert option in result.output


def test_plan_reproduces_the_batch_row(runner, tmp_path):
    """`plan --seed S --condition C` gives the very plan a batch records for that run."""
    ws = (SHIPPED_WORKSPACES / "ws1_random_circles.yaml").resolve()
    config = tmp_path / "one.yaml"
    config.write_text(
        f"name: one\nworkspaces:\n  - path: {ws}\n    conditions: [2]\n"
        "planners: [prt-v]\nseeds: [3]\nroot_seed: 7\ntime_limit_s: 30\n"
        "simulate: false\nsave_plans: true\n")
    res = runner.invoke(cli, ["run", str(config), "--jobs", "1", "--out",
                              str(tmp_path / "res"), "--no-figures", "-q"])
    assert res.exit_code == 0, res.output
    (batch_plan,) = (tmp_path / "res" / "plans").glob("*.json")
    out = tmp_path / "p.json"
    res = runner.invoke(cli, ["plan", str(ws), "--planner", "prt-v", "--seed", "3",
                              "--condition", "2", "--root-seed", "7", "--out", str(out)])
    assert res.exit_code == 0, res.output
    mine, theirs = json.loads(out.read_text()), json.loads(batch_plan.read_text())
    assert mine["polygons"] == theirs["polygons"]
    assert mine["stopovers"] == theirs["stopovers"]
