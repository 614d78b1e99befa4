"""Compiled inner loops of the keyframe gait's moves (see :mod:`.kernels`, which compiles
them with numba and keeps the numpy code as the fallback): the instants of a straight move
and whether member shadows lie in the union of two convex hulls. Plain Python here; each
performs the numpy code's operations in its order, so the two give the same floats and
verdicts (tests/locomotion/test_kernels.py)."""

from __future__ import annotations

import numpy as np

#: the compiled callees of the loops below (_interval_py, _cross_py, _lengths_py,
#: _largest_change_py, _lerp_py; set by kernels._build before it compiles their callers)
_interval_jit = _cross_jit = _lengths_jit = _largest_change_jit = _lerp_jit = None
#: the compiled _sample_count_py and _chain_py, which _lift_chains_py calls (set likewise)
_sample_count_jit = _chain_jit = None


def _sample_count_py(p0, p1, res, max_steps, ends):
    """How many instants straight_samples puts on the move p0 → p1 (-1: not finite); the
    numpy code's operations in its order (largest node displacement, largest change of a
    member length, each length the square root of x² + y² + z² summed left to right)."""
    disp = 0.0
    for i in range(6):
        for c in range(3):
            v = abs(p1[i, c] - p0[i, c])
            if not v <= disp:
                disp = v
    l0 = np.empty(12)
    l1 = np.empty(12)
    _lengths_jit(p0, ends, l0)
    _lengths_jit(p1, ends, l1)
    change = _largest_change_jit(l1, l0)
    top = disp if disp > change else change
    ratio = top / res
    if not (np.isfinite(disp) and np.isfinite(change) and np.isfinite(ratio)):
        return -1
    if ratio >= max_steps:      # (int() of a ratio past 2^63 is undefined in compiled code)
        return max_steps
    count = int(np.ceil(ratio))
    if count < 2:
        count = 2
    if count > max_steps:
        count = max_steps
    return count


def _lerp_py(p0, p1, k, count, pose):
    """Instant k of ``count`` on the move p0 → p1 into ``pose``: p0 + λ (p1 − p0) with
    λ = (k + 1)·(1/count), the last 1, as numpy's linspace computes them."""
    lam = (k + 1) * (1.0 / count) if k < count - 1 else 1.0
    for i in range(6):
        for c in range(3):
            pose[i, c] = p0[i, c] + lam * (p1[i, c] - p0[i, c])


def _samples_py(p0, p1, count, out):
    """The ``count`` instants of the move p0 → p1 (p0 excluded) into ``out``."""
    for k in range(count):
        _lerp_jit(p0, p1, k, count, out[k])


def _lengths_py(pose, ends, out):
    """truss.member_lengths of one pose into ``out`` (x² + y² + z² left to right)."""
    for m in range(12):
        i, j = ends[m, 0], ends[m, 1]
        x = pose[j, 0] - pose[i, 0]
        y = pose[j, 1] - pose[i, 1]
        z = pose[j, 2] - pose[i, 2]
        out[m] = np.sqrt(x * x + y * y + z * z)


def _largest_change_py(a, b):
    """max |a − b| over the 12 members (NaN when one is NaN, as numpy's max)."""
    top = 0.0
    for m in range(12):
        change = abs(a[m] - b[m])
        if not change <= top:
            top = change
    return top


def _chain_py(p0, p1, count, prev, out, at, ends):
    """The largest member change between consecutive instants of the straight move p0 → p1
    (``count`` instants, placed by _lerp_py as _samples_py places them), written to ``out[at:at +
    count]``; ``prev`` holds the member lengths of the instant before the first (p0, or the
    last instant of the move before) and receives those of the last; returns ``at +
    count``. The same floats as the numpy code (truss.member_lengths of the samples, then
    np.diff, abs and max)."""
    pose = np.empty((6, 3))
    lengths = np.empty(12)
    for k in range(count):
        _lerp_jit(p0, p1, k, count, pose)
        _lengths_jit(pose, ends, lengths)
        out[at + k] = _largest_change_jit(lengths, prev)
        prev[:] = lengths
    return at + count


def _lift_chains_py(lift, hover, rear, length, heights, res, max_steps, ends, out, offsets):
    """_chain_py over the moves of every direct-lift candidate (direct_lift.lift_candidates):
    for height h = ``heights[q]``, the rise ``lift`` → raised (``lift`` with node ``rear``
    at z = h·``length``; none for h = 0), then raised → ``hover``, both from the lengths
    of ``lift``, into ``out[offsets[q]:offsets[q + 1]]``; returns False when a move is not
    finite (the numpy code handles it). ``out`` holds 2·``max_steps`` per height."""
    raised = np.empty((6, 3))
    prev = np.empty(12)
    at = 0
    offsets[0] = 0
    for q in range(heights.shape[0]):
        h = heights[q]
        raised[:, :] = lift
        raised[rear, 2] = h * length
        _lengths_jit(lift, ends, prev)
        if h > 0:
            count = _sample_count_jit(lift, raised, res, max_steps, ends)
            if count < 0:
                return False
            at = _chain_jit(lift, raised, count, prev, out, at, ends)
        count = _sample_count_jit(raised, hover, res, max_steps, ends)
        if count < 0:
            return False
        at = _chain_jit(raised, hover, count, prev, out, at, ends)
        offsets[q + 1] = at
    return True


def _cross_py(ox, oy, ax, ay, bx, by):
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def _halfplanes_py(points, normal, offset):
    """keyframes.halfplanes of (n, 2) ``points`` into ``normal`` (m, 2) and ``offset``
    (m,), m ≥ 2n − 2: the convex hull by Andrew's monotone chain over the points sorted (x, then y)
    with exact duplicates dropped, its edges' outward unit normals and offsets, with the
    numpy code's operations; returns the number of edges (-1: fewer than three distinct
    points, or more edges than ``offset`` holds, which the numpy code handles). Crosses
    that overflow (feet near 1e300) pop nothing, so a chain can hold up to 2n − 2 edges."""
    n = points.shape[0]
    order = np.arange(n)
    for i in range(1, n):           # insertion sort (stable), lexicographic
        j = i
        while j > 0:
            a, b = order[j - 1], order[j]
            if points[a, 0] > points[b, 0] or (points[a, 0] == points[b, 0]
                                               and points[a, 1] > points[b, 1]):
                order[j - 1], order[j] = b, a
                j -= 1
            else:
                break
    px = np.empty(n)
    py = np.empty(n)
    m = 0
    for i in range(n):
        x, y = points[order[i], 0], points[order[i], 1]
        if m > 0 and px[m - 1] == x and py[m - 1] == y:
            continue
        px[m], py[m] = x, y
        m += 1
    if m < 3:
        return -1
    hx = np.empty(2 * m)
    hy = np.empty(2 * m)
    k = 0
    for i in range(m):                      # lower chain
        while k >= 2 and _cross_jit(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1], px[i],
                                    py[i]) <= 0:
            k -= 1
        hx[k], hy[k] = px[i], py[i]
        k += 1
    lower = k - 1
    ux = np.empty(m)
    uy = np.empty(m)
    k = 0
    for i in range(m - 1, -1, -1):          # upper chain
        while k >= 2 and _cross_jit(ux[k - 2], uy[k - 2], ux[k - 1], uy[k - 1], px[i],
                                    py[i]) <= 0:
            k -= 1
        ux[k], uy[k] = px[i], py[i]
        k += 1
    for i in range(k - 1):
        hx[lower + i], hy[lower + i] = ux[i], uy[i]
    count = lower + k - 1
    if count > offset.shape[0]:             # (compiled code does not check bounds)
        return -1
    for e in range(count):
        nxt = e + 1 if e + 1 < count else 0
        nx = hy[nxt] - hy[e]                # (edge_y, -edge_x): outward for a CCW hull
        ny = -(hx[nxt] - hx[e])
        length = np.sqrt(nx * nx + ny * ny)
        if not length >= 1e-12:             # np.maximum(length, _EPS)
            length = 1e-12 if length == length else length
        normal[e, 0] = nx / length
        normal[e, 1] = ny / length
        offset[e] = (0.0 + normal[e, 0] * hx[e]) + normal[e, 1] * hy[e]  # numpy's sum
    return count


def _interval_py(px, py, qx, qy, normal, offset):
    """inside_interval of one segment: its [lo, hi] in the region N x <= c (lo > hi:
    none of it), with the numpy code's operations."""
    lo = -np.inf
    hi = np.inf
    outside = False
    for h in range(offset.shape[0]):
        a = px * normal[h, 0] + py * normal[h, 1]
        b = (qx - px) * normal[h, 0] + (qy - py) * normal[h, 1]
        room = offset[h] - a
        if b < 0:
            bound = room / b
            if bound > lo:
                lo = bound
        elif b > 0:
            bound = room / b
            if bound < hi:
                hi = bound
        elif room < 0:
            outside = True
    lo = lo if lo > 0.0 else 0.0
    hi = hi if hi < 1.0 else 1.0
    if outside:
        hi = -1.0
    return lo, hi


def _union_py(starts, ends, na, ca, nb, cb, eps):
    """Whether every segment lies in the union of the convex regions a and b (the numpy
    code's segments_in_union, one segment after the other, stopping at the first that
    does not)."""
    for s in range(starts.shape[0]):
        px, py, qx, qy = starts[s, 0], starts[s, 1], ends[s, 0], ends[s, 1]
        lo_a, hi_a = _interval_jit(px, py, qx, qy, na, ca)
        lo_b, hi_b = _interval_jit(px, py, qx, qy, nb, cb)
        if lo_a <= eps and hi_a >= 1 - eps:
            continue
        if lo_b <= eps and hi_b >= 1 - eps:
            continue
        if lo_a <= eps and lo_b <= hi_a + eps and hi_b >= 1 - eps and lo_b <= hi_b:
            continue
        if lo_b <= eps and lo_a <= hi_b + eps and hi_a >= 1 - eps and lo_a <= hi_a:
            continue
        return False
    return True
