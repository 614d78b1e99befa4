"""prtv_bench.kdtree (pykdtree underneath): the k nearest points in order, and the exact
nearest with the lowest number among ties, against a brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.kdtree import KDTree


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 200), k=st.integers(1, 12),
       m=st.integers(1, 20))
def test_query_gives_the_k_nearest_nearest_first(seed, n, k, m):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 2)) * 10.0
    queries = rng.normal(size=(m, 2)) * 12.0
    dist, idx = KDTree(pts).query(queries, k=k)
    kk = min(k, n)
    assert dist.shape == idx.shape == (m, kk) and idx.dtype == np.int64
    brute = np.sort(np.linalg.norm(queries[:, None] - pts[None], axis=2), axis=1)[:, :kk]
    assert np.allclose(dist, brute, rtol=1e-12, atol=1e-12)
    assert np.all(np.diff(dist, axis=1) >= 0)
    assert np.allclose(np.linalg.norm(queries[:, None] - pts[idx], axis=2), dist)


def test_one_point_query_is_one_row():
    dist, idx = KDTree(np.array([[0.0, 0.0], [3.0, 4.0]])).query((3.0, 0.0), k=1)
    assert dist.shape == (1, 1) and idx.tolist() == [[0]]


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60))
def test_nearest_is_the_lowest_number_among_exact_ties(seed, n):
    # points on a small integer lattice: many lie at exactly the same distance
    rng = np.random.default_rng(seed)
    pts = rng.integers(-3, 4, size=(n, 2)).astype(float)
    q = rng.integers(-4, 5, size=2).astype(float) / 2.0
    d2 = ((pts - q) ** 2).sum(axis=1)
    want = int(np.flatnonzero(d2 == d2.min())[0])
    assert KDTree(pts).nearest(q) == want


def test_an_empty_tree_is_refused():
    with pytest.raises(ValueError, match="at least one point"):
        KDTree(np.zeros((0, 2)))
