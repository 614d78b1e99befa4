"""The ``dask`` backend: a batch's runs on an existing Dask distributed cluster.

Needs the optional extra (``pip install 'prtv-bench[dask]'``, i.e. ``dask[distributed]``) here
and on every worker, and prtv-bench itself installed (the same version) on every worker.

Design
    The submitting process (the one that runs ``prtv-bench run``) keeps everything that
    makes a batch durable and resumable: it expands the runs, opens the results folder's
    :class:`~prtv_bench.results.store.ResultStore`, and records every finished run through
    the same ``record`` function as the local backend. The cluster only computes: each run
    is one ``Client.submit(execute_run, spec, pure=False)``, the very function the local
    loky workers run, and its row comes back as the task's result. Workers write nothing:
    plan files and the designated pictures travel inside the row (``FILES_KEY``) and the
    submitting process writes them into the results folder before it records the row, so
    the workers need neither the folder nor a shared file system (a plugin *file* of the
    config, though, must exist at the same path on the workers, or be an importable module).

    Why futures rather than ``joblib.parallel_config(backend="dask")``: joblib's Dask
    backend is a thin layer over the same ``Client``, but one failed task aborts the whole
    ``Parallel`` call and the futures are hidden. Driving the futures directly gives what
    the local backend has: at most :meth:`DaskExecutor.capacity` runs in flight (the
    cluster's worker threads, or fewer with ``--jobs``), so the parent knows roughly when
    each run started and an interrupted batch cancels little; rows recorded in completion
    order as they arrive; a run that kills its workers recorded as its own ``error``
    (``KilledWorker``) while the batch goes on; Ctrl-C cancelling the runs in flight.

    Rows are identical to the local backend's apart from the timing columns (``TIMING_
    COLUMNS``: times, ``worker_pid``, ``finished_at``): every run's random stream comes from
    its identity, not from where it runs.

Time limits on Dask
    1. the cooperative deadline: as locally;
    2. the hard timeout at limit + ``HARD_GRACE_S``: an asynchronous :class:`HardTimeout`
       raised in the task's thread (Dask runs tasks in worker threads, where ``SIGALRM``
       cannot be used); it interrupts Python code, not C code;
    3. no self-kill of the worker process (it would take the other runs of that worker with
       it, and the scheduler would re-run the killed run elsewhere). Instead the submitting
       process records a run still out :meth:`RunSpec.max_duration_s` after its submission
       as ``timeout`` ("abandoned") and cancels it; the thread running it stays busy on its
       worker until the code returns (restart that worker to reclaim it).
    Threads: the worker's own settings apply (``--nthreads``; Dask's nanny sets
    ``OMP_NUM_THREADS=1`` etc. for its workers); prtv-bench's ``worker_env`` caps are not
    applied on the cluster.

Failures of the cluster
    Connecting (before the results folder is touched) and the start-up probe of the workers
    (prtv-bench importable, plugins importable) fail with a one-line
    :class:`~prtv_bench.errors.ConfigError`. A run whose task fails for any other reason
    than its own doing (scheduler lost, task cancelled from outside, a worker that cannot
    unpickle the run) stops the batch with :class:`BackendLost` rather than recording
    every remaining run as an error: every finished run is recorded, and running the same
    command again resumes.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
import uuid
from collections import deque
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from prtv_bench import __version__
from prtv_bench.errors import ConfigError, PrtvBenchError
from prtv_bench.runner.runs import error_row, utc_now
from prtv_bench.runner.watchdog import raise_if_interrupted
from prtv_bench.runner.worker import execute_run, write_returned_files

if TYPE_CHECKING:   # types only: the backend imports the run, watchdog and worker modules
    from prtv_bench.runner.config import Backend
    from prtv_bench.runner.events import ProgressSink

log = logging.getLogger(__name__)

INSTALL_HINT = "pip install 'prtv-bench[dask]'"
#: how often the in-flight cap follows the cluster's thread count (workers come and go)
CAPACITY_REFRESH_S = 2.0
POLL_S = 0.5
#: future states that are not an outcome yet. "lost": the worker holding a finished result
#: died before this process fetched it (a run that kills its worker can take a neighbour's
#: result with it); the scheduler recomputes the task, and the run's identity gives the same
#: row again, so the batch waits for it like any run in flight (the max_duration_s limit
#: still applies, from the first submission)
IN_FLIGHT = frozenset({"pending", "lost"})


class BackendLost(PrtvBenchError):
    """The Dask cluster failed in the middle of a batch (finished runs are recorded)."""


def _one_line(err: BaseException) -> str:
    return " ".join(f"{type(err).__name__}: {err}".split())


def _import_distributed():
    try:
        import dask
        import distributed
    except ImportError as err:
        raise ConfigError(f"the dask backend needs the optional 'dask[distributed]' "
                          f"packages ({err}); install them with: {INSTALL_HINT}",
                          field="backend") from None
    return dask, distributed


def scheduler_address(backend: Backend) -> str:
    """The scheduler of ``backend``: its own, else the environment variable
    ``DASK_SCHEDULER_ADDRESS``, else Dask's ``scheduler-address`` setting."""
    dask, _ = _import_distributed()
    address = (backend.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS", "").strip()
               or dask.config.get("scheduler-address", None))
    if not address:
        raise ConfigError("the dask backend needs the address of a running Dask scheduler: "
                          "--scheduler tcp://HOST:8786, backend: {name: dask, scheduler: "
                          "...} in the config, or DASK_SCHEDULER_ADDRESS",
                          field="backend.scheduler")
    return str(address)


def worker_probe(plugins: Sequence[str]) -> dict[str, Any]:
    """Run on every worker before the batch: versions, and whether the plugins import."""
    from prtv_bench.runner.plugins import load_plugins

    out: dict[str, Any] = {"prtv_bench": __version__, "python": sys.version.split()[0],
                           "plugins_error": ""}
    try:
        load_plugins(plugins)
    except ConfigError as err:
        out["plugins_error"] = str(err)
    return out


class DaskSession:
    """A connection to the cluster for one batch (use :meth:`connect`; close it after)."""

    def __init__(self, client: Any, address: str, notes: list[str]):
        self.client = client
        self.address = address
        self.notes = notes

    @classmethod
    def connect(cls, backend: Backend, *, plugins: Sequence[str] = ()) -> DaskSession:
        """Connect, wait for a worker (``connect_timeout_s``) and probe every worker.
        Every failure is a one-line ConfigError, raised before any run."""
        _, distributed = _import_distributed()
        address = scheduler_address(backend)
        where = "backend.scheduler"
        timeout = backend.connect_timeout_s
        try:
            client = distributed.Client(address, timeout=timeout, set_as_default=False)
        except Exception as err:  # noqa: BLE001 - OSError, TimeoutError, ValueError (scheme)
            raise ConfigError(f"cannot connect to the Dask scheduler at {address}: "
                              f"{_one_line(err)}", field=where) from None
        try:
            try:
                client.wait_for_workers(1, timeout=timeout)
            except Exception:  # noqa: BLE001 - distributed's WorkerStartTimeoutError
                raise ConfigError(f"the Dask cluster at {address} has no worker (waited "
                                  f"{timeout:g} s)", field=where) from None
            try:
                probes = client.run(worker_probe, list(plugins))
            except Exception as err:  # noqa: BLE001 - e.g. prtv_bench missing on a worker
                raise ConfigError(f"the Dask workers at {address} cannot run prtv-bench "
                                  f"({_one_line(err)}); install prtv-bench {__version__} "
                                  "and the dask extra on every worker", field=where) from None
            notes = []
            for worker, probe in sorted(probes.items()):
                if probe.get("plugins_error"):
                    raise ConfigError(f"on Dask worker {worker}: {probe['plugins_error']}",
                                      field="plugins")
                if probe.get("prtv_bench") != __version__:
                    notes.append(f"Dask worker {worker} runs prtv-bench "
                                 f"{probe.get('prtv_bench')}, this process {__version__}: "
                                 "results may differ")
        except BaseException:
            with contextlib.suppress(Exception):
                client.close()
            raise
        return cls(client, address, notes)

    def threads(self) -> int:
        """The cluster's worker threads now."""
        return int(sum(self.client.nthreads().values()))

    def info(self) -> dict[str, Any]:
        nthreads = self.client.nthreads()
        return {"name": "dask", "scheduler": self.address, "workers": len(nthreads),
                "threads": int(sum(nthreads.values()))}

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.client.close()


class DaskExecutor:
    """The batch loop over a Dask cluster (see the module docstring). ``record`` is the
    runner's: it writes the durable record; this class only writes the returned files."""

    def __init__(self, session: DaskSession, jobs: int | None,
                 record: Callable[[dict[str, Any]], None], progress: ProgressSink,
                 out_dir: Any):
        self.session = session
        self.client = session.client
        self.jobs = int(jobs) if jobs else None
        self.record = record
        self.progress = progress
        self.out_dir = out_dir
        self._capacity = 0
        self._capacity_at = -1e9
        self._token = uuid.uuid4().hex[:8]

    def capacity(self) -> int:
        """Runs in flight at most: the cluster's worker threads (``--jobs`` may lower it)."""
        now = time.monotonic()
        if now - self._capacity_at > CAPACITY_REFRESH_S:
            with contextlib.suppress(Exception):
                threads = self.session.threads()
                self._capacity = min(self.jobs, threads) if self.jobs else threads
            self._capacity_at = now
        return self._capacity

    def run(self, pending: list[Any]) -> None:
        from distributed import wait

        queue = deque(pending)
        inflight: dict[Any, tuple[Any, float]] = {}
        try:
            while queue or inflight:
                while queue and len(inflight) < max(1, self.capacity()):
                    spec = queue.popleft()
                    fut = self.client.submit(execute_run, spec, pure=False,
                                             key=f"prtv-bench-{self._token}-{spec.index}")
                    inflight[fut] = (spec, time.monotonic())
                with contextlib.suppress(Exception):  # TimeoutError, FuturesCancelledError
                    wait(list(inflight), timeout=POLL_S, return_when="FIRST_COMPLETED")
                for fut in [f for f in inflight if f.status not in IN_FLIGHT]:
                    spec, _started = inflight.pop(fut)
                    self._finish(fut, spec)
                self.progress.tick()
                self._abandon_overdue(inflight)
                raise_if_interrupted()
        except BaseException:
            # Ctrl-C, or the cluster failed: every finished run is recorded already
            with contextlib.suppress(Exception):
                self.client.cancel(list(inflight), force=True)
            raise

    def _finish(self, fut: Any, spec: Any) -> None:
        from distributed import KilledWorker

        status = fut.status
        if status == "finished":
            try:
                row = fut.result()
            except Exception as err:  # noqa: BLE001 - the result could not come back
                raise BackendLost(f"the result of run {spec.run_id} could not be fetched "
                                  f"from the Dask cluster: {_one_line(err)}") from None
            write_returned_files(self.out_dir, row)
            self.record(row)
            return
        if status == "error":
            err = fut.exception()
            if isinstance(err, KilledWorker):
                self.record(error_row(spec, "worker process died while running this run "
                                      f"(Dask: {_one_line(err)})", reason="worker died"))
                return
            raise BackendLost(f"run {spec.run_id} failed on the Dask cluster: "
                              f"{_one_line(err)}")
        raise BackendLost(f"run {spec.run_id} was {status} on the Dask cluster at "
                          f"{self.session.address} (scheduler lost?)")

    def _abandon_overdue(self, inflight: dict[Any, tuple[Any, float]]) -> None:
        from prtv_bench.plan import TIMEOUT

        now = time.monotonic()
        for fut, (spec, started) in list(inflight.items()):
            if now - started <= spec.max_duration_s():
                continue
            inflight.pop(fut)
            with contextlib.suppress(Exception):
                self.client.cancel([fut], force=True)
            row = spec.base_row()
            row.update(status=TIMEOUT, success=False, worker_pid=None, finished_at=utc_now(),
                       reason=f"abandoned by the batch after {spec.max_duration_s():g} s "
                       "(still running on its Dask worker)")
            self.record(row)
            self.progress.message(f"warning: run {spec.run_id} did not return within "
                                  f"{spec.max_duration_s():g} s; recorded as timeout (its "
                                  "Dask worker thread stays busy until it returns)")
