"""The compiled constraint kernels agree with the numpy reference, and the numpy fallback
rolls plans on its own (a pure-Python fallback, tested in CI)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.locomotion import LocomotionParams, kernels, simulate_plan
from prtv_bench.locomotion.keyframes import KeyframeProblem, Limits, halfplanes
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.locomotion.truss import (
    ANGLE_TRIPLES,
    FACE_ANGLE_MASK,
    manipulability,
    member_distances,
    member_lengths,
    node_angles_deg,
    regular_octahedron,
)

needs_numba = pytest.mark.skipif(kernels.backend() != "numba",
                                 reason="numba is not available (the numpy code is in use)")

FREE_SETS = ([3, 4], [0, 5], [2, 3, 4], [1, 4, 5], [3, 4, 5])


@pytest.fixture
def numpy_only(monkeypatch):
    """Force the numpy code, as a machine without numba (or PRTV_BENCH_NUMBA=0) runs."""
    monkeypatch.setattr(kernels, "_state", "numpy")
    monkeypatch.setattr(kernels, "_kernel", None)
    monkeypatch.setattr(kernels, "_metrics", None)


@contextlib.contextmanager
def numpy_code(kernel: str):
    """Within the block, the numpy code of one compiled kernel (``_kernel``, ``_samples``,
    ``_union``) runs, as on a machine without numba (hypothesis tests cannot take the
    function-scoped ``numpy_only`` fixture)."""
    saved = (kernels._state, getattr(kernels, kernel))
    kernels._state = "numpy"
    setattr(kernels, kernel, None)
    try:
        yield
    finally:
        kernels._state = saved[0]
        setattr(kernels, kernel, saved[1])


def _problem(free: list[int], scale: float) -> KeyframeProblem:
    base = regular_octahedron(scale)
    limits = Limits.from_params(LocomotionParams(), scale, 0.09)
    feet = base[[0, 1, 2], :2]
    support = halfplanes(feet)
    region = halfplanes(np.vstack([feet, feet + [scale * 0.6, 0.0]]))
    return KeyframeProblem(base, free, np.full(6, 1 / 6), limits, support, region, scale,
                           scale)


def _poses(seed: int, count: int, scale: float, spread: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = regular_octahedron(scale)
    return base[None] + spread * scale * rng.standard_normal((count, 6, 3))


@needs_numba
@settings(max_examples=60, deadline=None, derandomize=True)
@given(free=st.sampled_from(FREE_SETS), seed=st.integers(0, 2**32 - 1),
       count=st.integers(1, 12), scale=st.sampled_from([0.2, 1.25, 2.5]),
       spread=st.sampled_from([0.01, 0.2, 0.6]))
def test_compiled_constraints_equal_the_numpy_reference(free, seed, count, scale, spread):
    """Every entry of g(x), for batches of random poses (near-regular to badly distorted,
    so both the bounding-sphere bound and the exact member distance are exercised)."""
    problem = _problem(free, scale)
    poses = _poses(seed, count, scale, spread)
    np.testing.assert_allclose(problem.values(poses), problem.values_numpy(poses),
                               rtol=1e-9, atol=1e-9)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(free=st.sampled_from(FREE_SETS), seed=st.integers(0, 2**32 - 1),
       count=st.integers(1, 30), scale=st.sampled_from([0.2, 1.25, 2.5]),
       spread=st.sampled_from([0.0, 0.02, 0.1, 0.3]), compiled=st.booleans())
def test_first_violation_is_the_first_pose_that_misses_a_limit(free, seed, count, scale,
                                                               spread, compiled):
    """The early-stopping check a move's instants go through (most moves keep every limit;
    a failing one is known after a fraction of its instants) gives the verdict of the whole
    constraint vector: the first pose with a value below -tol, or -1. Both backends."""
    if compiled and kernels.backend() != "numba":
        return
    problem = _problem(free, scale)
    poses = _poses(seed, count, scale, spread)
    tol = 1e-7
    bad = problem.values_numpy(poses).min(axis=1) < -tol
    want = int(np.argmax(bad)) if bad.any() else -1
    if compiled:
        got = problem.check(poses, tol)[0]
    else:
        with numpy_code("_kernel"):
            got = problem.check(poses, tol)[0]
    assert got == want


@needs_numba
@settings(max_examples=30, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 40),
       spread=st.sampled_from([0.01, 0.2, 0.6]))
def test_compiled_instant_metrics_equal_the_numpy_checks(seed, count, spread):
    poses = _poses(seed, count, 1.0, spread)
    (min_angle, min_at, max_face, face_at, manip, min_dist,
     dist_at, lengths) = kernels.instant_metrics(poses)
    # the lengths are those of the numpy code to the bit (the report's member speeds and
    # length limits read them)
    np.testing.assert_array_equal(lengths, member_lengths(poses))
    angles = node_angles_deg(poses)
    np.testing.assert_allclose(min_angle, angles.min(axis=1), atol=1e-7)
    np.testing.assert_allclose(angles[np.arange(count), min_at], angles.min(axis=1),
                               atol=1e-7)
    faces = np.where(FACE_ANGLE_MASK, angles, -np.inf)
    np.testing.assert_allclose(max_face, faces.max(axis=1), atol=1e-7)
    assert FACE_ANGLE_MASK[face_at].all() and face_at.max() < len(ANGLE_TRIPLES)
    # the compiled eigenvalues (spectrum.py) and LAPACK's agree to a few roundings of the
    # largest one, so σ_min/σ_max = √(λ_min/λ_max) to ~ε/σ_min: 1e-12 at σ_min ~ 1e-4
    np.testing.assert_allclose(manip, manipulability(poses), rtol=1e-9, atol=1e-10)
    dist = member_distances(poses)
    np.testing.assert_allclose(min_dist, dist.min(axis=1), atol=1e-12)
    np.testing.assert_allclose(dist[np.arange(count), dist_at], dist.min(axis=1),
                               atol=1e-12)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(free=st.sampled_from(FREE_SETS), seed=st.integers(0, 2**32 - 1),
       weight=st.sampled_from([0.0, 0.05, 2.0]), spread=st.sampled_from([0.05, 0.3]))
def test_objective_gradient_matches_central_differences(free, seed, weight, spread):
    problem = _problem(free, 1.25)
    pose = _poses(seed, 1, 1.25, spread)[0]
    x = problem.encode(pose)
    guess = x + 0.1
    grad = problem.objective_gradient(x, guess, weight)
    h = 1e-6
    eye = h * np.eye(len(x))
    numeric = (problem.objective(x + eye, guess, weight)
               - problem.objective(x - eye, guess, weight)) / (2 * h)
    np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-6)


def _strip_plan():
    return make_plan(strip([1.25] * 6 + [1.35, 1.45, 1.45, 1.3, 1.2], distortion=0.1, seed=3))


def test_the_numpy_fallback_rolls_a_plan_like_the_compiled_code(numpy_only):
    """Without numba the same plan rolls with no violation, in nearly the same time (the
    optimiser may stop at a pose a rounding error away, so the paths can differ a little).
    """
    plan = _strip_plan()
    assert kernels.backend() == "numpy"
    fallback = simulate_plan(plan)
    assert fallback.feasible, fallback.violations
    assert fallback.metrics["locomotion_time_s"] > 0


@needs_numba
def test_both_backends_roll_the_same_plan_in_about_the_same_time(monkeypatch):
    plan = _strip_plan()
    compiled = simulate_plan(plan)
    monkeypatch.setattr(kernels, "_state", "numpy")
    monkeypatch.setattr(kernels, "_kernel", None)
    monkeypatch.setattr(kernels, "_metrics", None)
    fallback = simulate_plan(plan)
    assert compiled.feasible and fallback.feasible
    a, b = compiled.metrics["locomotion_time_s"], fallback.metrics["locomotion_time_s"]
    # a rounding difference can decide whether a carried-over template is accepted or
    # re-solved, and later steps inherit that choice: on this strip the two backends
    # differ by 5 % (21 s of 413 s) with the 0.0816 x_C margins, 1 % with 0.09
    assert abs(a - b) <= 0.08 * max(a, b)


def test_prtv_bench_numba_0_selects_the_numpy_code():
    env = {**os.environ, "PRTV_BENCH_NUMBA": "0"}
    code = ("from prtv_bench.locomotion import kernels; import sys; "
            "print(kernels.backend()); print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["numpy", "False"]


@needs_numba
def test_the_checks_reuse_the_gaits_manipulability_and_report_the_same():
    """The gait's checks of its moves compute the manipulability of (nearly) every instant;
    the report's checks take those values instead of solving the same 12×12 eigenvalue
    problems again, and the report is the same as when they compute every one."""
    import dataclasses

    from prtv_bench.locomotion.checks import evaluate
    from prtv_bench.locomotion.rolling import roll

    polygons = strip([1.25, 1.25, 1.4, 1.5, 1.5, 1.3, 1.1, 1.1], distortion=0.1, seed=4)
    params = LocomotionParams()
    traj = roll(polygons, params)
    known = np.isfinite(traj.manipulability)
    assert known.mean() > 0.9
    reused = evaluate(traj, params, polygons).report()
    computed = evaluate(dataclasses.replace(traj, manipulability=None), params,
                        polygons).report()
    assert reused == computed
    direct = manipulability(traj.poses[known])
    np.testing.assert_allclose(traj.manipulability[known], direct, rtol=1e-9, atol=1e-12)


@needs_numba
@settings(max_examples=80, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), spread=st.sampled_from([0.0, 1e-3, 0.05, 0.5, 3.0]),
       res=st.sampled_from([0.005, 0.02, 0.1, 1e-19]), max_steps=st.sampled_from([2, 50, 2000]))
def test_compiled_move_samples_are_the_numpy_samples_bit_for_bit(seed, spread, res,
                                                                 max_steps):
    """The instants of a straight move (how many, and where) from the compiled loop are
    the numpy code's floats exactly, so a plan rolls the same with either; also where the
    move over the resolution passes 2^63 (res 1e-19), which compiled code once turned into
    two instants instead of max_steps."""
    from prtv_bench.locomotion import keyframes

    rng = np.random.default_rng(seed)
    p0 = regular_octahedron(1.25) + 0.1 * rng.standard_normal((6, 3))
    p1 = p0 + spread * rng.standard_normal((6, 3))
    got = kernels.move_samples(p0, p1, res, max_steps)
    with numpy_code("_samples"):
        want = keyframes.straight_samples(p0, p1, res, max_steps)
    assert got.shape == want.shape
    assert np.array_equal(got, want)


def test_every_kernel_compiles_where_numba_is_installed():
    """A kernel that fails to compile silently selects the numpy code (and skips the
    compiled-code tests): where numba is installed, as in CI, the compiled code must be
    what runs."""
    import importlib.util

    if importlib.util.find_spec("numba") is None:
        pytest.skip("numba is not installed")
    if os.environ.get("PRTV_BENCH_NUMBA", "1").strip().lower() in ("0", "false", "no", "off"):
        pytest.skip("PRTV_BENCH_NUMBA=0")
    assert kernels.backend() == "numba"


def _square_region(x0: float, y0: float, size: float):
    return halfplanes(np.array([[x0, y0], [x0 + size, y0], [x0 + size, y0 + size],
                                [x0, y0 + size]]))


@needs_numba
@settings(max_examples=80, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 40),
       overlap=st.floats(-0.5, 1.5))
def test_compiled_segment_cover_is_the_numpy_verdict(seed, count, overlap):
    """Whether member shadows lie in the union of two convex hulls (the direct lift's
    shadow check): the compiled loop's verdict is the numpy code's, on segments around two
    overlapping, touching or separate squares."""
    from prtv_bench.locomotion import keyframes

    rng = np.random.default_rng(seed)
    a = _square_region(0.0, 0.0, 1.0)
    b = _square_region(overlap, 0.2 * rng.standard_normal(), 1.0)
    starts = rng.uniform(-0.3, 2.3, size=(count, 2)) * [1.0, 0.6]
    ends = starts + 0.4 * rng.standard_normal((count, 2))
    got = kernels.segments_covered(starts, ends, a, b, 1e-9)
    with numpy_code("_union"):
        want = keyframes.segments_in_union(starts, ends, a, b)
    assert got == want


@needs_numba
@settings(max_examples=60, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), spread=st.sampled_from([0.0, 1e-3, 0.05, 0.5]),
       rise=st.sampled_from([0.0, 0.1, 0.3]), res=st.sampled_from([0.02, 0.1]))
def test_compiled_lift_times_are_the_numpy_times_bit_for_bit(seed, spread, rise, res):
    """The direct lift's candidate times (the largest member change between consecutive
    instants of a rise and a move across, summed) from the compiled loop, which does not
    build the instants, are the numpy code's floats, so the gait tries the heights in the
    same order with either backend and rolls the same plan."""
    from prtv_bench.locomotion import keyframes
    from prtv_bench.locomotion.direct_lift import lift_candidates

    rng = np.random.default_rng(seed)
    lift = regular_octahedron(1.25) + 0.1 * rng.standard_normal((6, 3))
    hover = lift + spread * rng.standard_normal((6, 3))
    heights = [0.0, rise, 0.2, 0.3]
    changes, offsets = kernels.lift_changes(lift, hover, 2, 1.25, heights, res, 200)
    for q, h in enumerate(heights):
        raised = lift.copy()
        raised[2, 2] = h * 1.25
        moves = ([(lift, raised)] if h else []) + [(raised, hover)]
        instants = np.concatenate([lift[None]] + [keyframes.straight_samples(p0, p1, res, 200)
                                                  for p0, p1 in moves])
        want = np.abs(np.diff(member_lengths(instants), axis=0)).max(axis=1)
        assert np.array_equal(changes[offsets[q]:offsets[q + 1]], want)
    compiled = lift_candidates(lift, hover, 2, 1.25, heights, res, 200)
    with numpy_code("_lift_chains"):
        fallback = lift_candidates(lift, hover, 2, 1.25, heights, res, 200)
    assert [(t, h) for t, h, _ in compiled] == [(t, h) for t, h, _ in fallback]
    assert [t for t, _, _ in compiled] == sorted(t for t, _, _ in compiled)


@needs_numba
@settings(max_examples=150, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(1, 7),
       kind=st.sampled_from(["random", "duplicates", "collinear", "grid", "zeros",
                             "huge"]))
def test_compiled_support_halfplanes_are_the_numpy_ones_bit_for_bit(seed, count, kind):
    """The half-planes of a support polygon and of the hull of two (the gait's support,
    transfer and shadow regions) from the compiled loop are the numpy code's floats, in
    its order, on random feet, repeated feet, collinear feet, feet on a grid (ties in the
    sort), signed zeros and feet near 1e300 (overflowing crosses, whose chain once wrote past
    its arrays); fewer than three distinct points are left to the numpy code."""
    from prtv_bench.locomotion import keyframes

    rng = np.random.default_rng(seed)
    pts = rng.uniform(-2.0, 2.0, size=(count, 2))
    if kind == "duplicates":
        pts = pts[rng.integers(0, count, size=count + 2)]
    elif kind == "collinear":
        pts = np.outer(rng.uniform(-1, 1, count), [1.0, 0.5]) + [0.3, -0.2]
    elif kind == "grid":
        pts = rng.integers(-1, 2, size=(count, 2)).astype(float)
    elif kind == "zeros":
        pts = rng.choice([-0.0, 0.0, 1.0], size=(count, 2))
    elif kind == "huge":        # crosses overflow to inf and NaN (a hostile plan file)
        pts = pts * 3e300
    got = kernels.hull_halfplanes(pts)
    with numpy_code("_halfplanes"), np.errstate(all="ignore"):
        want = keyframes.halfplanes(pts)
    if got is None:
        assert len({(float(x), float(y)) for x, y in pts}) < 3
        return
    assert got[0].shape == want[0].shape
    assert np.array_equal(got[0], want[0], equal_nan=True)
    assert np.array_equal(got[1], want[1], equal_nan=True)
    assert np.array_equal(np.signbit(got[0]), np.signbit(want[0]))      # -0.0 is not 0.0
    assert np.array_equal(np.signbit(got[1]), np.signbit(want[1]))
