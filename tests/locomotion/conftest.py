"""Shared plans and (session-cached) simulations of the locomotion tests.

Plans are built by hand with :mod:`prtv_bench.locomotion.synthetic` (the planner's foot rule);
worlds are built directly from the workspace dataclasses.
"""

from __future__ import annotations

import numpy as np
import pytest

from prtv_bench.locomotion import LocomotionParams, simulate_plan
from prtv_bench.locomotion.synthetic import make_plan, passage_lengths, strip


@pytest.fixture(scope="session")
def straight_plan():
    """A straight strip of 10 equilateral 1.25 m polygons."""
    return make_plan(strip([1.25] * 10))


@pytest.fixture(scope="session")
def straight_result(straight_plan):
    return simulate_plan(straight_plan)


@pytest.fixture(scope="session")
def passage_nominal_lengths():
    """1.25 m, shrinking by 0.8 per step to 0.45 m, holding, growing back to 1.25 m."""
    return passage_lengths(high=1.25, low=0.45, ratio=0.8)


@pytest.fixture(scope="session")
def passage_plan(passage_nominal_lengths):
    return make_plan(strip(passage_nominal_lengths), planner="prt-v")


@pytest.fixture(scope="session")
def passage_result(passage_plan):
    """The shape-pull gait (the first one) on the passage: its size-change behaviour."""
    return simulate_plan(passage_plan, LocomotionParams(gait="shape_pull"))


@pytest.fixture(scope="session")
def circle_field():
    """150 random circles (seed 7) and a rectangle in a 20 m square: more circles than one
    chunk of the clearance check, beside an obstacle shapely measures."""
    from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace

    rng = np.random.default_rng(7)
    circles = tuple(Circle((float(x), float(y)), float(r)) for x, y, r in zip(
        rng.uniform(-8, 8, 150), rng.uniform(-8, 8, 150), rng.uniform(0.1, 0.6, 150),
        strict=True))
    return Workspace(name="w", bounds=Bounds(-10, 10, -10, 10), start=(0, 0), goal=(9, 9),
                     obstacles=circles + (Rectangle((-9.5, -9.5), (-9.0, 9.0)),))
