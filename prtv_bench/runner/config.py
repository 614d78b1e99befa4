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
    ``range_m``, ``check_resolution_m``, ``simplify``, ``max_time_s``, ``checker``,
    ``field_cell_m``) beside the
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

This module is the public face (loading, and the names the rest of the package imports);
the parts live beside it: :mod:`.config_models` (the raw config as pydantic models),
:mod:`.config_resolve` (model -> :class:`RunConfig`, one function per section),
:mod:`.config_types` (the resolved form), :mod:`.config_sweep` (the sweep grid),
:mod:`.config_backend` (where the runs execute), :mod:`.config_errors` (the messages) and
:mod:`.config_schema` (the JSON Schema).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

from pydantic import ValidationError

from prtv_bench.errors import ConfigError, InputError
from prtv_bench.runner.config_backend import BACKENDS, Backend
from prtv_bench.runner.config_errors import describe_config_error, located, validation_error
from prtv_bench.runner.config_models import (
    DEFAULT_CONNECT_TIMEOUT_S,
    DEFAULT_TIME_LIMIT_S,
    RunConfigModel,
)
from prtv_bench.runner.config_resolve import resolve_config
from prtv_bench.runner.config_schema import config_json_schema
from prtv_bench.runner.config_sweep import NO_GRID, GridPoint, Sweep, grid_point_id
from prtv_bench.runner.config_types import (
    MAX_RUNS,
    PlannerConfig,
    RunConfig,
    WorkspaceRef,
    is_ompl_planner,
)

__all__ = ["BACKENDS", "DEFAULT_CONNECT_TIMEOUT_S", "DEFAULT_TIME_LIMIT_S", "MAX_RUNS",
           "NO_GRID", "PACKAGED_CONFIG", "Backend", "GridPoint", "PlannerConfig",
           "RunConfig", "RunConfigModel", "Sweep", "WorkspaceRef", "config_json_schema",
           "describe_config_error", "grid_point_id", "is_ompl_planner", "load_run_config",
           "packaged_config_path"]

PACKAGED_CONFIG = "quick.yaml"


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
        raise validation_error(err, text=text, source=source) from None
    try:
        return resolve_config(model, base_dir=base_dir, default_name=path.stem, source=source)
    except InputError as err:
        if err.file:
            raise
        raise located(err, text=text, source=source) from None
