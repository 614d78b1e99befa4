"""Read and validate workspace files (docs/formats.md §1) into :class:`~.model.Workspace`.

Entry points:

- :func:`load_workspace` — a YAML file on disk.
- :func:`workspace_from_spec` — an already parsed mapping (a plan file's
  ``workspace_spec``, a workspace inlined in a run config, ``Workspace.to_spec()``).
- :func:`workspace_conditions_required` — whether a workspace is generated, i.e. whether
  the condition changes the world (a run config's ``conditions: 20`` only makes sense then).
- :func:`workspace_json_schema` — the JSON Schema of the file, for editors.

Every problem raises :class:`~prtv_bench.errors.WorkspaceError` whose ``str()`` is the one
line ``FILE: field.path: reason``, e.g. ``ws.yaml: obstacles[2].radius: must be > 0, got -1``
(YAML syntax errors use ``FILE: line N: reason``). Nothing else escapes for bad input.

Reading: YAML goes through :class:`StrictSafeLoader`, a ``yaml.SafeLoader`` subclass — so
tags such as ``!!python/object/apply:os.system`` are an error, never executed — that also
refuses duplicate keys (plain PyYAML keeps the last one silently); otherwise it reads
exactly what ``yaml.safe_load`` reads, so YAML 1.1's ``1e3`` is a string (write ``1.0e3``;
the message says so). Multi-document files are refused.

Conditions: a generated workspace (one with ``generate:``) is a family of worlds, one per
condition (see :mod:`.generators` for the exact random streams). Loading it *without* a
condition uses :data:`DEFAULT_CONDITION` (0) rather than failing, so that
``prtv-bench plan ws1_random_circles.yaml`` just works and is reproducible; the returned
``Workspace.condition`` is then 0, so results still record which world was used. For a
workspace without ``generate:`` the condition is ignored (every condition is the same
world) and ``Workspace.condition`` is ``None``; a runner may therefore pass conditions
uniformly and use :func:`workspace_conditions_required` to avoid repeating identical worlds.

Obstacle order of the returned workspace: the explicit ``obstacles`` in file order, then
each ``generate`` entry's obstacles in entry order.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import yaml
from pydantic import ValidationError

from prtv_bench.errors import InputError, WorkspaceError
from prtv_bench.workspace.generators import generate
from prtv_bench.workspace.model import (
    Bounds,
    Circle,
    Obstacle,
    PolygonObstacle,
    Rectangle,
    Workspace,
)
from prtv_bench.workspace.schema import (
    MAX_SEED,
    CircleSpec,
    PolygonSpec,
    RandomCirclesSpec,
    RectangleSpec,
    WorkspaceSpec,
    describe_validation_error,
    format_loc,
    show,
    workspace_json_schema,
)

__all__ = [
    "DEFAULT_CONDITION",
    "StrictSafeLoader",
    "load_workspace",
    "read_yaml",
    "workspace_conditions_required",
    "workspace_from_spec",
    "workspace_json_schema",
]

#: condition used when a generated workspace is loaded without one
DEFAULT_CONDITION = 0
#: a workspace file is a few kB; refuse to parse anything absurdly large
MAX_FILE_BYTES = 16 * 1024 * 1024
_NAME_MAX = 200


# ------------------------------------------------------------------ YAML reading
class _DuplicateKeyError(yaml.constructor.ConstructorError):
    def __init__(self, key: Any, mapping: yaml.MappingNode, first: yaml.Node,
                 again: yaml.Node):
        super().__init__(None, None, f"duplicate key {key!r}", again.start_mark)
        self.key = key
        self.mapping = mapping
        self.first = first
        self.again = again


#: most values a document may expand to through aliases (a "billion laughs" file of a few
#: hundred bytes expands to 9**9 values)
MAX_EXPANDED_VALUES = 1_000_000


class StrictSafeLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses duplicate mapping keys (PyYAML keeps the last) and
    reports a scalar its constructor cannot read (``!!timestamp x``, ``2001-13-45``, an
    int of 5,000 digits) as a YAML error instead of a ValueError/KeyError/AttributeError."""

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except yaml.YAMLError:
            raise
        except (ValueError, TypeError, KeyError, AttributeError, OverflowError) as err:
            text = node.value if isinstance(node, yaml.ScalarNode) else ""
            shown = text if len(text) <= 40 else text[:37] + "..."
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read {shown!r} as {_tag(node.tag)} "
                f"({str(err)[:80]})", node.start_mark) from None

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, yaml.Node] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<' merges may be overridden by explicit keys, as YAML says
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # the base class reports unhashable keys
                if key in seen:
                    raise _DuplicateKeyError(key, node, seen[key], key_node)
                seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def _node_path(root: yaml.Node, target: yaml.Node) -> str | None:
    """Field path of ``target`` inside ``root`` (first found), for messages."""
    seen: set[int] = set()
    stack: list[tuple[yaml.Node, tuple[Any, ...]]] = [(root, ())]
    while stack:
        node, loc = stack.pop()
        if node is target:
            return format_loc(loc)
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                label = k.value if isinstance(k, yaml.ScalarNode) else "?"
                stack.append((v, (*loc, label)))
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                stack.append((v, (*loc, i)))
    return None


def _expanded_values(root: yaml.Node, limit: int) -> int:
    """Values of the document with every alias expanded (capped at ``limit`` + 1; a node
    that contains itself, ``a: &a [*a]``, expands without end: ``limit`` + 1 at once)."""
    sizes: dict[int, int] = {}
    visiting: set[int] = set()      # nodes whose children are being counted
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes:
            continue
        if not done:
            if id(node) in visiting:
                return limit + 1
            visiting.add(id(node))
        if isinstance(node, yaml.MappingNode):
            kids = [n for pair in node.value for n in pair]
        elif isinstance(node, yaml.SequenceNode):
            kids = list(node.value)
        else:
            kids = []
        if done:
            sizes[id(node)] = min(limit + 1, 1 + sum(sizes.get(id(k), limit + 1)
                                                     for k in kids))
        else:
            stack.append((node, True))
            stack.extend((k, False) for k in kids if id(k) not in sizes)
    return sizes[id(root)]


def _tag(text: str) -> str:
    return text.replace("tag:yaml.org,2002:", "!!")


def _yaml_error(err: yaml.YAMLError, source: str, error_cls: type[InputError]) -> InputError:
    """One line for a PyYAML error: ``FILE: line N: reason, at column C``."""
    if isinstance(err, yaml.reader.ReaderError):
        return error_cls(f"not a UTF-8 YAML text file ({err.reason} at character "
                         f"{err.position})", file=source)
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    problem = getattr(err, "problem", None) or str(err)
    context = getattr(err, "context", None)
    if isinstance(err, yaml.constructor.ConstructorError) and "constructor for the tag" in (
            problem or ""):
        tag = _tag(problem.split("tag", 1)[-1].strip().strip("'"))
        reason = f"unsupported YAML tag {tag!r} (only plain YAML data is allowed)"
    elif isinstance(err, yaml.composer.ComposerError) and "single document" in (context or ""):
        reason = "more than one YAML document ('---'); a workspace file holds one"
    elif context:
        reason = f"YAML syntax error {context}: {problem}"
    else:
        reason = f"YAML syntax error: {problem}"
    if mark is not None:
        return error_cls(f"{reason}, at column {mark.column + 1}", file=source,
                         field=f"line {mark.line + 1}")
    return error_cls(reason, file=source)  # pragma: no cover - PyYAML errors carry a mark


def parse_yaml_text(text: str | bytes, *, source: str,
                    error_cls: type[InputError] = WorkspaceError) -> Any:
    """Parse one YAML document with :class:`StrictSafeLoader`; errors as ``error_cls``.

    Returns ``None`` for an empty document (only comments or whitespace).
    """
    try:
        loader = StrictSafeLoader(text)
    except yaml.YAMLError as err:  # the reader checks the first characters at once
        raise _yaml_error(err, source, error_cls) from None
    root = None
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        if _expanded_values(root, MAX_EXPANDED_VALUES) > MAX_EXPANDED_VALUES:
            raise error_cls(f"YAML aliases expand to more than {MAX_EXPANDED_VALUES:,} values",
                            file=source)
        return loader.construct_document(root)
    except _DuplicateKeyError as err:
        path = _node_path(root, err.mapping) if root is not None else None
        key = err.key if isinstance(err.key, str) else repr(err.key)
        field = f"{path}.{key}" if path else str(key)
        again, first = err.again.start_mark, err.first.start_mark
        raise error_cls(
            f"duplicate key at line {again.line + 1}, column {again.column + 1} (first at "
            f"line {first.line + 1}, column {first.column + 1})",
            file=source, field=field) from None
    except yaml.YAMLError as err:
        raise _yaml_error(err, source, error_cls) from None
    except RecursionError:
        raise error_cls("YAML nested too deeply", file=source) from None
    finally:
        loader.dispose()


def read_yaml(path: str | os.PathLike[str], *,
              error_cls: type[InputError] = WorkspaceError) -> Any:
    """Read and parse a YAML file safely; every problem is a one-line ``error_cls``.

    Usable for any prtv-bench YAML input (pass ``error_cls=ConfigError`` for configs).
    Returns ``None`` for an empty file.
    """
    source = str(path)
    p = Path(path)
    try:
        if p.is_dir():
            raise error_cls("is a directory, not a workspace file", file=source)
        with open(p, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise error_cls("file not found", file=source) from None
    except PermissionError:
        raise error_cls("cannot read: permission denied", file=source) from None
    except OSError as err:
        raise error_cls(f"cannot read: {err.strerror or err}", file=source) from None
    if len(data) > MAX_FILE_BYTES:
        raise error_cls(f"file too large (over {MAX_FILE_BYTES // 2**20} MiB)", file=source)
    return parse_yaml_text(data, source=source, error_cls=error_cls)


# ------------------------------------------------------------------ public API
def load_workspace(path: str | os.PathLike[str], condition: int | None = None) -> Workspace:
    """Load and validate a workspace file.

    ``condition`` picks the world of a generated workspace (default
    :data:`DEFAULT_CONDITION`); it is ignored for explicit workspaces. ``name`` defaults to
    the file stem; ``Workspace.source`` is ``str(path)``.
    """
    source = str(path)
    data = read_yaml(path)
    return workspace_from_spec(data, source=source, condition=condition,
                               default_name=Path(path).stem)


def workspace_from_spec(data: Any, *, source: str, condition: int | None = None,
                        default_name: str | None = None, field_prefix: str = "") -> Workspace:
    """Validate a parsed workspace mapping (the §1 form, ``generate:`` allowed).

    ``source`` names the origin in messages and becomes ``Workspace.source``;
    ``field_prefix`` (e.g. ``"workspace_spec"`` for a plan file, ``"workspaces[0]"`` for a
    config) is put in front of every field path. ``name`` defaults to ``default_name``,
    else ``"workspace"``.
    """
    try:
        return _build(data, source=source, condition=condition, default_name=default_name)
    except WorkspaceError as err:
        raise _located(err, source, field_prefix) from None


def workspace_conditions_required(path_or_spec: str | os.PathLike[str] | Mapping[str, Any],
                                  *, source: str | None = None,
                                  field_prefix: str = "") -> bool:
    """True when the workspace is generated, i.e. its obstacles depend on the condition.

    Accepts a file path or a parsed mapping; the structure is validated (a bad file raises
    :class:`WorkspaceError`), the obstacles are not generated. ``source`` and
    ``field_prefix`` locate a mapping's problems as :func:`workspace_from_spec` does
    (default: ``workspace``, no prefix).
    """
    if isinstance(path_or_spec, Mapping):
        data: Any = path_or_spec
        source = source or "workspace"
    else:
        source = str(path_or_spec)
        data = read_yaml(path_or_spec)
    try:
        return bool(_validate_structure(data, source).generate)
    except WorkspaceError as err:
        raise _located(err, source, field_prefix) from None


# ------------------------------------------------------------------ validation
def _located(err: WorkspaceError, source: str, prefix: str) -> WorkspaceError:
    field = err.field
    if prefix:
        if not field:
            field = prefix
        elif field.startswith("["):
            field = prefix + field
        else:
            field = f"{prefix}.{field}"
    return WorkspaceError(err.reason, file=err.file or source, field=field)


def _validate_structure(data: Any, source: str) -> WorkspaceSpec:
    if data is None:
        raise WorkspaceError("empty file (expected a mapping with bounds, start and goal)",
                             file=source)
    if not isinstance(data, Mapping):
        raise WorkspaceError(f"the top level must be a mapping (bounds, start, goal, "
                             f"obstacles), got {show(data)}", file=source)
    try:
        return WorkspaceSpec.model_validate(dict(data))
    except ValidationError as err:
        try:
            field, reason = describe_validation_error(err)
        except Exception:  # noqa: BLE001 - dressing a message must never hide the problem
            first = err.errors(include_url=False)[0]
            field, reason = format_loc(first["loc"]), str(first["msg"])
        if isinstance(data.get("generate"), Mapping) and field.startswith("generate[0]"):
            field = "generate" + field[len("generate[0]"):]
        raise WorkspaceError(reason, file=source, field=field) from None
    except RecursionError:  # pragma: no cover - self-referencing YAML anchors
        raise WorkspaceError("nested too deeply", file=source) from None


def _check_condition(condition: Any) -> int | None:
    if condition is None:
        return None
    if isinstance(condition, bool) or not isinstance(condition, (int, np.integer)):
        raise WorkspaceError(f"must be a non-negative integer, got {show(condition)}",
                             field="condition")
    if not 0 <= int(condition) <= MAX_SEED:
        raise WorkspaceError(f"must be a non-negative integer, got {condition}",
                             field="condition")
    return int(condition)


def _interval(values: list[float], field: str, what: str) -> tuple[float, float]:
    lo, hi = float(values[0]), float(values[1])
    if lo == hi:
        raise WorkspaceError(f"zero {what}: min and max are both {lo:g}", field=field)
    if lo > hi:
        raise WorkspaceError(f"inverted: min {lo:g} > max {hi:g}", field=field)
    return lo, hi


def _xy(values: list[float]) -> tuple[float, float]:
    return float(values[0]), float(values[1])


def _obstacle(spec: CircleSpec | RectangleSpec | PolygonSpec, field: str) -> Obstacle:
    if isinstance(spec, CircleSpec):
        return Circle(center=_xy(spec.center), radius_m=float(spec.radius))
    if isinstance(spec, RectangleSpec):
        lo, hi = _xy(spec.min), _xy(spec.max)
        for axis, a, b in (("x", lo[0], hi[0]), ("y", lo[1], hi[1])):
            if a == b:
                raise WorkspaceError(f"zero {'width' if axis == 'x' else 'height'}: min and "
                                     f"max {axis} are both {a:g}", field=f"{field}.max")
            if a > b:
                raise WorkspaceError(f"inverted: min {axis} {a:g} > max {axis} {b:g}",
                                     field=f"{field}.max")
        return Rectangle(min=lo, max=hi)
    points = tuple(_xy(p) for p in spec.points)
    poly = shapely.Polygon(points)
    if not shapely.MultiPoint(points).convex_hull.area > 0:
        raise WorkspaceError("zero area (the points are collinear or coincide)",
                             field=f"{field}.points")
    if not poly.is_valid:
        raise WorkspaceError(f"not a simple polygon: {_validity_reason(poly)}",
                             field=f"{field}.points")
    if not poly.area > 0:  # pragma: no cover - a valid polygon has an area
        raise WorkspaceError("zero area", field=f"{field}.points")
    return PolygonObstacle(points=points)


def _validity_reason(poly: shapely.Polygon) -> str:
    """``Self-intersection[5 5]`` -> ``self-intersection at [5, 5]``."""
    text = shapely.is_valid_reason(poly)
    if "[" in text and text.endswith("]"):
        what, where = text[:-1].split("[", 1)
        coords = ", ".join(f"{float(v):g}" for v in where.split())
        text = f"{what.strip()} at [{coords}]"
    return text[:1].lower() + text[1:]


def _covering(obstacle: Obstacle, p: tuple[float, float]) -> bool:
    """True when ``p`` is inside or on ``obstacle``."""
    if isinstance(obstacle, Circle):
        return math.hypot(p[0] - obstacle.center[0], p[1] - obstacle.center[1]) \
            <= obstacle.radius_m
    if isinstance(obstacle, Rectangle):
        return (obstacle.min[0] <= p[0] <= obstacle.max[0]
                and obstacle.min[1] <= p[1] <= obstacle.max[1])
    return bool(shapely.intersects(obstacle.geometry(), shapely.Point(p)))


_KIND = {Circle: "circle", Rectangle: "rectangle", PolygonObstacle: "polygon"}


def _describe_obstacle(o: Obstacle) -> str:
    if isinstance(o, Circle):
        return f"circle centre [{o.center[0]:g}, {o.center[1]:g}] radius {o.radius_m:g}"
    if isinstance(o, Rectangle):
        return f"rectangle [{o.min[0]:g}, {o.min[1]:g}]-[{o.max[0]:g}, {o.max[1]:g}]"
    return f"polygon of {len(o.points)} points"


def _build(data: Any, *, source: str, condition: Any, default_name: str | None) -> Workspace:
    condition = _check_condition(condition)
    spec = _validate_structure(data, source)

    name = spec.name if spec.name is not None else (default_name or "workspace")
    if spec.name is not None:
        bad = (not name.strip() or name != name.strip() or len(name) > _NAME_MAX
               or any(c in name for c in "/\\") or any(ord(c) < 32 for c in name)
               or any(0xD800 <= ord(c) <= 0xDFFF for c in name))
        if bad:
            raise WorkspaceError(
                f"must be a non-empty name (at most {_NAME_MAX} characters, no '/', '\\', "
                f"control characters or surrounding spaces), got {show(spec.name)}",
                field="name")

    x_min, x_max = _interval(spec.bounds.x, "bounds.x", "width")
    y_min, y_max = _interval(spec.bounds.y, "bounds.y", "height")
    bounds = Bounds(x_min=x_min, x_max=x_max, y_min=y_min, y_max=y_max)

    labelled: list[tuple[str, Obstacle]] = []
    for i, ob in enumerate(spec.obstacles):
        labelled.append((f"obstacles[{i}]", _obstacle(ob, f"obstacles[{i}]")))

    start, goal = _xy(spec.start), _xy(spec.goal)
    for key, p in (("start", start), ("goal", goal)):
        if not bounds.contains(np.array([p]))[0]:
            raise WorkspaceError(
                f"[{p[0]:g}, {p[1]:g}] is outside the bounds x [{x_min:g}, {x_max:g}], "
                f"y [{y_min:g}, {y_max:g}]", field=key)

    generated = bool(spec.generate)
    if generated:
        seeds: dict[int, int] = {}
        for i, gen in enumerate(spec.generate):
            if gen.seed in seeds:
                raise WorkspaceError(
                    f"{gen.seed} is also the seed of generate[{seeds[gen.seed]}]; give each "
                    f"generator its own seed (equal seeds share one random stream)",
                    field=f"generate[{i}].seed")
            seeds[gen.seed] = i
            where = "generate" if isinstance(data.get("generate"), Mapping) else f"generate[{i}]"
            ranges = ("center_x", "center_y", "radius") \
                if isinstance(gen, RandomCirclesSpec) else ()
            for key in ranges:
                lo, hi = getattr(gen, key)
                if lo > hi:
                    raise WorkspaceError(f"inverted: low {lo:g} > high {hi:g}",
                                         field=f"{where}.{key}")
        cond = DEFAULT_CONDITION if condition is None else condition
        for i, gen in enumerate(spec.generate):
            where = "generate" if isinstance(data.get("generate"), Mapping) else f"generate[{i}]"
            made = generate(gen, condition=cond, avoid=[start, goal], field=where,
                            bounds=bounds, start=start, goal=goal)
            labelled += [(f"{where} {_KIND[type(o)]} {k} (condition {cond})", o)
                         for k, o in enumerate(made)]
    else:
        cond = None

    for key, p in (("start", start), ("goal", goal)):
        for label, ob in labelled:
            if _covering(ob, p):
                raise WorkspaceError(
                    f"[{p[0]:g}, {p[1]:g}] is inside {label} ({_describe_obstacle(ob)})",
                    field=key)

    return Workspace(name=name, bounds=bounds, start=start, goal=goal,
                     obstacles=tuple(o for _, o in labelled), condition=cond, source=source)
