"""The spatial index over the open foot alternatives (tree.py) against the brute-force
argmin it replaced.

The index must return what ``argmin`` over every alternative returned: the smallest
``dx*dx + dy*dy`` among the open ones, ties broken by the lowest flat index. Ties do occur
(a lattice of alternatives, an alternative twice at the same place, the goal point asked
again and again), so the worlds below are built to have many.
"""

from __future__ import annotations

import numpy as np
import pytest

from prtv_bench.search import tree as tree_module
from prtv_bench.search.tree import OpenAlternatives, PolygonTree


@pytest.fixture(params=["default", "flush-heavy", "snapshot-heavy"])
def index_limits(request, monkeypatch):
    """The default limits; limits that fold every added alternative into the window's
    running bests at once; and limits that send every window through a fresh KD-tree
    snapshot with too few candidates per query (so the widening fallback runs)."""
    if request.param == "flush-heavy":
        monkeypatch.setattr(tree_module, "_PENDING_MAX", 1)
    if request.param == "snapshot-heavy":
        monkeypatch.setattr(tree_module, "_MATRIX_MAX", 0)
        monkeypatch.setattr(tree_module, "_FIRST_K", 1)
        monkeypatch.setattr(tree_module, "_TARGET_K", 2)
        monkeypatch.setattr(tree_module, "_PENDING_MAX", 3)
    return request.param


def brute_force(xs: list[float], ys: list[float], is_open: bytearray, qx: float,
                qy: float) -> int:
    """The old ``nearest_alternative``: einsum over every alternative, closed ones +inf,
    lowest index among equal distances, -1 when none is open."""
    if not xs:
        return -1
    d = np.column_stack([xs, ys]) - np.array([qx, qy])
    dist = np.einsum("ij,ij->i", d, d)
    dist[np.frombuffer(bytes(is_open), dtype=np.uint8) == 0] = np.inf
    k = int(np.argmin(dist))
    return k if np.isfinite(dist[k]) else -1


class World:
    """Alternatives added, closed and queried at random, mirrored in plain lists."""

    def __init__(self, seed: int, lattice: bool):
        self.rng = np.random.default_rng(seed)
        self.lattice = lattice
        self.xs: list[float] = []
        self.ys: list[float] = []
        self.open = bytearray()
        self.index = OpenAlternatives(self.xs, self.ys, self.open)

    def point(self) -> tuple[float, float]:
        if self.lattice:        # few distinct places: equal distances and duplicates
            return (float(self.rng.integers(0, 6)) * 0.5, float(self.rng.integers(0, 6)) * 0.5)
        return tuple(float(v) for v in self.rng.uniform(0, 10, 2))

    def add(self) -> None:
        x, y = self.point()
        k = len(self.xs)
        self.xs.append(x)
        self.ys.append(y)
        valid = self.rng.random() > 0.2
        self.open.append(1 if valid else 0)
        if valid:
            self.index.insert(k)

    def close_some(self) -> None:
        live = [k for k in range(len(self.open)) if self.open[k]]
        if live and self.rng.random() < 0.5:
            k = int(self.rng.choice(live))
            self.open[k] = 0
            self.index.close(k)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("lattice", [False, True])
def test_planned_queries_match_the_brute_force_argmin(seed, lattice, index_limits):
    world = World(seed, lattice)
    for _ in range(5):
        world.add()
    goal = world.point()
    for _window in range(6):
        n = int(world.rng.integers(5, 60))
        is_goal = [bool(world.rng.random() < 0.3) for _ in range(n)]
        pts = [goal if g else world.point() for g in is_goal]
        world.index.plan(np.array([p[0] for p in pts]), np.array([p[1] for p in pts]),
                         is_goal)
        # like the search: each query may be followed by closing the alternative it
        # returned and adding a polygon's two alternatives
        for j in range(n):
            got = world.index.next_nearest()
            assert got == brute_force(world.xs, world.ys, world.open, *pts[j]), (
                f"query {j} of window {_window}")
            if got >= 0 and world.rng.random() < 0.4:
                world.open[got] = 0
                world.index.close(got)
                for _ in range(2):
                    world.add()
            world.close_some()


@pytest.mark.parametrize("seed", range(4))
def test_direct_queries_match_the_brute_force_argmin(seed, index_limits):
    world = World(seed, lattice=seed % 2 == 1)
    for step in range(400):
        world.add()
        world.close_some()
        if step % 7 == 0:
            q = world.point()
            assert world.index.nearest(*q) == brute_force(world.xs, world.ys, world.open, *q)


def test_equal_distances_return_the_lowest_index(index_limits):
    xs = [1.0, -1.0, 1.0, 0.0]
    ys = [0.0, 0.0, 0.0, 1.0]
    is_open = bytearray([0, 1, 1, 1])   # 0 closed; 1, 2 and 3 all at distance 1
    index = OpenAlternatives(xs, ys, is_open)
    for k in (1, 2, 3):
        index.insert(k)
    assert index.nearest(0.0, 0.0) == 1
    index.plan(np.zeros(3), np.zeros(3), [True] * 3)
    assert index.next_nearest() == 1
    is_open[1] = 0
    index.close(1)
    assert index.next_nearest() == 2
    is_open[2] = 0
    index.close(2)
    assert index.next_nearest() == 3


def test_no_open_alternative_is_minus_one():
    xs, ys, is_open = [1.0], [1.0], bytearray([1])
    index = OpenAlternatives(xs, ys, is_open)
    index.insert(0)
    is_open[0] = 0
    index.close(0)
    assert index.nearest(0.0, 0.0) == -1


def test_polygon_tree_nearest_alternative_is_the_argmin_over_its_alternatives(index_limits):
    root = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]])
    tree = PolygonTree(root, 1.0, 1.0, root_entered_by_edge0=False)
    rng = np.random.default_rng(3)
    for _ in range(40):
        q = rng.uniform(-3, 3, 2)
        k = tree.nearest_alternative(q)
        assert k == brute_force(tree.alt_x, tree.alt_y, tree.alt_open, *q)
        if k < 0:
            break
        parent, edge = divmod(k, 3)
        feet = tree.feet[parent]
        a, b = 2 * edge, 2 * ((edge + 1) % 3)
        child = (feet[a], feet[a + 1], feet[b], feet[b + 1], tree.alt_x[k], tree.alt_y[k])
        tree.close(k)
        tree.add(child, 1.0, parent)
    assert len(tree) > 10


# ------------------------------------------------------------------ objective draws
