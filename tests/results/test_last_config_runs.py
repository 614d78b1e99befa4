"""The runs of a results folder are those of its last config, for every reader: runs.jsonl
keeps the records of runs a later config dropped, and `table`, `check`, `compare`, `report`
counted them with the current ones (a changed alpha pooled with the old one in one cell)
while the tables `run` wrote left them out."""

from __future__ import annotations

import json

from click.testing import CliRunner
from runner.batch_testkit import write_config  # tests/ is on sys.path

from prtv_bench.cli import cli
from prtv_bench.results.folder import folder_notes, load_results


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def shrink(tmp_path):
    """A folder of seeds 0-2, then of seed 0 alone at another alpha (re-run as stale)."""
    out = tmp_path / "out"
    first = write_config(tmp_path, planners=["fake"], seeds=[0, 1, 2], workspaces=["open.yaml"])
    assert invoke("run", first, "--out", out, "-q", "--no-figures").exit_code == 0
    second = write_config(tmp_path, name="second.yaml", planners=["fake"], seeds=[0],
                          workspaces=["open.yaml"], parameters={"alpha": 0.3})
    res = invoke("run", second, "--out", out, "-q", "--no-figures", "--rerun", "stale")
    assert res.exit_code == 0, res.output
    return out


def test_readers_count_the_runs_of_the_last_config_only(tmp_path):
    out = shrink(tmp_path)
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()[1:]]
    assert len({r["run_id"] for r in records}) == 3              # the durable record keeps all
    meta = json.loads((out / "meta.json").read_text())
    assert meta["run_ids"] == ["fake|open|c-|s0"]
    res = load_results(out)
    assert res.runs["run_id"].tolist() == ["fake|open|c-|s0"] and res.left_out == 2
    assert res.runs["param_alpha"].tolist() == [0.3]
    table = invoke("table", out, "--format", "csv")
    assert table.exit_code == 0
    assert table.stdout == (out / "table1.csv").read_text()      # the command = the file
    note = "2 recorded run(s) are not in the folder's last config and are left out"
    assert note in table.stderr
    check = invoke("check", out, "--min-success", "fake=0")
    assert "(1/1)" in check.stdout and note in check.stderr
    assert note in invoke("compare", out, out).stderr
    shown = invoke("show", out, "fake|open|c-|s2")              # still found, and said so
    assert shown.exit_code == 0
    assert "not in the folder's last config: its tables leave this run out" in shown.stdout


def test_a_folder_written_before_run_ids_reads_every_record(tmp_path):
    out = shrink(tmp_path)
    meta = json.loads((out / "meta.json").read_text())
    del meta["run_ids"]
    (out / "meta.json").write_text(json.dumps(meta))
    res = load_results(out)
    assert len(res.runs) == 3 and res.left_out == 0


def test_an_unfinished_batch_is_noted(tmp_path):
    out = tmp_path / "out"
    cfg = write_config(tmp_path, planners=["fake", "fake-slow"], seeds=[0, 1],
                       workspaces=["open.yaml"])
    ran = invoke("run", cfg, "--out", out, "--no-figures", "--only", "planner=fake")
    assert ran.exit_code == 0
    assert "(2 runs this time, 2 not selected by --only (not run))" in ran.stderr
    res = load_results(out)
    assert folder_notes(res) == [f"{out}: its batch is incomplete: 2 of 4 runs recorded"]
    assert "its batch is incomplete: 2 of 4 runs recorded" in invoke("check", out,
                                                                     "--min-success",
                                                                     "fake=0").stderr


def test_show_says_a_plan_file_is_missing_not_that_it_was_never_saved(tmp_path):
    out = tmp_path / "out"
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0], workspaces=["open.yaml"])
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    row = json.loads((out / "runs.jsonl").read_text().splitlines()[1])
    assert row["status"] == "solved"
    (out / row["plan_file"]).unlink()
    res = invoke("show", out, row["run_id"], "--plot", tmp_path / "p.png")
    assert res.exit_code == 2
    assert f"its plan file {row['plan_file']} is missing from the folder" in res.stderr


def test_a_batch_that_never_finished_writing_is_noted_as_running_or_killed(tmp_path):
    out = tmp_path / "out"
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1], workspaces=["open.yaml"])
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    meta = json.loads((out / "meta.json").read_text())
    (out / "meta.json").write_text(json.dumps({**meta, "status": "running"}))  # a SIGKILL
    assert folder_notes(load_results(out)) == [
        f"{out}: its batch is still running, or was killed: 2 of 2 runs recorded"]
