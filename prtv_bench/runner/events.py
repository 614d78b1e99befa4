"""What a batch tells its caller while it runs: the :class:`ProgressSink` protocol.

The runner reports each event through this small interface and never prints; the command
line gives it its progress bar (:class:`prtv_bench.cli.progress.Progress`), a library
caller nothing (:class:`NoProgress`) or its own object with these five methods.
"""

from __future__ import annotations

from typing import Any, Protocol


class ProgressSink(Protocol):
    """Receives a batch's events, in this order: ``start`` once, then ``update`` per
    recorded run, ``tick`` while waiting, ``message`` for notes and warnings, ``close``."""

    def start(self, total: int, rows: list[dict[str, Any]] | None = None) -> None:
        """The batch has ``total`` runs; ``rows`` are the ones recorded before it."""

    def update(self, row: dict[str, Any]) -> None:
        """A run finished and was recorded."""

    def tick(self) -> None:
        """Nothing finished; a chance to redraw (called a few times a second)."""

    def message(self, text: str) -> None:
        """A one-line note or warning for the user."""

    def close(self) -> None:
        """The batch ended (finished, interrupted or stopped)."""


class NoProgress:
    """A :class:`ProgressSink` that ignores every event (the library default)."""

    def start(self, total: int, rows: list[dict[str, Any]] | None = None) -> None:
        pass

    def update(self, row: dict[str, Any]) -> None:
        pass

    def tick(self) -> None:
        pass

    def message(self, text: str) -> None:
        pass

    def close(self) -> None:
        pass


__all__ = ["NoProgress", "ProgressSink"]
