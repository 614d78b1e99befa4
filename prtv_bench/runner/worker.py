"""What runs inside a worker process (worker side): :func:`execute_run`, the very function
that the local loky workers, the isolated fresh processes and the Dask workers all run, and
the set-up of a local worker process (:func:`worker_init`).

Rows
    :func:`execute_run` fills the run's :meth:`~prtv_bench.runner.runs.RunSpec.base_row`
    and never raises for a failing run: an exception in a run is a row with ``status:
    error`` and the message (:func:`describe_error`), and the batch goes on.

Files
    A local worker writes the run's plan file itself. A remote (Dask) worker writes
    nothing: the plan file comes back inside the row (:data:`FILES_KEY`) and the parent
    writes it with :func:`write_returned_files` before it records the row (so workers need
    no access to the results folder). Workers draw nothing: the results folder's pictures
    are drawn afterwards from the saved plan files (:mod:`prtv_bench.study`).

OMPL peers
    Runs of an ``ompl-*`` planner carry their :class:`~prtv_bench.peers.ompl.OmplParams`
    (``RunSpec.ompl_params``, passed to ``run_planner(..., ompl_params=)``); their rows add
    ``param_disk_radius_m`` and ``param_ompl_*`` (from the plan's ``parameters``), use the
    disk path's ``path_length_m``, and are never simulated (no support polygons).

Signals
    Workers ignore SIGINT themselves (the parent kills them on Ctrl-C), so a run is never
    recorded as an error because the user pressed Ctrl-C, and they exit as soon as the
    parent is gone.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import signal
import threading
import time
import traceback
from pathlib import Path
from typing import Any

from prtv_bench.plan import ERROR, SOLVED, TIMEOUT, Plan
from prtv_bench.results.layout import record_problem
from prtv_bench.results.store import PLANS_DIR, safe_filename
from prtv_bench.runner.plugins import load_plugins
from prtv_bench.runner.runs import HARD_GRACE_S, RunSpec, utc_now
from prtv_bench.runner.watchdog import HardTimeout, Watchdog

log = logging.getLogger(__name__)

MAX_ERROR_CHARS = 1000

#: Key of a row returned by a worker that must not write files itself (Dask): relative
#: path in the results folder -> bytes, written by the parent before it records the row.
FILES_KEY = "_files"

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


def _watch_parent(ppid: int) -> None:  # pragma: no cover - runs in workers
    while True:
        time.sleep(0.5)
        if os.getppid() != ppid:
            os._exit(70)


def worker_init() -> None:
    """Workers leave Ctrl-C to the parent (which then kills them), and exit as soon as the
    parent is gone (a batch killed with SIGKILL leaves no orphan still planning)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(ValueError, OSError):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True,
                     name="prtv-bench parent watch").start()


def describe_error(err: BaseException) -> tuple[str, str]:
    """One line for ``err`` (at most :data:`MAX_ERROR_CHARS`), and ``file:line`` where it
    was raised."""
    text = " ".join(f"{type(err).__name__}: {err}".split())
    if len(text) > MAX_ERROR_CHARS:
        text = text[: MAX_ERROR_CHARS - 3] + "..."
    frames = traceback.extract_tb(err.__traceback__)
    where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else ""
    return text, where


def _fill_from_plan(row: dict[str, Any], plan: Plan) -> None:
    lengths = plan.nominal_lengths
    row.update(
        status=plan.status, success=plan.success,     # decided by run_planner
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
    from prtv_bench.locomotion import simulate_plan
    from prtv_bench.locomotion.params import LocomotionParams

    t0 = time.perf_counter()
    limit = spec.simulate_limit_s()

    def will() -> dict[str, Any]:
        return {**row, "locomotion_error": f"simulation hung past {limit:g} s; worker killed",
                "finished_at": utc_now()}

    try:
        params = LocomotionParams().with_overrides(spec.locomotion, where="locomotion")
        with Watchdog(limit, limit + spec.kill_grace_s if spec.self_kill else None, will,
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
        row["locomotion_error"] = describe_error(err)[0]
    finally:
        row["simulate_time_s"] = time.perf_counter() - t0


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
                "wall_time_s": time.perf_counter() - t_wall, "finished_at": utc_now()}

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
        with Watchdog(spec.time_limit_s + HARD_GRACE_S,
                      spec.time_limit_s + spec.kill_grace_s if spec.self_kill else None,
                      will, spec.will_path):
            plan = run_planner(workspace, spec.planner_base, spec.params, rng,
                               seed=spec.seed, time_limit_s=spec.time_limit_s,
                               ompl_params=spec.ompl_params, locomotion=locomotion)
    except HardTimeout:
        row.update(status=TIMEOUT, success=False, plan_time_s=time.perf_counter() - t0,
                   reason="hard time limit: the planner did not stop at its deadline")
    except Exception as err:  # noqa: BLE001 - one failing run must not stop the batch
        row["error"], where = describe_error(err)
        row.update(status=ERROR, success=False, reason=f"exception at {where}" if where
                   else "exception")
    else:
        _fill_from_plan(row, plan)
        problem = record_problem(row)
        if problem is not None:
            # a plugin's plan that no record can hold (a status outside the four, a count
            # below zero): recorded as the run's error, not as it is (the reader would
            # discard the line and run the run again on every resume)
            row = {**spec.base_row(), "status": ERROR, "success": False,
                   "plan_time_s": time.perf_counter() - t0,
                   "error": f"the planner returned a result no record can hold: {problem}",
                   "reason": "invalid planner result"}     # not solved: not rolled or saved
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
                row["error"] = "could not save the plan: " + describe_error(err)[0]
    row["wall_time_s"] = time.perf_counter() - t_wall
    row["finished_at"] = utc_now()
    if files:
        row[FILES_KEY] = files
    return row


def write_returned_files(out_dir: str | os.PathLike[str], row: dict[str, Any]) -> None:
    """Write the files a remote worker returned in ``row`` (``FILES_KEY``, removed from the
    row) into the results folder, atomically, before the row is recorded. Only
    ``plans/*.json`` is accepted; a plan file that cannot be written becomes the row's
    ``error`` (the run itself stands), as in a local worker."""
    files = row.pop(FILES_KEY, None) or {}
    base = Path(out_dir).resolve()
    for rel, data in files.items():
        parts = Path(rel).parts
        ok = (len(parts) == 2 and parts[0] == PLANS_DIR and Path(parts[1]).suffix == ".json"
              and isinstance(data, bytes))
        target = (base / rel).resolve()
        if not ok or target.parent.parent != base \
                or safe_filename(parts[1], max_len=255) != parts[1]:
            log.warning("ignoring an unexpected file from a worker: %r", rel)
            continue
        try:
            from prtv_bench.fileio import atomic_write_bytes

            atomic_write_bytes(target, data)
        except OSError as err:
            row["plan_file"] = ""
            row["error"] = "could not save the plan: " + describe_error(err)[0]


def isolated_main(spec: RunSpec, conn: Any) -> None:  # pragma: no cover - child process
    """The target of the fresh process of one run (:func:`.pool.run_isolated`): the row goes
    back through ``conn``."""
    worker_init()
    row = execute_run(spec)
    conn.send(row)
    conn.close()


__all__ = ["FILES_KEY", "MAX_ERROR_CHARS", "describe_error", "execute_run", "isolated_main",
           "worker_init", "write_returned_files"]
