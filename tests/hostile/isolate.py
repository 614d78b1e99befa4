"""Run one call in a forked child with a hard wall-clock limit and a memory cap.

A hostile input may make the code under test hang inside a C call (Qhull, GEOS) where no
Python-level timeout can interrupt it, or allocate without bound. :func:`run_forked` forks,
runs ``fn(*args)`` in the child and returns what happened; the parent kills the child with
SIGKILL once ``timeout_s`` has passed. The child never returns into pytest: it leaves with
``os._exit``.

Only for POSIX (``os.fork``); the project targets Linux.
"""

from __future__ import annotations

import os
import pickle
import resource
import select
import signal
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: address-space allowance of a child on top of what the parent already maps
CHILD_EXTRA_ADDRESS_SPACE = 3 * 2**30


@dataclass
class Outcome:
    """What a forked call did: ``kind`` is ``returned``, ``raised``, ``hung`` or ``died``."""

    kind: str
    value: Any = None
    error: str = ""
    trace: str = ""
    wall_s: float = 0.0

    def describe(self) -> str:
        if self.kind == "returned":
            return f"returned in {self.wall_s:.2f} s"
        if self.kind == "raised":
            return f"raised {self.error} after {self.wall_s:.2f} s\n{self.trace}"
        if self.kind == "hung":
            return f"still running after {self.wall_s:.2f} s (killed)"
        return f"child died: {self.error}"


def _vm_bytes() -> int:
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):  # pragma: no cover - not Linux
        return 0


def _child(fn: Callable[..., Any], args: tuple[Any, ...], w: int) -> None:
    t0 = time.perf_counter()
    try:
        limit = _vm_bytes() + CHILD_EXTRA_ADDRESS_SPACE
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    except (ValueError, OSError):  # pragma: no cover - hard limit lower already
        pass
    try:
        value = fn(*args)
        out: tuple[Any, ...] = ("returned", value, "", "", time.perf_counter() - t0)
    except BaseException as err:  # noqa: BLE001 - everything is reported to the parent
        out = ("raised", None, f"{type(err).__name__}: {err}"[:2000], traceback.format_exc(),
               time.perf_counter() - t0)
    try:
        data = pickle.dumps(out)
    except Exception as err:  # noqa: BLE001
        data = pickle.dumps(("raised", None, f"unpicklable result: {err}", "",
                             time.perf_counter() - t0))
    view = memoryview(data)
    while view:
        n = os.write(w, view)
        view = view[n:]
    os.close(w)


def run_forked(fn: Callable[..., Any], *args: Any, timeout_s: float) -> Outcome:
    """``fn(*args)`` in a forked child; killed after ``timeout_s`` seconds of wall time."""
    r, w = os.pipe()
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:  # child
        os.close(r)
        try:
            _child(fn, args, w)
        finally:
            os._exit(0)
    os.close(w)
    chunks: list[bytes] = []
    hung = False
    try:
        while True:
            remaining = timeout_s - (time.perf_counter() - t0)
            if remaining <= 0:
                hung = True
                break
            ready, _, _ = select.select([r], [], [], remaining)
            if not ready:
                continue
            chunk = os.read(r, 1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(r)
        if hung:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:  # pragma: no cover - it just ended
                pass
        _, status = os.waitpid(pid, 0)
    wall = time.perf_counter() - t0
    if hung:
        return Outcome("hung", wall_s=wall)
    if not chunks:
        sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else None
        what = f"signal {signal.Signals(sig).name}" if sig else f"status {status}"
        return Outcome("died", error=f"no result ({what})", wall_s=wall)
    kind, value, error, trace, child_wall = pickle.loads(b"".join(chunks))
    return Outcome(kind, value, error, trace, child_wall)
