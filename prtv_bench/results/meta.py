"""``meta.json`` of a results folder (docs/formats.md §5) as one typed record, shared by its
writer (:func:`prtv_bench.runner.batch.build_meta`, then
:func:`prtv_bench.results.folder.write_results_folder`, which adds ``figures``) and every
reader (:func:`prtv_bench.results.folder.load_results`: Table I, ``check``, the HTML
report, the OMPL export).

:meth:`Meta.to_dict` gives the JSON object in the file's key order; the keys of the end of a
batch (``runs_recorded`` ... ``figures``) are left out until set. :meth:`Meta.from_dict`
reads any folder, also one written before this module or by another tool: missing keys
take their defaults and unknown keys are kept in :attr:`Meta.extra` (read with
:meth:`Meta.get`).
"""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from prtv_bench.results.layout import META_FILE

#: keys written only at the end of a batch (or when there are figures / a stop reason)
_OPTIONAL = ("runs_recorded", "runs_this_invocation", "status_counts", "complete",
             "interrupted", "wall_time_s", "repairs", "stopped", "figures", "history",
             "run_ids")


@dataclass
class Meta:
    """The content of ``meta.json``."""

    prtv_bench_version: str = ""
    config: dict[str, Any] = field(default_factory=dict)    # the resolved run config
    fingerprint: str = ""
    command: list[str] = field(default_factory=list)
    jobs: int | None = None
    status: str = ""            # running | complete | incomplete | interrupted
    started: str = ""           # UTC time stamps (runner.runs.utc_now)
    updated: str = ""
    runs_expected: int | None = None
    seeds: dict[str, Any] = field(default_factory=dict)
    grid: list[str] = field(default_factory=list)
    grid_parameters: list[str] = field(default_factory=list)
    planners: list[dict[str, Any]] = field(default_factory=list)
    workspaces: list[str] = field(default_factory=list)
    time_limit_s: float | None = None
    backend: dict[str, Any] = field(default_factory=dict)
    machine: dict[str, Any] = field(default_factory=dict)
    # the end of the batch
    runs_recorded: int | None = None
    runs_this_invocation: int | None = None
    status_counts: dict[str, int] | None = None
    complete: bool | None = None
    interrupted: bool | None = None
    wall_time_s: float | None = None
    repairs: list[str] | None = None
    stopped: str | None = None
    figures: list[str] | None = None        # relative to the folder
    #: every batch run on this folder, oldest first (``started``, ``command``, ``source``
    #: of its config, ``fingerprint``): ``config`` and ``command`` above are the last one's,
    #: and a resumed or grown study keeps where it came from
    history: list[dict[str, Any]] | None = None
    #: the run id of every run of the last batch's config, in canonical order: the runs of
    #: the folder for every reader (runs.jsonl keeps the records of runs a later config
    #: dropped, and they are left out of the tables); None in folders written before it
    run_ids: list[str] | None = None
    #: keys this version does not know (older or foreign folders)
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls) if f.name != "extra"]

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Meta:
        """The meta of a ``meta.json`` mapping; ConfigError naming the field when a known
        key holds the wrong kind of value (``"time_limit_s": "x"`` made Table I's header a
        traceback). Unknown keys are kept in :attr:`extra`."""
        from prtv_bench.errors import ConfigError

        names = set(cls.field_names())
        known = {k: v for k, v in data.items() if k in names}
        if not isinstance(known.get("config", {}), dict):
            known.pop("config")
        for key, value in known.items():
            kinds = _KINDS.get(key)
            if value is None or kinds is None:
                continue
            if isinstance(value, bool) and bool not in kinds or not isinstance(value, kinds):
                want = ("a number" if float in kinds
                        else " or ".join(_KIND_NAMES[k] for k in kinds))
                raise ConfigError(f"must be {want}, got {value!r:.40}", field=key)
        return cls(**known, extra={k: v for k, v in data.items() if k not in names})

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name in self.field_names():
            value = getattr(self, name)
            if name in _OPTIONAL and value is None:
                continue
            out[name] = value
        out.update(self.extra)
        return out

    def get(self, key: str, default: Any = None) -> Any:
        """A key by its name in the file: a field when set, else an unknown key (a foreign
        folder's ``created``, ``hostname`` ...), else ``default``."""
        if key in self.field_names():
            value = getattr(self, key)
            if value not in (None, "", [], {}):
                return value
        return self.extra.get(key, default)




#: the kind of value each key of meta.json holds (checked when it is read)
_KINDS: dict[str, tuple[type, ...]] = {
    "prtv_bench_version": (str,), "fingerprint": (str,), "command": (list,),
    "jobs": (int,), "status": (str,), "started": (str,), "updated": (str,),
    "runs_expected": (int,), "seeds": (dict, list), "grid": (list,), "grid_parameters": (list,),
    "planners": (list,), "workspaces": (list,), "time_limit_s": (int, float),
    "backend": (dict,), "machine": (dict,), "runs_recorded": (int,),
    "runs_this_invocation": (int,), "status_counts": (dict,), "complete": (bool,),
    "interrupted": (bool,), "wall_time_s": (int, float), "repairs": (list,),
    "run_ids": (list,),
    "stopped": (str,), "figures": (list,), "history": (list,),
}
_KIND_NAMES = {str: "a string", list: "a list", int: "an integer", float: "a number",
               dict: "a mapping", bool: "true or false"}


def history_entry(meta: Meta) -> dict[str, Any]:
    """The :attr:`Meta.history` item of the batch ``meta`` describes."""
    return {"started": meta.started, "command": list(meta.command),
            "source": meta.config.get("source", ""), "fingerprint": meta.fingerprint}


def write_meta(folder: str | os.PathLike[str], meta: Meta) -> Path:
    """Write ``folder/meta.json`` atomically; returns its path."""
    from prtv_bench.results.store import atomic_write_text, json_default

    path = Path(folder) / META_FILE
    atomic_write_text(path, json.dumps(meta.to_dict(), indent=1, default=json_default) + "\n")
    return path


def read_meta(folder: str | os.PathLike[str]) -> Meta | None:
    """``folder/meta.json`` as a :class:`Meta`; None when there is none; ConfigError naming
    the file when it is unreadable or not a JSON object."""
    from prtv_bench.errors import ConfigError

    path = Path(folder) / META_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ConfigError(f"unreadable meta.json: {err}", file=str(path)) from None
    if not isinstance(data, dict):
        raise ConfigError("meta.json must hold a JSON object", file=str(path))
    try:
        return Meta.from_dict(data)
    except ConfigError as err:
        raise err.with_file(str(path)) from None


__all__ = ["Meta", "history_entry", "read_meta", "write_meta"]
