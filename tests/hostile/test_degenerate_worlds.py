"""Degenerate and extreme worlds through run_planner for each paper planner (issue 5,
part 2): the loader refuses what it must; everything else plans (basic invariants hold) or
ends with a clear status within its time limit plus one second. Each run is a forked child
killed shortly after that bound, so a hang fails the test instead of stalling CI."""

from __future__ import annotations

import pytest

from .worlds import PLANNERS, guarded_run, worlds

CI_TIME_LIMIT_S = 0.5
SLOW_TIME_LIMIT_S = 3.0

WORLDS = worlds()
REJECTED = [w for w in WORLDS if w.expect == "rejected"]
PLANNED = [w for w in WORLDS if w.expect == "plan"]


def _check(row: dict) -> None:
    assert not row["problems"], (
        f"{row['world']} / {row['planner']}: {row['status']} ({row['reason']}) in "
        f"{row['wall_s']:.2f} s: {'; '.join(row['problems'])}\n{row.get('trace', '')}")


@pytest.mark.parametrize("world", REJECTED, ids=[w.name for w in REJECTED])
def test_loader_refuses(world):
    row = guarded_run(world, "prt-v", CI_TIME_LIMIT_S, kill_slack_s=0.5)
    _check(row)
    assert row["status"] == "rejected"


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("world", PLANNED, ids=[w.name for w in PLANNED])
def test_plans_or_fails_clearly_in_time(world, planner):
    _check(guarded_run(world, planner, CI_TIME_LIMIT_S, kill_slack_s=0.5))


@pytest.mark.slow
@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize("world", PLANNED, ids=[w.name for w in PLANNED])
def test_plans_or_fails_clearly_in_time_3s(world, planner):
    _check(guarded_run(world, planner, SLOW_TIME_LIMIT_S))
