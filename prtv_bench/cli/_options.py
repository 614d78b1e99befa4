"""Option parsing shared by several commands."""

from __future__ import annotations

from prtv_bench.errors import ConfigError


def parse_set_options(values: tuple[str, ...]) -> dict:
    """``--set name=value`` pairs, values parsed as YAML scalars (0.4, true, [0.8, 1.2])."""
    import yaml

    out = {}
    for item in values:
        name, sep, raw = item.partition("=")
        if not sep or not name.strip():
            raise ConfigError(f"expected NAME=VALUE, got {item!r}", field="--set")
        try:
            out[name.strip()] = yaml.safe_load(raw)
        except (yaml.YAMLError, ValueError, TypeError, KeyError, AttributeError,
                RecursionError):
            shown = raw if len(raw) <= 40 else raw[:37] + "..."
            raise ConfigError(f"cannot parse value {shown!r}", field=f"--set {name}") from None
    return out
