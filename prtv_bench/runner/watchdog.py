"""Time limits and signals: the watchdog that stops a run overrunning its limit (worker
side: in the thread that runs the planner) and SIGTERM as Ctrl-C for a batch (parent
side). The grace constants are a run's time budget (:mod:`.runs`).

Time limits (three layers)
    1. the planner's cooperative deadline (``run_planner(..., time_limit_s=)``) ends a run
       as ``timeout`` at the limit;
    2. a watchdog raises :class:`HardTimeout` at limit + ``HARD_GRACE_S`` in a planner
       that ignores its deadline (Python code is interrupted between bytecodes) ->
       ``timeout``: ``SIGALRM`` when the run is in its process's main thread (local
       backend), an asynchronous exception into the run's thread otherwise (Dask workers
       run tasks in threads; ``PyThreadState_SetAsyncExc``);
    3. local backend: a watchdog thread that finds the run still going at limit +
       ``KILL_GRACE_S`` (stuck in C code) writes the run's row as ``timeout`` to
       ``.prtv-bench/killed/`` (its last will) and SIGKILLs its own worker; the parent
       records that row (:mod:`.pool`). A run whose worker could not even do that is killed
       by the parent (``PARENT_GRACE_S`` later). Dask backend: no self-kill (a Dask worker
       process holds other runs, and the scheduler would re-run the killed one elsewhere);
       the parent records a run still out after :meth:`RunSpec.max_duration_s` as
       ``timeout`` and cancels it, but its thread stays busy on its worker until the code
       returns.
    A plan that comes back ``solved`` after its limit is recorded as ``timeout`` (the
    paper's definition of failure is running time over the limit).
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

from prtv_bench.results.store import atomic_write_text, json_default


class HardTimeout(BaseException):
    """Raised by the SIGALRM watchdog inside a run that overran its limit (BaseException so
    that a planner's ``except Exception`` cannot swallow it)."""


def _async_raise(thread_id: int, exc_type: type[BaseException] | None) -> bool:
    """Schedule ``exc_type`` to be raised in the thread ``thread_id`` at its next bytecode
    (``None`` clears a pending one). False where the interpreter cannot (not CPython)."""
    try:
        set_async_exc = ctypes.pythonapi.PyThreadState_SetAsyncExc
    except AttributeError:  # pragma: no cover - not CPython
        return False
    arg = ctypes.py_object(exc_type) if exc_type is not None else None
    n = set_async_exc(ctypes.c_ulong(thread_id), arg)
    if n > 1:  # pragma: no cover - cannot happen for a valid id; undo as the docs say
        set_async_exc(ctypes.c_ulong(thread_id), None)
        return False
    return n == 1


class Watchdog:
    """Layers 2 and 3 of the time limit (module docstring), for the current thread's run.

    Layer 2 is ``SIGALRM`` in the main thread and an asynchronous :class:`HardTimeout` in
    any other thread (a Dask worker's task thread). Layer 3 (``kill_after_s``) is skipped
    when it is ``None`` (Dask)."""

    def __init__(self, alarm_after_s: float, kill_after_s: float | None,
                 last_will: Callable[[], dict[str, Any]] | None, will_path: str | None):
        self.alarm_after_s = alarm_after_s
        self.kill_after_s = kill_after_s
        self.last_will = last_will
        self.will_path = will_path
        self._old_handler: Any = None
        self._armed = False
        self._timer: threading.Timer | None = None
        self._alarm: threading.Timer | None = None
        self._lock = threading.Lock()
        self._thread_id = 0
        self._done = False
        self._fired = False

    def __enter__(self) -> Watchdog:
        if threading.current_thread() is threading.main_thread():
            self._old_handler = signal.signal(signal.SIGALRM, self._on_alarm)
            signal.setitimer(signal.ITIMER_REAL, self.alarm_after_s)
            self._armed = True
        else:
            self._thread_id = threading.get_ident()
            self._alarm = threading.Timer(self.alarm_after_s, self._raise_in_thread)
            self._alarm.daemon = True
            self._alarm.start()
        if self.kill_after_s is not None:
            self._timer = threading.Timer(self.kill_after_s, self._kill)
            self._timer.daemon = True
            self._timer.start()
        return self

    def __exit__(self, *exc: object) -> None:
        try:
            self._disarm()
        except HardTimeout:
            # the asynchronous HardTimeout arrived while disarming: finish, then let it
            # end the run as any other hard timeout
            self._disarm()
            raise

    def _disarm(self) -> None:
        with self._lock:
            self._done = True
            if self._fired:
                _async_raise(self._thread_id, None)  # clear it if not delivered yet
        if self._alarm is not None:
            self._alarm.cancel()
        if self._timer is not None:
            self._timer.cancel()
        if self._armed:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._old_handler or signal.SIG_DFL)
            self._armed = False

    @staticmethod
    def _on_alarm(signum: int, frame: Any) -> None:
        raise HardTimeout()

    def _raise_in_thread(self) -> None:
        with self._lock:
            if not self._done:
                self._fired = _async_raise(self._thread_id, HardTimeout)

    def _kill(self) -> None:  # pragma: no cover - runs in a process that then dies
        if self.will_path and self.last_will is not None:
            with contextlib.suppress(Exception):
                atomic_write_text(self.will_path,
                                  json.dumps(self.last_will(), default=json_default))
        os.kill(os.getpid(), signal.SIGKILL)


#: set by a Ctrl-C or SIGTERM during a batch (see :func:`sigterm_as_interrupt`)
_STOP = threading.Event()


def raise_if_interrupted() -> None:
    """Raise the KeyboardInterrupt of a Ctrl-C or SIGTERM that arrived during the batch.

    Python raises a signal's exception wherever the main thread happens to be; when that
    is a finalizer (``__del__``: dask's ``Future`` releases itself from one) the exception
    is printed as "Exception ignored" and lost, and the batch would run on to its end (seen
    once in CI). The executors' loops call this every pass, so a swallowed Ctrl-C still
    stops the batch within one pass."""
    if _STOP.is_set():
        raise KeyboardInterrupt


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM stops a batch like Ctrl-C, and either is remembered for
    :func:`raise_if_interrupted` (main thread only). A SIGINT that the process ignores
    (started in the background of a non-interactive shell) stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        _STOP.set()
        raise KeyboardInterrupt

    _STOP.clear()
    old_term = signal.signal(signal.SIGTERM, handler)
    # only Python's own Ctrl-C handler is replaced (an ignored SIGINT stays ignored)
    take_int = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if take_int:
        signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)
        if take_int:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        _STOP.clear()


__all__ = ["HardTimeout", "Watchdog", "raise_if_interrupted", "sigterm_as_interrupt"]
