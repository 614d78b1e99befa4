"""A hand-edited or foreign record in runs.jsonl that prtv-bench cannot have written is
treated like an unreadable line: the tables never see it, and a resume runs it again."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner
from runner.batch_testkit import record_lines, write_config  # tests/ is on sys.path

from prtv_bench.cli import cli
from prtv_bench.results.layout import record_problem


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


GOOD = {"planner": "prt", "workspace": "open", "status": "solved", "success": True,
        "steps": 12, "plan_time_s": 0.5, "condition": None, "locomotion_feasible": None}


@pytest.mark.parametrize("change, needle", [
    ({"steps": "abc"}, "steps: not a number"),
    ({"steps": 3.5}, "steps: not an integer"),
    ({"steps": True}, "steps: not a number"),
    ({"plan_time_s": -5}, "plan_time_s: below zero"),
    ({"plan_time_s": "fast"}, "plan_time_s: not a number"),
    ({"status": "weird"}, "status: 'weird' is not one of"),
    ({"success": "yes"}, "success: not true or false"),
    ({"planner": 5}, "planner: not a string"),
])
def test_record_problem_names_the_field(change, needle):
    assert record_problem(GOOD) is None
    assert record_problem({**GOOD, **change}).startswith(needle)


def test_nan_and_missing_values_are_fine():
    assert record_problem({**GOOD, "plan_time_s": float("nan"), "steps": None}) is None


def test_a_wrongly_typed_record_is_rerun_and_the_tables_are_written(tmp_path):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1], workspaces=["open.yaml"])
    out = tmp_path / "out"
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    lines = (out / "runs.jsonl").read_text().splitlines()
    bad = json.loads(lines[1])
    bad.update(steps="abc", plan_time_s="fast")
    lines[1] = json.dumps(bad)
    (out / "runs.jsonl").write_text("\n".join(lines) + "\n")
    table = invoke("table", out)
    assert table.exit_code == 0 and "Traceback" not in table.output
    res = invoke("run", cfg, "--out", out, "--no-figures")
    assert res.exit_code == 0, res.output
    assert f"run {bad['run_id']}: steps: not a number" in res.output
    assert "1 run this time, 1 already recorded" in res.output
    records = record_lines(out)
    assert len(records) == 2 and all(record_problem(r) is None for r in records)
    assert "Total steps" in (out / "table1.md").read_text()    # the tables were rewritten


def test_a_deleted_record_is_not_silently_replaced(tmp_path):
    """runs.jsonl deleted while runs.parquet still lists the runs: `run` used to start
    afresh, re-run everything and overwrite the parquet, the last copy of those runs."""
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1], workspaces=["open.yaml"])
    out = tmp_path / "out"
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    record = out / "runs.jsonl"
    record.unlink()
    parquet = (out / "runs.parquet").read_bytes()
    res = invoke("run", cfg, "--out", out, "-q", "--no-figures")
    assert res.exit_code == 2, res.output
    assert "runs.parquet lists 2 run(s) of an earlier batch" in res.output
    assert "Traceback" not in res.output and (out / "runs.parquet").read_bytes() == parquet
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures", "--force").exit_code == 0
    assert len(record_lines(out)) == 2


@pytest.mark.parametrize("value", [float("inf"), 1e300, 10 ** 30, 10 ** 400])
def test_a_count_out_of_range_is_a_problem_not_a_crash(value):
    """Infinity or 1e999 made int() raise inside the check (a traceback from run); 1e300
    passed and broke the Int64 columns of the tables."""
    assert "not a finite number in range" in record_problem({**GOOD, "steps": value})
    assert "not a finite number in range" in record_problem({**GOOD, "plan_time_s": value})


@pytest.mark.parametrize("where", ["after", "before", "truncated"])
def test_a_damaged_record_whose_run_has_another_says_that_one_stands(tmp_path, where):
    """A discarded line of a run that has another record (a --rerun line, ``supersedes``,
    or the record it superseded) leaves that record: the note said "that run will be
    re-run", and nothing was. ``where``: the damaged line after the good one, before it, or
    cut off at the end of the file."""
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1], workspaces=["open.yaml"])
    out = tmp_path / "out"
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    lines = (out / "runs.jsonl").read_text().splitlines()
    first = json.loads(lines[1])
    damaged = json.dumps({**first, "supersedes": first["status"], "steps": "abc"})
    if where == "after":
        lines.append(damaged)
    elif where == "before":       # the good record supersedes the damaged one
        lines[1] = json.dumps({**first, "supersedes": first["status"]})
        lines.insert(1, json.dumps({**first, "steps": "abc"}))
    text = "\n".join(lines) + "\n"
    if where == "truncated":
        text += json.dumps({**first, "supersedes": first["status"]})[:-20]
    (out / "runs.jsonl").write_text(text)
    res = invoke("run", cfg, "--out", out, "--no-figures")
    assert res.exit_code == 0, res.output
    assert "another record of that run stands" in res.output, res.output
    assert "will be re-run" not in res.output
    if where != "truncated":
        assert f"run {first['run_id']}: steps: not a number ('abc'))" in res.output
    assert "0 runs this time, 2 already recorded" in res.output
    assert [r["run_id"] for r in record_lines(out)].count(first["run_id"]) == 1


def test_a_damaged_record_of_a_run_without_another_is_run_again(tmp_path):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1], workspaces=["open.yaml"])
    out = tmp_path / "out"
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    text = (out / "runs.jsonl").read_text()
    (out / "runs.jsonl").write_text(text[:-30])        # the last record cut off
    res = invoke("run", cfg, "--out", out, "--no-figures")
    assert res.exit_code == 0, res.output
    assert "discarded a truncated record at the end of runs.jsonl" in res.output
    assert "that run will be re-run" in res.output
    assert "1 run this time, 1 already recorded" in res.output
