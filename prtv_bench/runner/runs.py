"""Runs: what one run is, how a config expands into runs, and a run's time budget
(parent side; a :class:`RunSpec` travels to the worker, pickled).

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

Rows
    :meth:`RunSpec.base_row` is the row of a run before it ran (every column, status
    ``error``); the worker fills it in (:mod:`.worker`), and :func:`error_row` is the row the
    parent records for a run that returned none.

Time budget
    The grace constants of the three time-limit layers (:mod:`.watchdog` enforces them):
    :data:`HARD_GRACE_S`, :data:`KILL_GRACE_S` (``PRTV_BENCH_KILL_GRACE_S``) and
    :data:`PARENT_GRACE_S`, whose sum with the limits is :meth:`RunSpec.max_duration_s`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from prtv_bench.params import PlannerParams
from prtv_bench.plan import ERROR
from prtv_bench.results.store import (
    PLANS_DIR,
    STATE_DIR,
    path_inside,
    safe_filename,
)
from prtv_bench.runner.config import NO_GRID, RunConfig
from prtv_bench.seeding import spawn_key_for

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

#: the row column holding :func:`run_identity` (what decides the run's result)
IDENTITY_KEY = "run_identity"

#: Row columns that measure time or machine and legitimately differ between two executions.
TIMING_COLUMNS = ("plan_time_s", "wall_time_s", "simulate_time_s", "worker_pid",
                  "finished_at")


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
    will_path: str | None = None
    kill_grace_s: float = KILL_GRACE_S
    # (fields below were added later: class-level defaults, so that a spec pickled by an
    # older parent still unpickles)
    ompl_params: Any = None            # OmplParams of an ompl-* run, else None
    self_kill: bool = True             # time-limit layer 3 in the worker (local backend)
    return_files: bool = False         # plan file returned in the row (Dask)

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
            IDENTITY_KEY: run_identity(self),
        }
        for name, value in self.params.to_dict().items():
            row[f"param_{name}"] = value
        if self.ompl_params is not None:
            row.update(_ompl_columns(self))
        return row


def _digest(value: Any) -> str:
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def run_identity(spec: RunSpec) -> str:
    """``"p:… w:… s:… r:…"``: the digests of what decides the run's result
    (:mod:`prtv_bench.runner.triage` says what each part holds and what it leaves out)."""
    ompl = spec.ompl_params.to_dict() if spec.ompl_params is not None else None
    parts = {
        "p": _digest([spec.planner_base, spec.params.to_dict(), ompl]),
        "w": _digest([spec.workspace_digest, spec.condition]),
        "s": _digest([spec.entropy, list(spec.spawn_key), spec.seed, list(spec.grid)]),
        "r": _digest([spec.simulate, spec.locomotion if spec.simulate else None]),
    }
    return " ".join(f"{k}:{v}" for k, v in parts.items())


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


def utc_now() -> str:
    """The time stamp of a row's ``finished_at`` and of ``meta.json`` (UTC, ms)."""
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def error_row(spec: RunSpec, message: str, reason: str = "") -> dict[str, Any]:
    """The ``error`` row the parent records for a run that returned no row of its own."""
    row = spec.base_row()
    row.update(status=ERROR, success=False, error=message, reason=reason,
               worker_pid=None, finished_at=utc_now())
    return row


def make_run_id(planner: str, workspace: str, condition: int | None, seed: int,
                grid_point: str) -> str:
    cond = "-" if condition is None else str(condition)
    rid = f"{planner}|{workspace}|c{cond}|s{seed}"
    return f"{rid}|{grid_point}" if grid_point else rid


def _kill_grace() -> float:
    raw = os.environ.get(KILL_GRACE_ENV)
    try:
        value = float(raw) if raw else KILL_GRACE_S
    except ValueError:
        value = KILL_GRACE_S
    return value if math.isfinite(value) and value > HARD_GRACE_S else KILL_GRACE_S


def expand_runs(config: RunConfig, out_dir: str | os.PathLike[str] | None = None, *,
                remote: bool = False) -> list[RunSpec]:
    """Every run of ``config`` in canonical order. With ``out_dir`` the specs carry where
    to save plan files and watchdog records (all sanitised).
    ``remote`` (Dask): workers return files instead of writing them, and do not kill
    their own process (no watchdog records)."""
    out = Path(out_dir) if out_dir is not None else None
    kill_grace = _kill_grace()
    specs: list[RunSpec] = []
    for point in config.grid_points():
        for ws in config.workspaces:
            for planner in config.planners:
                params, ompl_params = planner.run_params(point.overrides, where="sweep.grid") \
                    if point is not NO_GRID else (planner.params, planner.ompl_params)
                for condition in ws.conditions:
                    for seed in config.seeds:
                        rid = make_run_id(planner.name, ws.name, condition, seed, point.id)
                        plan_path = will_path = None
                        if out is not None:
                            if config.save_plans:
                                plan_path = str(path_inside(out, PLANS_DIR, name=rid,
                                                            suffix=".json"))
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
                            plan_path=plan_path,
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


__all__ = [
    "HARD_GRACE_S", "KILL_GRACE_ENV", "KILL_GRACE_S", "PARENT_GRACE_S",
    "IDENTITY_KEY", "SIMULATE_TIME_LIMIT_S", "TIMING_COLUMNS", "RunSpec", "error_row",
    "execution_order", "expand_runs", "make_run_id", "run_identity", "utc_now",
]
