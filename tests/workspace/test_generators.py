"""Generated obstacles: one file + one condition = one exact, valid obstacle set."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prtv_bench.errors import WorkspaceError
from prtv_bench.workspace import Circle
from prtv_bench.workspace import generators as gen_mod
from prtv_bench.workspace.loader import DEFAULT_CONDITION, load_workspace

from .helpers import ROOT, WS1, WS2, load_text

HEAD = "bounds: {x: [0, 40], y: [0, 40]}\nstart: [2, 1]\ngoal: [36, 38]\n"


def circles_of(path_or_text, condition):
    if isinstance(path_or_text, str):
        return load_text(path_or_text, condition=condition).obstacles
    return load_workspace(path_or_text, condition=condition).obstacles


def test_same_file_and_condition_give_identical_obstacles():
    for c in (0, 1, 7, 19, 12345):
        a = load_workspace(WS1, condition=c)
        b = load_workspace(WS1, condition=c)
        assert a.obstacles == b.obstacles
        assert a.condition == c


def test_identical_in_a_fresh_process():
    code = ("from prtv_bench.workspace.loader import load_workspace as L;"
            f"print(repr(L({str(WS1)!r}, condition=3).to_spec()))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout.strip()
    assert out == repr(load_workspace(WS1, condition=3).to_spec())


def test_global_numpy_seeding_does_not_matter():
    np.random.seed(1)  # noqa: NPY002 - the legacy global state must not matter
    a = load_workspace(WS1, condition=5).obstacles
    np.random.seed(2)  # noqa: NPY002
    np.random.random(100)  # noqa: NPY002
    assert load_workspace(WS1, condition=5).obstacles == a


def test_different_conditions_differ_and_are_valid():
    seen = set()
    for c in range(20):
        ws = load_workspace(WS1, condition=c)
        assert len(ws.obstacles) == 40
        for o in ws.obstacles:
            assert isinstance(o, Circle)
            assert 0 <= o.center[0] <= 40 and 15 <= o.center[1] <= 25
            assert 0.8 <= o.radius_m <= 2.0
        assert ws.point_free(ws.start) and ws.point_free(ws.goal)
        seen.add(ws.obstacles)
    assert len(seen) == 20


def test_documented_stream_is_the_one_used():
    """The module docstring's recipe, written out independently."""
    for c in (0, 4):
        rng = np.random.default_rng(np.random.SeedSequence([0, c]))
        u = rng.random((40, 3))  # ws1: nothing near start/goal, so no candidate is dropped
        expect = tuple(Circle(center=(0 + a * 40, 15 + b * 10), radius_m=0.8 + r * 1.2)
                       for a, b, r in u)
        got = load_workspace(WS1, condition=c).obstacles
        assert len(got) == 40
        for g, e in zip(got, expect, strict=True):
            assert g.center == pytest.approx(e.center, abs=1e-12)
            assert g.radius_m == pytest.approx(e.radius_m, abs=1e-12)


def test_no_condition_means_condition_zero():
    a = load_workspace(WS1)
    assert a.condition == DEFAULT_CONDITION == 0
    assert a.obstacles == load_workspace(WS1, condition=0).obstacles


def test_condition_is_ignored_for_explicit_workspaces():
    a = load_workspace(WS2, condition=4)
    assert a.condition is None
    assert a.obstacles == load_workspace(WS2).obstacles


GEN5 = ("  - {type: random_circles, count: 3, center_x: [10, 30], center_y: [10, 30],"
        " radius: [1, 2], seed: 5}\n")
GEN6 = ("  - {type: random_circles, count: 2, center_x: [10, 30], center_y: [10, 30],"
        " radius: [1, 2], seed: 6}\n")


def test_explicit_and_generated_obstacles_combine_in_order():
    rect = "obstacles:\n  - {type: rectangle, min: [4, 4], max: [6, 9]}\n"
    ws = load_text(HEAD + rect + "generate:\n" + GEN5 + GEN6, condition=1)
    assert len(ws.obstacles) == 6 and ws.obstacles[0].min == (4.0, 4.0)
    # an entry's circles depend on its own seed and the condition only
    only5 = load_text(HEAD + "generate:\n" + GEN5, condition=1).obstacles
    only6 = load_text(HEAD + "generate:\n" + GEN6, condition=1).obstacles
    assert ws.obstacles[1:4] == only5 and ws.obstacles[4:] == only6
    swapped = load_text(HEAD + "generate:\n" + GEN6 + GEN5, condition=1).obstacles
    assert swapped == only6 + only5


def test_block_size_does_not_change_circles(monkeypatch):
    text = HEAD + ("generate: {type: random_circles, count: 30, center_x: [0, 10], "
                   "center_y: [0, 10], radius: [0.5, 2], seed: 9}\n")
    ref = load_text(text, condition=2).obstacles
    for block in (1, 7, 1000):
        monkeypatch.setattr(gen_mod, "_BLOCK", block)
        monkeypatch.setattr(gen_mod, "_BLOCK_MAX", block)
        assert load_text(text, condition=2).obstacles == ref


def test_keep_out_redraws_circles_near_start_and_goal():
    # centres all around the start: many candidates are dropped, every kept one is clear
    text = HEAD + ("generate: {type: random_circles, count: 25, center_x: [0, 8], "
                   "center_y: [0, 8], radius: [0.5, 1.5], seed: 2, keep_out: 1.5}\n")
    for c in range(5):
        ws = load_text(text, condition=c)
        assert len(ws.obstacles) == 25
        for o in ws.obstacles:
            assert math.dist(o.center, ws.start) > o.radius_m + 1.5
        assert ws.point_free(ws.start)


def test_impossible_keep_out_is_a_clear_error():
    text = HEAD + ("generate:\n  - {type: random_circles, count: 10, center_x: [1, 3], "
                   "center_y: [0, 2], radius: [1, 2], seed: 2}\n")
    with pytest.raises(WorkspaceError) as info:
        load_text(text)
    assert info.value.field == "generate[0]"
    assert "placed only 0 of 10 circles" in info.value.reason


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    x=st.tuples(st.floats(-10, 50), st.floats(0, 30)),
    y=st.tuples(st.floats(-10, 50), st.floats(0, 30)),
    r=st.tuples(st.floats(0.01, 5), st.floats(0, 3)),
    keep_out=st.floats(0, 3),
    count=st.integers(1, 60),
    seed=st.integers(0, 2**32),
    condition=st.integers(0, 2**40),
)
def test_every_generated_world_is_valid(x, y, r, keep_out, count, seed, condition):
    spec = {
        "bounds": {"x": [0, 40], "y": [0, 40]}, "start": [2, 1], "goal": [36, 38],
        "generate": [{"type": "random_circles", "count": count,
                      "center_x": [x[0], x[0] + x[1]], "center_y": [y[0], y[0] + y[1]],
                      "radius": [r[0], r[0] + r[1]], "seed": seed, "keep_out": keep_out}],
    }
    from prtv_bench.workspace.loader import workspace_from_spec

    try:
        ws = workspace_from_spec(spec, source="gen", condition=condition)
    except WorkspaceError as err:
        assert err.field == "generate[0]" and "placed only" in err.reason
        return
    assert len(ws.obstacles) == count and ws.condition == condition
    assert ws.point_free(ws.start) and ws.point_free(ws.goal)
    for o in ws.obstacles:
        assert x[0] <= o.center[0] <= x[0] + x[1] and y[0] <= o.center[1] <= y[0] + y[1]
        assert r[0] <= o.radius_m <= r[0] + r[1]
        for p in (ws.start, ws.goal):
            assert math.dist(o.center, p) > o.radius_m + keep_out
    assert workspace_from_spec(spec, source="gen", condition=condition).obstacles == \
        ws.obstacles
