"""The search's draws ahead (draws.py): the same doubles, in the same order, as drawing
one at a time, however the windows cut them, and the generator left where one-at-a-time
drawing would have left it."""

from __future__ import annotations

import numpy as np
import pytest

from prtv_bench.search.draws import ObjectiveDraws


def one_at_a_time(rng: np.random.Generator, n: int, mixing: float):
    """What Algorithm 3's loop drew before: rng.random() for the mixing test, then
    rng.uniform(low, high) for a random objective point."""
    low, high = np.array([0.0, -2.0]), np.array([40.0, 13.0])
    out = []
    for _ in range(n):
        if rng.random() >= mixing:
            out.append(tuple(rng.uniform(low, high)))
        else:
            out.append(None)
    return out


@pytest.mark.parametrize("chunks", [[1], [7, 300, 2, 1500], [5000]])
def test_pre_drawn_objectives_are_the_one_at_a_time_ones_and_leave_the_same_state(chunks):
    n = sum(chunks)
    ref = np.random.default_rng(11)
    want = one_at_a_time(ref, n, 0.3)
    rng = np.random.default_rng(11)
    draws = ObjectiveDraws(rng, 0.3)
    got = []
    low_x, low_y, span_x, span_y = 0.0, -2.0, 40.0, 15.0
    for c in chunks:
        recs = draws.peek(c + 17)[:c]       # peek further than it runs, like a cut window
        got += [None if r is None else (low_x + span_x * r[0], low_y + span_y * r[1])
                for r in recs]
        draws.take(c)
    draws.sync()
    assert got == want                      # same floats, bit for bit
    assert rng.bit_generator.state == ref.bit_generator.state
    assert rng.random() == ref.random()
