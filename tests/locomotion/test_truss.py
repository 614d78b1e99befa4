"""Kinematics of the octahedron (eqs. 1-3) and the per-instant constraint checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.locomotion import LocomotionParams, check_poses
from prtv_bench.locomotion import truss as T
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace


def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _random_pose(rng: np.random.Generator, edge: float = 1.0, noise: float = 0.15):
    return T.regular_octahedron(edge) + rng.normal(0.0, noise * edge, (6, 3))


# ---------------------------------------------------------------------------- topology
def test_topology_matches_the_spec():
    assert T.MEMBERS.shape == (12, 2)
    degree = np.bincount(T.MEMBERS.ravel(), minlength=6)
    assert degree.tolist() == [4] * 6
    for i in range(6):  # antipodal pairs (1,4), (2,5), (3,6) are not connected
        with pytest.raises(KeyError):
            T.member_index(i, T.ANTIPODE[i])
    assert {T.member_label(k) for k in range(12)} == {
        "1-2", "2-3", "3-1", "4-5", "5-6", "6-4", "1-5", "1-6", "2-4", "2-6", "3-4", "3-5"}
    for face in T.FACES:  # every face is a triangle of members
        for a, b in ((0, 1), (1, 2), (2, 0)):
            T.member_index(face[a], face[b])
    assert len(T.FACES) == 8
    assert len(T.ANGLE_TRIPLES) == 36 and T.FACE_ANGLE_MASK.sum() == 24
    assert len(T.NONADJACENT_PAIRS) == 30


def test_regular_octahedron_is_the_spec_start_pose():
    pose = T.regular_octahedron(1.25)
    np.testing.assert_allclose(T.member_lengths(pose), 1.25)
    np.testing.assert_allclose(pose[:3, 2], 0.0)
    np.testing.assert_allclose(pose[3:, 2], math.sqrt(6) / 3 * 1.25)
    np.testing.assert_allclose(pose[0], [-math.sqrt(3) / 3 * 1.25, 0, 0])
    angles = T.node_angles_deg(pose)
    np.testing.assert_allclose(angles[T.FACE_ANGLE_MASK], 60.0)
    np.testing.assert_allclose(angles[~T.FACE_ANGLE_MASK], 90.0)


def test_pose_on_triangle_of_either_handedness_is_regular():
    pose = T.regular_octahedron(0.7)
    for feet in (pose[:3, :2], pose[:3, :2][::-1]):
        built = T.pose_on_triangle(feet, 0.7)
        np.testing.assert_allclose(T.member_lengths(built), 0.7, atol=1e-12)


def test_state_vector_layout_is_eq1():
    pose = np.arange(18, dtype=float).reshape(6, 3)
    x = T.to_state(pose)
    np.testing.assert_array_equal(x[:6], pose[:, 0])
    np.testing.assert_array_equal(x[6:12], pose[:, 1])
    np.testing.assert_array_equal(x[12:], pose[:, 2])
    np.testing.assert_array_equal(T.from_state(x), pose)
    batch = np.stack([pose, 2 * pose])
    np.testing.assert_array_equal(T.from_state(T.to_state(batch)), batch)


# ---------------------------------------------------------------------------- Jacobians
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), edge=st.floats(0.2, 3.0))
def test_length_jacobian_matches_finite_differences(seed, edge):
    pose = _random_pose(np.random.default_rng(seed), edge)
    x = T.to_state(pose)
    jac = T.length_jacobian(pose)
    h = 1e-6 * edge
    numeric = np.empty((12, 18))
    for c in range(18):
        step = np.zeros(18)
        step[c] = h
        numeric[:, c] = (T.member_lengths(T.from_state(x + step))
                         - T.member_lengths(T.from_state(x - step))) / (2 * h)
    np.testing.assert_allclose(jac, numeric, atol=1e-7)


def test_length_jacobian_rows_and_rigid_motions():
    pose = _random_pose(np.random.default_rng(3))
    jac = T.length_jacobian(pose)
    # each row: ±u_k at its two end nodes, unit vectors
    for k, (i, j) in enumerate(T.MEMBERS):
        row = T.from_state(jac[k])
        np.testing.assert_allclose(row[i], -row[j])
        assert np.linalg.norm(row[j]) == pytest.approx(1.0)
        assert np.count_nonzero(np.abs(row).sum(axis=1)) == 2
    # a rigid translation or rotation does not change any member length: 6-dim null space
    assert np.linalg.matrix_rank(jac) == 12
    for axis in range(3):
        shift = np.zeros((6, 3))
        shift[:, axis] = 1.0
        np.testing.assert_allclose(jac @ T.to_state(shift), 0.0, atol=1e-12)
        omega = np.zeros(3)
        omega[axis] = 1.0
        np.testing.assert_allclose(jac @ T.to_state(np.cross(omega, pose)), 0.0, atol=1e-12)
    batch = T.length_jacobian(np.stack([pose, pose]))
    np.testing.assert_allclose(batch[1], jac)


def test_com_jacobian_is_the_node_average_by_default():
    pose = _random_pose(np.random.default_rng(4))
    m = T.com_jacobian()
    np.testing.assert_allclose(m @ T.to_state(pose), pose[:, :2].mean(axis=0))
    np.testing.assert_allclose(T.projected_com(pose), pose[:, :2].mean(axis=0))


def test_member_mass_model_moves_the_com_toward_heavy_members():
    masses = np.ones(12)
    masses[T.member_index(0, 1)] = 20.0  # a heavy bottom member 1-2
    w = T.node_weights("members", np.ones(6), masses)
    assert w.sum() == pytest.approx(1.0)
    pose = T.regular_octahedron(1.0)
    com = T.com_jacobian(w) @ T.to_state(pose)
    mid = pose[[0, 1], :2].mean(axis=0)
    assert np.linalg.norm(com - mid) < np.linalg.norm(pose[:, :2].mean(axis=0) - mid)
    np.testing.assert_allclose(com, T.projected_com(pose, w))
    # equal member masses give the node average again (every node carries four members)
    np.testing.assert_allclose(T.node_weights("members", np.ones(6), np.ones(12)), 1 / 6)


# ---------------------------------------------------------------------------- manipulability
@pytest.mark.parametrize("edge", [0.2, 1.25, 2.5])
def test_manipulability_of_a_regular_octahedron_is_one_half(edge):
    pose = T.regular_octahedron(edge) @ _rotation(0.7).T + np.array([3.0, -2.0, 0.0])
    assert T.manipulability(pose) == pytest.approx(0.5, abs=1e-12)


def test_manipulability_drops_as_the_truss_flattens():
    pose = T.regular_octahedron(1.0)
    values = []
    for h in (0.8, 0.4, 0.1, 0.01):
        flat = pose.copy()
        flat[3:, 2] = h
        values.append(float(T.manipulability(flat)))
    assert values == sorted(values, reverse=True) and values[-1] < 0.02


# ---------------------------------------------------------------------------- distances
def _brute_segment_distance(p1, q1, p2, q2, n=801):
    s = np.linspace(0, 1, n)[:, None]
    a = p1 + s * (q1 - p1)
    b = p2 + s * (q2 - p2)
    return np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2).min()


@pytest.mark.parametrize("case", [
    ([0, 0, 0], [1, 0, 0], [0.5, -1, 1], [0.5, 1, 1]),      # skew, closest inside: 1
    ([0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]),           # parallel: 1
    ([0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]),           # collinear, apart: 1
    ([0, 0, 0], [1, 0, 0], [0.5, 0, 0], [0.5, 0, 0]),       # point on segment: 0
    ([0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]),           # crossing: 0
    ([0, 0, 0], [1, 0, 0], [1.5, 0.5, 0.2], [2.5, 2, 1]),   # end to end
])
def test_segment_distance_against_brute_force(case):
    p1, q1, p2, q2 = (np.array(v, dtype=float) for v in case)
    expected = _brute_segment_distance(p1, q1, p2, q2)
    assert T.segment_distances(p1, q1, p2, q2) == pytest.approx(expected, abs=2e-3)


def test_member_distances_of_a_regular_octahedron():
    dist = T.member_distances(T.regular_octahedron(1.0))
    assert dist.min() == pytest.approx(math.sqrt(6) / 3)  # parallel opposite members
    assert dist.shape == (30,)


def test_support_margin_triangle_and_quad():
    tri = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    assert T.support_margin(np.array([0.5, 0.5]), tri) == pytest.approx(0.5)
    assert T.support_margin(np.array([0.5, -0.25]), tri) == pytest.approx(-0.25)
    quad = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0], [2.0, 2.0]])  # any order
    assert T.support_margin(np.array([1.0, 1.0]), quad) == pytest.approx(1.0)
    assert T.support_margin(np.array([1.8, 1.0]), quad) == pytest.approx(0.2)


def test_obstacle_clearance_of_projected_members():
    pose = T.regular_octahedron(1.0)
    ws = Workspace(name="w", bounds=Bounds(-5, 5, -5, 5), start=(0, 0), goal=(4, 4),
                   obstacles=(Circle((2.0, 0.0), 0.5), Rectangle((-3.0, -3.0), (-2.5, 3.0))))
    clearance, member = T.obstacle_clearance(pose[None], ws)
    # node 4 projects to (√3/3, 0): nearest to the circle
    assert clearance[0] == pytest.approx(2.0 - 0.5 - math.sqrt(3) / 3)
    assert T.member_label(member[0]) in {"2-4", "3-4", "4-5", "6-4"}
    inside = pose + np.array([1.8, 0.0, 0.0])
    assert T.obstacle_clearance(inside[None], ws)[0][0] == 0.0
    far, _ = T.obstacle_clearance(pose[None], ws, horizon=0.5)
    assert far[0] == np.inf  # nothing within the horizon


def test_obstacle_clearance_of_many_circles_is_the_circle_by_circle_minimum(circle_field,
                                                                             monkeypatch):
    """The circles are measured in broadcast chunks (more than one chunk here, beside a
    rectangle; the numpy code, not the compiled loop): the same floats as measuring one
    circle at a time, and the same member."""
    from prtv_bench.locomotion import check_kernels

    monkeypatch.setattr(check_kernels, "_circles", None)
    monkeypatch.setattr(check_kernels, "_state", "off")
    ws = circle_field
    circles = ws.obstacles[:-1]
    rng = np.random.default_rng(7)
    poses = T.regular_octahedron(1.2)[None] + np.concatenate(
        [rng.uniform(-6, 6, (40, 1, 2)), np.zeros((40, 1, 1))], axis=2)
    clearance, member = T.obstacle_clearance(poses, ws)
    xy = poses[..., :2]
    start, end = xy[:, T.MEMBERS[:, 0]], xy[:, T.MEMBERS[:, 1]]
    per_member = np.full((len(poses), 12), np.inf)
    for c in circles:
        d = T._point_segment_distance(np.array(c.center), start, end) - c.radius_m
        per_member = np.minimum(per_member, np.maximum(d, 0.0))
    import shapely
    lines = shapely.linestrings(np.stack([start, end], axis=-2).reshape(-1, 2, 2))
    per_member = np.minimum(per_member, shapely.distance(lines, ws.geometries[-1]).reshape(
        len(poses), 12))
    assert T._CIRCLE_CHUNK < len(circles)
    assert np.array_equal(member, per_member.argmin(axis=1))
    assert np.array_equal(clearance, per_member.min(axis=1))
    assert (clearance == 0.0).any() and (clearance > 0.0).any()


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), horizon=st.sampled_from([0.3, 1.0, 2.5]))
def test_obstacle_clearance_within_a_horizon_equals_the_full_measurement(seed, horizon):
    """The bounding-box prefilter of a finite horizon drops only obstacles farther than the
    horizon: within it the clearance equals the one measured against every obstacle."""
    rng = np.random.default_rng(seed)
    circles = tuple(Circle(tuple(rng.uniform(-6, 6, 2)), float(rng.uniform(0.1, 1.0)))
                    for _ in range(12))
    rects = tuple(Rectangle(tuple(lo), tuple(lo + rng.uniform(0.2, 1.5, 2)))
                  for lo in rng.uniform(-6, 5, (3, 2)))
    ws = Workspace(name="w", bounds=Bounds(-8, 8, -8, 8), start=(0, 0), goal=(7, 7),
                   obstacles=circles + rects)
    poses = (T.regular_octahedron(1.0)[None] + rng.uniform(-3, 3, (1, 1, 3)) * [1, 1, 0]
             + 0.05 * rng.standard_normal((5, 6, 3)))
    full, _ = T.obstacle_clearance(poses, ws)
    near, _ = T.obstacle_clearance(poses, ws, horizon=horizon,
                                   boxes=T.obstacle_boxes(ws))
    expected = np.where(full > horizon, np.inf, full)
    np.testing.assert_allclose(near, expected)

# ---------------------------------------------------------------------------- checks
def _violated(result) -> set[str]:
    return {name for name, count in result.violations.items() if count}


def test_regular_pose_violates_nothing():
    result = check_poses(T.regular_octahedron(1.25), support_length_m=1.25)
    assert result.feasible and not _violated(result)
    assert result.metrics["min_manipulability"] == pytest.approx(0.5)


def test_small_angle_at_a_node_is_reported():
    pose = T.regular_octahedron(1.0)
    pose[3] += 0.6 * (pose[4] - pose[3])  # node 4 slides toward node 5
    assert T.node_angles_deg(pose).min() < 25
    result = check_poses(pose, support_length_m=1.0)
    assert _violated(result) == {"node_angle"}
    event = result.events[0]
    assert event.constraint == "node_angle" and event.value < 25 and event.limit == 25
    assert event.where.startswith("node ")


def test_flat_face_is_reported():
    pose = T.regular_octahedron(1.0)
    mid = 0.5 * (pose[3] + pose[4])
    pose[5] = mid + 0.02 * (pose[5] - mid)  # node 6 almost on member 4-5: top face ~176°
    result = check_poses(pose, support_length_m=1.0)
    # a face angle above 155° leaves less than 25° to the other two: both are named
    assert {"face_angle", "node_angle"} <= _violated(result)
    assert result.metrics["max_face_angle_deg"] > 170
    assert result.summary["face_angle"]["worst_where"].startswith("node 6")


def test_low_manipulability_is_reported():
    pose = T.regular_octahedron(1.0)
    pose[3:, 2] = 0.15  # a flat truss is close to singular
    result = check_poses(pose, support_length_m=1.0)
    assert _violated(result) == {"manipulability"}
    assert result.metrics["min_manipulability"] < 0.2


def test_members_too_close_are_reported():
    pose = T.regular_octahedron(1.0)
    pose[3:, 2] = 0.06  # the top members pass 6 cm above the bottom ones
    result = check_poses(pose, support_length_m=1.0)
    assert "member_distance" in _violated(result)
    assert result.metrics["min_member_distance_m"] == pytest.approx(0.06, abs=1e-9)
    assert result.summary["member_distance"]["worst_where"].startswith("members ")
    # the limit scales with L̂: 0.06 m is fine for a 0.5 m truss (0.08·0.5 = 0.04)
    small = check_poses(pose, support_length_m=0.5)
    assert "member_distance" not in _violated(small)


def test_com_outside_the_stability_margin_is_reported():
    pose = T.regular_octahedron(1.0)
    pose[3:, 0] += 0.5  # lean: x_C moves 0.25 toward the edge 2-3
    result = check_poses(pose, support_length_m=1.0)
    assert _violated(result) == {"stability"}
    assert 0 < result.metrics["min_stability_margin_m"] < 0.08
    pose[3:, 0] += 0.5  # x_C outside the support polygon: negative margin
    assert check_poses(pose, support_length_m=1.0).metrics["min_stability_margin_m"] < 0


def test_member_length_and_speed_limits():
    result = check_poses(4.0 * T.regular_octahedron(1.0), support_length_m=4.0)
    assert _violated(result) == {"member_length"}
    assert result.events[0].value == pytest.approx(4.0) and result.events[0].limit == 3.5
    tiny = check_poses(0.05 * T.regular_octahedron(1.0), support_length_m=0.05)
    assert tiny.events[0].constraint == "member_length" and tiny.events[0].limit == 0.1
    # a member that grows 0.1 m in 1 s breaks the 0.05 m/s bound
    a = T.regular_octahedron(1.0)
    b = a.copy()
    b[3:, 2] += 0.1
    result = check_poses(np.stack([a, b]), support_length_m=1.0, dt=1.0)
    assert _violated(result) == {"member_speed"}
    assert result.events[0].time_s == 1.0
    assert check_poses(np.stack([a, b]), support_length_m=1.0, dt=3.0).feasible


def test_obstacle_and_ground_checks():
    pose = T.regular_octahedron(1.0)
    ws = Workspace(name="w", bounds=Bounds(-5, 5, -5, 5), start=(0, 0), goal=(4, 4),
                   obstacles=(Circle((0.8, 0.0), 0.3),))
    result = check_poses(pose, support_length_m=1.0, workspace=ws)
    assert _violated(result) == {"obstacle"}  # node 4 projects into the circle
    sunk = pose.copy()
    sunk[4, 2] = -0.01
    sunk[5, 2] = 0.5
    assert "ground" in _violated(check_poses(sunk, support_length_m=1.0))


def test_thresholds_come_from_the_parameters():
    pose = T.regular_octahedron(1.0)
    pose[3] += 0.6 * (pose[4] - pose[3])
    relaxed = LocomotionParams(min_node_angle_deg=20.0)
    assert check_poses(pose, support_length_m=1.0, params=relaxed).feasible
