"""The sweep grid of a run config: its resolved form (:class:`Sweep`, :class:`GridPoint`,
stable grid-point ids) and the validation of a grid's parameter names and values, for
``sweep.grid`` of the file and ``--grid`` of the command line alike.

Which planner takes which grid point is checked against the resolved planners
(:func:`prtv_bench.runner.config_types.check_grid`).
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from typing import Any

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams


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


def resolve_sweep(grid: dict[str, Any], *, where: str) -> Sweep:
    """The :class:`Sweep` of a grid (parameter name -> values), every value coerced by the
    parameter class's own ``with_overrides``; ``where`` names the grid in errors."""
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
        coerced = [_coerce(defaults, name, v, j, where=where) for j, v in enumerate(values)]
        if len(set(map(repr, coerced))) != len(coerced):
            raise ConfigError("duplicate values", field=f"{where}.{name}")
        resolved.append((name, tuple(coerced)))
    return Sweep(tuple(resolved))


def _coerce(defaults: PlannerParams | OmplParams, name: str, value: Any, j: int, *,
            where: str) -> Any:
    """Grid value ``j`` of parameter ``name`` as the parameter class takes it."""
    try:
        p = defaults.with_overrides({name: value}, where=where)
    except ConfigError as err:
        field_ = err.field or f"{where}.{name}"
        if field_ == f"{where}.{name}":
            field_ = f"{where}.{name}[{j}]"
        raise ConfigError(err.reason, field=field_) from None
    return getattr(p, name)
