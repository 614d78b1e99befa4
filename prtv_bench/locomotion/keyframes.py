"""Keyframe poses of the rolling gait: touchdown, lift-off and stand poses under every limit.

A keyframe is a pose of the octahedron with some nodes fixed on the ground (the contacts)
and the others free. :class:`KeyframeProblem` states what a keyframe must satisfy, as a
vector ``g(x) ≥ 0`` over the free-node coordinates ``x``:

- every member with a free end within ``[L_min, L_max]``;
- every angle at a node ≥ the node-angle limit, every face angle ≤ the face-angle limit;
- manipulability σ_min/σ_max of R ≥ its limit;
- distance between non-adjacent members ≥ ratio·L̂;
- x_C (eq. 2) inside the support polygon (a convex polygon given by half-planes) with a
  margin ``x_C margin``·L̂;
- the ground projection ("shadow") of every free node inside a convex region (the hull of
  the support triangles in use), so member shadows are inside it too (the hull is convex);
- free nodes at least ``min_height``·L̂ above the ground.

The limits are those of :class:`~prtv_bench.locomotion.params.LocomotionParams` tightened by
``keyframe_margin_fraction`` (each bound moved inward by that fraction of its value), so a
straight-line motion between two keyframes has room before any limit is reached.

:func:`solve_keyframe` first tries the initial guess it is given (a template carried over
from an earlier step of the same kind, transformed into this step's frame): when it already
satisfies every tightened bound it is taken as it is (most steps of a plan). A guess that a
small change of the step pushed just past a margin gets a few minimum-norm Gauss-Newton
steps on the constraints near their bounds (~4 evaluations of g, a solve ~25). Else the
shape objective Σ(L/L_ref − 1)² + w·‖x − x_guess‖² is minimised under ``g ≥ 0``, in units
of L̂ (poses scale with the nominal length, so one normalised problem serves every size),
by the compiled SQP of :mod:`.sqp` (else scipy's SLSQP). A solution that misses a *true*
limit (not only a margin) means the plan step itself has no admissible pose; the caller
reports it with the constraints named.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from prtv_bench.locomotion.kernels import (
    GRAM_SIGN,
    first_violation,
    hull_halfplanes,
    keyframe_values,
    limit_vector,
    move_samples,
    segments_covered,
)
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.sqp import CONVERGED, NO_FEASIBLE_STEP, keyframe_projection, keyframe_sqp
from prtv_bench.locomotion.truss import (
    ANGLE_TRIPLES,
    FACE_ANGLE_MASK,
    MEMBERS,
    N_NODES,
    NONADJACENT_PAIRS,
    segment_distances,
)

_EPS = 1e-12
#: Names of the blocks of g, in order (the constraint names of the locomotion report).
#: ``shadow`` is the gait's own guarantee (node shadows in the hull of the triangles in use,
#: which the planner keeps clear), not a robot limit: the obstacle limit itself is checked
#: exactly by the locomotion report.
BLOCKS = ("member_length", "node_angle", "face_angle", "manipulability", "member_distance",
          "stability", "shadow", "ground")


@dataclass(frozen=True)
class Limits:
    """Bounds of one keyframe problem, in metres and cosines (already tightened)."""

    min_length_m: float
    max_length_m: float
    cos_min_angle: float        # cos of the smallest allowed node angle
    cos_max_face: float         # cos of the largest allowed face angle
    min_manipulability: float
    min_member_distance_m: float
    com_margin_m: float
    min_height_m: float

    @functools.cached_property
    def vector(self) -> np.ndarray:
        """The fields as the compiled kernel takes them (:func:`.kernels.limit_vector`),
        computed once per instance (the gait keeps one Limits per L̂, margin and fraction;
        read only)."""
        return limit_vector(self)

    @classmethod
    def from_params(cls, p: LocomotionParams, scale_m: float, com_margin_ratio: float,
                    fraction: float | None = None, choices: bool = True) -> Limits:
        """The limits of ``p`` at nominal length ``scale_m``, tightened by ``fraction``
        (default ``p.keyframe_margin_fraction``; 0 gives the true limits). With
        ``choices`` false the gait's own shortest keyframe member is left out (the robot's
        limits, tightened, and the keyframe height only)."""
        m = p.keyframe_margin_fraction if fraction is None else fraction
        return cls(
            # the keyframe's shortest member is the gait's choice too (true limits: the
            # robot's own)
            min_length_m=max(p.min_member_length_m * (1 + m),
                             p.keyframe_min_member_ratio * scale_m
                             if m > 0 and choices else 0.0),
            max_length_m=p.max_member_length_m * (1 - m),
            cos_min_angle=math.cos(math.radians(p.min_node_angle_deg * (1 + m))),
            cos_max_face=math.cos(math.radians(p.max_face_angle_deg * (1 - m))),
            min_manipulability=p.min_manipulability * (1 + m),
            min_member_distance_m=p.min_member_distance_ratio * (1 + m) * scale_m,
            com_margin_m=com_margin_ratio * scale_m,
            # the keyframe height is the gait's choice, not a robot limit: the true limits
            # (fraction 0) only keep free nodes above the ground
            min_height_m=p.keyframe_min_height_ratio * scale_m if m > 0 else 0.0,
        )


def halfplanes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals N (m, 2) and offsets c (m,) of the convex hull of ``points``:
    a point p is inside when N p ≤ c (from the compiled loop where numba is in use)."""
    got = hull_halfplanes(points)
    if got is not None:
        return got
    pts = np.asarray(points, dtype=float)
    hull = convex_hull(pts)
    nxt = np.concatenate((hull[1:], hull[:1]))          # np.roll(hull, -1, axis=0)
    edge = nxt - hull
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1)  # outward for a CCW hull
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), _EPS)
    return normal, (normal * hull).sum(axis=1)


def inside_interval(p: np.ndarray, q: np.ndarray, region) -> tuple[np.ndarray, np.ndarray]:
    """The parameter interval [lo, hi] of each segment p + λ(q − p), λ ∈ [0, 1], that lies
    in the convex region N x ≤ c (lo > hi: none of it)."""
    normal, offset = region
    a = p @ normal.T                       # (S, m): n·p
    b = (q - p) @ normal.T                 # (S, m): n·(q − p)
    room = offset[None, :] - a             # n·p + λ b ≤ c  ⇔  λ b ≤ room
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = room / b
    lo = np.where(b < 0, bound, -np.inf).max(axis=1)
    hi = np.where(b > 0, bound, np.inf).min(axis=1)
    outside = ((b == 0) & (room < 0)).any(axis=1)
    lo = np.maximum(lo, 0.0)
    hi = np.minimum(hi, 1.0)
    hi = np.where(outside, -1.0, hi)
    return lo, hi


def segments_in_union(starts: np.ndarray, ends: np.ndarray, region_a, region_b,
                      eps: float = 1e-9) -> bool:
    """Whether every segment start→end lies in the union of the convex regions a and b
    (each segment's parts inside a and inside b, two intervals, cover [0, 1]); from the
    compiled loop where numba is in use."""
    got = segments_covered(starts, ends, region_a, region_b, eps)
    if got is not None:
        return got
    lo_a, hi_a = inside_interval(starts, ends, region_a)
    lo_b, hi_b = inside_interval(starts, ends, region_b)
    covered = (((lo_a <= eps) & (hi_a >= 1 - eps)) | ((lo_b <= eps) & (hi_b >= 1 - eps))
               | ((lo_a <= eps) & (lo_b <= hi_a + eps) & (hi_b >= 1 - eps) & (lo_b <= hi_b))
               | ((lo_b <= eps) & (lo_a <= hi_b + eps) & (hi_a >= 1 - eps) & (lo_a <= hi_a)))
    return bool(covered.all())


def straight_samples(p0: np.ndarray, p1: np.ndarray, res: float, max_steps: int) -> np.ndarray:
    """Instants of the straight move p0 → p1 (p0 excluded), at most ``res`` of node motion
    and of member change apart (at least 2, at most ``max_steps``); from the compiled loop
    where numba is in use (the same floats)."""
    out = move_samples(p0, p1, res, max_steps)
    if out is not None:
        return out
    d = p1 - p0
    disp = float(np.abs(d).max())
    vec = np.stack((p0, p1))
    vec = vec[:, MEMBERS[:, 1]] - vec[:, MEMBERS[:, 0]]
    lengths = np.sqrt((vec * vec).sum(axis=-1))
    change = float(np.abs(lengths[1] - lengths[0]).max())
    count = int(min(max(math.ceil(max(disp, change) / res), 2), max_steps))
    lam = np.arange(1, count + 1) * (1.0 / count)   # np.linspace(0, 1, count + 1)[1:]
    lam[-1] = 1.0
    return p0[None] + lam[:, None, None] * d[None]


def intersect_regions(h1, h2):
    """The intersection of two convex regions given as half-planes (N, c)."""
    return np.vstack([h1[0], h2[0]]), np.concatenate([h1[1], h2[1]])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of a few 2-D points."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float)})
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


@functools.lru_cache(maxsize=64)
def _free_index(free: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    """The members, angle triples, face triples and member pairs with a free end (numbers
    into MEMBERS, ANGLE_TRIPLES, NONADJACENT_PAIRS), then the kernel's arrays: members,
    triples (n, 3), face flags, member pairs (n, 2), free nodes. They depend on the free
    nodes alone, so they are computed once per set of free nodes (shared: never written).
    """
    is_free = np.zeros(N_NODES, dtype=bool)
    is_free[list(free)] = True
    members = np.nonzero(is_free[MEMBERS].any(axis=1))[0]
    triples = np.nonzero(is_free[ANGLE_TRIPLES].any(axis=1))[0]
    face_triples = triples[FACE_ANGLE_MASK[triples]]
    pairs = np.nonzero(is_free[MEMBERS[NONADJACENT_PAIRS]].any(axis=(1, 2)))[0]
    c = np.ascontiguousarray
    out = (members, triples, face_triples, pairs, c(members, dtype=np.int64),
           c(ANGLE_TRIPLES[triples], dtype=np.int64), c(FACE_ANGLE_MASK[triples]),
           c(NONADJACENT_PAIRS[pairs], dtype=np.int64).reshape(-1, 2),
           np.array(free, dtype=np.int64))
    return out


@functools.lru_cache(maxsize=256)
def _layout(free: tuple[int, ...], n_support: int, n_region: int) -> tuple[dict, int]:
    """The slices of the blocks of g (BLOCKS) and its size, for these free nodes and
    numbers of support and region half-planes (shared: never written)."""
    members, triples, face_triples, pairs = _free_index(free)[:4]
    sizes = (2 * len(members), len(triples), len(face_triples), 1, len(pairs), n_support,
             n_region * len(free), len(free))
    slices = {}
    start = 0
    for name, size in zip(BLOCKS, sizes, strict=True):
        slices[name] = slice(start, start + size)
        start += size
    return slices, start


class KeyframeProblem:
    """The constraints ``g(x) ≥ 0`` of one keyframe (see the module docstring).

    ``base`` (6, 3) holds the fixed nodes (its free rows are ignored), ``free`` the free node
    numbers, ``support`` the half-planes (N, c) of the polygon x_C must stay in, ``region``
    those of the convex set the free nodes' shadows must stay in.
    """

    def __init__(self, base: np.ndarray, free: list[int], weights: np.ndarray,
                 limits: Limits, support: tuple[np.ndarray, np.ndarray],
                 region: tuple[np.ndarray, np.ndarray], scale_m: float,
                 reference_length_m: float):
        self.base = np.array(base, dtype=float)
        key = tuple([int(node) for node in free])
        index = _free_index(key)
        self.free = index[8]                    # the free nodes as an array (shared)
        self._free_nodes = list(key)
        self.weights = np.asarray(weights, dtype=float)
        self.limits = limits
        self.support = support
        self.region = region
        self.scale = float(scale_m)
        self.l_ref = float(reference_length_m)
        self.members, self.triples, self.face_triples, self.pairs = index[:4]
        self.block_slices, self.size = _layout(key, len(support[1]), len(region[1]))
        # the same problem as flat arrays, for the compiled kernel (:mod:`.kernels`)
        c = np.ascontiguousarray
        self._kernel_args = (
            *index[4:], c(self.weights, dtype=np.float64),
            c(support[0], dtype=np.float64).reshape(-1, 2), c(support[1], dtype=np.float64),
            c(region[0], dtype=np.float64).reshape(-1, 2), c(region[1], dtype=np.float64),
            limits.vector)

    # ----------------------------------------------------------------- poses
    def poses(self, x: np.ndarray) -> np.ndarray:
        """(K, 6, 3) poses for (K, 3·n_free) normalised free coordinates (×scale)."""
        x = np.asarray(x, dtype=float)
        count = 1 if x.ndim == 1 else len(x)
        poses = np.repeat(self.base[None], count, axis=0)
        coords = x.reshape(count, -1, 3) * self.scale
        for i, node in enumerate(self._free_nodes):   # basic indexing: cheaper than fancy
            poses[:, node] = coords[:, i]
        return poses

    def encode(self, pose: np.ndarray) -> np.ndarray:
        return (np.asarray(pose, dtype=float)[self.free] / self.scale).ravel()

    # ----------------------------------------------------------------- g(x)
    def values(self, poses: np.ndarray) -> np.ndarray:
        """(K, size) constraint values of (K, 6, 3) poses; ≥ 0 where satisfied, in units
        of L̂ for lengths (the compiled kernel of :mod:`.kernels` where numba is available,
        else :meth:`values_numpy`; both give the same numbers up to rounding)."""
        out = keyframe_values(poses, *self._kernel_args, self.scale, self.size)
        return self.values_numpy(poses) if out is None else out

    def check(self, poses: np.ndarray, tol: float) -> tuple[int, np.ndarray | None]:
        """(index of the first of (K, 6, 3) ``poses`` with a value of g below ``-tol``, -1
        when none has one; the compiled kernel stops there and the verdict is that of
        :meth:`values` on all of them) and, from the compiled kernel, the manipulability
        of each pose up to that one (NaN after it; None from the numpy code)."""
        got = first_violation(poses, *self._kernel_args, self.scale, self.size, tol)
        if got is None:
            bad = self.values_numpy(poses).min(axis=1) < -tol
            return (int(np.argmax(bad)) if bad.any() else -1), None
        return got

    def values_numpy(self, poses: np.ndarray) -> np.ndarray:
        """:meth:`values` in numpy (the reference implementation and the fallback)."""
        lim = self.limits
        s = self.scale
        vec = poses[:, MEMBERS[:, 1]] - poses[:, MEMBERS[:, 0]]
        lengths = np.sqrt((vec * vec).sum(-1))
        lm = lengths[:, self.members]
        out = [(lim.max_length_m - lm) / s, (lm - lim.min_length_m) / s]
        tri = ANGLE_TRIPLES[self.triples]
        va = poses[:, tri[:, 1]] - poses[:, tri[:, 0]]
        vb = poses[:, tri[:, 2]] - poses[:, tri[:, 0]]
        cos = (va * vb).sum(-1) / np.maximum(
            np.sqrt((va * va).sum(-1) * (vb * vb).sum(-1)), _EPS)
        out.append(lim.cos_min_angle - cos)
        face = FACE_ANGLE_MASK[self.triples]
        out.append(cos[:, face] - lim.cos_max_face)
        out.append(_manipulability(poses, vec, lengths)[:, None] - lim.min_manipulability)
        out.append((self._member_distances(poses, lengths) - lim.min_member_distance_m) / s)
        com = np.einsum("i,kic->kc", self.weights, poses[..., :2])
        n_sup, c_sup = self.support
        out.append((c_sup[None, :] - com @ n_sup.T - lim.com_margin_m) / s)
        n_reg, c_reg = self.region
        shadows = poses[:, self.free, :2]                       # (K, F, 2)
        inside = c_reg[None, None, :] - shadows @ n_reg.T       # (K, F, m)
        out.append(inside.reshape(len(poses), -1) / s)
        out.append((poses[:, self.free, 2] - lim.min_height_m) / s)
        return np.concatenate(out, axis=1)

    def _member_distances(self, poses: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Distances of the non-adjacent member pairs with a free end. Pairs whose bounding
        spheres (midpoint, half length) are far apart in the first pose get that lower
        bound instead of the exact distance, for the whole batch (the constraint is slack
        there, and a finite-difference batch keeps one consistent formula per pair)."""
        pr = NONADJACENT_PAIRS[self.pairs]
        m1, m2 = MEMBERS[pr[:, 0]], MEMBERS[pr[:, 1]]
        mid = 0.5 * (poses[:, MEMBERS[:, 0]] + poses[:, MEMBERS[:, 1]])       # (K, 12, 3)
        centre = mid[:, pr[:, 0]] - mid[:, pr[:, 1]]
        bound = (np.sqrt((centre * centre).sum(-1))
                 - 0.5 * (lengths[:, pr[:, 0]] + lengths[:, pr[:, 1]]))
        near = (bound < self.limits.min_member_distance_m + 0.25 * self.scale).any(axis=0)
        out = bound.copy()
        if near.any():
            k = np.nonzero(near)[0]
            out[:, k] = segment_distances(poses[:, m1[k, 0]], poses[:, m1[k, 1]],
                                          poses[:, m2[k, 0]], poses[:, m2[k, 1]])
        return out

    def violated(self, g: np.ndarray, tol: float = 1e-7) -> list[str]:
        """Names of the blocks of one g vector with a negative entry."""
        return [name for name, sl in self.block_slices.items() if (g[sl] < -tol).any()]

    def objective(self, x: np.ndarray, guess: np.ndarray, weight: float) -> np.ndarray:
        """Shape cost of (K, n) coordinates: 0.1·Σ(q − 1)² + 100·Σ max(q − 1.1, 0)² over
        the members with a free end (q = L/L_ref), plus weight·‖x − guess‖².

        The first term keeps the truss near its nominal size; the second, much stronger
        above 1.1·L_ref, keeps the longest member short: the room the next size change
        and the member limit need.
        """
        x = np.atleast_2d(x)
        poses = self.poses(x)
        vec = poses[:, MEMBERS[self.members, 1]] - poses[:, MEMBERS[self.members, 0]]
        q = np.sqrt((vec * vec).sum(-1)) / self.l_ref
        d = x - guess
        return (0.1 * ((q - 1.0) ** 2).sum(-1) + 100.0 * (np.maximum(q - 1.1, 0.0) ** 2).sum(-1)
                + weight * (d * d).sum(-1))

    def objective_gradient(self, x: np.ndarray, guess: np.ndarray,
                           weight: float) -> np.ndarray:
        """The exact gradient of :meth:`objective` at one point x (n,): with L the length
        of a member with a free end and q = L/L_ref, ∂f/∂q = 0.2(q − 1) + 200·max(q −
        1.1, 0) and ∂q/∂p_end = ±(p_end − p_other)/(L·L_ref); p = x·L̂ for a free node."""
        pose = self.poses(x)[0]
        ends = MEMBERS[self.members]
        vec = pose[ends[:, 1]] - pose[ends[:, 0]]
        length = np.sqrt((vec * vec).sum(-1))
        q = length / self.l_ref
        coef = (0.2 * (q - 1.0) + 200.0 * np.maximum(q - 1.1, 0.0)) / np.maximum(
            length * self.l_ref, _EPS)
        pull = coef[:, None] * vec
        nodes = np.zeros((N_NODES, 3))
        np.add.at(nodes, ends[:, 1], pull)
        np.add.at(nodes, ends[:, 0], -pull)
        return nodes[self.free].ravel() * self.scale + 2.0 * weight * (x - guess)


def _forward_jacobian(problem: KeyframeProblem, x: np.ndarray,
                      eye: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g at the normalised coordinates x (n,) and its forward-difference Jacobian (size,
    n), step ``eye[0, 0]``, from one batch of n + 1 poses (the solver, the projection and
    the polish all linearise g this way)."""
    g = problem.values(problem.poses(np.vstack([x, x + eye])))
    return g[0], ((g[1:] - g[0]) / eye[0, 0]).T


def _project(problem: KeyframeProblem, accept: KeyframeProblem, x0: np.ndarray,
             eye: np.ndarray, iterations: int = 4, reach: float = 0.05,
             slack: float = 1e-3) -> np.ndarray | None:
    """A few minimum-norm Gauss-Newton corrections of ``x0`` onto ``problem``'s tightened
    bounds (the constraints below ``slack``, kept as they become active); the point when it
    meets ``accept``, else None (the caller then solves; compiled in :mod:`.sqp`). Only for
    a guess within ``reach`` (L̂) of feasibility: a template pushed just past a margin."""
    done, x = keyframe_projection(problem, accept, x0, eye[0, 0], iterations, reach, slack)
    if done:
        return x
    x, active = x0, None
    for _ in range(iterations):
        g, jac = _forward_jacobian(problem, x, eye)
        if not g.min() >= -reach:       # far from feasible, or not finite
            return None
        low = g < slack
        active = low if active is None else (active | low)
        if not low.any():
            break
        jac = jac[active]
        if not np.isfinite(jac).all():
            return None     # overflowing coordinates: leave the verdict to the full solve
        try:
            d, *_ = np.linalg.lstsq(jac, 2 * slack - g[active], rcond=None)
        except np.linalg.LinAlgError:
            return None
        x = x + d
    if accept.values(accept.poses(x))[0].min() >= -1e-7:
        return x
    return None


#: SLSQP ends "successfully" with active constraints missed by up to a few 1e-7 (units of
#: L̂), more than the -1e-7 a solution is accepted at; such a point is moved onto the
#: bounds (_polish) instead of being dropped for a worse start
_POLISH_REACH = 1e-5


def _polish(problem: KeyframeProblem, x: np.ndarray, eye: np.ndarray, worst: float,
            iterations: int = 3, target: float = 1e-6) -> tuple[np.ndarray, float]:
    """Minimum-norm Gauss-Newton corrections that lift the constraints of ``problem`` below
    ``target`` (units of L̂) to it: an SLSQP optimum that misses its active bounds by
    rounding-level amounts moves by about as much onto them. (the point, its smallest
    value of g capped at 0); the point as it was when that does not get it to -1e-7."""
    y = x
    for _ in range(iterations):
        g, jac = _forward_jacobian(problem, y, eye)
        if g.min() >= -1e-7:
            return y, float(min(g.min(), 0.0))
        low = g < target
        jac = jac[low]
        if not np.isfinite(jac).all():
            break
        d, *_ = np.linalg.lstsq(jac, target - g[low], rcond=None)
        y = y + d
    g = problem.values(problem.poses(y))[0]
    if g.min() >= -1e-7:
        return y, float(min(g.min(), 0.0))
    return x, worst


def _most_feasible(problem: KeyframeProblem, x0: np.ndarray, eye: np.ndarray,
                   max_iterations: int, cap: float = 0.02) -> tuple[np.ndarray, float]:
    """Phase 1: maximise the smallest slack t of g (up to ``cap``) from ``x0``; return the
    point and its smallest tightened slack (negative: no admissible pose was found)."""
    n = len(x0)

    def cons(y):
        return problem.values(problem.poses(y[:n]))[0] - y[n]

    def cons_jac(y):
        g, dg = _forward_jacobian(problem, y[:n], eye)
        jac = np.empty((len(g), n + 1))
        jac[:, :n] = dg
        jac[:, n] = -1.0
        return jac

    def fun(y):
        return -y[n] + 1e-3 * float((y[:n] - x0) @ (y[:n] - x0))

    def fun_jac(y):
        return np.append(2e-3 * (y[:n] - x0), -1.0)

    t0 = float(problem.values(problem.poses(x0))[0].min())
    res = minimize(fun, np.append(x0, min(t0, cap)), jac=fun_jac, method="SLSQP",
                   bounds=[(None, None)] * n + [(None, cap)],
                   constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                   options={"maxiter": max_iterations, "ftol": 1e-10})
    x = res.x[:n] if np.isfinite(res.x).all() else x0
    worst = float(min(problem.values(problem.poses(x))[0].min(), 0.0))
    if worst < min(t0, 0.0):
        return x0, min(t0, 0.0)
    return x, worst


def _manipulability(poses: np.ndarray, vec: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of R for a batch, from RRᵀ (12×12) built directly from unit vectors."""
    unit = vec / np.maximum(lengths[..., None], _EPS)                # (K, 12, 3)
    gram = np.einsum("kic,kjc->kij", unit, unit) * GRAM_SIGN[None]   # sign pattern of RRᵀ
    eig = np.linalg.eigvalsh(gram)
    return np.sqrt(np.maximum(eig[:, 0], 0.0) / np.maximum(eig[:, -1], _EPS))


@dataclass
class KeyframeSolution:
    pose: np.ndarray
    solved: bool          # False: the guess was taken as it is
    feasible: bool        # every *true* limit holds
    violated: list[str]   # constraint names missed (true limits)
    worst: float          # most negative tightened g (0 when all hold)


def accepted_guess(accept: KeyframeProblem,
                   guesses: list[np.ndarray]) -> KeyframeSolution | None:
    """The first of ``guesses`` (poses) meeting every bound of ``accept``, as it is, or None
    (poses and encoding depend on base, free nodes and scale: any problem's are the same)."""
    xs = np.array([accept.encode(g) for g in guesses])
    gs = accept.values(accept.poses(xs))
    for x, g in zip(xs, gs, strict=True):
        if g.min() >= -1e-7:
            return KeyframeSolution(accept.poses(x)[0], False, True, [], 0.0)
    return None


def solve_keyframe(problem: KeyframeProblem, guesses: list[np.ndarray],
                   true_problem: KeyframeProblem, accept: KeyframeProblem | None = None, *,
                   weight: float = 0.05, max_iterations: int = 80,
                   guesses_checked: bool = False) -> KeyframeSolution:
    """The first guess that meets every bound of ``accept`` (the limits tightened by half
    the solver's margin, so a template solved at the margin survives small changes of the
    step), else the first guess corrected by a few Gauss-Newton steps (:func:`_project`)
    when that meets ``accept``, else the shape optimum of ``problem`` (:mod:`.sqp`, SLSQP)
    from each of the first two guesses in turn, stopping at the first meeting the limits.

    ``true_problem`` is the same keyframe with untightened limits (for the verdict);
    ``guesses_checked``: :func:`accepted_guess` already found no guess meeting ``accept``.
    """
    if accept is not None and not guesses_checked:
        sol = accepted_guess(accept, guesses)
        if sol is not None:
            return sol
    xs = [problem.encode(g) for g in guesses]
    best: tuple[float, np.ndarray] | None = None
    n = len(xs[0])
    step = 1e-6
    eye = step * np.eye(n)
    if accept is not None:
        x = _project(problem, accept, xs[0], eye)
        if x is not None:
            pose = problem.poses(x)[0]
            missed = true_problem.violated(true_problem.values(pose[None])[0])
            return KeyframeSolution(pose, True, not missed, missed, 0.0)

    memo: dict = {}

    def batch(x):
        """g and its forward-difference Jacobian at x, from one batch (SLSQP asks for both)."""
        key = x.tobytes()
        if key not in memo:
            memo.clear()
            memo[key] = _forward_jacobian(problem, x, eye)
        return memo[key]

    def polished(x):
        worst = float(min(batch(x)[0].min(), 0.0))
        if -_POLISH_REACH <= worst < -1e-7:
            return _polish(problem, x, eye, worst)
        return x, worst

    for x0 in xs[:2]:  # the two best-informed guesses (a third rarely helps, and costs)
        # the compiled SQP (sqp.py), else SLSQP (scipy): see sqp.py's docstring for when
        x, status = keyframe_sqp(problem, x0, x0, weight, max_iterations, 1e-7, step)
        tried = [polished(y) for y in ((x,) if status == CONVERGED else (x0, x)) if y is not None]
        if status != NO_FEASIBLE_STEP and max(w for _, w in tried) < -1e-7:
            res = minimize(lambda y, x0=x0: float(problem.objective(y, x0, weight)[0]), x0,
                           jac=lambda y, x0=x0: problem.objective_gradient(y, x0, weight),
                           method="SLSQP", options={"maxiter": max_iterations, "ftol": 1e-7},
                           constraints=[{"type": "ineq", "fun": lambda y: batch(y)[0],
                                         "jac": lambda y: batch(y)[1]}])
            tried.append(polished(res.x if np.isfinite(res.x).all() else x0))
        x, worst = max(tried, key=lambda pair: pair[1])
        if best is None or worst > best[0]:
            best = (worst, x)
        if worst >= -1e-7:
            break
    worst, x = best
    if worst < -1e-7:
        x, worst = _most_feasible(problem, x, eye, max_iterations // 2)
    pose = problem.poses(x)[0]
    g_true = true_problem.values(pose[None])[0]
    missed = true_problem.violated(g_true)
    return KeyframeSolution(pose, True, not missed, missed, worst)
