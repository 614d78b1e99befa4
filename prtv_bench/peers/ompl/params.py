"""The OMPL peers' own parameters (:class:`OmplParams`; PlannerParams stays the paper's).

The robot is a disk of radius ``r`` (``disk_radius_m``). By default ``r`` is what the
smallest support polygon PRT-V may use needs: the circumradius of an equilateral triangle of
edge L̂_min plus its clearance margin, ``r = L̂_min/√3 + clearance·L̂_min``
(:func:`disk_radius_for`; with the defaults L̂_min = 0.2 m and clearance 0.1·L̂,
``r = 0.1355 m``). The disk around a triangle's circumcentre covers the triangle grown by
the margin, so this disk is never smaller than that footprint. To size it from a PRT-V run
instead, pass ``disk_radius_for(row["min_nominal_length"], clearance_margin_ratio)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams

#: ``OmplParams.simplify``: greedy vectorised shortcutting, OMPL's simplifyMax, or none
SIMPLIFY_MODES = ("shortcut", "ompl", "none")


def disk_radius_for(nominal_length_m: float, clearance_margin_ratio: float) -> float:
    """Radius of the disk that covers the footprint of a support polygon of edge
    ``nominal_length_m``: circumradius L̂/√3 plus the clearance margin ratio·L̂."""
    return float(nominal_length_m) / math.sqrt(3.0) + float(clearance_margin_ratio) * float(
        nominal_length_m)


@dataclass(frozen=True)
class OmplParams:
    """Parameters of the OMPL peers (PlannerParams stays the paper's).

    - ``disk_radius_m``: radius of the disk robot; ``None`` = :func:`disk_radius_for` of the
      run's ``PlannerParams.min_nominal_length_m`` and ``clearance_margin_ratio``
      (0.1355 m with the defaults).
    - ``range_m``: maximum extension of one tree step (RRT, RRTConnect, KPIECE family);
      ``None`` = OMPL's default, 0.2 × the diagonal of the space.
    - ``check_resolution_m``: δ, spacing of the states checked along a motion; valid
      states keep δ/2 extra clearance, which makes every checked motion collision-free.
    - ``simplify``: ``shortcut`` (default; :func:`shortcut_path`, greedy, vectorised,
      deterministic, 15-40 ms), ``ompl`` (OMPL's ``simplifyMax``: vertex reduction and
      random shortcuts through the per-state Python checker, 0.2-0.3 s on the paper's
      worlds) or ``none`` (the raw planner path); ``true`` / ``false`` mean shortcut / none.
    - ``max_time_s``: time limit of ``solve()`` when the run has none (20 min, the
      paper's failure bound).
    """

    disk_radius_m: float | None = None
    range_m: float | None = None
    check_resolution_m: float = 0.05
    simplify: str = "shortcut"
    max_time_s: float = 1200.0

    def __post_init__(self) -> None:
        for name in ("disk_radius_m", "range_m"):
            value = getattr(self, name)
            if value is not None and not (_is_number(value) and math.isfinite(value)
                                          and value > 0):
                raise ConfigError(f"must be a positive number or null, got {value!r}",
                                  field=name)
        for name in ("check_resolution_m", "max_time_s"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value > 0):
                raise ConfigError(f"must be a positive number, got {value!r}", field=name)
        if isinstance(self.simplify, bool):  # YAML true / false
            object.__setattr__(self, "simplify", "shortcut" if self.simplify else "none")
        if self.simplify not in SIMPLIFY_MODES:
            raise ConfigError(f"must be one of {', '.join(SIMPLIFY_MODES)} (or true / false), "
                              f"got {self.simplify!r}", field="simplify")

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def with_overrides(self, overrides: Mapping[str, Any] | None, *,
                       where: str = "ompl") -> OmplParams:
        """A copy with ``overrides`` applied; unknown names and bad values raise
        :class:`ConfigError` naming ``where.<name>``."""
        if not overrides:
            return self
        if not isinstance(overrides, Mapping):
            raise ConfigError("must be a mapping of OMPL parameter names to values",
                              field=where)
        known = set(self.names())
        changes: dict[str, Any] = {}
        for name, value in overrides.items():
            if name not in known:
                raise ConfigError(f"unknown OMPL parameter (known: {', '.join(sorted(known))})",
                                  field=f"{where}.{name}")
            if isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            changes[name] = value
        try:
            return dataclasses.replace(self, **changes)
        except ConfigError as err:
            raise ConfigError(err.reason, field=f"{where}.{err.field}") from None

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None, *,
                     where: str = "ompl") -> OmplParams:
        return cls().with_overrides(mapping, where=where)

    @classmethod
    def split_overrides(cls, overrides: Mapping[str, Any] | None
                        ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Split one planner's ``parameters`` mapping into (PlannerParams overrides,
        OmplParams overrides), so that a config or a sweep can set ``disk_radius_m`` beside
        ``min_nominal_length_m``."""
        own = set(cls.names())
        planner, ompl = {}, {}
        for name, value in (overrides or {}).items():
            (ompl if name in own else planner)[name] = value
        return planner, ompl

    def resolve_disk_radius(self, params: PlannerParams) -> float:
        if self.disk_radius_m is not None:
            return float(self.disk_radius_m)
        return disk_radius_for(params.min_nominal_length_m, params.clearance_margin_ratio)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
