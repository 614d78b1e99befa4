"""Every command that writes a file: an output it cannot write is one line and exit 2,
found before the long work, never a traceback (here: a path under a regular file, which
no user, root included, can create)."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from runner.batch_testkit import write_config, write_workspaces  # tests/ is on sys.path

from prtv_bench.cli import cli


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("outputs")
    cfg = write_config(tmp, planners=["fake"], seeds=[0], workspaces=["open.yaml"])
    out = tmp / "out"
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    (tmp / "blocker").write_text("a file, not a folder")
    return tmp, out


@pytest.mark.parametrize("command", [
    lambda out, bad: ["table", out, "--output", bad],
    lambda out, bad: ["schema", "config", "--output", bad],
    lambda out, bad: ["schema", "workspace", "--output", bad],
    lambda out, bad: ["report", out, "--out", bad],
    lambda out, bad: ["export", out, "--ompl-log", bad],
    lambda out, bad: ["show", out, "fake|open|c-|s0", "--plot", bad],
])
def test_an_unwritable_output_is_exit_2_in_one_line(folder, command):
    tmp, out = folder
    res = invoke(*command(out, tmp / "blocker" / "x.out"))
    assert res.exit_code == 2, res.output
    assert "cannot write here" in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1


@pytest.mark.parametrize("name", ["runs.jsonl", "runs.csv", "runs.parquet", "meta.json",
                                  "plans/extra.json"])
@pytest.mark.parametrize("command", [
    lambda out, target: ["table", out, "--output", target],
    lambda out, target: ["table", out, "--format", "csv", "--output", target],
    lambda out, target: ["report", out, "--out", target],
    lambda out, target: ["export", out, "--ompl-log", target],
    lambda out, target: ["compare", out, out, "--output", target],
    lambda out, target: ["schema", "config", "--output", target],
    lambda out, target: ["show", out, "fake|open|c-|s0", "--plot", target],
])
def test_no_output_option_overwrites_the_folders_own_files(folder, command, name):
    """`table X --output X/runs.jsonl` used to replace the runs with Table I (exit 0)."""
    _, out = folder
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    res = invoke(*command(out, out / name))
    assert res.exit_code == 2, res.output
    assert "is a file the results folder" in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_plan_does_not_write_into_a_results_folders_record(folder, tmp_path):
    _, out = folder
    write_workspaces(tmp_path)
    before = (out / "runs.jsonl").read_bytes()
    res = invoke("plan", tmp_path / "open.yaml", "--out", out / "runs.jsonl")
    assert res.exit_code == 2 and "is a file the results folder" in res.output
    assert (out / "runs.jsonl").read_bytes() == before
    # a plan file beside the folder's files is fine
    assert invoke("plan", tmp_path / "open.yaml", "--out", out / "mine.json").exit_code == 0


def test_plan_checks_its_outputs_before_planning(tmp_path):
    write_workspaces(tmp_path)
    (tmp_path / "blocker").write_text("x")
    res = invoke("plan", tmp_path / "open.yaml", "--planner", "prt-v", "--out",
                 tmp_path / "blocker" / "p.json")
    assert res.exit_code == 2 and "cannot write here" in res.output
    assert "prt-v on open" not in res.output               # nothing was planned


def test_an_io_error_that_escapes_a_command_is_one_line(folder, monkeypatch):
    """The group's safety net: an OSError from anywhere is exit 2, not a traceback."""
    _, out = folder
    import prtv_bench.results.folder as folder_module

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device", str(out / "runs.csv"))

    monkeypatch.setattr(folder_module, "load_results", broken)
    res = invoke("table", out)
    assert res.exit_code == 2
    assert "No space left on device" in res.output and "Traceback" not in res.output


def test_simulate_checks_its_outputs_before_simulating(tmp_path):
    write_workspaces(tmp_path)
    plan = tmp_path / "p.json"
    assert invoke("plan", tmp_path / "open.yaml", "--planner", "prt-v", "--out", plan,
                  "--time-limit", 30).exit_code == 0
    (tmp_path / "blocker").write_text("x")
    for option in ("--report", "--plot", "--animate"):
        res = invoke("simulate", plan, option, tmp_path / "blocker" / "out")
        assert res.exit_code == 2 and "cannot write here" in res.output, (option, res.output)
        assert "polygons" not in res.output                    # nothing was simulated


def test_two_bad_planners_are_both_reported(tmp_path):
    write_workspaces(tmp_path)
    cfg = tmp_path / "c.yaml"
    cfg.write_text("name: x\nworkspaces: [open.yaml]\nplanners: [prt-vv, {name: a, base: prtv}]"
                   "\nseeds: [0]\n")
    res = invoke("run", cfg, "--dry-run")
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1
    assert "planners[0]: unknown planner 'prt-vv'" in res.output
    assert "(and 1 more problem: planners[1].base: unknown planner 'prtv'; did you mean " \
           "'prt-v'?)" in res.output


def test_the_protected_names_are_the_results_folders():
    from prtv_bench import fileio
    from prtv_bench.results import layout

    assert fileio.RESULTS_OWN_FILES == (layout.RECORDS_FILE, layout.PARQUET_FILE,
                                        layout.CSV_FILE, layout.META_FILE)
    assert fileio.RESULTS_OWN_DIRS == (layout.PLANS_DIR, layout.STATE_DIR)
    assert fileio.RESULTS_MARKERS == (layout.RECORDS_FILE, layout.META_FILE,
                                      layout.STATE_DIR)
