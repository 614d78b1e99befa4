"""Quasi-static non-impact rolling of the octahedron along a support-polygon plan.

:func:`roll` dispatches on ``LocomotionParams.gait``: the default ``keyframe`` gait of
:mod:`.gait` (explicit poses under every limit), or the first gait kept here as
``shape_pull`` (:func:`roll_shape_pull`), described below. It pulls every member toward L̂
and checks the limits afterwards; on the planner's polygons at L̂ = 2.5 m it stretches the
roll-over members to 1.5-1.8·L̂, so it is kept only to compare against.

Shape-pull gait. One support-polygon step k (from polygon k to k+1 over their shared edge
(a, b); r is the third foot of polygon k, f = antipode(r) the front node,
t₁ = antipode(a), t₂ = antipode(b)) runs four phases. At each time step dt the free-node
displacement solves the small constrained least-squares problem of :mod:`.qp` (ground
nodes are not variables):

1. **moving** (ground a, b, r; free f, t₁, t₂): x_C follows its reference path from where it
   is, through the centroid c_k, toward the midpoint of (a, b), and stops where its distance
   to that edge is ``switch_margin_ratio``·L̂_k (the last increment is shortened to stop there
   exactly). Δx_des = −gain·Rᵀ(L − L̂_{k+1}) pulls every member toward the *next* polygon's
   nominal length, so size changes happen here (docs/locomotion.md).
2. **landing** (x_C and the ground held): the front node follows an arc about the axis
   (a, b) to its planned foot. Choice: the node's cylindrical coordinates about that axis
   (axial position, radius, angle from the ground on the far side) are interpolated linearly
   from where it is to the foot, so it swings down like a rolling rigid body (members f-a and
   f-b change monotonically to their final lengths, and the node cannot dip below the ground:
   the angle stays in [0, π]). Landed when height and xy error are both below
   ``landing_tolerance_m``; the xy residual is reported as the landing error (the planned
   foot is a ground point) and then snapped, so that the truss stands exactly on the foot.
3. **transfer** (four contacts a, b, r, f; free t₁, t₂): x_C moves straight toward the new
   centroid c_{k+1} until it is ``transfer_margin_ratio``·L̂_{k+1} inside the new triangle.
4. **lift** (ground a, b, f; free r, t₁, t₂): the rear node lifts along the mirror arc about
   (a, b) to a top-node position of polygon k+1 (above the point reflection of the new foot
   through c_{k+1}, at the regular octahedron's height √6/3·L̂_{k+1}), and x_C moves on
   straight to c_{k+1} in step with it. Choice: holding x_C here (it is already stable with the
   margin) would force t₁, t₂ back by ~0.3·L̂ to balance the rising rear node; letting it
   continue into the new triangle only raises the margin and leaves a near-regular truss.

After the last step a final moving phase brings x_C to the last polygon's centroid.

Choices and their reasons:

- **Time step** dt = ``time_step_ratio``·min(L̂_k, L̂_{k+1})/v_max (1 s at 1.25 m, 0.16 s at
  0.2 m): at the speed bound no member changes by more than 4 % of L̂ per step whatever the
  robot's size, so a 0.2 m PRT truss and a 2.5 m PRT-V truss are resolved alike, and the cost
  per polygon (≈ 80 time steps) does not depend on L̂.
- **Speeds**: x_C nominally at 0.025 m/s, landing/lifting nodes at 0.04 m/s (half and 80 % of
  v_max). Moving x_C by Δ moves the three top nodes by about 2Δ, so this keeps the speed bound
  mostly inactive and the QP in its closed-form branch; in the transfer only two nodes are
  free, so x_C's nominal speed is scaled by their mass share (2/3 with equal masses) to keep
  the free nodes at the same speed. Where the bound is active the QP shortens the increment
  (time scaling) instead of breaking it.
- **Size during the roll-over**: landing, transfer and lift pull the members toward
  max(L̂_k, L̂_{k+1}). The truss then spans both polygons (rear foot on k, front foot on k+1),
  so it shrinks only in the moving phases, standing on one polygon; growing still starts in
  the moving phase before the larger polygon. Pulling toward the smaller L̂_{k+1} during a
  shrinking roll-over leaves a small top face far from the rear foot: the rear node's angle
  drops about 3° lower (21.9° instead of 24.8° for 0.8 shrink steps).
- **Top-node heights during size changes** are not prescribed: with the ground triangle fixed
  the nine other member lengths determine the pose (the octahedron is isostatic), so heights
  follow from pulling the members toward L̂; only the lift target uses √6/3·L̂_{k+1}.
- Constraints are not enforced by the motion (apart from the member speed): they are checked
  at every instant by :mod:`.checks`, and a violated one is recorded, not avoided.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from prtv_bench.errors import PlanFileError, SimulationError
from prtv_bench.locomotion.checks import LocomotionResult, evaluate
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.qp import equality_pinv, solve_step
from prtv_bench.locomotion.trajectory import (
    LANDING,
    LIFT,
    MOVING,
    PHASES,
    START,
    TRANSFER,
    Trajectory,
)
from prtv_bench.locomotion.truss import (
    ANTIPODE,
    MEMBERS,
    N_NODES,
    node_weights,
    pose_on_triangle,
)
from prtv_bench.plan import Plan, SupportPolygon
from prtv_bench.workspace.model import Workspace

log = logging.getLogger(__name__)

_MA = MEMBERS[:, 0]
_MB = MEMBERS[:, 1]
_TOP_SHARE = 0.5  # mass share of the three free top nodes of the moving phase (equal masses)


@dataclass
class StepLabels:
    """Node labels of one support-polygon step (0-based node numbers)."""

    a: int
    b: int
    rear: int
    front: int
    new_foot: np.ndarray  # planned (x, y) of the front node


def step_labels(polygons: list[SupportPolygon]) -> tuple[np.ndarray, list[StepLabels]]:
    """Node labelling from the shared feet: (nodes of polygon 0's feet, labels per step).

    Polygon 0's feet carry nodes 1, 2, 3 (0, 1, 2 here). Rolling over the shared edge (a, b)
    brings down antipode(rear) onto the new foot. Raises :class:`PlanFileError` when two
    consecutive polygons do not share exactly two feet.
    """
    nodes = np.array([0, 1, 2])
    labels = []
    for k in range(len(polygons) - 1):
        old = np.asarray(polygons[k].feet, dtype=float)
        new = np.asarray(polygons[k + 1].feet, dtype=float)
        match = _shared_feet(old, new)
        if match is None:
            raise PlanFileError("does not share exactly two feet with the previous polygon",
                                field=f"polygons[{k + 1}]")
        (i1, j1), (i2, j2) = match
        rear_i = 3 - i1 - i2
        new_j = 3 - j1 - j2
        a, b, rear = int(nodes[i1]), int(nodes[i2]), int(nodes[rear_i])
        front = int(ANTIPODE[rear])
        nxt = np.empty(3, dtype=int)
        nxt[j1], nxt[j2], nxt[new_j] = a, b, front
        side_rear = _side(old[i1], old[i2], old[rear_i])
        side_new = _side(old[i1], old[i2], new[new_j])
        if side_rear * side_new >= 0:
            log.warning("polygons[%d]: the new foot is not beyond the shared edge", k + 1)
        labels.append(StepLabels(a, b, rear, front, new[new_j].copy()))
        nodes = nxt
    return np.array([0, 1, 2]), labels


def _shared_feet(old: np.ndarray, new: np.ndarray) -> list[tuple[int, int]] | None:
    for tol in (0.0, 1e-9 * max(1.0, float(np.abs(old).max()))):
        d = np.abs(old[:, None, :] - new[None, :, :]).max(axis=2)
        pairs = [(int(i), int(j)) for i, j in zip(*np.nonzero(d <= tol), strict=True)]
        if len(pairs) == 2 and len({i for i, _ in pairs}) == 2 and len({j for _, j in pairs}) == 2:
            return pairs
    return None


def _side(p: np.ndarray, q: np.ndarray, x: np.ndarray) -> float:
    return float((q[0] - p[0]) * (x[1] - p[1]) - (q[1] - p[1]) * (x[0] - p[0]))


class _Arc:
    """Cylindrical interpolation about the ground axis (a, b), angle from the far side."""

    def __init__(self, start: np.ndarray, end: np.ndarray, a: np.ndarray, b: np.ndarray,
                 far: np.ndarray):
        u = np.array([b[0] - a[0], b[1] - a[1], 0.0])
        u /= np.linalg.norm(u)
        n = np.array([-u[1], u[0], 0.0])
        if (far[0] - a[0]) * n[0] + (far[1] - a[1]) * n[1] < 0:
            n = -n
        self.origin = np.array([a[0], a[1], 0.0])
        self.u, self.n = u, n
        self.t0, self.r0, self.f0 = self._cyl(start)
        self.t1, self.r1, self.f1 = self._cyl(end)
        radius = 0.5 * (self.r0 + self.r1)
        self.length = math.sqrt((radius * (self.f1 - self.f0)) ** 2 + (self.r1 - self.r0) ** 2
                                + (self.t1 - self.t0) ** 2)

    def _cyl(self, p: np.ndarray) -> tuple[float, float, float]:
        w = p - self.origin
        t = float(w @ self.u)
        x = float(w @ self.n)
        y = max(float(w[2]), 0.0)
        return t, math.hypot(x, y), math.atan2(y, x)

    def point(self, lam: float) -> np.ndarray:
        t = self.t0 + lam * (self.t1 - self.t0)
        r = self.r0 + lam * (self.r1 - self.r0)
        f = self.f0 + lam * (self.f1 - self.f0)
        return (self.origin + t * self.u
                + r * (math.cos(f) * self.n + math.sin(f) * np.array([0.0, 0.0, 1.0])))


class _Roller:
    """The simulation state and its recorder."""

    def __init__(self, params: LocomotionParams, pose: np.ndarray, weights: np.ndarray):
        self.p = params
        self.pose = pose
        self.weights = weights
        self.time = 0.0
        self.qp_iterations = 0
        self._times: list[float] = []
        self._poses: list[np.ndarray] = []
        self._phase: list[int] = []
        self._step: list[int] = []
        self._ground: list[np.ndarray] = []
        self._support: list[float] = []
        self._target: list[float] = []
        self.stalls: list[tuple[int, int, float, int]] = []
        self.landing_errors: list[float] = []
        # per-phase context set by _begin
        self.phase = START
        self.step_index = 0
        self.ground_mask = np.zeros(N_NODES, dtype=bool)
        self.l_support = 1.0
        self.l_target = 1.0
        self.dt = 1.0

    # ------------------------------------------------------------------ bookkeeping
    def record(self) -> None:
        self._times.append(self.time)
        self._poses.append(self.pose.copy())
        self._phase.append(self.phase)
        self._step.append(self.step_index)
        self._ground.append(self.ground_mask.copy())
        self._support.append(self.l_support)
        self._target.append(self.l_target)

    def begin(self, phase: int, ground: list[int], l_support: float,
              l_target: float, dt: float, node: int | None = None) -> None:
        """Start a phase: contacts, reference lengths, dt and (landing, lift) the node
        whose displacement is prescribed. Precomputes what is constant in the phase."""
        self.phase = phase
        self.ground_mask = np.zeros(N_NODES, dtype=bool)
        self.ground_mask[ground] = True
        self.l_support = l_support
        self.l_target = l_target
        self.dt = dt
        free = np.nonzero(~self.ground_mask)[0]
        self.free = free
        slot = np.full(N_NODES, -1)
        slot[free] = np.arange(len(free))
        rows = np.nonzero(~(self.ground_mask[_MA] & self.ground_mask[_MB]))[0]
        self.rows = rows
        n = 3 * len(free)
        self.n_vars = n
        # where ±u_k goes in the free-node columns of R (rows with a free end only)
        sa, sb = slot[_MA[rows]], slot[_MB[rows]]
        self._ra = np.nonzero(sa >= 0)[0]
        self._ca = 3 * sa[self._ra][:, None] + np.arange(3)
        self._rb = np.nonzero(sb >= 0)[0]
        self._cb = 3 * sb[self._rb][:, None] + np.arange(3)
        e_rows = np.zeros((2, n))
        e_rows[0, 0::3] = self.weights[free]
        e_rows[1, 1::3] = self.weights[free]
        self.node = node
        if node is not None:
            e_node = np.zeros((3, n))
            e_node[:, 3 * slot[node]:3 * slot[node] + 3] = np.eye(3)
            e_rows = np.vstack([e_rows, e_node])
        self.e_rows = e_rows
        self.e_pinv = equality_pinv(e_rows)
        p = self.p
        self.beta = p.speed_safety * p.max_member_speed_m_s * dt
        self.limit = p.max_member_speed_m_s * dt

    def com(self) -> np.ndarray:
        return self.weights @ self.pose[:, :2]

    def stall(self, steps: int) -> None:
        self.stalls.append((self.step_index, self.phase, self.time, steps))
        log.info("step %d: %s phase did not finish in %d time steps", self.step_index,
                 PHASES[self.phase], steps)

    # ------------------------------------------------------------------ one time step
    def advance(self, com_increment: np.ndarray | None = None,
                node_increment: np.ndarray | None = None) -> float:
        """One time step: solve the QP, move the free nodes, record; return s ∈ [0, 1]."""
        p = self.p
        pose = self.pose
        vec = pose[_MB] - pose[_MA]
        lengths = np.sqrt(np.einsum("ij,ij->i", vec, vec))
        unit = vec[self.rows] / lengths[self.rows, None]
        c_rows = np.zeros((len(self.rows), self.n_vars))
        c_rows[self._ra[:, None], self._ca] = -unit[self._ra]
        c_rows[self._rb[:, None], self._cb] = unit[self._rb]
        beta = self.beta
        # shape pull: each member's error pushes its two end nodes apart / together
        z_des = -p.shape_gain * (c_rows.T @ (lengths[self.rows] - self.l_target))
        pull = np.abs(c_rows @ z_des).max()
        cap = p.shape_speed_fraction * beta
        if pull > cap:
            z_des *= cap / pull
        d = np.zeros(2) if com_increment is None else com_increment
        if self.node is not None:
            d = np.concatenate([d, node_increment])
        z, s, iterations = solve_step(z_des, c_rows, beta, self.e_rows, d, self.e_pinv)
        self.qp_iterations += iterations
        free = self.free
        moved = z.reshape(len(free), 3)
        new = pose.copy()
        new[free] += moved
        # the bound holds for the linearised rates; guard the true (second-order) change
        limit = self.limit
        for _ in range(8):
            vec = new[_MB] - new[_MA]
            change = np.abs(np.sqrt(np.einsum("ij,ij->i", vec, vec)) - lengths).max()
            if change <= limit:
                break
            shrink = 0.98 * limit / change
            s *= shrink
            moved *= shrink
            new = pose.copy()
            new[free] += moved
        if not np.isfinite(new).all():
            raise SimulationError(f"non-finite pose in step {self.step_index} "
                                  f"({PHASES[self.phase]} phase)")
        self.pose = new
        self.time += self.dt
        self.record()
        return s

    # ------------------------------------------------------------------ phases
    def follow(self, waypoints: list[np.ndarray], done=None) -> None:
        """Move x_C along ``waypoints`` (until ``done(com)`` or the last one is reached)."""
        # x_C's nominal speed is com_speed with the three top nodes free (moving phase);
        # with fewer free nodes (transfer) it is scaled by their share of the mass, so that
        # the free nodes move at the same nominal speed (x_C moves by their weight share)
        share = float(self.weights[self.free].sum()) / _TOP_SHARE
        speed_step = self.p.com_speed_m_s * self.dt * min(share, 1.0)
        scale = max(self.l_support, 1e-3)
        pending = [np.asarray(w, dtype=float) for w in waypoints]
        steps = 0
        while pending:
            com = self.com()
            if done is not None and done(com):
                return
            gap = pending[0] - com
            dist = float(np.hypot(gap[0], gap[1]))
            if dist <= 1e-9 * scale:
                pending.pop(0)
                continue
            if steps >= self.p.max_phase_steps:
                self.stall(steps)
                return
            increment = gap if dist <= speed_step else gap * (speed_step / dist)
            self.advance(com_increment=increment)
            steps += 1

    def swing(self, node: int, end: np.ndarray, a: np.ndarray, b: np.ndarray,
              far: np.ndarray, tolerance: float | None,
              com_end: np.ndarray | None = None) -> float:
        """Move ``node`` along the arc about (a, b) to ``end``.

        x_C is held, or, with ``com_end``, moved straight to it in step with the node (x_C
        reaches ``com_end`` when the node reaches ``end``). Returns the node's horizontal
        distance to ``end`` when the phase ends (before any snap): for a landing, the error
        to the planned foot, a ground point (the height is below the tolerance by then).
        """
        arc = _Arc(self.pose[node].copy(), end, a, b, far)
        com_start = self.com()
        tol = self.p.landing_tolerance_m if tolerance is None else tolerance
        lam = 0.0
        steps = 0
        while True:
            pos = self.pose[node]
            err = end - pos
            if math.hypot(err[0], err[1]) < tol and abs(err[2]) < tol:
                break
            if steps >= self.p.max_phase_steps:
                self.stall(steps)
                break
            dl = 1.0 if arc.length <= 0 else self.p.node_speed_m_s * self.dt / arc.length
            ahead = min(lam + dl, 1.0)
            target = end if ahead >= 1.0 else arc.point(ahead)
            if com_end is None:
                com_increment = np.zeros(2)
            else:
                com_increment = com_start + ahead * (com_end - com_start) - self.com()
            s = self.advance(com_increment=com_increment, node_increment=target - pos)
            lam = min(1.0, lam + s * dl)
            steps += 1
        err = end - self.pose[node]
        return float(math.hypot(err[0], err[1]))


def initial_pose(polygon: SupportPolygon) -> np.ndarray:
    """The regular octahedron of size L̂₀ standing on the first polygon (nodes 1-3 down)."""
    return pose_on_triangle(polygon.feet, polygon.nominal_length_m)


def roll(polygons: list[SupportPolygon], params: LocomotionParams) -> Trajectory:
    """Simulate the rolling along ``polygons`` with the gait ``params.gait``."""
    if params.gait == "shape_pull":
        return roll_shape_pull(polygons, params)
    return roll_keyframes(polygons, params)


def _node_weights(polygons: list[SupportPolygon], params: LocomotionParams) -> np.ndarray:
    """The x_C weights of ``params``' mass model; refuses a plan without polygons."""
    if not polygons:
        raise PlanFileError("the plan holds no support polygons to simulate", field="polygons")
    return node_weights(params.mass_model, np.array(params.node_masses_kg),
                        np.array(params.member_masses_kg))


def roll_keyframes(polygons: list[SupportPolygon], params: LocomotionParams) -> Trajectory:
    """The keyframe gait of :mod:`.gait`, paced so the fastest member runs at
    ``pace_fraction``·v_max between any two instants."""
    from prtv_bench.locomotion.gait import KeyframeGait

    p = params
    weights = _node_weights(polygons, p)
    nodes0, labels = step_labels(polygons)
    out = KeyframeGait(list(polygons), p, weights, labels).run(nodes0)
    retried = _retry_deeper(out, polygons, p, weights, labels, nodes0)
    if retried is not None:
        out = retried
    poses = np.array(out.poses)
    if not np.isfinite(poses).all():
        raise SimulationError("non-finite pose in the keyframe gait")
    vec = poses[:, MEMBERS[:, 1]] - poses[:, MEMBERS[:, 0]]
    lengths = np.sqrt(np.einsum("tij,tij->ti", vec, vec))
    change = np.abs(np.diff(lengths, axis=0)).max(axis=1) if len(poses) > 1 else np.zeros(0)
    dt = np.maximum(change / (p.pace_fraction * p.max_member_speed_m_s), 1e-9)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    if not (np.isfinite(lengths).all() and np.isfinite(times).all()):
        raise SimulationError("member lengths or times overflow (coordinates too large)")
    return Trajectory(
        time_s=times, poses=poses, phase=np.array(out.phase, dtype=np.int8),
        step=np.array(out.step, dtype=np.int32), ground=np.array(out.ground, dtype=bool),
        support_length_m=np.array(out.support), target_length_m=np.array(out.target),
        weights=weights, landings=len(labels), landing_errors_m=np.zeros(len(labels)),
        infeasible_steps=out.infeasible_steps,
        gait_stats={"keyframes_solved": out.keyframes_solved,
                    "keyframes_reused": out.keyframes_reused, "repairs": out.repairs,
                    "direct_lifts": out.direct, "arched_moves": out.arches,
                    "liftoffs_replaced": out.liftoffs_replaced,
                    "deeper_margin_roll": int(retried is not None),
                    "unguarded_keyframes": len(out.unguarded_steps)})


def _retry_deeper(out, polygons: list[SupportPolygon], p: LocomotionParams, weights,
                  labels, nodes0):
    """The roll of the whole plan at x_C margins of at least ``retry_margin_ratio``, when
    ``out`` failed at 1 to ``retry_max_steps`` steps and that roll fails at fewer; else
    None.

    Why the whole plan: the poses of a step are first guesses for the later ones, so one
    step cannot be rolled again alone without changing all that follow. Why it helps: the
    gait's poses are chosen step after step from carried-over solutions, and a step whose
    moves run into a limit under one chain of poses often rolls under another; the deeper
    margins (0.09, the earlier default) give that other chain. PRT-V on workspace 1,
    condition 3 seed 1 fails at two steps with 0.0816 and rolls with 0.09.
    """
    from prtv_bench.locomotion.gait import KeyframeGait

    failed = {item["step"] for item in out.infeasible_steps}
    deeper = max(p.touchdown_margin_ratio, p.liftoff_margin_ratio, p.retry_margin_ratio)
    if not failed or len(failed) > p.retry_max_steps or p.retry_margin_ratio <= 0:
        return None
    if deeper <= min(p.touchdown_margin_ratio, p.liftoff_margin_ratio):
        return None     # the margins are already that deep: the same roll again
    q = p.model_copy(update={"touchdown_margin_ratio": max(p.touchdown_margin_ratio, deeper),
                             "liftoff_margin_ratio": max(p.liftoff_margin_ratio, deeper)})
    again = KeyframeGait(list(polygons), q, weights, labels).run(nodes0)
    if len({item["step"] for item in again.infeasible_steps}) < len(failed):
        return again
    return None


def roll_shape_pull(polygons: list[SupportPolygon], params: LocomotionParams) -> Trajectory:
    """Simulate the shape-pull gait along ``polygons``; return every instant."""
    p = params
    weights = _node_weights(polygons, p)
    _, labels = step_labels(polygons)
    roller = _Roller(p, initial_pose(polygons[0]), weights)
    v = p.max_member_speed_m_s
    ground = [0, 1, 2]
    first = polygons[0].nominal_length_m
    roller.begin(START, ground, first, first, p.time_step_ratio * first / v)
    roller.record()
    for k, lab in enumerate(labels):
        roller.step_index = k
        old, new = polygons[k], polygons[k + 1]
        l_old, l_new = old.nominal_length_m, new.nominal_length_m
        dt = p.time_step_ratio * min(l_old, l_new) / v
        pa, pb = roller.pose[lab.a, :2].copy(), roller.pose[lab.b, :2].copy()
        centre = roller.pose[ground, :2].mean(axis=0)
        # 1. moving: through the centroid toward the edge midpoint, stop at the switch margin
        roller.begin(MOVING, ground, l_old, l_new, dt)
        mid = 0.5 * (pa + pb)
        switch = p.switch_margin_ratio * l_old
        d_centre = _line_distance(centre, pa, pb)
        t_stop = min(max(1.0 - switch / d_centre, 0.0), 1.0) if d_centre > 0 else 0.0
        stop_point = centre + t_stop * (mid - centre)
        roller.follow([centre, stop_point],
                      done=lambda c, pa=pa, pb=pb, sw=switch: _line_distance(c, pa, pb)
                      <= sw * (1 + 1e-9))
        # 2. landing: the front node swings onto its planned foot
        l_span = max(l_old, l_new)
        roller.begin(LANDING, ground, l_old, l_span, dt, node=lab.front)
        foot = np.array([lab.new_foot[0], lab.new_foot[1], 0.0])
        error = roller.swing(lab.front, foot, pa, pb, far=lab.new_foot, tolerance=None)
        roller.landing_errors.append(error)
        roller.pose[lab.front] = foot  # contact: stand exactly on the planned foot
        if roller._poses:
            roller._poses[-1] = roller.pose.copy()
        # 3. transfer: four contacts, x_C into the new triangle
        four = [lab.a, lab.b, lab.rear, lab.front]
        roller.begin(TRANSFER, four, l_new, l_span, dt)
        roller._ground[-1] = roller.ground_mask.copy()  # the landing instant has 4 contacts
        new_feet = np.asarray(new.feet, dtype=float)
        new_centre = new_feet.mean(axis=0)
        need = p.transfer_margin_ratio * l_new
        roller.follow([new_centre],
                      done=lambda c, tri=new_feet, need=need: _triangle_margin(c, tri) >= need)
        # 4. lift: the rear node becomes a top node of polygon k+1
        ground = [lab.a, lab.b, lab.front]
        roller.begin(LIFT, ground, l_new, l_span, dt, node=lab.rear)
        top = np.array([2 * new_centre[0] - lab.new_foot[0], 2 * new_centre[1] - lab.new_foot[1],
                        math.sqrt(6.0) / 3.0 * l_new])
        roller.swing(lab.rear, top, pa, pb, far=lab.new_foot,
                     tolerance=p.landing_tolerance_m, com_end=new_centre)
    # final: x_C to the last polygon's centroid
    last = polygons[-1]
    roller.step_index = len(labels)
    dt = p.time_step_ratio * last.nominal_length_m / v
    roller.begin(MOVING, ground, last.nominal_length_m, last.nominal_length_m, dt)
    roller.follow([np.asarray(last.feet, dtype=float).mean(axis=0)])
    return Trajectory(
        time_s=np.array(roller._times),
        poses=np.array(roller._poses),
        phase=np.array(roller._phase, dtype=np.int8),
        step=np.array(roller._step, dtype=np.int32),
        ground=np.array(roller._ground, dtype=bool),
        support_length_m=np.array(roller._support),
        target_length_m=np.array(roller._target),
        weights=weights,
        landings=len(labels),
        landing_errors_m=np.array(roller.landing_errors),
        stalls=roller.stalls,
        qp_iterations=roller.qp_iterations,
    )


def _triangle_margin(point: np.ndarray, tri: np.ndarray) -> float:
    """Signed distance of ``point`` to the boundary of triangle ``tri`` (positive inside)."""
    best = math.inf
    for i in range(3):
        a, b, c = tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]
        dx, dy = b[0] - a[0], b[1] - a[1]
        norm = math.hypot(dx, dy)
        side = dx * (c[1] - a[1]) - dy * (c[0] - a[0])
        dist = (dx * (point[1] - a[1]) - dy * (point[0] - a[0])) / norm
        best = min(best, dist if side > 0 else -dist)
    return best


def _line_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    return abs(float(d[0] * (point[1] - a[1]) - d[1] * (point[0] - a[0]))) / float(
        math.hypot(d[0], d[1]))


# ---------------------------------------------------------------------------- entry point
def simulate_plan(plan: Plan, params: LocomotionParams | None = None,
                  workspace: Workspace | None = None, record_every: int = 1) -> LocomotionResult:
    """Roll the octahedron along ``plan.polygons`` and check every instant.

    ``workspace`` defaults to the one in ``plan.workspace_spec`` (obstacle constraint).
    ``record_every`` thins the stored time series (plots, animation); the constraints are
    checked at every instant regardless, so a batch runner that only needs
    :meth:`LocomotionResult.report` or :meth:`LocomotionResult.row` can pass e.g. 50 to keep
    the result small (a 500-polygon plan has ~40 000 instants).

    Raises :class:`PlanFileError` (an InputError) for a plan that cannot be simulated (no
    polygons, consecutive polygons not sharing two feet), the loader's WorkspaceError for a
    bad ``workspace_spec`` and :class:`SimulationError` when the simulation breaks down
    numerically. An infeasible plan is not an error: see ``result.feasible``.
    """
    params = params or LocomotionParams()
    if record_every < 1:
        raise ValueError("record_every must be >= 1")
    if workspace is None:
        workspace = workspace_of(plan)
    started = time.perf_counter()
    try:
        traj = roll(list(plan.polygons), params)
        rolled = time.perf_counter()
        result = evaluate(traj, params, list(plan.polygons), workspace,
                          record_every=record_every)
    except (OverflowError, FloatingPointError, ZeroDivisionError) as err:
        raise SimulationError(f"numerical breakdown ({type(err).__name__}: {err})") from None
    done = time.perf_counter()
    result.metrics["simulation_time_s"] = done - started
    result.metrics["check_time_s"] = done - rolled
    log.info("simulated %d polygons (%d instants) in %.2f s: %s", len(plan.polygons),
             len(traj.time_s), done - started,
             "feasible" if result.feasible else
             ", ".join(f"{k} {v}" for k, v in result.violations.items() if v))
    return result


def workspace_of(plan: Plan, source: str = "plan") -> Workspace | None:
    """The Workspace of ``plan.workspace_spec`` (None when the plan has no spec).

    Built by :func:`prtv_bench.workspace.loader.workspace_from_spec`; a bad spec raises its
    WorkspaceError (an InputError) naming ``source`` and ``workspace_spec.<field>``.
    """
    from prtv_bench.workspace.loader import workspace_from_spec

    spec = plan.workspace_spec
    if not spec:
        return None
    return workspace_from_spec(spec, source=source, condition=plan.condition,
                               default_name=plan.workspace or None,
                               field_prefix="workspace_spec")
