"""The compiled grid index of the open foot alternatives (grid_index.py): the same answer as
the brute-force argmin (smallest ``dx*dx + dy*dy``, lowest flat index among ties, -1 when
nothing is open), uncompiled and compiled, for points inside, on the edge of and outside
its box, and the same plans when a search uses it from its first window."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.search import grid_index, tree
from prtv_bench.search.grid_index import PLAIN_FUNCTIONS, GridAlternatives

COMPILED = grid_index._functions()


def brute_force(xs, ys, is_open, qx, qy) -> int:
    best, best_d = -1, np.inf
    for k in range(len(xs)):
        if is_open[k]:
            d = (xs[k] - qx) * (xs[k] - qx) + (ys[k] - qy) * (ys[k] - qy)
            if d < best_d:
                best, best_d = k, d
    return best


@pytest.fixture(params=["plain", "compiled"])
def functions(request):
    if request.param == "compiled":
        if COMPILED is None:
            pytest.skip("numba is off or unavailable")
        return COMPILED
    return PLAIN_FUNCTIONS


coordinate = st.one_of(st.floats(-5.0, 15.0, allow_nan=False),
                       st.sampled_from([0.0, 2.5, 5.0, 7.5, 10.0]))    # ties and cell edges


@settings(max_examples=150, deadline=None)
@given(points=st.lists(st.tuples(coordinate, coordinate), min_size=1, max_size=60),
       queries=st.lists(st.tuples(coordinate, coordinate), min_size=1, max_size=15),
       closed=st.lists(st.integers(0, 59), max_size=30),
       box=st.sampled_from([(0.0, 0.0, 10.0, 10.0), (2.0, 3.0, 4.0, 9.0),
                            (5.0, 5.0, 5.0, 5.0), (0.0, 0.0, 100.0, 0.5)]),
       max_cells=st.sampled_from([1, 4, 9, 64, 4096]))
def test_grid_nearest_is_the_brute_force_argmin(points, queries, closed, box, max_cells):
    """Points and queries in and around the box (a box of no area, a thin one), points
    repeated and on cell edges, some closed, grids from one cell to the default: every
    answer is the argmin's."""
    for functions in [PLAIN_FUNCTIONS] + ([COMPILED] if COMPILED else []):
        xs = [p[0] for p in points]
        ys = [p[1] for p in points]
        is_open = bytearray([1] * len(xs))
        grid = GridAlternatives(xs, ys, box, 4, functions, max_cells)
        for k in range(len(xs)):
            grid.insert(k)
        for k in closed:
            if k < len(xs) and is_open[k]:
                is_open[k] = 0
                grid.close(k)
        for qx, qy in queries:
            assert grid.nearest(qx, qy) == brute_force(xs, ys, is_open, qx, qy)


@pytest.mark.parametrize("max_cells", [4, 9, 64, 4096])
@pytest.mark.parametrize("lattice", [False, True])
def test_random_worlds_match_the_argmin(functions, max_cells, lattice):
    """Uniform points (and, on a lattice, many ties) over a box a little smaller than
    their spread, queried all over it: crowded cells make a wrong ring bound show."""
    rng = np.random.default_rng(max_cells + lattice)
    for _world in range(30):
        n = int(rng.integers(1, 120))
        pts = (rng.integers(0, 9, (n, 2)) * 1.25 if lattice
               else rng.uniform(-1, 11, (n, 2)))
        xs, ys = pts[:, 0].tolist(), pts[:, 1].tolist()
        is_open = bytearray([1] * n)
        grid = GridAlternatives(xs, ys, (0.0, 0.0, 10.0, 10.0), 4, functions, max_cells)
        for k in rng.permutation(n).tolist():
            grid.insert(k)
        for k in rng.choice(n, n // 3, replace=False).tolist():
            is_open[k] = 0
            grid.close(k)
        for qx, qy in rng.uniform(-2, 12, (20, 2)).tolist():
            assert grid.nearest(qx, qy) == brute_force(xs, ys, is_open, qx, qy)


def test_ties_go_to_the_lowest_index_and_an_empty_grid_answers_minus_one(functions):
    xs = [1.0, -1.0, 1.0, 0.0]
    ys = [0.0, 0.0, 0.0, 1.0]
    grid = GridAlternatives(xs, ys, (-1.0, -1.0, 1.0, 1.0), 2, functions)
    for k in (3, 2, 1):                     # inserted out of order
        grid.insert(k)
    assert grid.nearest(0.0, 0.0) == 1      # 1, 2 and 3 all at distance 1
    grid.close(1)
    grid.plan(np.zeros(2), np.zeros(2), [True, True])
    assert grid.next_nearest() == 2
    grid.close(2)
    assert grid.next_nearest() == 3
    grid.close(3)
    grid.close(3)                           # closing twice changes nothing
    assert grid.open_count == 0
    assert grid.nearest(0.0, 0.0) == -1


def test_a_growing_tree_keeps_the_argmin_through_insert_and_close(functions):
    """Like the search: ids arrive in increasing order past the first capacity, the
    answer is closed and two new alternatives join."""
    rng = np.random.default_rng(5)
    xs, ys, is_open = [], [], bytearray()
    grid = GridAlternatives(xs, ys, (0.0, 0.0, 10.0, 10.0), 1, functions)
    for step in range(600):
        for _ in range(2):
            xs.append(float(rng.uniform(-1, 11)))
            ys.append(float(rng.uniform(-1, 11)))
            is_open.append(1)
            grid.insert(len(xs) - 1)
        q = rng.uniform(-2, 12, 2)
        k = grid.nearest(*q)
        assert k == brute_force(xs, ys, is_open, *q), step
        is_open[k] = 0
        grid.close(k)


def test_planned_answers_stay_the_argmin_while_the_tree_grows_and_closes(functions):
    """Like the search, with windows longer than a chunk of answers and a recurring goal
    point among the queries: each answer of ``next_nearest`` is the argmin at the moment it
    is asked, though it was found chunks earlier and alternatives came and went since."""
    rng = np.random.default_rng(11)
    xs, ys, is_open = [], [], bytearray()
    grid = GridAlternatives(xs, ys, (0.0, 0.0, 10.0, 10.0), 1, functions, 64)
    goal = (9.0, 9.0)
    asked = 0
    for window in range(12):
        m = int(rng.integers(1, 3 * grid_index._CHUNK))
        q = rng.uniform(-2, 12, (m, 2))
        q[rng.random(m) < 0.3] = goal                   # the goal point recurs
        grid.plan(q[:, 0], q[:, 1], [False] * m)
        for j in range(m):
            k = grid.next_nearest()
            assert k == brute_force(xs, ys, is_open, *q[j]), (window, j)
            asked += 1
            if k >= 0 and rng.random() < 0.5:           # a free polygon: close, add two
                is_open[k] = 0
                grid.close(k)
            for _ in range(int(rng.integers(0, 3))):
                xs.append(float(rng.uniform(-1, 11)))
                ys.append(float(rng.uniform(-1, 11)))
                is_open.append(1)
                grid.insert(len(xs) - 1)
    assert asked > 5 * grid_index._CHUNK


def test_a_planned_answer_goes_to_a_lower_id_inserted_as_near(functions):
    """Ties among planned answers follow the argmin's rule: an alternative inserted at the
    same distance as the planned answer replaces it only when its id is lower."""
    xs = [0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0]
    ys = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    grid = GridAlternatives(xs, ys, (-2.0, -2.0, 2.0, 2.0), 8, functions)
    grid.insert(5)                          # (1, 0)
    grid.plan(np.zeros(3), np.zeros(3), [False] * 3)
    assert grid.next_nearest() == 5         # the chunk's answers are found: 5 for all
    grid.insert(7)                          # (1, 0) again, a higher id: no change
    grid.insert(1)                          # (-1, 0), as near, a lower id: it wins
    assert grid.next_nearest() == 1
    grid.close(1)
    assert grid.next_nearest() == 5


def test_a_second_insert_and_a_negative_close_change_nothing(functions):
    xs, ys = [1.0, 2.0, 9.0], [1.0, 2.0, 9.0]
    grid = GridAlternatives(xs, ys, (0.0, 0.0, 10.0, 10.0), 3, functions, 16)
    for k in (0, 1, 2, 2):                  # 2 twice
        grid.insert(k)
    grid.close(-1)
    assert grid.open_count == 3
    assert grid.nearest(9.0, 9.0) == 2
    grid.close(2)
    assert grid.nearest(9.0, 9.0) == 1 and grid.open_count == 2
    with pytest.raises(ValueError, match="ids are >= 0"):
        grid.insert(-1)


def test_the_tree_moves_to_the_grid_only_when_it_is_large(monkeypatch):
    if COMPILED is None:
        pytest.skip("numba is off or unavailable")
    root = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]])
    small = tree.PolygonTree(root, 1.0, 1.0, root_entered_by_edge0=False)
    small.plan_queries(np.zeros(1), np.zeros(1), [False])
    assert isinstance(small._index, tree.OpenAlternatives)
    monkeypatch.setattr(tree, "_GRID_FROM", 0)
    monkeypatch.setattr(tree, "_GRID_COLD_AFTER", 0)
    large = tree.PolygonTree(root, 1.0, 1.0, root_entered_by_edge0=False,
                             box=(-3.0, -3.0, 3.0, 3.0))
    large.plan_queries(np.array([0.5, 2.0]), np.array([2.0, -2.0]), [False, False])
    assert isinstance(large._index, GridAlternatives)
    for q in ([0.5, 2.0], [2.0, -2.0]):
        assert large.next_nearest() == brute_force(large.alt_x, large.alt_y,
                                                   large.alt_open, *q)


PINNED_TESTS = Path(__file__).with_name("test_pinned_plans.py")


@pytest.mark.parametrize("key", ["ws1-prt-0", "ws3-prt-2", "mixed-prt-v-off", "ws1-prt-va-1"])
def test_plans_with_the_grid_from_the_first_window_are_the_pinned_ones(key, monkeypatch):
    """Every window of these searches asks the grid (thresholds 0): the plans and the
    search counters are the pinned ones, which the KD-tree index gave."""
    if COMPILED is None:
        pytest.skip("numba is off or unavailable")
    from tests.search import test_pinned_plans as pinned

    cases = {"ws1-prt-0": (pinned.WS1, 0, "prt", 0), "ws3-prt-2": (pinned.WS3, None, "prt", 2),
             "mixed-prt-v-off": ("mixed", None, "prt-v", 0, False),
             "ws1-prt-va-1": (pinned.WS1, 0, "prt-va", 1)}
    monkeypatch.setattr(tree, "_GRID_FROM", 0)
    monkeypatch.setattr(tree, "_GRID_COLD_AFTER", 0)
    case = cases[key]
    plan = pinned.run_case(*case)
    status, iterations, tree_size, resets, backtracks, digest = pinned.PINNED[case]
    assert (plan.status, plan.iterations, plan.tree_size, plan.resets) == (
        status, iterations, tree_size, resets)
    assert pinned.plan_digest(plan) == digest


def test_without_numba_a_large_search_keeps_the_kd_tree_and_the_pinned_plan():
    """PRTV_BENCH_NUMBA=0: the trees of PRT on workspace 3 (seed 1, 32,464 iterations) ask
    for the grid from their first window (threshold 0), stay on the KD-tree index and plan
    the pinned plan."""
    script = (
        "import sys; sys.path.insert(0, sys.argv[1]); import test_pinned_plans as t\n"
        "from prtv_bench.search import grid_index, tree\n"
        "tree._GRID_FROM = tree._GRID_COLD_AFTER = 0\n"
        "key = (t.WS3, None, 'prt', 1)\n"
        "plan = t.run_case(*key)\n"
        "assert grid_index._state == 'off', grid_index._state\n"
        "print(plan.iterations, t.plan_digest(plan) == t.PINNED[key][5])\n")
    env = {**os.environ, "PRTV_BENCH_NUMBA": "0"}
    out = subprocess.run([sys.executable, "-c", script, str(PINNED_TESTS.parent)], env=env,
                         capture_output=True, text=True, timeout=600, check=True)
    assert out.stdout.split() == ["32464", "True"]
