"""Structure of a workspace file (docs/formats.md §1) as pydantic v2 models, and its JSON Schema.

The models check *structure*: which keys exist, their types, finiteness and simple ranges
(a radius is > 0, a count is >= 1). They are strict: a boolean is not a number, a string is
not a number, ``.nan`` / ``.inf`` are refused, unknown keys are refused. Cross-field and
geometric rules (``min < max``, simple polygons, start/goal placement, generated obstacles)
are checked by :mod:`.loader` after these models, so that every message can name the exact
field. :func:`describe_validation_error` turns a pydantic ``ValidationError`` into the one
``(field.path, reason)`` pair the loader reports.

Only the loader uses these models; the rest of the package sees :class:`~.model.Workspace`.
"""

from __future__ import annotations

import math
import re
import reprlib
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
    model_config = ConfigDict(extra="forbid", frozen=True)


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
_repr = reprlib.Repr()
_repr.maxstring = 40
_repr.maxother = 40
_repr.maxlist = 4
_repr.maxdict = 4
_repr.maxlevel = 2


def show(value: Any) -> str:
    """A short, YAML-flavoured rendering of a user value for messages."""
    if value is True:
        return "true (a boolean)"
    if value is False:
        return "false (a boolean)"
    if value is None:
        return "nothing (null)"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return f"{value:g}"
    if isinstance(value, str):
        return _repr.repr(value) + " (a string)"
    if isinstance(value, Mapping):
        return "a mapping"
    try:
        return _repr.repr(value)
    except Exception:  # noqa: BLE001 - a repr must never hide the real problem
        return f"a {type(value).__name__}"


def format_loc(loc: Sequence[Any]) -> str:
    """``('obstacles', 2, 'radius')`` -> ``obstacles[2].radius``."""
    out = ""
    for part in loc:
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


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


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model whose keys live at ``loc`` (a raw pydantic loc, tags included)."""
    if not loc:
        return WorkspaceSpec
    if loc == ("bounds",):
        return BoundsSpec
    if loc[-1] in _TAGGED and len(loc) >= 3:
        return _TAGGED[loc[-1]]
    return None


def describe_common_error(etype: str, value: Any, ctx: Mapping[str, Any]) -> str | None:
    """The reason for the pydantic error types every input file words the same way
    (workspace and run config alike); ``None`` for any other type."""
    if etype == "finite_number":
        return f"must be a finite number, got {show(value)}"
    if etype in ("int_type", "int_parsing", "int_from_float"):
        return f"must be an integer, got {show(value)}"
    if etype in ("bool_type", "bool_parsing"):
        return f"must be true or false, got {show(value)}"
    if etype in ("string_type", "string_unicode"):
        return f"must be a string, got {show(value)}"
    if etype in ("list_type", "tuple_type", "iterable_type"):
        return f"must be a list, got {show(value)}"
    if etype in ("model_type", "model_attributes_type", "dict_type"):
        return f"must be a mapping, got {show(value)}"
    if etype in _COMPARISONS:
        op, key = _COMPARISONS[etype]
        return f"must be {op} {show(ctx.get(key))}, got {show(value)}"
    if etype == "literal_error":
        return f"must be {ctx.get('expected', '')}, got {show(value)}"
    return None


_COMPARISONS = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge"),
                "less_than": ("<", "lt"), "less_than_equal": ("<=", "le")}


def describe_validation_error(err: ValidationError,
                              data: Any = None) -> tuple[str, str]:
    """``(field path, reason)`` of the first problem of ``err`` (+ how many more)."""
    errors = err.errors(include_url=False)
    first = errors[0]
    loc = tuple(first["loc"])
    etype = first["type"]
    ctx = first.get("ctx") or {}
    value = first.get("input")
    path_loc = _strip_tags(loc)
    if etype == "extra_forbidden":
        model = _model_at(loc[:-1])
        allowed = f" (allowed: {', '.join(model.model_fields)})" if model else ""
        reason = f"unknown key{allowed}"
        key = loc[-1]
        printable = isinstance(key, str) and key.isprintable() and len(key) <= 60
        path_loc = _strip_tags(loc[:-1]) + (key if printable else _repr.repr(key),)
    elif etype == "missing":
        reason = "missing required key"
    elif etype == "union_tag_not_found":
        path_loc += ("type",)
        reason = "missing required key"
    elif etype == "union_tag_invalid":
        path_loc += ("type",)
        tags = ctx.get("expected_tags", "")
        got = value.get("type") if isinstance(value, Mapping) else None
        got_s = show(got).removesuffix(" (a string)") if got is not None else "null"
        reason = f"unknown type {got_s} (expected one of: {tags})"
        if isinstance(got, str) and got in _TAGGED and path_loc[:1] in (
                ("obstacles",), ("generate",)):
            home = "generate" if got in GENERATOR_TYPES else "obstacles"
            reason += f"; {got!r} belongs under '{home}:'"
    elif etype in ("float_type", "float_parsing"):
        reason = f"must be a number, got {show(value)}"
        hint = _number_hint(value)
        if hint:
            reason += f"; write the number as {hint}, unquoted"
        if isinstance(value, int) and not isinstance(value, bool):
            reason = f"must be a number within ±{MAX_COORD_M:g}, got {show(value)}"
    elif etype in ("too_short", "too_long"):
        reason = _length_reason(path_loc, value)
    elif (common := describe_common_error(etype, value, ctx)) is not None:
        reason = common
    else:  # pragma: no cover - a pydantic error type we have not dressed
        reason = str(first.get("msg", "invalid value"))
    if len(errors) > 1:
        more = len(errors) - 1
        reason += f" (and {more} more problem{'s' if more > 1 else ''})"
    return format_loc(path_loc), reason


_NUMERIC_TEXT = re.compile(r"^\s*[-+]?(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?\s*$")


def _number_hint(value: Any) -> str | None:
    """For text that is a number to Python but not to YAML 1.1 (``'1.5'``, ``1e3``), the
    spelling YAML reads as a number (``1.5``, ``1000.0``, ``1.0e+300``)."""
    if not isinstance(value, str) or not _NUMERIC_TEXT.match(value):
        return None
    try:
        number = float(value.replace("_", ""))
    except ValueError:  # pragma: no cover - the pattern only lets numbers through
        return None
    if not math.isfinite(number):
        return None
    text = repr(number)
    if "e" in text and "." not in text:
        text = text.replace("e", ".0e", 1)
    return text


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
