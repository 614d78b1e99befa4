"""A batch (parent side): :func:`run_batch` expands a config into runs, opens the results
folder's durable record, runs what is not recorded yet on the config's backend, and
writes ``meta.json`` (:func:`build_meta`: a :class:`~prtv_bench.results.meta.Meta`) and the
results folder.

Execution (two backends, one recording path)
    ``local`` (default): runs execute in joblib's loky process pool (:mod:`.pool`).

    ``dask``: runs execute on an existing Dask distributed cluster
    (:mod:`prtv_bench.runner.dask_backend`: ``distributed.Client.submit`` of the same
    :func:`~prtv_bench.runner.worker.execute_run`, at most as many in flight as the cluster
    has worker threads, read back as they complete). Workers write nothing: plan files and
    the designated pictures come back inside the run's result and the parent writes them
    (so workers need no access to the results folder). The Dask backend is imported only
    when a batch uses it.

    Either way only the parent writes the durable record
    (:class:`~prtv_bench.results.store.ResultStore`), one fsynced line per finished run, as
    it finishes, through the same ``record`` function; so resume works the same, and a batch
    begun on one backend may be resumed on the other (the backend is not part of the
    config's fingerprint).

Failures
    (On Dask the scheduler re-runs the tasks of a dead worker itself; a run that kills
    ``distributed.scheduler.allowed-failures`` + 1 workers comes back as ``KilledWorker``
    and is recorded as that ``error``.)

Interruption
    Ctrl-C (SIGINT) or SIGTERM stop the batch: workers are killed (Dask: the runs in flight
    are cancelled; the cluster's workers live on), every finished run is already recorded,
    and :class:`BatchResult.interrupted` is set so that the CLI can say how to resume.
    Workers ignore SIGINT themselves, so a run is never recorded as an error because the
    user pressed Ctrl-C. A Dask cluster that fails mid-batch stops it the same way, with
    :attr:`BatchResult.stopped` saying why.
"""

from __future__ import annotations

import contextlib
import os
import platform
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prtv_bench import __version__
from prtv_bench.results.meta import Meta, write_meta
from prtv_bench.results.store import ResultStore
from prtv_bench.runner.config import RunConfig
from prtv_bench.runner.pool import LocalExecutor
from prtv_bench.runner.progress import Progress
from prtv_bench.runner.runs import RunSpec, execution_order, expand_runs, utc_now
from prtv_bench.runner.watchdog import sigterm_as_interrupt


@dataclass
class BatchResult:
    """What :func:`run_batch` returns: the recorded rows and how the batch ended."""

    out_dir: Path
    specs: list[RunSpec]
    rows: list[dict[str, Any]]            # recorded rows in canonical order
    ran: int = 0                          # runs executed by this invocation
    skipped: int = 0                      # runs already recorded before it
    interrupted: bool = False
    stopped: str = ""                     # why the backend stopped the batch (Dask lost)
    repairs: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    meta: Meta = field(default_factory=Meta)

    @property
    def total(self) -> int:
        return len(self.specs)

    @property
    def complete(self) -> bool:
        return len(self.rows) == len(self.specs)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.rows:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out


def machine_info() -> dict[str, Any]:
    """The machine and package versions of ``meta.json``."""
    import importlib.metadata as md

    versions = {}
    for pkg in ("numpy", "scipy", "shapely", "networkx", "pandas", "pyarrow", "joblib",
                "matplotlib", "pydantic"):
        with contextlib.suppress(md.PackageNotFoundError):
            versions[pkg] = md.version(pkg)
    return {"hostname": socket.gethostname(), "platform": platform.platform(),
            "machine": platform.machine(), "processor": platform.processor(),
            "cpu_count": os.cpu_count(), "python": sys.version.split()[0],
            "packages": versions}


def build_meta(config: RunConfig, specs: list[RunSpec], *, jobs: int, status: str,
               started: str, result: BatchResult | None = None,
               backend: dict[str, Any] | None = None) -> Meta:
    """The content of ``meta.json``: while running (``status="running"``) and, with
    ``result``, at the end of the batch."""
    meta = Meta(
        prtv_bench_version=__version__,
        config=config.to_dict(),
        fingerprint=config.fingerprint(),
        command=sys.argv,
        jobs=jobs,
        status=status,
        started=started,
        updated=utc_now(),
        runs_expected=len(specs),
        seeds={
            "root_seed": config.root_seed,
            "scheme": "numpy.random.SeedSequence(root_seed, spawn_key=(crc32(planner), "
                      "crc32(workspace), condition+1 or 0, seed, crc32(grid point) or 0))",
            "planner_seeds": list(config.seeds),
        },
        grid=[p.id for p in config.grid_points()] if config.sweep else [],
        grid_parameters=config.sweep.names if config.sweep else [],
        planners=[{"name": p.name, "label": p.label, "base": p.base}
                  for p in config.planners],
        workspaces=[w.name for w in config.workspaces],
        time_limit_s=config.time_limit_s,
        backend=backend or {"name": "local"},
        machine=machine_info(),
    )
    if result is not None:
        meta.runs_recorded = len(result.rows)
        meta.runs_this_invocation = result.ran
        meta.status_counts = result.counts()
        meta.complete = result.complete
        meta.interrupted = result.interrupted
        meta.wall_time_s = result.wall_time_s
        meta.repairs = result.repairs
        if result.stopped:
            meta.stopped = result.stopped
    return meta


def run_batch(config: RunConfig, *, out: str | os.PathLike[str] | None = None,
              jobs: int | None = None, force: bool = False, progress: Progress | None = None,
              figures: bool = True, write_folder: bool = True) -> BatchResult:
    """Run (or resume) every run of ``config`` into the results folder ``out``, on the
    config's backend (``config.backend``: local, or a Dask cluster).

    Raises :class:`~prtv_bench.errors.ConfigError` before any run for an output folder that
    cannot be written, is locked by another batch or holds another config's results, and
    for a Dask scheduler that cannot be reached or whose workers cannot run prtv-bench.
    Returns with ``interrupted`` set after Ctrl-C/SIGTERM, or with ``stopped`` too when
    the Dask cluster failed mid-batch (every finished run recorded either way).
    """
    t_start = time.perf_counter()
    out_dir = Path(out) if out is not None else config.out_dir()
    progress = progress or Progress(quiet=True)
    remote = config.backend.name == "dask"
    session = None
    if remote:
        from prtv_bench.runner.dask_backend import DaskSession

        session = DaskSession.connect(config.backend, plugins=config.plugins)
    try:
        return _run_batch(config, out_dir, jobs=jobs, force=force, progress=progress,
                          figures=figures, write_folder=write_folder, session=session,
                          t_start=t_start)
    finally:
        if session is not None:
            session.close()


def _run_batch(config: RunConfig, out_dir: Path, *, jobs: int | None, force: bool,
               progress: Progress, figures: bool, write_folder: bool, session: Any,
               t_start: float) -> BatchResult:
    specs = expand_runs(config, out_dir, figures=figures, remote=session is not None)
    if session is None:
        n_jobs = int(jobs) if jobs else config.resolved_jobs()
        backend_info: dict[str, Any] = {"name": "local"}
    else:
        cap = int(jobs) if jobs else config.jobs
        backend_info = session.info()
        n_jobs = min(cap, backend_info["threads"]) if cap else backend_info["threads"]
        for note in session.notes:
            progress.message(f"note: {note}")
    started = utc_now()
    store = ResultStore(out_dir, config.fingerprint(), config_name=config.name, force=force)
    with store:
        for note in store.repairs:
            progress.message(f"note: {note}")
        result = BatchResult(out_dir=out_dir, specs=specs, rows=[], repairs=list(store.repairs))
        write_meta(out_dir, build_meta(config, specs, jobs=n_jobs, status="running",
                                       started=started, backend=backend_info))
        pending = execution_order([s for s in specs if s.run_id not in store.records])
        result.skipped = len(specs) - len(pending)
        known = {s.run_id for s in specs}
        progress.start(len(specs), [r for k, r in store.records.items() if k in known])

        def record(row: dict[str, Any]) -> None:
            if row["run_id"] in store.records:
                return
            store.append(row)
            result.ran += 1
            progress.update(row)

        try:
            with sigterm_as_interrupt():
                if session is None:
                    LocalExecutor(n_jobs, record, progress).run(pending)
                else:
                    from prtv_bench.runner.dask_backend import DaskExecutor

                    DaskExecutor(session, jobs or config.jobs, record, progress,
                                 out_dir).run(pending)
        except KeyboardInterrupt:
            result.interrupted = True
        except Exception as err:
            from prtv_bench.runner.dask_backend import BackendLost

            if not isinstance(err, BackendLost):
                raise
            result.interrupted = True
            result.stopped = str(err)
        finally:
            progress.close()
        result.rows = [store.records[s.run_id] for s in specs if s.run_id in store.records]
        result.wall_time_s = time.perf_counter() - t_start
        status = "interrupted" if result.interrupted else (
            "complete" if result.complete else "incomplete")
        result.meta = build_meta(config, specs, jobs=n_jobs, status=status, started=started,
                                 result=result, backend=backend_info)
        if write_folder:
            from prtv_bench.results.folder import write_results_folder

            try:
                write_results_folder(out_dir, result.rows, result.meta, figures=figures)
            except KeyboardInterrupt:
                result.interrupted = True
    return result


__all__ = ["BatchResult", "build_meta", "machine_info", "run_batch"]
