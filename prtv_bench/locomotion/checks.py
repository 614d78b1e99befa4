"""Constraint checks at every simulated instant, and the result of one simulation.

Every instant of a :class:`~prtv_bench.locomotion.trajectory.Trajectory` is checked against the
limits of :class:`~prtv_bench.locomotion.params.LocomotionParams`; each violated constraint
at each instant is one violation (``violations`` counts instants per constraint), and the
report lists the first ``max_violation_events`` of them with constraint, step, phase, time,
value, limit and where (member, node or pair; nodes use the paper's numbers 1-6). A plan is
*locomotion-feasible* when nothing was violated. The ratio limits (member distance, stability)
scale with the L̂ of the polygon the truss stands on: polygon k while moving and landing,
polygon k+1 from the transfer on.

Report metrics: ``locomotion_time_s`` (simulated time), ``member_travel_m`` (Σ over members
and time steps of |ΔL|), ``longest_member_m`` / ``shortest_member_m``, ``landings`` (one per
polygon step), ``steps_simulated`` (support polygons stood on, the plan's "steps";
landings = steps − 1), ``time_steps``, the extreme values of every checked quantity, and the
per-constraint ``violation_summary`` (count, first time and step, worst value and where,
number of polygon steps affected). An event's ``step`` k is the roll from polygon k to k+1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from prtv_bench.locomotion.check_kernels import ground_margin, roll_clearance
from prtv_bench.locomotion.kernels import instant_metrics
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.trajectory import MOVING, PHASES, Trajectory
from prtv_bench.locomotion.truss import (
    ANGLE_TRIPLES,
    FACE_ANGLE_MASK,
    MEMBERS,
    NONADJACENT_PAIRS,
    manipulability,
    member_distances,
    member_label,
    member_lengths,
    node_angles_deg,
    node_weights,
    obstacle_boxes,
    obstacle_clearance,
    obstacle_rings,
    support_margin,
)
from prtv_bench.plan import SupportPolygon
from prtv_bench.workspace.model import Circle, Workspace

#: Constraint names, in the order the report lists them.
CONSTRAINTS = ("member_length", "member_speed", "node_angle", "face_angle", "manipulability",
               "member_distance", "stability", "obstacle", "ground", "stall")

_CHUNK = 4096
_FACE_IDX = np.nonzero(FACE_ANGLE_MASK)[0]


@dataclass(frozen=True)
class ViolationEvent:
    """One violated constraint at one instant."""

    constraint: str
    step: int
    phase: str
    time_s: float
    value: float
    limit: float
    where: str

    def to_dict(self) -> dict[str, Any]:
        return {"constraint": self.constraint, "step": int(self.step), "phase": self.phase,
                "time_s": round(float(self.time_s), 6), "value": _num(self.value),
                "limit": _num(self.limit), "where": self.where}


@dataclass
class LocomotionSeries:
    """Per-instant quantities (every ``record_every``-th instant, and the last one)."""

    time_s: np.ndarray                  # (T,)
    phase: np.ndarray                   # (T,) codes of trajectory.PHASES
    step: np.ndarray                    # (T,)
    poses: np.ndarray                   # (T, 6, 3) node positions
    ground: np.ndarray                  # (T, 6) nodes in contact
    com_xy: np.ndarray                  # (T, 2) x_C
    member_lengths_m: np.ndarray        # (T, 12)
    min_node_angle_deg: np.ndarray      # (T,)
    max_face_angle_deg: np.ndarray      # (T,)
    manipulability: np.ndarray          # (T,)
    min_member_distance_m: np.ndarray   # (T,)
    stability_margin_m: np.ndarray      # (T,)
    obstacle_clearance_m: np.ndarray    # (T,) inf: no obstacle within one L̂
    nominal_length_m: np.ndarray        # (T,) L̂ that the members are pulled toward
    support_length_m: np.ndarray        # (T,) L̂ of the support polygon
    violated: np.ndarray                # (T,) bool, any constraint violated

    def __len__(self) -> int:
        return len(self.time_s)


@dataclass
class LocomotionResult:
    """What :func:`~prtv_bench.locomotion.simulate_plan` returns."""

    feasible: bool
    violations: dict[str, int]
    events: list[ViolationEvent]
    metrics: dict[str, Any]
    series: LocomotionSeries
    polygons: list[SupportPolygon]
    params: LocomotionParams
    workspace: Workspace | None = None
    summary: dict[str, dict[str, Any]] = field(default_factory=dict)
    landing_errors_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # horizontal distance of each front node to its planned foot when it touched down
    # (height and xy error below landing_tolerance_m), before the contact snap

    def row(self) -> dict[str, Any]:
        """Flat ``locomotion_*`` fields for one row of a results table (batch runner)."""
        m = self.metrics
        return {
            "locomotion_feasible": bool(self.feasible),
            "locomotion_time_s": m["locomotion_time_s"],
            "locomotion_landings": m["landings"],
            "locomotion_violations": ";".join(
                f"{k}:{v}" for k, v in self.violations.items() if v),
            "locomotion_member_travel_m": m["member_travel_m"],
            "locomotion_longest_member_m": m["longest_member_m"],
            "locomotion_shortest_member_m": m["shortest_member_m"],
            "locomotion_min_node_angle_deg": m["min_node_angle_deg"],
            "locomotion_min_stability_margin_m": m["min_stability_margin_m"],
            "locomotion_min_obstacle_clearance_m": m["min_obstacle_clearance_m"],
            "locomotion_sim_time_s": m.get("simulation_time_s"),
        }

    def report(self) -> dict[str, Any]:
        """JSON-ready report (docs/formats.md §3 plus metrics and a per-constraint summary)."""
        out: dict[str, Any] = {
            "feasible": bool(self.feasible),
            "violations": {k: int(v) for k, v in self.violations.items()},
            "violation_events": [e.to_dict() for e in self.events],
        }
        out.update({k: _num(v) if isinstance(v, float) else v for k, v in self.metrics.items()})
        out["violation_summary"] = self.summary
        out["parameters"] = self.params.to_dict()
        return out


# ---------------------------------------------------------------------------- evaluation
def evaluate(traj: Trajectory, params: LocomotionParams, polygons: list[SupportPolygon],
             workspace: Workspace | None = None, record_every: int = 1) -> LocomotionResult:
    """Check every instant of ``traj``; build the result (series thinned by record_every)."""
    p = params
    count = len(traj.time_s)
    poses = traj.poses
    min_angle = np.empty(count)
    min_angle_at = np.empty(count, dtype=int)
    max_face = np.empty(count)
    max_face_at = np.empty(count, dtype=int)
    manip = np.empty(count)
    min_dist = np.empty(count)
    min_dist_at = np.empty(count, dtype=int)
    compiled = instant_metrics(poses, traj.manipulability)
    if compiled is not None:    # the same extremes and lengths from one compiled loop
        (min_angle[:], min_angle_at[:], max_face[:], max_face_at[:], manip[:], min_dist[:],
         min_dist_at[:], lengths) = compiled
    else:
        lengths = member_lengths(poses)
    for lo in range(0, count if compiled is None else 0, _CHUNK):
        sl = slice(lo, lo + _CHUNK)
        angles = node_angles_deg(poses[sl])
        min_angle_at[sl] = angles.argmin(axis=1)
        min_angle[sl] = np.take_along_axis(angles, min_angle_at[sl, None], 1)[:, 0]
        faces = angles[:, _FACE_IDX]
        at = faces.argmax(axis=1)
        max_face_at[sl] = _FACE_IDX[at]
        max_face[sl] = np.take_along_axis(faces, at[:, None], 1)[:, 0]
        manip[sl] = manipulability(poses[sl])
        dist = member_distances(poses[sl])
        min_dist_at[sl] = dist.argmin(axis=1)
        min_dist[sl] = np.take_along_axis(dist, min_dist_at[sl, None], 1)[:, 0]
    com = np.einsum("i,tic->tc", traj.weights, poses[..., :2])
    margin = _stability(com, poses, traj.ground)
    clearance, clearance_at = _clearance(traj, workspace)
    # member speed between consecutive instants, attributed to the later one
    speed = np.zeros(count)
    speed_at = np.zeros(count, dtype=int)
    if count > 1:
        rates = np.abs(np.diff(lengths, axis=0)) / np.diff(traj.time_s)[:, None]
        speed_at[1:] = rates.argmax(axis=1)
        speed[1:] = rates[np.arange(count - 1), speed_at[1:]]
    depth = np.where(traj.ground, np.inf, poses[..., 2])
    low_node = depth.argmin(axis=1)
    low_z = depth[np.arange(count), low_node]

    l_ref = traj.support_length_m
    lmin, lmax = p.min_member_length_m, p.max_member_length_m
    excess = np.maximum(lmin - lengths, lengths - lmax)
    worst_member = excess.argmax(axis=1)
    worst_length = lengths[np.arange(count), worst_member]
    masks: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, Any]] = {}
    # constraint -> (violated mask, value, limit, where(index) callable)
    masks["member_length"] = (
        excess[np.arange(count), worst_member] > 0, worst_length,
        np.where(worst_length < lmin, lmin, lmax),
        lambda i: f"member {member_label(worst_member[i])}")
    masks["member_speed"] = (
        speed > p.max_member_speed_m_s * (1 + 1e-9), speed,
        np.full(count, p.max_member_speed_m_s),
        lambda i: f"member {member_label(speed_at[i])}")
    masks["node_angle"] = (
        min_angle < p.min_node_angle_deg, min_angle, np.full(count, p.min_node_angle_deg),
        lambda i: _angle_where(min_angle_at[i]))
    masks["face_angle"] = (
        max_face > p.max_face_angle_deg, max_face, np.full(count, p.max_face_angle_deg),
        lambda i: _angle_where(max_face_at[i]))
    masks["manipulability"] = (
        manip < p.min_manipulability, manip, np.full(count, p.min_manipulability),
        lambda i: "truss")
    dist_limit = p.min_member_distance_ratio * l_ref
    masks["member_distance"] = (
        min_dist < dist_limit, min_dist, dist_limit, lambda i: _pair_where(min_dist_at[i]))
    stab_limit = p.stability_margin_ratio * l_ref
    masks["stability"] = (
        margin < stab_limit, margin, stab_limit,
        lambda i: "nodes " + ",".join(str(n + 1) for n in np.nonzero(traj.ground[i])[0]))
    masks["obstacle"] = (
        clearance <= p.min_obstacle_clearance_m, clearance,
        np.full(count, p.min_obstacle_clearance_m),
        lambda i: f"member {member_label(clearance_at[i])}")
    masks["ground"] = (
        low_z < -p.ground_tolerance_m, low_z, np.full(count, -p.ground_tolerance_m),
        lambda i: f"node {low_node[i] + 1}")

    violations = {name: 0 for name in CONSTRAINTS}
    summary: dict[str, dict[str, Any]] = {}
    candidates: list[ViolationEvent] = []
    any_violation = np.zeros(count, dtype=bool)
    for name, (mask, value, limit, where) in masks.items():
        idx = np.nonzero(mask)[0]
        violations[name] = int(len(idx))
        any_violation |= mask
        if len(idx) == 0:
            continue
        worst = idx[np.argmax(np.abs(value[idx] - limit[idx]))]
        summary[name] = {"count": int(len(idx)), "first_time_s": float(traj.time_s[idx[0]]),
                         "first_step": int(traj.step[idx[0]]),
                         "worst_value": _num(float(value[worst])),
                         "limit": _num(float(limit[worst])), "worst_where": where(worst),
                         "steps": int(len(np.unique(traj.step[idx])))}
        for i in idx[:p.max_violation_events]:
            candidates.append(ViolationEvent(name, int(traj.step[i]), PHASES[traj.phase[i]],
                                             float(traj.time_s[i]), float(value[i]),
                                             float(limit[i]), where(i)))
    for step, phase, time, steps in traj.stalls:
        violations["stall"] += 1
        candidates.append(ViolationEvent("stall", step, PHASES[phase], time, float(steps),
                                         float(p.max_phase_steps), PHASES[phase]))
    if traj.stalls:
        step, phase, time, steps = traj.stalls[0]
        summary["stall"] = {"count": len(traj.stalls), "first_time_s": float(time),
                            "first_step": int(step), "worst_value": float(steps),
                            "limit": float(p.max_phase_steps), "worst_where": PHASES[phase],
                            "steps": len({s[0] for s in traj.stalls})}
    candidates.sort(key=lambda e: (e.time_s, CONSTRAINTS.index(e.constraint)))
    events = candidates[:p.max_violation_events]
    feasible = not any(violations.values())

    travel = float(np.abs(np.diff(lengths, axis=0)).sum()) if count > 1 else 0.0
    finite_clear = clearance[np.isfinite(clearance)]
    metrics: dict[str, Any] = {
        "locomotion_time_s": float(traj.time_s[-1]),
        "member_travel_m": travel,
        "longest_member_m": float(lengths.max()),
        "shortest_member_m": float(lengths.min()),
        "landings": int(traj.landings),
        "steps_simulated": len(polygons) if count > 0 else 0,
        "time_steps": int(count - 1),
        "min_node_angle_deg": float(min_angle.min()),
        "max_face_angle_deg": float(max_face.max()),
        "min_manipulability": float(manip.min()),
        "min_member_distance_m": float(min_dist.min()),
        "min_member_distance_ratio": float((min_dist / l_ref).min()),
        "min_stability_margin_m": float(margin.min()),
        "min_stability_margin_ratio": float((margin / l_ref).min()),
        "min_obstacle_clearance_m": float(finite_clear.min()) if len(finite_clear) else None,
        "max_member_speed_m_s": float(speed.max()),
        "max_landing_error_m": (float(traj.landing_errors_m.max())
                                if len(traj.landing_errors_m) else 0.0),
        "qp_active_set_iterations": int(traj.qp_iterations),
        "gait": p.gait,
        "infeasible_steps": list(traj.infeasible_steps),
        **{k: int(v) for k, v in traj.gait_stats.items()},
    }

    keep = np.arange(0, count, max(int(record_every), 1))
    if keep[-1] != count - 1:
        keep = np.append(keep, count - 1)
    series = LocomotionSeries(
        time_s=traj.time_s[keep], phase=traj.phase[keep], step=traj.step[keep],
        poses=poses[keep], ground=traj.ground[keep], com_xy=com[keep],
        member_lengths_m=lengths[keep], min_node_angle_deg=min_angle[keep],
        max_face_angle_deg=max_face[keep], manipulability=manip[keep],
        min_member_distance_m=min_dist[keep], stability_margin_m=margin[keep],
        obstacle_clearance_m=clearance[keep], nominal_length_m=traj.target_length_m[keep],
        support_length_m=l_ref[keep], violated=any_violation[keep])
    return LocomotionResult(feasible=feasible, violations=violations, events=events,
                            metrics=metrics, series=series, polygons=list(polygons),
                            params=p, workspace=workspace, summary=summary,
                            landing_errors_m=np.asarray(traj.landing_errors_m, dtype=float))


def check_poses(poses: np.ndarray, *, support_length_m: float,
                ground: tuple[int, ...] = (0, 1, 2), params: LocomotionParams | None = None,
                workspace: Workspace | None = None, dt: float = 1.0) -> LocomotionResult:
    """Check hand-built poses (T, 6, 3), ``dt`` apart, standing on the ``ground`` nodes.

    The same checks as a simulation (speed between consecutive poses); for tests and for
    inspecting a single configuration.
    """

    p = params or LocomotionParams()
    poses = np.asarray(poses, dtype=float).reshape(-1, 6, 3)
    count = len(poses)
    mask = np.zeros((count, 6), dtype=bool)
    mask[:, list(ground)] = True
    weights = node_weights(p.mass_model, np.array(p.node_masses_kg),
                           np.array(p.member_masses_kg))
    traj = Trajectory(time_s=dt * np.arange(count, dtype=float), poses=poses,
                      phase=np.full(count, MOVING, dtype=np.int8),
                      step=np.zeros(count, dtype=np.int32), ground=mask,
                      support_length_m=np.full(count, float(support_length_m)),
                      target_length_m=np.full(count, float(support_length_m)),
                      weights=weights, landings=0, landing_errors_m=np.zeros(0))
    feet = poses[0, list(ground)[:3], :2]
    polygon = SupportPolygon(feet, float(support_length_m))
    return evaluate(traj, p, [polygon], workspace)


def _stability(com: np.ndarray, poses: np.ndarray, ground: np.ndarray) -> np.ndarray:
    """Margin of x_C inside the convex hull of the contacts at each instant (-inf with
    fewer than three contacts)."""
    compiled = ground_margin(com, poses, ground)        # the same floats, or None
    if compiled is not None:
        return compiled
    margin = np.full(len(com), -np.inf)
    contacts = ground.sum(axis=1)
    for k in np.unique(contacts):
        if k < 3:
            continue
        rows = np.nonzero(contacts == k)[0]
        order = np.argsort(~ground[rows], axis=1, kind="stable")[:, :k]
        support = np.take_along_axis(poses[rows, :, :2], order[:, :, None], axis=1)
        margin[rows] = support_margin(com[rows], support)
    return margin


def _clearance(traj: Trajectory, workspace: Workspace | None) -> tuple[np.ndarray, np.ndarray]:
    count = len(traj.time_s)
    clearance = np.full(count, np.inf)
    at = np.zeros(count, dtype=int)
    if workspace is None or not workspace.obstacles:
        return clearance, at
    # the horizon of an instant is the largest L̂ of its move (step and phase); moves are
    # measured in blocks of up to _CLEARANCE_BLOCK instants (one numpy pass each, not one
    # per move): with the block's largest horizon, then each instant cut at its own. The
    # obstacles the block adds lie beyond that horizon of the move's instants, so the
    # clearance is the same (the member index is meaningful only where it is finite)
    key = traj.step.astype(np.int64) * 8 + traj.phase
    cuts = np.nonzero(np.diff(key))[0] + 1
    starts, ends = np.r_[0, cuts], np.r_[cuts, count]
    horizon = np.empty(count)
    for lo, hi in zip(starts, ends, strict=True):
        horizon[lo:hi] = traj.support_length_m[lo:hi].max()
    boxes = obstacle_boxes(workspace)
    rings = obstacle_rings(workspace)
    block_lo = np.r_[0, ends[:-1][np.diff(starts // _CLEARANCE_BLOCK) > 0]].astype(np.int64)
    block_hi = np.r_[block_lo[1:], count].astype(np.int64)
    compiled = _compiled_clearance(traj.poses, workspace, block_lo, block_hi, horizon,
                                   boxes, rings)
    if compiled is not None:
        clearance, at = compiled
        return np.where(clearance > horizon, np.inf, clearance), at
    for lo, hi in zip(block_lo, block_hi, strict=True):
        block = slice(int(lo), int(hi))
        value, at[block] = obstacle_clearance(traj.poses[block], workspace,
                                              horizon=float(horizon[block].max()),
                                              boxes=boxes, rings=rings)
        clearance[block] = np.where(value > horizon[block], np.inf, value)
    return clearance, at


def _compiled_clearance(poses, workspace, block_lo, block_hi, horizon, boxes, rings):
    """_clearance's blocks measured in one compiled call (check_kernels.roll_clearance,
    the same floats as obstacle_clearance per block), or None where the numpy code is in
    use or an obstacle is neither a circle nor a polygon the compiled loop measures."""
    is_circle = np.array([isinstance(o, Circle) for o in workspace.obstacles], dtype=bool)
    ring, ring_lo, measured = rings
    if not (is_circle | measured).all():
        return None
    centres = np.array([o.center if c else (0.0, 0.0)
                        for o, c in zip(workspace.obstacles, is_circle, strict=True)],
                       dtype=float).reshape(-1, 2)
    radii = np.array([o.radius_m if c else 0.0
                      for o, c in zip(workspace.obstacles, is_circle, strict=True)])
    block_horizon = np.array([horizon[lo:hi].max() for lo, hi in
                              zip(block_lo, block_hi, strict=True)])
    return roll_clearance(poses, MEMBERS, block_lo, block_hi, block_horizon, boxes,
                          is_circle, centres, radii, ring, ring_lo)


#: instants measured together by _clearance (whole moves, so up to one move more)
_CLEARANCE_BLOCK = 64


def _angle_where(index: int) -> str:
    node, a, b = ANGLE_TRIPLES[index]
    return f"node {node + 1}: members {node + 1}-{a + 1}, {node + 1}-{b + 1}"


def _pair_where(index: int) -> str:
    ka, kb = NONADJACENT_PAIRS[index]
    return f"members {member_label(ka)} / {member_label(kb)}"


def _num(value: Any) -> Any:
    """JSON-safe float: None for inf/NaN, else rounded to 9 significant digits."""
    if value is None:
        return None
    value = float(value)
    if not math.isfinite(value):
        return None
    return float(f"{value:.9g}")


__all__ = ["CONSTRAINTS", "LocomotionResult", "LocomotionSeries", "ViolationEvent", "check_poses",
           "evaluate"]
