"""A full disk in the middle of a batch: the batch stops launching runs, keeps every run
recorded, says so in one line with the command that resumes (exit 2), and the resume
records every run exactly once. The disk is simulated by a store whose writes fail with
ENOSPC after a few runs (a size-limited tmpfs needs privileges CI may not have)."""

from __future__ import annotations

import errno

from click.testing import CliRunner

from prtv_bench.cli import cli
from prtv_bench.results import folder as folder_module
from prtv_bench.results.store import ResultStore

from .batch_testkit import record_lines, write_config


def _disk_fills_after(monkeypatch, runs: int) -> None:
    real = ResultStore.append

    def append(self, row, *, supersede=False):
        if len(self.records) >= runs:
            raise OSError(errno.ENOSPC, "No space left on device", str(self.records_path))
        return real(self, row, supersede=supersede)

    monkeypatch.setattr(ResultStore, "append", append)


def test_a_full_disk_stops_the_batch_in_one_line_and_resume_completes(tmp_path, monkeypatch):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1, 2, 3])
    out = tmp_path / "o"
    _disk_fills_after(monkeypatch, 4)
    res = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(out), "-q"])
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.strip().splitlines() if line.strip()]
    assert lines[0].startswith("stopped: the disk is full (No space left on device) writing "
                               "runs.jsonl: 4 of 12 runs are recorded in ")
    assert "run the same command again to resume" in lines[0]
    assert lines[1].strip().startswith("prtv-bench ") and len(lines) == 2
    assert "Traceback" not in res.output
    assert len(record_lines(out)) == 4
    monkeypatch.undo()                                    # space freed
    again = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(out), "-q"])
    assert again.exit_code == 0, again.output
    ids = [r["run_id"] for r in record_lines(out)]
    assert len(ids) == 12 == len(set(ids))


def test_tables_that_cannot_be_written_are_a_warning_and_rewritten_later(tmp_path,
                                                                         monkeypatch):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0])
    out = tmp_path / "o"

    def no_space(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(out / "runs.parquet"))

    monkeypatch.setattr(folder_module, "write_results_folder", no_space)
    res = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(out), "--no-figures"])
    assert res.exit_code == 0, res.output
    assert "warning: the disk is full (No space left on device) writing runs.parquet: every " \
           "run is recorded" in res.output
    assert len(record_lines(out)) == 3 and not (out / "runs.parquet").exists()
    monkeypatch.undo()
    again = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(out), "--no-figures"])
    assert again.exit_code == 0 and "0 runs this time, 3 already recorded" in again.output
    assert (out / "runs.parquet").is_file()


def test_a_missing_plan_file_is_written_again_on_resume(tmp_path):
    from prtv_bench.runner.config import load_run_config
    from prtv_bench.study import run_study

    cfg = load_run_config(write_config(tmp_path, planners=["fake"], seeds=[0, 1]))
    out = tmp_path / "o"
    first = run_study(cfg, out=out, figures=False)
    solved = [r for r in first.rows if r["status"] == "solved"]
    lost = out / solved[0]["plan_file"]
    before = _untimed(lost)
    lost.unlink()
    again = run_study(cfg, out=out, figures=False)
    assert again.ran == 1 and _untimed(lost) == before


def _untimed(path):
    import json

    plan = json.loads(path.read_text())
    return {k: v for k, v in plan.items() if k not in ("plan_time_s", "stage_times_s")}
