"""Per-run random streams, shared by the batch runner and ``prtv-bench plan``.

Each run draws from ``numpy.random.SeedSequence(root_seed, spawn_key=K)`` where ``K`` comes
from the run's identity, not its position in a batch:
``K = (crc32(planner name), crc32(workspace name), condition + 1 (0: none), seed,
crc32(grid point id) (0: none))``. Adding runs to a config, changing ``--jobs`` or the
order runs start never changes another run, and ``prtv-bench plan WS --planner P --seed S
--condition C`` reproduces the batch row of that planner, workspace, condition and seed.
"""

from __future__ import annotations

import zlib

import numpy as np


def _key32(text: str) -> int:
    return zlib.crc32(text.encode("utf-8"))


def spawn_key_for(planner: str, workspace: str, condition: int | None, seed: int,
                  grid_point: str = "") -> tuple[int, ...]:
    """The stable spawn key of one run."""
    return (_key32(planner), _key32(workspace), 0 if condition is None else condition + 1,
            int(seed), _key32(grid_point) if grid_point else 0)


def run_generator(root_seed: int, spawn_key: tuple[int, ...]) -> np.random.Generator:
    """The generator of the run with this root seed and spawn key."""
    return np.random.default_rng(np.random.SeedSequence(root_seed, spawn_key=spawn_key))
