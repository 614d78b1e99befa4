"""Run configs (docs/formats.md §2): read, validate, resolve.

A run config is a YAML file::

    name: quick                        # optional; defaults to the file stem
    workspaces:                        # paths relative to this file
      - path: ../workspaces/ws1_random_circles.yaml
        conditions: [0, 1, 2]          # generator seeds; or {count: 20, start: 0}
      - ../workspaces/ws2_zigzag.yaml  # shorthand for {path: ...}
      - {name: open, spec: {bounds: {x: [0, 10], y: [0, 10]}, start: [1, 1], goal: [9, 9]}}
    planners:
      - prt                            # shorthand for {name: prt}
      - name: prt-v-noprune            # a variant of a paper planner
        base: prt-v
        label: prt-v (prune_narrow off)
        parameters: {prune_narrow: false}
    parameters: {}                     # overrides for every planner (PlannerParams names)
    seeds: [0, 1, 2, 3, 4]             # planner seeds per condition; or {count: 5}
    root_seed: 0                       # numpy SeedSequence entropy of every run's stream
    time_limit_s: 1200                 # per run; over it the run is a timeout
    jobs: auto                         # worker processes; auto = the usable cores
    out: results/quick                 # relative to the current directory
    simulate: true                     # locomotion of solved plans (or [prt-v, ...])
    save_plans: true                   # plans/<run>.json for every solved run
    plugins: []                        # modules / .py files registering extra planners
    backend: local                     # or {name: dask, scheduler: tcp://HOST:8786}
    sweep:                             # optional: a grid over any planner parameter
      grid: {alpha: [0.3, 0.5], mixing_factor: [0.1, 0.3]}

Validation is pydantic (``extra="forbid"``, strict types) for the structure and the
project's own ``with_overrides`` for parameter values; every problem is one
:class:`~prtv_bench.errors.ConfigError` ``FILE: FIELD: REASON (line N)``. The result is the
frozen :class:`RunConfig`; nothing downstream sees raw YAML.

Parameter precedence for one run: defaults (the paper's) < ``parameters`` < the planner's
``parameters`` < the sweep grid point.

OMPL peers (planners whose base starts with ``ompl-``)
    take the :class:`~prtv_bench.peers.ompl.OmplParams` names (``disk_radius_m``,
    ``range_m``, ``check_resolution_m``, ``simplify``, ``max_time_s``) beside the
    PlannerParams names, in their own ``parameters``, in the top-level ``parameters`` (which
    then apply to the OMPL planners only) and in a sweep grid (``disk_radius_m: [0.15,
    0.3]``; the truss planners of the config ignore an OMPL grid parameter, i.e. they run
    once per grid point unchanged). :meth:`OmplParams.split_overrides` separates the two
    kinds; each part is validated by its own ``with_overrides``. An OMPL name for a truss
    planner, or an OMPL name in a config without any ``ompl-*`` planner, is a ConfigError.
    OMPL plans (a disk robot: waypoints, no support polygons) are never simulated.

Backend (where the runs execute; see :mod:`prtv_bench.runner.batch`)
    ``backend: local`` (default: joblib's loky process pool on this machine) or
    ``backend: {name: dask, scheduler: tcp://HOST:8786, connect_timeout_s: 30}`` (an existing
    Dask distributed cluster). The command line's ``--backend`` / ``--scheduler`` override it;
    without any address the dask backend takes Dask's own ``scheduler-address`` setting
    (environment variable ``DASK_SCHEDULER_ADDRESS``). The backend is not part of the
    config's fingerprint: a batch started on one backend resumes on the other.

The embedded default (``prtv-bench run`` with no CONFIG) is ``prtv_bench/data/quick.yaml``, a
byte-for-byte copy of ``configs/quick.yaml``. The packaged ``data/`` folder mirrors the
repository root: it is read as if it lived at ``data/configs/quick.yaml``, so its
``../workspaces/...`` paths find the packaged ``data/workspaces/`` copies.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
)

from prtv_bench.errors import ConfigError, InputError
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams
from prtv_bench.runner.plugins import load_plugins, resolve_plugins
from prtv_bench.workspace.schema import describe_common_error, show

PACKAGED_CONFIG = "quick.yaml"
DEFAULT_TIME_LIMIT_S = 1200.0
MAX_RUNS = 1_000_000
_TAGS = {"shorthand", "mapping", "list", "range"}
BACKENDS = ("local", "dask")
DEFAULT_CONNECT_TIMEOUT_S = 30.0


# =================================================================== pydantic models
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


NonNegInt = Annotated[int, Field(ge=0, le=2**63 - 1)]


class CountRange(_Strict):
    """``count`` consecutive integers from ``start``: ``{count: 20}`` is 0..19."""

    count: int = Field(ge=1, le=100_000, description="How many.")
    start: NonNegInt = Field(0, description="The first one.")


def _list_or_range(v: Any) -> str:
    return "range" if isinstance(v, Mapping) else "list"


IntsOrRange = Annotated[
    Annotated[list[NonNegInt], Tag("list")] | Annotated[CountRange, Tag("range")],
    Discriminator(_list_or_range),
]


def _str_or_mapping(v: Any) -> str:
    return "shorthand" if isinstance(v, str) else "mapping"


class WorkspaceItem(_Strict):
    """One workspace: a file (``path``) or an inline mapping (``spec``) of docs/formats.md §1."""

    path: str | None = Field(None, description="Workspace file, relative to the config file.")
    spec: dict[str, Any] | None = Field(
        None, description="The workspace itself (docs/formats.md §1 form), instead of a path.")
    name: str | None = Field(None, description="Name in results (default: the workspace's).")
    conditions: IntsOrRange | None = Field(
        None, description="Generator seeds of a generated workspace: a list, or "
        "{count: N, start: S}. Default [0]. Not allowed for an explicit workspace.")


WorkspaceEntry = Annotated[
    Annotated[str, Tag("shorthand")] | Annotated[WorkspaceItem, Tag("mapping")],
    Discriminator(_str_or_mapping),
]


class PlannerItem(_Strict):
    """One planner row of the tables: a paper planner or a variant of one."""

    name: str = Field(description="Identifier in results (planner column, run ids).")
    base: str | None = Field(
        None, description="The planner that runs (prt, prt-stopover, prt-v or a plugin's); "
        "default: name.")
    label: str | None = Field(None, description="Shown in tables and figures; default: name.")
    parameters: dict[str, Any] = Field(default_factory=dict,
                                       description="Planner parameter overrides.")


PlannerEntry = Annotated[
    Annotated[str, Tag("shorthand")] | Annotated[PlannerItem, Tag("mapping")],
    Discriminator(_str_or_mapping),
]


class SweepModel(_Strict):
    """A grid of planner parameter values; every combination is one grid point."""

    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(
        min_length=1, description="Parameter name -> list of values (Cartesian product).")


class BackendModel(_Strict):
    """Where the runs execute: this machine's process pool, or a Dask cluster."""

    name: Literal["local", "dask"] = Field(
        "local", description="local: joblib's loky process pool on this machine (jobs "
        "workers); dask: an existing Dask distributed cluster (needs the 'dask' extra).")
    scheduler: str | None = Field(
        None, description="dask: address of the cluster's scheduler, e.g. "
        "tcp://10.0.0.5:8786 (default: --scheduler, else DASK_SCHEDULER_ADDRESS).")
    connect_timeout_s: float = Field(
        DEFAULT_CONNECT_TIMEOUT_S, gt=0, allow_inf_nan=False,
        description="dask: how long to try to reach the scheduler before giving up.")


BackendEntry = Annotated[
    Annotated[Literal["local", "dask"], Tag("shorthand")]
    | Annotated[BackendModel, Tag("mapping")],
    Discriminator(_str_or_mapping),
]


class RunConfigModel(_Strict):
    """A prtv-bench run config (docs/formats.md §2)."""

    name: str | None = Field(None, description="Config name (default: the file stem).")
    description: str | None = Field(None, description="Free text, kept in meta.json.")
    workspaces: list[WorkspaceEntry] = Field(min_length=1)
    planners: list[PlannerEntry] = Field(min_length=1)
    parameters: dict[str, Any] = Field(
        default_factory=dict, description="Planner parameter overrides for every planner.")
    seeds: IntsOrRange = Field(default_factory=lambda: [0],
                               description="Planner seeds per condition.")
    root_seed: NonNegInt = Field(
        0, description="Entropy of numpy SeedSequence; each run's stream is derived from it "
        "and the run's identity.")
    time_limit_s: float = Field(DEFAULT_TIME_LIMIT_S, gt=0, allow_inf_nan=False,
                                description="Per-run limit in seconds (paper: 1200).")
    jobs: int | Literal["auto"] = Field("auto", description="Worker processes (auto: all "
                                        "cores); on the dask backend the runs in flight at "
                                        "most (auto: all the cluster's worker threads).")
    out: str | None = Field(None, description="Results folder, relative to the current "
                            "directory (default results/<name>).")
    simulate: bool | list[str] = Field(
        True, description="Simulate the locomotion of solved plans: true, false, or the "
        "names of the planners whose plans to simulate.")
    save_plans: bool = Field(True, description="Write plans/<run>.json for solved runs.")
    locomotion: dict[str, Any] = Field(default_factory=dict,
                                       description="Locomotion parameter overrides.")
    plugins: list[str] = Field(default_factory=list,
                               description="Modules or .py files registering extra planners.")
    backend: BackendEntry = Field(
        "local", description="Where the runs execute: local (default) or dask, or "
        "{name: dask, scheduler: tcp://HOST:8786}. Not part of the config's fingerprint.")
    sweep: SweepModel | None = None


# =================================================================== resolved form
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
class Backend:
    """Where a batch's runs execute (``backend:`` of the config, ``--backend``)."""

    name: str = "local"
    scheduler: str | None = None           # dask: the scheduler's address
    connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "scheduler": self.scheduler,
                "connect_timeout_s": self.connect_timeout_s}

    def describe(self) -> str:
        if self.name == "dask":
            return f"dask scheduler {self.scheduler or '(DASK_SCHEDULER_ADDRESS)'}"
        return self.name


@dataclass(frozen=True)
class GridPoint:
    """One point of a sweep; ``id`` is stable (``alpha=0.3,mixing_factor=0.1``)."""

    id: str = ""
    values: tuple[tuple[str, Any], ...] = ()

    @property
    def overrides(self) -> dict[str, Any]:
        return dict(self.values)


NO_GRID = GridPoint()


@dataclass(frozen=True)
class Sweep:
    grid: tuple[tuple[str, tuple[Any, ...]], ...]

    @property
    def names(self) -> list[str]:
        return [k for k, _ in self.grid]

    @property
    def size(self) -> int:
        """Number of grid points, without building them."""
        return math.prod(len(vals) for _, vals in self.grid)

    def points(self) -> list[GridPoint]:
        names = self.names
        out = []
        for combo in itertools.product(*(vals for _, vals in self.grid)):
            values = tuple(zip(names, combo, strict=True))
            out.append(GridPoint(grid_point_id(values), values))
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"grid": {k: [_jsonable(v) for v in vals] for k, vals in self.grid}}


def grid_point_id(values: tuple[tuple[str, Any], ...]) -> str:
    return ",".join(f"{k}={json.dumps(_jsonable(v), separators=(',', ':'))}"
                    for k, v in values)


def _jsonable(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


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
                       scheduler: str | None = None) -> RunConfig:
        """The config with command-line values applied (validated like the file's).

        ``scheduler`` alone selects the dask backend; ``backend='local'`` with a
        ``scheduler`` is a contradiction (ConfigError)."""
        changes: dict[str, Any] = {}
        if backend is not None or scheduler is not None:
            changes["backend"] = _override_backend(self.backend, backend, scheduler)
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
            sweep = _resolve_sweep(dict(grid), where="--grid")
            per_point = sum(len(w.conditions) for w in self.workspaces) * len(self.seeds) \
                * len(self.planners)
            if per_point * sweep.size > MAX_RUNS:
                raise ConfigError(f"expands to {per_point * sweep.size} runs (more than "
                                  f"{MAX_RUNS})", field="--grid")
            _check_grid(self.planners, sweep, where="--grid")
            changes["sweep"] = sweep
        return dataclasses.replace(self, **changes)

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


def _check_scheduler(address: str, *, where: str) -> str:
    address = address.strip()
    if not address or not address.isprintable() or any(c.isspace() for c in address):
        raise ConfigError(f"must be a scheduler address such as tcp://HOST:8786, got "
                          f"{address!r}", field=where)
    return address


def _override_backend(current: Backend, name: str | None, scheduler: str | None) -> Backend:
    if name is not None and name not in BACKENDS:
        raise ConfigError(f"must be one of {', '.join(BACKENDS)}, got {name!r}",
                          field="--backend")
    if name is None:
        name = "dask" if scheduler is not None else current.name
    if name == "local":
        if scheduler is not None:
            raise ConfigError("--scheduler is only for --backend dask", field="--scheduler")
        return Backend("local")
    address = current.scheduler if current.name == "dask" else None
    if scheduler is not None:
        address = _check_scheduler(scheduler, where="--scheduler")
    return Backend("dask", address, current.connect_timeout_s)


def _resolve_backend(entry: str | BackendModel) -> Backend:
    m = BackendModel(name=entry) if isinstance(entry, str) else entry
    if m.name == "local":
        if m.scheduler is not None:
            raise ConfigError("only for the dask backend (name: dask)",
                              field="backend.scheduler")
        return Backend("local", None, float(m.connect_timeout_s))
    address = None if m.scheduler is None else _check_scheduler(m.scheduler,
                                                                where="backend.scheduler")
    return Backend("dask", address, float(m.connect_timeout_s))


def _safe_stem(name: str) -> str:
    from prtv_bench.runner.store import safe_filename

    return safe_filename(name)


# =================================================================== loading
def packaged_config_path() -> Path:
    return Path(str(resources.files("prtv_bench") / "data" / PACKAGED_CONFIG))


def load_run_config(path: str | os.PathLike[str] | None = None) -> RunConfig:
    """Read and validate a run config; ``None`` is the packaged quick config."""
    if path is None:
        real = packaged_config_path()
        if not real.is_file():
            raise ConfigError("the packaged default config is missing (broken install?)",
                              file=str(real))
        # the packaged data/ folder mirrors the repository root (see module docstring)
        return _load(real, base_dir=real.parent / "configs", source=f"{real} (packaged)")
    p = Path(path)
    return _load(p, base_dir=p.resolve().parent, source=str(path))


def _load(path: Path, *, base_dir: Path, source: str) -> RunConfig:
    from prtv_bench.workspace.loader import read_yaml

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        text = ""
    data = read_yaml(path, error_cls=ConfigError)
    if data is None:
        raise ConfigError("empty file (expected a mapping with workspaces and planners)",
                          file=source)
    if not isinstance(data, Mapping):
        raise ConfigError("the top level must be a mapping (workspaces, planners, ...)",
                          file=source)
    try:
        model = RunConfigModel.model_validate(dict(data))
    except ValidationError as err:
        loc, reason = describe_config_error(err)
        raise ConfigError(reason + _line_suffix(text, loc), file=source,
                          field=_format_loc(loc)) from None
    try:
        return _resolve(model, base_dir=base_dir, default_name=path.stem, source=source)
    except InputError as err:
        if err.file:
            raise
        loc = _parse_loc(err.field or "")
        raise type(err)(err.reason + _line_suffix(text, loc), file=source,
                        field=err.field) from None


def _resolve(m: RunConfigModel, *, base_dir: Path, default_name: str,
             source: str) -> RunConfig:
    from prtv_bench.planners import planner_names

    plugins = resolve_plugins(m.plugins, base_dir)
    load_plugins(plugins)
    known = planner_names()

    name = (m.name or default_name).strip()
    if not name:
        raise ConfigError("must not be empty", field="name")

    global_planner_part, global_ompl_part = OmplParams.split_overrides(m.parameters)
    global_params = PlannerParams().with_overrides(global_planner_part, where="parameters")
    global_ompl = OmplParams.from_mapping(global_ompl_part, where="parameters")

    planners: list[PlannerConfig] = []
    seen: set[str] = set()
    for i, entry in enumerate(m.planners):
        item = PlannerItem(name=entry) if isinstance(entry, str) else entry
        where = f"planners[{i}]"
        pname = item.name.strip()
        if not pname:
            raise ConfigError("must not be empty", field=f"{where}.name")
        for key, text in (("name", item.name), ("label", item.label or "")):
            if not text.isprintable():
                raise ConfigError(f"must be printable text (no line breaks or control "
                                  f"characters), got {text!r}", field=f"{where}.{key}")
        base = (item.base or pname).strip()
        if base not in known:
            what = "base" if item.base else "name"
            hint = "" if item.base else "; a variant needs base: (one of those)"
            raise ConfigError(f"unknown planner {base!r} (known: {', '.join(known)}){hint}",
                              field=f"{where}.{what}" if not isinstance(entry, str)
                              else where)
        if pname in seen:
            raise ConfigError(f"duplicate planner name {pname!r}", field=f"{where}.name")
        seen.add(pname)
        own_planner_part, own_ompl_part = OmplParams.split_overrides(item.parameters)
        ompl: OmplParams | None = None
        if is_ompl_planner(base):
            params = global_params.with_overrides(own_planner_part,
                                                  where=f"{where}.parameters")
            ompl = global_ompl.with_overrides(own_ompl_part, where=f"{where}.parameters")
            overrides = {**m.parameters, **item.parameters}
        else:
            if own_ompl_part:
                raise ConfigError(
                    f"an OMPL parameter: only ompl-* planners take it (this one runs "
                    f"{base})", field=f"{where}.parameters.{next(iter(own_ompl_part))}")
            params = global_params.with_overrides(item.parameters, where=f"{where}.parameters")
            overrides = {**global_planner_part, **item.parameters}
        planners.append(PlannerConfig(
            name=pname, base=base, label=(item.label or pname).strip() or pname,
            overrides=overrides, params=params, ompl_params=ompl))
    if global_ompl_part and not any(p.is_ompl for p in planners):
        raise ConfigError("an OMPL parameter, but no planner of this config is an ompl-* "
                          "planner", field=f"parameters.{next(iter(global_ompl_part))}")
    labels = [p.label for p in planners]
    for i, p in enumerate(planners):
        if labels.count(p.label) > 1:
            raise ConfigError(f"duplicate label {p.label!r}", field=f"planners[{i}].label")

    workspaces = _resolve_workspaces(m, base_dir)

    seeds = _ints(m.seeds)
    if len(set(seeds)) != len(seeds):
        raise ConfigError("duplicate seeds", field="seeds")

    sweep = _resolve_sweep(m.sweep.grid, where="sweep.grid") if m.sweep else None
    if sweep:
        per_ws = sum(len(w.conditions) for w in workspaces)
        n_runs = per_ws * len(seeds) * len(planners) * sweep.size
        if n_runs > MAX_RUNS:   # before _check_grid walks every point
            raise ConfigError(f"expands to {n_runs} runs (more than {MAX_RUNS})",
                              field="sweep.grid")
        _check_grid(planners, sweep, where="sweep.grid")

    locomotion = dict(m.locomotion)
    if locomotion:
        try:
            from prtv_bench.locomotion.params import LocomotionParams
        except ImportError:  # pragma: no cover - locomotion not installed
            raise ConfigError("locomotion parameters given but prtv_bench.locomotion is not "
                              "available", field="locomotion") from None
        LocomotionParams().with_overrides(locomotion, where="locomotion")

    simulate: bool | tuple[str, ...] = m.simulate if isinstance(m.simulate, bool) \
        else tuple(m.simulate)
    if isinstance(simulate, tuple):
        by_name = {p.name: p for p in planners}
        for j, pname in enumerate(simulate):
            if pname not in seen:
                raise ConfigError(f"not a planner of this config: {pname!r} (planners: "
                                  f"{', '.join(p.name for p in planners)})",
                                  field=f"simulate[{j}]")
            if by_name[pname].is_ompl:
                raise ConfigError(f"{pname!r} plans a disk robot (waypoints, no support "
                                  "polygons): there is no truss locomotion to simulate",
                                  field=f"simulate[{j}]")

    jobs = None if m.jobs == "auto" else m.jobs
    if jobs is not None and jobs < 1:
        raise ConfigError(f"must be a positive integer or 'auto', got {jobs}", field="jobs")

    cfg = RunConfig(
        name=name, source=source, workspaces=tuple(workspaces), planners=tuple(planners),
        seeds=tuple(seeds), root_seed=m.root_seed, time_limit_s=float(m.time_limit_s),
        jobs=jobs, out=m.out, simulate=simulate, save_plans=m.save_plans,
        locomotion=locomotion, plugins=plugins, sweep=sweep, parameters=dict(m.parameters),
        description=m.description or "", backend=_resolve_backend(m.backend))
    if cfg.n_runs() > MAX_RUNS:
        raise ConfigError(f"expands to {cfg.n_runs()} runs (more than {MAX_RUNS})",
                          field="workspaces")
    return cfg


def _ints(value: list[int] | CountRange) -> list[int]:
    if isinstance(value, CountRange):
        return list(range(value.start, value.start + value.count))
    return list(value)


def _resolve_workspaces(m: RunConfigModel, base_dir: Path) -> list[WorkspaceRef]:
    from prtv_bench.workspace.loader import (
        read_yaml,
        workspace_conditions_required,
        workspace_from_spec,
    )

    out: list[WorkspaceRef] = []
    names: dict[str, int] = {}
    for i, entry in enumerate(m.workspaces):
        item = WorkspaceItem(path=entry) if isinstance(entry, str) else entry
        where = f"workspaces[{i}]" if isinstance(entry, str) else f"workspaces[{i}].path"
        if (item.path is None) == (item.spec is None):
            raise ConfigError("needs exactly one of path (a file) or spec (inline)",
                              field=f"workspaces[{i}]")
        if item.path is not None:
            file = Path(os.path.normpath(base_dir / item.path))
            if not file.is_file():
                raise ConfigError(f"workspace file not found: {file}", field=where)
            source = str(file)
            data = read_yaml(file)
            default_name = file.stem
            prefix = ""
        else:
            source = "<inline>"
            data = item.spec
            default_name = f"workspace{i}"
            prefix = f"workspaces[{i}].spec"
        generated = workspace_conditions_required(data) if isinstance(data, Mapping) else False
        if item.conditions is not None and not generated:
            raise ConfigError("conditions are only for generated workspaces (with "
                              "generate:); this one is always the same world",
                              field=f"workspaces[{i}].conditions")
        conditions: tuple[int | None, ...]
        if generated:
            conditions = tuple(_ints(item.conditions)) if item.conditions is not None else (0,)
            if len(set(conditions)) != len(conditions):
                raise ConfigError("duplicate conditions", field=f"workspaces[{i}].conditions")
        else:
            conditions = (None,)
        # validate every world now: a bad workspace stops the batch before any run
        ws = None
        for cond in conditions:
            ws = workspace_from_spec(data, source=source, condition=cond,
                                     default_name=default_name, field_prefix=prefix)
        name = (item.name or ws.name).strip()
        if not name.isprintable():
            raise ConfigError(f"must be printable text (no line breaks or control "
                              f"characters), got {name!r}", field=f"workspaces[{i}].name")
        if not name:
            raise ConfigError("must not be empty", field=f"workspaces[{i}].name")
        if name in names:
            raise ConfigError(f"duplicate workspace name {name!r} (also workspaces"
                              f"[{names[name]}]); give one a name:",
                              field=f"workspaces[{i}]")
        names[name] = i
        blob = json.dumps(data, sort_keys=True, default=str, separators=(",", ":"))
        out.append(WorkspaceRef(name=name, source=source, data=dict(data),
                                generated=generated, conditions=conditions,
                                digest=hashlib.sha256(blob.encode()).hexdigest()))
    return out


def _resolve_sweep(grid: dict[str, Any], *, where: str) -> Sweep:
    resolved = []
    if not grid:
        raise ConfigError("needs at least one parameter", field=where)
    ompl_names = OmplParams.names()
    known = PlannerParams.names() + ompl_names
    for name, values in grid.items():
        if name not in known:
            raise ConfigError(f"unknown parameter (known: {', '.join(sorted(known))})",
                              field=f"{where}.{name}")
        if not isinstance(values, list) or not values:
            raise ConfigError("must be a non-empty list of values", field=f"{where}.{name}")
        defaults = OmplParams() if name in ompl_names else PlannerParams()
        coerced = []
        for j, v in enumerate(values):
            try:
                p = defaults.with_overrides({name: v}, where=where)
            except ConfigError as err:
                field_ = err.field or f"{where}.{name}"
                if field_ == f"{where}.{name}":
                    field_ = f"{where}.{name}[{j}]"
                raise ConfigError(err.reason, field=field_) from None
            coerced.append(getattr(p, name))
        if len(set(map(repr, coerced))) != len(coerced):
            raise ConfigError("duplicate values", field=f"{where}.{name}")
        resolved.append((name, tuple(coerced)))
    return Sweep(tuple(resolved))


def _check_grid(planners: list[PlannerConfig] | tuple[PlannerConfig, ...], sweep: Sweep, *,
                where: str) -> None:
    ompl_grid = [n for n in sweep.names if n in OmplParams.names()]
    if ompl_grid and not any(p.is_ompl for p in planners):
        raise ConfigError("an OMPL parameter, but no planner of this config is an ompl-* "
                          "planner", field=f"{where}.{ompl_grid[0]}")
    for point in sweep.points():
        for p in planners:
            try:
                p.run_params(point.overrides, where=where)
            except ConfigError as err:
                raise ConfigError(f"{err.reason} (grid point {point.id}, planner {p.name})",
                                  field=err.field) from None


# =================================================================== messages
def _strip_tags(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    return tuple(p for p in loc if not (isinstance(p, str) and p in _TAGS))


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        else:
            text = str(part)
            if not text.isprintable() or not text:
                text = repr(text)          # a key with a line break stays on one line
            out += f".{text}" if out else text
    return out


def _parse_loc(text: str) -> tuple[Any, ...]:
    out: list[Any] = []
    for name, idx in re.findall(r"([^.\[\]]+)|\[(\d+)\]", text):
        out.append(int(idx) if idx else name)
    return tuple(out)


def _model_fields_at(loc: tuple[Any, ...]) -> list[str] | None:
    """Allowed keys of the mapping at ``loc`` (tags stripped), for 'unknown key' messages."""
    models = {(): RunConfigModel, ("workspaces", 0): WorkspaceItem,
              ("planners", 0): PlannerItem, ("sweep",): SweepModel,
              ("backend",): BackendModel,
              ("seeds",): CountRange, ("workspaces", 0, "conditions"): CountRange}
    key = tuple(0 if isinstance(p, int) else p for p in loc)
    model = models.get(key)
    return list(model.model_fields) if model else None




def describe_config_error(err: ValidationError) -> tuple[tuple[Any, ...], str]:
    """(location, reason) of the first problem of a pydantic error, in plain words."""
    errors = err.errors(include_url=False)
    # a misspelt key also shows up as a missing one: name the cause
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = _strip_tags(tuple(first["loc"]))
    etype, value, ctx = first["type"], first.get("input"), first.get("ctx") or {}
    if etype == "extra_forbidden":
        allowed = _model_fields_at(loc[:-1])
        reason = "unknown key" + (f" (allowed: {', '.join(allowed)})" if allowed else "")
    elif etype == "missing":
        reason = "missing required key"
    elif etype in ("float_type", "float_parsing"):
        reason = f"must be a number, got {show(value)}"
    elif etype == "too_short":
        reason = "must not be empty"
    elif etype == "too_long":
        reason = f"too many entries (at most {ctx.get('max_length')})"
    elif (common := describe_common_error(etype, value, ctx)) is not None:
        reason = common
    elif etype == "union_tag_invalid":  # pragma: no cover - discriminators are total
        reason = "has the wrong form"
    else:
        reason = str(first.get("msg", "invalid value")).removeprefix("Value error, ")
    if loc[:1] == ("jobs",):
        loc, reason = ("jobs",), f"must be a positive integer or 'auto', got {show(value)}"
    elif loc[:1] == ("simulate",) and not (len(loc) > 2 and isinstance(loc[2], int)):
        loc, reason = ("simulate",), ("must be true, false or a list of planner names, got "
                                      f"{show(value)}")
    return loc, reason


def _line_suffix(text: str, loc: tuple[Any, ...]) -> str:
    line = _line_of(text, loc)
    return f" (line {line})" if line else ""


def _line_of(text: str, loc: tuple[Any, ...]) -> int | None:
    """1-based line of the YAML node at ``loc`` (or of its deepest existing parent)."""
    if not text:
        return None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return None
    if node is None:
        return None
    line = node.start_mark.line + 1
    for part in loc:
        nxt = None
        if isinstance(node, yaml.MappingNode) and isinstance(part, str):
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == part:
                    nxt = v
                    line = k.start_mark.line + 1
                    break
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int):
            if 0 <= part < len(node.value):
                nxt = node.value[part]
                line = nxt.start_mark.line + 1
        if nxt is None:
            break
        node = nxt
    return line


# =================================================================== JSON Schema
def _param_docs(cls: type) -> dict[str, str]:
    docs: dict[str, str] = {}
    text = cls.__doc__ or ""
    for m in re.finditer(r"^\s*- (``[a-z0-9_]+``[^:\n]*): (.+?)(?=^\s*- ``|^\s*$|\Z)",
                         text, flags=re.M | re.S):
        desc = " ".join(m.group(2).split())
        for name in re.findall(r"``([a-z0-9_]+)``", m.group(1)):
            docs[name] = desc
    return docs


def _params_schema(cls: type) -> dict[str, Any]:
    """JSON Schema of a parameter dataclass's overrides (names, types, defaults)."""
    docs = _param_docs(cls)
    props: dict[str, Any] = {}
    default = cls()
    for f in dataclasses.fields(cls):
        value = getattr(default, f.name)
        if isinstance(value, bool):
            s: dict[str, Any] = {"type": "boolean"}
        elif isinstance(value, int):
            s = {"type": "integer"}
        elif isinstance(value, float):
            s = {"type": "number"}
        elif isinstance(value, str):
            s = {"type": "string"}
        elif isinstance(value, tuple):
            s = {"type": "array", "items": {"type": "number"}, "minItems": len(value),
                 "maxItems": len(value)}
            value = list(value)
        elif value is None:  # an optional number (OmplParams.disk_radius_m, range_m)
            s = {"type": ["number", "null"]} if "float" in str(f.type) else {}
        else:  # pragma: no cover
            s = {}
        s["default"] = value
        if f.name in docs:
            s["description"] = docs[f.name]
        props[f.name] = s
    return {"type": "object", "properties": props, "additionalProperties": False}


def config_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a run config, for editors (validation, completion)."""
    schema = RunConfigModel.model_json_schema()
    params = _params_schema(PlannerParams)
    defs = schema.setdefault("$defs", {})
    defs["PlannerParameters"] = params
    ompl = _params_schema(OmplParams)
    from prtv_bench.peers.ompl import SIMPLIFY_MODES

    ompl["properties"]["simplify"] = {
        "anyOf": [{"enum": list(SIMPLIFY_MODES)}, {"type": "boolean"}],
        **{k: v for k, v in ompl["properties"]["simplify"].items() if k != "type"}}
    for v in ompl["properties"].values():
        v["description"] = "OMPL peers (ompl-* planners) only: " + v.get("description", "")
    defs["OmplParameters"] = ompl
    both = {"type": "object", "additionalProperties": False,
            "properties": {**params["properties"], **ompl["properties"]}}
    defs["PlannerAndOmplParameters"] = both
    ref = {"$ref": "#/$defs/PlannerAndOmplParameters"}
    schema["properties"]["parameters"] = {**ref, "description": "Planner parameter overrides "
                                          "for every planner (defaults: the paper's); OMPL "
                                          "parameters apply to the ompl-* planners only."}
    defs["PlannerItem"]["properties"]["parameters"] = {**ref, "description": "Planner "
                                                       "parameter overrides (OMPL "
                                                       "parameters: ompl-* planners only)."}
    defs["SweepModel"]["properties"]["grid"] = {
        "type": "object", "minProperties": 1, "additionalProperties": False,
        "description": "Parameter name -> list of values (Cartesian product).",
        "properties": {k: {"type": "array", "minItems": 1, "items": v}
                       for k, v in both["properties"].items()}}
    try:
        from prtv_bench.locomotion.params import LocomotionParams

        defs["LocomotionParameters"] = _params_schema(LocomotionParams)
        schema["properties"]["locomotion"] = {"$ref": "#/$defs/LocomotionParameters",
                                              "description": "Locomotion parameter overrides."}
    except ImportError:  # pragma: no cover
        pass
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "https://prtv-bench/config.schema.json"
    schema["title"] = "prtv-bench run config"
    return schema
