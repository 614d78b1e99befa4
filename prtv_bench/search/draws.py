"""The random draws of the polygon search (Algorithm 3, lines 6-10), drawn ahead in blocks
so that a window of iterations knows its objective points before it runs
(:mod:`prtv_bench.search.prtv` plans the window's nearest-alternative queries at once)."""

from __future__ import annotations

import numpy as np


class ObjectiveDraws:
    """The doubles the search's ``rng.random()`` calls return, drawn ahead in blocks.

    Algorithm 3 draws, per iteration, one double for the mixing test (lines 6-10) and, for
    a random objective point, two more (``rng.uniform(low, high)`` is ``low + (high - low)
    * random()`` per coordinate, bit for bit). Which doubles an iteration takes depends on
    the doubles alone, so the objective points of many iterations can be known before the
    tree is: the search plans its nearest-alternative queries a window at a time. Drawing
    ahead does not change which doubles the iterations get; :meth:`sync` puts the
    generator where one-at-a-time drawing would have left it.
    """

    def __init__(self, rng: np.random.Generator, mixing: float):
        self._rng = rng
        self._state = rng.bit_generator.state
        self._mixing = mixing
        self._doubles: list[float] = []
        self._next = 0              # first double not yet parsed into an iteration
        self._used = 0              # doubles taken by the iterations run so far
        self._records: list[tuple[float, float] | None] = []   # parsed, not yet run
        self._first = 0

    def peek(self, n: int) -> list[tuple[float, float] | None]:
        """The next ``n`` iterations' draws: (u_x, u_y) of a random objective point, or
        None for the goal."""
        records, mixing = self._records, self._mixing
        doubles, at = self._doubles, self._next
        missing = n - (len(records) - self._first)
        while missing > 0:
            if len(doubles) - at < 3:
                doubles = doubles[at:] + self._rng.random(3 * max(n, 256)).tolist()
                at = 0
            stop = len(doubles) - 2         # a record from here on has its 3 doubles
            while at < stop:
                if doubles[at] >= mixing:
                    records.append((doubles[at + 1], doubles[at + 2]))
                    at += 3
                else:
                    records.append(None)
                    at += 1
                missing -= 1
                if missing == 0:
                    break
        self._doubles, self._next = doubles, at
        return records[self._first: self._first + n]

    def take(self, n: int) -> None:
        """The next ``n`` peeked iterations ran."""
        for rec in self._records[self._first: self._first + n]:
            self._used += 1 if rec is None else 3
        self._first += n
        if self._first > 4096:
            del self._records[: self._first]
            self._first = 0

    def sync(self) -> None:
        """Leave the generator as if the iterations run had drawn their doubles one by
        one (and nothing more)."""
        self._rng.bit_generator.state = self._state
        if self._used:
            self._rng.random(self._used)
        self._state = self._rng.bit_generator.state
        self._used = 0
        self._doubles, self._next = [], 0
        self._records, self._first = [], 0
