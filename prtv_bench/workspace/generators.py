"""Obstacle generators: the ``generate:`` entries of a workspace file.

A generated workspace is a *family* of worlds indexed by a **condition** (a non-negative
integer; the paper's Table I uses 20 conditions of workspace 1). One file plus one condition
gives one exact obstacle set, on every machine and in every process:

Reproducibility contract
    The entry with ``seed: s`` draws, for condition ``c``, from exactly ::

        rng = numpy.random.default_rng(numpy.random.SeedSequence([s, c]))

    (PCG64) and from nothing else: no global seeding, no dependence on the other entries,
    their order, the explicit obstacles or the planner seed. Seeds must therefore differ
    between the entries of one file (the loader checks it), otherwise two entries would
    share one random stream.

``random_circles`` (the paper's workspace 1)::

    generate:
      - {type: random_circles, count: 40, center_x: [0, 40], center_y: [15, 25],
         radius: [0.8, 2.0], seed: 0, keep_out: 1.0}

    Candidate circles are drawn one after another; candidate ``k`` uses row ``k`` of
    ``rng.random((n, 3))`` (equivalently the ``k``-th call of ``rng.random(3)``),
    ``u = (u0, u1, u2)`` uniform in [0, 1)::

        x = x0 + u0 (x1 - x0),   y = y0 + u1 (y1 - y0),   r = r0 + u2 (r1 - r0)

    A candidate that would cover or come close to the start or the goal,
    ``|centre - p| <= r + keep_out`` for ``p`` in {start, goal}, is discarded and the next
    candidate is used, so that *every* condition is a valid world (default ``keep_out``
    1.0 m: room for the 1.25 m initial polygon of PRT-V, circumradius 0.72 m, plus its
    clearance margin). Circles may overlap each other, the explicit obstacles and the
    bounds, as in the paper. Whether the start can still reach the goal is *not* forced:
    "by randomly selecting obstacles, difficult conditions may appear" (paper, Sec. IV).
    When ``max(1000, 100 · count)`` candidates do not yield ``count`` circles, the ranges
    leave no room outside the keep-out and the file is rejected.

``family`` (hard worlds built around the file's bounds, start and goal)::

    generate: {type: family, family: slalom, seed: 3}

    The obstacles of the named family of :mod:`.families` (``pocket_start``,
    ``pocket_goal``, ``slalom``, ``maze``, ``forest``, ``keyhole``, ``pebble``,
    ``sealed_goal``), drawn from the same stream ``rng`` as above and from nothing else;
    each family function documents its draws and ranges. A file whose bounds, start and goal
    leave no room for the family is rejected with the family's reason.

New generator types register in :data:`GENERATORS` (called with the keyword arguments of
:func:`generate`) and get a model in :mod:`.schema`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from prtv_bench.errors import WorkspaceError
from prtv_bench.workspace import families
from prtv_bench.workspace.model import Bounds, Circle, Obstacle, Point
from prtv_bench.workspace.schema import FamilySpec, GeneratorSpec, RandomCirclesSpec

#: smallest and largest block of candidates drawn at once (any block size gives the same
#: circles: candidates are consumed in order and the rest of a block is dropped)
_BLOCK = 256
_BLOCK_MAX = 1 << 16


def rng_for(seed: int, condition: int) -> np.random.Generator:
    """The random stream of the generator entry with ``seed`` for ``condition``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(condition)]))


def max_candidates(count: int) -> int:
    """Candidates ``random_circles`` tries before giving up on a file."""
    return max(1000, 100 * count)


def random_circles(spec: RandomCirclesSpec, *, condition: int, avoid: Sequence[Point],
                   field: str = "generate") -> list[Circle]:
    """The ``spec.count`` circles of condition ``condition`` (see the module docstring).

    ``avoid`` are the points (start, goal) every circle keeps ``spec.keep_out`` away from.
    Raises :class:`WorkspaceError` naming ``field`` when the ranges leave no room.
    """
    rng = rng_for(spec.seed, condition)
    low = np.array([spec.center_x[0], spec.center_y[0], spec.radius[0]], dtype=float)
    span = np.array([spec.center_x[1], spec.center_y[1], spec.radius[1]], dtype=float) - low
    points = np.asarray(avoid, dtype=float).reshape(-1, 2)
    budget = max_candidates(spec.count)
    circles: list[Circle] = []
    drawn = 0
    while len(circles) < spec.count and drawn < budget:
        n = min(budget - drawn, max(_BLOCK, min(_BLOCK_MAX, 2 * (spec.count - len(circles)))))
        cand = low + rng.random((n, 3)) * span
        drawn += n
        if len(points):
            dist = np.linalg.norm(cand[:, None, :2] - points[None, :, :], axis=2)
            ok = (dist > cand[:, 2:3] + spec.keep_out).all(axis=1)
        else:
            ok = np.ones(n, dtype=bool)
        for x, y, r in cand[ok]:
            circles.append(Circle(center=(float(x), float(y)), radius_m=float(r)))
            if len(circles) == spec.count:
                break
    if len(circles) < spec.count:
        raise WorkspaceError(
            f"placed only {len(circles)} of {spec.count} circles in {budget} draws: the "
            f"centre and radius ranges leave almost no room outside keep_out "
            f"{spec.keep_out:g} m around the start and goal", field=field)
    return circles


def family(spec: FamilySpec, *, condition: int, bounds: Bounds, start: Point, goal: Point,
           field: str = "generate") -> list[Obstacle]:
    """The obstacles of family ``spec.family`` for ``condition`` (see :mod:`.families`).

    Raises :class:`WorkspaceError` naming ``field`` when the bounds, start and goal leave
    no room for the family.
    """
    site = families.Site(bounds=bounds, start=(float(start[0]), float(start[1])),
                         goal=(float(goal[0]), float(goal[1])))
    try:
        return families.build(spec.family, rng_for(spec.seed, condition), site)
    except families.FamilyUnfit as err:
        raise WorkspaceError(f"family {spec.family}: {err}", field=field) from None


def _random_circles_entry(spec: RandomCirclesSpec, *, condition: int, avoid: Sequence[Point],
                          field: str, **_site: object) -> list[Obstacle]:
    return list(random_circles(spec, condition=condition, avoid=avoid, field=field))


def _family_entry(spec: FamilySpec, *, condition: int, avoid: Sequence[Point], field: str,
                  bounds: Bounds | None = None, start: Point | None = None,
                  goal: Point | None = None) -> list[Obstacle]:
    if bounds is None or start is None or goal is None:
        raise TypeError("a 'family' generator needs the bounds, start and goal of the file")
    return family(spec, condition=condition, bounds=bounds, start=start, goal=goal,
                  field=field)


#: generator function of each ``type``, called with the keyword arguments of :func:`generate`
GENERATORS: dict[str, Callable[..., list[Obstacle]]] = {
    "random_circles": _random_circles_entry,
    "family": _family_entry,
}


def generate(spec: GeneratorSpec, *, condition: int, avoid: Sequence[Point],
             field: str = "generate", bounds: Bounds | None = None,
             start: Point | None = None, goal: Point | None = None) -> list[Obstacle]:
    """Obstacles of one ``generate:`` entry for ``condition``.

    ``avoid`` are the points random circles keep clear of; ``bounds``, ``start`` and
    ``goal`` (the file's) are needed by generators that build around them (``family``).
    """
    return list(GENERATORS[spec.type](spec, condition=condition, avoid=avoid, field=field,
                                      bounds=bounds, start=start, goal=goal))
