"""A results folder grows run by run: new runs run, valid records are kept byte for byte,
changed runs are stale (named, refused, re-run on request); --rerun, --only, --dry-run."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from prtv_bench.cli import cli
from prtv_bench.errors import ConfigError
from prtv_bench.results.folder import load_results
from prtv_bench.runner.config import load_run_config
from prtv_bench.runner.runs import IDENTITY_KEY, expand_runs
from prtv_bench.runner.triage import stale_reasons, triage
from prtv_bench.study import run_study

from .batch_testkit import record_lines, write_config

TWO = [{"name": "a", "base": "fake"}, {"name": "b", "base": "fake"}]


def _config(tmp_path, name="cfg.yaml", **fields):
    return load_run_config(write_config(tmp_path, name=name, **fields))


def test_a_study_grown_by_one_seed_runs_only_the_new_runs(tmp_path):
    out = tmp_path / "o"
    first = run_study(_config(tmp_path, seeds=[0]), out=out, figures=False)
    assert first.ran == 3
    before = (out / "runs.jsonl").read_bytes()
    grown = run_study(_config(tmp_path, "grown.yaml", seeds=[0, 1]), out=out, figures=False)
    assert (grown.ran, grown.skipped) == (3, 3) and grown.complete
    after = (out / "runs.jsonl").read_bytes()
    assert after.startswith(before)                 # recorded runs kept byte for byte
    assert len(record_lines(out)) == 6
    assert sorted(r["seed"] for r in grown.rows) == [0, 0, 0, 1, 1, 1]
    history = json.loads((out / "meta.json").read_text())["history"]
    assert [h["source"].rsplit("/", 1)[-1] for h in history] == ["cfg.yaml", "grown.yaml"]


def test_adding_a_planner_runs_only_its_runs(tmp_path):
    out = tmp_path / "o"
    run_study(_config(tmp_path, planners=TWO[:1], seeds=[0, 1]), out=out, figures=False)
    grown = run_study(_config(tmp_path, "two.yaml", planners=TWO, seeds=[0, 1]), out=out,
                      figures=False)
    assert grown.ran == 6 and {r["planner"] for r in record_lines(out)[6:]} == {"b"}


def test_a_changed_parameter_makes_exactly_its_runs_stale(tmp_path):
    out = tmp_path / "o"
    run_study(_config(tmp_path, planners=TWO, seeds=[0, 1]), out=out, figures=False)
    before = (out / "runs.jsonl").read_bytes()
    changed = [TWO[0], {**TWO[1], "parameters": {"alpha": 0.4}}]
    cfg = _config(tmp_path, "changed.yaml", planners=changed, seeds=[0, 1])
    with pytest.raises(ConfigError) as info:
        run_study(cfg, out=out, figures=False)
    message = str(info.value)
    assert "6 recorded runs are stale (planner parameters: 6)" in message
    assert "b|open|c-|s0" in message and "--rerun stale" in message
    assert (out / "runs.jsonl").read_bytes() == before        # refused: nothing written
    res = run_study(cfg, out=out, figures=False, rerun={"stale"})
    assert (res.ran, res.skipped) == (6, 6) and res.complete
    lines = record_lines(out)
    assert len(lines) == 18 and all(r["planner"] == "b" and r["supersedes"] for r in lines[12:])
    rows = {r["run_id"]: r for r in res.rows}
    assert rows["b|open|c-|s0"]["param_alpha"] == 0.4 and rows["a|open|c-|s0"]["param_alpha"] == 0.5
    runs = load_results(out).runs                               # the reader agrees
    assert len(runs) == 12 and set(runs.loc[runs.planner == "b", "param_alpha"]) == {0.4}
    again = run_study(cfg, out=out, figures=False)
    assert again.ran == 0


def test_a_changed_robot_is_stale_but_a_changed_label_is_not(tmp_path):
    out = tmp_path / "o"
    run_study(_config(tmp_path, seeds=[0]), out=out, figures=False)
    relabelled = _config(tmp_path, "label.yaml", seeds=[0],
                         planners=[{"name": "fake", "label": "Fake planner"}])
    res = run_study(relabelled, out=out, figures=False)
    assert res.ran == 0 and {r["planner_label"] for r in res.rows} == {"Fake planner"}
    rolled = _config(tmp_path, "sim.yaml", seeds=[0], simulate=True)
    with pytest.raises(ConfigError, match=r"3 recorded runs are stale \(robot: 3\)"):
        run_study(rolled, out=out, figures=False)


@pytest.fixture
def one_spec(tmp_path):
    return expand_runs(_config(tmp_path, seeds=[0], time_limit_s=30))[0]


@pytest.mark.parametrize("status, plan_time, old_limit, stale", [
    ("solved", 2.0, 10.0, False),      # ended on its own within the new limit
    ("failed", 2.0, 10.0, False),
    ("solved", 40.0, 60.0, True),      # would time out under the new, lower limit
    ("timeout", 10.0, 10.0, True),     # a raised limit asks for the timeouts again
    ("error", 0.1, 10.0, False),
    ("timeout", 30.0, 30.0, False),    # same limit: nothing changed
])
def test_the_time_limit_keeps_runs_that_ended_on_their_own(one_spec, status, plan_time,
                                                            old_limit, stale):
    row = one_spec.base_row() | {"status": status, "plan_time_s": plan_time,
                                 "time_limit_s": old_limit}
    assert bool(stale_reasons(row, one_spec, legacy_valid=True)) is stale
    if stale:
        assert stale_reasons(row, one_spec, legacy_valid=True) == ["time limit"]


def test_rows_of_an_older_version_follow_the_folder_fingerprint(one_spec):
    row = one_spec.base_row() | {"status": "solved", "plan_time_s": 1.0}
    del row[IDENTITY_KEY]
    assert stale_reasons(row, one_spec, legacy_valid=True) == []
    assert "older prtv-bench" in stale_reasons(row, one_spec, legacy_valid=False)[0]


def test_rerun_failed_and_error_runs_only(tmp_path):
    out = tmp_path / "o"
    cfg = _config(tmp_path, planners=["fake-error"], seeds=[0, 1, 2])
    first = run_study(cfg, out=out, figures=False)
    errors = {r["run_id"] for r in first.rows if r["status"] == "error"}
    assert len(errors) == 3                                   # seed 1 of each workspace run
    again = run_study(cfg, out=out, figures=False, rerun={"error"})
    assert again.ran == 3
    assert {r["run_id"] for r in record_lines(out)[9:]} == errors
    assert all(r["supersedes"] == "error" for r in record_lines(out)[9:])


def test_only_runs_the_selected_planner(tmp_path):
    out = tmp_path / "o"
    cfg = _config(tmp_path, planners=TWO, seeds=[0])
    res = run_study(cfg, out=out, figures=False, only={"planner": {"b"}})
    assert res.ran == 3 and not res.complete
    assert {r["planner"] for r in record_lines(out)} == {"b"}
    rest = run_study(cfg, out=out, figures=False)
    assert rest.ran == 3 and rest.complete


def test_triage_sorts_every_spec_once(tmp_path):
    specs = expand_runs(_config(tmp_path, planners=TWO, seeds=[0, 1]))
    records = {s.run_id: s.base_row() | {"status": "solved", "plan_time_s": 0.1}
               for s in specs[:5]}
    records[specs[0].run_id]["status"] = "failed"
    t = triage(specs, records, legacy_valid=True, rerun={"failed"},
               only={"planner": {"a"}})
    groups = [s.run_id for s in t.valid + t.new + t.rerun + t.excluded] + [
        s.run_id for s, _ in t.stale]
    assert sorted(groups) == sorted(s.run_id for s in specs)
    assert [s.run_id for s in t.rerun] == [specs[0].run_id]
    assert all(s.planner == "a" for s in t.pending)


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_cli_dry_run_prints_the_matrix_and_runs_nothing(tmp_path):
    cfg = write_config(tmp_path, planners=TWO, seeds=[0, 1])
    out = tmp_path / "o"
    res = invoke("run", cfg, "--out", out, "--dry-run")
    assert res.exit_code == 0, res.output
    assert "| a | open | 2 | 0 | 0 | 0 | 2 |" in res.output
    assert "| **all** | | 12 | 0 | 0 | 0 | 12 |" in res.output
    assert not out.exists()
    assert invoke("run", cfg, "--out", out, "--only", "planner=a", "-q").exit_code == 0
    res = invoke("run", cfg, "--out", out, "--dry-run")
    assert "| a | open | 2 | 2 | 0 | 0 | 0 |" in res.output
    assert "| b | open | 2 | 0 | 0 | 0 | 2 |" in res.output
    res = invoke("run", cfg, "--out", out, "--dry-run", "--only", "workspace=dots")
    assert "| b | open | 2 | 0 | 0 | 2 | 0 |" in res.output


def test_cli_stale_runs_are_refused_with_exit_2_then_rerun(tmp_path):
    out = tmp_path / "o"
    assert invoke("run", write_config(tmp_path, seeds=[0]), "--out", out, "-q").exit_code == 0
    cfg = write_config(tmp_path, "b.yaml", seeds=[0],
                       planners=[{"name": "fake", "parameters": {"mixing_factor": 0.5}}])
    res = invoke("run", cfg, "--out", out, "-q")
    assert res.exit_code == 2 and "stale" in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1
    res = invoke("run", cfg, "--out", out, "--rerun", "stale", "-q")
    assert res.exit_code == 0, res.output
    meta = json.loads((out / "meta.json").read_text())
    assert meta["runs_recorded"] == 3 and meta["complete"]


@pytest.mark.parametrize("args, expect", [
    (["--only", "planner=aa"], "did you mean 'a'"),
    (["--only", "colour=red"], "unknown key 'colour'"),
    (["--rerun", "timeouts"], "did you mean 'timeout'"),
])
def test_cli_bad_selection_is_one_line_exit_2(tmp_path, args, expect):
    cfg = write_config(tmp_path, planners=TWO, seeds=[0])
    res = invoke("run", cfg, "--out", tmp_path / "o", *args)
    assert res.exit_code == 2 and expect in res.output
    assert len(res.output.strip().splitlines()) == 1


def test_cli_a_study_grown_by_one_seed_runs_only_the_new_runs(tmp_path):
    out = tmp_path / "o"
    first = invoke("run", write_config(tmp_path, seeds=[0]), "--out", out, "--no-figures")
    assert first.exit_code == 0 and "3 runs this time" in first.output
    before = (out / "runs.jsonl").read_bytes()
    grown = invoke("run", write_config(tmp_path, "grown.yaml", seeds=[0, 1]), "--out", out,
                   "--no-figures")
    assert grown.exit_code == 0, grown.output
    assert "(3 runs this time, 3 already recorded)" in grown.output
    assert (out / "runs.jsonl").read_bytes().startswith(before)


def test_a_stale_run_outside_only_is_neither_run_nor_shown(tmp_path):
    out = tmp_path / "o"
    run_study(_config(tmp_path, planners=TWO, seeds=[0]), out=out, figures=False)
    changed = _config(tmp_path, "changed.yaml", seeds=[0],
                      planners=[TWO[0], {**TWO[1], "parameters": {"alpha": 0.4}}])
    res = run_study(changed, out=out, figures=False, only={"planner": {"a"}})
    assert res.ran == 0
    assert {r["planner"] for r in res.rows} == {"a"}        # b's stale rows are not results
