"""How many workers a batch starts: never more than it has runs to do, and a config cannot
ask for an absurd number (`jobs: 100000000` once spawned processes until the machine
choked and ignored Ctrl-C)."""

from __future__ import annotations

from click.testing import CliRunner

import prtv_bench.runner.batch as batch_module
from prtv_bench.cli import cli
from prtv_bench.runner.config_resolve import MAX_JOBS
from runner.batch_testkit import write_config  # tests/ is on sys.path


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_a_huge_jobs_value_is_exit_2_in_one_line_before_any_worker(tmp_path, monkeypatch):
    started = []
    monkeypatch.setattr(batch_module.LocalExecutor, "__init__",
                        lambda self, *a, **k: started.append(a) or None)
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0], workspaces=["open.yaml"],
                       jobs=100_000_000)
    res = invoke("run", cfg, "--out", tmp_path / "out", "-q")
    assert res.exit_code == 2, res.output
    assert f"jobs: must be at most {MAX_JOBS}, got 100000000" in res.output
    assert len(res.output.strip().splitlines()) == 1 and not started
    cfg = write_config(tmp_path, name="ok.yaml", planners=["fake"], seeds=[0],
                       workspaces=["open.yaml"])
    res = invoke("run", cfg, "--out", tmp_path / "out2", "-q", "-j", MAX_JOBS + 1)
    assert res.exit_code == 2 and f"must be at most {MAX_JOBS}" in res.output
    assert not started


def test_no_more_workers_than_runs_to_do(tmp_path, monkeypatch):
    seen = []
    real = batch_module.LocalExecutor

    class Recording(real):
        def __init__(self, jobs, *args, **kwargs):
            seen.append(jobs)
            super().__init__(jobs, *args, **kwargs)

    monkeypatch.setattr(batch_module, "LocalExecutor", Recording)
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1], workspaces=["open.yaml"])
    res = invoke("run", cfg, "--out", tmp_path / "out", "-q", "-j", 6)
    assert res.exit_code == 0, res.output
    assert seen == [2]                      # two runs: two workers, not six
