"""A progress bar on stderr: runs done, solved, failed, ETA.

On a terminal it redraws one line in place (at most ~4 times a second). When stderr is not a
terminal (CI logs, pipes) it prints a plain line at the start, every 10 % of the batch (or
every minute) and at the end; ``quiet`` prints nothing at all.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


def _fmt_duration(seconds: float) -> str:
    if seconds != seconds or seconds < 0:  # NaN
        return "?"
    seconds = int(round(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    if h:
        return f"{h}h{m:02d}m"
    if m:
        return f"{m}m{s:02d}s"
    return f"{s}s"


class Progress:
    def __init__(self, *, stream: TextIO | None = None, quiet: bool = False,
                 tty: bool | None = None, width: int = 24):
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = (self.stream.isatty() if hasattr(self.stream, "isatty") else False) \
            if tty is None else tty
        self.width = width
        self.total = 0
        self.done = 0
        self.solved = 0
        self.failed = 0
        self.errors = 0
        self._session_done = 0
        self._t0 = time.monotonic()
        self._last_draw = 0.0
        self._last_plain = 0.0
        self._next_plain_frac = 0.1
        self._drawn = False

    # ---------------------------------------------------------------- lifecycle
    def start(self, total: int, rows: list[dict[str, Any]] | None = None) -> None:
        self.total = total
        for row in rows or []:
            self._count(row)
        self._t0 = time.monotonic()
        if self.quiet:
            return
        if self.tty:
            self._draw(force=True)
        else:
            resumed = f", {self.done} already recorded" if self.done else ""
            self._plain(f"{self.total} runs{resumed}")

    def update(self, row: dict[str, Any]) -> None:
        self._count(row)
        self._session_done += 1
        if self.quiet:
            return
        if self.tty:
            self._draw()
        else:
            frac = self.done / self.total if self.total else 1.0
            now = time.monotonic()
            if frac >= self._next_plain_frac or now - self._last_plain > 60:
                while self._next_plain_frac <= frac:
                    self._next_plain_frac += 0.1
                self._plain(self._status())

    def tick(self) -> None:
        if not self.quiet and self.tty:
            self._draw()

    def message(self, text: str) -> None:
        """A line of its own (warnings, notes) without garbling the bar."""
        if self.quiet:
            return
        if self.tty and self._drawn:
            self.stream.write("\r\x1b[K")
        self.stream.write(text + "\n")
        self.stream.flush()
        if self.tty and self._drawn:
            self._draw(force=True)

    def close(self) -> None:
        if self.quiet:
            return
        if self.tty:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
        elif self._session_done:
            self._plain(self._status(final=True))

    # ---------------------------------------------------------------- internals
    def _count(self, row: dict[str, Any]) -> None:
        self.done += 1
        status = row.get("status")
        if status == "solved":
            self.solved += 1
        else:
            self.failed += 1
            if status == "error":
                self.errors += 1

    def eta_s(self) -> float:
        remaining = self.total - self.done
        if remaining <= 0:
            return 0.0
        if not self._session_done:
            return float("nan")
        rate = (time.monotonic() - self._t0) / self._session_done
        return rate * remaining

    def _status(self, final: bool = False) -> str:
        errs = f" ({self.errors} errors)" if self.errors else ""
        text = (f"{self.done}/{self.total} runs  solved {self.solved}  "
                f"failed {self.failed}{errs}")
        if final:
            return text + f"  in {_fmt_duration(time.monotonic() - self._t0)}"
        return text + f"  ETA {_fmt_duration(self.eta_s())}"

    def _draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_draw < 0.25:
            return
        self._last_draw = now
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r\x1b[K[{bar}] {self._status()}")
        self.stream.flush()
        self._drawn = True

    def _plain(self, text: str) -> None:
        self._last_plain = time.monotonic()
        self.stream.write(f"progress: {text}\n")
        self.stream.flush()
