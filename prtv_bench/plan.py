"""The result of one planner run and its JSON plan file (docs/formats.md §4)."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from prtv_bench.errors import PlanFileError
from prtv_bench.fileio import atomic_write_text

#: Status values of a plan (and of a run row, which adds ``error``).
SOLVED = "solved"
TIMEOUT = "timeout"
FAILED = "failed"
ERROR = "error"


@dataclass(frozen=True)
class SupportPolygon:
    """Polygon = {Foot_1, Foot_2, Foot_3, L̂} (eq. 4). ``feet`` is a (3, 2) array."""

    feet: np.ndarray
    nominal_length_m: float

    @property
    def center(self) -> np.ndarray:
        return self.feet.mean(axis=0)

    def to_dict(self) -> dict[str, Any]:
        return {"feet": self.feet.tolist(), "nominal_length": float(self.nominal_length_m)}


@dataclass(frozen=True)
class Stopover:
    point: np.ndarray
    desired_nominal_length_m: float

    def to_dict(self) -> dict[str, Any]:
        return {"point": [float(v) for v in self.point],
                "desired_nominal_length": float(self.desired_nominal_length_m)}


@dataclass
class Plan:
    """One planner run: what it found and how hard it worked.

    ``status`` is ``solved``, ``timeout`` or ``failed``; ``reason`` says why a plan failed
    (``no roadmap path``, ``iteration budget``, ...).
    """

    planner: str
    workspace: str
    seed: int | None
    success: bool
    status: str
    plan_time_s: float
    workspace_spec: dict[str, Any]
    parameters: dict[str, Any]
    condition: int | None = None
    reason: str = ""
    voronoi_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    stopovers: list[Stopover] = field(default_factory=list)
    polygons: list[SupportPolygon] = field(default_factory=list)
    iterations: int = 0
    tree_size: int = 0
    resets: int = 0
    backtracks: int = 0
    stage_times_s: dict[str, float] = field(default_factory=dict)
    #: in-memory workspace analysis (Voronoi diagram, d_min profile) for plotting; not saved
    roadmap: Any = field(default=None, repr=False, compare=False)

    # ------------------------------------------------------------ metrics
    @property
    def steps(self) -> int:
        """Total steps: polygons on the trajectory from start to goal (docs/planner.md)."""
        return len(self.polygons)

    @property
    def path_length_m(self) -> float:
        """Length of the polyline through consecutive polygon centres."""
        if len(self.polygons) < 2:
            return 0.0
        c = np.array([p.center for p in self.polygons])
        return float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())

    @property
    def nominal_lengths(self) -> np.ndarray:
        return np.array([p.nominal_length_m for p in self.polygons], dtype=float)

    # ------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        lengths = self.nominal_lengths
        return {
            "planner": self.planner,
            "workspace": self.workspace,
            "condition": self.condition,
            "seed": self.seed,
            "success": bool(self.success),
            "status": self.status,
            "reason": self.reason,
            "plan_time_s": float(self.plan_time_s),
            "steps": self.steps,
            "iterations": int(self.iterations),
            "tree_size": int(self.tree_size),
            "resets": int(self.resets),
            "backtracks": int(self.backtracks),
            "path_length_m": self.path_length_m,
            "min_nominal_length": float(lengths.min()) if len(lengths) else None,
            "max_nominal_length": float(lengths.max()) if len(lengths) else None,
            "stage_times_s": {k: float(v) for k, v in self.stage_times_s.items()},
            "workspace_spec": self.workspace_spec,
            "parameters": self.parameters,
            "voronoi_path": np.asarray(self.voronoi_path).tolist(),
            "stopovers": [s.to_dict() for s in self.stopovers],
            "polygons": [p.to_dict() for p in self.polygons],
        }

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "plan") -> Plan:
        """Parse a plan mapping (as written by :meth:`to_dict`), raising PlanFileError."""
        if not isinstance(data, dict):
            raise PlanFileError("a plan file must hold a JSON object", file=source)
        for key in ("planner", "workspace_spec", "polygons"):
            if key not in data:
                raise PlanFileError("missing required key", file=source, field=key)
        polygons = []
        raw_polys = data["polygons"]
        if not isinstance(raw_polys, list):
            raise PlanFileError("must be a list", file=source, field="polygons")
        for i, raw in enumerate(raw_polys):
            polygons.append(_polygon(raw, f"polygons[{i}]", source))
        stopovers = []
        raw_stops = data.get("stopovers") or []
        if not isinstance(raw_stops, list):
            raise PlanFileError("must be a list", file=source, field="stopovers")
        for i, raw in enumerate(raw_stops):
            try:
                point = np.array(raw["point"], dtype=float)
                length = float(raw["desired_nominal_length"])
            except (KeyError, TypeError, ValueError, OverflowError):
                raise PlanFileError("needs 'point' and 'desired_nominal_length'",
                                    file=source, field=f"stopovers[{i}]") from None
            if point.shape != (2,) or not np.isfinite(point).all() \
                    or not (math.isfinite(length) and length > 0):
                raise PlanFileError("needs a finite [x, y] point and a positive length",
                                    file=source, field=f"stopovers[{i}]")
            stopovers.append(Stopover(point, length))
        raw_path = data.get("voronoi_path") or []
        try:
            vpath = np.array(raw_path, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise PlanFileError("must be a list of [x, y]", file=source,
                                field="voronoi_path") from None
        if (vpath.size and (vpath.ndim != 2 or vpath.shape[1] != 2)) \
                or not np.isfinite(vpath).all():
            raise PlanFileError("must be a list of finite [x, y]", file=source,
                                field="voronoi_path")
        vpath = vpath.reshape(-1, 2)

        def get(key: str, cast, default):
            value = data.get(key, default)
            if value is None:
                return None if default is None else default
            if cast is bool and not isinstance(value, bool):
                raise PlanFileError(f"must be true or false, got {value!r}", file=source,
                                    field=key)
            if cast in (int, float) and isinstance(value, bool):
                raise PlanFileError(f"must be a number, got {value!r}", file=source, field=key)
            try:
                out = cast(value)
            except (TypeError, ValueError, OverflowError):
                raise PlanFileError(f"has the wrong type ({type(value).__name__})",
                                    file=source, field=key) from None
            if cast is float and not math.isfinite(out):
                raise PlanFileError(f"must be a finite number, got {value!r}", file=source,
                                    field=key)
            if cast is int and (out != value or out < 0):
                raise PlanFileError(f"must be a non-negative integer, got {value!r:.40}",
                                    file=source, field=key)
            return out

        parameters = data.get("parameters") or {}
        stage_times = data.get("stage_times_s") or {}
        for key, value in (("parameters", parameters), ("stage_times_s", stage_times),
                           ("workspace_spec", data["workspace_spec"])):
            if not isinstance(value, dict):
                raise PlanFileError("must be an object", file=source, field=key)
        try:
            stage_times = {str(k): float(v) for k, v in stage_times.items()}
        except (TypeError, ValueError):
            raise PlanFileError("values must be numbers", file=source,
                                field="stage_times_s") from None
        for key in ("planner", "workspace", "status", "reason"):
            if key in data and not isinstance(data[key], str):
                raise PlanFileError(f"must be a string, got {data[key]!r:.40}", file=source,
                                    field=key)
        if not data["planner"]:
            raise PlanFileError("must name the planner", file=source, field="planner")
        status = data.get("status", SOLVED if polygons else FAILED)
        if status not in PLAN_STATUSES:
            raise PlanFileError(f"must be one of {', '.join(PLAN_STATUSES)}, got {status!r:.40}",
                                file=source, field="status")
        success = get("success", bool, bool(polygons))
        if success != (status == SOLVED):
            raise PlanFileError(f"success {str(success).lower()} contradicts status "
                                f"{status!r}", file=source, field="success")
        return cls(
            planner=data["planner"],
            workspace=data.get("workspace", ""),
            seed=get("seed", int, None),
            success=success,
            status=status,
            plan_time_s=get("plan_time_s", float, 0.0),
            workspace_spec=data["workspace_spec"],
            parameters=dict(parameters),
            condition=get("condition", int, None),
            reason=data.get("reason", ""),
            voronoi_path=vpath,
            stopovers=stopovers,
            polygons=polygons,
            iterations=get("iterations", int, 0),
            tree_size=get("tree_size", int, 0),
            resets=get("resets", int, 0),
            backtracks=get("backtracks", int, 0),
            stage_times_s=stage_times,
        )


#: the statuses a plan file can hold (a batch's "error" rows have no plan file)
PLAN_STATUSES = (SOLVED, TIMEOUT, FAILED)
def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _polygon(raw: Any, where: str, source: str) -> SupportPolygon:
    """One ``polygons[i]`` entry: exactly ``feet`` (3 [x, y] numbers) and
    ``nominal_length`` (a positive number its edges agree with); PlanFileError naming the
    field otherwise (strings and booleans are not numbers here, as in workspace files)."""
    if not isinstance(raw, dict) or "feet" not in raw or "nominal_length" not in raw:
        raise PlanFileError("needs 'feet' (3 points) and 'nominal_length'", file=source,
                            field=where)
    unknown = sorted(set(raw) - {"feet", "nominal_length"})
    if unknown:
        raise PlanFileError(f"unknown key {unknown[0]!r} (a polygon has feet and "
                            "nominal_length)", file=source, field=where)
    feet_raw, length = raw["feet"], raw["nominal_length"]
    if not (isinstance(feet_raw, list) and len(feet_raw) == 3 and all(
            isinstance(p, list) and len(p) == 2 and all(_is_number(c) for c in p)
            for p in feet_raw)):
        raise PlanFileError("feet must be 3 [x, y] points of numbers", file=source,
                            field=f"{where}.feet")
    try:
        feet = np.array(feet_raw, dtype=float)
    except OverflowError:           # an integer beyond the largest float
        feet = np.full((3, 2), np.inf)
    if not np.isfinite(feet).all():
        raise PlanFileError("feet must be 3 finite [x, y] points", file=source,
                            field=f"{where}.feet")
    try:
        finite = _is_number(length) and math.isfinite(length)
    except OverflowError:
        finite = False
    if not (finite and length > 0):
        raise PlanFileError(f"must be a positive number, got {length!r:.40}", file=source,
                            field=f"{where}.nominal_length")
    return SupportPolygon(feet, float(length))


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def write_plan(plan: Plan, path: str | os.PathLike[str]) -> None:
    atomic_write_text(path, json.dumps(plan.to_dict(), indent=1) + "\n")


def read_plan(path: str | os.PathLike[str]) -> Plan:
    """Read a plan file; any problem is a one-line :class:`PlanFileError`. An OMPL peer's
    plan (``robot: {model: disk}``) comes back as its own type,
    :class:`~prtv_bench.peers.ompl.plan.OmplPlan` (waypoints, disk radius), so no reader
    parses the file twice."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise PlanFileError(f"cannot read: {err.strerror}", file=source) from None
    except UnicodeDecodeError as err:
        raise PlanFileError(f"not a UTF-8 text file (byte {err.start})", file=source) from None
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicate_keys)
    except json.JSONDecodeError as err:
        raise PlanFileError(f"invalid JSON (line {err.lineno}): {err.msg}",
                            file=source) from None
    except RecursionError:
        raise PlanFileError("invalid JSON: nested too deeply", file=source) from None
    except ValueError as err:  # e.g. an integer of more than 4300 digits
        raise PlanFileError(f"invalid JSON: {str(err)[:80]}", file=source) from None
    if is_disk_robot_plan(data):
        from prtv_bench.peers.ompl.plan import OmplPlan

        return OmplPlan.from_dict(data, source=source)
    return Plan.from_dict(data, source=source)


def is_disk_robot_plan(data: Any) -> bool:
    """Whether a plan file's content is a disk robot's (an OMPL peer: waypoints, no
    support polygons)."""
    robot = data.get("robot") if isinstance(data, dict) else None
    return isinstance(robot, dict) and robot.get("model") == "disk"
