"""Where a batch's runs execute: the resolved :class:`Backend` of a run config, from its
``backend:`` entry and from the command line's ``--backend`` / ``--scheduler``, with the
checks of a scheduler address. (Running on it is :mod:`.batch`'s and
:mod:`.dask_backend`'s.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from prtv_bench.errors import ConfigError
from prtv_bench.runner.config_models import DEFAULT_CONNECT_TIMEOUT_S, BackendModel

BACKENDS = ("local", "dask")


@dataclass(frozen=True)
class Backend:
    """Where a batch's runs execute (``backend:`` of the config, ``--backend``)."""

    name: str = "local"
    scheduler: str | None = None           # dask: the scheduler's address
    connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "scheduler": self.scheduler,
                "connect_timeout_s": self.connect_timeout_s}

    def describe(self) -> str:
        if self.name == "dask":
            return f"dask scheduler {self.scheduler or '(DASK_SCHEDULER_ADDRESS)'}"
        return self.name


def check_scheduler(address: str, *, where: str) -> str:
    address = address.strip()
    if not address or not address.isprintable() or any(c.isspace() for c in address):
        raise ConfigError(f"must be a scheduler address such as tcp://HOST:8786, got "
                          f"{address!r}", field=where)
    return address


def override_backend(current: Backend, name: str | None, scheduler: str | None) -> Backend:
    """``current`` with the command line's ``--backend`` / ``--scheduler`` applied."""
    if name is not None and name not in BACKENDS:
        raise ConfigError(f"must be one of {', '.join(BACKENDS)}, got {name!r}",
                          field="--backend")
    if name is None:
        name = "dask" if scheduler is not None else current.name
    if name == "local":
        if scheduler is not None:
            raise ConfigError("--scheduler is only for --backend dask", field="--scheduler")
        return Backend("local")
    address = current.scheduler if current.name == "dask" else None
    if scheduler is not None:
        address = check_scheduler(scheduler, where="--scheduler")
    return Backend("dask", address, current.connect_timeout_s)


def resolve_backend(entry: str | BackendModel) -> Backend:
    """The :class:`Backend` of the config's ``backend:`` (a name or a mapping)."""
    m = BackendModel(name=entry) if isinstance(entry, str) else entry
    if m.name == "local":
        if m.scheduler is not None:
            raise ConfigError("only for the dask backend (name: dask)",
                              field="backend.scheduler")
        return Backend("local", None, float(m.connect_timeout_s))
    address = None if m.scheduler is None else check_scheduler(m.scheduler,
                                                               where="backend.scheduler")
    return Backend("dask", address, float(m.connect_timeout_s))
