"""Is the goal reachable at all? Free-space connectivity for the smallest robot.

Before a planner spends its time limit on a world whose goal is walled off, prtv-bench asks
one geometric question: are the start and the goal in the same connected piece of

    free(r) = bounds box  −  ⋃ obstacles grown by r,

for a radius r below what any plan of the polygon planners keeps from the obstacles? If not,
no planner can succeed and the run fails at once with reason ``goal unreachable``.

Why the answer never rejects a world a planner can solve: a plan is a chain of support
triangles, consecutive ones sharing an edge, each inside the bounds and at more than
``clearance_margin_ratio``·L̂ from every obstacle (the collision check of the polygon search
uses a ``dwithin`` query with that distance); the first triangle contains the start, the
last one the goal. Their union is connected and every point of it is farther than
c·L̂_min from the obstacles, with L̂_min the smallest size any planner may use. So with
r < c·L̂_min the start and goal lie in one piece of free(r). prtv-bench takes half of that
(:func:`reachability_radius_m`), so rounding in the buffered polygons cannot matter.

The test is exact polygon geometry (shapely, circles as 64-gons of the buffered disc),
about a millisecond to a few tens of milliseconds on the shipped worlds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from prtv_bench.workspace.model import Workspace

#: buffered circles use this many segments per quarter circle (shapely's quad_segs)
_QUAD_SEGS = 16


@dataclass(frozen=True)
class Reachability:
    """The verdict and what it rests on (logged and kept on the plan's reason)."""

    reachable: bool
    radius_m: float
    #: why not: "goal outside the free space", "start outside the free space" or
    #: "start and goal in different free regions"; "" when reachable
    why: str = ""


def reachability_radius_m(params) -> float:
    """Half the clearance every polygon planner keeps at its smallest size:
    0.5 · ``clearance_margin_ratio`` · min(``min_nominal_length_m``,
    ``fixed_nominal_length_m``) (0.01 m with the defaults)."""
    smallest = min(params.min_nominal_length_m, params.fixed_nominal_length_m)
    return 0.5 * params.clearance_margin_ratio * smallest


def free_space(workspace: Workspace, radius_m: float):
    """The bounds box minus every obstacle grown by ``radius_m`` (a shapely geometry)."""
    box = workspace.bounds.polygon
    geoms = workspace.geometries
    if len(geoms) == 0:
        return box
    grown = shapely.buffer(np.asarray(geoms), radius_m, quad_segs=_QUAD_SEGS) \
        if radius_m > 0 else np.asarray(geoms)
    return box.difference(shapely.union_all(grown))


def goal_reachable(workspace: Workspace, radius_m: float) -> Reachability:
    """Whether start and goal lie in one connected piece of the free space with the
    obstacles grown by ``radius_m`` (see the module docstring)."""
    free = free_space(workspace, radius_m)
    start = shapely.Point(workspace.start)
    goal = shapely.Point(workspace.goal)
    pieces = list(getattr(free, "geoms", [free]))
    home = [k for k, piece in enumerate(pieces) if piece.intersects(start)]
    there = [k for k, piece in enumerate(pieces) if piece.intersects(goal)]
    if not home:
        return Reachability(False, radius_m, "start outside the free space")
    if not there:
        return Reachability(False, radius_m, "goal outside the free space")
    if set(home) & set(there):
        return Reachability(True, radius_m)
    return Reachability(False, radius_m, "start and goal in different free regions")
