"""Degenerate and extreme worlds through run_planner for each paper planner (robustness,
part 2): the loader refuses what it must; everything else plans (basic invariants hold) or
ends with a clear status within its time limit plus one second. Each run is a forked child
killed shortly after that bound, so a hang fails the test instead of stalling CI."""

from __future__ import annotations

import pytest
from wallclock import wall_slack

from . import worlds as worlds_module
from .worlds import GRACE_S, PLANNERS, guarded_run, worlds

CI_TIME_LIMIT_S = 0.5
SLOW_TIME_LIMIT_S = 3.0

WORLDS = worlds()
REJECTED = [w for w in WORLDS if w.expect == "rejected"]
PLANNED = [w for w in WORLDS if w.expect == "plan"]


#: the longest stretch of planner work between two deadline checks in these worlds, idle:
#: the reachability check of "2,000 obstacles" (1.22 s of CPU: with a 0.5 s limit the run
#: ends ~0.7 s late when idle, 6.1 s late beside 8 busy processes on 2 cores)
LONGEST_STRETCH_S = 1.25


@pytest.fixture(autouse=True)
def grace_that_holds_at_4x(monkeypatch):
    """The suite's rule for wall-clock bounds (tests/README.md) on the deadline grace of
    these runs: ``wall_slack`` of the longest stretch a run can overrun its deadline by (6x,
    with no help from the load average, which ``worlds.grace_s`` scales with and which lags
    a load that has just started by a minute; times the load average beyond), at least the
    contract's 1 s. The forked run's kill time-out (limit + grace x (1 + KILL_SLACK))
    follows. The strict limit + 1 s of an idle machine is what
    ``benchmarks/degenerate_worlds.py`` measures."""
    monkeypatch.setattr(worlds_module, "grace_s",
                        lambda: max(GRACE_S, wall_slack(LONGEST_STRETCH_S)))


#: the forked run is killed at limit + grace x (1 + KILL_SLACK): idle, the whole child
#: (loading 2,000 obstacles, planning, the checks) takes ~2.1 s, ~11 s beside 8 busy
#: processes on 2 cores
KILL_SLACK = 1.0


def _check(row: dict) -> None:
    assert not row["problems"], (
        f"{row['world']} / {row['planner']}: {row['status']} ({row['reason']}) in "
        f"{row['wall_s']:.2f} s: {'; '.join(row['problems'])}\n{row.get('trace', '')}")


@pytest.mark.parametrize("world", REJECTED, ids=[w.name for w in REJECTED])
def test_loader_refuses(world):
    row = guarded_run(world, "prt-v", CI_TIME_LIMIT_S, kill_slack_s=KILL_SLACK)
    _check(row)
    assert row["status"] == "rejected"


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("world", PLANNED, ids=[w.name for w in PLANNED])
def test_plans_or_fails_clearly_in_time(world, planner):
    _check(guarded_run(world, planner, CI_TIME_LIMIT_S, kill_slack_s=KILL_SLACK))


@pytest.mark.slow
@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("world", PLANNED, ids=[w.name for w in PLANNED])
def test_plans_or_fails_clearly_in_time_3s(world, planner):
    _check(guarded_run(world, planner, SLOW_TIME_LIMIT_S))
