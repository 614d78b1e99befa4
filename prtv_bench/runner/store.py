"""Moved: the durable store is :mod:`prtv_bench.results.store` (the results folder's home).
This module re-exports it for code not updated yet."""

from prtv_bench.results.store import *  # noqa: F401,F403
from prtv_bench.results.store import (  # noqa: F401 - private names some callers use
    _complete_lines,
    _fsync_dir,
)
