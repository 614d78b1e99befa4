"""Paths and names (robustness): a workspace name such as ``../../x`` or odd characters
is rejected or sanitised, ``prtv-bench plan`` writes only where ``--out`` (and ``--plot``)
say, and an unwritable destination is one line and exit 2, not a traceback."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from prtv_bench.cli import cli
from prtv_bench.errors import WorkspaceError
from prtv_bench.workspace.loader import workspace_from_spec

from .common import assert_clean_exit, cli_summary
from .isolate import run_forked

WORLD = {"bounds": {"x": [0, 10], "y": [0, 10]}, "start": [2, 2], "goal": [6, 5],
         "obstacles": [{"type": "circle", "center": [4, 7], "radius": 1}]}


def _in(folder: str, args: list[str]) -> dict:
    os.chdir(folder)
    return cli_summary(CliRunner().invoke(cli, args, catch_exceptions=True))


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if not p.is_dir()}


def _plan(tmp: Path, out: str, *extra: str, name: str | None = None,
          ws_name: str = "ws.yaml") -> tuple[dict, set[str]]:
    """``plan`` with cwd ``tmp/cwd``; returns the CLI summary and the files created."""
    spec = dict(WORLD, **({"name": name} if name is not None else {}))
    (tmp / "in").mkdir(exist_ok=True)
    (tmp / "cwd").mkdir(exist_ok=True)
    ws = tmp / "in" / ws_name
    ws.write_text(yaml.safe_dump(spec, allow_unicode=True), encoding="utf-8")
    before = _files(tmp)
    outcome = run_forked(_in, str(tmp / "cwd"),
                         ["plan", str(ws), "--out", out, "--time-limit", "5", *extra],
                         timeout_s=60)
    assert outcome.kind == "returned", outcome.describe()
    return outcome.value, _files(tmp) - before


# ------------------------------------------------------------------ names
@pytest.mark.parametrize("name", ["../../x", "../x", "a/b", "/etc/x", "..\\x", "a\\b",
                                  "x\x00y", "line\nbreak", "\ttab", " x", "x ", "",
                                  "x" * 201])
def test_names_that_could_leave_a_folder_are_rejected(name):
    with pytest.raises(WorkspaceError) as info:
        workspace_from_spec(dict(WORLD, name=name), source="ws.yaml")
    assert info.value.field == "name"
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("name", ["..", ".", "名前", "🤖", "\u202eexe.txt", "CON", "-rf",
                                  "--out", "$(touch pwned)", "a b", "x" * 200, "~"])
def test_odd_names_are_kept_and_plan_writes_only_out(tmp_path, name):
    summary, created = _plan(tmp_path, str(tmp_path / "out" / "plan.json"), name=name)
    assert_clean_exit(summary, ok_codes=(0,))
    assert created == {"out/plan.json"}, sorted(created)
    data = json.loads((tmp_path / "out" / "plan.json").read_text(encoding="utf-8"))
    assert data["workspace"] == name


def test_workspace_file_name_with_dots_and_no_name(tmp_path):
    """The name defaults to the file stem: a file called ``..x..yaml`` must not matter."""
    summary, created = _plan(tmp_path, str(tmp_path / "o.json"), ws_name="..x..yaml")
    assert_clean_exit(summary, ok_codes=(0,))
    assert created == {"o.json"}


# ------------------------------------------------------------------ --out
def test_out_in_new_nested_folders(tmp_path):
    summary, created = _plan(tmp_path, str(tmp_path / "a" / "b" / "c" / "plan.json"))
    assert_clean_exit(summary, ok_codes=(0,))
    assert created == {"a/b/c/plan.json"}


def test_relative_out_is_relative_to_the_working_directory(tmp_path):
    summary, created = _plan(tmp_path, "sub/plan.json")
    assert_clean_exit(summary, ok_codes=(0,))
    assert created == {"cwd/sub/plan.json"}


def test_out_with_dotdot_goes_exactly_there(tmp_path):
    summary, created = _plan(tmp_path, "../elsewhere/../p.json")
    assert_clean_exit(summary, ok_codes=(0,))
    assert created == {"p.json"}


def test_out_over_a_symlink_replaces_the_link_not_its_target(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    (tmp_path / "link.json").symlink_to(target)
    summary, _ = _plan(tmp_path, str(tmp_path / "link.json"))
    assert_clean_exit(summary, ok_codes=(0,))
    assert target.read_text() == "keep me"
    assert not (tmp_path / "link.json").is_symlink()


def test_out_is_an_existing_directory(tmp_path):
    (tmp_path / "d").mkdir()
    summary, created = _plan(tmp_path, str(tmp_path / "d"))
    assert summary["exit_code"] == 2 and summary["exception"] is None
    assert created == set()


@pytest.mark.parametrize("where", ["parent_is_a_file", "under_dev_null", "in_proc",
                                   "in_sysfs"])
def test_unwritable_out_is_one_line_and_exit_2(tmp_path, where):
    (tmp_path / "afile").write_text("x")
    out = {"parent_is_a_file": str(tmp_path / "afile" / "plan.json"),
           "under_dev_null": "/dev/null/plan.json",
           "in_proc": "/proc/self/plan.json",
           "in_sysfs": "/sys/plan.json"}[where]
    summary, created = _plan(tmp_path, out)
    assert_clean_exit(summary, ok_codes=(2,), mention="plan.json")
    assert created == set()


@pytest.mark.parametrize("plot", ["afile/fig.png", "fig.xyz"])
def test_bad_plot_destination_is_one_line_and_exit_2(tmp_path, plot):
    (tmp_path / "cwd").mkdir()
    (tmp_path / "cwd" / "afile").write_text("x")
    summary, _ = _plan(tmp_path, str(tmp_path / "plan.json"), "--plot", plot)
    assert_clean_exit(summary, ok_codes=(2,))


def test_plan_and_plot_write_only_their_two_files(tmp_path):
    summary, created = _plan(tmp_path, str(tmp_path / "o" / "plan.json"), "--plot",
                             str(tmp_path / "f" / "fig.png"))
    assert_clean_exit(summary, ok_codes=(0,))
    # a missing --plot folder is either created or refused in one line; never elsewhere
    assert created <= {"o/plan.json", "f/fig.png"}, sorted(created)
    assert "o/plan.json" in created


# ------------------------------------------------------------------ the batch runner
CONFIG = """\
name: ../../evil
workspaces:
  - path: ../ws/world.yaml
    name: "../../x y/..\\\\z"
planners:
  - name: ../../p
    base: prt-v
    label: "../../l"
seeds: [0]
time_limit_s: 5
jobs: 1
simulate: false
"""


def _batch(tmp: Path, out: str) -> tuple[dict, set[str]]:
    for sub in ("configs", "ws", "cwd/deeper"):
        (tmp / sub).mkdir(parents=True, exist_ok=True)
    (tmp / "ws" / "world.yaml").write_text(yaml.safe_dump(WORLD))
    (tmp / "configs" / "c.yaml").write_text(CONFIG)
    before = _files(tmp)
    outcome = run_forked(_in, str(tmp / "cwd" / "deeper"),
                         ["run", str(tmp / "configs" / "c.yaml"), "--out", out, "-q",
                          "--no-figures"], timeout_s=120)
    assert outcome.kind == "returned", outcome.describe()
    return outcome.value, _files(tmp) - before


def test_run_sanitises_names_into_out(tmp_path):
    summary, created = _batch(tmp_path, str(tmp_path / "out"))
    assert_clean_exit(summary, ok_codes=(0,))
    assert created and all(p.startswith("out/") for p in created), sorted(created)


def test_run_with_a_relative_out(tmp_path):
    summary, created = _batch(tmp_path, "../../out")
    assert_clean_exit(summary, ok_codes=(0,))
    assert created and all(p.startswith("out/") for p in created), sorted(created)


def test_run_with_a_relative_out_and_figures(tmp_path):
    """``prtv-bench run CONFIG --out results/x`` (relative, with figures) is the everyday
    call; it must not fail after all the runs are done."""
    for sub in ("configs", "ws", "cwd"):
        (tmp_path / sub).mkdir(parents=True, exist_ok=True)
    (tmp_path / "ws" / "world.yaml").write_text(yaml.safe_dump(WORLD))
    (tmp_path / "configs" / "c.yaml").write_text(CONFIG)
    outcome = run_forked(_in, str(tmp_path / "cwd"),
                         ["run", str(tmp_path / "configs" / "c.yaml"), "--out", "res", "-q"],
                         timeout_s=120)
    assert outcome.kind == "returned", outcome.describe()
    assert_clean_exit(outcome.value, ok_codes=(0,))
    assert (tmp_path / "cwd" / "res" / "table1.md").exists()


def test_no_stray_files_in_a_fresh_temp_dir():
    """Sanity of the helpers above: a failed plan (bad file) creates nothing at all."""
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        (tmp / "in").mkdir()
        (tmp / "cwd").mkdir()
        (tmp / "in" / "ws.yaml").write_text("bounds: [")
        before = _files(tmp)
        outcome = run_forked(_in, str(tmp / "cwd"), ["plan", str(tmp / "in" / "ws.yaml"),
                                                     "--out", "p.json"], timeout_s=30)
        assert_clean_exit(outcome.value, ok_codes=(2,))
        assert _files(tmp) - before == set()
