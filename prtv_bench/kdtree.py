"""k-nearest-neighbour queries over fixed 2-D points (pykdtree), for the exact searches of
the roadmap's clearance, the workspace's circle distances and the search's index of open
foot alternatives.

Every caller uses the neighbours only as candidates: it computes the exact value it needs
(a distance with its own numpy expression, ties broken by the lowest number) and proves
from the k-th neighbour's distance that no point left out could win, so the answers do not
depend on the tree's own rounding or tie order. Why pykdtree and not ``scipy.spatial``:
``import scipy.spatial`` also loads ``scipy.sparse`` and ``scipy.linalg`` (0.3-0.6 s on this
project's machine), which made up most of the start-up of ``prtv-bench plan``; pykdtree
loads in about 2 ms and answers as fast (6 µs for one 4-neighbour query among 700 points).
Its queries may use OpenMP threads over the query points (one unless ``OMP_NUM_THREADS`` is
set, ``prtv_bench/__init__.py``); each point's answer is computed alone, so it does not depend
on the number of threads.
"""

from __future__ import annotations

import numpy as np
from pykdtree.kdtree import KDTree as _PyKDTree


class KDTree:
    """The k nearest of fixed points (n, 2) to query points, nearest first."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        if not len(self.points):
            raise ValueError("a KD-tree needs at least one point")
        self._tree = _PyKDTree(self.points)

    def __len__(self) -> int:
        return len(self.points)

    def query(self, pts: np.ndarray, k: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """((m, k) distances, (m, k) point numbers (int64)) of the ``k`` nearest points to
        each of ``pts`` (m, 2) or one point (2,), nearest first; ``k`` is capped at the
        number of points."""
        q = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
        k = max(1, min(int(k), len(self.points)))
        dist, idx = self._tree.query(q, k=k)
        return (np.asarray(dist, dtype=np.float64).reshape(len(q), k),
                np.asarray(idx, dtype=np.int64).reshape(len(q), k))

    def nearest(self, point) -> int:
        """Number of the point nearest to ``point`` (2,) by ``dx*dx + dy*dy``, the lowest
        number among exact ties: the tree proposes candidates, and it is asked for more
        until the farthest one it returned is surely farther than the best (a relative
        slack of 1e-12 covers its own rounding of the distances)."""
        p = np.asarray(point, dtype=np.float64).reshape(2)
        n = len(self.points)
        k = min(2, n)
        while True:
            dist, idx = self.query(p, k)
            cand = np.sort(idx[0])
            d = self.points[cand] - p
            d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
            best = int(cand[int(np.argmin(d2))])           # argmin: the first, lowest number
            far = float(dist[0, -1])
            if k >= n or float(d2.min()) < far * far * (1.0 - 1e-12):
                return best
            k = min(4 * k, n)


def circle_signed_distance(tree: KDTree, radii: np.ndarray, pts: np.ndarray,
                           k: int) -> np.ndarray:
    """min over circles of ``‖p - c‖ - r`` for each of ``pts`` (n, 2), ``tree`` over the
    circles' centres and ``radii`` theirs: exactly the brute force's float.

    Each point looks at its ``k`` nearest centres first. A circle left out is at least
    ``dist_k - r_max`` away; where that does not exceed the best found (+1e-9 for the
    tree's rounding; one large circle among small ones makes most points so), the point
    is asked again with 4x as many centres, up to all. The minimum over a set that holds
    the nearest circle, with the brute force's numpy expression, is the brute force's
    value. A point costs O(k log n) instead of O(n).
    """
    centers = tree.points
    m = len(centers)
    r_max = float(np.max(radii))
    out = np.empty(len(pts))
    todo = np.arange(len(pts))
    k = min(k, m)
    while len(todo):
        unsure = []
        step = max(1, (1 << 20) // k)              # bound the (points, k, 2) temporary
        for lo in range(0, len(todo), step):
            rows = todo[lo:lo + step]
            p = pts[rows]
            dist, idx = tree.query(p, k=k)
            best = (np.linalg.norm(p[:, None, :] - centers[idx], axis=2)
                    - radii[idx]).min(axis=1)
            out[rows] = best
            if k < m:
                unsure.append(rows[dist[:, -1] - r_max <= best + 1e-9])
        todo = np.concatenate(unsure) if unsure else np.zeros(0, dtype=int)
        k = min(4 * k, m)
    return out
