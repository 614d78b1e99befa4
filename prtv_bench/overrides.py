"""Validated overrides of frozen parameter dataclasses (shared by planner and locomotion
parameters): the one place a YAML mapping becomes typed parameter values."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from prtv_bench.errors import ConfigError


class Overridable:
    """Mixin for a frozen dataclass whose ``__post_init__`` validates its fields."""

    #: field path prefix used in error messages when the caller gives none
    override_where = "parameters"

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready mapping of every parameter (tuples as lists)."""
        out = dataclasses.asdict(self)  # type: ignore[call-overload]
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    def with_overrides(self, overrides: Mapping[str, Any] | None, *,
                       where: str | None = None):
        """Return a copy with ``overrides`` applied, each value checked and coerced.

        Unknown names, wrong types and non-finite numbers raise :class:`ConfigError` naming
        ``where.<name>``; so do values the dataclass's own validation refuses.
        """
        where = where or self.override_where
        if not overrides:
            return self
        if not isinstance(overrides, Mapping):
            raise ConfigError("must be a mapping of parameter names to values", field=where)
        known = set(self.names())
        changes: dict[str, Any] = {}
        for name, value in overrides.items():
            path = f"{where}.{name}"
            if name not in known:
                raise ConfigError(
                    f"unknown parameter (known: {', '.join(sorted(known))})", field=path)
            changes[name] = coerce_value(value, getattr(self, name), path)
        try:
            return dataclasses.replace(self, **changes)  # type: ignore[type-var]
        except ConfigError as err:
            raise ConfigError(err.reason, field=f"{where}.{err.field}") from None

    def _check_signs(self, positive: list[str], non_negative: list[str]) -> None:
        """Raise ConfigError for the first named field that is not > 0 (resp. >= 0)."""
        for name in positive:
            if not getattr(self, name) > 0:
                raise ConfigError(f"must be > 0, got {getattr(self, name)!r}", field=name)
        for name in non_negative:
            if not getattr(self, name) >= 0:
                raise ConfigError(f"must be >= 0, got {getattr(self, name)!r}", field=name)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]


def coerce_value(value: Any, default: Any, path: str) -> Any:
    """Coerce a YAML value to the type of the default, refusing lossy or odd values."""
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"must be a string, got {value!r}", field=path)
        return value
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"must be true or false, got {value!r}", field=path)
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"must be an integer, got {value!r}", field=path)
        if isinstance(value, float) and not math.isfinite(value) or value != int(value):
            raise ConfigError(f"must be an integer, got {value!r}", field=path)
        if abs(int(value)) > 2**63 - 1:
            digits = len(str(abs(int(value))))
            raise ConfigError(f"must be an integer within ±2**63, got one of {digits} digits",
                              field=path)
        return int(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"must be a number, got {value!r}", field=path)
        try:
            number = float(value)
        except OverflowError:
            raise ConfigError(f"must be a finite number, got an integer of {len(str(value))} "
                              f"digits", field=path) from None
        if not math.isfinite(number):
            raise ConfigError(f"must be finite, got {value!r}", field=path)
        return number
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ConfigError(f"must be a list of {len(default)} numbers, got {value!r}",
                              field=path)
        return tuple(coerce_value(v, d, f"{path}[{i}]") for i, (v, d) in
                     enumerate(zip(value, default, strict=True)))
    raise ConfigError(f"cannot set this parameter to {value!r}", field=path)
