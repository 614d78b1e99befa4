"""The error messages of a run config: a pydantic ``ValidationError`` or a resolution
error turned into one :class:`~prtv_bench.errors.ConfigError` ``FILE: FIELD: REASON (line
N)`` in plain words (the field as ``planners[1].parameters.alpha``, the line of the YAML
node it names). The words are :func:`prtv_bench.messages.describe_error`'s, the describer of
every input, with the run config's vocabulary (:data:`CONFIG_DIALECT`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import yaml
from pydantic import ValidationError

from prtv_bench.errors import ConfigError, InputError
from prtv_bench.messages import Dialect, describe_error, format_loc, parse_loc, show
from prtv_bench.runner.config_models import (
    BackendModel,
    CountRange,
    PlannerItem,
    RunConfigModel,
    SweepModel,
    WorkspaceItem,
)

__all__ = ["CONFIG_DIALECT", "describe_config_error", "format_loc", "line_of", "line_suffix",
           "located", "parse_loc", "validation_error"]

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


def _allowed_keys(loc: tuple[Any, ...]) -> list[str] | None:
    """Allowed keys of the mapping at the raw location ``loc``, for 'unknown key'."""
    models = {(): RunConfigModel, ("workspaces", 0): WorkspaceItem,
              ("planners", 0): PlannerItem, ("sweep",): SweepModel,
              ("backend",): BackendModel,
              ("seeds",): CountRange, ("workspaces", 0, "conditions"): CountRange}
    key = tuple(0 if isinstance(p, int) else p for p in _strip_tags(loc))
    model = models.get(key)
    return list(model.model_fields) if model else None


def _special(etype: str, loc: tuple[Any, ...], value: Any,
             ctx: Mapping[str, Any]) -> tuple[tuple[Any, ...], str] | None:
    """The run config's own wording: ``jobs``, ``simulate`` and list lengths."""
    if loc[:1] == ("jobs",):
        return ("jobs",), f"must be a positive integer or 'auto', got {show(value)}"
    if loc[:1] == ("simulate",) and not (len(loc) > 2 and isinstance(loc[2], int)):
        return ("simulate",), ("must be true, false or a list of planner names, got "
                               f"{show(value)}")
    if etype == "too_short":
        return loc, "must not be empty"
    if etype == "too_long":
        return loc, f"too many entries (at most {ctx.get('max_length')})"
    if etype == "union_tag_invalid":  # pragma: no cover - discriminators are total
        return loc, "has the wrong form"
    return None


#: the run config's vocabulary for :func:`prtv_bench.messages.describe_error`
CONFIG_DIALECT = Dialect(strip_tags=_strip_tags, allowed_keys=_allowed_keys,
                         special=_special, prefer_unknown_key=True, count_more=True)


def describe_config_error(err: ValidationError) -> tuple[tuple[Any, ...], str]:
    """(location, reason) of the first problem of a pydantic error, in plain words."""
    return describe_error(err, CONFIG_DIALECT)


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
