"""Shared pieces of the hostile-input tests: example budgets, shipped files, and the checks
of "loaded into a valid object" and "one clear line, exit code 2"."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
import yaml
from hypothesis import given, settings

from prtv_bench.plan import Plan, SupportPolygon
from prtv_bench.workspace import Circle, PolygonObstacle, Rectangle, Workspace
from prtv_bench.workspace.loader import workspace_from_spec

from .conftest import PROFILE_ENV

ROOT = Path(__file__).resolve().parents[2]
WORKSPACES = ROOT / "workspaces"
SHIPPED_FILES = sorted(WORKSPACES.glob("*.yaml")) + sorted(WORKSPACES.glob("examples/*.yaml"))
SHIPPED_SPECS = {p.name: yaml.safe_load(p.read_text(encoding="utf-8")) for p in SHIPPED_FILES}
QUICK_CONFIG = ROOT / "configs" / "quick.yaml"


# ------------------------------------------------------------------ example budgets
def twin(body: Callable[..., None], *, ci: int, slow: int, **strategies: Any):
    """``(ci_test, soak_test)``: the property ``body`` under ``@given(**strategies)`` with the
    CI profile (``ci`` examples) and, marked slow, with ``hostile-slow`` (``slow``)."""
    name = os.environ.get(PROFILE_ENV, "hostile-ci")
    n = ci if name == "hostile-ci" else max(ci, slow)
    fast = settings(settings.get_profile(name), max_examples=n)(given(**strategies)(body))
    soak = settings(settings.get_profile("hostile-slow"), max_examples=slow)(
        given(**strategies)(body))
    return fast, pytest.mark.slow(soak)


# ------------------------------------------------------------------ valid objects
def _finite(*values: float) -> bool:
    return all(isinstance(v, float) and math.isfinite(v) for v in values)


def covers(obstacle: Any, p: tuple[float, float]) -> bool:
    if isinstance(obstacle, Circle):
        return math.hypot(p[0] - obstacle.center[0], p[1] - obstacle.center[1]) \
            <= obstacle.radius_m
    return bool(obstacle.geometry().covers(shapely.Point(p)))


def assert_valid_workspace(ws: Any) -> None:
    """What a loaded :class:`Workspace` promises, checked independently of the loader."""
    assert isinstance(ws, Workspace), type(ws)
    assert isinstance(ws.name, str) and ws.name.strip() == ws.name and ws.name
    assert "/" not in ws.name and "\\" not in ws.name, ws.name
    assert not any(ord(c) < 32 for c in ws.name), repr(ws.name)
    b = ws.bounds
    assert _finite(b.x_min, b.x_max, b.y_min, b.y_max), b
    assert b.x_min < b.x_max and b.y_min < b.y_max, b
    for p in (ws.start, ws.goal):
        assert _finite(*p), p
        assert b.x_min <= p[0] <= b.x_max and b.y_min <= p[1] <= b.y_max, (p, b)
    assert ws.condition is None or (isinstance(ws.condition, int) and ws.condition >= 0)
    for ob in ws.obstacles:
        if isinstance(ob, Circle):
            assert _finite(*ob.center, ob.radius_m) and ob.radius_m > 0, ob
        elif isinstance(ob, Rectangle):
            assert _finite(*ob.min, *ob.max), ob
            assert ob.min[0] < ob.max[0] and ob.min[1] < ob.max[1], ob
        else:
            assert isinstance(ob, PolygonObstacle), ob
            assert len(ob.points) >= 3 and all(_finite(*q) for q in ob.points), ob
            poly = shapely.Polygon(ob.points)
            assert poly.is_valid and poly.area > 0, ob
        for p in (ws.start, ws.goal):
            assert not covers(ob, p), f"{p} inside {ob}"
    # the resolved spec is strict JSON and loads back to the same world
    spec = ws.to_spec()
    json.dumps(spec, allow_nan=False)
    again = workspace_from_spec(spec, source="round-trip")
    assert again.to_spec() == spec


def _plain_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def assert_valid_plan(plan: Any) -> None:
    """What a :class:`Plan` read from a file must be to be usable downstream (simulate,
    tables): the documented types, finite geometry, a mapping as workspace_spec."""
    assert isinstance(plan, Plan), type(plan)
    assert isinstance(plan.planner, str) and isinstance(plan.workspace, str)
    assert isinstance(plan.status, str) and isinstance(plan.reason, str)
    assert isinstance(plan.success, bool)
    assert isinstance(plan.plan_time_s, float) and math.isfinite(plan.plan_time_s), \
        plan.plan_time_s
    assert isinstance(plan.workspace_spec, dict), type(plan.workspace_spec)
    assert isinstance(plan.parameters, dict)
    assert plan.seed is None or _plain_int(plan.seed), plan.seed
    assert plan.condition is None or _plain_int(plan.condition), plan.condition
    for name in ("iterations", "tree_size", "resets", "backtracks"):
        v = getattr(plan, name)
        assert _plain_int(v) and v >= 0, (name, v)
    for poly in plan.polygons:
        assert isinstance(poly, SupportPolygon)
        assert poly.feet.shape == (3, 2) and np.isfinite(poly.feet).all()
        assert math.isfinite(poly.nominal_length_m) and poly.nominal_length_m > 0
    for s in plan.stopovers:
        assert np.asarray(s.point).shape == (2,) and np.isfinite(s.point).all(), s.point
        assert math.isfinite(s.desired_nominal_length_m) and s.desired_nominal_length_m > 0
    vp = np.asarray(plan.voronoi_path)
    assert vp.ndim == 2 and vp.shape[1] == 2 and np.isfinite(vp).all(), vp.shape
    # what a valid plan is used for must work: metrics and writing it back (``parameters``
    # and ``workspace_spec`` are echoed as read, so NaN may pass through them as it came)
    json.dumps(plan.to_dict())
    assert math.isfinite(plan.path_length_m)


# ------------------------------------------------------------------ CLI results
def cli_summary(result: Any) -> dict[str, Any]:
    """The picklable part of a click ``Result`` (to carry it out of a forked child)."""
    exc = result.exception
    import traceback

    trace = ""
    if exc is not None and not isinstance(exc, SystemExit):
        trace = "".join(traceback.format_exception(exc))
    return {"exit_code": result.exit_code, "stdout": result.stdout, "stderr": result.stderr,
            "exception": None if exc is None or isinstance(exc, SystemExit)
            else f"{type(exc).__name__}: {exc}", "trace": trace}


def assert_clean_exit(summary: dict[str, Any], *, ok_codes: tuple[int, ...] = (0, 2),
                      mention: str | None = None) -> None:
    """Exit 0, or exit 2 with exactly one ``error: ...`` line on stderr; no traceback."""
    code, err = summary["exit_code"], summary["stderr"]
    assert summary["exception"] is None, (
        f"uncaught {summary['exception']} (exit {code}):\n{summary['trace']}")
    assert "Traceback" not in err and "Traceback" not in summary["stdout"], err
    assert code in ok_codes, f"exit {code}\nstdout: {summary['stdout']}\nstderr: {err}"
    if code == 2:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
        assert lines[0].startswith("error: ") or lines[0].startswith("Error: "), lines[0]
        assert len(lines[0]) < 2000, f"an error line of {len(lines[0])} characters"
        if mention is not None and lines[0].startswith("error: "):
            assert mention in lines[0], f"{mention!r} not named in {lines[0]!r}"
