"""The roadmap's Dijkstra (roadmap.graph.shortest_path): the shortest route and its length
on small graphs, against a brute force, the edge cases a Voronoi graph has (an edge given
twice, a zero-length edge, no route), and ties broken the same whatever the edges' order."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.roadmap.graph import shortest_path


def route_length(path, edges):
    """Length of ``path`` over ``edges`` {(lo, hi): w}."""
    return sum(edges[(min(a, b), max(a, b))] for a, b in itertools.pairwise(path))


def brute_force_distance(n, edges, source, target):
    """Bellman-Ford on the undirected graph: the shortest distance, inf without a route."""
    dist = [math.inf] * n
    dist[source] = 0.0
    for _ in range(n):
        for (a, b), w in edges.items():
            dist[b] = min(dist[b], dist[a] + w)
            dist[a] = min(dist[a], dist[b] + w)
    return dist[target]


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 8).flatmap(lambda n: st.tuples(
    st.just(n),
    st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1),
                       st.floats(0.0, 10.0, allow_nan=False)), max_size=20))))
def test_the_path_is_a_shortest_route(case):
    n, raw = case
    edges = {}
    for a, b, w in raw:                  # the last length of an edge given twice counts
        if a != b:
            edges[(min(a, b), max(a, b))] = w
    heads = [a for a, _, _ in raw]
    tails = [b for _, b, _ in raw]
    path = shortest_path(n, heads, tails, [w for _, _, w in raw], 0, n - 1)
    best = brute_force_distance(n, edges, 0, n - 1)
    if math.isinf(best):
        assert path is None
        return
    assert path[0] == 0 and path[-1] == n - 1
    assert all((min(a, b), max(a, b)) in edges for a, b in itertools.pairwise(path))
    assert math.isclose(route_length(path, edges), best, rel_tol=1e-12, abs_tol=1e-12)


def test_an_edge_given_twice_keeps_its_last_length():
    # 0-1 first 10 then 1: the direct edge wins over 0-2-1 (length 3) only with the last
    path = shortest_path(3, [0, 0, 2, 0], [1, 2, 1, 1], [10.0, 1.5, 1.5, 1.0], 0, 1)
    assert path == [0, 1]
    path = shortest_path(3, [0, 0, 2, 0], [1, 2, 1, 1], [1.0, 1.5, 1.5, 10.0], 0, 1)
    assert path == [0, 2, 1]


def test_a_zero_length_edge_is_an_edge():
    # two Voronoi vertices at the same point: the route goes through the zero-length ridge
    assert shortest_path(3, [0, 1], [1, 2], [0.0, 2.0], 0, 2) == [0, 1, 2]


def test_no_route_is_none():
    assert shortest_path(4, np.array([0, 2]), np.array([1, 3]), np.array([1.0, 1.0]),
                         0, 3) is None


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 40))
def test_the_path_does_not_depend_on_the_order_of_the_edges(seed, n):
    # integer lengths on a dense graph: many routes tie exactly, and the one returned must
    # not depend on how the ridges happened to be listed
    rng = np.random.default_rng(seed)
    m = 3 * n
    heads, tails = rng.integers(0, n, m), rng.integers(0, n, m)
    lengths = rng.integers(0, 4, m).astype(float)
    key = np.minimum(heads, tails) * n + np.maximum(heads, tails)
    _, first = np.unique(key, return_index=True)      # one length per edge: order-free
    heads, tails, lengths = heads[first], tails[first], lengths[first]
    path = shortest_path(n, heads, tails, lengths, 0, n - 1)
    perm = rng.permutation(len(heads))
    swap = rng.random(len(heads)) < 0.5
    h2 = np.where(swap, tails, heads)[perm]
    t2 = np.where(swap, heads, tails)[perm]
    assert shortest_path(n, h2, t2, lengths[perm], 0, n - 1) == path


def test_a_long_grid_route_is_the_shortest():
    # a 60 x 60 lattice of unit edges, corner to corner: a route of the Manhattan length
    # (118 edges), every step to a lattice neighbour
    side = 60
    idx = np.arange(side * side).reshape(side, side)
    heads = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    tails = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    lengths = np.ones(len(heads))
    path = shortest_path(side * side, heads, tails, lengths, 0, side * side - 1)
    assert len(path) - 1 == 2 * (side - 1)
    steps = np.diff(np.array(path))
    assert set(np.abs(steps).tolist()) <= {1, side}
