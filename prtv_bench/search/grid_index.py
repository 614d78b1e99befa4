"""A compiled uniform-grid index of the open foot alternatives, for large trees.

:class:`~prtv_bench.search.tree.OpenAlternatives` (a KD-tree snapshot plus a buffer,
driven from Python) answers FootAlts.ClosestTo (Algorithm 4, line 16) exactly, but pays
Python and numpy overhead on every insert, close and query: on PRT's long searches
(workspace 3: 58,000-94,000 iterations over trees of 3,500-6,100 polygons, reset 2-3
times) that upkeep was more than half of the search time. :class:`GridAlternatives` keeps
the same exact answer, the open alternative of smallest ``dx*dx + dy*dy`` with ties broken
by the lowest flat index, with every operation one call of a small compiled loop (numba):

- the alternatives sit in the cells of a uniform grid over the search's sampling box (at
  most ``_MAX_CELLS`` cells), each cell a doubly linked list, so insert and close are O(1);
  a point outside the box goes to the nearest border cell;
- a query scans the rings of cells around its own cell, nearest ring first, and stops
  before ring r once the best squared distance found is below ((r - 1)·h)², a lower bound
  of every point in ring r and beyond (also for border cells holding outside points: the
  clamping keeps index distance a lower bound of distance), with a relative slack far
  above rounding, so no point that could tie or win is skipped;
- the planned queries of a window (the objective points of the next iterations, drawn in
  advance) are answered ``_CHUNK`` at a time in one call; until they are asked, an insert
  replaces the answers it beats (nearer, or as near with a lower id) and a close marks the
  answers it held to be found afresh, so every answer is still the argmin at the moment
  the search asks for it, and a query costs no call of its own.

:class:`~prtv_bench.search.tree.PolygonTree` switches to it once its tree is large (see
``tree._GRID_FROM``, ``tree._GRID_COLD_AFTER``); the plans are the same with either index
(tests/search). Without numba (``PRTV_BENCH_NUMBA=0``, see :mod:`prtv_bench.numba_support`)
:func:`grid_index` returns None and the tree keeps the KD-tree index; the plain-Python
functions below run uncompiled in the tests.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from prtv_bench.numba_support import njit, numba_disabled

log = logging.getLogger(__name__)

#: most cells of a grid: an empty-cell check is one load, so even a query far from every
#: open alternative scans them all in a few microseconds
_MAX_CELLS = 4096
#: relative slack of the ring bound against the rounding of the squared distances
_RING_SLACK = 1e-9
#: planned queries answered per compiled call; every insert then updates up to this many
#: answers (PRT on workspace 3 makes ~0.6 inserts per query; chunks of 8, 32 and 128 timed
#: alike there, seeds 1-2 in 7 interleaved rounds)
_CHUNK = 32

_compiled: tuple | None = None
_state = "unset"        # "unset" | "numba" | "off"


def _axis_cell_py(v, origin, h, n):
    """(the cell index of coordinate ``v`` along one axis, clamped into 0..n-1; whether it
    needed no clamping)."""
    i = int(math.floor((v - origin) / h))
    if i < 0:
        return 0, False
    if i >= n:
        return n - 1, False
    return i, True


#: what the loops below call: the compiled _axis_cell_py once _functions has built it
_axis_cell = _axis_cell_py


def _insert_py(a, x, y, xy, nxt, prv, cell_of, head, geom, dims, qxy, ans, ansd, lo, hi):
    """Index alternative ``a`` at (x, y) (nothing when it is indexed already); the planned
    answers ``ans[lo:hi]`` (squared distances ``ansd``) of the queries ``qxy[lo:hi]``
    become ``a`` where it is nearer, or as near with a lower id: what the argmin over the
    grid would answer now."""
    if cell_of[a] >= 0:
        return                          # a second insert would link it into two lists
    xy[a, 0] = x
    xy[a, 1] = y
    nx = dims[0]
    i = _axis_cell(x, geom[0], geom[2], nx)[0]
    j = _axis_cell(y, geom[1], geom[2], dims[1])[0]
    c = j * nx + i
    if i < dims[3]:             # the cell range that holds points (never shrinks)
        dims[3] = i
    if i > dims[4]:
        dims[4] = i
    if j < dims[5]:
        dims[5] = j
    if j > dims[6]:
        dims[6] = j
    first = head[c]
    nxt[a] = first
    prv[a] = -1
    if first >= 0:
        prv[first] = a
    head[c] = a
    cell_of[a] = c
    dims[2] += 1
    for t in range(lo, hi):
        b = ans[t]
        if b < -1:
            continue                    # closed since it was planned: asked afresh
        dx = x - qxy[t, 0]              # the float operations of _nearest_d_py
        dy = y - qxy[t, 1]
        d = dx * dx + dy * dy
        if d < ansd[t] or (d == ansd[t] and a < b):
            ans[t] = a
            ansd[t] = d


def _remove_py(a, nxt, prv, cell_of, head, dims, ans, lo, hi):
    """Take alternative ``a`` out of the index (nothing when it is not in it); a planned
    answer ``ans[lo:hi]`` that was ``a`` becomes -2, to be asked afresh."""
    c = cell_of[a]
    if c < 0:
        return
    before, after = prv[a], nxt[a]
    if before >= 0:
        nxt[before] = after
    else:
        head[c] = after
    if after >= 0:
        prv[after] = before
    cell_of[a] = -1
    dims[2] -= 1
    for t in range(lo, hi):
        if ans[t] == a:
            ans[t] = -2


def _nearest_d_py(qx, qy, xy, nxt, head, geom, dims, slack):
    """(flat id of the indexed alternative nearest to (qx, qy), lowest id among equal
    squared distances, or -1 when none is indexed; its squared distance)."""
    if dims[2] <= 0:
        return -1, np.inf
    x0, y0, h = geom[0], geom[1], geom[2]
    nx, ny = dims[0], dims[1]
    i_min, i_max, j_min, j_max = dims[3], dims[4], dims[5], dims[6]
    ci, inside_x = _axis_cell(qx, x0, h, nx)
    cj, inside_y = _axis_cell(qy, y0, h, ny)
    inside = inside_x and inside_y
    # rings below `first` hold no cell of the occupied range, rings above `last` none
    first = max(0, i_min - ci, ci - i_max, j_min - cj, cj - j_max)
    last = max(ci - i_min, i_max - ci, cj - j_min, j_max - cj)
    best_d = np.inf
    best = -1
    for r in range(first, last + 1):
        if best >= 0 and r >= 1:
            # every point of ring r or beyond is farther than this (index distance r
            # means a coordinate differs by more than (r - 1)·h, clamped or not; inside
            # the grid, by at least the distance to the side of the inner block)
            bound = (r - 1) * h
            if inside:
                side = min(qx - (x0 + (ci - r + 1) * h), x0 + (ci + r) * h - qx,
                           qy - (y0 + (cj - r + 1) * h), y0 + (cj + r) * h - qy)
                if side > bound:
                    bound = side
            if bound * bound * (1.0 - slack) > best_d:
                break
        j_lo, j_hi = cj - r, cj + r
        for i in range(max(ci - r, i_min), min(ci + r, i_max) + 1):
            if i == ci - r or i == ci + r:      # a side of the ring: all its cells
                j_first, j_last, step = max(j_lo, j_min), min(j_hi, j_max), 1
            else:                               # inside: the ring's two end cells
                j_first, j_last, step = j_lo, j_hi, 2 * r
            for j in range(j_first, j_last + 1, step):
                if j < j_min or j > j_max:
                    continue
                a = head[j * nx + i]
                while a >= 0:
                    dx = xy[a, 0] - qx
                    dy = xy[a, 1] - qy
                    d = dx * dx + dy * dy
                    if d < best_d or (d == best_d and a < best):
                        best_d = d
                        best = a
                    a = nxt[a]
    return best, best_d


#: what the loops below call: the compiled _nearest_d_py once _functions has built it
_nearest_d = _nearest_d_py


def _nearest_py(qx, qy, xy, nxt, head, geom, dims, slack):
    """Flat id of the indexed alternative nearest to (qx, qy) (see _nearest_d_py)."""
    return _nearest_d(qx, qy, xy, nxt, head, geom, dims, slack)[0]


def _answer_py(lo, hi, qxy, ans, ansd, xy, nxt, head, geom, dims, slack):
    """The answers (and squared distances) of the planned queries ``qxy[lo:hi]`` now."""
    for t in range(lo, hi):
        best, best_d = _nearest_d(qxy[t, 0], qxy[t, 1], xy, nxt, head, geom, dims, slack)
        ans[t] = best
        ansd[t] = best_d


#: the loops uncompiled (the tests run them where numba is off)
PLAIN_FUNCTIONS = (_insert_py, _remove_py, _nearest_py, _answer_py)


def _functions() -> tuple | None:
    """(insert, remove, nearest, answer) compiled, or None without numba (logged once)."""
    global _compiled, _state
    if _state == "unset":
        if numba_disabled():
            _state = "off"
        else:
            try:
                global _axis_cell, _nearest_d
                _axis_cell = njit(_axis_cell_py)        # the callees first
                _nearest_d = njit(_nearest_d_py)
                fns = (njit(_insert_py), njit(_remove_py), njit(_nearest_py),
                       njit(_answer_py))
                _warm_up(*fns)
                _compiled = fns
                _state = "numba"
            except Exception as err:  # noqa: BLE001 - any failure to import or compile
                _state = "off"
                log.warning("numba unavailable for the search index (%s: %s); the KD-tree "
                            "index is used", type(err).__name__, err)
    return _compiled


def _warm_up(*functions) -> None:
    """Compile (or load from the cache) with the argument types of real calls."""
    grid = GridAlternatives([0.5], [0.5], (0.0, 0.0, 1.0, 1.0), 4, functions)
    grid.plan(np.zeros(1), np.zeros(1), [False])
    grid.insert(0)
    grid.nearest(0.0, 0.0)
    grid.next_nearest()
    grid.close(0)


class GridAlternatives:
    """The open alternatives in a uniform grid over ``box`` (x_min, y_min, x_max, y_max);
    ``xs``/``ys``: the tree's alternative positions (read on insert); ``functions``: the
    (insert, remove, nearest, answer) loops, compiled or the plain ones; ``max_cells``: the most
    cells of the grid (``_MAX_CELLS``; fewer in the tests, to crowd the cells).

    Same interface as :class:`~prtv_bench.search.tree.OpenAlternatives` for the tree:
    :meth:`insert`, :meth:`close`, :meth:`plan`, :meth:`next_nearest`, :meth:`nearest`.
    """

    def __init__(self, xs: list[float], ys: list[float],
                 box: tuple[float, float, float, float], capacity: int, functions: tuple,
                 max_cells: int = _MAX_CELLS):
        self._xs, self._ys = xs, ys
        x0, y0, x1, y1 = (float(v) for v in box)
        w, hgt = max(x1 - x0, 0.0), max(y1 - y0, 0.0)
        size = max(w, hgt)
        h = max(math.sqrt(w * hgt / max_cells), size / max_cells)
        if not (h > 0.0 and math.isfinite(h)):
            h = size if size > 0.0 and math.isfinite(size) else 1.0
        nx = max(1, min(max_cells, math.ceil(w / h)))
        ny = max(1, min(max_cells // nx, math.ceil(hgt / h)))
        self._geom = np.array([x0, y0, h])
        # cells across, cells up, points indexed, occupied range (i_min, i_max, j_min, j_max)
        self._dims = np.array([nx, ny, 0, nx, -1, ny, -1], dtype=np.int64)
        self._head = np.full(nx * ny, -1, dtype=np.int64)
        self._insert, self._remove, self._nearest, self._answer = functions
        self._alloc(max(int(capacity), 16))
        # the planned queries, their answers (-2: to be asked) and squared distances;
        # answers [_j, _upto) are known and kept true by insert and close
        self._qxy = np.zeros((0, 2))
        self._ans = np.zeros(0, dtype=np.int64)
        self._ansd = np.zeros(0)
        self._j = 0
        self._upto = 0

    def _alloc(self, capacity: int) -> None:
        old = getattr(self, "_xy", None)
        xy = np.zeros((capacity, 2))
        nxt = np.full(capacity, -1, dtype=np.int64)
        prv = np.full(capacity, -1, dtype=np.int64)
        cell_of = np.full(capacity, -1, dtype=np.int64)
        if old is not None:
            n = len(old)
            xy[:n], nxt[:n], prv[:n], cell_of[:n] = old, self._nxt, self._prv, self._cell_of
        self._xy, self._nxt, self._prv, self._cell_of = xy, nxt, prv, cell_of

    @property
    def open_count(self) -> int:
        """How many alternatives are indexed."""
        return int(self._dims[2])

    def insert(self, k: int) -> None:
        """Index the open alternative ``k`` (at ``xs[k]``, ``ys[k]``; nothing when it is
        indexed already)."""
        if k < 0:
            raise ValueError(f"alternative ids are >= 0, got {k}")
        if k >= len(self._xy):
            self._alloc(max(2 * len(self._xy), k + 1))
        self._insert(k, self._xs[k], self._ys[k], self._xy, self._nxt, self._prv,
                     self._cell_of, self._head, self._geom, self._dims, self._qxy, self._ans,
                     self._ansd, self._j, self._upto)

    def close(self, k: int) -> None:
        """Forget alternative ``k`` (closed; nothing when it is not indexed)."""
        if 0 <= k < len(self._cell_of):
            self._remove(k, self._nxt, self._prv, self._cell_of, self._head, self._dims,
                         self._ans, self._j, self._upto)

    def nearest(self, qx: float, qy: float) -> int:
        """Nearest open alternative to (qx, qy), or -1."""
        return self._nearest(qx, qy, self._xy, self._nxt, self._head, self._geom,
                             self._dims, _RING_SLACK)

    def plan(self, qx: np.ndarray, qy: np.ndarray, goal: list[bool]) -> None:
        """The next queries, in order (answered one by one by :meth:`next_nearest`)."""
        self._qxy = np.column_stack((np.asarray(qx, dtype=float), np.asarray(qy, dtype=float)))
        self._ans = np.full(len(self._qxy), -2, dtype=np.int64)
        self._ansd = np.full(len(self._qxy), np.inf)
        self._j = 0
        self._upto = 0

    def next_nearest(self) -> int:
        """Answer the next planned query: the answers of the next ``_CHUNK`` queries are
        found in one compiled call, and kept true by :meth:`insert` (a nearer newcomer
        replaces an answer) and :meth:`close` (a closed answer is asked afresh), so a query
        costs no call of its own: the same answer as :meth:`nearest` at that moment."""
        j = self._j
        if j >= self._upto:
            self._upto = min(j + _CHUNK, len(self._ans))
            self._answer(j, self._upto, self._qxy, self._ans, self._ansd, self._xy, self._nxt,
                         self._head, self._geom, self._dims, _RING_SLACK)
        a = self._ans.item(j)
        if a == -2:                                 # its answer was closed since
            self._answer(j, j + 1, self._qxy, self._ans, self._ansd, self._xy, self._nxt,
                         self._head, self._geom, self._dims, _RING_SLACK)
            a = self._ans.item(j)
        self._j = j + 1
        return a


def grid_index(xs: list[float], ys: list[float], is_open: bytearray,
               box: tuple[float, float, float, float] | None) -> GridAlternatives | None:
    """A compiled grid holding every open alternative of ``xs``/``ys``, over ``box`` (the
    search's sampling box; None: the alternatives' bounding box); None without numba."""
    functions = _functions()
    if functions is None:
        return None
    ids = [k for k in range(len(is_open)) if is_open[k]]
    if box is None:
        px = [xs[k] for k in ids] or [0.0]
        py = [ys[k] for k in ids] or [0.0]
        box = (min(px), min(py), max(px), max(py))
    grid = GridAlternatives(xs, ys, box, 2 * len(xs), functions)
    for k in ids:
        grid.insert(k)
    return grid
