"""The world a plan lives in: bounds, start, goal and obstacles (vertical prisms).

A :class:`Workspace` is immutable and already validated (see :mod:`.loader`). It owns the
shapely geometry of its obstacles, an STRtree over them and vectorised distance queries.
Circles are kept analytic for distances; for intersection tests they are polygonised finely
enough (``CIRCLE_QUAD_SEGS``) that the error is below 0.1 % of the radius.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

CIRCLE_QUAD_SEGS = 32
#: up to this many circles, d_min is a brute-force min over all of them; above, a KD-tree
#: picks the candidates (same arithmetic, same result: 2,000 circles x 100k Voronoi
#: vertices is 2e8 distances, seconds past any deadline)
_BRUTE_FORCE_CIRCLES = 256
_KDTREE_K = 16

Point = tuple[float, float]


@dataclass(frozen=True)
class Circle:
    center: Point
    radius_m: float

    def geometry(self) -> BaseGeometry:
        return shapely.Point(self.center).buffer(self.radius_m, quad_segs=CIRCLE_QUAD_SEGS)

    def to_spec(self) -> dict[str, Any]:
        return {"type": "circle", "center": list(self.center), "radius": self.radius_m}


@dataclass(frozen=True)
class Rectangle:
    min: Point
    max: Point

    def geometry(self) -> BaseGeometry:
        return shapely.box(self.min[0], self.min[1], self.max[0], self.max[1])

    def to_spec(self) -> dict[str, Any]:
        return {"type": "rectangle", "min": list(self.min), "max": list(self.max)}


@dataclass(frozen=True)
class PolygonObstacle:
    points: tuple[Point, ...]

    def geometry(self) -> BaseGeometry:
        return shapely.Polygon(self.points)

    def to_spec(self) -> dict[str, Any]:
        return {"type": "polygon", "points": [list(p) for p in self.points]}


Obstacle = Circle | Rectangle | PolygonObstacle


@dataclass(frozen=True)
class Bounds:
    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @property
    def polygon(self) -> BaseGeometry:
        return shapely.box(self.x_min, self.y_min, self.x_max, self.y_max)

    @property
    def low(self) -> np.ndarray:
        return np.array([self.x_min, self.y_min])

    @property
    def high(self) -> np.ndarray:
        return np.array([self.x_max, self.y_max])

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Boolean mask of the (n, 2) ``points`` inside or on the bounds."""
        p = np.atleast_2d(points)
        return ((p[:, 0] >= self.x_min) & (p[:, 0] <= self.x_max)
                & (p[:, 1] >= self.y_min) & (p[:, 1] <= self.y_max))

    def to_spec(self) -> dict[str, Any]:
        return {"x": [self.x_min, self.x_max], "y": [self.y_min, self.y_max]}


@dataclass(frozen=True, eq=False)
class Workspace:
    """A validated world. ``condition`` is the generator seed of a generated workspace."""

    name: str
    bounds: Bounds
    start: Point
    goal: Point
    obstacles: tuple[Obstacle, ...] = ()
    condition: int | None = None
    source: str | None = field(default=None, compare=False)

    # -------------------------------------------------------------- geometry
    @cached_property
    def geometries(self) -> np.ndarray:
        """Shapely geometries of the obstacles, as a numpy object array."""
        geoms = np.array([o.geometry() for o in self.obstacles], dtype=object)
        if len(geoms):
            shapely.prepare(geoms)
        return geoms

    @cached_property
    def tree(self) -> shapely.STRtree:
        return shapely.STRtree(self.geometries)

    @cached_property
    def _circle_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(mask of circle obstacles, their centres, their radii) for exact distances."""
        mask = np.array([isinstance(o, Circle) for o in self.obstacles], dtype=bool)
        centers = np.array([o.center for o in self.obstacles if isinstance(o, Circle)],
                           dtype=float).reshape(-1, 2)
        radii = np.array([o.radius_m for o in self.obstacles if isinstance(o, Circle)],
                         dtype=float)
        return mask, centers, radii

    def distance_to_obstacles(self, points: np.ndarray) -> np.ndarray:
        """d_min(p, Q): distance of each of the (n, 2) ``points`` to the nearest obstacle.

        0 inside an obstacle; ``inf`` when there are no obstacles. Circles are exact.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.full(len(pts), np.inf)
        if not self.obstacles or len(pts) == 0:
            return out
        mask, centers, radii = self._circle_arrays
        if len(centers) > _BRUTE_FORCE_CIRCLES:
            out = np.maximum(self._circle_distance_kdtree(pts), 0.0)
        elif len(centers):
            # chunk to bound memory on large point sets x many circles
            for lo in range(0, len(pts), 4096):
                chunk = pts[lo:lo + 4096]
                d = np.linalg.norm(chunk[:, None, :] - centers[None, :, :], axis=2) - radii
                out[lo:lo + 4096] = np.maximum(d.min(axis=1), 0.0)
        if not mask.all():
            tree = self._other_tree
            geoms = shapely.points(pts)
            idx, dist = tree.query_nearest(geoms, return_distance=True, all_matches=False)
            d_other = np.full(len(pts), np.inf)
            np.minimum.at(d_other, idx[0], dist)
            out = np.minimum(out, d_other)
        return out

    @cached_property
    def _circle_kdtree(self):
        from prtv_bench.kdtree import KDTree

        return KDTree(self._circle_arrays[1])

    def _circle_distance_kdtree(self, pts: np.ndarray) -> np.ndarray:
        """min over circles of |p - c| - r, exactly as the brute force computes it, looking
        only at circles that can be the nearest (:func:`prtv_bench.kdtree.
        circle_signed_distance`)."""
        from prtv_bench.kdtree import circle_signed_distance

        return circle_signed_distance(self._circle_kdtree, self._circle_arrays[2], pts,
                                      _KDTREE_K)

    @cached_property
    def _other_tree(self) -> shapely.STRtree:
        mask, _, _ = self._circle_arrays
        return shapely.STRtree(self.geometries[~mask])

    def point_free(self, point: Point) -> bool:
        """True when ``point`` is inside the bounds and outside every obstacle."""
        p = np.asarray(point, dtype=float)
        if not self.bounds.contains(p[None, :])[0]:
            return False
        return bool(self.distance_to_obstacles(p[None, :])[0] > 0.0)

    # -------------------------------------------------------------- serialisation
    def to_spec(self) -> dict[str, Any]:
        """The resolved workspace in the explicit form of docs/formats.md §1 (generated obstacles
        written out), so that a plan file can be checked on its own."""
        return {
            "name": self.name,
            "bounds": self.bounds.to_spec(),
            "start": list(self.start),
            "goal": list(self.goal),
            "obstacles": [o.to_spec() for o in self.obstacles],
        }
