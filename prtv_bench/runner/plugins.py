"""Extra planners from plugin modules, visible in every worker process.

A planner registered with :func:`prtv_bench.planners.register_planner` lives in the process
that registered it; the batch runs planners in separate worker processes (joblib/loky), which
never see a registration made in the parent. A *plugin* is a module that registers planners
when imported. The runner imports the plugins in the parent (so a config can name the
planners) and in every worker before it runs anything.

Plugins come from the ``PRTV_BENCH_PLUGINS`` environment variable (entries separated by ``,``
or ``:``) and from a run config's ``plugins:`` list. An entry is a module name
(``mypkg.planners``, importable on ``sys.path``) or the path of a ``.py`` file (relative to
the config file for config entries, to the current directory for the variable).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

from prtv_bench.errors import ConfigError

ENV_VAR = "PRTV_BENCH_PLUGINS"


def _is_file_entry(entry: str) -> bool:
    return entry.endswith(".py") or os.sep in entry or "/" in entry


def env_plugins() -> tuple[str, ...]:
    raw = os.environ.get(ENV_VAR, "")
    parts = [p.strip() for chunk in raw.split(",") for p in chunk.split(":")]
    return tuple(_resolve(p, Path.cwd()) for p in parts if p)


def _resolve(entry: str, base: Path) -> str:
    if _is_file_entry(entry):
        return str((base / entry).resolve())
    return entry


def resolve_plugins(config_entries: Sequence[str], base_dir: Path | None) -> tuple[str, ...]:
    """Environment plugins, then the config's, file entries made absolute, no repeats."""
    out: list[str] = list(env_plugins())
    for entry in config_entries:
        out.append(_resolve(entry, base_dir or Path.cwd()))
    return tuple(dict.fromkeys(out))


def load_plugins(entries: Iterable[str], *, where: str = "plugins") -> None:
    """Import every plugin once (idempotent); a failure is a ConfigError naming it."""
    for i, entry in enumerate(entries):
        try:
            if _is_file_entry(entry):
                _import_file(entry)
            else:
                importlib.import_module(entry)
        except ConfigError:
            raise
        except Exception as err:  # noqa: BLE001 - any import failure is the user's input
            raise ConfigError(f"cannot import plugin {entry!r}: {type(err).__name__}: {err}",
                              field=f"{where}[{i}]") from None


def _import_file(path: str) -> None:
    name = "prtv_bench_plugin_" + hashlib.sha1(path.encode()).hexdigest()[:12]
    if name in sys.modules:
        return
    if not Path(path).is_file():
        raise ConfigError(f"plugin file not found: {path}")
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:  # pragma: no cover
        raise ConfigError(f"cannot import plugin file {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
