"""The error messages of a run config: a pydantic ``ValidationError`` or a resolution
error turned into one :class:`~prtv_bench.errors.ConfigError` ``FILE: FIELD: REASON (line
N)`` in plain words (the field as ``planners[1].parameters.alpha``, the line of the YAML
node it names).
"""

from __future__ import annotations

import re
from typing import Any

import yaml
from pydantic import ValidationError

from prtv_bench.errors import ConfigError, InputError
from prtv_bench.runner.config_models import (
    BackendModel,
    CountRange,
    PlannerItem,
    RunConfigModel,
    SweepModel,
    WorkspaceItem,
)
from prtv_bench.workspace.schema import describe_common_error, show

_TAGS = {"shorthand", "mapping", "list", "range"}


def validation_error(err: ValidationError, *, text: str, source: str) -> ConfigError:
    """The ConfigError of the first problem of a pydantic error of the file ``source``
    (``text``: its YAML, for the line number)."""
    loc, reason = describe_config_error(err)
    return ConfigError(reason + line_suffix(text, loc), file=source, field=format_loc(loc))


def located(err: InputError, *, text: str, source: str) -> InputError:
    """A resolution error (a field, no file) as an error of the file ``source``, with the
    line of its field."""
    loc = parse_loc(err.field or "")
    return type(err)(err.reason + line_suffix(text, loc), file=source, field=err.field)


def _strip_tags(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    return tuple(p for p in loc if not (isinstance(p, str) and p in _TAGS))


def format_loc(loc: tuple[Any, ...]) -> str:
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


def parse_loc(text: str) -> tuple[Any, ...]:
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


def line_suffix(text: str, loc: tuple[Any, ...]) -> str:
    line = line_of(text, loc)
    return f" (line {line})" if line else ""


def line_of(text: str, loc: tuple[Any, ...]) -> int | None:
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
