"""The first gait, ``gait: shape_pull``: it pulls every member toward L̂ and only records
the limits it breaks (kept to compare against the default keyframe gait of :mod:`.gait`).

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

import numpy as np

from prtv_bench.errors import SimulationError
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.qp import equality_pinv, solve_step
from prtv_bench.locomotion.steps import _node_weights, step_labels
from prtv_bench.locomotion.trajectory import (
    LANDING,
    LIFT,
    MOVING,
    PHASES,
    START,
    TRANSFER,
    Trajectory,
)
from prtv_bench.locomotion.truss import MEMBERS, N_NODES, pose_on_triangle
from prtv_bench.plan import SupportPolygon

log = logging.getLogger(__name__)

_MA = MEMBERS[:, 0]
_MB = MEMBERS[:, 1]
_TOP_SHARE = 0.5  # mass share of the three free top nodes of the moving phase (equal masses)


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
