"""The wording of every input error: one ``(field path, reason)`` for a pydantic
``ValidationError`` of any input model (workspace file, run config, planner, locomotion and
OMPL parameters), and the shared pieces of every message (:func:`show`, :func:`format_loc`).

:func:`describe_error` is the one describer. A file format adds only its own vocabulary as a
:class:`Dialect` (``workspace.schema.WORKSPACE_DIALECT``,
``runner.config_errors.CONFIG_DIALECT``): which discriminator tags to drop from locations,
which keys a mapping allows, how a list of the wrong length or a number of the wrong kind
is worded there. A validator of any model reports a problem in its own words with
:func:`problem`; the describer passes those words through unchanged.

No project imports: every layer may use this module.
"""

from __future__ import annotations

import math
import re
import reprlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic_core import PydanticCustomError

#: error type of :func:`problem`: a reason the validator worded itself
PROBLEM = "prtv_problem"

_repr = reprlib.Repr()
_repr.maxstring = 40
_repr.maxother = 40
_repr.maxlist = 4
_repr.maxdict = 4
_repr.maxlevel = 2


def problem(reason: str, *, loc: tuple[Any, ...] = (), phase: int = 1) -> PydanticCustomError:
    """A validation problem worded by the validator (raise it inside a pydantic validator).

    ``loc`` is appended to the location pydantic reports (a list index, or for a model
    validator the field it blames). ``phase`` orders problems of one input when only the
    first is reported: 0 the value's type, 1 its range, 2 a rule across fields.
    """
    return PydanticCustomError(PROBLEM, "{reason}", {"reason": reason, "loc": tuple(loc),
                                                     "phase": phase})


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
    """``('obstacles', 2, 'radius')`` -> ``obstacles[2].radius``. A key that is empty or not
    printable (a line break) is quoted, so the path stays on one line, and a key of over 60
    characters is shortened."""
    out = ""
    for part in loc:
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        else:
            text = str(part)
            if not text.isprintable() or not text or len(text) > 60:
                text = _repr.repr(text) if len(text) > 60 else repr(text)
            out += f".{text}" if out else text
    return out


def parse_loc(text: str) -> tuple[Any, ...]:
    """``planners[1].parameters.alpha`` -> ``('planners', 1, 'parameters', 'alpha')``."""
    out: list[Any] = []
    for name, idx in re.findall(r"([^.\[\]]+)|\[(\d+)\]", text):
        out.append(int(idx) if idx else name)
    return tuple(out)


def key_text(key: Any) -> Any:
    """An unknown key as a location part: a string as it is (:func:`format_loc` quotes it
    where needed), anything else (a number or a boolean as a YAML key) as its short repr."""
    return key if isinstance(key, str) else _repr.repr(key)


_COMPARISONS = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge"),
                "less_than": ("<", "lt"), "less_than_equal": ("<=", "le")}


def describe_common_error(etype: str, value: Any, ctx: Mapping[str, Any]) -> str | None:
    """The reason for the pydantic error types every input is worded the same way; ``None``
    for any other type."""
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


_NUMERIC_TEXT = re.compile(r"^\s*[-+]?(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?\s*$")


def number_hint(value: Any) -> str | None:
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


def _no_tags(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    return loc


def _no_keys(loc: tuple[Any, ...]) -> Sequence[str] | None:
    return None


def _no_special(etype: str, loc: tuple[Any, ...], value: Any,
                ctx: Mapping[str, Any]) -> tuple[tuple[Any, ...], str] | None:
    return None


@dataclass(frozen=True)
class Dialect:
    """The vocabulary of one input format for :func:`describe_error`.

    - ``strip_tags(loc)``: the location without the discriminator tags pydantic inserts.
    - ``allowed_keys(loc)``: the keys the mapping at the raw location ``loc`` allows (for
      "unknown key (allowed: ...)"), ``None`` when unknown.
    - ``special(etype, loc, value, ctx)``: ``(location, reason)`` for an error this format
      words its own way (``loc`` already stripped), ``None`` for the common wording.
    - ``prefer_unknown_key``: report a misspelt key before the "missing" error it causes.
    - ``count_more``: append the other problems, "(and N more problems: FIELD: REASON;
      ...)" (:func:`more_problems`).
    """

    strip_tags: Callable[[tuple[Any, ...]], tuple[Any, ...]] = _no_tags
    allowed_keys: Callable[[tuple[Any, ...]], Sequence[str] | None] = _no_keys
    special: Callable[[str, tuple[Any, ...], Any, Mapping[str, Any]],
                      tuple[tuple[Any, ...], str] | None] = _no_special
    prefer_unknown_key: bool = False
    count_more: bool = False


PLAIN = Dialect()


def describe_error(err: Any, dialect: Dialect = PLAIN, *,
                   order: Callable[[Mapping[str, Any]], Any] | None = None,
                   ) -> tuple[tuple[Any, ...], str]:
    """``(location, reason)`` of the first problem of the pydantic ``ValidationError``
    ``err``, in plain words (``format_loc`` makes the location a field path).

    The first problem is the first pydantic lists (a misspelt key first, with
    ``dialect.prefer_unknown_key``), or the smallest by ``order`` (a sort key of one error
    of ``err.errors()``) when given.
    """
    errors = err.errors(include_url=False)
    if order is not None:
        first = min(errors, key=order)
    elif dialect.prefer_unknown_key:
        first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    else:
        first = errors[0]
    loc, reason = describe_one(first, dialect)
    if dialect.count_more and len(errors) > 1:
        seen = {(loc, reason)}
        others = []
        for e in errors:
            if e is first:
                continue
            item = describe_one(e, dialect)
            if item not in seen:        # a union type reports one value once per branch
                seen.add(item)
                others.append(item)
        reason += more_problems(others)
    return loc, reason


#: how many further problems of one input a message names (the rest are counted)
MORE_LISTED = 3


def more_problems(others: Sequence[tuple[tuple[Any, ...], str]]) -> str:
    """``" (and 2 more problems: obstacles[1].radius: must be > 0; seeds: ...)"``: every
    problem of an input is reported at once, on the one line of the first; the first
    :data:`MORE_LISTED` by their field and reason (a long "(allowed: ...)" list dropped),
    the rest counted."""
    if not others:
        return ""
    shown = []
    for loc, reason in others[:MORE_LISTED]:
        short = re.sub(r" \((allowed|known): [^)]*\)", "", reason)
        shown.append(f"{format_loc(loc)}: {short}" if loc else short)
    rest = len(others) - len(shown)
    tail = f"; and {rest} more" if rest > 0 else ""
    n = len(others)
    return f" (and {n} more problem{'s' if n > 1 else ''}: {'; '.join(shown)}{tail})"


def _did_you_mean(key: Any, allowed: Sequence[str]) -> str:
    """``"; did you mean 'parameters'?"`` for a misspelt key, else ``""``."""
    import difflib

    close = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.75)
    return f"; did you mean {close[0]!r}?" if close else ""


def describe_one(error: Mapping[str, Any], dialect: Dialect = PLAIN,
                 ) -> tuple[tuple[Any, ...], str]:
    """``(location, reason)`` of one entry of ``ValidationError.errors()``."""
    raw = tuple(error["loc"])
    etype, value, ctx = error["type"], error.get("input"), error.get("ctx") or {}
    loc = dialect.strip_tags(raw)
    if etype == PROBLEM:
        return loc + tuple(ctx.get("loc", ())), str(ctx["reason"])
    if etype == "extra_forbidden":
        allowed = dialect.allowed_keys(raw[:-1])
        reason = "unknown key" + (f" (allowed: {', '.join(allowed)})" if allowed else "") \
            + _did_you_mean(raw[-1], allowed or [])
        return dialect.strip_tags(raw[:-1]) + (key_text(raw[-1]),), reason
    if etype == "missing":
        return loc, "missing required key"
    special = dialect.special(etype, loc, value, ctx)
    if special is not None:
        return special
    if etype in ("float_type", "float_parsing"):
        return loc, f"must be a number, got {show(value)}"
    common = describe_common_error(etype, value, ctx)
    if common is not None:
        return loc, common
    return loc, str(error.get("msg", "invalid value")).removeprefix("Value error, ")


def problem_sort_key(given: Sequence[str]) -> Callable[[Mapping[str, Any]], tuple[int, int]]:
    """Sort key of :func:`describe_error` for a model built from the fields ``given`` (in
    the order given): a value's type before its range before a rule across fields, then
    the field given first."""
    position = {name: i for i, name in enumerate(given)}

    def key(error: Mapping[str, Any]) -> tuple[int, int]:
        ctx = error.get("ctx") or {}
        phase = ctx.get("phase", 1) if error["type"] == PROBLEM else 0
        loc = tuple(error["loc"]) + tuple(ctx.get("loc", ()))
        return phase, position.get(loc[0] if loc else "", len(position))

    return key
