"""The plan of an OMPL peer: a disk robot's waypoints in the same result columns.

``steps`` is the number of waypoints of the returned path; ``path_length_m`` the length of
the polyline through them. ``tree_size`` is the number of states in the planner's tree or
roadmap, ``iterations`` the number of state-validity checks (OMPL has no common iteration
counter; with the clearance field, every state decided, the states of the motions its
motion validator checks included). ``exact_checks`` counts the states checked exactly (all
of them with ``checker: shapely``), ``motion_checks`` the motions checked in one Python
call and ``callback_time_s`` the time spent inside the Python checks (timed runs only).
``field_built`` (whether this run built the clearance field, or reused the one its process
had built for an earlier run) is kept in memory only, not in the plan file: it depends on
what ran before in the process, and a plan file must not (the same run gives the same file
on any backend, with any number of jobs). The disk
robot's radius is stated in the plan (``description``, ``robot.radius_m`` and
``disk_radius_rule``, where it comes from) and in its ``parameters`` (``disk_radius_m``,
hence ``param_disk_radius_m`` of the run row). Nominal lengths, stopovers, resets and
backtracks do not apply (0 / null), nor does the truss locomotion simulation: a disk-robot
plan has waypoints, not support polygons."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from prtv_bench.plan import Plan


@dataclass
class OmplPlan(Plan):
    """A disk-robot plan: ``waypoints`` instead of support polygons.

    ``steps`` counts the waypoints and ``path_length_m`` measures the polyline through them,
    so the result columns mean the same thing as for PRT / PRT-V.
    """

    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    disk_radius_m: float = 0.0
    ompl_seed: int | None = None
    validity_checks: int = 0
    min_clearance_m: float | None = None
    disk_radius_rule: str = ""
    exact_checks: int = 0
    motion_checks: int = 0
    callback_time_s: float | None = None
    field_built: bool | None = None

    @property
    def description(self) -> str:
        """One line naming the planner and the disk robot it planned for."""
        rule = f" ({self.disk_radius_rule})" if self.disk_radius_rule else ""
        return (f"{self.planner}: disk robot of radius {float(self.disk_radius_m):.4f} m"
                f"{rule}")

    @property
    def steps(self) -> int:
        return len(self.waypoints)

    @property
    def path_length_m(self) -> float:
        w = np.asarray(self.waypoints, dtype=float).reshape(-1, 2)
        if len(w) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())

    def to_dict(self) -> dict[str, Any]:
        out = super().to_dict()
        out["description"] = self.description
        out["robot"] = {"model": "disk", "radius_m": float(self.disk_radius_m)}
        out["disk_radius_rule"] = self.disk_radius_rule
        out["waypoints"] = np.asarray(self.waypoints, dtype=float).reshape(-1, 2).tolist()
        out["ompl_seed"] = self.ompl_seed
        out["validity_checks"] = int(self.validity_checks)
        out["exact_checks"] = int(self.exact_checks)
        out["motion_checks"] = int(self.motion_checks)
        out["callback_time_s"] = (None if self.callback_time_s is None
                                  else float(self.callback_time_s))
        out["min_clearance_m"] = (None if self.min_clearance_m is None
                                  else float(self.min_clearance_m))
        return out

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "plan") -> OmplPlan:
        base = Plan.from_dict(data, source=source)
        values = {f.name: getattr(base, f.name) for f in fields(Plan)}
        robot = data.get("robot") or {}
        waypoints = np.array(data.get("waypoints") or [], dtype=float).reshape(-1, 2)
        return cls(**values, waypoints=waypoints,
                   disk_radius_m=float(robot.get("radius_m", 0.0)),
                   ompl_seed=data.get("ompl_seed"),
                   validity_checks=int(data.get("validity_checks", 0)),
                   min_clearance_m=data.get("min_clearance_m"),
                   disk_radius_rule=str(data.get("disk_radius_rule") or ""),
                   exact_checks=int(data.get("exact_checks") or 0),
                   motion_checks=int(data.get("motion_checks") or 0),
                   callback_time_s=data.get("callback_time_s"))
