"""A batch killed with SIGKILL, or stopped with Ctrl-C, and resumed: every run exactly once."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from wallclock import wall_slack

from prtv_bench.runner import execute_batch
from prtv_bench.runner.config import load_run_config
from prtv_bench.runner.events import NoProgress
from prtv_bench.runner.watchdog import raise_if_interrupted, sigterm_as_interrupt

from .batch_testkit import ROOT, cli_command, like_a_terminal, record_lines, write_config

N_RUNS = 3 * 6  # open + dots c0, c1; seeds 0..5
# time-outs that only guard against a hang (tests/README.md): idle, 4 records come ~3 s
# after the start, the pipes of a killed batch close ~0.2 s after the kill (its workers
# exit) and a resume takes ~4 s; the slack of 10, 2.5 and 20 s keeps the earlier 60, 15
# and 120 s on a machine whose load average is low
FIRST_RECORDS_S = wall_slack(10.0)
KILLED_PIPES_S = wall_slack(2.5)
RESUME_S = wall_slack(20.0)


def _start(cfg: Path, out: Path, **popen) -> subprocess.Popen:
    return subprocess.Popen([*cli_command(), "run", str(cfg), "--out", str(out), "--jobs", "2",
                             "--no-figures", "-q"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **popen)


def _wait_for_records(out: Path, n: int, proc: subprocess.Popen,
                      timeout: float = FIRST_RECORDS_S) -> int:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if (out / "runs.jsonl").exists():
            count = len(record_lines(out))
            if count >= n:
                return count
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("the batch recorded nothing in time")


def _assert_each_run_once(out: Path) -> None:
    ids = [r["run_id"] for r in record_lines(out)]
    assert len(ids) == N_RUNS and len(set(ids)) == N_RUNS
    df = pd.read_parquet(out / "runs.parquet")
    assert len(df) == N_RUNS and df["run_id"].is_unique
    assert set(df["status"]) <= {"solved", "failed"}


def test_sigkill_then_resume_records_every_run_once(tmp_path):
    cfg = write_config(tmp_path, planners=["fake-slow"], seeds=list(range(6)))
    out = tmp_path / "out"
    proc = _start(cfg, out)
    _wait_for_records(out, 4, proc)
    proc.send_signal(signal.SIGKILL)           # the batch process only, mid-run
    # its workers notice and exit at once: nothing holds the pipes open for long
    proc.communicate(timeout=KILLED_PIPES_S)
    assert proc.returncode == -signal.SIGKILL
    done_before = len(record_lines(out))
    assert 4 <= done_before < N_RUNS
    with open(out / "runs.jsonl", "ab") as fh:  # and as if it died in the middle of a write
        fh.write(b'{"kind":"run","run_id":"fake-slow|open|c-|s5","status":"sol')
    again = _start(cfg, out)
    stdout, stderr = again.communicate(timeout=RESUME_S)
    assert again.returncode == 0, stderr
    _assert_each_run_once(out)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["complete"] is True and meta["runs_this_invocation"] == N_RUNS - done_before
    assert any("truncated record" in note for note in meta["repairs"])


def test_ctrl_c_keeps_finished_runs_and_says_how_to_resume(tmp_path):
    cfg = write_config(tmp_path, planners=["fake-slow"], seeds=list(range(6)))
    out = tmp_path / "out"
    proc = _start(cfg, out, start_new_session=True, preexec_fn=like_a_terminal)
    _wait_for_records(out, 3, proc)
    os.killpg(proc.pid, signal.SIGINT)         # what a terminal's Ctrl-C does
    _stdout, stderr = proc.communicate(timeout=KILLED_PIPES_S * 2)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "resume" in stderr and "prtv-bench run" in stderr
    assert "Traceback" not in stderr
    kept = record_lines(out)
    assert 3 <= len(kept) < N_RUNS
    assert all(r["status"] != "error" for r in kept)  # no run blamed for the Ctrl-C
    assert json.loads((out / "meta.json").read_text())["status"] == "interrupted"
    again = _start(cfg, out)
    _, stderr = again.communicate(timeout=RESUME_S)
    assert again.returncode == 0, stderr
    _assert_each_run_once(out)


class _LosesTheSignal:
    """Sends the main thread SIGINT from its finalizer: Python runs the handler there, and
    the KeyboardInterrupt it raises is printed as "Exception ignored" and lost.
    ``pthread_kill`` to this thread runs the handler before it returns (``os.kill`` of the
    process could be taken by another thread, and the handler would run later, outside the
    finalizer, where its KeyboardInterrupt would stop the test session)."""

    def __del__(self):
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_ctrl_c_that_python_swallows_is_raised_at_the_next_check():
    old = signal.signal(signal.SIGINT, signal.default_int_handler)    # as in a terminal
    try:
        with sigterm_as_interrupt():
            raise_if_interrupted()              # nothing yet
            _LosesTheSignal()                   # collected at once: the interrupt is lost
            with pytest.raises(KeyboardInterrupt):
                raise_if_interrupted()
        raise_if_interrupted()                  # forgotten when the batch is over
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, old)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_ctrl_c_lost_in_a_finalizer_still_stops_the_batch(tmp_path):
    """dask's Future releases itself from a finalizer, and a Ctrl-C landing there was lost:
    in CI such a batch ran on to its end and exited 0. The batch remembers the signal and
    stops within one pass of its loop, as interrupted."""
    cfg = load_run_config(write_config(tmp_path, planners=["fake-slow"], seeds=list(range(6))))

    class Progress(NoProgress):
        sent = False

        def update(self, row):
            if not self.sent:
                self.sent = True
                _LosesTheSignal()

    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        result = execute_batch(cfg, out=tmp_path / "out", jobs=2, progress=Progress())
    finally:
        signal.signal(signal.SIGINT, old)
    assert result.interrupted
    assert 1 <= len(record_lines(tmp_path / "out")) < N_RUNS


def test_the_loky_manager_thread_dying_after_a_kill_prints_no_traceback():
    """A KeyError of loky's manager thread after the batch killed its pool (a race seen in
    ~2 % of Ctrl-C stops) is logged, not printed; other threads' errors still reach the
    hook that was there before (Python's, which prints them)."""
    import threading

    from prtv_bench.runner.pool import _quiet_manager_thread

    saved = threading.excepthook
    seen = []
    try:
        threading.excepthook = lambda args: seen.append(args.thread.name)
        _quiet_manager_thread()

        def fail():
            raise KeyError(7)

        for name in ("ExecutorManagerThread", "someone-else"):
            t = threading.Thread(target=fail, name=name)
            t.start()
            t.join()
        assert seen == ["someone-else"]
    finally:
        threading.excepthook = saved
