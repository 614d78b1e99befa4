"""``prtv-bench show RESULTS RUN_ID``: one run, its reason, seed, parameters and files."""

from __future__ import annotations

import os

import pytest
from click.testing import CliRunner
from runner.batch_testkit import write_config  # tests/ is on sys.path (tests/conftest.py)

from prtv_bench.cli import cli


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("show")
    cfg = write_config(tmp, planners=["fake", "fake-error"], seeds=[0, 1],
                       workspaces=["open.yaml"])
    out = tmp / "out"
    res = invoke("run", cfg, "--out", out, "--no-figures")
    assert res.exit_code == 0, res.output
    return out, res.output


def test_the_end_of_run_summary_names_the_runs_that_did_not_solve(folder):
    _, output = folder
    assert "error (1): fake-error|open|c-|s1 (exception at" in output


def test_show_a_solved_run(folder):
    out, _ = folder
    res = invoke("show", out, "fake|open|c-|s0")
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert lines[0].startswith("run fake|open|c-|s0: ")
    assert "random stream: root seed 0, spawn key (" in res.output
    assert "parameters: " in res.output and "alpha=0.5" in res.output
    sizes = [part for part in lines[2].split(", ") if part.startswith("L̂ ")]
    assert len(sizes) == 1 and sizes[0].endswith(" m"), lines[2]     # "L̂ 0.3-2.4 m"
    assert "not simulated (the config's `simulate:` leaves this planner out)" in res.output


def test_show_an_error_run_gives_its_error(folder):
    out, _ = folder
    res = invoke("show", out, "fake-error|open|c-|s1")
    assert res.exit_code == 0
    assert ": error (exception at" in res.output and "error: " in res.output


def test_show_an_unknown_id_is_exit_2_with_the_id_format(folder):
    out, _ = folder
    res = invoke("show", out, "fake|open|s0")
    assert res.exit_code == 2
    assert "a run id is PLANNER|WORKSPACE|cCONDITION|sSEED" in res.output
    assert "did you mean" in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1


def test_show_plot_draws_the_saved_plan(folder, tmp_path):
    out, _ = folder
    import pandas as pd

    runs = pd.read_csv(out / "runs.csv")
    run_id = runs.loc[runs.status == "solved", "run_id"].iloc[0]
    png = tmp_path / "plan.png"
    res = invoke("show", out, run_id, "--plot", png)
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:4] == b"\x89PNG"
    failed = runs.loc[runs.status != "solved", "run_id"].iloc[0]
    res = invoke("show", out, failed, "--plot", tmp_path / "x.png")
    assert res.exit_code == 2 and "no saved plan file" in res.output


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permission bits")
def test_show_into_an_unwritable_folder_is_exit_2_before_any_work(folder, tmp_path):
    out, _ = folder
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    res = invoke("show", out, "fake|open|c-|s0", "--plot", ro / "p.png")
    assert res.exit_code == 2 and "cannot write here" in res.output


def test_show_into_a_missing_parent_that_is_a_file_is_exit_2(folder, tmp_path):
    out, _ = folder
    (tmp_path / "file").write_text("x")
    res = invoke("show", out, "fake|open|c-|s0", "--plot", tmp_path / "file" / "p.png")
    assert res.exit_code == 2 and "cannot write here" in res.output
    assert "Traceback" not in res.output


def test_show_animate_rolls_the_saved_plan(tmp_path):
    cfg = write_config(tmp_path, planners=["prt-v"], seeds=[0], workspaces=["open.yaml"],
                       time_limit_s=30)
    out = tmp_path / "out"
    assert invoke("run", cfg, "--out", out, "-q", "--no-figures").exit_code == 0
    gif = tmp_path / "roll.gif"
    res = invoke("show", out, "prt-v|open|c-|s0", "--animate", gif)
    assert res.exit_code == 0, res.output
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert f"animation written to {gif}" in res.output


def test_show_does_not_follow_a_plan_file_out_of_the_folder(folder, tmp_path):
    """A row is data read from disk: a plan_file naming ../x.json (here a real plan, so
    following it would draw) is refused with one line, and nothing is drawn."""
    import json
    import shutil

    out, _ = folder
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    records = (copy / "runs.jsonl").read_text().splitlines()
    rows = [json.loads(line) for line in records]
    solved = next(r for r in rows if r.get("status") == "solved" and r.get("plan_file"))
    shutil.copy(copy / solved["plan_file"], tmp_path / "outside.json")
    solved["plan_file"] = "../outside.json"
    (copy / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    png = tmp_path / "plan.png"
    res = invoke("show", copy, solved["run_id"], "--plot", png)
    assert res.exit_code == 2, res.output
    assert "is not a plans/*.json file of this folder" in res.output
    last = res.output.strip().splitlines()[-1]      # after the run's description
    assert last.startswith("error: ") and "not read" in last and not png.exists()
    res = invoke("show", copy, solved["run_id"])
    assert res.exit_code == 0 and "(not a plans/*.json file of this folder: not read)" \
        in res.output


@pytest.mark.parametrize("rel, ok", [
    ("plans/a.json", True), ("../x.json", False), ("/etc/passwd", False),
    ("plans/../../x.json", False), ("plans/sub/a.json", False), ("plans/a.txt", False),
    ("plans", False), ("", False), (None, False), (3.0, False), ("plans/..json", False),
])
def test_saved_plan_path_accepts_only_plans_json_of_the_folder(tmp_path, rel, ok):
    from prtv_bench.results.store import saved_plan_path

    got = saved_plan_path(tmp_path, rel)
    assert (got == (tmp_path / "plans" / "a.json").resolve()) if ok else got is None


def test_saved_plan_path_refuses_a_symlink_out_of_the_folder(tmp_path):
    from prtv_bench.results.store import saved_plan_path

    (tmp_path / "plans").mkdir()
    (tmp_path / "secret.json").write_text("{}")
    (tmp_path / "plans" / "link.json").symlink_to(tmp_path / "secret.json")
    assert saved_plan_path(tmp_path, "plans/link.json") is None


def test_show_plot_writes_png_only(folder, tmp_path):
    """It accepted fig.svg and wrote PNG bytes under that name."""
    out, _ = folder
    res = invoke("show", out, "fake|open|c-|s0", "--plot", tmp_path / "fig.svg")
    assert res.exit_code == 2 and "cannot write a figure as .svg (formats: png)" in res.output
    assert not (tmp_path / "fig.svg").exists()
