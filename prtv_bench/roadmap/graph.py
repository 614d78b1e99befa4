"""Dijkstra's shortest path on the roadmap graph (VoronoiPath, Algorithm 1 line 1).

The graph is a handful of arrays (ridge ends and lengths); it goes into adjacency arrays in
a few numpy calls and Dijkstra's algorithm (Dijkstra, "A note on two problems in connexion
with graphs", Numerische Mathematik 1, 1959) runs over them with a binary heap, stopping
as soon as the target is settled. Pure Python on purpose: the graph of a shipped workspace
keeps 500-700 edges (a median 0.55 ms here, at most 2.3 ms), and a compiled routine would
have to come from ``scipy.sparse.csgraph``, whose import (``scipy.sparse``: 0.14-0.24 s on
this machine) was a large part of every ``prtv-bench plan``'s start-up.

Ties: of two routes of exactly the same float length, the one whose last vertex was
settled first wins; the heap orders entries by (distance, vertex number), so the result is
the same on every run and machine.
"""

from __future__ import annotations

import heapq
import math

import numpy as np


def shortest_path(n_nodes: int, heads, tails, weights, source: int,
                  target: int) -> list[int] | None:
    """Dijkstra's shortest path from ``source`` to ``target`` (node numbers, both ends
    included) on the undirected graph of ``n_nodes`` nodes and the edges heads[i]–tails[i]
    of length weights[i] >= 0; None when ``target`` cannot be reached.

    An edge given twice keeps its last length (as adding it again to a graph would); a
    zero length is an edge; loops are dropped (they never shorten a route).
    """
    heads = np.asarray(heads, dtype=np.int64).reshape(-1)
    tails = np.asarray(tails, dtype=np.int64).reshape(-1)
    weights = np.asarray(weights, dtype=float).reshape(-1)
    if source == target:
        return [source]
    lo, hi = np.minimum(heads, tails), np.maximum(heads, tails)
    keep = lo != hi
    lo, hi, weights = lo[keep], hi[keep], weights[keep]
    key = lo * n_nodes + hi
    _, first_reversed = np.unique(key[::-1], return_index=True)   # last copy of each edge
    last = len(key) - 1 - first_reversed
    lo, hi, weights = lo[last], hi[last], weights[last]
    # both directions, grouped by their tail node: the neighbours of v are
    # to_node[start[v]:start[v + 1]]
    frm = np.concatenate([lo, hi])
    to = np.concatenate([hi, lo])
    w = np.concatenate([weights, weights])
    order = np.argsort(frm, kind="stable")
    start = np.searchsorted(frm[order], np.arange(n_nodes + 1)).tolist()
    to_node = to[order].tolist()
    length = w[order].tolist()

    dist = [math.inf] * n_nodes
    pred = [-1] * n_nodes
    done = [False] * n_nodes
    dist[source] = 0.0
    heap = [(0.0, source)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        d, v = pop(heap)
        if done[v]:
            continue
        done[v] = True
        if v == target:
            break
        for i in range(start[v], start[v + 1]):
            u = to_node[i]
            nd = d + length[i]
            if nd < dist[u]:
                dist[u] = nd
                pred[u] = v
                push(heap, (nd, u))
    if not done[target]:
        return None
    nodes = [target]
    while nodes[-1] != source:
        nodes.append(pred[nodes[-1]])
    return nodes[::-1]
