"""Structure of a workspace file (docs/formats.md §1) as pydantic v2 models, and its JSON Schema.

The models check *structure*: which keys exist, their types, finiteness and simple ranges
(a radius is > 0, a count is >= 1). They are strict: a boolean is not a number, a string is
not a number, ``.nan`` / ``.inf`` are refused, unknown keys are refused. Cross-field and
geometric rules (``min < max``, simple polygons, start/goal placement, generated obstacles)
are checked by :mod:`.loader` after these models, so that every message can name the exact
field. :func:`describe_validation_error` turns a pydantic ``ValidationError`` into the one
``(field.path, reason)`` pair the loader reports: :func:`prtv_bench.messages.describe_error`
(the one describer of every input) with this file's vocabulary (:data:`WORKSPACE_DIALECT`).

Only the loader uses these models; the rest of the package sees :class:`~.model.Workspace`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

from pydantic import (
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    StrictInt,
    StrictStr,
    TypeAdapter,
    ValidationError,
)

from prtv_bench.messages import (
    Dialect,
    describe_common_error,
    describe_error,
    format_loc,
    number_hint,
    show,
)

__all__ = ["GENERATOR_TYPES", "MAX_COORD_M", "MAX_GENERATED", "MAX_SEED", "WORKSPACE_DIALECT",
           "BoundsSpec", "CircleSpec", "FamilySpec", "GeneratorSpec", "ObstacleSpec",
           "PolygonSpec", "RandomCirclesSpec", "RectangleSpec", "WorkspaceSpec",
           "describe_common_error", "describe_validation_error", "format_loc", "show",
           "workspace_json_schema"]

#: Largest magnitude of any coordinate or length (metres). Workspaces are tens of metres;
#: the cap keeps geometry code away from overflow on absurd inputs.
MAX_COORD_M = 1.0e6
#: Largest ``count`` of one generator.
MAX_GENERATED = 100_000
#: Largest condition / generator seed (SeedSequence accepts any non-negative int; the cap
#: keeps them representable in result tables).
MAX_SEED = 2**63 - 1

Number = Annotated[float, Strict(), AllowInfNan(False),
                   Field(ge=-MAX_COORD_M, le=MAX_COORD_M)]
Positive = Annotated[float, Strict(), AllowInfNan(False), Field(gt=0, le=MAX_COORD_M)]
NonNegative = Annotated[float, Strict(), AllowInfNan(False), Field(ge=0, le=MAX_COORD_M)]
XY = Annotated[list[Number], Field(min_length=2, max_length=2,
                                   description="a point [x, y] in metres")]
Range = Annotated[list[Number], Field(min_length=2, max_length=2,
                                      description="[low, high], low <= high")]
PositiveRange = Annotated[list[Positive], Field(min_length=2, max_length=2,
                                                description="[low, high], 0 < low <= high")]
Interval = Annotated[list[Number], Field(min_length=2, max_length=2,
                                         description="[min, max] in metres, min < max")]


class _Model(BaseModel):
    # validators built on first use, not at import (see ParamsModel in overrides.py)
    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)


class BoundsSpec(_Model):
    """Axis-aligned limits of the ground."""

    x: Interval
    y: Interval


class CircleSpec(_Model):
    """A circular obstacle (a vertical cylinder)."""

    type: Literal["circle"]
    center: XY
    radius: Annotated[Positive, Field(description="metres, > 0")]


class RectangleSpec(_Model):
    """An axis-aligned rectangle, ``min`` < ``max`` in x and in y."""

    type: Literal["rectangle"]
    min: XY
    max: XY


class PolygonSpec(_Model):
    """A simple polygon (non-convex allowed; no self-intersection, area > 0)."""

    type: Literal["polygon"]
    points: Annotated[list[XY], Field(min_length=3, description="at least 3 [x, y] points")]


ObstacleSpec = Annotated[CircleSpec | RectangleSpec | PolygonSpec, Field(discriminator="type")]


class RandomCirclesSpec(_Model):
    """``count`` circles with centre and radius uniform in the given ranges.

    Condition ``c`` draws from ``numpy.random.default_rng(SeedSequence([seed, c]))``; a
    circle that comes within ``keep_out`` metres of the start or the goal is re-drawn (see
    :mod:`prtv_bench.workspace.generators`).
    """

    type: Literal["random_circles"]
    count: Annotated[StrictInt, Field(ge=1, le=MAX_GENERATED)]
    center_x: Range
    center_y: Range
    radius: PositiveRange
    seed: Annotated[StrictInt, Field(ge=0, le=MAX_SEED,
                                     description="base seed; distinct per generator")]
    keep_out: Annotated[NonNegative, Field(
        description="minimum clearance (m) of every circle from start and goal")] = 1.0


#: names of the hard-world families (:mod:`prtv_bench.workspace.families`)
FamilyName = Literal["pocket_start", "pocket_goal", "slalom", "maze", "forest", "keyhole",
                     "pebble", "sealed_goal"]


class FamilySpec(_Model):
    """A hard world of the named family, built around the file's bounds, start and goal.

    Condition ``c`` draws from ``numpy.random.default_rng(SeedSequence([seed, c]))`` (see
    :mod:`prtv_bench.workspace.families` for what each family draws). Every family but
    ``sealed_goal`` keeps the start and goal connected through free space >= 0.35 m wide.
    """

    type: Literal["family"]
    family: Annotated[FamilyName, Field(description=(
        "pocket_start, pocket_goal: start/goal in a walled pocket with one 0.5-0.9 m exit; "
        "slalom: 3-5 walls with openings at alternating ends; maze: a random perfect maze; "
        "forest: dense circles >= 0.5 m apart; keyhole: one wall with a 0.35-0.7 m gap; "
        "pebble: one small circle 0.5-1 m from the start; sealed_goal: goal walled in "
        "(unreachable)"))]
    seed: Annotated[StrictInt, Field(ge=0, le=MAX_SEED,
                                     description="base seed; distinct per generator")]


GeneratorSpec = Annotated[RandomCirclesSpec | FamilySpec, Field(discriminator="type")]
#: the ``type`` tags of generator entries (they belong under ``generate:``)
GENERATOR_TYPES = ("random_circles", "family")


def _as_list(value: Any) -> Any:
    """``generate`` may be one mapping or a list of them."""
    return [value] if isinstance(value, Mapping) else value


class WorkspaceSpec(_Model):
    """One world: bounds, start, goal, explicit and/or generated obstacles."""

    name: StrictStr | None = Field(default=None, description="defaults to the file stem")
    bounds: BoundsSpec
    start: Annotated[XY, Field(description="centre of the initial support polygon")]
    goal: XY
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    generate: Annotated[list[GeneratorSpec], BeforeValidator(_as_list)] = Field(
        default_factory=list,
        description="generated obstacles; one file + a condition give one exact set")


#: model of each tagged item, by tag, and of each fixed place in the file
_TAGGED: dict[str, type[BaseModel]] = {
    "circle": CircleSpec, "rectangle": RectangleSpec, "polygon": PolygonSpec,
    "random_circles": RandomCirclesSpec, "family": FamilySpec,
}
_LISTS_OF_TAGGED = ("obstacles", "generate")


def workspace_json_schema() -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a workspace file, for editors and linters.

    Structural rules only; the geometric ones (``min < max``, simple polygons, start and
    goal free) are in the descriptions and enforced by the loader.
    """
    schema = TypeAdapter(WorkspaceSpec).json_schema()
    schema = {"$schema": "https://json-schema.org/draft/2020-12/schema",
              "$id": "https://prtv-bench/workspace.schema.json",
              "title": "prtv-bench workspace", **{k: v for k, v in schema.items()
                                                  if k != "title"}}
    gen = schema["properties"]["generate"]
    items = gen.pop("items")
    gen.pop("type", None)
    gen["anyOf"] = [{"type": "array", "items": items}, items]
    return schema


# ------------------------------------------------------------------ error messages
def _strip_tags(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """Drop the discriminator tag pydantic inserts after ``obstacles[i]``/``generate[i]``."""
    out: list[Any] = []
    i = 0
    while i < len(loc):
        out.append(loc[i])
        if (loc[i] in _LISTS_OF_TAGGED and i + 2 < len(loc) and isinstance(loc[i + 1], int)
                and loc[i + 2] in _TAGGED):
            out.append(loc[i + 1])
            i += 3
            continue
        i += 1
    return tuple(out)


def _allowed_keys(loc: tuple[Any, ...]) -> list[str] | None:
    """The keys of the model whose mapping is at ``loc`` (a raw pydantic loc, tags
    included)."""
    model: type[BaseModel] | None = None
    if not loc:
        model = WorkspaceSpec
    elif loc == ("bounds",):
        model = BoundsSpec
    elif loc[-1] in _TAGGED and len(loc) >= 3:
        model = _TAGGED[loc[-1]]
    return list(model.model_fields) if model else None


def _special(etype: str, loc: tuple[Any, ...], value: Any,
             ctx: Mapping[str, Any]) -> tuple[tuple[Any, ...], str] | None:
    """The workspace file's own wording: tagged items, numbers, points and ranges."""
    if etype == "union_tag_not_found":
        return (*loc, "type"), "missing required key"
    if etype == "union_tag_invalid":
        tags = ctx.get("expected_tags", "")
        got = value.get("type") if isinstance(value, Mapping) else None
        got_s = show(got).removesuffix(" (a string)") if got is not None else "null"
        reason = f"unknown type {got_s} (expected one of: {tags})"
        if isinstance(got, str) and got in _TAGGED and loc[:1] in (
                ("obstacles",), ("generate",)):
            home = "generate" if got in GENERATOR_TYPES else "obstacles"
            reason += f"; {got!r} belongs under '{home}:'"
        return (*loc, "type"), reason
    if etype in ("float_type", "float_parsing"):
        if isinstance(value, int) and not isinstance(value, bool):
            return loc, f"must be a number within ±{MAX_COORD_M:g}, got {show(value)}"
        reason = f"must be a number, got {show(value)}"
        hint = number_hint(value)
        if hint:
            reason += f"; write the number as {hint}, unquoted"
        return loc, reason
    if etype in ("too_short", "too_long"):
        return loc, _length_reason(loc, value)
    return None


#: the workspace file's vocabulary for :func:`prtv_bench.messages.describe_error`
WORKSPACE_DIALECT = Dialect(strip_tags=_strip_tags, allowed_keys=_allowed_keys,
                            special=_special, count_more=True)


def describe_validation_error(err: ValidationError,
                              data: Any = None) -> tuple[str, str]:
    """``(field path, reason)`` of the first problem of ``err`` (+ how many more)."""
    loc, reason = describe_error(err, WORKSPACE_DIALECT)
    return format_loc(loc), reason


def _length_reason(path_loc: tuple[Any, ...], value: Any) -> str:
    got = len(value) if isinstance(value, Sequence) and not isinstance(value, str) else None
    got_s = f", got {got} item{'s' if got != 1 else ''}" if got is not None else ""
    last = path_loc[-1] if path_loc else ""
    if last == "points":
        return f"a polygon needs at least 3 points{got_s.replace('item', 'point')}"
    if last in ("x", "y") and len(path_loc) == 2 and path_loc[0] == "bounds":
        return f"must be [min, max] (2 numbers){got_s}"
    if last in ("center_x", "center_y", "radius") and "generate" in path_loc:
        return f"must be [low, high] (2 numbers){got_s}"
    # every other list of fixed length is a point: start, goal, center, min, max, points[i]
    return f"must be a point [x, y] (2 numbers){got_s}"


if __name__ == "__main__":  # python -m prtv_bench.workspace.schema > workspace.schema.json
    import json

    print(json.dumps(workspace_json_schema(), indent=2))
