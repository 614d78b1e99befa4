"""The random tree of support polygons of one segment (T_i of Algorithm 3).

Every polygon's three foot alternatives and the nominal length its children get
(NextNominalLength, Algorithm 4 line 13) are computed once, when the polygon joins the tree:
they depend on the polygon alone. ``nearest_alternative`` (FootAlts.ClosestTo, line 16) asks a
spatial index over the *open* alternatives (:class:`OpenAlternatives`) instead of scanning
every alternative of the tree: the scan cost O(tree) per iteration and dominated PRT's time
(the search-speed work). Once the tree holds many alternatives (``_GRID_FROM``) it moves them to a
compiled uniform grid (:mod:`.grid_index`), which gives the same answers with less upkeep
per iteration; without numba it keeps the KD-tree index.

The tree is stored in Python lists (the search loop reads single values, which numpy
scalars make slow); :meth:`PolygonTree.feet_array` gives a polygon's feet as the (3, 2)
array the rest of the package uses.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from prtv_bench.kdtree import KDTree
from prtv_bench.numba_support import numba_loaded
from prtv_bench.search import grid_index
from prtv_bench.search.scalar import Feet, foot_alternatives

NextLength = Callable[[float, np.ndarray], float]

#: snapshot candidates fetched per planned query (the goal point, asked again and again
#: while the alternatives nearest to it close one by one, gets _TARGET_K). These three
#: sizes only decide how the exact answer is found, not the answer (the plans are the
#: same with any of them); 4 and 16 replaced 8 and 24 (``benchmarks/search_speed.py
#: --baseline c3b8df7``: the same plans, 0.91 of the time over workspace 3's seeds 0-4)
_FIRST_K = 4
_TARGET_K = 64
#: at the start of a window of planned queries the buffer of alternatives added since the
#: snapshot is folded into a new snapshot when (buffer x window) exceeds this; below, the
#: buffer's best for each query is one (buffer x window) distance matrix
_MATRIX_MAX = 1 << 18
#: alternatives added during a window are checked one by one until this many are
#: pending, then folded into the window's running bests in one vectorised step
_PENDING_MAX = 16
#: relative slack between the KD-tree's distances and the exact ones (a few ulps apart):
#: a candidate, and every point the KD-tree did not return, is provably farther than the
#: best found only when its KD distance squared exceeds the best by more than this
_KD_SLACK = 1e-12
#: a tree moves to the compiled grid index once it holds this many alternatives (3 per
#: polygon; the KD-tree index is cheap on small trees) ...
_GRID_FROM = 768
#: ... and, where numba is not loaded yet, once it has answered this many queries: the
#: first use of numba in a process costs 0.75-0.83 s (import, cache load), which the grid
#: (~8 µs less per iteration on PRT's workspace-3 trees) only wins back over a long search;
#: a batch worker that has rolled a plan has it loaded. The plans are the same either way
#: (tests/search/test_grid_index.py).
_GRID_COLD_AFTER = 16384


class OpenAlternatives:
    """Exact nearest *open* foot alternative, as ``argmin`` over all alternatives would
    find it: the smallest squared distance ``dx*dx + dy*dy`` (the same floats the old
    ``einsum`` scan computed), ties broken by the lowest flat index.

    Two parts: a KD-tree *snapshot* of the alternatives open when it was built, and a
    *buffer* of those added since. The search draws its objective points ahead
    (:meth:`plan`), so both parts answer a whole window of queries at once: the snapshot
    with one batched KD-tree query (the nearest few of its points for each query), the
    buffer with a running best per query, updated as each alternative is added.
    :meth:`next_nearest` then only checks a few candidates. The KD-tree only proposes:
    every candidate's distance is recomputed exactly, closed ones are skipped, and a
    query widens (a direct KD-tree query with more neighbours) until no point it did not
    look at can be as near as the best (``_KD_SLACK``), so the answer, ties included, is
    the brute-force argmin's. A closed alternative stays in the snapshot (skipped) until
    the snapshot is rebuilt, which happens when half of it is closed or the buffer has
    grown too large for the next window.
    """

    def __init__(self, xs: list[float], ys: list[float], is_open: bytearray):
        self._xs, self._ys, self._open = xs, ys, is_open
        self._snap: KDTree | None = None
        self._snap_ids = np.zeros(0, dtype=np.int64)
        self._snap_closed = 0
        self._buf_ids: list[int] = []           # increasing flat ids
        self._buf_row: dict[int, int] = {}
        self._buf = np.empty((256, 2))          # their positions; +inf once closed
        # the planned window
        self._qx = np.zeros(0)
        self._qy = np.zeros(0)
        self._qxl: list[float] = []
        self._qyl: list[float] = []
        self._goal: list[bool] = []
        self._j = 0
        self._cand: list[list[int]] = []
        self._cand_d: list[list[float]] = []
        self._best_d = np.zeros(0)
        self._best_k = np.zeros(0, dtype=np.int64)
        self._pending: list[int] = []           # inserted since the last _flush

    # ------------------------------------------------------------------ updates
    def insert(self, k: int) -> None:
        """Index the open alternative ``k`` (flat ids arrive in increasing order)."""
        m = len(self._buf_ids)
        if m == len(self._buf):
            buf = np.empty((2 * m, 2))
            buf[:m] = self._buf
            self._buf = buf
        self._buf[m] = (self._xs[k], self._ys[k])
        self._buf_ids.append(k)
        self._buf_row[k] = m
        if self._j < len(self._qx):            # planned queries still to come
            self._pending.append(k)
            if len(self._pending) >= _PENDING_MAX:
                self._flush()

    def _flush(self) -> None:
        """Fold the pending alternatives into the running bests of the queries to come."""
        is_open = self._open
        pending = [a for a in self._pending if is_open[a]]
        self._pending = []
        s = self._j
        if s >= len(self._qx) or not pending:
            return
        xs, ys = self._xs, self._ys
        px = np.array([xs[a] for a in pending])[:, None]
        py = np.array([ys[a] for a in pending])[:, None]
        dx = px - self._qx[None, s:]
        dy = py - self._qy[None, s:]
        d = dx * dx + dy * dy                           # (pending, queries to come)
        row = d.argmin(axis=0)                          # lowest id among ties
        cols = np.arange(len(row))
        d = d[row, cols]
        nearer = d < self._best_d[s:]                   # strict: older ids win ties
        np.copyto(self._best_d[s:], d, where=nearer)
        np.copyto(self._best_k[s:], np.asarray(pending)[row], where=nearer)

    def close(self, k: int) -> None:
        """Alternative ``k`` was closed (the caller cleared its open flag)."""
        row = self._buf_row.pop(k, None)
        if row is not None:
            self._buf[row] = np.inf
            return
        self._snap_closed += 1
        if 2 * self._snap_closed > len(self._snap_ids):
            self._rebuild()
            self._plan_rest()

    def _rebuild(self) -> None:
        """A new snapshot of every open alternative; the buffer empties."""
        ids = np.flatnonzero(np.frombuffer(self._open, dtype=np.uint8))
        self._snap_ids = ids
        self._snap_closed = 0
        if len(ids):
            pts = np.column_stack((np.asarray(self._xs)[ids], np.asarray(self._ys)[ids]))
            self._snap = KDTree(pts)
        else:
            self._snap = None
        self._buf_ids = []
        self._buf_row = {}

    # ------------------------------------------------------------------ queries
    def plan(self, qx: np.ndarray, qy: np.ndarray, goal: list[bool]) -> None:
        """The next queries, in order; :meth:`next_nearest` answers them one by one.
        ``goal[j]``: query ``j`` is the segment's goal point (asked repeatedly)."""
        self._qx, self._qy = qx, qy
        self._qxl, self._qyl = qx.tolist(), qy.tolist()
        self._goal = goal
        self._j = 0
        m = len(self._buf_ids)
        if m and m * len(qx) > _MATRIX_MAX:
            self._rebuild()
        self._plan_rest()

    def _plan_rest(self) -> None:
        """Snapshot candidates and buffer bests of the planned queries not yet asked."""
        s, w = self._j, len(self._qx)
        self._pending = []                      # in the buffer, hence in the bests below
        self._cand = [[] for _ in range(s)]
        self._cand_d = [[] for _ in range(s)]
        self._best_d = np.full(w, np.inf)
        self._best_k = np.full(w, -1, dtype=np.int64)
        if s >= w:
            return
        n = len(self._snap_ids)
        if n:
            qx, qy = self._qx[s:], self._qy[s:]
            k = min(_FIRST_K, n)
            dist, idx = self._snap.query(np.column_stack([qx, qy]), k=k)
            ids = self._snap_ids[idx].tolist()
            dl = dist.tolist()
            goal = self._goal[s:]
            if any(goal):
                j = goal.index(True)
                kg = min(_TARGET_K, n)
                gd, gi = self._snap.query((float(qx[j]), float(qy[j])), k=kg)
                gd, gi = gd[0], gi[0]
                g_ids, g_d = self._snap_ids[gi].tolist(), gd.tolist()
                for t, is_goal in enumerate(goal):
                    if is_goal:
                        ids[t], dl[t] = g_ids, g_d
            self._cand += ids
            self._cand_d += dl
        else:
            self._cand += [[] for _ in range(w - s)]
            self._cand_d += [[] for _ in range(w - s)]
        m = len(self._buf_ids)
        if m:
            bx = self._buf[:m, 0:1]
            by = self._buf[:m, 1:2]
            dx = bx - self._qx[None, s:]
            dy = by - self._qy[None, s:]
            d = dx * dx + dy * dy                       # (m, w - s)
            row = d.argmin(axis=0)                      # lowest row (id) among ties
            best = d[row, np.arange(w - s)]
            self._best_d[s:] = best
            found = np.isfinite(best)
            self._best_k[s:] = np.where(found, np.asarray(self._buf_ids)[row], -1)

    def next_nearest(self) -> int:
        """Answer the next planned query: flat id of the nearest open alternative, or -1."""
        j = self._j
        self._j = j + 1
        qx, qy = self._qxl[j], self._qyl[j]
        best_k = int(self._best_k[j])
        if best_k >= 0 and not self._open[best_k]:
            best_d, best_k = self._buffer_nearest(qx, qy)
        else:
            best_d = float(self._best_d[j])
        xs, ys, is_open = self._xs, self._ys, self._open
        for a in self._pending:                 # newer than every id in the bests
            if is_open[a]:
                dx = xs[a] - qx
                dy = ys[a] - qy
                d = dx * dx + dy * dy
                if d < best_d:
                    best_d, best_k = d, a
        cand_d = self._cand_d[j]
        scale = 1.0 - _KD_SLACK
        for a, dk in zip(self._cand[j], cand_d, strict=True):
            if dk * dk * scale > best_d:
                return best_k               # this and every point behind it are farther
            if not is_open[a]:
                continue
            dx = xs[a] - qx
            dy = ys[a] - qy
            d = dx * dx + dy * dy
            if d < best_d or (d == best_d and a < best_k):
                best_d, best_k = d, a
        n = len(self._snap_ids)
        if len(cand_d) >= n:
            return best_k                   # the snapshot has no point left unseen
        return self._snapshot_nearest(qx, qy, best_d, best_k, 4 * len(cand_d))

    def nearest(self, qx: float, qy: float) -> int:
        """Nearest open alternative to (qx, qy), unplanned (a direct query)."""
        best_d, best_k = self._buffer_nearest(qx, qy)
        if not len(self._snap_ids):
            return best_k
        return self._snapshot_nearest(qx, qy, best_d, best_k, _FIRST_K)

    def _buffer_nearest(self, qx: float, qy: float) -> tuple[float, int]:
        m = len(self._buf_ids)
        if not m:
            return math.inf, -1
        dx = self._buf[:m, 0] - qx
        dy = self._buf[:m, 1] - qy
        d = dx * dx + dy * dy
        i = int(d.argmin())
        if d[i] < math.inf:
            return float(d[i]), self._buf_ids[i]
        return math.inf, -1

    def _snapshot_nearest(self, qx: float, qy: float, best_d: float, best_k: int,
                          k: int) -> int:
        """Direct KD-tree queries with ever more neighbours until the best is proven."""
        n = len(self._snap_ids)
        xs, ys, is_open, ids = self._xs, self._ys, self._open, self._snap_ids
        while True:
            k = max(1, min(k, n))
            dist, idx = self._snap.query((qx, qy), k=k)
            dist, idx = dist[0], idx[0]
            for a in ids[idx].tolist():
                if not is_open[a]:
                    continue
                dx = xs[a] - qx
                dy = ys[a] - qy
                d = dx * dx + dy * dy
                if d < best_d or (d == best_d and a < best_k):
                    best_d, best_k = d, a
            last = float(dist[-1])
            if k >= n or (best_k >= 0 and best_d < last * last * (1.0 - _KD_SLACK)):
                return best_k
            k *= 4


class PolygonTree:
    """Polygons (feet, L̂, parent) with their foot alternatives.

    Polygon ``i`` has the flat alternatives ``3i + e`` (``e`` its edge); ``alt_x``/``alt_y``
    hold their positions and ``alt_open`` whether they may still be picked.
    ``next_length`` is NextNominalLength, or a float for a fixed nominal length (PRT).
    """

    def __init__(self, root_feet: np.ndarray | Feet, root_length: float,
                 next_length: NextLength | float, *, root_entered_by_edge0: bool,
                 back_when_resized: bool = False,
                 box: tuple[float, float, float, float] | None = None):
        self._next_length = next_length
        self._box = box                 # the sampling box (x_min, y_min, x_max, y_max)
        self._grid_tried = False
        self._queries = 0               # objective points planned so far
        self._back_when_resized = back_when_resized
        self.feet: list[Feet] = []
        self.length: list[float] = []
        self.parent: list[int] = []
        self.child_length: list[float] = []
        self.alt_x: list[float] = []
        self.alt_y: list[float] = []
        self.alt_open = bytearray()
        self._index: OpenAlternatives | grid_index.GridAlternatives = OpenAlternatives(
            self.alt_x, self.alt_y, self.alt_open)
        self.add(root_feet, root_length, -1, entered_by_edge0=root_entered_by_edge0)

    def __len__(self) -> int:
        return len(self.length)

    def add(self, feet: np.ndarray | Feet, length: float, parent: int, *,
            entered_by_edge0: bool = True) -> int:
        """Add a polygon; its edge 0 is the edge it was entered by and offers no
        alternative (rolling back over it only recreates the parent), unless
        ``back_when_resized`` and the children are more than 1 % smaller than this polygon:
        rolling back then is a step in place that shrinks the truss (prt-va; growing needs
        no such step, the truss grows where there is room)."""
        if isinstance(feet, np.ndarray):
            feet = tuple(float(v) for v in feet.reshape(6))
        length = float(length)
        i = len(self.length)
        self.feet.append(feet)
        self.length.append(length)
        self.parent.append(parent)
        if callable(self._next_length):
            x0, y0, x1, y1, x2, y2 = feet
            # feet.mean(axis=0) of the (3, 2) array, to the last bit
            center = np.array([(x0 + x1 + x2) / 3.0, (y0 + y1 + y2) / 3.0])
            child_len = float(self._next_length(length, center))
        else:
            child_len = float(self._next_length)
        self.child_length.append(child_len)
        shrinks = child_len < 0.99 * length
        skip_back = entered_by_edge0 and not (self._back_when_resized and shrinks)
        alts = foot_alternatives(feet, child_len, 1 if skip_back else 0)
        if skip_back:               # edge 0 offers no alternative: its place is unused
            alts.insert(0, (math.nan, math.nan, False))
        alt_x, alt_y, alt_open, index = self.alt_x, self.alt_y, self.alt_open, self._index
        for e in range(3):
            ax, ay, valid = alts[e]
            alt_x.append(ax)
            alt_y.append(ay)
            alt_open.append(1 if valid else 0)
            if valid:
                index.insert(3 * i + e)
        return i

    def close(self, k: int) -> None:
        """Close alternative ``k``: it produced a polygon, picking it again would only add
        a near-copy of that polygon."""
        if self.alt_open[k]:
            self.alt_open[k] = 0
            self._index.close(k)

    def nearest_alternative(self, point) -> int:
        """Flat index (3·polygon + edge) of the open alternative nearest to ``point``
        (lowest index among equal distances), or -1."""
        return self._index.nearest(float(point[0]), float(point[1]))

    def plan_queries(self, qx: np.ndarray, qy: np.ndarray, goal: list[bool]) -> None:
        """The objective points of the next iterations, in order (see
        :meth:`OpenAlternatives.plan`); :meth:`next_nearest` answers them in turn."""
        self._maybe_grid()
        self._queries += len(qx)
        self._index.plan(qx, qy, goal)

    def _maybe_grid(self) -> None:
        """Move to the compiled grid index once the tree is large (``_GRID_FROM``, and
        ``_GRID_COLD_AFTER`` queries where numba is not loaded); only between windows of
        planned queries (the grid answers the next window)."""
        if self._grid_tried or len(self.alt_x) < _GRID_FROM:
            return
        if self._queries < _GRID_COLD_AFTER and not numba_loaded():
            return
        self._grid_tried = True
        grid = grid_index.grid_index(self.alt_x, self.alt_y, self.alt_open, self._box)
        if grid is not None:
            self._index = grid

    def next_nearest(self) -> int:
        """:meth:`nearest_alternative` of the next planned objective point."""
        return self._index.next_nearest()

    def feet_array(self, i: int) -> np.ndarray:
        """The feet of polygon ``i`` as a (3, 2) array."""
        return np.array(self.feet[i], dtype=float).reshape(3, 2)

    def path_to(self, i: int) -> list[int]:
        """Indices from the root to polygon ``i``."""
        out = []
        while i >= 0:
            out.append(i)
            i = self.parent[i]
        return out[::-1]
