"""The raw run config as pydantic models (docs/formats.md §2): the structure of the YAML,
before resolution.

Owns the file's shape only: keys, types, ranges, the shorthand forms (``- prt`` for
``{name: prt}``, a list or ``{count: N, start: S}`` for integers) and the config's
defaults. ``extra="forbid"`` and strict types; the docstrings and ``Field`` descriptions
are the JSON Schema's text (:mod:`.config_schema`). Parameter values, files and
cross-field rules are :mod:`.config_resolve`'s.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

DEFAULT_TIME_LIMIT_S = 1200.0
DEFAULT_CONNECT_TIMEOUT_S = 30.0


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
