"""Expand a run config into runs and execute them in parallel, durably.

Runs
    One run = (planner, workspace, condition, seed, grid point). :func:`expand_runs` lists
    them in a canonical order (grid point, workspace, planner, condition, seed) that does not
    depend on ``--jobs``; every run has a stable ``run_id`` (``prt-v|ws1|c3|s2`` plus
    ``|alpha=0.3,...`` in a sweep). Rows are written in canonical order; runs are *started*
    round-robin over groups (:func:`execution_order`).

Random streams
    Each run draws from ``numpy.random.SeedSequence(root_seed, spawn_key=K)`` with ``K``
    derived from the run's *identity*, not its position: ``K = (crc32(planner name),
    crc32(workspace name), condition + 1 (0: none), seed, crc32(grid point id) (0: none))``.
    So a run's stream, and hence its result, is the same whatever ``--jobs`` is, whatever
    order runs finish in, and whatever else the config contains: adding a planner, a seed or
    a workspace never changes another run. ``seed_entropy`` and ``spawn_key`` are in every
    row; ``np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=key))``
    reproduces a run's generator.

Execution (two backends, one recording path)
    ``local`` (default): runs execute in joblib's loky process pool
    (``joblib.externals.loky``), driven through futures so that no more runs are in flight
    than there are workers: the parent always knows exactly which runs are running.

    ``dask``: runs execute on an existing Dask distributed cluster
    (:mod:`prtv_bench.runner.dask_backend`: ``distributed.Client.submit`` of the same
    :func:`execute_run`, at most as many in flight as the cluster has worker threads, read
    back as they complete). Workers write nothing: plan files and the designated pictures
    come back inside the run's result and the parent writes them (so workers need no access
    to the results folder).

    Either way only the parent writes the durable record
    (:class:`~prtv_bench.runner.store.ResultStore`), one fsynced line per finished run, as
    it finishes, through the same ``record`` function; so resume works the same, and a batch
    begun on one backend may be resumed on the other (the backend is not part of the
    config's fingerprint).

Time limits (three layers)
    1. the planner's cooperative deadline (``run_planner(..., time_limit_s=)``) ends a run
       as ``timeout`` at the limit;
    2. a watchdog raises :class:`HardTimeout` at limit + :data:`HARD_GRACE_S` in a planner
       that ignores its deadline (Python code is interrupted between bytecodes) ->
       ``timeout``: ``SIGALRM`` when the run is in its process's main thread (local
       backend), an asynchronous exception into the run's thread otherwise (Dask workers
       run tasks in threads; ``PyThreadState_SetAsyncExc``);
    3. local backend: a watchdog thread that finds the run still going at limit +
       :data:`KILL_GRACE_S` (stuck in C code) writes the run's row as ``timeout`` to
       ``.prtv-bench/killed/`` and SIGKILLs its own worker; the parent records that row. A
       run whose worker could not even do that is killed by the parent
       (:data:`PARENT_GRACE_S` later). Dask backend: no self-kill (a Dask worker process
       holds other runs, and the scheduler would re-run the killed one elsewhere); the
       parent records a run still out after :meth:`RunSpec.max_duration_s` as ``timeout``
       and cancels it, but its thread stays busy on its worker until the code returns.
    A plan that comes back ``solved`` after its limit is recorded as ``timeout`` (the
    paper's definition of failure is running time over the limit).

Failures
    An exception in a run is a row with ``status: error`` and the message; the batch goes
    on. A worker process that dies (segfault, OOM kill, ``os._exit``) breaks the pool and
    every run in flight; those runs are re-run one at a time, each in a fresh process, and
    one that kills its process again is recorded as ``error`` ("worker process died ...").
    Runs in flight with the dying one therefore cost nothing but a re-run. (On Dask the
    scheduler re-runs the tasks of a dead worker itself; a run that kills
    ``distributed.scheduler.allowed-failures`` + 1 workers comes back as ``KilledWorker``
    and is recorded as that ``error``.)

OMPL peers
    Runs of an ``ompl-*`` planner carry their :class:`~prtv_bench.peers.ompl.OmplParams`
    (``RunSpec.ompl_params``, passed to ``run_planner(..., ompl_params=)``); their rows add
    ``param_disk_radius_m`` and ``param_ompl_*`` (from the plan's ``parameters``), use the
    disk path's ``path_length_m``, and are never simulated (no support polygons).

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
import ctypes
import json
import logging
import math
import multiprocessing
import os
import platform
import signal
import socket
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from prtv_bench import __version__
from prtv_bench.params import PlannerParams
from prtv_bench.plan import ERROR, SOLVED, TIMEOUT, Plan
from prtv_bench.runner.config import NO_GRID, RunConfig
from prtv_bench.runner.plugins import load_plugins
from prtv_bench.runner.progress import Progress
from prtv_bench.runner.store import (
    FIGURES_DIR,
    PLANS_DIR,
    STATE_DIR,
    ResultStore,
    atomic_write_text,
    json_default,
    path_inside,
    safe_filename,
)
from prtv_bench.seeding import spawn_key_for

log = logging.getLogger(__name__)

#: SIGALRM fires this long after a run's limit when the planner ignored its deadline.
HARD_GRACE_S = 0.5
#: the worker kills itself this long after the limit when even SIGALRM did not stop it
#: (environment variable PRTV_BENCH_KILL_GRACE_S overrides it, e.g. for tests).
KILL_GRACE_S = 10.0
KILL_GRACE_ENV = "PRTV_BENCH_KILL_GRACE_S"
#: the parent kills the workers this long after that.
PARENT_GRACE_S = 30.0
#: the locomotion simulation of one plan may take this long (at least).
SIMULATE_TIME_LIMIT_S = 300.0
MAX_ERROR_CHARS = 1000

#: Key of a row returned by a worker that must not write files itself (Dask): relative
#: path in the results folder -> bytes, written by the parent before it records the row.
FILES_KEY = "_files"

#: Row columns that measure time or machine and legitimately differ between two executions.
TIMING_COLUMNS = ("plan_time_s", "wall_time_s", "simulate_time_s", "worker_pid",
                  "finished_at")


class HardTimeout(BaseException):
    """Raised by the SIGALRM watchdog inside a run that overran its limit (BaseException so
    that a planner's ``except Exception`` cannot swallow it)."""


# =================================================================== runs
@dataclass(frozen=True)
class RunSpec:
    """Everything one worker needs for one run (picklable, no open resources)."""

    index: int
    run_id: str
    planner: str
    planner_label: str
    planner_base: str
    workspace: str
    workspace_source: str
    workspace_data: dict[str, Any]
    workspace_digest: str
    condition: int | None
    seed: int
    grid_point: str
    grid: tuple[tuple[str, Any], ...]
    params: PlannerParams
    entropy: int
    spawn_key: tuple[int, ...]
    time_limit_s: float
    simulate: bool = True
    locomotion: dict[str, Any] = field(default_factory=dict)
    plugins: tuple[str, ...] = ()
    plan_path: str | None = None
    figure_path: str | None = None
    will_path: str | None = None
    kill_grace_s: float = KILL_GRACE_S
    # (fields below were added later: class-level defaults, so that a spec pickled by an
    # older parent still unpickles)
    ompl_params: Any = None            # OmplParams of an ompl-* run, else None
    self_kill: bool = True             # time-limit layer 3 in the worker (local backend)
    return_files: bool = False         # plan file / picture returned in the row (Dask)

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(np.random.SeedSequence(self.entropy,
                                                            spawn_key=self.spawn_key))

    def simulate_limit_s(self) -> float:
        return max(SIMULATE_TIME_LIMIT_S, self.time_limit_s)

    def max_duration_s(self) -> float:
        """How long the parent waits for this run before killing its worker."""
        sim = self.simulate_limit_s() + self.kill_grace_s if self.simulate else 0.0
        return self.time_limit_s + self.kill_grace_s + sim + PARENT_GRACE_S

    def base_row(self) -> dict[str, Any]:
        row: dict[str, Any] = {
            "run_id": self.run_id, "run_index": self.index,
            "planner": self.planner, "planner_label": self.planner_label,
            "planner_base": self.planner_base, "workspace": self.workspace,
            "condition": self.condition, "seed": self.seed, "grid_point": self.grid_point,
            "status": ERROR, "success": False, "reason": "", "error": "",
            "plan_time_s": math.nan, "time_limit_s": self.time_limit_s,
            "steps": None, "iterations": None, "tree_size": None, "resets": None,
            "backtracks": None, "n_stopovers": None, "min_nominal_length": math.nan,
            "max_nominal_length": math.nan, "path_length_m": math.nan,
            "locomotion_feasible": None, "locomotion_time_s": math.nan,
            "locomotion_violations": None, "locomotion_landings": None,
            "locomotion_violated": "", "locomotion_member_travel_m": math.nan,
            "locomotion_time_per_m": math.nan, "locomotion_error": "", "plan_file": "",
            "seed_entropy": self.entropy, "spawn_key": list(self.spawn_key),
            "wall_time_s": math.nan, "simulate_time_s": math.nan,
            "worker_pid": os.getpid(), "finished_at": "",
        }
        for name, value in self.params.to_dict().items():
            row[f"param_{name}"] = value
        if self.ompl_params is not None:
            row.update(_ompl_columns(self))
        return row


def _ompl_columns(spec: RunSpec) -> dict[str, Any]:
    """The ``param_`` columns of an OMPL run before it ran (the same names as the plan's
    ``parameters`` give it afterwards: ``disk_radius_m`` resolved, ``ompl_*``)."""
    from prtv_bench.peers.ompl import OMPL_PLANNERS, ompl_version

    op = spec.ompl_params
    out = {f"param_ompl_{k}": v for k, v in op.to_dict().items()}
    out["param_disk_radius_m"] = op.resolve_disk_radius(spec.params)
    info = OMPL_PLANNERS.get(spec.planner_base)
    out["param_ompl_planner"] = info.ompl_class if info else None
    out["param_ompl_version"] = ompl_version()
    return out


def make_run_id(planner: str, workspace: str, condition: int | None, seed: int,
                grid_point: str) -> str:
    cond = "-" if condition is None else str(condition)
    rid = f"{planner}|{workspace}|c{cond}|s{seed}"
    return f"{rid}|{grid_point}" if grid_point else rid


def figure_planner(config: RunConfig) -> str:
    """The planner whose run gets the Fig. 2/3/6 picture of each workspace (PRT-V first,
    then the first truss planner: an OMPL peer's plan has no polygons to draw)."""
    for p in config.planners:
        if p.base == "prt-v":
            return p.name
    for p in config.planners:
        if not p.is_ompl:
            return p.name
    return config.planners[0].name


def _kill_grace() -> float:
    raw = os.environ.get(KILL_GRACE_ENV)
    try:
        value = float(raw) if raw else KILL_GRACE_S
    except ValueError:
        value = KILL_GRACE_S
    return value if math.isfinite(value) and value > HARD_GRACE_S else KILL_GRACE_S


def expand_runs(config: RunConfig, out_dir: str | os.PathLike[str] | None = None, *,
                figures: bool = True, remote: bool = False) -> list[RunSpec]:
    """Every run of ``config`` in canonical order. With ``out_dir`` the specs carry where
    to save plan files, the designated pictures and watchdog records (all sanitised).
    ``remote`` (Dask): workers return files instead of writing them, and do not kill
    their own process (no watchdog records)."""
    out = Path(out_dir) if out_dir is not None else None
    kill_grace = _kill_grace()
    pic_planner = figure_planner(config)
    pictured: set[str] = set()
    specs: list[RunSpec] = []
    for point in config.grid_points():
        for ws in config.workspaces:
            for planner in config.planners:
                params, ompl_params = planner.run_params(point.overrides, where="sweep.grid") \
                    if point is not NO_GRID else (planner.params, planner.ompl_params)
                for condition in ws.conditions:
                    for seed in config.seeds:
                        rid = make_run_id(planner.name, ws.name, condition, seed, point.id)
                        plan_path = figure_path = will_path = None
                        if out is not None:
                            if config.save_plans:
                                plan_path = str(path_inside(out, PLANS_DIR, name=rid,
                                                            suffix=".json"))
                            if figures and planner.name == pic_planner \
                                    and ws.name not in pictured:
                                pictured.add(ws.name)
                                figure_path = str(path_inside(
                                    out, FIGURES_DIR, name=f"plan_{ws.name}", suffix=".png"))
                            if not remote:
                                will_path = str(out.resolve() / STATE_DIR / "killed"
                                                / (safe_filename(rid) + ".json"))
                        specs.append(RunSpec(
                            index=len(specs), run_id=rid, planner=planner.name,
                            planner_label=planner.label, planner_base=planner.base,
                            workspace=ws.name, workspace_source=ws.source,
                            workspace_data=ws.data, workspace_digest=ws.digest,
                            condition=condition, seed=seed, grid_point=point.id,
                            grid=point.values, params=params, entropy=config.root_seed,
                            spawn_key=spawn_key_for(planner.name, ws.name, condition, seed,
                                                    point.id),
                            time_limit_s=config.time_limit_s,
                            simulate=config.simulates(planner.name),
                            locomotion=dict(config.locomotion), plugins=config.plugins,
                            plan_path=plan_path, figure_path=figure_path,
                            will_path=will_path, kill_grace_s=kill_grace,
                            ompl_params=ompl_params, self_kill=not remote,
                            return_files=remote))
    return specs


def execution_order(specs: list[RunSpec]) -> list[RunSpec]:
    """The order runs are *started* in: round-robin over the (grid point, planner,
    workspace) groups, canonical order within each. Every group's first run starts early,
    so an expensive group (PRT on a narrow-passage world) does not become the batch's
    tail, the ETA samples every group from the start, and an interrupted batch already has
    results for every planner and workspace. Results do not depend on it (each run's
    stream comes from its identity)."""
    groups: dict[tuple[str, str, str], list[RunSpec]] = {}
    for spec in specs:
        groups.setdefault((spec.grid_point, spec.planner, spec.workspace), []).append(spec)
    out: list[RunSpec] = []
    for i in range(max((len(g) for g in groups.values()), default=0)):
        out += [g[i] for g in groups.values() if i < len(g)]
    return out


# =================================================================== worker side
_WS_CACHE: dict[tuple[str, int | None, str], Any] = {}


def _workspace(spec: RunSpec):
    from prtv_bench.workspace.loader import workspace_from_spec

    key = (spec.workspace_digest, spec.condition, spec.workspace)
    ws = _WS_CACHE.get(key)
    if ws is None:
        if len(_WS_CACHE) > 64:
            _WS_CACHE.clear()
        ws = workspace_from_spec(spec.workspace_data, source=spec.workspace_source,
                                 condition=spec.condition, default_name=spec.workspace)
        _WS_CACHE[key] = ws
    return ws


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")


def worker_env(jobs: int) -> dict[str, str]:
    """Thread caps for worker processes (as joblib.Parallel sets them): ``jobs`` workers
    share the cores instead of each starting a BLAS/OpenMP thread per core. A variable the
    user set already is left alone."""
    per_worker = str(max(1, (os.cpu_count() or 1) // max(1, jobs)))
    return {k: os.environ.get(k, per_worker) for k in _THREAD_VARS}


def _watch_parent(ppid: int) -> None:  # pragma: no cover - runs in workers
    while True:
        time.sleep(0.5)
        if os.getppid() != ppid:
            os._exit(70)


def _worker_init() -> None:
    """Workers leave Ctrl-C to the parent (which then kills them), and exit as soon as the
    parent is gone (a batch killed with SIGKILL leaves no orphan still planning)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(ValueError, OSError):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True,
                     name="prtv-bench parent watch").start()


def _async_raise(thread_id: int, exc_type: type[BaseException] | None) -> bool:
    """Schedule ``exc_type`` to be raised in the thread ``thread_id`` at its next bytecode
    (``None`` clears a pending one). False where the interpreter cannot (not CPython)."""
    try:
        set_async_exc = ctypes.pythonapi.PyThreadState_SetAsyncExc
    except AttributeError:  # pragma: no cover - not CPython
        return False
    arg = ctypes.py_object(exc_type) if exc_type is not None else None
    n = set_async_exc(ctypes.c_ulong(thread_id), arg)
    if n > 1:  # pragma: no cover - cannot happen for a valid id; undo as the docs say
        set_async_exc(ctypes.c_ulong(thread_id), None)
        return False
    return n == 1


class _Watchdog:
    """Layers 2 and 3 of the time limit (module docstring), for the current thread's run.

    Layer 2 is ``SIGALRM`` in the main thread and an asynchronous :class:`HardTimeout` in
    any other thread (a Dask worker's task thread). Layer 3 (``kill_after_s``) is skipped
    when it is ``None`` (Dask)."""

    def __init__(self, alarm_after_s: float, kill_after_s: float | None,
                 last_will: Callable[[], dict[str, Any]] | None, will_path: str | None):
        self.alarm_after_s = alarm_after_s
        self.kill_after_s = kill_after_s
        self.last_will = last_will
        self.will_path = will_path
        self._old_handler: Any = None
        self._armed = False
        self._timer: threading.Timer | None = None
        self._alarm: threading.Timer | None = None
        self._lock = threading.Lock()
        self._thread_id = 0
        self._done = False
        self._fired = False

    def __enter__(self) -> _Watchdog:
        if threading.current_thread() is threading.main_thread():
            self._old_handler = signal.signal(signal.SIGALRM, self._on_alarm)
            signal.setitimer(signal.ITIMER_REAL, self.alarm_after_s)
            self._armed = True
        else:
            self._thread_id = threading.get_ident()
            self._alarm = threading.Timer(self.alarm_after_s, self._raise_in_thread)
            self._alarm.daemon = True
            self._alarm.start()
        if self.kill_after_s is not None:
            self._timer = threading.Timer(self.kill_after_s, self._kill)
            self._timer.daemon = True
            self._timer.start()
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self._disarm()
        except HardTimeout:
            # the asynchronous HardTimeout arrived while disarming: finish, then let it
            # end the run as any other hard timeout
            self._disarm()
            raise

    def _disarm(self) -> None:
        with self._lock:
            self._done = True
            if self._fired:
                _async_raise(self._thread_id, None)  # clear it if not delivered yet
        if self._alarm is not None:
            self._alarm.cancel()
        if self._timer is not None:
            self._timer.cancel()
        if self._armed:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._old_handler or signal.SIG_DFL)
            self._armed = False

    @staticmethod
    def _on_alarm(signum: int, frame: Any) -> None:
        raise HardTimeout()

    def _raise_in_thread(self) -> None:
        with self._lock:
            if not self._done:
                self._fired = _async_raise(self._thread_id, HardTimeout)

    def _kill(self) -> None:  # pragma: no cover - runs in a process that then dies
        if self.will_path and self.last_will is not None:
            with contextlib.suppress(Exception):
                atomic_write_text(self.will_path,
                                  json.dumps(self.last_will(), default=json_default))
        os.kill(os.getpid(), signal.SIGKILL)


def _describe_error(err: BaseException) -> tuple[str, str]:
    text = " ".join(f"{type(err).__name__}: {err}".split())
    if len(text) > MAX_ERROR_CHARS:
        text = text[: MAX_ERROR_CHARS - 3] + "..."
    frames = traceback.extract_tb(err.__traceback__)
    where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else ""
    return text, where


def _fill_from_plan(row: dict[str, Any], plan: Plan) -> None:
    lengths = plan.nominal_lengths
    row.update(
        status=plan.status, success=bool(plan.success and plan.status == SOLVED),
        reason=plan.reason or "", plan_time_s=float(plan.plan_time_s),
        steps=int(plan.steps), iterations=int(plan.iterations),
        tree_size=int(plan.tree_size), resets=int(plan.resets),
        backtracks=int(plan.backtracks), n_stopovers=len(plan.stopovers),
        min_nominal_length=float(lengths.min()) if len(lengths) else math.nan,
        max_nominal_length=float(lengths.max()) if len(lengths) else math.nan,
        # steps > 0: polygons of a truss plan, waypoints of an OMPL disk-robot plan
        path_length_m=float(plan.path_length_m) if plan.steps > 0 else math.nan)
    for name, value in (plan.parameters or {}).items():
        if name == "disk_radius_m" or name.startswith("ompl_"):  # OMPL peers' parameters
            row[f"param_{name}"] = value


def _locomotion_params(spec: RunSpec):
    """The run's robot (``locomotion:`` of the config), for the planner's step limits."""
    from prtv_bench.locomotion.params import LocomotionParams

    return LocomotionParams().with_overrides(spec.locomotion, where="locomotion")


def _simulate(row: dict[str, Any], plan: Plan, workspace: Any, spec: RunSpec) -> None:
    try:
        from prtv_bench.locomotion import simulate_plan
        from prtv_bench.locomotion.params import LocomotionParams
    except ImportError:
        return  # locomotion not available: columns stay NaN
    t0 = time.perf_counter()
    limit = spec.simulate_limit_s()

    def will() -> dict[str, Any]:
        return {**row, "locomotion_error": f"simulation hung past {limit:g} s; worker killed",
                "finished_at": _now()}

    try:
        params = LocomotionParams().with_overrides(spec.locomotion, where="locomotion")
        with _Watchdog(limit, limit + spec.kill_grace_s if spec.self_kill else None, will,
                       spec.will_path):
            result = simulate_plan(plan, params, workspace=workspace, record_every=1000)
        report = result.report()
        violations = report.get("violations") or {}
        n_viol = sum(int(v) for v in violations.values()) if isinstance(violations, dict) \
            else int(violations)
        loco_time = float(report.get("locomotion_time_s", math.nan))
        path = float(row.get("path_length_m") or math.nan)
        row.update(locomotion_feasible=bool(report.get("feasible")),
                   locomotion_time_s=loco_time,
                   locomotion_violations=n_viol,
                   locomotion_landings=int(report.get("landings", 0)),
                   locomotion_violated=";".join(f"{k}:{int(v)}" for k, v in
                                                violations.items() if v),
                   locomotion_member_travel_m=float(report.get("member_travel_m", math.nan)),
                   locomotion_time_per_m=loco_time / path if path > 0 else math.nan)
    except HardTimeout:
        row["locomotion_error"] = f"simulation time limit ({limit:g} s)"
    except Exception as err:  # noqa: BLE001 - a failed simulation does not void the plan
        row["locomotion_error"] = _describe_error(err)[0]
    finally:
        row["simulate_time_s"] = time.perf_counter() - t0


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def execute_run(spec: RunSpec) -> dict[str, Any]:
    """Run one planner run and return its row. Never raises for a failing run."""
    t_wall = time.perf_counter()
    row = spec.base_row()
    plan: Plan | None = None
    workspace = None
    files: dict[str, bytes] = {}
    t0 = time.perf_counter()

    def will() -> dict[str, Any]:
        return {**row, "status": TIMEOUT, "success": False,
                "plan_time_s": time.perf_counter() - t0,
                "reason": f"planner stuck past its limit; worker killed after "
                          f"{spec.time_limit_s + spec.kill_grace_s:g} s",
                "wall_time_s": time.perf_counter() - t_wall, "finished_at": _now()}

    try:
        load_plugins(spec.plugins)
        workspace = _workspace(spec)
        rng = spec.rng()
        from prtv_bench.planners import run_planner

        locomotion = _locomotion_params(spec)
        if getattr(spec.params, "executable_steps", False):
            # derived once per process (instant for the default robot; a minute or two for
            # other limits) before the planner's clock starts: it is not planning time
            from prtv_bench.locomotion.step_limits import step_limits

            step_limits(locomotion, spec.params.distortion_margin_ratio,
                        spec.params.max_inward_distortion_ratio)
        t0 = time.perf_counter()
        with _Watchdog(spec.time_limit_s + HARD_GRACE_S,
                       spec.time_limit_s + spec.kill_grace_s if spec.self_kill else None,
                       will, spec.will_path):
            plan = run_planner(workspace, spec.planner_base, spec.params, rng,
                               seed=spec.seed, time_limit_s=spec.time_limit_s,
                               ompl_params=spec.ompl_params, locomotion=locomotion)
    except HardTimeout:
        row.update(status=TIMEOUT, success=False, plan_time_s=time.perf_counter() - t0,
                   reason="hard time limit: the planner did not stop at its deadline")
    except Exception as err:  # noqa: BLE001 - one failing run must not stop the batch
        row["error"], where = _describe_error(err)
        row.update(status=ERROR, success=False, reason=f"exception at {where}" if where
                   else "exception")
    else:
        _fill_from_plan(row, plan)
        if row["status"] == SOLVED and row["plan_time_s"] > spec.time_limit_s:
            row.update(status=TIMEOUT, success=False,
                       reason=f"solved after the time limit ({row['plan_time_s']:.2f} s)")
        # a disk-robot (OMPL) plan has waypoints, no support polygons: nothing to roll
        if row["success"] and spec.simulate and plan.polygons:
            _simulate(row, plan, workspace, spec)
        if row["success"] and spec.plan_path:
            rel = str(Path(PLANS_DIR) / Path(spec.plan_path).name)
            try:
                if spec.return_files:
                    files[rel] = (json.dumps(plan.to_dict(), indent=1) + "\n").encode()
                else:
                    from prtv_bench.plan import write_plan

                    write_plan(plan, spec.plan_path)
                row["plan_file"] = rel
            except Exception as err:  # noqa: BLE001
                row["error"] = "could not save the plan: " + _describe_error(err)[0]
    if spec.figure_path and plan is not None and workspace is not None:
        try:
            if spec.return_files:
                files[str(Path(FIGURES_DIR) / Path(spec.figure_path).name)] = \
                    _plan_png(plan, workspace)
            else:
                _draw_plan(plan, workspace, spec.figure_path)
        except Exception as err:  # noqa: BLE001 - a picture never fails a run
            log.warning("could not draw %s: %s", spec.figure_path, err)
    row["wall_time_s"] = time.perf_counter() - t_wall
    row["finished_at"] = _now()
    if files:
        row[FILES_KEY] = files
    return row


def _draw_plan(plan: Plan, workspace: Any, path: str) -> None:
    from prtv_bench.plots.results import plan_picture, save_figure

    save_figure(plan_picture(plan, workspace), path)


def _plan_png(plan: Plan, workspace: Any) -> bytes:
    """The picture of :func:`_draw_plan` as PNG bytes (for a worker that writes nothing)."""
    import io

    from prtv_bench.plots.results import plan_picture

    fig = plan_picture(plan, workspace)
    buf = io.BytesIO()
    try:
        fig.savefig(buf, dpi=120, format="png")
    finally:
        with contextlib.suppress(Exception):
            import matplotlib.pyplot as plt

            plt.close(fig)
    return buf.getvalue()


def write_returned_files(out_dir: str | os.PathLike[str], row: dict[str, Any]) -> None:
    """Write the files a remote worker returned in ``row`` (``FILES_KEY``, removed from the
    row) into the results folder, atomically, before the row is recorded. Only
    ``plans/*.json`` and ``figures/*.png`` are accepted; a file that cannot be written
    becomes the row's ``error`` (the plan itself stands), as in a local worker."""
    files = row.pop(FILES_KEY, None) or {}
    base = Path(out_dir).resolve()
    for rel, data in files.items():
        parts = Path(rel).parts
        ok = (len(parts) == 2 and (parts[0], Path(parts[1]).suffix) in
              ((PLANS_DIR, ".json"), (FIGURES_DIR, ".png")) and isinstance(data, bytes))
        target = (base / rel).resolve()
        if not ok or target.parent.parent != base \
                or safe_filename(parts[1], max_len=255) != parts[1]:
            log.warning("ignoring an unexpected file from a worker: %r", rel)
            continue
        try:
            from prtv_bench.fileio import atomic_write_bytes

            atomic_write_bytes(target, data)
        except OSError as err:
            if parts[0] == PLANS_DIR:
                row["plan_file"] = ""
                row["error"] = "could not save the plan: " + _describe_error(err)[0]
            else:
                log.warning("could not write %s: %s", target, err)


def _isolated_main(spec: RunSpec, conn: Any) -> None:  # pragma: no cover - child process
    _worker_init()
    row = execute_run(spec)
    conn.send(row)
    conn.close()


# =================================================================== parent side
@dataclass
class BatchResult:
    out_dir: Path
    specs: list[RunSpec]
    rows: list[dict[str, Any]]            # recorded rows in canonical order
    ran: int = 0                          # runs executed by this invocation
    skipped: int = 0                      # runs already recorded before it
    interrupted: bool = False
    stopped: str = ""                     # why the backend stopped the batch (Dask lost)
    repairs: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)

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


def _exit_description(code: int | None) -> str:
    if code is None:
        return "did not exit"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _error_row(spec: RunSpec, message: str, reason: str = "") -> dict[str, Any]:
    row = spec.base_row()
    row.update(status=ERROR, success=False, error=message, reason=reason,
               worker_pid=None, finished_at=_now())
    return row


def _read_will(spec: RunSpec) -> dict[str, Any] | None:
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
    proc = ctx.Process(target=_isolated_main, args=(spec, writer), daemon=True,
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
        row.update(status=TIMEOUT, success=False, worker_pid=None, finished_at=_now(),
                   reason=f"killed by the batch after {spec.max_duration_s():g} s")
        return row
    return _error_row(spec, f"worker process died while running this run "
                      f"({_exit_description(proc.exitcode)})", reason="worker died")


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM stops a batch like Ctrl-C (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


class _Executor:
    """The batch loop over joblib's loky pool (see the module docstring)."""

    def __init__(self, jobs: int, record: Callable[[dict[str, Any]], None],
                 progress: Progress):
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

    def _shutdown(self) -> None:
        if self._executor is not None:
            with contextlib.suppress(Exception):
                self._executor.shutdown(wait=False, kill_workers=True)
            self._executor = None

    def _pool_pass(self, queue: deque[RunSpec]) -> list[RunSpec]:
        from joblib.externals import loky
        from joblib.externals.loky.process_executor import BrokenProcessPool

        if self._executor is None:
            # timeout=None: no idle retirement inside a batch (same race as above)
            self._executor = loky.get_reusable_executor(
                max_workers=self.jobs, initializer=_worker_init, timeout=None,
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
                    self.record(_error_row(spec, "could not run in a worker: "
                                           + _describe_error(err)[0]))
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
                               finished_at=_now(),
                               reason=f"killed by the batch after {spec.max_duration_s():g} s")
                    self.record(_read_will(spec) or row)
                    inflight.pop(fut)
                for spec, _t in sorted(inflight.values(), key=lambda st: -st[0].index):
                    queue.appendleft(spec)
                return []
        if broken:
            self._shutdown()
        return sorted(suspects, key=lambda s: s.index)


def machine_info() -> dict[str, Any]:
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
               backend: dict[str, Any] | None = None) -> dict[str, Any]:
    meta: dict[str, Any] = {
        "prtv_bench_version": __version__,
        "config": config.to_dict(),
        "fingerprint": config.fingerprint(),
        "command": sys.argv,
        "jobs": jobs,
        "status": status,
        "started": started,
        "updated": _now(),
        "runs_expected": len(specs),
        "seeds": {
            "root_seed": config.root_seed,
            "scheme": "numpy.random.SeedSequence(root_seed, spawn_key=(crc32(planner), "
                      "crc32(workspace), condition+1 or 0, seed, crc32(grid point) or 0))",
            "planner_seeds": list(config.seeds),
        },
        "grid": [p.id for p in config.grid_points()] if config.sweep else [],
        "grid_parameters": config.sweep.names if config.sweep else [],
        "planners": [{"name": p.name, "label": p.label, "base": p.base}
                     for p in config.planners],
        "workspaces": [w.name for w in config.workspaces],
        "time_limit_s": config.time_limit_s,
        "backend": backend or {"name": "local"},
        "machine": machine_info(),
    }
    if result is not None:
        meta.update(runs_recorded=len(result.rows), runs_this_invocation=result.ran,
                    status_counts=result.counts(), complete=result.complete,
                    interrupted=result.interrupted, wall_time_s=result.wall_time_s,
                    repairs=result.repairs)
        if result.stopped:
            meta["stopped"] = result.stopped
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
    started = _now()
    store = ResultStore(out_dir, config.fingerprint(), config_name=config.name, force=force)
    with store:
        for note in store.repairs:
            progress.message(f"note: {note}")
        result = BatchResult(out_dir=out_dir, specs=specs, rows=[], repairs=list(store.repairs))
        atomic_write_text(out_dir / "meta.json", json.dumps(
            build_meta(config, specs, jobs=n_jobs, status="running", started=started,
                       backend=backend_info),
            indent=1, default=json_default) + "\n")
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
            with _sigterm_as_interrupt():
                if session is None:
                    _Executor(n_jobs, record, progress).run(pending)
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


__all__ = [
    "BatchResult", "FILES_KEY", "HardTimeout", "RunSpec", "TIMING_COLUMNS", "execute_run",
    "execution_order", "expand_runs", "write_returned_files",
    "make_run_id", "run_batch", "run_isolated", "safe_filename", "spawn_key_for",
]
