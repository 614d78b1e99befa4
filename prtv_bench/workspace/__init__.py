"""Workspaces: the world model (:mod:`.model`), YAML loading and validation (:mod:`.loader`)
and obstacle generators (:mod:`.generators`)."""

from prtv_bench.workspace.model import (
    Bounds,
    Circle,
    Obstacle,
    PolygonObstacle,
    Rectangle,
    Workspace,
)

__all__ = ["Bounds", "Circle", "Obstacle", "PolygonObstacle", "Rectangle", "Workspace"]
