"""The one parameter system: strict, frozen pydantic models whose fields carry their unit
in their name, their description, their coercion and their range rules
(:class:`ParamsModel`; :class:`~prtv_bench.params.PlannerParams`,
:class:`~prtv_bench.locomotion.params.LocomotionParams` and
:class:`~prtv_bench.peers.ompl.OmplParams` are its models).

A YAML mapping becomes parameters only through :meth:`ParamsModel.with_overrides`; a copy
with a few values changed only through :meth:`ParamsModel.replace`. Both validate, and every
problem is one :class:`~prtv_bench.errors.ConfigError` naming the field
(``parameters.alpha``, ``locomotion.node_masses_kg[2]``); the words come from the
validators (:func:`prtv_bench.messages.problem`) through the one describer
(:func:`prtv_bench.messages.describe_error`).

Coercion (the field types below): a number field takes an int or a float, never a
boolean, and refuses non-finite values and ints too large for a float; an integer field
takes an int or an integral float, within ±2**63; a list field takes a list (or tuple) of
exactly its length. When several values are wrong, the one reported is the first given
among those of the wrong type, else among those out of range, else the first rule across
fields that fails.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Annotated, Any, ClassVar, TypeVar

from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError
from pydantic_core import PydanticCustomError, core_schema

from prtv_bench.errors import ConfigError
from prtv_bench.messages import describe_error, format_loc, problem, problem_sort_key

_INT_LIMIT = 2**63 - 1
_P = TypeVar("_P", bound="ParamsModel")


# ------------------------------------------------------------------ coercion (type phase)
def int_digits(value: int) -> int:
    """Decimal digits of ``abs(value)`` (estimated past Python's int-to-text limit)."""
    try:
        return len(str(abs(value)))
    except ValueError:  # over sys.get_int_max_str_digits()
        return int(abs(value).bit_length() * math.log10(2)) + 1


def as_float(value: Any) -> float:
    """A number: an int or a float (not a boolean), finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise problem(f"must be a number, got {value!r}", phase=0)
    try:
        number = float(value)
    except OverflowError:
        raise problem(f"must be a finite number, got an integer of {int_digits(value)} digits",
                      phase=0) from None
    if not math.isfinite(number):
        raise problem(f"must be finite, got {value!r}", phase=0)
    return number


def as_int(value: Any) -> int:
    """An integer: an int or an integral float (not a boolean), within ±2**63."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise problem(f"must be an integer, got {value!r}", phase=0)
    if isinstance(value, float) and not math.isfinite(value) or value != int(value):
        raise problem(f"must be an integer, got {value!r}", phase=0)
    if abs(int(value)) > _INT_LIMIT:
        raise problem(f"must be an integer within ±2**63, got one of {int_digits(int(value))} "
                      f"digits", phase=0)
    return int(value)


def as_bool(value: Any) -> bool:
    if not isinstance(value, bool):
        raise problem(f"must be true or false, got {value!r}", phase=0)
    return value


def as_str(value: Any) -> str:
    if not isinstance(value, str):
        raise problem(f"must be a string, got {value!r}", phase=0)
    return value


def as_floats(count: int) -> Callable[[Any], tuple[float, ...]]:
    """Coercion to a tuple of exactly ``count`` numbers (from a list or a tuple)."""
    def coerce(value: Any) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != count:
            raise problem(f"must be a list of {count} numbers, got {value!r}", phase=0)
        out = []
        for i, item in enumerate(value):
            try:
                out.append(as_float(item))
            except PydanticCustomError as err:
                raise problem(str(err.context["reason"]), loc=(i,), phase=0) from None
        return tuple(out)

    return coerce


class JsonSchema:
    """Annotated metadata: JSON Schema keywords of a field (for editors), no validation."""

    def __init__(self, **keywords: Any):
        self.keywords = keywords

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict[str, Any]:
        out = handler(schema)
        out.update(self.keywords)
        return out


class Rule(JsonSchema):
    """Annotated metadata: a range rule of a field, checked after its coercion.

    ``ok(value)`` false raises ``message`` (``{v!r}`` is the coerced value; a callable gets
    the value); ``keywords`` say the same in JSON Schema (``exclusiveMinimum=0``)."""

    def __init__(self, ok: Callable[[Any], bool], message: str | Callable[[Any], str],
                 **keywords: Any):
        super().__init__(**keywords)
        self.ok = ok
        self.message = message

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> Any:
        return core_schema.no_info_after_validator_function(self._check, handler(source))

    def _check(self, value: Any) -> Any:
        if not self.ok(value):
            text = self.message(value) if callable(self.message) else \
                self.message.format(v=value)
            raise problem(text, phase=1)
        return value


#: field types (coercion of a YAML value; add rules as further Annotated metadata)
Float = Annotated[float, BeforeValidator(as_float)]
Int = Annotated[int, BeforeValidator(as_int)]
Bool = Annotated[bool, BeforeValidator(as_bool)]
Text = Annotated[str, BeforeValidator(as_str)]


def Floats(count: int) -> Any:
    """A tuple of exactly ``count`` numbers."""
    return Annotated[tuple[float, ...], BeforeValidator(as_floats(count)),
                     JsonSchema(minItems=count, maxItems=count)]


# ------------------------------------------------------------------ rules (range phase)
POSITIVE = Rule(lambda v: v > 0, "must be > 0, got {v!r}", exclusiveMinimum=0)
NON_NEGATIVE = Rule(lambda v: v >= 0, "must be >= 0, got {v!r}", minimum=0)


def greater_than(bound: float, text: str) -> Rule:
    return Rule(lambda v: v > bound, f"must be > {text}, got {{v!r}}", exclusiveMinimum=bound)


def at_least(bound: float, text: str) -> Rule:
    return Rule(lambda v: v >= bound, f"must be >= {text}, got {{v!r}}", minimum=bound)


def at_most(bound: float, text: str) -> Rule:
    return Rule(lambda v: v <= bound, f"must be <= {text}, got {{v!r}}", maximum=bound)


def below(bound: float, message: str) -> Rule:
    return Rule(lambda v: v < bound, message, exclusiveMaximum=bound)


def within(interval: str, *, unit: str = "") -> Rule:
    """``within("(0, 1]")``: the value in that interval (brackets closed, parentheses
    open)."""
    lo_text, hi_text = interval[1:-1].split(",")
    lo, hi = float(lo_text), float(hi_text)
    lo_open, hi_open = interval[0] == "(", interval[-1] == ")"

    def ok(v: float) -> bool:
        return (lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi)

    keywords = {"exclusiveMinimum" if lo_open else "minimum": _number(lo),
                "exclusiveMaximum" if hi_open else "maximum": _number(hi)}
    return Rule(ok, f"must be in {interval}{unit}, got {{v!r}}", **keywords)


def one_of(choices: tuple[str, ...]) -> Rule:
    return Rule(lambda v: v in choices, f"must be one of {', '.join(choices)}, got {{v!r}}",
                enum=list(choices))


def _number(x: float) -> float | int:
    return int(x) if x == int(x) else x


# ------------------------------------------------------------------ the models' base
class ParamsModel(BaseModel):
    """A strict, frozen parameter model: hashable, picklable, equal when every value is.

    Constructing one (``PlannerParams(alpha=0.4)``) validates like :meth:`with_overrides`
    but names the bare field in errors.
    """

    # defer_build: a model's validator is built when it first validates, so a command
    # pays only for the models it uses (`plan`: 0.97 of the start-up, benchmarks/startup.py)
    model_config = ConfigDict(strict=True, frozen=True, extra="forbid", defer_build=True)

    #: field path prefix of errors when :meth:`with_overrides` is given no ``where``
    override_where: ClassVar[str] = "parameters"
    #: what an unknown name is called in errors ("unknown parameter (known: ...)")
    kind: ClassVar[str] = "parameter"

    def __init__(self, **values: Any):
        known = type(self).model_fields
        for name in values:
            if name not in known:
                raise ConfigError(self._unknown(), field=name)
        try:
            super().__init__(**values)
        except ValidationError as err:
            loc, reason = describe_error(err, order=problem_sort_key(list(values)))
            raise ConfigError(reason, field=format_loc(loc)) from None

    @classmethod
    def names(cls) -> list[str]:
        """Every parameter name, in declaration order."""
        return list(cls.model_fields)

    @classmethod
    def _unknown(cls) -> str:
        return f"unknown {cls.kind} (known: {', '.join(sorted(cls.model_fields))})"

    @classmethod
    def coerce(cls, name: str, value: Any, *, path: str | None = None) -> Any:
        """``value`` as parameter ``name`` takes it (its type's coercion, no range rule);
        a ConfigError naming ``path`` (default ``name``) when it cannot."""
        try:
            for meta in cls.model_fields[name].metadata:
                if isinstance(meta, BeforeValidator):
                    value = meta.func(value)  # type: ignore[call-arg]
        except PydanticCustomError as err:
            where = path or name
            index = "".join(f"[{i}]" for i in err.context.get("loc", ()))
            raise ConfigError(str(err.context["reason"]), field=where + index) from None
        return value

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready mapping of every parameter in declaration order (tuples as
        lists)."""
        out = {}
        for name in type(self).model_fields:
            value = getattr(self, name)
            out[name] = list(value) if isinstance(value, tuple) else value
        return out

    def replace(self: _P, **changes: Any) -> _P:
        """A copy with ``changes`` applied, validated like a new instance (errors name the
        bare field)."""
        if not changes:
            return self
        rest = {k: getattr(self, k) for k in type(self).model_fields if k not in changes}
        return type(self)(**changes, **rest)

    def with_overrides(self: _P, overrides: Mapping[str, Any] | None, *,
                       where: str | None = None) -> _P:
        """A copy with ``overrides`` (a YAML mapping) applied, each value coerced and
        checked; every problem is a :class:`ConfigError` naming ``where.<name>``."""
        where = where or self.override_where
        if not overrides:
            return self
        if not isinstance(overrides, Mapping):
            raise ConfigError(f"must be a mapping of {self.kind} names to values", field=where)
        known = type(self).model_fields
        changes: dict[str, Any] = {}
        for name, value in overrides.items():
            path = f"{where}.{name}"
            if name not in known:
                raise ConfigError(self._unknown(), field=path)
            changes[name] = self.coerce(name, value, path=path)
        try:
            return self.replace(**changes)
        except ConfigError as err:
            raise ConfigError(err.reason, field=f"{where}.{err.field}") from None
