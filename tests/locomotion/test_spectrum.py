"""The compiled extreme eigenvalues (spectrum.py) are LAPACK's to rounding, on the Gram
matrices the gait builds and on symmetric matrices in general, and hand over to LAPACK
where they cannot settle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prtv_bench.locomotion import kernels
from prtv_bench.locomotion.truss import MEMBERS, manipulability, regular_octahedron

needs_numba = pytest.mark.skipif(kernels.backend() != "numba",
                                 reason="numba is not available (the numpy code is in use)")

EPS = np.finfo(float).eps


def _extremes(matrix: np.ndarray) -> tuple[float, float, bool]:
    n = len(matrix)
    return kernels._extremes_jit(np.ascontiguousarray(matrix, dtype=float),
                                 np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n),
                                 np.empty(n))


def _gram(pose: np.ndarray) -> np.ndarray:
    vec = pose[MEMBERS[:, 1]] - pose[MEMBERS[:, 0]]
    unit = vec / np.linalg.norm(vec, axis=1)[:, None]
    return (unit @ unit.T) * kernels._SIGN


def _assert_lapack(matrix: np.ndarray, ulps: float = 16.0, settles: bool = True) -> bool:
    """The extremes agree with LAPACK's to ``ulps`` roundings of the largest |eigenvalue|
    (where the iteration settles; with ``settles`` it must); whether it settled."""
    low, high, ok = _extremes(matrix)
    assert ok or not settles
    if not ok:
        return False
    eig = np.linalg.eigvalsh(matrix)
    size = np.abs(eig).max()
    assert abs(low - eig[0]) <= ulps * EPS * size
    assert abs(high - eig[-1]) <= ulps * EPS * size
    return True


@needs_numba
def test_the_regular_octahedron_has_its_five_fold_smallest_eigenvalue():
    # RRᵀ of the regular octahedron: eigenvalues 1 (five times), 2 (three), 3 (three), 4
    gram = _gram(regular_octahedron(1.0))
    assert np.allclose(np.linalg.eigvalsh(gram), [1] * 5 + [2] * 3 + [3] * 3 + [4])
    _assert_lapack(gram)


@needs_numba
@settings(max_examples=200, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1),
       spread=st.sampled_from([0.0, 1e-9, 1e-6, 1e-3, 0.05, 0.3, 1.0]),
       scale=st.sampled_from([0.2, 1.0, 2.5]))
def test_the_gait_gram_matrices_get_lapacks_extremes(seed, spread, scale):
    rng = np.random.default_rng(seed)
    pose = regular_octahedron(scale) + spread * scale * rng.standard_normal((6, 3))
    _assert_lapack(_gram(pose))


@needs_numba
@settings(max_examples=200, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 12),
       clusters=st.integers(1, 4), magnitude=st.sampled_from([1e-6, 1.0, 1e6]),
       width=st.sampled_from([0.0, 1e-12, 1e-6, 1e-2]))
def test_any_symmetric_matrix_gets_lapacks_extremes(seed, n, clusters, magnitude, width):
    """Eigenvalues in a few clusters (exactly repeated when width is 0), of either sign, at
    any magnitude, in a random orthogonal basis: LAPACK's extremes, or the hand-over."""
    _assert_lapack(_clustered(np.random.default_rng(seed), n, clusters, magnitude, width),
                   ulps=32.0, settles=False)


@needs_numba
def test_the_hand_over_to_lapack_is_rare_even_for_repeated_eigenvalues():
    rng = np.random.default_rng(7)
    settled = [_assert_lapack(_clustered(rng, n, clusters, 1.0, width), ulps=32.0,
                              settles=False)
               for n in (3, 6, 12) for clusters in (1, 2, 4) for width in (0.0, 1e-9)
               for _ in range(20)]
    assert np.mean(settled) >= 0.98


def _clustered(rng, n: int, clusters: int, magnitude: float, width: float) -> np.ndarray:
    centres = rng.uniform(-1.0, 1.0, clusters)
    values = magnitude * (centres[rng.integers(0, clusters, n)]
                          + width * rng.standard_normal(n))
    basis, _ = np.linalg.qr(rng.standard_normal((n, n)))
    matrix = (basis * values) @ basis.T
    return 0.5 * (matrix + matrix.T)


@needs_numba
@settings(max_examples=150, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 12),
       magnitude=st.sampled_from([1e-150, 1e-30, 1e18, 1e30, 1e150]))
def test_matrices_of_any_magnitude_get_lapacks_extremes_or_go_to_lapack(seed, n,
                                                                        magnitude):
    """The threshold below which a pivot counts as zero is in the units of the
    eigenvalues: a threshold growing like the square of the matrix's size (a bug once)
    returned wrong extremes as settled from about 1e16 on."""
    rng = np.random.default_rng(seed)
    b = rng.standard_normal((n, n))
    _assert_lapack(magnitude * (b + b.T), ulps=32.0, settles=False)


#: a 5×5 matrix of five eigenvalues within 1e-15 of each other on which an iterate of the
#: search for λ_max landed exactly on the first diagonal entry (a zero pivot): the inertia
#: check once missed that point and returned an eigenvalue 941 roundings inside
_CLUSTER_5 = [
    [0.006693162305169755, 6.57226367275178e-16, -5.472926868593895e-16,
     1.441399367283072e-16, 8.771684167691863e-16],
    [6.57226367275178e-16, 0.006693162305168838, -5.885932256189919e-16,
     -1.0539284921581344e-17, 4.450255270707376e-16],
    [-5.472926868593895e-16, -5.885932256189919e-16, 0.006693162305169126,
     6.447380490521297e-17, -1.59955426683966e-16],
    [1.441399367283072e-16, -1.0539284921581344e-17, 6.447380490521297e-17,
     0.006693162305168774, 3.2179041490121033e-16],
    [8.771684167691863e-16, 4.450255270707376e-16, -1.59955426683966e-16,
     3.2179041490121033e-16, 0.006693162305169619]]


def _path(n: int) -> np.ndarray:
    return np.eye(n, k=1) + np.eye(n, k=-1)


@needs_numba
@pytest.mark.parametrize("matrix", [
    2e12 * np.eye(3) + 1e4 * _path(3),          # an iterate on a diagonal entry: zero pivot
    -(2e12 * np.eye(3) + 1e4 * _path(3)),
    np.array(_CLUSTER_5),
    np.diag([3.0, -1.0, 2.0, 2.0, 0.5]),         # already diagonal, repeated eigenvalues
    4.0 * np.eye(6) + _path(6),                  # already tridiagonal
    np.eye(12),                                  # one twelve-fold eigenvalue
], ids=["zero-pivot", "zero-pivot-negated", "cluster-5", "diagonal", "tridiagonal",
        "identity"])
def test_matrices_whose_pivots_vanish_get_lapacks_extremes(matrix):
    _assert_lapack(matrix, ulps=32.0)


@needs_numba
@pytest.mark.parametrize("matrix", [np.zeros((12, 12)), np.full((12, 12), np.nan),
                                    np.diag([np.inf] + [1.0] * 11)],
                         ids=["zeros", "nan", "inf"])
def test_degenerate_matrices_are_handed_to_lapack(matrix):
    assert not _extremes(matrix)[2]


@needs_numba
def test_a_collapsed_truss_has_zero_manipulability_in_both_backends():
    # every node at one point: no member has a direction, R is zero (the kernel asks LAPACK)
    poses = np.zeros((1, 6, 3))
    assert kernels.instant_metrics(poses)[4][0] == manipulability(poses)[0] == 0.0
