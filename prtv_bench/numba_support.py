"""Whether and how the package compiles its inner loops with numba.

numba is an ordinary dependency, but every compiled loop has a plain-Python or numpy twin
that gives the same answers, so the package also runs without it:
``PRTV_BENCH_NUMBA=0`` (or ``false``, ``no``, ``off``) in the environment selects the twins,
as does a numba that fails to import or to compile. numba itself is imported on first use
only (it costs ~0.2-0.3 s of start-up), so commands that never need a compiled loop do not
pay for it.
"""

from __future__ import annotations

import os
import sys


def numba_disabled() -> bool:
    """True when ``PRTV_BENCH_NUMBA`` asks for the uncompiled code."""
    value = os.environ.get("PRTV_BENCH_NUMBA", "1").strip().lower()
    return value in ("0", "false", "no", "off")


def numba_loaded() -> bool:
    """Whether numba is already imported in this process (compiling more costs little)."""
    return "numba" in sys.modules


def njit(fn):
    """``numba.njit(cache=True, nogil=True)(fn)``; without the on-disk cache where the
    package directory is read-only (numba then compiles anew in each process)."""
    import numba

    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError:        # no cache locator (read-only directory)
        return numba.njit(cache=False, nogil=True)(fn)
