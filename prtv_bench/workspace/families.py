"""Hard worlds: the geometry of the ``family`` generator (docs/formats.md §1).

A ``generate: {type: family, family: NAME, seed: s}`` entry builds the obstacles of one
named family around the file's bounds, start and goal. Condition ``c`` draws only from
``numpy.random.default_rng(numpy.random.SeedSequence([s, c]))`` (the stream of
:func:`~prtv_bench.workspace.generators.rng_for`, handed to the family function as ``rng``),
so one file plus one condition is one exact world. Each function below says what it draws,
in which order, and the ranges; sizes are metres.

What every family promises (``tests/workspace/test_families.py`` checks it):

- every obstacle lies inside the bounds; the start and the goal are outside every obstacle
  and at least :data:`FREE_AROUND_M` (1 m) from it, which leaves room for the 1.25 m initial
  triangle of PRT-V (circumradius 0.72 m) plus a 0.1 m margin. Exceptions: ``pebble`` (the
  pebble lies 0.25-0.9 m from the start on purpose) and the pocketed point of
  ``pocket_start``/``pocket_goal`` (at least 1 m from the inner wall faces too).
- except ``sealed_goal``, the start and the goal are connected through free space at least
  0.35 m wide (the bounds box minus the obstacles grown by 0.17 m has them in one piece).
  This holds by construction: walls are built connected-by-design (openings >= 0.35 m,
  corridors >= 1 m), and every scattered circle keeps :data:`MIN_GAP_M` (0.5 m) from every
  other obstacle and from the bounds edges, so it is an island that free space flows around.
- ``sealed_goal``: the goal is enclosed by a closed ring of walls; no path exists.

When the file's bounds, start and goal leave no room for a family (start and goal too close,
bounds too small or larger than :data:`MAX_SIDE_M`), :class:`FamilyUnfit` says what the family
needs; the loader reports it as a one-line error on the generator entry. Where a placement is
drawn by rejection (``pocket_*``, ``pebble``, ``sealed_goal``), attempt ``k`` uses the next
draws of the same stream, so the result is still a function of (seed, condition) only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from prtv_bench.workspace.model import (
    Bounds,
    Circle,
    Obstacle,
    Point,
    PolygonObstacle,
    Rectangle,
)

#: clearance of every obstacle from the start and the goal (m)
FREE_AROUND_M = 1.0
#: gap a scattered circle keeps from every other obstacle and from the bounds edges (m)
MIN_GAP_M = 0.5
#: largest side of the bounds a family accepts (m): the families are designed for worlds
#: of tens of metres, and ``maze``/``forest`` grow with the area
MAX_SIDE_M = 100.0
#: attempts of a rejection-sampled placement before the file is refused
MAX_ATTEMPTS = 200
#: candidates per square metre of the ``forest`` dart throwing (close to saturation)
FOREST_CANDIDATES_PER_M2 = 12.0


class FamilyUnfit(ValueError):
    """The bounds, start and goal of the file leave no room for the family."""


@dataclass(frozen=True)
class Site:
    """What a family builds around: the file's bounds, start and goal."""

    bounds: Bounds
    start: Point
    goal: Point


FamilyFunction = Callable[[np.random.Generator, Site], list[Obstacle]]


# ------------------------------------------------------------------ helpers
def _axes(site: Site) -> tuple[int, int]:
    """(along, across): the axis of the larger start->goal offset (x on a tie), the other."""
    dx = abs(site.goal[0] - site.start[0])
    dy = abs(site.goal[1] - site.start[1])
    return (0, 1) if dx >= dy else (1, 0)


def _span(bounds: Bounds, axis: int) -> tuple[float, float]:
    return (bounds.x_min, bounds.x_max) if axis == 0 else (bounds.y_min, bounds.y_max)


def _rect(along: int, u0: float, u1: float, v0: float, v1: float) -> Rectangle:
    """The rectangle u in [u0, u1] on axis ``along``, v in [v0, v1] on the other axis."""
    if along == 0:
        return Rectangle(min=(float(u0), float(v0)), max=(float(u1), float(v1)))
    return Rectangle(min=(float(v0), float(u0)), max=(float(v1), float(u1)))


def _bar(p: np.ndarray, q: np.ndarray, thickness: float) -> PolygonObstacle:
    """A wall of ``thickness`` along the segment p-q, extended by thickness/2 past both ends
    (so that bars meeting at a vertex close the corner)."""
    d = q - p
    d = d / np.linalg.norm(d)
    n = np.array([-d[1], d[0]]) * (thickness / 2)
    a, b = p - d * (thickness / 2), q + d * (thickness / 2)
    corners = (a - n, b - n, b + n, a + n)
    return PolygonObstacle(points=tuple((float(c[0]), float(c[1])) for c in corners))


def _oriented_box(center: np.ndarray, rot: np.ndarray, lo: Sequence[float],
                  hi: Sequence[float]) -> PolygonObstacle:
    """The box [lo, hi] of a local frame, placed by rotation ``rot`` and ``center``."""
    local = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    # rotation written out (not ``@``, whose BLAS kernel rounds differently per CPU), so
    # a generated world is the same on every machine
    world = np.stack([local[:, 0] * rot[0, 0] + local[:, 1] * rot[0, 1],
                      local[:, 0] * rot[1, 0] + local[:, 1] * rot[1, 1]], axis=1) + center
    return PolygonObstacle(points=tuple((float(x), float(y)) for x, y in world))


def _inside(geom: BaseGeometry, bounds: Bounds, margin: float) -> bool:
    x0, y0, x1, y1 = geom.bounds
    return (x0 >= bounds.x_min + margin and x1 <= bounds.x_max - margin
            and y0 >= bounds.y_min + margin and y1 <= bounds.y_max - margin)


def _check_size(site: Site) -> None:
    b = site.bounds
    if max(b.x_max - b.x_min, b.y_max - b.y_min) > MAX_SIDE_M:
        raise FamilyUnfit(f"is designed for bounds of at most {MAX_SIDE_M:g} m a side")


def scatter_circles(rng: np.random.Generator, site: Site, *, count: int | None,
                    radius: tuple[float, float], candidates: int,
                    keep: Sequence[tuple[Point, float]] = (),
                    blockers: Sequence[tuple[BaseGeometry, float]] = (),
                    gap: float = MIN_GAP_M) -> list[Circle]:
    """Up to ``count`` circles (all that fit when ``None``) by dart throwing.

    Candidate ``k`` is row ``k`` of ``rng.random((candidates, 3))`` (one call):
    centre uniform in the bounds, radius uniform in ``radius``. Candidates are taken in
    order; one is kept when it lies inside the bounds with ``gap`` to spare, its edge is at
    least ``clearance`` from each ``(point, clearance)`` of ``keep`` and from each
    ``(geometry, clearance)`` of ``blockers``, and at least ``gap`` from every circle kept
    before it.
    """
    b = site.bounds
    u = rng.random((candidates, 3))
    x = b.x_min + u[:, 0] * (b.x_max - b.x_min)
    y = b.y_min + u[:, 1] * (b.y_max - b.y_min)
    r = radius[0] + u[:, 2] * (radius[1] - radius[0])
    ok = ((x - r - gap >= b.x_min) & (x + r + gap <= b.x_max)
          & (y - r - gap >= b.y_min) & (y + r + gap <= b.y_max))
    for (px, py), clearance in keep:
        ok &= np.hypot(x - px, y - py) >= r + clearance
    for geom, clearance in blockers:
        idx = np.flatnonzero(ok)
        if len(idx):
            d = shapely.distance(geom, shapely.points(x[idx], y[idx]))
            ok[idx] = d >= r[idx] + clearance
    cell = 2 * radius[1] + gap
    grid: dict[tuple[int, int], list[int]] = {}
    kept: list[int] = []
    for i in np.flatnonzero(ok):
        if count is not None and len(kept) >= count:
            break
        gx, gy = int(math.floor(x[i] / cell)), int(math.floor(y[i] / cell))
        clash = False
        for ix in (gx - 1, gx, gx + 1):
            for iy in (gy - 1, gy, gy + 1):
                for j in grid.get((ix, iy), ()):
                    if math.hypot(x[i] - x[j], y[i] - y[j]) < r[i] + r[j] + gap:
                        clash = True
                        break
                if clash:
                    break
            if clash:
                break
        if not clash:
            grid.setdefault((gx, gy), []).append(int(i))
            kept.append(int(i))
    return [Circle(center=(float(x[i]), float(y[i])), radius_m=float(r[i])) for i in kept]


def _few_circles(rng: np.random.Generator, site: Site, lo: int, hi: int,
                 radius: tuple[float, float],
                 blockers: Sequence[tuple[BaseGeometry, float]],
                 keep: Sequence[tuple[Point, float]] | None = None) -> list[Circle]:
    """``n`` = ``rng.integers(lo, hi + 1)``, then up to ``n`` circles of
    :func:`scatter_circles` from ``100 n`` candidates, 1 m clear of start and goal."""
    n = int(rng.integers(lo, hi + 1))
    if keep is None:
        keep = ((site.start, FREE_AROUND_M), (site.goal, FREE_AROUND_M))
    return scatter_circles(rng, site, count=n, radius=radius, candidates=100 * n,
                           keep=keep, blockers=blockers)


# ------------------------------------------------------------------ the families
def _pocket(rng: np.random.Generator, site: Site, which: str) -> list[Obstacle]:
    _check_size(site)
    p = np.array(site.start if which == "start" else site.goal, dtype=float)
    other = site.goal if which == "start" else site.start
    for _ in range(MAX_ATTEMPTS):
        u = rng.random(8)
        hx, hy = 1.1 + 0.6 * u[0], 1.1 + 0.6 * u[1]       # inner size 2.2-3.4 m
        t = 0.15 + 0.10 * u[2]                             # wall 0.15-0.25 m
        theta = 0.5 * math.pi * u[3]
        off = np.array([(hx - FREE_AROUND_M) * (2 * u[4] - 1),
                        (hy - FREE_AROUND_M) * (2 * u[5] - 1)])
        side = min(int(4 * u[6]), 3)
        width = 0.5 + 0.4 * u[7]                           # the exit, 0.5-0.9 m
        rot = np.array([[math.cos(theta), -math.sin(theta)],
                        [math.sin(theta), math.cos(theta)]])
        center = p - np.array([rot[0, 0] * off[0] + rot[0, 1] * off[1],
                               rot[1, 0] * off[0] + rot[1, 1] * off[1]])
        outer = _oriented_box(center, rot, (-hx - t, -hy - t), (hx + t, hy + t)).geometry()
        if (_inside(outer, site.bounds, MIN_GAP_M + 0.1)
                and outer.distance(shapely.Point(other)) >= FREE_AROUND_M):
            break
    else:
        raise FamilyUnfit(
            f"a pocket of up to 3.9 m across does not fit around the {which} inside the "
            f"bounds with 0.6 m to spare and 1 m from the {'goal' if which == 'start' else 'start'}"
            f" (put the {which} at least 4.4 m from the bounds edges)")
    # exit position along the side's inner length, 0.2 m clear of the corners
    along_half = hy if side in (0, 2) else hx
    s = (2 * rng.random() - 1) * (along_half - width / 2 - 0.2)
    walls: list[Obstacle] = []
    for k in range(4):
        half_len = (hy if k in (0, 2) else hx) + t          # full outer length / 2
        pieces = [(-half_len, half_len)]
        if k == side:
            pieces = [(-half_len, s - width / 2), (s + width / 2, half_len)]
        for a, b in pieces:
            if k == 0:
                lo, hi = (hx, a), (hx + t, b)
            elif k == 2:
                lo, hi = (-hx - t, a), (-hx, b)
            elif k == 1:
                lo, hi = (a, hy), (b, hy + t)
            else:
                lo, hi = (a, -hy - t), (b, -hy)
            walls.append(_oriented_box(center, rot, lo, hi))
    circles = _few_circles(rng, site, 4, 8, (0.3, 1.0), blockers=((outer, FREE_AROUND_M),))
    return walls + circles


def pocket_start(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """The start inside a walled rectangular pocket whose only exit is one narrow gap.

    Draws, per attempt, ``rng.random(8)``: inner half sizes 1.1-1.7 m each (the pocket is
    2.2-3.4 m across inside), wall thickness 0.15-0.25 m, rotation 0-90°, the start's
    offset from the pocket centre (up to ``half size - 1`` m on each local axis, so the
    start is >= 1 m from every inner wall face), the side holding the exit (one of 4) and
    the exit width 0.5-0.9 m. An attempt is redrawn when the pocket does not lie inside the
    bounds with 0.6 m to spare or comes within 1 m of the goal. Then ``rng.random()``: the
    exit's position along its side (0.2 m clear of the inner corners). The four walls are
    polygons spanning the full outer side length (corners overlap); the exit side is two
    pieces. Then 4-8 circles of radius 0.3-1.0 m (:func:`scatter_circles`), 1 m clear of
    the pocket's outer box, of the start and of the goal, 0.5 m from each other.
    Obstacles: the walls (5 polygons), then the circles.
    """
    return _pocket(rng, site, "start")


def pocket_goal(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """:func:`pocket_start` with the pocket around the goal (1 m clear of the start)."""
    return _pocket(rng, site, "goal")


def slalom(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """3-5 full-width walls across the start->goal direction, each with one opening, the
    openings at alternating ends.

    The walls are perpendicular to the axis (x or y) of the larger start->goal offset and
    span the bounds across it. With ``L`` = that offset minus 2 x 1.2 m: ``n =
    rng.integers(3, n_max + 1)`` walls, ``n_max = min(5, floor(L / 2.6))``; ``rng.integers(2)``
    picks the end (low or high) of the first opening, then the ends alternate; then
    ``rng.random((n, 4))``, row ``i`` for wall ``i``: its centre at
    ``min(start, goal) + 1.2 + (i + 0.5 ± 0.25) L / n`` on that axis, thickness 0.2-0.3 m, opening
    width 1.0-1.8 m and the opening's distance from its end of the wall 0.5-2.5 m. Walls are
    at least 1 m apart (corridors >= 1 m) and >= 1 m from start and goal. Each wall is two
    rectangles (the stub at the opening's end, the rest). Needs start and goal >= 10.2 m
    apart along that axis and bounds >= 8 m across it.
    """
    _check_size(site)
    along, across = _axes(site)
    s_u, g_u = site.start[along], site.goal[along]
    lo_u = min(s_u, g_u) + 1.2
    length = max(s_u, g_u) - 1.2 - lo_u
    n_max = min(5, int(math.floor(length / 2.6))) if length > 0 else 0
    v0, v1 = _span(site.bounds, across)
    if n_max < 3:
        raise FamilyUnfit("needs the start and the goal at least 10.2 m apart along x or y "
                          "(room for 3 walls 2.6 m apart and 1.2 m from each)")
    if v1 - v0 < 8.0:
        raise FamilyUnfit("needs bounds at least 8 m wide across the start->goal "
                          "direction")
    n = int(rng.integers(3, n_max + 1))
    low = int(rng.integers(2)) == 0
    u = rng.random((n, 4))
    spacing = length / n
    walls: list[Obstacle] = []
    for i in range(n):
        c = lo_u + (i + 0.5 + 0.5 * (u[i, 0] - 0.5)) * spacing
        t = 0.2 + 0.1 * u[i, 1]
        w = 1.0 + 0.8 * u[i, 2]
        off = 0.5 + 2.0 * u[i, 3]
        if low:
            pieces = [(v0, v0 + off), (v0 + off + w, v1)]
        else:
            pieces = [(v0, v1 - off - w), (v1 - off, v1)]
        walls += [_rect(along, c - t / 2, c + t / 2, a, b) for a, b in pieces]
        low = not low
    return walls


def maze(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """A random perfect maze (randomized depth-first search) over the bounds.

    Cells are 2.5-3.5 m: of the column counts ``nx`` that give such cells *and* keep every
    grid line >= 1.15 m from the start and the goal (so a wall of up to 0.3 m stays 1 m
    clear), ``rng.integers`` picks one; the row count ``ny`` is the admissible one with
    cells closest to square. Then the wall thickness 0.2-0.3 m (``rng.random()``), then the
    search: from the start's cell, repeatedly step to a random unvisited neighbour
    (``rng.integers(k)`` among the ``k`` in order +x, +y, -x, -y), backtracking when there
    is none, until every cell is visited. Every grid edge the search did not cross is a wall:
    collinear walls are merged into one rectangle, each extended by half the thickness past
    its ends (closing the junctions) and clipped to the bounds. The bounds are the outer
    wall. A perfect maze joins every pair of cells by one route; openings and corridors are
    at least 2.2 m wide. Put the start and the goal in cells at opposite corners (e.g. 1.25 m
    from the corners of the bounds) for the longest routes.
    """
    _check_size(site)
    b = site.bounds
    clear = FREE_AROUND_M + 0.15
    counts: list[list[int]] = []
    for axis, (lo, hi) in enumerate(((b.x_min, b.x_max), (b.y_min, b.y_max))):
        extent = hi - lo
        ok = []
        for n in range(max(2, math.ceil(extent / 3.5 - 1e-9)),
                       math.floor(extent / 2.5 + 1e-9) + 1):
            lines = lo + np.arange(1, n) * (extent / n)
            if all(np.abs(lines - p[axis]).min() >= clear for p in (site.start, site.goal)):
                ok.append(n)
        if not ok:
            raise FamilyUnfit(
                f"no column/row count along {'xy'[axis]} with cells of 2.5-3.5 m "
                f"whose grid lines stay {clear:g} m from the start and the goal (bounds "
                f"{extent:g} m; put start and goal near cell centres, e.g. 1.25 m from the "
                f"corners of bounds that are a multiple of 2.5 m)")
        counts.append(ok)
    nx = counts[0][int(rng.integers(len(counts[0])))]
    cw = (b.x_max - b.x_min) / nx
    ny = min(counts[1], key=lambda n: (abs((b.y_max - b.y_min) / n - cw), n))
    ch = (b.y_max - b.y_min) / ny
    t = 0.2 + 0.1 * float(rng.random())

    def cell_of(p: Point) -> tuple[int, int]:
        return (min(nx - 1, int((p[0] - b.x_min) / cw)), min(ny - 1, int((p[1] - b.y_min) / ch)))

    visited = np.zeros((nx, ny), dtype=bool)
    open_x = np.zeros((nx - 1, ny), dtype=bool)   # edge between (i, j) and (i + 1, j)
    open_y = np.zeros((nx, ny - 1), dtype=bool)   # edge between (i, j) and (i, j + 1)
    first = cell_of(site.start)
    visited[first] = True
    stack = [first]
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (0, 1), (-1, 0), (0, -1))
                if 0 <= i + di < nx and 0 <= j + dj < ny and not visited[i + di, j + dj]]
        if not nbrs:
            stack.pop()
            continue
        ni, nj = nbrs[int(rng.integers(len(nbrs)))]
        if ni != i:
            open_x[min(i, ni), j] = True
        else:
            open_y[i, min(j, nj)] = True
        visited[ni, nj] = True
        stack.append((ni, nj))

    walls: list[Obstacle] = []

    def runs(closed: np.ndarray) -> list[tuple[int, int]]:
        out, start = [], None
        for k, c in enumerate(closed):
            if c and start is None:
                start = k
            if not c and start is not None:
                out.append((start, k - 1))
                start = None
        if start is not None:
            out.append((start, len(closed) - 1))
        return out

    for i in range(nx - 1):             # vertical walls on the line x_{i+1}
        x = b.x_min + (i + 1) * cw
        for j0, j1 in runs(~open_x[i]):
            walls.append(Rectangle(min=(x - t / 2, max(b.y_min, b.y_min + j0 * ch - t / 2)),
                                   max=(x + t / 2, min(b.y_max, b.y_min + (j1 + 1) * ch + t / 2))))
    for j in range(ny - 1):             # horizontal walls on the line y_{j+1}
        y = b.y_min + (j + 1) * ch
        for i0, i1 in runs(~open_y[:, j]):
            walls.append(Rectangle(min=(max(b.x_min, b.x_min + i0 * cw - t / 2), y - t / 2),
                                   max=(min(b.x_max, b.x_min + (i1 + 1) * cw + t / 2), y + t / 2)))
    return walls


def forest(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """Dense random circles of radius 0.2-0.8 m, at least 0.5 m apart.

    :func:`scatter_circles` with ``ceil(12 x area)`` candidates (area of the bounds in m²)
    and no count limit: centres uniform in the bounds, radius uniform in [0.2, 0.8] m, a
    candidate kept when it is 0.5 m inside the bounds, its edge 1 m from the start and the
    goal and >= 0.5 m from every circle kept before. Close to saturation: the gaps between
    neighbouring circles are mostly 0.5-1.5 m, about 110 circles on 20 x 20 m.
    """
    _check_size(site)
    b = site.bounds
    area = (b.x_max - b.x_min) * (b.y_max - b.y_min)
    return list(scatter_circles(
        rng, site, count=None, radius=(0.2, 0.8),
        candidates=max(1, math.ceil(FOREST_CANDIDATES_PER_M2 * area)),
        keep=((site.start, FREE_AROUND_M), (site.goal, FREE_AROUND_M))))


def keyhole(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """One full-width wall across the middle with a single narrow gap, plus a few circles.

    The wall is perpendicular to the axis of the larger start->goal offset. ``rng.random(4)``:
    its centre within ±1 m of the midpoint of start and goal along that axis (less when they
    are closer than 4.4 m), thickness 0.2-0.3 m, gap width 0.35-0.7 m, and the gap's position
    across (uniform, with at least 0.5 m of wall on either side). The wall is two rectangles.
    Then 3-6 circles of radius 0.3-1.0 m (:func:`scatter_circles`), 0.5 m from the wall and
    from each other, 1.5 m from the gap's centre and 1 m from start and goal. Needs start and
    goal >= 2.4 m apart along the axis and bounds >= 3 m across it.
    """
    _check_size(site)
    along, across = _axes(site)
    s_u, g_u = site.start[along], site.goal[along]
    half = abs(g_u - s_u) / 2
    jitter = min(1.0, half - 1.2)
    v0, v1 = _span(site.bounds, across)
    if jitter < 0:
        raise FamilyUnfit("needs the start and the goal at least 2.4 m apart along x or y")
    if v1 - v0 < 3.0:
        raise FamilyUnfit("needs bounds at least 3 m wide across the start->goal "
                          "direction")
    u = rng.random(4)
    c = (s_u + g_u) / 2 + jitter * (2 * u[0] - 1)
    t = 0.2 + 0.1 * u[1]
    w = 0.35 + 0.35 * u[2]
    gc = v0 + 0.5 + w / 2 + u[3] * (v1 - v0 - 1.0 - w)
    walls: list[Obstacle] = [_rect(along, c - t / 2, c + t / 2, v0, gc - w / 2),
                             _rect(along, c - t / 2, c + t / 2, gc + w / 2, v1)]
    gap_centre = (c, gc) if along == 0 else (gc, c)
    wall_geom = shapely.union_all([o.geometry() for o in walls])
    circles = _few_circles(rng, site, 3, 6, (0.3, 1.0),
                           blockers=((wall_geom, MIN_GAP_M),
                                     (shapely.Point(gap_centre), 1.5)))
    return walls + circles


def pebble(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """An open world with a few far circles and one pebble next to the start.

    Per attempt ``rng.random(3)``: the pebble's radius 0.1-0.25 m, its centre's distance
    from the start 0.5-1.0 m and bearing 0-360°; redrawn while the pebble leaves the bounds.
    Then 3-6 circles of radius 0.5-1.5 m (:func:`scatter_circles`), their edges >= 3 m from
    the start, >= 1 m from the goal and >= 0.5 m from the pebble and each other. The pebble is
    the first obstacle and the smallest (every other radius is >= 0.5 m): dropping it gives
    the pebble-free twin. Needs start and goal >= 3 m apart.
    """
    _check_size(site)
    sx, sy = site.start
    if math.dist(site.start, site.goal) < 3.0:
        raise FamilyUnfit("needs the start and the goal at least 3 m apart")
    for _ in range(MAX_ATTEMPTS):
        u = rng.random(3)
        r = 0.1 + 0.15 * u[0]
        d = 0.5 + 0.5 * u[1]
        bearing = 2 * math.pi * u[2]
        stone = Circle(center=(sx + d * math.cos(bearing), sy + d * math.sin(bearing)),
                       radius_m=float(r))
        if _inside(stone.geometry(), site.bounds, 0.0):
            break
    else:
        raise FamilyUnfit("the pebble (0.5-1.0 m from the start) never fits inside the bounds;"
                          " move the start at least 1.25 m from the edges")
    far = _few_circles(rng, site, 3, 6, (0.5, 1.5),
                       blockers=((stone.geometry(), MIN_GAP_M),),
                       keep=((site.start, 3.0), (site.goal, FREE_AROUND_M)))
    return [stone, *far]


def sealed_goal(rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """The goal enclosed by a closed polygonal ring of walls, no gap: unreachable.

    Per attempt: ``k = rng.integers(6, 10)`` vertices, then ``rng.random((k, 2))`` (row i:
    vertex i's angle, ``2π (i + 0.5 ± 0.25) / k`` plus a common turn, and its distance from
    the ring's centre, 1.5-2.5 m: the ring is 3-5 m across), then ``rng.random(4)``: the
    common turn 0-360°/k, the centre's offset from the goal (±0.3 m on x and y) and the wall
    thickness 0.2-0.4 m. The walls are ``k`` polygons along the ring's sides, each extended by
    half the thickness past its vertices, so the ring is closed. An attempt is redrawn when a
    wall comes within 1 m of the goal, leaves the bounds, comes within 1 m of the start or
    encloses the start too.
    The start side is open (no other obstacles).
    """
    _check_size(site)
    g = np.array(site.goal, dtype=float)
    start = shapely.Point(site.start)
    for _ in range(MAX_ATTEMPTS):
        k = int(rng.integers(6, 10))
        u = rng.random((k, 2))
        v = rng.random(4)
        turn = 2 * math.pi * v[0] / k
        center = g + 0.3 * (2 * v[1:3] - 1)
        t = 0.2 + 0.2 * v[3]
        ang = turn + 2 * math.pi * (np.arange(k) + 0.5 + 0.5 * (u[:, 0] - 0.5)) / k
        rad = 1.5 + u[:, 1]
        verts = center + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
        walls = [_bar(verts[i], verts[(i + 1) % k], t) for i in range(k)]
        ring = shapely.union_all([w.geometry() for w in walls])
        if (ring.distance(shapely.Point(site.goal)) >= FREE_AROUND_M
                and _inside(ring, site.bounds, 0.0)
                and ring.distance(start) >= FREE_AROUND_M
                and not shapely.Polygon(verts).covers(start)):
            return list(walls)
    raise FamilyUnfit("a ring of up to 5.8 m across does not fit around the goal inside the "
                      "bounds and 1 m from the start (put the goal at least 3.3 m from the "
                      "bounds edges)")


#: the family functions by name (the ``family:`` of a ``type: family`` entry)
FAMILIES: dict[str, FamilyFunction] = {
    "pocket_start": pocket_start,
    "pocket_goal": pocket_goal,
    "slalom": slalom,
    "maze": maze,
    "forest": forest,
    "keyhole": keyhole,
    "pebble": pebble,
    "sealed_goal": sealed_goal,
}

#: families whose start and goal are connected through free space >= 0.35 m wide
CONNECTED_FAMILIES = tuple(name for name in FAMILIES if name != "sealed_goal")


def build(family: str, rng: np.random.Generator, site: Site) -> list[Obstacle]:
    """The obstacles of ``family`` drawn from ``rng`` around ``site``."""
    return list(FAMILIES[family](rng, site))


def start_goal_connected(site: Site, obstacles: Sequence[Obstacle],
                         width_m: float = 0.35) -> bool:
    """True when the start and the goal lie in one connected piece of the bounds box minus
    the obstacles grown by ``width_m / 2`` (i.e. a corridor at least ``width_m`` wide joins
    them). Both points must be in that free space; when one is not, False."""
    grown = [o.geometry().buffer(width_m / 2, quad_segs=16) for o in obstacles]
    free = site.bounds.polygon
    if grown:
        free = free.difference(shapely.union_all(grown))
    s, g = shapely.Point(site.start), shapely.Point(site.goal)
    for part in getattr(free, "geoms", [free]):
        if part.covers(s):
            return bool(part.covers(g))
    return False
