"""The batch runner: determinism, time limits, errors, dead workers, resume, safety."""

from __future__ import annotations

import json
import os

import pandas as pd
import pytest
from wallclock import wall_slack

from prtv_bench.errors import ConfigError
from prtv_bench.runner import TIMING_COLUMNS
from prtv_bench.runner.config import load_run_config
from prtv_bench.runner.runs import HARD_GRACE_S
from prtv_bench.study import run_study

from .batch_testkit import ROOT, record_lines, write_config


def _by_id(rows):
    return {r["run_id"]: r for r in rows}


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=list(TIMING_COLUMNS)).sort_values("run_id").reset_index(drop=True)


def test_results_identical_whatever_jobs(tmp_path):
    """Real planners and test planners, --jobs 1 vs --jobs 2: same rows but for timing."""
    cfg = load_run_config(write_config(
        tmp_path, planners=["fake", {"name": "fake-v", "base": "fake",
                                     "parameters": {"alpha": 0.4}}, "prt-v"],
        seeds=[0, 1], time_limit_s=30))
    a = run_study(cfg, out=tmp_path / "j1", jobs=1, figures=False)
    b = run_study(cfg, out=tmp_path / "j2", jobs=2, figures=False)
    assert a.complete and b.complete and a.total == 3 * 3 * 2
    da = pd.read_parquet(tmp_path / "j1" / "runs.parquet")
    db = pd.read_parquet(tmp_path / "j2" / "runs.parquet")
    odd = pd.concat([da, db])
    odd = odd[odd.status.isin(["timeout", "error"])]
    assert odd.empty, odd[["run_id", "status", "reason", "error", "wall_time_s"]].to_string()
    pd.testing.assert_frame_equal(_comparable(da), _comparable(db))
    assert (da["status"] == "solved").sum() >= 6          # prt-v solves the tiny worlds
    assert set(da.loc[da.planner == "prt-v", "status"]) == {"solved"}
    # the streams differ between runs and are recorded
    assert da["spawn_key"].nunique() == len(da)
    # a solved plan file is bit-identical apart from its timing fields
    for plan_file in da.loc[da.status == "solved", "plan_file"]:
        pa = json.loads((tmp_path / "j1" / plan_file).read_text())
        pb = json.loads((tmp_path / "j2" / plan_file).read_text())
        assert pa["polygons"] == pb["polygons"]


def test_timeout_of_a_planner_ignoring_its_deadline(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake-hang"],
                                       workspaces=["open.yaml"], seeds=[0, 1],
                                       time_limit_s=0.5))
    res = run_study(cfg, out=tmp_path / "o", figures=False)
    assert [r["status"] for r in res.rows] == ["timeout", "timeout"]
    for r in res.rows:
        # layer 2: SIGALRM at limit + HARD_GRACE_S (layer 3 would be 10 s later); the
        # handler runs within milliseconds when idle (tests/README.md: time bounds)
        assert 0.5 <= r["plan_time_s"] < 0.5 + HARD_GRACE_S + wall_slack(0.1), r
        assert "did not stop" in r["reason"]


def test_cooperative_deadline_of_the_real_planner(tmp_path):
    """PRT on workspace 3 needs many seconds; a 0.3 s limit stops it within a second."""
    cfg = load_run_config(write_config(
        tmp_path, planners=["prt"], seeds=[0],
        workspaces=[str(ROOT / "workspaces" / "ws3_two_passages.yaml")], time_limit_s=0.3))
    (row,) = run_study(cfg, out=tmp_path / "o", figures=False).rows
    assert row["status"] == "timeout"
    # the deadline is checked often: < 0.05 s past it at 2.5x oversubscription
    assert 0.3 <= row["plan_time_s"] < 0.3 + wall_slack(0.2)
    # the worker's whole run (loading the world, planning, the plan file): ~0.5 s idle
    assert row["wall_time_s"] < 0.3 + wall_slack(0.85)


def test_stuck_planner_is_killed_and_recorded_as_timeout(tmp_path, monkeypatch):
    """A run that blocks SIGALRM (like C code that never returns): the worker's kill
    watchdog records it as a timeout and kills the worker; the other runs are unaffected."""
    monkeypatch.setenv("PRTV_BENCH_KILL_GRACE_S", "1.5")
    cfg = load_run_config(write_config(tmp_path, planners=["fake-stuck", "fake"],
                                       workspaces=["open.yaml"], seeds=[0], time_limit_s=0.3))
    res = run_study(cfg, out=tmp_path / "o", figures=False)
    rows = _by_id(res.rows)
    stuck = rows["fake-stuck|open|c-|s0"]
    assert stuck["status"] == "timeout" and "worker killed" in stuck["reason"]
    assert stuck["plan_time_s"] < 0.3 + 1.5 + wall_slack(0.2)   # the kill watchdog's timer
    assert rows["fake|open|c-|s0"]["status"] in ("solved", "failed")
    assert len(record_lines(tmp_path / "o")) == 2


def test_an_erroring_run_is_recorded_and_the_batch_goes_on(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake-error"]))
    res = run_study(cfg, out=tmp_path / "o", figures=False)
    assert res.complete and res.total == 9
    for r in res.rows:
        if r["seed"] == 1:
            assert r["status"] == "error" and r["success"] is False
            assert r["error"] == "RuntimeError: boom on seed 1"
            assert "plugin_planners.py" in r["reason"]
        else:
            assert r["status"] in ("solved", "failed") and r["error"] == ""
    df = pd.read_csv(tmp_path / "o" / "runs.csv")
    assert (df["status"] == "error").sum() == 3


def test_a_dying_worker_costs_only_its_run(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake-die", "fake"],
                                       workspaces=["open.yaml", "dots.yaml"]))
    res = run_study(cfg, out=tmp_path / "o", jobs=2, figures=False)
    assert res.complete and res.total == 12
    ids = [r["run_id"] for r in record_lines(tmp_path / "o")]
    assert sorted(ids) == sorted(set(ids)) and len(ids) == 12
    for r in res.rows:
        if r["planner"] == "fake-die" and r["seed"] == 1:
            assert r["status"] == "error"
            assert "worker process died" in r["error"] and "SIGKILL" in r["error"]
        else:
            assert r["status"] in ("solved", "failed"), r


def test_resume_skips_recorded_runs_and_reruns_a_truncated_record(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake"]))
    out = tmp_path / "o"
    first = run_study(cfg, out=out, figures=False)
    assert first.ran == 9
    # simulate a crash: the last two records lost, the one before half-written
    path = out / "runs.jsonl"
    lines = path.read_bytes().split(b"\n")[:-1]
    path.write_bytes(b"\n".join(lines[:-3]) + b"\n" + lines[-3][: len(lines[-3]) // 2])
    again = run_study(cfg, out=out, figures=False)
    assert again.ran == 3 and again.skipped == 6
    assert any("truncated record" in note for note in again.repairs)
    ids = [r["run_id"] for r in record_lines(out)]
    assert len(ids) == 9 == len(set(ids))
    json.loads(path.read_text().splitlines()[-1])          # every line parses again
    pd.testing.assert_frame_equal(
        _comparable(pd.DataFrame(first.rows)), _comparable(pd.DataFrame(again.rows)))
    third = run_study(cfg, out=out, figures=False)
    assert third.ran == 0 and third.skipped == 9


def test_a_duplicated_record_is_dropped(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake"], seeds=[0]))
    out = tmp_path / "o"
    run_study(cfg, out=out, figures=False)
    lines = (out / "runs.jsonl").read_bytes().split(b"\n")[:-1]
    (out / "runs.jsonl").write_bytes(b"\n".join([*lines, lines[1]]) + b"\n")
    res = run_study(cfg, out=out, figures=False)
    assert res.ran == 0 and any("second record" in n for n in res.repairs)
    assert len(record_lines(out)) == 3


def test_another_config_grows_the_folder_and_force_starts_over(tmp_path):
    out = tmp_path / "o"
    run_study(load_run_config(write_config(tmp_path, planners=["fake"], seeds=[0])),
              out=out, figures=False)
    other = load_run_config(write_config(tmp_path, name="other.yaml", planners=["fake"],
                                         seeds=[0, 1]))
    res = run_study(other, out=out, figures=False)
    assert (res.ran, res.skipped) == (3, 3) and len(record_lines(out)) == 6
    res = run_study(other, out=out, force=True, figures=False)
    assert res.ran == 6 and len(record_lines(out)) == 6


def test_an_unwritable_output_folder_is_reported_before_any_run(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["fake"]))
    (tmp_path / "a-file").write_text("x")
    with pytest.raises(ConfigError, match="cannot create the output folder"):
        run_study(cfg, out=tmp_path / "a-file" / "out", figures=False)
    if os.geteuid() != 0:  # root ignores permission bits
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(ConfigError, match="cannot be written"):
            run_study(cfg, out=ro, figures=False)


def test_derived_names_cannot_escape_the_output_folder(tmp_path):
    cfg = load_run_config(write_config(
        tmp_path, planners=[{"name": "../../evil", "base": "fake"}],
        workspaces=[{"path": "open.yaml", "name": "../../../ws"}], seeds=[0, 1, 2, 3]))
    out = tmp_path / "deep" / "o"
    res = run_study(cfg, out=out, figures=True)
    assert res.complete
    written = {p.resolve() for p in tmp_path.rglob("*") if p.is_file()}
    outside = {p for p in written if out.resolve() not in p.parents
               and p.parent != tmp_path.resolve()}
    assert not outside, outside
    assert any(p.name.startswith("plan_ws") for p in (out / "figures").iterdir())
    assert all(".." not in p.name for p in (out / "plans").iterdir())


def test_locomotion_columns_of_simulated_runs(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=["prt-v"], workspaces=["open.yaml"],
                                       seeds=[0], simulate=True, time_limit_s=30))
    (row,) = run_study(cfg, out=tmp_path / "o", figures=False).rows
    assert row["status"] == "solved"
    assert row["locomotion_error"] == ""
    assert isinstance(row["locomotion_feasible"], bool)
    assert row["locomotion_time_s"] > 0 and row["locomotion_landings"] > 0


def test_execution_order_is_round_robin_over_groups(tmp_path):
    from prtv_bench.runner import execution_order, expand_runs

    cfg = load_run_config(write_config(tmp_path, planners=["fake", "fake-slow"],
                                       seeds=[0, 1]))
    specs = expand_runs(cfg)
    order = execution_order(specs)
    assert sorted(s.run_id for s in order) == sorted(s.run_id for s in specs)
    first_round = {(s.planner, s.workspace) for s in order[:4]}
    assert first_round == {(p, w) for p in ("fake", "fake-slow") for w in ("open", "dots")}


def test_a_plan_no_record_can_hold_is_an_error_row_recorded_once(tmp_path):
    """A plugin planner's status outside the four, or a negative count, was written as it
    was; the reader then discarded the line and ran the run again on every resume."""
    cfg = load_run_config(write_config(tmp_path, planners=["fake-bad"]))
    res = run_study(cfg, out=tmp_path / "o", figures=False)
    assert res.complete and res.total == 9
    for r in res.rows:
        if r["seed"] == 1:
            assert r["status"] == "error" and r["success"] is False
            assert r["error"].startswith("the planner returned a result no record can hold: "
                                         "status: 'half-done' is not one of"), r["error"]
        elif r["seed"] == 2:
            assert r["status"] == "error"
            assert "iterations: below zero (-3)" in r["error"]
        else:
            assert r["status"] in ("solved", "failed") and r["error"] == ""
    again = run_study(cfg, out=tmp_path / "o", figures=False)
    assert again.ran == 0 and again.skipped == 9 and again.complete
    assert len(record_lines(tmp_path / "o")) == 9


def test_the_folder_stays_locked_while_the_tables_and_figures_are_written(tmp_path,
                                                                         monkeypatch):
    """The lock ended with the last record, and a second batch started in the seconds the
    first one drew its figures (with --force it deleted the plan files being drawn)."""
    import prtv_bench.study as study
    from prtv_bench.results.store import ResultStore

    cfg = load_run_config(write_config(tmp_path, planners=["fake"], seeds=[0],
                                       workspaces=["open.yaml"]))
    seen = []
    real = study.write_study_folder

    def while_writing(result, *, figures=True):
        other = ResultStore(result.out_dir, cfg.fingerprint(), config_name=cfg.name,
                            force=True)
        with pytest.raises(ConfigError, match="another prtv-bench batch is writing"):
            other.open()
        seen.append(True)
        real(result, figures=figures)

    monkeypatch.setattr(study, "write_study_folder", while_writing)
    res = run_study(cfg, out=tmp_path / "o", figures=False)
    assert seen == [True] and res.complete
    assert (tmp_path / "o" / "table1.md").exists()
    ResultStore(tmp_path / "o", cfg.fingerprint(), config_name=cfg.name).open().close()
