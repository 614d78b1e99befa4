"""Option parsing shared by several commands.

``--set`` and ``--grid`` values are YAML, read by the same hardened reader as every input
file (:func:`prtv_bench.workspace.loader.parse_yaml_text`: no tags, no duplicate keys, no
alias bombs, bounded nesting); every problem is one :class:`ConfigError` naming the option
and the parameter (``--set alpha``). The reader is imported only when an option is given,
so ``--help`` stays fast.
"""

from __future__ import annotations

from typing import Any

from prtv_bench.errors import ConfigError, InputError


def _refers_to_itself(text: str) -> bool:
    """Whether a YAML alias of ``text`` names a collection it is inside (``&a [*a]``).

    Nesting deeper than the reader can compose (two frames a level) is left to the reader,
    which refuses it."""
    import sys

    import yaml

    open_now: dict[str, bool] = {}     # anchor -> its latest node is a collection not closed
    stack: list[str | None] = []
    too_deep = sys.getrecursionlimit() // 2
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                if len(stack) >= too_deep:
                    return False
                stack.append(event.anchor)
                if event.anchor:
                    open_now[event.anchor] = True
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                anchor = stack.pop()
                if anchor:
                    open_now[anchor] = False
            elif isinstance(event, yaml.ScalarEvent) and event.anchor:
                open_now[event.anchor] = False
            elif isinstance(event, yaml.AliasEvent) and open_now.get(event.anchor):
                return True
    except yaml.YAMLError:
        return False    # the reader reports it
    return False


def _parse_value(text: str, *, what: str, shown: str, field: str) -> Any:
    """``text`` parsed as one YAML document by the hardened reader."""
    from prtv_bench.workspace.loader import parse_yaml_text

    if _refers_to_itself(text):
        raise ConfigError(f"cannot parse {what} {shown!r} (a YAML alias names a list or "
                          "mapping it is inside)", field=field)
    try:
        return parse_yaml_text(text, source=field, error_cls=ConfigError)
    except InputError as err:
        where = f"{err.field}: " if err.field and not err.field.startswith("line ") else ""
        raise ConfigError(f"cannot parse {what} {shown!r} ({where}{err.reason})",
                          field=field) from None


def parse_set_options(values: tuple[str, ...]) -> dict:
    """``--set name=value`` pairs, values parsed as YAML scalars (0.4, true, [0.8, 1.2])."""
    out = {}
    for item in values:
        name, sep, raw = item.partition("=")
        if not sep or not name.strip():
            raise ConfigError(f"expected NAME=VALUE, got {item!r}", field="--set")
        shown = raw if len(raw) <= 40 else raw[:37] + "..."
        if name.strip() in out:         # the last one would silently win
            raise ConfigError(f"{name.strip()} is given twice; give it once",
                              field=f"--set {name.strip()}")
        out[name.strip()] = _parse_value(raw, what="value", shown=shown,
                                         field=f"--set {name}")
    return out


def parse_grid_options(values: tuple[str, ...]) -> dict[str, list]:
    """``--grid alpha=0.3,0.5`` or ``--grid 'ratio_band=[[0.7,1.3],[0.8,1.2]]'``: parameter
    name -> list of values (a value list without brackets is put in brackets)."""
    grid: dict[str, list] = {}
    for item in values:
        name, sep, raw = item.partition("=")
        if not sep or not name.strip() or not raw.strip():
            raise ConfigError(f"expected NAME=V1,V2,..., got {item!r}", field="--grid")
        raw = raw.strip()
        text = raw if raw.startswith("[") else f"[{raw}]"
        parsed = _parse_value(text, what="values", shown=raw, field=f"--grid {name}")
        if not isinstance(parsed, list) or not parsed:
            raise ConfigError(f"needs a list of values, got {raw!r}", field=f"--grid {name}")
        if name.strip() in grid:        # the last one would silently win
            raise ConfigError(f"{name.strip()} is given twice; give all its values in one "
                              f"--grid {name.strip()}=V1,V2,...", field=f"--grid {name.strip()}")
        grid[name.strip()] = parsed
    return grid


def echo_notes(res: Any) -> None:
    """Print on stderr what the tables of a results folder stand on
    (:func:`prtv_bench.results.folder.folder_notes`): left-out records, an unfinished batch."""
    import click

    from prtv_bench.results.folder import folder_notes

    for note in folder_notes(res):
        click.echo(f"note: {note}", err=True)
