"""Shared small worlds of the planner tests, built directly from the model dataclasses.

The world factories and the plan invariants (``assert_valid_plan``) live in
``tests/plan_checks.py``; this folder is on ``sys.path`` (rootdir-relative conftest), so test
modules import them as ``plan_checks`` (not from ``conftest``: several folders have one).
"""

from __future__ import annotations

import os

import pytest
from plan_checks import make_narrow_passage, make_sealed_goal, make_ws1_like

from prtv_bench.params import PlannerParams
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace

# The suite's run configs load its test planners as plugins (tests/runner/plugin_planners.py,
# in worker processes too). A user opts in to a config's plugins with --allow-plugins or
# this variable; the suite opts in here (tests/cli/test_plugins_opt_in.py unsets it).
os.environ.setdefault("PRTV_BENCH_ALLOW_PLUGINS", "1")

# Time bounds hold on a loaded machine (tests/README.md, "Time bounds"): every one must
# hold at 4x oversubscription (2 cores, 8 busy processes: benchmarks/cpu_hog.py --procs 8).
# Work ("quickly", "cheap") is measured in CPU time: wallclock.cpu_s(). A bound that is
# wall-clock by nature (a time limit, a watchdog, a kill, a time-out against a hang) is
# promised + wallclock.wall_slack(idle_s): 6 x the worst idle overrun (a process beside 8
# busy ones on 2 cores runs 4.5-5.5x slower) x the load average over the cores (at least 1;
# the formula of grace_s in tests/hostile/worlds.py), with the idle figure in a comment.
# A time limit in a test that expects "solved" is >= 6x what the run takes idle.


@pytest.fixture
def params() -> PlannerParams:
    return PlannerParams()


@pytest.fixture
def empty_world() -> Workspace:
    """10 x 10, no obstacles, start (1, 1), goal (9, 9)."""
    return Workspace(name="empty", bounds=Bounds(0, 10, 0, 10), start=(1.0, 1.0),
                     goal=(9.0, 9.0))


@pytest.fixture
def few_circles_world() -> Workspace:
    """20 x 20 with three circles between start (2, 2) and goal (18, 18)."""
    return Workspace(name="few_circles", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0),
                     goal=(18.0, 18.0),
                     obstacles=(Circle((7.0, 7.0), 1.5), Circle((12.0, 11.0), 2.0),
                                Circle((14.0, 5.0), 1.0)))


@pytest.fixture
def big_obstacle_world() -> Workspace:
    """20 x 20 with one circle of radius 4 right between start (2, 10) and goal (18, 10)."""
    return Workspace(name="big_obstacle", bounds=Bounds(0, 20, 0, 20), start=(2.0, 10.0),
                     goal=(18.0, 10.0), obstacles=(Circle((10.0, 10.0), 4.0),))


@pytest.fixture
def corridor_world() -> Workspace:
    """30 x 12: an S-shaped corridor made of three Rectangle walls (about 4 m wide)."""
    return Workspace(name="corridor", bounds=Bounds(0, 30, 0, 12), start=(2.0, 2.0),
                     goal=(28.0, 10.0),
                     obstacles=(Rectangle((8.0, 0.0), (10.0, 8.0)),
                                Rectangle((16.0, 4.0), (18.0, 12.0)),
                                Rectangle((22.0, 0.0), (24.0, 8.0))))


@pytest.fixture
def sealed_world() -> Workspace:
    return make_sealed_goal()


@pytest.fixture
def passage_world() -> Workspace:
    return make_narrow_passage()


@pytest.fixture
def ws1_like():
    """Factory: ``ws1_like(condition)`` -> the paper's workspace 1 for that condition."""
    return make_ws1_like
