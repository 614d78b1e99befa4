"""The local backend (parent side): runs in joblib's loky process pool
(``joblib.externals.loky``), driven through futures so that no more runs are in flight
than there are workers: the parent always knows exactly which runs are running.

Failures
    An exception in a run is a row with ``status: error`` and the message; the batch goes
    on. A worker process that dies (segfault, OOM kill, ``os._exit``) breaks the pool and
    every run in flight; those runs are re-run one at a time, each in a fresh process
    (:func:`run_isolated`), and one that kills its process again is recorded as ``error``
    ("worker process died ..."). Runs in flight with the dying one therefore cost nothing
    but a re-run.

Last wills
    A worker whose watchdog kills it (time-limit layer 3, :mod:`.watchdog`) first writes
    the run's ``timeout`` row to ``.prtv-bench/killed/`` (``RunSpec.will_path``); the
    parent records that row instead of an error (:func:`_read_will`). A run still out
    :meth:`~prtv_bench.runner.runs.RunSpec.max_duration_s` after it started is killed by
    the parent with the whole pool and recorded as ``timeout``.

Threads
    Worker processes get thread caps (:func:`worker_env`), as ``joblib.Parallel`` sets
    them.
"""

from __future__ import annotations

import contextlib
import json
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, wait
from pathlib import Path
from typing import Any

from prtv_bench.plan import TIMEOUT
from prtv_bench.runner.events import ProgressSink
from prtv_bench.runner.runs import RunSpec, error_row, utc_now
from prtv_bench.runner.watchdog import raise_if_interrupted
from prtv_bench.runner.worker import describe_error, execute_run, isolated_main, worker_init

log = logging.getLogger(__name__)

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


def worker_env(jobs: int) -> dict[str, str]:
    """Thread caps for worker processes (as joblib.Parallel sets them): ``jobs`` workers
    share the cores instead of each starting a BLAS/OpenMP thread per core. A variable the
    user set already is left alone."""
    per_worker = str(max(1, (os.cpu_count() or 1) // max(1, jobs)))
    return {k: os.environ.get(k, per_worker) for k in _THREAD_VARS}


def _exit_description(code: int | None) -> str:
    if code is None:
        return "did not exit"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _read_will(spec: RunSpec) -> dict[str, Any] | None:
    """The row a worker's watchdog wrote for ``spec`` before it killed its process (read
    once: the file is removed), else None."""
    if not spec.will_path:
        return None
    path = Path(spec.will_path)
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    path.unlink(missing_ok=True)
    return row if isinstance(row, dict) and row.get("run_id") == spec.run_id else None


def run_isolated(spec: RunSpec) -> dict[str, Any]:
    """Run one run in a fresh process of its own; its death is that run's error row."""
    ctx = multiprocessing.get_context("spawn")
    reader, writer = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=isolated_main, args=(spec, writer), daemon=True,
                       name=f"prtv-bench isolated {spec.index}")
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update(worker_env(1))
    try:
        proc.start()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    writer.close()
    deadline = time.monotonic() + spec.max_duration_s()
    row = None
    killed = False
    try:
        while True:
            if reader.poll(0.2):
                with contextlib.suppress(EOFError, OSError):
                    row = reader.recv()
                break
            if not proc.is_alive():
                if reader.poll(0.05):
                    continue
                break
            if time.monotonic() > deadline:
                proc.kill()
                killed = True
                break
    except BaseException:
        proc.kill()
        raise
    finally:
        proc.join(5)
        if proc.is_alive():  # pragma: no cover
            proc.kill()
            proc.join(5)
        reader.close()
    if row is not None:
        return row
    will = _read_will(spec)
    if will is not None:
        return will
    if killed:
        row = spec.base_row()
        row.update(status=TIMEOUT, success=False, worker_pid=None, finished_at=utc_now(),
                   reason=f"killed by the batch after {spec.max_duration_s():g} s")
        return row
    return error_row(spec, f"worker process died while running this run "
                     f"({_exit_description(proc.exitcode)})", reason="worker died")


class LocalExecutor:
    """The batch loop over joblib's loky pool (see the module docstring)."""

    def __init__(self, jobs: int, record: Callable[[dict[str, Any]], None],
                 progress: ProgressSink):
        self.jobs = max(1, int(jobs))
        self.record = record
        self.progress = progress
        self._executor: Any = None

    def run(self, pending: list[RunSpec]) -> None:
        queue = deque(pending)
        try:
            while queue:
                suspects = self._pool_pass(queue)
                if suspects:
                    self.progress.message(
                        f"warning: a worker process died; re-running {len(suspects)} "
                        "run(s) that were in flight, each in a process of its own")
                    self._isolate(suspects)
        except BaseException:
            self._shutdown()  # Ctrl-C: kill the workers; every finished run is recorded
            raise
        # every batch gets a pool of its own and shuts it down at the end: a worker that
        # loky retires after its idle timeout while the next batch submits to it loses that
        # run (seen: "A worker stopped while some jobs were given to the executor", the run
        # then waits out max_duration_s and is recorded as timeout)
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None

    def _isolate(self, suspects: list[RunSpec]) -> None:
        """Re-run the runs of a broken pool, each in a fresh process (``jobs`` at a time):
        the one that killed its worker kills only its own process again."""
        from concurrent.futures import ThreadPoolExecutor, as_completed

        with ThreadPoolExecutor(max_workers=self.jobs,
                                thread_name_prefix="prtv-bench isolated") as pool:
            futures = [pool.submit(run_isolated, spec) for spec in suspects]
            for fut in as_completed(futures):
                self.record(fut.result())       # the store is written by this thread only
                raise_if_interrupted()

    def _shutdown(self) -> None:
        if self._executor is not None:
            _quiet_manager_thread()
            with contextlib.suppress(Exception):
                self._executor.shutdown(wait=False, kill_workers=True)
            self._executor = None

    def _pool_pass(self, queue: deque[RunSpec]) -> list[RunSpec]:
        from joblib.externals import loky
        from joblib.externals.loky.process_executor import BrokenProcessPool

        if self._executor is None:
            # timeout=None: no idle retirement inside a batch (same race as above)
            self._executor = loky.get_reusable_executor(
                max_workers=self.jobs, initializer=worker_init, timeout=None,
                env=worker_env(self.jobs), reuse=False)
        inflight: dict[Future, tuple[RunSpec, float]] = {}
        suspects: list[RunSpec] = []
        broken = False
        while (queue and not broken) or inflight:
            while queue and not broken and len(inflight) < self.jobs:
                spec = queue.popleft()
                try:
                    fut = self._executor.submit(execute_run, spec)
                except (BrokenProcessPool, RuntimeError):
                    queue.appendleft(spec)
                    broken = True
                    break
                inflight[fut] = (spec, time.monotonic())
            if not inflight:
                break
            done, _ = wait(list(inflight), timeout=0.5, return_when=FIRST_COMPLETED)
            raise_if_interrupted()
            for fut in done:
                spec, _started = inflight.pop(fut)
                try:
                    row = fut.result()
                except BrokenProcessPool:
                    broken = True
                    will = _read_will(spec)
                    if will is not None:
                        self.record(will)
                    else:
                        suspects.append(spec)
                except Exception as err:  # noqa: BLE001 - e.g. a result that cannot pickle
                    self.record(error_row(spec, "could not run in a worker: "
                                          + describe_error(err)[0]))
                else:
                    self.record(row)
            self.progress.tick()
            now = time.monotonic()
            stuck = [(f, s) for f, (s, t) in inflight.items() if now - t > s.max_duration_s()]
            if stuck:
                # even the worker's own watchdog failed: kill the pool, record the stuck
                # run(s) as timeout and put the others back in the queue
                self._shutdown()
                for fut, spec in stuck:
                    row = spec.base_row()
                    row.update(status=TIMEOUT, success=False, worker_pid=None,
                               finished_at=utc_now(),
                               reason=f"killed by the batch after {spec.max_duration_s():g} s")
                    self.record(_read_will(spec) or row)
                    inflight.pop(fut)
                for spec, _t in sorted(inflight.values(), key=lambda st: -st[0].index):
                    queue.appendleft(spec)
                return []
        if broken:
            self._shutdown()
        return sorted(suspects, key=lambda s: s.index)


def _quiet_manager_thread() -> None:
    """Killing loky's workers can race its manager thread, which then dies with a
    ``KeyError`` for a call item the kill removed (seen in ~2 % of Ctrl-C stops by
    benchmarks/fault_injection.py); Python prints that thread's traceback on stderr,
    after the batch already recorded everything. Such an exception of that thread, after
    we killed its pool, is logged at debug level instead; any other thread's exception is
    printed as before."""
    previous = threading.excepthook
    if getattr(previous, "_prtv_bench_quiet", False):
        return

    def hook(args: threading.ExceptHookArgs) -> None:
        name = getattr(args.thread, "name", "") or ""
        if "ExecutorManagerThread" in name or type(args.thread).__name__ == \
                "_ExecutorManagerThread":
            log.debug("loky manager thread after shutdown: %r", args.exc_value)
            return
        previous(args)

    hook._prtv_bench_quiet = True  # type: ignore[attr-defined]
    threading.excepthook = hook


__all__ = ["LocalExecutor", "run_isolated", "worker_env"]
