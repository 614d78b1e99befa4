"""Kinematics of the octahedral Variable Topology Truss (paper Sec. II-B, eqs. 1-3).

Poses are ``(..., 6, 3)`` arrays of node positions (any leading batch shape); node ``i`` of
the code is node ``i + 1`` of the paper and of ``docs/locomotion.md``. :func:`to_state` and
:func:`from_state` convert to and from the state vector of eq. (1),
x = [x₁…x₆, y₁…y₆, z₁…z₆]; the columns of the Jacobians R (eq. 3) and M (eq. 2) are in that
order. Every function here is vectorised over the leading batch dimensions.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

from prtv_bench.locomotion.check_kernels import circle_clearance, polygon_clearance
from prtv_bench.workspace.model import Circle, Workspace

N_NODES = 6
N_MEMBERS = 12

#: Members as (i, j) node pairs: bottom 1-2, 2-3, 3-1; top 4-5, 5-6, 6-4;
#: sides 1-5, 1-6, 2-4, 2-6, 3-4, 3-5 (0-based here).
MEMBERS = np.array([(0, 1), (1, 2), (2, 0), (3, 4), (4, 5), (5, 3),
                    (0, 4), (0, 5), (1, 3), (1, 5), (2, 3), (2, 4)], dtype=int)
#: The node that is not connected to node i (antipodal pairs (1,4), (2,5), (3,6)).
ANTIPODE = np.array([3, 4, 5, 0, 1, 2], dtype=int)

_MEMBER_INDEX = {frozenset((int(i), int(j))): k for k, (i, j) in enumerate(MEMBERS)}


def member_index(i: int, j: int) -> int:
    """Index of the member joining nodes ``i`` and ``j`` (0-based); KeyError if none."""
    return _MEMBER_INDEX[frozenset((int(i), int(j)))]


def member_label(k: int) -> str:
    """``"2-4"``: the member's end nodes with the paper's 1-based numbers."""
    i, j = MEMBERS[k]
    return f"{i + 1}-{j + 1}"


#: The eight triangular faces: one node from each antipodal pair.
FACES = np.array([(a, b, c) for a in (0, 3) for b in (1, 4) for c in (2, 5)], dtype=int)

#: Every angle between two members meeting at a node, as (node, end_a, end_b): 6 per node.
ANGLE_TRIPLES = np.array(
    [(n, a, b) for n in range(N_NODES)
     for a, b in combinations([m for m in range(N_NODES) if m != n and m != ANTIPODE[n]], 2)],
    dtype=int)
#: True for the 24 angles that lie in a face (ends joined by a member); the other 12 are
#: the angles between the two members to opposite neighbours (90° in a regular octahedron).
FACE_ANGLE_MASK = np.array([ANTIPODE[a] != b for _, a, b in ANGLE_TRIPLES], dtype=bool)

#: The 30 pairs of members that share no node (candidates for member-member contact).
NONADJACENT_PAIRS = np.array(
    [(k, m) for k, m in combinations(range(N_MEMBERS), 2)
     if not set(MEMBERS[k]) & set(MEMBERS[m])], dtype=int)

_EPS = 1e-12


# ---------------------------------------------------------------------------- poses
def regular_octahedron(edge: float = 1.0) -> np.ndarray:
    """The start pose of docs/locomotion.md: nodes 1-3 on the ground, centroid at the origin."""
    s3 = math.sqrt(3.0)
    h = math.sqrt(6.0) / 3.0
    unit = np.array([[-s3 / 3, 0.0, 0.0], [s3 / 6, 0.5, 0.0], [s3 / 6, -0.5, 0.0],
                     [s3 / 3, 0.0, h], [-s3 / 6, -0.5, h], [-s3 / 6, 0.5, h]])
    return unit * float(edge)


def pose_on_triangle(feet: np.ndarray, edge: float,
                     ground: tuple[int, int, int] = (0, 1, 2)) -> np.ndarray:
    """An octahedron standing on ``feet`` (3, 2): node ``ground[i]`` on ``feet[i]``.

    Each top node sits at height √6/3·edge above the point reflection of its antipode's foot
    through the centroid; for an equilateral triangle of side ``edge`` this is the regular
    octahedron (either handedness of the feet gives a valid pose).
    """
    feet = np.asarray(feet, dtype=float)
    centre = feet.mean(axis=0)
    pose = np.zeros((N_NODES, 3))
    for foot, node in zip(feet, ground, strict=True):
        pose[node, :2] = foot
        top = ANTIPODE[node]
        pose[top, :2] = 2.0 * centre - foot
        pose[top, 2] = math.sqrt(6.0) / 3.0 * edge
    return pose


def to_state(pose: np.ndarray) -> np.ndarray:
    """(..., 6, 3) node positions → (..., 18) state x of eq. (1)."""
    pose = np.asarray(pose, dtype=float)
    return np.swapaxes(pose, -1, -2).reshape(*pose.shape[:-2], 3 * N_NODES)


def from_state(x: np.ndarray) -> np.ndarray:
    """(..., 18) state x of eq. (1) → (..., 6, 3) node positions."""
    x = np.asarray(x, dtype=float)
    return np.swapaxes(x.reshape(*x.shape[:-1], 3, N_NODES), -1, -2)


# ---------------------------------------------------------------------------- eqs. 2-3
def member_vectors(pose: np.ndarray) -> np.ndarray:
    """(..., 12, 3): p_j − p_i of every member (i, j)."""
    pose = np.asarray(pose, dtype=float)
    return pose[..., MEMBERS[:, 1], :] - pose[..., MEMBERS[:, 0], :]


def member_lengths(pose: np.ndarray) -> np.ndarray:
    """L(x): (..., 12) member lengths."""
    return np.linalg.norm(member_vectors(pose), axis=-1)


def length_jacobian(pose: np.ndarray) -> np.ndarray:
    """R = ∂L/∂x (eq. 3), (..., 12, 18) with eq. (1) column order.

    Row k holds −u_k at the coordinates of node i and +u_k at those of node j, with
    u_k = (p_j − p_i)/L_k.
    """
    vec = member_vectors(pose)
    unit = vec / np.maximum(np.linalg.norm(vec, axis=-1, keepdims=True), _EPS)
    jac = np.zeros((*unit.shape[:-2], N_MEMBERS, 3 * N_NODES))
    rows = np.arange(N_MEMBERS)
    for c in range(3):
        jac[..., rows, c * N_NODES + MEMBERS[:, 0]] = -unit[..., c]
        jac[..., rows, c * N_NODES + MEMBERS[:, 1]] = unit[..., c]
    return jac


def node_weights(mass_model: str = "nodes", node_masses: np.ndarray | None = None,
                 member_masses: np.ndarray | None = None) -> np.ndarray:
    """Normalised weight of each node in the projected centre of mass.

    ``nodes``: point masses at the nodes (default: equal, i.e. the node average).
    ``members``: the node masses plus each member's mass at its midpoint, i.e. half of it at
    each end node. Both are linear in x, so M is a constant matrix.
    """
    w = (np.ones(N_NODES) if node_masses is None
         else np.asarray(node_masses, dtype=float).copy())
    if mass_model == "members":
        mu = (np.ones(N_MEMBERS) if member_masses is None
              else np.asarray(member_masses, dtype=float))
        np.add.at(w, MEMBERS[:, 0], 0.5 * mu)
        np.add.at(w, MEMBERS[:, 1], 0.5 * mu)
    elif mass_model != "nodes":
        raise ValueError(f"unknown mass model {mass_model!r}")
    total = w.sum()
    if not total > 0:
        raise ValueError("the truss needs a positive total mass")
    return w / total


def com_jacobian(weights: np.ndarray | None = None) -> np.ndarray:
    """M of eq. (2), (2, 18): x_C = M x for the node ``weights`` (default node average)."""
    w = np.full(N_NODES, 1.0 / N_NODES) if weights is None else np.asarray(weights, float)
    jac = np.zeros((2, 3 * N_NODES))
    jac[0, :N_NODES] = w
    jac[1, N_NODES:2 * N_NODES] = w
    return jac


def projected_com(pose: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """x_C: (..., 2) ground projection of the centre of mass."""
    w = np.full(N_NODES, 1.0 / N_NODES) if weights is None else np.asarray(weights, float)
    return np.einsum("i,...ic->...c", w, np.asarray(pose, dtype=float)[..., :2])


# ---------------------------------------------------------------------------- checks
def node_angles_deg(pose: np.ndarray) -> np.ndarray:
    """(..., 36) angle between each pair of members meeting at a node (ANGLE_TRIPLES)."""
    pose = np.asarray(pose, dtype=float)
    centre = pose[..., ANGLE_TRIPLES[:, 0], :]
    va = pose[..., ANGLE_TRIPLES[:, 1], :] - centre
    vb = pose[..., ANGLE_TRIPLES[:, 2], :] - centre
    cos = (va * vb).sum(-1) / np.maximum(
        np.linalg.norm(va, axis=-1) * np.linalg.norm(vb, axis=-1), _EPS)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def face_angles_deg(pose: np.ndarray) -> np.ndarray:
    """(..., 24) interior angles of the eight faces (the face subset of node angles)."""
    return node_angles_deg(pose)[..., FACE_ANGLE_MASK]


def manipulability(pose: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of the 12 non-zero singular values of R (0.5 for a regular octahedron)."""
    jac = length_jacobian(pose)
    gram = jac @ np.swapaxes(jac, -1, -2)
    eig = np.linalg.eigvalsh(gram)
    return np.sqrt(np.maximum(eig[..., 0], 0.0) / np.maximum(eig[..., -1], _EPS))


def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray,
                      q2: np.ndarray) -> np.ndarray:
    """Distance between segments p1-q1 and p2-q2 (any dimension, broadcast over batches).

    The closest-point algorithm of Ericson, *Real-Time Collision Detection*, 5.1.9,
    vectorised; degenerate (zero-length) segments are handled.
    """
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = (d1 * d1).sum(-1)
    e = (d2 * d2).sum(-1)
    f = (d2 * r).sum(-1)
    c = (d1 * r).sum(-1)
    b = (d1 * d2).sum(-1)
    a_safe = np.maximum(a, _EPS)
    e_safe = np.maximum(e, _EPS)
    denom = a * e - b * b
    s = np.where(denom > _EPS * np.maximum(a * e, _EPS),
                 np.clip((b * f - c * e) / np.maximum(denom, _EPS), 0.0, 1.0), 0.0)
    t = (b * s + f) / e_safe
    s = np.where(t < 0.0, np.clip(-c / a_safe, 0.0, 1.0),
                 np.where(t > 1.0, np.clip((b - c) / a_safe, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    s = np.where(a <= _EPS, 0.0, s)
    t = np.where(e <= _EPS, 0.0, t)
    # with one point segment, t (or s) is the projection of the point on the other segment
    t = np.where((a <= _EPS) & (e > _EPS), np.clip(f / e_safe, 0.0, 1.0), t)
    s = np.where((e <= _EPS) & (a > _EPS), np.clip(-c / a_safe, 0.0, 1.0), s)
    diff = (p1 + d1 * s[..., None]) - (p2 + d2 * t[..., None])
    return np.linalg.norm(diff, axis=-1)


def member_distances(pose: np.ndarray) -> np.ndarray:
    """(..., 30) distance between the members of each pair in NONADJACENT_PAIRS."""
    pose = np.asarray(pose, dtype=float)
    ka, kb = NONADJACENT_PAIRS[:, 0], NONADJACENT_PAIRS[:, 1]
    p1 = pose[..., MEMBERS[ka, 0], :]
    q1 = pose[..., MEMBERS[ka, 1], :]
    p2 = pose[..., MEMBERS[kb, 0], :]
    q2 = pose[..., MEMBERS[kb, 1], :]
    return segment_distances(p1, q1, p2, q2)


def support_margin(point: np.ndarray, support: np.ndarray) -> np.ndarray:
    """Signed distance of ``point`` (..., 2) to the convex hull of ``support`` (..., K, 2).

    Positive inside: the distance to the nearest hull edge. Outside it is negative (the
    most negative signed distance to a hull-edge line, at most the Euclidean distance).
    Works for any K ≥ 3 (three feet, or four during a transfer).
    """
    point = np.asarray(point, dtype=float)
    support = np.asarray(support, dtype=float)
    k = support.shape[-2]
    best = np.full(np.broadcast_shapes(point.shape[:-1], support.shape[:-2]), np.inf)
    for i, j in combinations(range(k), 2):
        pi = support[..., i, :]
        d = support[..., j, :] - pi
        n = np.stack([-d[..., 1], d[..., 0]], axis=-1)
        n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), _EPS)
        others = [m for m in range(k) if m not in (i, j)]
        sides = np.stack([((support[..., m, :] - pi) * n).sum(-1) for m in others], axis=-1)
        scale = 1e-9 * np.maximum(np.abs(d).max(axis=-1), 1.0)
        positive = (sides >= -scale[..., None]).all(-1)
        negative = (sides <= scale[..., None]).all(-1)
        dist = ((point - pi) * n).sum(-1)
        dist = np.where(positive, dist, -dist)
        best = np.where(positive | negative, np.minimum(best, dist), best)
    return best


def obstacle_boxes(workspace: Workspace) -> np.ndarray:
    """(n, 4) bounding boxes (xmin, ymin, xmax, ymax) of the workspace's obstacles, in
    the order of ``workspace.obstacles`` (for :func:`obstacle_clearance`'s ``boxes``)."""
    import shapely

    if not workspace.obstacles:
        return np.zeros((0, 4))
    return np.asarray(shapely.bounds(workspace.geometries), dtype=float).reshape(-1, 4)


def obstacle_rings(workspace: Workspace) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ring (N, 2), ring_lo (n + 1,), measured (n,)) of the workspace's n obstacles, for
    :func:`obstacle_clearance`'s ``rings``: the closed exterior ring of each valid polygon
    without holes (a rectangle's as shapely builds it, in its vertex order: the distance
    formulas are not symmetric in an edge's ends to the last bit), obstacle i's vertices at
    ``ring[ring_lo[i]:ring_lo[i + 1]]``, and whether the compiled loop measures it (circles
    have their own loop; any other geometry, an invalid polygon among them, whose inside
    the winding number would not decide as GEOS does, is left to shapely)."""
    rings = []
    measured = np.zeros(len(workspace.obstacles), dtype=bool)
    for i, obstacle in enumerate(workspace.obstacles):
        geom = workspace.geometries[i]
        if (not isinstance(obstacle, Circle) and geom.geom_type == "Polygon"
                and not geom.interiors and geom.is_valid):
            rings.append(np.asarray(geom.exterior.coords, dtype=float)[:, :2])
            measured[i] = True
        else:
            rings.append(np.zeros((0, 2)))
    ring_lo = np.concatenate([[0], np.cumsum([len(r) for r in rings])]).astype(np.int64)
    ring = np.ascontiguousarray(np.concatenate(rings) if rings else np.zeros((0, 2)))
    return ring, ring_lo, measured


def obstacle_clearance(pose: np.ndarray, workspace: Workspace | None,
                       horizon: float = np.inf, boxes: np.ndarray | None = None,
                       rings: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Clearance of the members' ground projections to the obstacles, per pose.

    ``pose`` is (T, 6, 3). Returns ((T,) clearance, (T,) index of the closest member):
    0 when a projected member touches or crosses an obstacle, ``inf`` with no obstacle
    within ``horizon`` of the poses' bounding box (values above ``horizon`` are reported as
    ``inf`` too, so the result does not depend on how the poses were batched). Circles are
    exact; other obstacles use shapely distances. With a finite horizon only the
    obstacles whose bounding box comes within ``horizon`` of the poses' bounding box are
    measured (``boxes``: :func:`obstacle_boxes`, computed here when not given; a caller
    that checks many batches of one workspace passes it once, and ``rings``,
    :func:`obstacle_rings`, likewise). Polygons without holes are measured by a compiled
    loop where numba is in use (:func:`.check_kernels.polygon_clearance`: GEOS's formulas,
    shapely's floats but within rounding of a polygon's boundary, where they can differ by
    ~1e-16; shapely measures the rest).
    """
    import shapely  # local: only needed with obstacles

    pose = np.asarray(pose, dtype=float).reshape(-1, N_NODES, 3)
    count = len(pose)
    clearance = np.full(count, np.inf)
    closest = np.zeros(count, dtype=int)
    if workspace is None or not workspace.obstacles or count == 0:
        return clearance, closest
    xy = pose[..., :2]
    low = xy.reshape(-1, 2).min(axis=0)
    high = xy.reshape(-1, 2).max(axis=0)
    if math.isfinite(horizon):
        if boxes is None:
            boxes = obstacle_boxes(workspace)
        # every point within horizon of the poses' box lies in the box grown by horizon
        near = ((boxes[:, 0] <= high[0] + horizon) & (boxes[:, 2] >= low[0] - horizon)
                & (boxes[:, 1] <= high[1] + horizon) & (boxes[:, 3] >= low[1] - horizon))
        candidates = np.nonzero(near)[0]
    else:
        candidates = np.arange(len(workspace.obstacles))
    if len(candidates) == 0:
        return clearance, closest
    start = xy[:, MEMBERS[:, 0], :]  # (T, 12, 2)
    end = xy[:, MEMBERS[:, 1], :]
    per_member = np.full((count, N_MEMBERS), np.inf)
    lines = None
    circles = [workspace.obstacles[int(i)] for i in candidates
               if isinstance(workspace.obstacles[int(i)], Circle)]
    centres = np.array([c.center for c in circles], dtype=float).reshape(-1, 2)
    radii = np.array([c.radius_m for c in circles], dtype=float)
    compiled = bool(circles) and circle_clearance(start, end, centres, radii, per_member)
    # else the circles in chunks, each one broadcast pass (the same floats as one per circle)
    for lo in range(0, 0 if compiled else len(circles), _CIRCLE_CHUNK):
        hi = lo + _CIRCLE_CHUNK
        d = np.maximum(_point_segment_distance(centres[lo:hi, None, None, :], start, end)
                       - radii[lo:hi, None, None], 0.0)
        per_member = np.minimum(per_member, d.min(axis=0))
    others = [int(i) for i in candidates if not isinstance(workspace.obstacles[int(i)], Circle)]
    if others:
        ring, ring_lo, measured = obstacle_rings(workspace) if rings is None else rings
        which = np.array([i for i in others if measured[i]], dtype=np.int64)
        if len(which) and polygon_clearance(start, end, ring, ring_lo, which, per_member):
            others = [i for i in others if not measured[i]]
    for idx in others:
        if lines is None:
            coords = np.stack([start, end], axis=-2).reshape(-1, 2, 2)
            lines = shapely.linestrings(coords)
        d = shapely.distance(lines, workspace.geometries[int(idx)]).reshape(count, N_MEMBERS)
        per_member = np.minimum(per_member, d)
    closest = per_member.argmin(axis=1)
    clearance = per_member[np.arange(count), closest]
    if math.isfinite(horizon):
        clearance = np.where(clearance > horizon, np.inf, clearance)
    return clearance, closest


#: circles measured in one broadcast pass by obstacle_clearance (bounds its memory:
#: chunk × instants × 12 members)
_CIRCLE_CHUNK = 64


def _point_segment_distance(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    d = end - start
    length2 = (d * d).sum(-1)
    t = np.clip(((point - start) * d).sum(-1) / np.maximum(length2, _EPS), 0.0, 1.0)
    return np.linalg.norm(start + d * t[..., None] - point, axis=-1)
