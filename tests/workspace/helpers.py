"""Shared helpers of the workspace tests."""

from __future__ import annotations

from pathlib import Path

import shapely

from prtv_bench.workspace import Workspace
from prtv_bench.workspace.loader import parse_yaml_text, workspace_from_spec

ROOT = Path(__file__).resolve().parents[2]
WORKSPACES = ROOT / "workspaces"
WS1 = WORKSPACES / "ws1_random_circles.yaml"
WS2 = WORKSPACES / "ws2_zigzag.yaml"
WS3 = WORKSPACES / "ws3_two_passages.yaml"
SHIPPED = (WS1, WS2, WS3)


def load_text(text: str | bytes, source: str = "mem.yaml",
              condition: int | None = None) -> Workspace:
    """What load_workspace does, minus the file system."""
    data = parse_yaml_text(text, source=source)
    return workspace_from_spec(data, source=source, condition=condition, default_name="mem")


def free_space(ws: Workspace, grow_m: float, fill=None):
    """Bounds minus the obstacles grown by ``grow_m`` (minus ``fill`` too)."""
    blocked = [g.buffer(grow_m, quad_segs=16) for g in ws.geometries]
    if fill is not None:
        blocked.append(fill)
    return ws.bounds.polygon.difference(shapely.union_all(blocked))


def connected(ws: Workspace, grow_m: float, fill=None) -> bool:
    """True when start and goal lie in one connected piece of :func:`free_space`."""
    free = free_space(ws, grow_m, fill)
    start, goal = shapely.Point(ws.start), shapely.Point(ws.goal)
    parts = list(getattr(free, "geoms", [free]))
    with_start = [i for i, p in enumerate(parts) if p.covers(start)]
    with_goal = [i for i, p in enumerate(parts) if p.covers(goal)]
    assert with_start and with_goal, f"start or goal not free with obstacles grown by {grow_m}"
    return with_start == with_goal
