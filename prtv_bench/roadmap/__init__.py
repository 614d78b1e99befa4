"""Workspace analysis (Algorithm 1 lines 1-3): the Voronoi roadmap, stopover points and
their desired nominal lengths."""

from prtv_bench.roadmap.stopovers import (
    desired_nominal_lengths,
    find_stopover_points,
    remove_close_points,
)
from prtv_bench.roadmap.voronoi import Roadmap, clearance, voronoi_path

__all__ = [
    "Roadmap", "clearance", "desired_nominal_lengths", "find_stopover_points",
    "remove_close_points", "voronoi_path",
]
