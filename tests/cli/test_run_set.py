"""``run --set NAME=VALUE``: a planner parameter of every planner, or ``locomotion.NAME``;
checked like the config file's, and a changed value makes exactly its runs stale."""

from __future__ import annotations

import json

import pandas as pd
from click.testing import CliRunner
from runner.batch_testkit import write_config  # tests/ is on sys.path (tests/conftest.py)

from prtv_bench.cli import cli
from prtv_bench.runner.config import load_run_config

TWO = [{"name": "a", "base": "fake"}, {"name": "b", "base": "fake",
                                       "parameters": {"alpha": 0.4}}]


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_set_applies_to_every_planner_and_is_recorded(tmp_path):
    cfg = write_config(tmp_path, planners=TWO, seeds=[0], workspaces=["open.yaml"])
    out = tmp_path / "o"
    res = invoke("run", cfg, "--out", out, "--set", "mixing_factor=0.5", "-q", "--no-figures")
    assert res.exit_code == 0, res.output
    runs = pd.read_csv(out / "runs.csv")
    assert set(runs["param_mixing_factor"]) == {0.5}
    assert dict(zip(runs["planner"], runs["param_alpha"], strict=True)) == {"a": 0.5, "b": 0.4}
    again = invoke("run", cfg, "--out", out, "--set", "mixing_factor=0.6", "-q")
    assert again.exit_code == 2 and "2 recorded runs are stale (planner parameters: 2)" \
        in again.output


def test_set_locomotion_changes_the_robot(tmp_path):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0], workspaces=["open.yaml"])
    out = tmp_path / "o"
    res = invoke("run", cfg, "--out", out, "--set", "locomotion.max_member_length_m=3.0",
                 "-q", "--no-figures")
    assert res.exit_code == 0, res.output
    meta = json.loads((out / "meta.json").read_text())
    assert meta["config"]["locomotion"] == {"max_member_length_m": 3.0}


def test_a_bad_set_is_one_line_exit_2(tmp_path):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0], workspaces=["open.yaml"])
    for args, expect in ((["--set", "alpah=0.3"], "unknown parameter"),
                         (["--set", "alpha=-1"], "--set.alpha"),
                         (["--set", "locomotion.max_member_length_m=yes"],
                          "--set locomotion.max_member_length_m"),
                         (["--set", "disk_radius_m=0.3"], "no planner of this config is an "
                                                          "ompl-* planner")):
        res = invoke("run", cfg, "--out", tmp_path / "o", *args)
        assert res.exit_code == 2 and expect in res.output, (args, res.output)
        assert len(res.output.strip().splitlines()) == 1


def test_set_goes_into_the_run_identity(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake"], seeds=[0]))
    from prtv_bench.runner.runs import expand_runs

    plain = {s.run_id: s.base_row()["run_identity"] for s in expand_runs(cfg)}
    changed = {s.run_id: s.base_row()["run_identity"]
               for s in expand_runs(cfg.with_overrides(parameters={"alpha": 0.3}))}
    assert plain.keys() == changed.keys()
    assert all(plain[k].split()[0] != changed[k].split()[0] for k in plain)   # p differs
    assert all(plain[k].split()[1:] == changed[k].split()[1:] for k in plain)  # the rest not
