"""The random tree of support polygons of one segment (T_i of Algorithm 3), in arrays.

Every polygon's three foot alternatives and the nominal length its children get
(NextNominalLength, Algorithm 4 line 13) are computed once, when the polygon joins the tree:
they depend on the polygon alone. ``nearest_alternative`` is then one vectorised argmin over
all alternatives of the tree (FootAlts.ClosestTo, line 16) instead of a Python loop over the
polygons.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from prtv_bench.search.polygons import make_foots

NextLength = Callable[[float, np.ndarray], float]


class PolygonTree:
    """Polygons (feet, L̂, parent) with their foot alternatives, growable arrays."""

    def __init__(self, root_feet: np.ndarray, root_length: float, next_length: NextLength,
                 *, root_entered_by_edge0: bool, capacity: int = 1024,
                 back_when_resized: bool = False):
        self._next_length = next_length
        self._back_when_resized = back_when_resized
        self.feet = np.empty((capacity, 3, 2))
        self.length = np.empty(capacity)
        self.parent = np.empty(capacity, dtype=np.int64)
        self.child_length = np.empty(capacity)
        self.alts = np.empty((capacity * 3, 2))
        self.alt_open = np.zeros(capacity * 3, dtype=bool)
        self.n = 0
        self.add(root_feet, root_length, -1, entered_by_edge0=root_entered_by_edge0)

    def __len__(self) -> int:
        return self.n

    def _grow(self) -> None:
        cap = 2 * len(self.length)
        for name in ("feet", "length", "parent", "child_length"):
            old = getattr(self, name)
            new = np.empty((cap, *old.shape[1:]), dtype=old.dtype)
            new[: self.n] = old[: self.n]
            setattr(self, name, new)
        alts = np.empty((cap * 3, 2))
        alts[: 3 * self.n] = self.alts[: 3 * self.n]
        open_ = np.zeros(cap * 3, dtype=bool)
        open_[: 3 * self.n] = self.alt_open[: 3 * self.n]
        self.alts, self.alt_open = alts, open_

    def add(self, feet: np.ndarray, length: float, parent: int, *,
            entered_by_edge0: bool = True) -> int:
        """Add a polygon; its edge 0 is the edge it was entered by and offers no
        alternative (rolling back over it only recreates the parent), unless
        ``back_when_resized`` and the children are more than 1 % smaller than this polygon:
        rolling back then is a step in place that shrinks the truss (prt-va; growing needs
        no such step, the truss grows where there is room)."""
        if self.n == len(self.length):
            self._grow()
        i = self.n
        self.feet[i] = feet
        self.length[i] = length
        self.parent[i] = parent
        child_len = self._next_length(float(length), feet.mean(axis=0))
        self.child_length[i] = child_len
        alts, valid = make_foots(feet[None], child_len)
        shrinks = child_len < 0.99 * float(length)
        if entered_by_edge0 and not (self._back_when_resized and shrinks):
            valid[0, 0] = False
        self.alts[3 * i: 3 * i + 3] = alts[0]
        self.alt_open[3 * i: 3 * i + 3] = valid[0]
        self.n += 1
        return i

    def nearest_alternative(self, point: np.ndarray) -> int:
        """Flat index (3·polygon + edge) of the open alternative nearest to ``point``, or -1."""
        m = 3 * self.n
        d = self.alts[:m] - point
        dist = np.einsum("ij,ij->i", d, d)
        dist[~self.alt_open[:m]] = np.inf
        k = int(np.argmin(dist))
        return k if np.isfinite(dist[k]) else -1

    def path_to(self, i: int) -> list[int]:
        """Indices from the root to polygon ``i``."""
        out = []
        while i >= 0:
            out.append(i)
            i = int(self.parent[i])
        return out[::-1]
