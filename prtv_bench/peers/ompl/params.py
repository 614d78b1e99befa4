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

import math
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, WithJsonSchema

from prtv_bench.messages import problem
from prtv_bench.overrides import ParamsModel, int_digits
from prtv_bench.params import PlannerParams

#: ``OmplParams.simplify``: the project's greedy vectorised shortcutting, OMPL's own
#: PathSimplifier (simplifyMax, the default), or none
SIMPLIFY_MODES = ("shortcut", "ompl", "none")
#: ``OmplParams.checker``: the clearance field (default) or the exact shapely check per state
CHECKERS = ("field", "shapely")


def disk_radius_for(nominal_length_m: float, clearance_margin_ratio: float) -> float:
    """Radius of the disk that covers the footprint of a support polygon of edge
    ``nominal_length_m``: circumradius L̂/√3 plus the clearance margin ratio·L̂."""
    return float(nominal_length_m) / math.sqrt(3.0) + float(clearance_margin_ratio) * float(
        nominal_length_m)


def _shown(value: Any) -> str:
    """``value`` for a message, an int as the float it is taken as."""
    if isinstance(value, int) and not isinstance(value, bool):
        try:
            return repr(float(value))
        except OverflowError:
            return f"an integer of {int_digits(value)} digits"
    return repr(value)


def _positive_number(value: Any, *, allow_none: bool) -> float | None:
    """A finite number > 0 (an int becomes a float), or with ``allow_none`` null."""
    what = "a positive number or null" if allow_none else "a positive number"
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    try:
        number = float(value) if ok else math.nan
    except OverflowError:
        number = math.nan
    if not (math.isfinite(number) and number > 0):
        raise problem(f"must be {what}, got {_shown(value)}", phase=0)
    return number


def _checker(value: Any) -> str:
    """A checker of :data:`CHECKERS`."""
    if not isinstance(value, str) or value not in CHECKERS:
        raise problem(f"must be one of {', '.join(CHECKERS)}, got {_shown(value)}", phase=0)
    return value


def _simplify(value: Any) -> str:
    """A mode of :data:`SIMPLIFY_MODES`; YAML true / false mean shortcut / none (what they
    meant when shortcut was the default, so that older configs keep their meaning)."""
    if isinstance(value, bool):
        return "shortcut" if value else "none"
    if not isinstance(value, str) or value not in SIMPLIFY_MODES:
        raise problem(f"must be one of {', '.join(SIMPLIFY_MODES)} (or true / false), got "
                      f"{_shown(value)}", phase=0)
    return value


OptionalPositive = Annotated[
    float | None, BeforeValidator(lambda v: _positive_number(v, allow_none=True)),
    WithJsonSchema({"type": ["number", "null"], "exclusiveMinimum": 0})]
PositiveNumber = Annotated[
    float, BeforeValidator(lambda v: _positive_number(v, allow_none=False)),
    WithJsonSchema({"type": "number", "exclusiveMinimum": 0})]
SimplifyMode = Annotated[
    str, BeforeValidator(_simplify),
    WithJsonSchema({"anyOf": [{"enum": list(SIMPLIFY_MODES)}, {"type": "boolean"}]})]
CheckerName = Annotated[str, BeforeValidator(_checker), WithJsonSchema({"enum": list(CHECKERS)})]


class OmplParams(ParamsModel):
    """Parameters of the OMPL peers (PlannerParams stays the paper's). Each field's
    description says what it does."""

    override_where = "ompl"
    kind = "OMPL parameter"

    disk_radius_m: OptionalPositive = Field(
        None, description="Radius of the disk robot; null: disk_radius_for of the run's "
        "PlannerParams.min_nominal_length_m and clearance_margin_ratio (0.1355 m with the "
        "defaults).")
    range_m: OptionalPositive = Field(
        None, description="Maximum extension of one tree step (RRT, RRTConnect, KPIECE "
        "family); null: OMPL's default, 0.2 × the diagonal of the space.")
    check_resolution_m: PositiveNumber = Field(
        0.05, description="δ, spacing of the states checked along a motion; valid states "
        "keep δ/2 extra clearance, which makes every checked motion collision-free.")
    simplify: SimplifyMode = Field(
        "ompl", description="ompl (default; OMPL's own PathSimplifier, "
        "SimpleSetup.simplifySolution: simplifyMax, through the run's checker), shortcut "
        "(the project's greedy vectorised shortcutting, deterministic, kept for comparison "
        "with older runs) or none (the raw planner path); true / false mean shortcut / "
        "none.")
    max_time_s: PositiveNumber = Field(
        1200.0, description="Time limit of solve() when the run has none (20 min, the "
        "paper's failure bound).")
    checker: CheckerName = Field(
        "field", description="State validity check: field (default; a precomputed "
        "clearance field answers by one lookup, the exact check only within one cell "
        "half-diagonal of the boundary: the same answers, 10-40 times faster) or shapely "
        "(the exact distance query for every state, as before).")
    field_cell_m: PositiveNumber = Field(
        0.1, description="Finest cell of the clearance field (checker field): smaller "
        "cells leave fewer states to the exact check and cost more to build (once per "
        "workspace and radius in a process; 20-40 ms at 0.1 m on the paper's worlds).")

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
