"""A batch (parent side): :func:`execute_batch` expands a config into runs, opens the
results folder's durable record, runs what is not recorded yet on the config's backend, and
keeps ``meta.json`` (:func:`build_meta`: a :class:`~prtv_bench.results.meta.Meta`) up to
date. It only runs: the tables and figures of the results folder are written afterwards,
from the records and the saved plan files, by :func:`prtv_bench.study.run_study`.

Execution (two backends, one recording path)
    ``local`` (default): runs execute in joblib's loky process pool (:mod:`.pool`).

    ``dask``: runs execute on an existing Dask distributed cluster
    (:mod:`prtv_bench.runner.dask_backend`: ``distributed.Client.submit`` of the same
    :func:`~prtv_bench.runner.worker.execute_run`, at most as many in flight as the cluster
    has worker threads, read back as they complete). Workers write nothing: plan files
    come back inside the run's result and the parent writes them (so workers need no
    access to the results folder). The Dask backend is imported only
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
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prtv_bench import __version__
from prtv_bench.errors import ConfigError, PrtvBenchError
from prtv_bench.results.layout import RECORDS_FILE
from prtv_bench.results.meta import Meta, history_entry, read_meta, write_meta
from prtv_bench.results.store import ResultStore
from prtv_bench.runner.config import RunConfig
from prtv_bench.runner.config_resolve import check_jobs_cap
from prtv_bench.runner.events import NoProgress, ProgressSink
from prtv_bench.runner.pool import LocalExecutor
from prtv_bench.runner.runs import RunSpec, execution_order, expand_runs, utc_now
from prtv_bench.runner.triage import Triage, triage
from prtv_bench.runner.watchdog import sigterm_as_interrupt


@dataclass
class BatchResult:
    """What :func:`execute_batch` returns: the recorded rows and how the batch ended."""

    out_dir: Path
    specs: list[RunSpec]
    rows: list[dict[str, Any]]            # recorded rows in canonical order
    ran: int = 0                          # runs executed by this invocation
    skipped: int = 0                      # runs already recorded before it
    interrupted: bool = False
    stopped: str = ""                     # why the batch stopped early (Dask lost, disk)
    #: the durable record could not be written (a full disk, an I/O error): the batch
    #: stopped launching runs; everything recorded before is safe and a re-run resumes
    io_error: str = ""
    #: derived files that could not be written after the batch (the study layer's tables
    #: and figures); a later run or ``prtv-bench table`` writes them again
    unwritten: str = ""
    repairs: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    meta: Meta = field(default_factory=Meta)
    triage: Triage | None = None          # how the runs were sorted (valid, new, stale...)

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
    for pkg in ("numpy", "scipy", "shapely", "pandas", "pyarrow", "joblib", "matplotlib",
                "pydantic", "numba"):
        with contextlib.suppress(md.PackageNotFoundError):
            versions[pkg] = md.version(pkg)
    return {"hostname": socket.gethostname(), "platform": platform.platform(),
            "machine": platform.machine(), "processor": platform.processor(),
            "cpu_count": os.cpu_count(), "python": sys.version.split()[0],
            "packages": versions}


def build_meta(config: RunConfig, specs: list[RunSpec], *, jobs: int, status: str,
               started: str, result: BatchResult | None = None,
               backend: dict[str, Any] | None = None,
               history: list[dict[str, Any]] | None = None) -> Meta:
    """The content of ``meta.json``: while running (``status="running"``) and, with
    ``result``, at the end of the batch. ``history``: the earlier batches on the folder
    (this one is appended)."""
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
    meta.history = [*(history or []), history_entry(meta)]
    meta.run_ids = [spec.run_id for spec in specs]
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


def execute_batch(config: RunConfig, *, out: str | os.PathLike[str] | None = None,
                  jobs: int | None = None, force: bool = False,
                  progress: ProgressSink | None = None, rerun: Iterable[str] = (),
                  only: Mapping[str, set[str]] | None = None,
                  finish: Callable[[BatchResult], None] | None = None) -> BatchResult:
    """Run (or resume, or grow) every run of ``config`` into the results folder ``out``, on
    the config's backend (``config.backend``: local, or a Dask cluster); every finished run
    is recorded as it finishes, and ``progress`` (:class:`~.events.ProgressSink`) hears of
    it. Recorded runs that are still valid are kept (:mod:`.triage`); ``rerun`` names the
    recorded runs to run again (``failed``, ``timeout``, ``error``, ``stale``) and ``only``
    selects the planners / workspaces to run (:func:`.triage.triage`).

    Raises :class:`~prtv_bench.errors.ConfigError` before any run for an output folder that
    cannot be written or is locked by another batch, for stale recorded runs unless
    ``rerun`` has ``stale`` (saying how many and why), and for a Dask scheduler that
    cannot be reached or whose workers cannot run prtv-bench.
    Returns with ``interrupted`` set after Ctrl-C/SIGTERM, or with ``stopped`` too when
    the Dask cluster failed mid-batch (every finished run recorded either way).
    ``finish(result)`` runs last while the batch still holds the folder's lock (the study
    layer writes the tables and figures there: another batch started in the meantime,
    even with ``--force``, is refused until they are written).
    """
    t_start = time.perf_counter()
    out_dir = Path(out) if out is not None else config.out_dir()
    progress = progress if progress is not None else NoProgress()
    remote = config.backend.name == "dask"
    session = None
    if remote:
        from prtv_bench.runner.dask_backend import DaskSession

        session = DaskSession.connect(config.backend, plugins=config.plugins)
    try:
        return _run_batch(config, out_dir, jobs=jobs, force=force, progress=progress,
                          session=session, t_start=t_start, rerun=set(rerun), only=only,
                          finish=finish)
    finally:
        if session is not None:
            session.close()


def _run_batch(config: RunConfig, out_dir: Path, *, jobs: int | None, force: bool,
               progress: ProgressSink, session: Any, t_start: float, rerun: set[str],
               only: Mapping[str, set[str]] | None,
               finish: Callable[[BatchResult], None] | None = None) -> BatchResult:
    check_jobs_cap(jobs or config.jobs, "--jobs" if jobs else "jobs")
    specs = expand_runs(config, out_dir, remote=session is not None)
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
        sorted_runs = triage(specs, store.records, rerun=rerun, only=only,
                             legacy_valid=store.header.get("fingerprint")
                             == config.fingerprint())
        if sorted_runs.stale and not sorted_runs.rerun_stale:
            raise ConfigError(
                f"{sorted_runs.stale_summary()}: {sorted_runs.stale_examples()}; run them "
                "again with --rerun stale, or choose another --out folder",
                file=str(out_dir))
        result = BatchResult(out_dir=out_dir, specs=specs, rows=[], repairs=list(store.repairs),
                             triage=sorted_runs)
        history = _earlier_batches(out_dir)
        write_meta(out_dir, build_meta(config, specs, jobs=n_jobs, status="running",
                                       started=started, backend=backend_info,
                                       history=history))
        pending = execution_order(sorted_runs.pending)
        replacing = sorted_runs.replacing
        result.skipped = len(sorted_runs.valid)
        progress.start(len(sorted_runs.valid) + len(pending),
                       [store.records[s.run_id] for s in sorted_runs.valid])

        def record(row: dict[str, Any]) -> None:
            run_id = row["run_id"]
            if run_id in store.records and run_id not in replacing:
                return
            try:
                store.append(row, supersede=run_id in replacing)
            except OSError as err:
                raise RecordFailed(io_reason(err, store.records_path)) from None
            replacing.discard(run_id)
            result.ran += 1
            progress.update(row)

        try:
            with sigterm_as_interrupt():
                if session is None:
                    # no more workers than runs to do (a 1-run batch with -j 6 started 6)
                    LocalExecutor(min(n_jobs, max(1, len(pending))), record,
                                  progress).run(pending)
                else:
                    from prtv_bench.runner.dask_backend import DaskExecutor

                    DaskExecutor(session, jobs or config.jobs, record, progress,
                                 out_dir).run(pending)
        except KeyboardInterrupt:
            result.interrupted = True
        except RecordFailed as err:
            result.interrupted = True
            result.stopped = result.io_error = str(err)
        except Exception as err:
            from prtv_bench.runner.dask_backend import BackendLost

            if not isinstance(err, BackendLost):
                raise
            result.interrupted = True
            result.stopped = str(err)
        finally:
            progress.close()
        result.rows = current_rows(specs, store.records, sorted_runs)
        result.wall_time_s = time.perf_counter() - t_start
        status = "interrupted" if result.interrupted else (
            "complete" if result.complete else "incomplete")
        result.meta = build_meta(config, specs, jobs=n_jobs, status=status, started=started,
                                 result=result, backend=backend_info, history=history)
        try:
            write_meta(out_dir, result.meta)
        except OSError as err:        # meta.json is derived: the record is what counts
            result.unwritten = io_reason(err, out_dir / "meta.json")
        if finish is not None:
            finish(result)
    return result


class RecordFailed(PrtvBenchError):
    """runs.jsonl could not take a finished run (disk full, I/O error): the batch stops
    launching runs (every run recorded before is safe)."""


def io_reason(err: OSError, path: Path) -> str:
    """``"the disk is full (No space left on device) writing runs.jsonl"``."""
    import errno

    what = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is exceeded",
            errno.EROFS: "the file system is read-only"}.get(err.errno or 0, "an I/O error")
    return f"{what} ({err.strerror or err}) writing {Path(err.filename or path).name}"


def _earlier_batches(out_dir: Path) -> list[dict[str, Any]]:
    """The history of the folder's meta.json (one entry made from an older meta.json
    without one; none from an unreadable one: the record, not meta.json, is the truth)."""
    try:
        old = read_meta(out_dir)
    except ConfigError:
        return []
    if old is None:
        return []
    if old.history:
        return [h for h in old.history if isinstance(h, dict)]
    return [history_entry(old)] if old.started else []


def current_rows(specs: list[RunSpec], records: Mapping[str, dict[str, Any]],
                 sorted_runs: Triage) -> list[dict[str, Any]]:
    """The recorded rows that are results of this config, in canonical order: stale rows
    not run again are left out; the display label and run index come from the config
    (they are not part of a run's identity), the record on disk is left as it is."""
    stale = ({s.run_id for s, _ in sorted_runs.stale} | sorted_runs.stale_unselected) - {
        s.run_id for s in sorted_runs.pending}
    rows = []
    for spec in specs:
        row = records.get(spec.run_id)
        if row is None or spec.run_id in stale:
            continue
        rows.append({**row, "planner_label": spec.planner_label, "run_index": spec.index})
    return rows


def dry_run(config: RunConfig, *, out: str | os.PathLike[str] | None = None,
            rerun: Iterable[str] = (), only: Mapping[str, set[str]] | None = None,
            force: bool = False) -> Triage:
    """What :func:`execute_batch` would do, without running, locking or writing anything:
    the runs sorted against the folder's records (none when it has none, or ``force``)."""
    from prtv_bench.results.store import read_records

    out_dir = Path(out) if out is not None else config.out_dir()
    specs = expand_runs(config, out_dir)
    header, rows = (None, [])
    if not force and (out_dir / RECORDS_FILE).is_file():
        try:
            header, rows = read_records(out_dir)
        except OSError as err:
            raise ConfigError(f"cannot read {RECORDS_FILE}: {err.strerror or err}",
                              file=str(out_dir)) from None
    return triage(specs, {r["run_id"]: r for r in rows}, rerun=rerun, only=only,
                  legacy_valid=(header or {}).get("fingerprint") == config.fingerprint())


__all__ = ["BatchResult", "RecordFailed", "build_meta", "current_rows", "dry_run",
           "execute_batch", "io_reason", "machine_info"]
