"""Test planners, registered when this file is imported as a prtv-bench plugin
(``PRTV_BENCH_PLUGINS=/path/to/plugin_planners.py`` or a config's ``plugins:``), so that
the batch's worker processes have them too.

- ``fake``: instant, deterministic in its random stream: solved with 5..24 polygons, or
  failed (about 1 in 5).
- ``fake-slow``: ``fake`` after sleeping 0.15 s, honouring its deadline.
- ``fake-hang``: ignores its deadline (sleeps for ever in Python code).
- ``fake-stuck``: ignores its deadline *and* blocks SIGALRM (like a C extension that never
  returns): only the kill watchdog can end it.
- ``fake-error``: raises on seed 1, else ``fake``.
- ``fake-die``: kills its own process on seed 1 (a segfault, an OOM kill), else ``fake``.
- ``fake-bad``: a plan no record can hold: a status outside the four on seed 1, a negative
  iteration count on seed 2, else ``fake``.
"""

from __future__ import annotations

import os
import signal
import time

import numpy as np

from prtv_bench.plan import FAILED, SOLVED, TIMEOUT, Plan, Stopover, SupportPolygon
from prtv_bench.planners import register_planner


def _plan(workspace, params, rng, seed, name, t0):
    n = int(rng.integers(5, 25))
    solved = bool(rng.random() >= 0.2)
    start = np.asarray(workspace.start, dtype=float)
    feet0 = start + np.array([[0.0, 0.0], [0.2, 0.0], [0.1, 0.17]])
    polys = [SupportPolygon(feet0 + 0.1 * i + rng.normal(0, 0.01, (3, 2)),
                            float(rng.uniform(0.2, 2.5))) for i in range(n)] if solved else []
    return Plan(planner=name, workspace=workspace.name, seed=seed, success=solved,
                status=SOLVED if solved else FAILED, plan_time_s=time.perf_counter() - t0,
                workspace_spec=workspace.to_spec(), parameters=params.to_dict(),
                condition=workspace.condition, reason="" if solved else "iteration budget",
                stopovers=[Stopover(np.asarray(workspace.goal, dtype=float), 1.0)],
                polygons=polys, iterations=int(rng.integers(10, 1000)),
                tree_size=int(rng.integers(10, 500)))


def fake(workspace, params, rng, *, seed=None, time_limit_s=None):
    return _plan(workspace, params, rng, seed, "fake", time.perf_counter())


def fake_slow(workspace, params, rng, *, seed=None, time_limit_s=None):
    t0 = time.perf_counter()
    deadline = t0 + (time_limit_s or 1e9)
    while time.perf_counter() < t0 + 0.15:
        if time.perf_counter() > deadline:
            return Plan(planner="fake-slow", workspace=workspace.name, seed=seed,
                        success=False, status=TIMEOUT, plan_time_s=time.perf_counter() - t0,
                        workspace_spec=workspace.to_spec(), parameters=params.to_dict(),
                        reason="time limit exceeded")
        time.sleep(0.01)
    return _plan(workspace, params, rng, seed, "fake-slow", t0)


def fake_hang(workspace, params, rng, *, seed=None, time_limit_s=None):
    while True:
        time.sleep(0.05)


def fake_stuck(workspace, params, rng, *, seed=None, time_limit_s=None):
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
    time.sleep(120)
    raise AssertionError("unreachable")


def fake_error(workspace, params, rng, *, seed=None, time_limit_s=None):
    if seed == 1:
        raise RuntimeError("boom on seed 1")
    return _plan(workspace, params, rng, seed, "fake-error", time.perf_counter())


def fake_die(workspace, params, rng, *, seed=None, time_limit_s=None):
    if seed == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return _plan(workspace, params, rng, seed, "fake-die", time.perf_counter())


def fake_bad(workspace, params, rng, *, seed=None, time_limit_s=None):
    plan = _plan(workspace, params, rng, seed, "fake-bad", time.perf_counter())
    if seed == 1:
        plan.status = "half-done"
    elif seed == 2:
        plan.iterations = -3
    return plan


for _name, _func in (("fake", fake), ("fake-slow", fake_slow), ("fake-hang", fake_hang),
                     ("fake-stuck", fake_stuck), ("fake-error", fake_error),
                     ("fake-die", fake_die), ("fake-bad", fake_bad)):
    register_planner(_name, _func)
