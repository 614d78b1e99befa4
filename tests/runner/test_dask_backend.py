"""The dask backend against a LocalCluster on loopback: the same rows as the local backend,
files written by the submitting process, resume (also across backends), time limits, dead
workers, Ctrl-C and the command line."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import time

import pandas as pd
import pytest
from click.testing import CliRunner
from wallclock import wall_slack

from prtv_bench.cli import cli
from prtv_bench.errors import ConfigError
from prtv_bench.runner import TIMING_COLUMNS
from prtv_bench.runner import runs as runner_module
from prtv_bench.runner.config import load_run_config
from prtv_bench.study import run_study

from .batch_testkit import ROOT, cli_command, like_a_terminal, record_lines, write_config

distributed = pytest.importorskip("distributed")

HAVE_OMPL = importlib.util.find_spec("ompl") is not None


def _cluster(n_workers: int = 2):
    return distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                    host="127.0.0.1", dashboard_address=None)


@pytest.fixture(scope="module")
def cluster():
    with _cluster() as cluster:
        yield cluster


@pytest.fixture
def scheduler(cluster):
    """The module's cluster, once both its workers are up: a test kills workers and the
    nanny restarts them, which beside 8 busy processes took longer than the backend's own
    30 s wait for a worker (the next two tests failed with "has no worker")."""
    with distributed.Client(cluster.scheduler_address, timeout=wall_slack(5.0),
                            set_as_default=False) as client:
        client.wait_for_workers(2, timeout=wall_slack(5.0))
    return cluster.scheduler_address


def _comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=list(TIMING_COLUMNS)).sort_values("run_id").reset_index(drop=True)


def _strip_timing(plan: dict) -> dict:
    return {k: v for k, v in plan.items() if k not in ("plan_time_s", "stage_times_s")}


def test_same_rows_and_files_as_the_local_backend(tmp_path, scheduler):
    planners = ["fake", "fake-error", "prt-v"] + (["ompl-rrtconnect"] if HAVE_OMPL else [])
    cfg = load_run_config(write_config(tmp_path, planners=planners, seeds=[0, 1],
                                       time_limit_s=30))
    local = run_study(cfg, out=tmp_path / "local", jobs=2, figures=True)
    remote = run_study(cfg.with_overrides(scheduler=scheduler), out=tmp_path / "dask",
                       figures=True)
    assert local.complete and remote.complete and remote.ran == remote.total
    da = pd.read_parquet(tmp_path / "local" / "runs.parquet")
    db = pd.read_parquet(tmp_path / "dask" / "runs.parquet")
    pd.testing.assert_frame_equal(_comparable(da), _comparable(db))
    assert (db["status"] == "error").sum() == 3           # fake-error on seed 1
    # the plan files and pictures were written by this process, from the workers' results
    solved = da.loc[da.status == "solved", "plan_file"]
    assert len(solved) > 6
    for plan_file in solved:
        a = json.loads((tmp_path / "local" / plan_file).read_text())
        b = json.loads((tmp_path / "dask" / plan_file).read_text())
        assert _strip_timing(a) == _strip_timing(b)
    assert {p.name for p in (tmp_path / "dask" / "figures").iterdir()} >= {
        "plan_open.png", "plan_dots.png", "table1_comparison.png"}
    assert (tmp_path / "dask" / "figures" / "plan_open.png").read_bytes()[:4] == b"\x89PNG"
    assert not (tmp_path / "dask" / ".prtv-bench" / "killed").exists() or not any(
        (tmp_path / "dask" / ".prtv-bench" / "killed").iterdir())
    meta = json.loads((tmp_path / "dask" / "meta.json").read_text())
    assert meta["backend"] == {"name": "dask", "scheduler": scheduler, "workers": 2,
                               "threads": 2}
    assert meta["fingerprint"] == json.loads(
        (tmp_path / "local" / "meta.json").read_text())["fingerprint"]
    assert set(db["worker_pid"]) != {os.getpid()}          # computed on the workers


def test_resume_after_a_partial_run_also_across_backends(tmp_path, scheduler):
    cfg = load_run_config(write_config(tmp_path, planners=["fake"]))
    out = tmp_path / "o"
    first = run_study(cfg, out=out, jobs=2, figures=False)                  # local
    assert first.ran == 9
    path = out / "runs.jsonl"
    lines = path.read_bytes().split(b"\n")[:-1]      # crash: 2 records lost, 1 half-written
    path.write_bytes(b"\n".join(lines[:-3]) + b"\n" + lines[-3][: len(lines[-3]) // 2])
    dask_cfg = cfg.with_overrides(scheduler=scheduler)
    again = run_study(dask_cfg, out=out, figures=False)                     # dask
    assert (again.ran, again.skipped) == (3, 6)
    assert any("truncated record" in note for note in again.repairs)
    ids = [r["run_id"] for r in record_lines(out)]
    assert len(ids) == 9 == len(set(ids))
    pd.testing.assert_frame_equal(_comparable(pd.DataFrame(first.rows)),
                                  _comparable(pd.DataFrame(again.rows)))
    third = run_study(dask_cfg, out=out, figures=False)
    assert (third.ran, third.skipped) == (0, 9)


def test_hard_timeout_and_a_dying_worker(tmp_path, scheduler):
    """Layer 2 (asynchronous HardTimeout in the worker thread) stops a planner ignoring its
    deadline; a run that kills its worker every time is its own error row."""
    cfg = load_run_config(write_config(tmp_path, planners=["fake-hang", "fake-die"],
                                       workspaces=["open.yaml"], seeds=[0, 1],
                                       time_limit_s=0.5))
    res = run_study(cfg.with_overrides(scheduler=scheduler), out=tmp_path / "o",
                    figures=False)
    assert res.complete
    rows = {r["run_id"]: r for r in res.rows}
    for seed in (0, 1):
        hang = rows[f"fake-hang|open|c-|s{seed}"]
        assert hang["status"] == "timeout" and "did not stop" in hang["reason"]
        # layer 2 on Dask: an asynchronous HardTimeout at limit + HARD_GRACE_S (the
        # worker's thread must get the GIL back first)
        assert 0.5 <= hang["plan_time_s"] < 0.5 + runner_module.HARD_GRACE_S + wall_slack(0.25)
    died = rows["fake-die|open|c-|s1"]
    assert died["status"] == "error" and "worker process died" in died["error"]
    assert "KilledWorker" in died["error"]
    assert rows["fake-die|open|c-|s0"]["status"] in ("solved", "failed")


def test_a_run_stuck_in_c_code_is_abandoned(tmp_path, monkeypatch):
    """No self-kill on Dask: the parent records the run as timeout after max_duration_s and
    goes on (its own small cluster: the stuck thread keeps its worker busy)."""
    monkeypatch.setenv("PRTV_BENCH_KILL_GRACE_S", "1.0")
    monkeypatch.setattr(runner_module, "PARENT_GRACE_S", 1.0)
    cfg = load_run_config(write_config(tmp_path, planners=["fake-stuck", "fake"],
                                       workspaces=["open.yaml"], seeds=[0], time_limit_s=0.3))
    with _cluster(n_workers=2) as cluster:
        t0 = time.monotonic()
        res = run_study(cfg.with_overrides(scheduler=cluster.scheduler_address),
                        out=tmp_path / "o", figures=False)
        took = time.monotonic() - t0
    rows = {r["run_id"]: r for r in res.rows}
    stuck = rows["fake-stuck|open|c-|s0"]
    assert stuck["status"] == "timeout" and "abandoned" in stuck["reason"]
    assert rows["fake|open|c-|s0"]["status"] in ("solved", "failed")
    # recorded at limit + kill grace + parent grace, then the study's files: the parent
    # never waits for the stuck thread (its sleep is 120 s)
    assert took < 0.3 + 1.0 + 1.0 + wall_slack(1.0), took
    assert len(record_lines(tmp_path / "o")) == 2


def test_unreachable_scheduler_is_a_config_error_before_any_run(tmp_path):
    cfg = load_run_config(write_config(tmp_path, backend={
        "name": "dask", "scheduler": "tcp://127.0.0.1:9", "connect_timeout_s": 1}))
    with pytest.raises(ConfigError, match="cannot connect to the Dask scheduler"):
        run_study(cfg, out=tmp_path / "o", figures=False)
    assert not (tmp_path / "o").exists()


def test_cli_backend_options(tmp_path, scheduler, monkeypatch):
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0, 1])
    runner = CliRunner()
    res = runner.invoke(cli, ["run", str(cfg), "--out", str(tmp_path / "o"), "--scheduler",
                              scheduler, "--no-figures"])
    assert res.exit_code == 0, res.output
    assert f"dask scheduler {scheduler}" in res.output and "| Success ratio |" in res.output
    res = runner.invoke(cli, ["sweep", str(cfg), "--out", str(tmp_path / "s"), "--backend",
                              "dask", "--scheduler", scheduler, "--grid", "alpha=0.3,0.6",
                              "--no-figures", "-q", "--jobs", "1"])
    assert res.exit_code == 0, res.output
    assert len(pd.read_parquet(tmp_path / "s" / "runs.parquet")) == 2 * 6
    for args, words in ((["--backend", "dask"], "needs the address of a running Dask"),
                        (["--backend", "local", "--scheduler", scheduler],
                         "only for --backend dask")):
        res = runner.invoke(cli, ["run", str(cfg), "--out", str(tmp_path / "x"), *args])
        assert res.exit_code == 2 and words in res.output, res.output
        assert len(res.output.strip().splitlines()) == 1
    # DASK_SCHEDULER_ADDRESS stands in for --scheduler
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", scheduler)
    res = runner.invoke(cli, ["run", str(cfg), "--out", str(tmp_path / "e"), "--backend",
                              "dask", "-q", "--no-figures"])
    assert res.exit_code == 0, res.output


def test_ctrl_c_on_dask_keeps_finished_runs_and_resumes(tmp_path, scheduler):
    cfg = write_config(tmp_path, planners=["fake-slow"], seeds=list(range(6)))
    out = tmp_path / "out"
    cmd = [*cli_command(), "run", str(cfg), "--out", str(out), "--scheduler", scheduler,
           "--no-figures", "-q"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=like_a_terminal)
    # time-outs guarding against a hang (tests/README.md): wall_slack of 10, 5 and 20 s, the
    # earlier 60, 30 and 120 s on a machine whose load average is low; idle this takes ~4 s
    # to the first records, ~2 s to stop and ~5 s to resume
    end = time.monotonic() + wall_slack(10.0)
    while not ((out / "runs.jsonl").exists() and len(record_lines(out)) >= 3):
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=wall_slack(5.0))
    assert proc.returncode == 130, stderr
    assert "resume" in stderr and "Traceback" not in stderr
    kept = record_lines(out)
    assert 3 <= len(kept) < 18 and all(r["status"] != "error" for r in kept)
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True,
                           timeout=wall_slack(20.0))
    assert again.returncode == 0, again.stderr
    ids = [r["run_id"] for r in record_lines(out)]
    assert len(ids) == 18 == len(set(ids))


class _Future:
    """A stand-in for a distributed Future whose status follows a script."""

    def __init__(self, statuses, row):
        self._statuses = list(statuses)
        self._row = row

    @property
    def status(self):
        return self._statuses.pop(0) if len(self._statuses) > 1 else self._statuses[0]

    def result(self):
        return self._row


class _Client:
    def __init__(self, futures):
        self.futures = list(futures)
        self.submitted = 0

    def submit(self, *args, **kwargs):
        self.submitted += 1
        return self.futures.pop(0)

    def cancel(self, *args, **kwargs):
        pass


class _Session:
    def __init__(self, client):
        self.client = client
        self.address = "tcp://fake:8786"

    def threads(self):
        return 2


def _spec(tmp_path, planner="fake"):
    from prtv_bench.runner.runs import expand_runs

    cfg = load_run_config(write_config(tmp_path, planners=[planner], workspaces=["open.yaml"],
                                       seeds=[0]))
    return expand_runs(cfg)[0]


def test_a_result_lost_with_its_worker_is_waited_for_not_a_lost_backend(tmp_path, monkeypatch):
    """A finished run whose worker dies before the result is fetched ("lost") is recomputed
    by the scheduler: the batch waits for it and records it once."""
    from prtv_bench.cli.progress import Progress
    from prtv_bench.runner import dask_backend

    monkeypatch.setattr(distributed, "wait", lambda *a, **k: None)
    spec = _spec(tmp_path)
    row = spec.base_row() | {"status": "solved"}
    client = _Client([_Future(["pending", "lost", "lost", "pending", "finished"], row)])
    recorded = []
    ex = dask_backend.DaskExecutor(_Session(client), None, recorded.append,
                                   Progress(quiet=True), tmp_path)
    ex.run([spec])
    assert recorded == [row] and client.submitted == 1


def test_a_cancelled_run_stops_the_batch_as_a_lost_backend(tmp_path, monkeypatch):
    """Futures cancelled from outside (the scheduler went away) stop the batch with
    BackendLost instead of recording every remaining run as an error."""
    from prtv_bench.cli.progress import Progress
    from prtv_bench.runner import dask_backend

    monkeypatch.setattr(distributed, "wait", lambda *a, **k: None)
    spec = _spec(tmp_path)
    client = _Client([_Future(["pending", "cancelled"], {})])
    recorded = []
    ex = dask_backend.DaskExecutor(_Session(client), None, recorded.append,
                                   Progress(quiet=True), tmp_path)
    with pytest.raises(dask_backend.BackendLost, match="cancelled on the Dask cluster"):
        ex.run([spec])
    assert recorded == []
