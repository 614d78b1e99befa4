"""Compiled inner loops of the keyframe gait: the constraint vector g(x) of a batch of poses.

:meth:`KeyframeProblem.values <prtv_bench.locomotion.keyframes.KeyframeProblem.values>` is
the innermost cost of rolling a plan: every SLSQP iteration, every finite-difference
Jacobian and every check of a straight move evaluates it on a handful of 6×3 poses, where
numpy spends most of its time in per-call overhead (~30 array operations per evaluation).
:func:`keyframe_values` computes the same vector in one compiled loop (numba), so one call
costs little more than its 12×12 eigenvalue problems (the manipulability), whose two
extremes come from :mod:`.spectrum` (0.57 of the time of LAPACK's ``dsyevd``, which
computes all twelve: ``benchmarks/eigen_speed.py``).

The formulas are those of the numpy code in :mod:`.keyframes`, term by term and in the same
order, so the two agree to rounding (``tests/locomotion/test_kernels.py`` compares them on
random poses). The numpy code stays the reference and the fallback:

- numba is imported on first use only (0.34-0.39 s, then 0.7-0.8 s to load these kernels
  from the cache, the locomotion package's own imports included), so commands that never
  roll a plan do not pay for it;
- ``PRTV_BENCH_NUMBA=0`` in the environment, a missing numba or a kernel that fails to
  compile selects the numpy code (logged once); the compiled code is cached on disk in a
  per-user folder keyed to the sources of every compiled module
  (:mod:`prtv_bench.numba_support`), or compiled anew in each process where no such folder
  can be written.
"""

from __future__ import annotations

import logging

import numpy as np

from prtv_bench.numba_support import njit, numba_disabled

log = logging.getLogger(__name__)

#: Order of the scalar limits passed to the kernel (see :func:`limit_vector`).
LIMIT_FIELDS = ("max_length_m", "min_length_m", "cos_min_angle", "cos_max_face",
                "min_manipulability", "min_member_distance_m", "com_margin_m",
                "min_height_m")

_EPS = 1e-12
_kernel = None          # the compiled function, once built
_state = "unset"        # "unset" | "numba" | "numpy"


def limit_vector(limits) -> np.ndarray:
    """The fields of a :class:`~.keyframes.Limits` as a float array, in LIMIT_FIELDS order."""
    return np.array([getattr(limits, name) for name in LIMIT_FIELDS], dtype=float)


def backend() -> str:
    """``"numba"`` when the compiled kernel is used, else ``"numpy"`` (decided on first
    call, see the module docstring)."""
    _ensure()
    return _state


def _ensure() -> None:
    global _kernel, _state
    if _state != "unset":
        return
    if numba_disabled():
        _state = "numpy"
        log.info("PRTV_BENCH_NUMBA=0: the keyframe constraints use the numpy code")
        return
    try:
        _kernel = _build()
        _state = "numba"
    except Exception as err:  # noqa: BLE001 - any failure to import or compile: fall back
        _state = "numpy"
        log.warning("numba kernel unavailable (%s: %s); the keyframe constraints use the "
                    "numpy code", type(err).__name__, err)


def keyframe_values(poses: np.ndarray, members: np.ndarray, triples: np.ndarray,
                    face: np.ndarray, pairs: np.ndarray, free: np.ndarray,
                    weights: np.ndarray, support_n: np.ndarray, support_c: np.ndarray,
                    region_n: np.ndarray, region_c: np.ndarray, limits: np.ndarray,
                    scale: float, size: int) -> np.ndarray | None:
    """(K, size) constraint values of (K, 6, 3) ``poses`` from the compiled kernel, or None
    when the numpy code is in use (the caller then computes them itself).

    ``members``: member numbers with a free end; ``triples``: (n, 3) angle triples (node,
    end, end) with a free node; ``face``: which of them lie in a face; ``pairs``: (n, 2)
    member numbers of the non-adjacent pairs with a free end; ``free``: free node numbers;
    ``limits``: :func:`limit_vector`; ``scale``: L̂ of the problem (lengths are returned in
    units of it).
    """
    _ensure()
    if _kernel is None:
        return None
    out = np.empty((len(poses), size))
    _kernel(np.ascontiguousarray(poses, dtype=np.float64), members, triples, face, pairs,
            free, weights, support_n, support_c, region_n, region_c, limits, float(scale),
            _SIGN, _MEMBER_ENDS, out, -np.inf, np.empty(len(poses)))
    return out


def first_violation(poses: np.ndarray, members: np.ndarray, triples: np.ndarray,
                    face: np.ndarray, pairs: np.ndarray, free: np.ndarray,
                    weights: np.ndarray, support_n: np.ndarray, support_c: np.ndarray,
                    region_n: np.ndarray, region_c: np.ndarray, limits: np.ndarray,
                    scale: float, size: int, tol: float
                    ) -> tuple[int, np.ndarray] | None:
    """(the first pose (index) with a constraint value below ``-tol``, -1 when none has
    one; the manipulability of every pose, NaN past that pose) from the compiled kernel,
    which stops at that pose (a move that fails is mostly known to fail after a fraction
    of its instants); None when the numpy code is in use. The verdict is that of
    :func:`keyframe_values` on the whole batch."""
    _ensure()
    if _kernel is None:
        return None
    out = np.empty((len(poses), size))
    manip = np.full(len(poses), np.nan)
    done = _kernel(np.ascontiguousarray(poses, dtype=np.float64), members, triples, face,
                   pairs, free, weights, support_n, support_c, region_n, region_c, limits,
                   float(scale), _SIGN, _MEMBER_ENDS, out, -float(tol), manip)
    if done < len(poses) or (len(poses) and out[done - 1].min() < -tol):
        return done - 1, manip
    return -1, manip


def instant_metrics(poses: np.ndarray, manipulability: np.ndarray | None = None
                    ) -> tuple[np.ndarray, ...] | None:
    """Per instant of (T, 6, 3) ``poses``: smallest node angle (deg) and its ANGLE_TRIPLES
    index, largest face angle (deg) and its index, manipulability σ_min/σ_max, smallest
    distance between non-adjacent members and its NONADJACENT_PAIRS index, the (T, 12)
    member lengths (truss.member_lengths' floats); None when the numpy code is in use.
    ``manipulability`` (T,): values already known (NaN: compute), taken as they are."""
    _ensure()
    if _metrics is None:
        return None
    count = len(poses)
    out_f = np.empty((4, count))
    out_i = np.empty((3, count), dtype=np.int64)
    lengths = np.empty((count, 12))
    known = (np.full(count, np.nan) if manipulability is None
             else np.ascontiguousarray(manipulability, dtype=np.float64))
    _metrics(np.ascontiguousarray(poses, dtype=np.float64), _TRIPLES, _FACE, _PAIRS, _SIGN,
             _MEMBER_ENDS, out_f, out_i, known, lengths)
    return out_f[0], out_i[0], out_f[1], out_i[1], out_f[2], out_f[3], out_i[2], lengths


def move_samples(p0: np.ndarray, p1: np.ndarray, res: float,
                 max_steps: int) -> np.ndarray | None:
    """:func:`~.keyframes.straight_samples` from the compiled loop (the same floats), or
    None when the numpy code is in use or a pose is not finite (the numpy code then
    decides what happens)."""
    _ensure()
    if _samples is None:
        return None
    p0 = np.ascontiguousarray(p0, dtype=np.float64)
    p1 = np.ascontiguousarray(p1, dtype=np.float64)
    count = _sample_count(p0, p1, float(res), int(max_steps), _MEMBER_ENDS)
    if count < 0:
        return None
    out = np.empty((count, 6, 3))
    _samples(p0, p1, count, out)
    return out


def lift_changes(lift: np.ndarray, hover: np.ndarray, rear: int, length_m: float,
                 heights: list[float], res: float, max_steps: int
                 ) -> tuple[np.ndarray, np.ndarray] | None:
    """For every rise height h of the direct lift (:func:`.direct_lift.lift_candidates`),
    the largest member change between consecutive instants of ``lift`` followed by the
    :func:`~.keyframes.straight_samples` of its rise and of its move across: the same floats
    as ``np.abs(np.diff(member_lengths(...), axis=0)).max(axis=1)`` of those instants,
    without building them, all heights in one compiled call (flat, height q's at
    ``offsets[q]:offsets[q + 1]``); None when the numpy code is in use or a pose is not
    finite."""
    _ensure()
    if _lift_chains is None:
        return None
    out = np.empty(2 * int(max_steps) * len(heights))
    offsets = np.empty(len(heights) + 1, dtype=np.int64)
    c = np.ascontiguousarray
    if not _lift_chains(c(lift, dtype=np.float64), c(hover, dtype=np.float64), int(rear),
                        float(length_m), np.array(heights, dtype=np.float64), float(res),
                        int(max_steps), _MEMBER_ENDS, out, offsets):
        return None
    return out, offsets


def hull_halfplanes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`~.keyframes.halfplanes` compiled (the same floats); None: use the numpy code."""
    _ensure()
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if _halfplanes is None or not np.isfinite(pts).all():   # (NaN: the numpy code's sort)
        return None
    normal, offset = np.empty((2 * len(pts), 2)), np.empty(2 * len(pts))  # see _py
    count = _halfplanes(pts, normal, offset)
    return None if count < 0 else (normal[:count], offset[:count])


def segments_covered(starts: np.ndarray, ends: np.ndarray, region_a, region_b,
                     eps: float) -> bool | None:
    """:func:`~.keyframes.segments_in_union` from the compiled loop, or None when the
    numpy code is in use."""
    _ensure()
    if _union is None:
        return None
    c = np.ascontiguousarray
    return bool(_union(c(starts, dtype=np.float64), c(ends, dtype=np.float64),
                       c(region_a[0], dtype=np.float64), c(region_a[1], dtype=np.float64),
                       c(region_b[0], dtype=np.float64), c(region_b[1], dtype=np.float64),
                       float(eps)))


def _sign_matrix() -> np.ndarray:
    """±1/0 pattern of RRᵀ (12×12): +1 where two members share their first or their second
    end, −1 where one's first end is the other's second (the numpy code's ``sign``)."""
    from prtv_bench.locomotion.truss import MEMBERS

    ends = MEMBERS
    same_a = ends[:, 0][:, None] == ends[None, :, 0]
    same_b = ends[:, 1][:, None] == ends[None, :, 1]
    a_b = ends[:, 0][:, None] == ends[None, :, 1]
    b_a = ends[:, 1][:, None] == ends[None, :, 0]
    return np.ascontiguousarray(same_a.astype(float) + same_b - a_b - b_a)


def _member_ends() -> np.ndarray:
    from prtv_bench.locomotion.truss import MEMBERS

    return np.ascontiguousarray(MEMBERS, dtype=np.int64)


def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from prtv_bench.locomotion.truss import ANGLE_TRIPLES, FACE_ANGLE_MASK, NONADJACENT_PAIRS

    return (np.ascontiguousarray(ANGLE_TRIPLES, dtype=np.int64),
            np.ascontiguousarray(FACE_ANGLE_MASK, dtype=np.bool_),
            np.ascontiguousarray(NONADJACENT_PAIRS, dtype=np.int64))


_SIGN = _sign_matrix()
#: the ±1/0 sign pattern of RRᵀ (never written; the numpy code of keyframes.py uses it too)
GRAM_SIGN = _SIGN
_MEMBER_ENDS = _member_ends()
_TRIPLES, _FACE, _PAIRS = _tables()
_metrics = None         # the compiled _metrics_py, once built
_samples = None         # the compiled move_kernels._samples_py, once built
_sample_count = None    # the compiled move_kernels._sample_count_py, once built
#: the compiled move_kernels._union_py, _lift_chains_py, _halfplanes_py, once built
_union = _lift_chains = _halfplanes = None


def _build():
    """Import numba and compile the kernel (cached on disk, see numba_support.njit)."""
    global _seg_jit, _metrics, _manip_jit, _extremes_jit
    global _samples, _sample_count, _union, _lift_chains, _halfplanes
    jit = njit
    import prtv_bench.locomotion.move_kernels as moves  # the module: its callees are set
    _seg_jit = jit(_segment_distance_py)
    _extremes_jit = _spectrum_kernel(jit)
    _manip_jit = jit(_manipulability_py)
    kernel = jit(_values_py)
    _warm_up(kernel)
    metrics = jit(_metrics_py)
    metrics(np.zeros((1, 6, 3)), _TRIPLES, _FACE, _PAIRS, _SIGN, _MEMBER_ENDS,
            np.empty((4, 1)), np.empty((3, 1), dtype=np.int64), np.full(1, np.nan),
            np.empty((1, 12)))
    _metrics = metrics
    # callees first, as module globals of move_kernels (compiled code reads them there)
    moves._lengths_jit = jit(moves._lengths_py)
    moves._largest_change_jit = jit(moves._largest_change_py)
    moves._lerp_jit = jit(moves._lerp_py)
    moves._interval_jit = jit(moves._interval_py)
    moves._cross_jit = jit(moves._cross_py)
    count, samples = jit(moves._sample_count_py), jit(moves._samples_py)
    moves._sample_count_jit, moves._chain_jit = count, jit(moves._chain_py)
    chains = jit(moves._lift_chains_py)
    pose = np.zeros((6, 3))
    samples(pose, pose, count(pose, pose, 1.0, 2, _MEMBER_ENDS), np.empty((2, 6, 3)))
    chains(pose, pose, 2, 1.0, np.array([0.0, 0.1]), 1.0, 2, _MEMBER_ENDS, np.empty(8),
           np.empty(3, dtype=np.int64))
    _sample_count, _samples, _lift_chains = count, samples, chains
    halfplanes = jit(moves._halfplanes_py)
    halfplanes(np.eye(3)[:, :2].copy(), np.empty((3, 2)), np.empty(3))
    union = jit(moves._union_py)
    square = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    union(np.zeros((1, 2)), np.zeros((1, 2)), square, np.ones(4), square, np.ones(4), 1e-9)
    _union, _halfplanes = union, halfplanes
    return kernel


#: the compiled _segment_distance_py, _manipulability_py and
#: spectrum.extreme_eigenvalues, which the compiled kernels call (set by _build)
_seg_jit = _manip_jit = _extremes_jit = None


def _spectrum_kernel(jit):
    """spectrum.extreme_eigenvalues compiled, with its helpers compiled in its module
    first (it calls them by their module-level names)."""
    import prtv_bench.locomotion.spectrum as spectrum  # the module, not the package

    for name in ("_pivot_sums", "_tridiagonalize", "_laguerre"):      # callees first
        fn = getattr(spectrum, name)
        setattr(spectrum, name, jit(getattr(fn, "py_func", fn)))
    fn = spectrum.extreme_eigenvalues
    return jit(getattr(fn, "py_func", fn))


def _values_py(poses, members, triples, face, pairs, free, weights, sup_n, sup_c, reg_n,
           reg_c, lim, s, sign, ends, out, stop_below, manip):
    """Rows of g for the poses, in order; returns how many were computed: all of them, or
    (when a row has a value below ``stop_below``, -inf: never) up to that row. ``manip``
    receives each pose's manipulability itself (checks.evaluate reuses it)."""
    n_pose = poses.shape[0]
    n_mem = members.shape[0]
    n_tri = triples.shape[0]
    n_pair = pairs.shape[0]
    n_free = free.shape[0]
    max_len, min_len = lim[0], lim[1]
    cos_min, cos_face = lim[2], lim[3]
    min_manip, min_dist = lim[4], lim[5]
    com_margin, min_height = lim[6], lim[7]
    n_face = 0
    for t in range(n_tri):
        if face[t]:
            n_face += 1
    vec = np.empty((n_pose, 12, 3))
    length = np.empty((n_pose, 12))
    for k in range(n_pose):
        for m in range(12):
            i, j = ends[m, 0], ends[m, 1]
            x = poses[k, j, 0] - poses[k, i, 0]
            y = poses[k, j, 1] - poses[k, i, 1]
            z = poses[k, j, 2] - poses[k, i, 2]
            vec[k, m, 0] = x
            vec[k, m, 1] = y
            vec[k, m, 2] = z
            length[k, m] = np.sqrt(x * x + y * y + z * z)
    # member-distance pairs: the bounding-sphere bound for every pose, the exact
    # distance for the pairs near in any pose of the batch (as the numpy code does)
    bound = np.empty((n_pose, n_pair))
    near = np.zeros(n_pair, dtype=np.bool_)
    for k in range(n_pose):
        for q in range(n_pair):
            m1, m2 = pairs[q, 0], pairs[q, 1]
            cx = 0.5 * (poses[k, ends[m1, 0], 0] + poses[k, ends[m1, 1], 0]) - 0.5 * (
                poses[k, ends[m2, 0], 0] + poses[k, ends[m2, 1], 0])
            cy = 0.5 * (poses[k, ends[m1, 0], 1] + poses[k, ends[m1, 1], 1]) - 0.5 * (
                poses[k, ends[m2, 0], 1] + poses[k, ends[m2, 1], 1])
            cz = 0.5 * (poses[k, ends[m1, 0], 2] + poses[k, ends[m1, 1], 2]) - 0.5 * (
                poses[k, ends[m2, 0], 2] + poses[k, ends[m2, 1], 2])
            b = np.sqrt(cx * cx + cy * cy + cz * cz) - 0.5 * (length[k, m1]
                                                              + length[k, m2])
            bound[k, q] = b
            if b < min_dist + 0.25 * s:
                near[q] = True
    gram = np.empty((12, 12))
    unit = np.empty((12, 3))
    scratch = np.empty((12, 12))
    rows = np.empty((4, 12))
    for k in range(n_pose):
        col = 0
        for q in range(n_mem):
            out[k, col + q] = (max_len - length[k, members[q]]) / s
        col += n_mem
        for q in range(n_mem):
            out[k, col + q] = (length[k, members[q]] - min_len) / s
        col += n_mem
        fcol = col + n_tri
        f_at = 0
        for t in range(n_tri):
            o, a, b = triples[t, 0], triples[t, 1], triples[t, 2]
            ax = poses[k, a, 0] - poses[k, o, 0]
            ay = poses[k, a, 1] - poses[k, o, 1]
            az = poses[k, a, 2] - poses[k, o, 2]
            bx = poses[k, b, 0] - poses[k, o, 0]
            by = poses[k, b, 1] - poses[k, o, 1]
            bz = poses[k, b, 2] - poses[k, o, 2]
            den = np.sqrt((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz))
            if den < 1e-12:
                den = 1e-12
            c = (ax * bx + ay * by + az * bz) / den
            out[k, col + t] = cos_min - c
            if face[t]:
                out[k, fcol + f_at] = c - cos_face
                f_at += 1
        col = fcol + n_face
        for m in range(12):
            ln = length[k, m]
            if ln < 1e-12:
                ln = 1e-12
            unit[m, 0] = vec[k, m, 0] / ln
            unit[m, 1] = vec[k, m, 1] / ln
            unit[m, 2] = vec[k, m, 2] / ln
        value = _manip_jit(unit, sign, gram, scratch, rows)
        manip[k] = value
        out[k, col] = value - min_manip
        col += 1
        for q in range(n_pair):
            if near[q]:
                m1, m2 = pairs[q, 0], pairs[q, 1]
                d = _seg_jit(poses, k, ends[m1, 0], ends[m1, 1], ends[m2, 0], ends[m2, 1])
            else:
                d = bound[k, q]
            out[k, col + q] = (d - min_dist) / s
        col += n_pair
        gx = 0.0
        gy = 0.0
        for n in range(6):
            gx += weights[n] * poses[k, n, 0]
            gy += weights[n] * poses[k, n, 1]
        for h in range(sup_c.shape[0]):
            out[k, col + h] = (sup_c[h] - (gx * sup_n[h, 0] + gy * sup_n[h, 1])
                               - com_margin) / s
        col += sup_c.shape[0]
        n_reg = reg_c.shape[0]
        for f in range(n_free):
            px = poses[k, free[f], 0]
            py = poses[k, free[f], 1]
            for h in range(n_reg):
                out[k, col + f * n_reg + h] = (reg_c[h] - (px * reg_n[h, 0]
                                                           + py * reg_n[h, 1])) / s
        col += n_free * n_reg
        for f in range(n_free):
            out[k, col + f] = (poses[k, free[f], 2] - min_height) / s
        if stop_below > -np.inf:
            for c in range(out.shape[1]):
                if out[k, c] < stop_below:
                    return k + 1
    return n_pose


def _metrics_py(poses, triples, face, pairs, sign, ends, out_f, out_i, known, lengths):
    """The per-instant metrics of :func:`instant_metrics` (truss.node_angles_deg,
    truss.manipulability and truss.member_distances, reduced to their extremes, and
    truss.member_lengths into ``lengths``); the manipulability is ``known[k]`` where that
    is not NaN (the gait's checks computed it from the same pose with the same
    operations)."""
    unit = np.empty((12, 3))
    gram = np.empty((12, 12))
    scratch = np.empty((12, 12))
    rows = np.empty((4, 12))
    mid = np.empty((12, 3))
    half = np.empty(12)
    for k in range(poses.shape[0]):
        # the smallest node angle is that of the largest cosine (arccos is decreasing): one
        # arccos per extreme instead of one per angle, the same value
        best_cos = -np.inf
        best_angle_at = 0
        face_cos = np.inf
        best_face_at = 0
        for t in range(triples.shape[0]):
            o, a, b = triples[t, 0], triples[t, 1], triples[t, 2]
            ax = poses[k, a, 0] - poses[k, o, 0]
            ay = poses[k, a, 1] - poses[k, o, 1]
            az = poses[k, a, 2] - poses[k, o, 2]
            bx = poses[k, b, 0] - poses[k, o, 0]
            by = poses[k, b, 1] - poses[k, o, 1]
            bz = poses[k, b, 2] - poses[k, o, 2]
            den = np.sqrt(ax * ax + ay * ay + az * az) * np.sqrt(bx * bx + by * by + bz * bz)
            if den < 1e-12:
                den = 1e-12
            c = (ax * bx + ay * by + az * bz) / den
            c = -1.0 if c < -1.0 else (1.0 if c > 1.0 else c)
            if c > best_cos:
                best_cos = c
                best_angle_at = t
            if face[t] and c < face_cos:
                face_cos = c
                best_face_at = t
        out_f[0, k] = np.degrees(np.arccos(best_cos))
        out_i[0, k] = best_angle_at
        out_f[1, k] = np.degrees(np.arccos(face_cos)) if face_cos < np.inf else -np.inf
        out_i[1, k] = best_face_at
        for m in range(12):
            i, j = ends[m, 0], ends[m, 1]
            x = poses[k, j, 0] - poses[k, i, 0]
            y = poses[k, j, 1] - poses[k, i, 1]
            z = poses[k, j, 2] - poses[k, i, 2]
            ln = np.sqrt(x * x + y * y + z * z)
            lengths[k, m] = ln
            half[m] = 0.5 * ln
            mid[m, 0] = 0.5 * (poses[k, i, 0] + poses[k, j, 0])
            mid[m, 1] = 0.5 * (poses[k, i, 1] + poses[k, j, 1])
            mid[m, 2] = 0.5 * (poses[k, i, 2] + poses[k, j, 2])
            if ln < 1e-12:
                ln = 1e-12
            unit[m, 0] = x / ln
            unit[m, 1] = y / ln
            unit[m, 2] = z / ln
        if known[k] == known[k]:          # not NaN
            out_f[2, k] = known[k]
        else:
            out_f[2, k] = _manip_jit(unit, sign, gram, scratch, rows)
        # a pair whose bounding spheres (midpoint, half length) are farther apart than the
        # nearest pair so far cannot be nearer: its exact distance is not needed (the slack
        # keeps rounding of the bound from skipping a pair that ties)
        best_dist = np.inf
        best_dist_at = 0
        for q in range(pairs.shape[0]):
            m1, m2 = pairs[q, 0], pairs[q, 1]
            cx = mid[m1, 0] - mid[m2, 0]
            cy = mid[m1, 1] - mid[m2, 1]
            cz = mid[m1, 2] - mid[m2, 2]
            bound = np.sqrt(cx * cx + cy * cy + cz * cz) - (half[m1] + half[m2])
            if bound > best_dist * (1.0 + 1e-9) + 1e-12:
                continue
            d = _seg_jit(poses, k, ends[m1, 0], ends[m1, 1], ends[m2, 0], ends[m2, 1])
            if d < best_dist:
                best_dist = d
                best_dist_at = q
        out_f[3, k] = best_dist
        out_i[2, k] = best_dist_at


def _manipulability_py(unit, sign, gram, scratch, rows):
    """σ_min/σ_max of R from the members' unit vectors (12, 3): the square root of the
    ratio of the extreme eigenvalues of RRᵀ, built in ``gram`` (12, 12) from ``sign`` (the
    numpy code's _manipulability, one pose). The eigenvalues come from
    :func:`.spectrum.extreme_eigenvalues` (``scratch`` (12, 12) and ``rows`` (4, 12) are
    its work space), or from LAPACK where that does not settle."""
    for i in range(12):
        for j in range(12):
            gram[i, j] = (unit[i, 0] * unit[j, 0] + unit[i, 1] * unit[j, 1]
                          + unit[i, 2] * unit[j, 2]) * sign[i, j]
    low, high, ok = _extremes_jit(gram, scratch, rows[0], rows[1], rows[2], rows[3])
    if not ok:
        eig = np.linalg.eigvalsh(gram)
        low, high = eig[0], eig[11]
    lo = low if low > 0.0 else 0.0
    hi = high if high > 1e-12 else 1e-12
    return np.sqrt(lo / hi)


def _segment_distance_py(poses, k, n1, m1, n2, m2):
    # Ericson, Real-Time Collision Detection 5.1.9: truss.segment_distances of members n1-m1
    # and n2-m2 of pose k, read in place (views of the ends cost as much as the arithmetic)
    p1x, p1y, p1z = poses[k, n1, 0], poses[k, n1, 1], poses[k, n1, 2]
    q1x, q1y, q1z = poses[k, m1, 0], poses[k, m1, 1], poses[k, m1, 2]
    p2x, p2y, p2z = poses[k, n2, 0], poses[k, n2, 1], poses[k, n2, 2]
    q2x, q2y, q2z = poses[k, m2, 0], poses[k, m2, 1], poses[k, m2, 2]
    eps = 1e-12
    d1x, d1y, d1z = q1x - p1x, q1y - p1y, q1z - p1z
    d2x, d2y, d2z = q2x - p2x, q2y - p2y, q2z - p2z
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    a_safe = a if a > eps else eps
    e_safe = e if e > eps else eps
    denom = a * e - b * b
    ae = a * e if a * e > eps else eps
    if denom > eps * ae:
        sv = (b * f - c * e) / (denom if denom > eps else eps)
        sv = 0.0 if sv < 0.0 else (1.0 if sv > 1.0 else sv)
    else:
        sv = 0.0
    t = (b * sv + f) / e_safe
    if t < 0.0:
        sv = -c / a_safe
        sv = 0.0 if sv < 0.0 else (1.0 if sv > 1.0 else sv)
    elif t > 1.0:
        sv = (b - c) / a_safe
        sv = 0.0 if sv < 0.0 else (1.0 if sv > 1.0 else sv)
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    if a <= eps:
        sv = 0.0
    if e <= eps:
        t = 0.0
    if a <= eps and e > eps:
        t = f / e_safe
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    if e <= eps and a > eps:
        sv = -c / a_safe
        sv = 0.0 if sv < 0.0 else (1.0 if sv > 1.0 else sv)
    dx = (p1x + d1x * sv) - (p2x + d2x * t)
    dy = (p1y + d1y * sv) - (p2y + d2y * t)
    dz = (p1z + d1z * sv) - (p2z + d2z * t)
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def warm_up_problem() -> tuple:
    """The kernel's problem arguments (members … limits, as KeyframeProblem passes them) and
    its row count for the first three nodes fixed, the other three free: a real call's
    argument types, for compiling (:func:`_warm_up`, ``sqp._warm_up``)."""
    from prtv_bench.locomotion.truss import ANGLE_TRIPLES, FACE_ANGLE_MASK, NONADJACENT_PAIRS

    triples = np.ascontiguousarray(ANGLE_TRIPLES, dtype=np.int64)
    face = np.ascontiguousarray(FACE_ANGLE_MASK, dtype=np.bool_)
    pairs = np.ascontiguousarray(NONADJACENT_PAIRS, dtype=np.int64)
    halfn, halfc = np.zeros((3, 2)), np.ones(3)
    size = 24 + len(triples) + int(face.sum()) + 1 + len(pairs) + 3 + 9 + 3
    return ((np.arange(12, dtype=np.int64), triples, face, pairs, np.arange(3, 6, dtype=np.int64),
             np.full(6, 1 / 6), halfn, halfc, halfn, halfc, np.zeros(len(LIMIT_FIELDS))), size)


def _warm_up(kernel) -> None:
    """Compile (or load from the cache) with the argument types of a real call."""
    args, size = warm_up_problem()
    kernel(np.zeros((1, 6, 3)), *args, 1.0, _SIGN, _MEMBER_ENDS, np.empty((1, size)), -np.inf,
           np.empty(1))
