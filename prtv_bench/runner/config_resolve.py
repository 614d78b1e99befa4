"""Resolution of a validated run config model into the frozen :class:`RunConfig`: one
function per section (plugins, name, planners, workspaces, seeds, sweep, locomotion,
simulate, jobs, backend), each raising a :class:`~prtv_bench.errors.ConfigError` that names
its field (:mod:`.config_errors` adds the file and the line).

The sections resolve in a fixed order (plugins first: they register planners), so a config
with several problems always reports the same one first.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from prtv_bench.errors import ConfigError, WorkspaceError
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams
from prtv_bench.runner.config_backend import resolve_backend
from prtv_bench.runner.config_models import (
    CountRange,
    PlannerItem,
    RunConfigModel,
    WorkspaceItem,
)
from prtv_bench.runner.config_sweep import Sweep, resolve_sweep
from prtv_bench.runner.config_types import (
    MAX_RUNS,
    PlannerConfig,
    RunConfig,
    WorkspaceRef,
    check_grid,
    is_ompl_planner,
)
from prtv_bench.runner.plugins import load_plugins, resolve_plugins


def resolve_config(m: RunConfigModel, *, base_dir: Path, default_name: str,
                   source: str) -> RunConfig:
    """The :class:`RunConfig` of the model ``m`` of the file ``source`` (relative paths
    from ``base_dir``; the name defaults to ``default_name``)."""
    plugins = resolve_plugins(m.plugins, base_dir)
    load_plugins(plugins)
    name = _resolve_name(m.name, default_name)
    planners = _resolve_planners(m)
    workspaces = _resolve_workspaces(m, base_dir)
    seeds = _resolve_seeds(m)
    sweep = _resolve_sweep(m, workspaces, seeds, planners)
    locomotion = _resolve_locomotion(m)
    simulate = _resolve_simulate(m, planners)
    jobs = _resolve_jobs(m)
    cfg = RunConfig(
        name=name, source=source, workspaces=tuple(workspaces), planners=tuple(planners),
        seeds=tuple(seeds), root_seed=m.root_seed, time_limit_s=float(m.time_limit_s),
        jobs=jobs, out=m.out, simulate=simulate, save_plans=m.save_plans,
        locomotion=locomotion, plugins=plugins, sweep=sweep, parameters=dict(m.parameters),
        description=m.description or "", backend=resolve_backend(m.backend))
    if cfg.n_runs() > MAX_RUNS:
        raise ConfigError(f"expands to {cfg.n_runs()} runs (more than {MAX_RUNS})",
                          field="workspaces")
    return cfg


def ints(value: list[int] | CountRange) -> list[int]:
    """The integers of a list or a ``{count, start}`` range."""
    if isinstance(value, CountRange):
        return list(range(value.start, value.start + value.count))
    return list(value)


def _printable(text: str, *, field: str) -> None:
    if not text.isprintable():
        raise ConfigError(f"must be printable text (no line breaks or control "
                          f"characters), got {text!r}", field=field)


# ------------------------------------------------------------------- name
def _resolve_name(name: str | None, default_name: str) -> str:
    name = (name or default_name).strip()
    if not name:
        raise ConfigError("must not be empty", field="name")
    return name


# ------------------------------------------------------------------- planners
@dataclass(frozen=True)
class _Shared:
    """The top-level ``parameters``: raw, split into planner and OMPL names, resolved."""

    raw: dict[str, Any]
    planner_part: dict[str, Any]
    ompl_part: dict[str, Any]
    params: PlannerParams
    ompl: OmplParams

    @classmethod
    def of(cls, raw: dict[str, Any]) -> _Shared:
        planner_part, ompl_part = OmplParams.split_overrides(raw)
        params = PlannerParams().with_overrides(planner_part, where="parameters")
        ompl = OmplParams.from_mapping(ompl_part, where="parameters")
        return cls(raw, planner_part, ompl_part, params, ompl)


def _resolve_planners(m: RunConfigModel) -> list[PlannerConfig]:
    from prtv_bench.messages import more_problems
    from prtv_bench.planners import planner_names

    known = planner_names()
    shared = _Shared.of(m.parameters)
    planners: list[PlannerConfig] = []
    seen: set[str] = set()
    problems: list[ConfigError] = []
    for i, entry in enumerate(m.planners):
        where = f"planners[{i}]"
        try:    # every planner's problem is reported, not only the first one's
            item, pname, base = _planner_identity(entry, known, where=where)
            if pname in seen:
                raise ConfigError(f"duplicate planner name {pname!r}", field=f"{where}.name")
            seen.add(pname)
            planners.append(_planner_config(item, pname, base, shared, where=where))
        except ConfigError as err:
            problems.append(err)
    if problems:
        first = problems[0]
        raise ConfigError(first.reason + more_problems(
            [((p.field,) if p.field else (), p.reason) for p in problems[1:]]),
            field=first.field)
    if shared.ompl_part and not any(p.is_ompl for p in planners):
        raise ConfigError("an OMPL parameter, but no planner of this config is an ompl-* "
                          "planner", field=f"parameters.{next(iter(shared.ompl_part))}")
    labels = [p.label for p in planners]
    names = [p.name for p in planners]
    for i, p in enumerate(planners):
        if labels.count(p.label) > 1:
            raise ConfigError(f"duplicate label {p.label!r}", field=f"planners[{i}].label")
        # `check P=...` and the tables find a planner by its name or its label: one that is
        # another planner's name would make P mean two planners (pooled by check)
        if p.label != p.name and p.label in names:
            other = names.index(p.label)
            raise ConfigError(f"label {p.label!r} is the name of planners[{other}]; a label "
                              "may not name another planner", field=f"planners[{i}].label")
    return planners


def _planner_identity(entry: str | PlannerItem, known: list[str], *,
                      where: str) -> tuple[PlannerItem, str, str]:
    """(item, name, base) of planner entry ``where``, the base a known planner."""
    from prtv_bench.planners import did_you_mean

    item = PlannerItem(name=entry) if isinstance(entry, str) else entry
    pname = item.name.strip()
    if not pname:
        raise ConfigError("must not be empty", field=f"{where}.name")
    for key, text in (("name", item.name), ("label", item.label or "")):
        _printable(text, field=f"{where}.{key}")
    base = (item.base or pname).strip()
    if base not in known:
        what = "base" if item.base else "name"
        hint = "" if item.base else "; a variant needs base: (one of those)"
        raise ConfigError(f"unknown planner {base!r} (known: {', '.join(known)}){hint}"
                          + did_you_mean(base, known),
                          field=f"{where}.{what}" if not isinstance(entry, str) else where)
    return item, pname, base


def _planner_config(item: PlannerItem, pname: str, base: str, shared: _Shared, *,
                    where: str) -> PlannerConfig:
    """The planner's parameters: the shared ones, then its own (OMPL names: ompl-* only)."""
    own_planner_part, own_ompl_part = OmplParams.split_overrides(item.parameters)
    ompl: OmplParams | None = None
    if is_ompl_planner(base):
        params = shared.params.with_overrides(own_planner_part, where=f"{where}.parameters")
        ompl = shared.ompl.with_overrides(own_ompl_part, where=f"{where}.parameters")
        overrides = {**shared.raw, **item.parameters}
    else:
        if own_ompl_part:
            raise ConfigError(
                f"an OMPL parameter: only ompl-* planners take it (this one runs "
                f"{base})", field=f"{where}.parameters.{next(iter(own_ompl_part))}")
        params = shared.params.with_overrides(item.parameters, where=f"{where}.parameters")
        overrides = {**shared.planner_part, **item.parameters}
    return PlannerConfig(name=pname, base=base, label=(item.label or pname).strip() or pname,
                         overrides=overrides, params=params, ompl_params=ompl)


# ------------------------------------------------------------------- workspaces
def _resolve_workspaces(m: RunConfigModel, base_dir: Path) -> list[WorkspaceRef]:
    out: list[WorkspaceRef] = []
    names: dict[str, int] = {}
    for i, entry in enumerate(m.workspaces):
        ref = _workspace_ref(i, entry, base_dir)
        if ref.name in names:
            raise ConfigError(f"duplicate workspace name {ref.name!r} (also workspaces"
                              f"[{names[ref.name]}]); give one a name:",
                              field=f"workspaces[{i}]")
        names[ref.name] = i
        out.append(ref)
    return out


def _workspace_ref(i: int, entry: str | WorkspaceItem, base_dir: Path) -> WorkspaceRef:
    """Workspace entry ``i``, every world of it built once (a bad workspace stops the batch
    before any run). A problem of a workspace file names that file; one of an inline
    ``spec:`` is raised without a file, so that the config loader names the config file
    and the line of the field (``workspaces[i].spec...``), as for any other field."""
    from prtv_bench.workspace.loader import workspace_from_spec

    item = WorkspaceItem(path=entry) if isinstance(entry, str) else entry
    where = f"workspaces[{i}]" if isinstance(entry, str) else f"workspaces[{i}].path"
    source, data, default_name, prefix = _workspace_data(i, item, base_dir, where=where)
    try:
        generated, conditions = _workspace_conditions(i, item, data, source, prefix)
        ws = None
        for cond in conditions:
            ws = workspace_from_spec(data, source=source, condition=cond,
                                     default_name=default_name, field_prefix=prefix)
    except WorkspaceError as err:
        if item.path is not None:
            raise
        raise WorkspaceError(err.reason, field=err.field) from None
    name = (item.name or ws.name).strip()
    _printable(name, field=f"workspaces[{i}].name")
    if not name:
        raise ConfigError("must not be empty", field=f"workspaces[{i}].name")
    blob = json.dumps(data, sort_keys=True, default=str, separators=(",", ":"))
    return WorkspaceRef(name=name, source=source, data=dict(data), generated=generated,
                        conditions=conditions,
                        digest=hashlib.sha256(blob.encode()).hexdigest())


def _workspace_data(i: int, item: WorkspaceItem, base_dir: Path, *,
                    where: str) -> tuple[str, Any, str, str]:
    """(source, parsed data, default name, field prefix of its errors) of a file or an
    inline workspace."""
    from prtv_bench.workspace.loader import read_yaml

    if (item.path is None) == (item.spec is None):
        raise ConfigError("needs exactly one of path (a file) or spec (inline)",
                          field=f"workspaces[{i}]")
    if item.path is None:
        return "<inline>", item.spec, f"workspace{i}", f"workspaces[{i}].spec"
    file = Path(os.path.normpath(base_dir / item.path))
    if not file.is_file():
        raise ConfigError(f"workspace file not found: {file}", field=where)
    return str(file), read_yaml(file), file.stem, ""


def _workspace_conditions(i: int, item: WorkspaceItem, data: Any, source: str,
                          prefix: str) -> tuple[bool, tuple[int | None, ...]]:
    """(generated, conditions): the generator seeds of a generated workspace (default 0),
    ``(None,)`` for an explicit one."""
    from prtv_bench.workspace.loader import workspace_conditions_required

    generated = (workspace_conditions_required(data, source=source, field_prefix=prefix)
                 if isinstance(data, Mapping) else False)
    if item.conditions is not None and not generated:
        raise ConfigError("conditions are only for generated workspaces (with "
                          "generate:); this one is always the same world",
                          field=f"workspaces[{i}].conditions")
    if not generated:
        return generated, (None,)
    conditions = tuple(ints(item.conditions)) if item.conditions is not None else (0,)
    if len(set(conditions)) != len(conditions):
        raise ConfigError("duplicate conditions", field=f"workspaces[{i}].conditions")
    return generated, conditions


# ------------------------------------------------------------------- seeds, sweep
def _resolve_seeds(m: RunConfigModel) -> list[int]:
    seeds = ints(m.seeds)
    if not seeds:                   # a batch of no runs would "pass" and write empty tables
        raise ConfigError("needs at least one seed", field="seeds")
    if len(set(seeds)) != len(seeds):
        raise ConfigError("duplicate seeds", field="seeds")
    return seeds


def _resolve_sweep(m: RunConfigModel, workspaces: list[WorkspaceRef], seeds: list[int],
                   planners: list[PlannerConfig]) -> Sweep | None:
    if not m.sweep:
        return None
    sweep = resolve_sweep(m.sweep.grid, where="sweep.grid")
    per_ws = sum(len(w.conditions) for w in workspaces)
    n_runs = per_ws * len(seeds) * len(planners) * sweep.size
    if n_runs > MAX_RUNS:   # before check_grid walks every point
        raise ConfigError(f"expands to {n_runs} runs (more than {MAX_RUNS})",
                          field="sweep.grid")
    check_grid(planners, sweep, where="sweep.grid")
    return sweep


# ------------------------------------------------------------------- locomotion, simulate, jobs
def _resolve_locomotion(m: RunConfigModel) -> dict[str, Any]:
    locomotion = dict(m.locomotion)
    if locomotion:
        from prtv_bench.locomotion.params import LocomotionParams

        LocomotionParams().with_overrides(locomotion, where="locomotion")
    return locomotion


def _resolve_simulate(m: RunConfigModel,
                      planners: list[PlannerConfig]) -> bool | tuple[str, ...]:
    if isinstance(m.simulate, bool):
        return m.simulate
    simulate = tuple(m.simulate)
    by_name = {p.name: p for p in planners}
    for j, pname in enumerate(simulate):
        if pname not in by_name:
            raise ConfigError(f"not a planner of this config: {pname!r} (planners: "
                              f"{', '.join(p.name for p in planners)})",
                              field=f"simulate[{j}]")
        if by_name[pname].is_ompl:
            raise ConfigError(f"{pname!r} plans a disk robot (waypoints, no support "
                              "polygons): there is no truss locomotion to simulate",
                              field=f"simulate[{j}]")
    return simulate


#: the most worker processes (or, on dask, runs in flight) a config may ask for: each local
#: worker is a Python process of 60-260 MiB, and `jobs: 100000000` once spawned processes
#: until the machine choked
MAX_JOBS = 1024


def _resolve_jobs(m: RunConfigModel) -> int | None:
    jobs = None if m.jobs == "auto" else m.jobs
    if jobs is not None and jobs < 1:
        raise ConfigError(f"must be a positive integer or 'auto', got {jobs}", field="jobs")
    check_jobs_cap(jobs, "jobs")
    return jobs


def check_jobs_cap(jobs: int | None, field: str) -> None:
    """ConfigError naming ``field`` when ``jobs`` is above :data:`MAX_JOBS`."""
    if jobs is not None and int(jobs) > MAX_JOBS:
        raise ConfigError(f"must be at most {MAX_JOBS}, got {jobs} (worker processes, or runs "
                          "in flight on a dask cluster)", field=field)
