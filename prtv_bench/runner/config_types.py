"""The resolved run config: the frozen :class:`RunConfig` and its parts
(:class:`WorkspaceRef`, :class:`PlannerConfig`; the sweep's in :mod:`.config_sweep`, the
backend's in :mod:`.config_backend`), what is derived from it (runs, jobs, the results
folder, the fingerprint) and the command-line overrides of a resolved config.

Nothing here reads YAML; :mod:`.config_resolve` builds these from the models.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams
from prtv_bench.runner.config_backend import Backend, override_backend
from prtv_bench.runner.config_models import DEFAULT_TIME_LIMIT_S
from prtv_bench.runner.config_sweep import NO_GRID, GridPoint, Sweep, resolve_sweep

MAX_RUNS = 1_000_000


@dataclass(frozen=True)
class WorkspaceRef:
    """A validated workspace of the config. ``data`` is the parsed file (shipped to the
    workers, which build the :class:`~prtv_bench.workspace.Workspace` themselves)."""

    name: str
    source: str
    data: dict[str, Any]
    generated: bool
    conditions: tuple[int | None, ...]
    digest: str

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "source": self.source, "generated": self.generated,
                "conditions": list(self.conditions), "sha256": self.digest}


def is_ompl_planner(base: str) -> bool:
    """Whether the planner ``base`` is an OMPL peer (a disk robot, :mod:`prtv_bench.peers`)."""
    from prtv_bench.planners import takes_ompl_params

    return takes_ompl_params(base)


@dataclass(frozen=True)
class PlannerConfig:
    name: str
    base: str
    label: str
    overrides: dict[str, Any]
    params: PlannerParams
    ompl_params: OmplParams | None = None   # set for (and only for) the ompl-* peers

    @property
    def is_ompl(self) -> bool:
        return is_ompl_planner(self.base)

    def to_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "base": self.base, "label": self.label,
               "overrides": self.overrides, "parameters": self.params.to_dict()}
        if self.ompl_params is not None:  # only OMPL planners: truss fingerprints unchanged
            out["ompl_parameters"] = self.ompl_params.to_dict()
        return out

    def run_params(self, overrides: Mapping[str, Any], *,
                   where: str) -> tuple[PlannerParams, OmplParams | None]:
        """This planner's (PlannerParams, OmplParams) with a grid point's ``overrides``
        applied; a truss planner ignores the OMPL names of a grid point."""
        planner_part, ompl_part = OmplParams.split_overrides(overrides)
        params = self.params.with_overrides(planner_part, where=where) if planner_part \
            else self.params
        ompl = self.ompl_params
        if ompl is not None and ompl_part:
            ompl = ompl.with_overrides(ompl_part, where=where)
        return params, ompl


@dataclass(frozen=True)
class RunConfig:
    """A validated, resolved run config."""

    name: str
    source: str
    workspaces: tuple[WorkspaceRef, ...]
    planners: tuple[PlannerConfig, ...]
    seeds: tuple[int, ...]
    root_seed: int = 0
    time_limit_s: float = DEFAULT_TIME_LIMIT_S
    jobs: int | None = None            # None: all cores
    out: str | None = None
    simulate: bool | tuple[str, ...] = True
    save_plans: bool = True
    locomotion: dict[str, Any] = field(default_factory=dict)
    plugins: tuple[str, ...] = ()
    sweep: Sweep | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    backend: Backend = field(default_factory=Backend)

    # ---------------------------------------------------------------- derived
    def grid_points(self) -> list[GridPoint]:
        return self.sweep.points() if self.sweep else [NO_GRID]

    def planner(self, name: str) -> PlannerConfig:
        return next(p for p in self.planners if p.name == name)

    def n_runs(self) -> int:
        per_ws = sum(len(w.conditions) for w in self.workspaces)
        points = self.sweep.size if self.sweep else 1
        return per_ws * len(self.seeds) * len(self.planners) * points

    def simulates(self, planner: str) -> bool:
        """Whether the plans of ``planner`` are simulated (never an OMPL peer's: a disk
        robot's plan has no support polygons)."""
        p = next((p for p in self.planners if p.name == planner), None)
        if p is not None and p.is_ompl:
            return False
        return planner in self.simulate if isinstance(self.simulate, tuple) \
            else bool(self.simulate)

    def resolved_jobs(self) -> int:
        """``jobs``, or for ``auto`` the CPUs this process may use (affinity, containers).
        (On the dask backend ``auto`` means the cluster's worker threads instead.)"""
        if self.jobs:
            return self.jobs
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except (AttributeError, OSError):  # pragma: no cover - not Linux
            return max(1, os.cpu_count() or 1)

    def out_dir(self) -> Path:
        return Path(self.out) if self.out else Path("results") / _safe_stem(self.name)

    def with_overrides(self, *, time_limit_s: float | None = None, jobs: int | None = None,
                       out: str | os.PathLike[str] | None = None,
                       grid: Mapping[str, list[Any]] | None = None,
                       backend: str | None = None,
                       scheduler: str | None = None,
                       parameters: Mapping[str, Any] | None = None) -> RunConfig:
        """The config with command-line values applied (validated like the file's).

        ``scheduler`` alone selects the dask backend; ``backend='local'`` with a
        ``scheduler`` is a contradiction (ConfigError). ``parameters`` (``run --set``):
        ``NAME`` sets a planner parameter of every planner (an OMPL parameter of every
        OMPL peer), ``locomotion.NAME`` a limit or gait setting of the robot; each is
        checked like the file's, and names a field ``--set NAME`` in errors."""
        changes: dict[str, Any] = {}
        if parameters:
            changes.update(self._set_parameters(parameters))
        if backend is not None or scheduler is not None:
            changes["backend"] = override_backend(self.backend, backend, scheduler)
        if time_limit_s is not None:
            if not (isinstance(time_limit_s, (int, float)) and math.isfinite(time_limit_s)
                    and time_limit_s > 0):
                raise ConfigError(f"must be a positive number of seconds, got {time_limit_s}",
                                  field="--time-limit")
            changes["time_limit_s"] = float(time_limit_s)
        if jobs is not None:
            if jobs < 1:
                raise ConfigError(f"must be >= 1, got {jobs}", field="--jobs")
            changes["jobs"] = int(jobs)
        if out is not None:
            changes["out"] = str(out)
        if grid:
            sweep = resolve_sweep(dict(grid), where="--grid")
            per_point = sum(len(w.conditions) for w in self.workspaces) * len(self.seeds) \
                * len(self.planners)
            if per_point * sweep.size > MAX_RUNS:
                raise ConfigError(f"expands to {per_point * sweep.size} runs (more than "
                                  f"{MAX_RUNS})", field="--grid")
            check_grid(self.planners, sweep, where="--grid")
            changes["sweep"] = sweep
        return dataclasses.replace(self, **changes)

    def _set_parameters(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """The ``planners`` / ``locomotion`` / ``parameters`` of ``--set`` (see
        :meth:`with_overrides`)."""
        from prtv_bench.locomotion.params import LocomotionParams

        robot = {k.split(".", 1)[1]: v for k, v in values.items()
                 if k.startswith("locomotion.")}
        planner_part, ompl_part = OmplParams.split_overrides(
            {k: v for k, v in values.items() if not k.startswith("locomotion.")})
        changes: dict[str, Any] = {}
        if robot:
            locomotion = {**self.locomotion, **robot}
            LocomotionParams().with_overrides(locomotion, where="--set locomotion")
            changes["locomotion"] = locomotion
        if ompl_part and not any(p.is_ompl for p in self.planners):
            name = next(iter(ompl_part))
            raise ConfigError("an OMPL parameter, but no planner of this config is an "
                              "ompl-* planner", field=f"--set {name}")
        if planner_part or ompl_part:
            planners = []
            for p in self.planners:
                params = p.params.with_overrides(planner_part, where="--set") \
                    if planner_part else p.params
                ompl = p.ompl_params.with_overrides(ompl_part, where="--set") \
                    if (ompl_part and p.ompl_params is not None) else p.ompl_params
                planners.append(dataclasses.replace(
                    p, params=params, ompl_params=ompl,
                    overrides={**p.overrides, **planner_part,
                               **(ompl_part if p.ompl_params is not None else {})}))
            changes["planners"] = tuple(planners)
            changes["parameters"] = {**self.parameters, **planner_part, **ompl_part}
        return changes

    # ---------------------------------------------------------------- records
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready resolved form (for meta.json)."""
        return {
            "name": self.name, "description": self.description, "source": self.source,
            "workspaces": [w.to_dict() for w in self.workspaces],
            "planners": [p.to_dict() for p in self.planners],
            "parameters": self.parameters, "seeds": list(self.seeds),
            "root_seed": self.root_seed, "time_limit_s": self.time_limit_s,
            "jobs": self.jobs if self.jobs else "auto", "out": self.out,
            "simulate": list(self.simulate) if isinstance(self.simulate, tuple)
            else self.simulate, "save_plans": self.save_plans,
            "locomotion": self.locomotion, "plugins": list(self.plugins),
            "sweep": self.sweep.to_dict() if self.sweep else None,
            "backend": self.backend.to_dict(),
        }

    def fingerprint(self) -> str:
        """sha256 of everything that decides the runs and their results (not jobs, out,
        backend, paths or labels' order of appearance): equal fingerprints = same batch."""
        d = self.to_dict()
        for key in ("source", "jobs", "out", "description", "plugins", "backend"):
            d.pop(key)
        for w in d["workspaces"]:
            w.pop("source")
        blob = json.dumps(d, sort_keys=True, default=str, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()


def check_grid(planners: list[PlannerConfig] | tuple[PlannerConfig, ...], sweep: Sweep, *,
                where: str) -> None:
    """Every grid point of ``sweep`` applies to every planner (an OMPL grid parameter
    needs an ompl-* planner); ``where`` names the grid in errors."""
    ompl_grid = [n for n in sweep.names if n in OmplParams.names()]
    if ompl_grid and not any(p.is_ompl for p in planners):
        raise ConfigError("an OMPL parameter, but no planner of this config is an ompl-* "
                          "planner", field=f"{where}.{ompl_grid[0]}")
    # the va_* parameters are read by prt-va alone: a grid over one without it would show
    # differences that come from each grid point's own random stream, not the parameter
    va_grid = [n for n in sweep.names if n.startswith("va_")]
    if va_grid and not any(p.base == "prt-va" for p in planners):
        raise ConfigError("a prt-va parameter (only prt-va reads the va_* fields), but no "
                          "planner of this config is prt-va", field=f"{where}.{va_grid[0]}")
    for point in sweep.points():
        for p in planners:
            try:
                p.run_params(point.overrides, where=where)
            except ConfigError as err:
                raise ConfigError(f"{err.reason} (grid point {point.id}, planner {p.name})",
                                  field=err.field) from None


def _safe_stem(name: str) -> str:
    from prtv_bench.results.store import safe_filename

    return safe_filename(name)
