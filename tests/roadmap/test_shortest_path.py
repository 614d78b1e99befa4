"""The roadmap's Dijkstra (voronoi.shortest_path, scipy's csgraph under it): the shortest
route and its length on small graphs, against a brute force, and the edge cases a Voronoi
graph has (an edge given twice, a zero-length edge, no route)."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.roadmap.voronoi import shortest_path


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
