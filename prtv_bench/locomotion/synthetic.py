"""Hand-built support-polygon strips: test fixtures and benchmark inputs.

The feet follow the planner's rule (docs/planner.md): a new foot is the apex of the
isosceles triangle on the edge rolled over, on the far side from the third vertex, with two
new sides of the next nominal length, optionally moved inside a disc of radius
``distortion``·L̂ (the planner's distortion margin). Consecutive polygons share two feet
bit-identically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from prtv_bench.plan import SOLVED, Plan, SupportPolygon


def equilateral(centre: Sequence[float], edge: float, heading: float = 0.0) -> np.ndarray:
    """(3, 2) equilateral triangle centred on ``centre`` with one edge parallel to
    ``heading`` (and the opposite vertex on its left)."""
    radius = edge / math.sqrt(3.0)
    angles = heading + math.pi / 2 + np.array([0.0, 2.0, -2.0]) * math.pi / 3.0
    return np.asarray(centre, float) + radius * np.stack([np.cos(angles), np.sin(angles)], 1)


def strip(lengths: Sequence[float], start: Sequence[float] = (0.0, 0.0),
          heading: float = 0.0, distortion: float = 0.0,
          seed: int | None = None) -> list[SupportPolygon]:
    """A straight strip of polygons with nominal lengths ``lengths`` along ``heading``.

    The first polygon is equilateral (edge ``lengths[0]``), centred on ``start``, with an edge
    along ``heading``. Each next foot is the planner's apex on the edge (other than the entry
    edge) whose apex advances most along ``heading`` while staying near the strip's axis, so
    with equal lengths the polygons tile a straight band between two parallel lines.
    """
    rng = np.random.default_rng(seed)
    direction = np.array([math.cos(heading), math.sin(heading)])
    lateral = np.array([-direction[1], direction[0]])
    origin = np.asarray(start, dtype=float)
    feet = equilateral(start, lengths[0], heading)
    polygons = [SupportPolygon(feet, float(lengths[0]))]
    entry: tuple[int, int] | None = None
    for length in lengths[1:]:
        best = None
        for i, j in ((0, 1), (1, 2), (2, 0)):
            if entry is not None and {i, j} == set(entry):
                continue
            third = 3 - i - j
            apex = _apex(feet[i], feet[j], feet[third], float(length))
            if apex is None:
                continue
            score = (apex - origin) @ direction - 2.0 * abs((apex - origin) @ lateral)
            if best is None or score > best[0]:
                best = (score, i, j, third, apex)
        if best is None:
            raise ValueError(f"nominal length {length} is too short for the shared edge")
        _, i, j, third, apex = best
        if distortion > 0:
            r = distortion * length * math.sqrt(rng.random())
            phi = rng.random() * 2 * math.pi
            apex = apex + r * np.array([math.cos(phi), math.sin(phi)])
        feet = feet.copy()
        feet[third] = apex
        polygons.append(SupportPolygon(feet, float(length)))
        entry = (i, j)
    return polygons


def _apex(p1: np.ndarray, p2: np.ndarray, third: np.ndarray, length: float) -> np.ndarray | None:
    mid = 0.5 * (p1 + p2)
    half = 0.5 * float(np.linalg.norm(p2 - p1))
    if length <= half:
        return None
    d = p2 - p1
    normal = np.array([-d[1], d[0]]) / (2 * half)
    if (third - mid) @ normal > 0:
        normal = -normal
    return mid + math.sqrt(length * length - half * half) * normal


def passage_lengths(high: float = 1.25, low: float = 0.45, ratio: float = 0.8,
                    hold_high: int = 3, hold_low: int = 4) -> list[float]:
    """Nominal lengths that shrink by ``ratio`` per step from ``high`` to about ``low``,
    hold, and grow back by 1/ratio (a PRT-V squeeze through a narrow passage)."""
    down = [high]
    while down[-1] * ratio > low * (1 - 1e-9):
        down.append(down[-1] * ratio)
    if down[-1] > low:
        down.append(low)
    up = list(reversed(down[:-1]))
    return [high] * hold_high + down[1:] + [down[-1]] * hold_low + up + [high] * hold_high


def make_plan(polygons: list[SupportPolygon], workspace_spec: dict | None = None,
              planner: str = "synthetic") -> Plan:
    """Wrap ``polygons`` in a solved Plan (for tests, benchmarks and examples)."""
    return Plan(planner=planner, workspace="synthetic", seed=None, success=True, status=SOLVED,
                plan_time_s=0.0, workspace_spec=workspace_spec or {}, parameters={},
                polygons=polygons)
