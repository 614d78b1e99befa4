"""The smallest and largest eigenvalue of a small symmetric matrix, for the compiled kernels.

The manipulability σ_min/σ_max of the octahedron's rigidity matrix R (docs/locomotion.md) is the
square root of the ratio of the extreme eigenvalues of the 12×12 Gram matrix RRᵀ, and the
gait evaluates it at every instant it checks: with LAPACK's ``dsyevd`` (what
``np.linalg.eigvalsh`` calls) that was the largest single cost of rolling a plan, for a
routine that computes all twelve eigenvalues and allocates its workspace on every call.
Only the two extremes are needed, so this module computes them directly (in 0.57 of
LAPACK's time on the gait's matrices, ``benchmarks/eigen_speed.py``):

1. **Householder tridiagonalisation** T = QᵀAQ (Golub & Van Loan, *Matrix Computations*,
   4th ed., Algorithm 8.3.1), eigenvalues only: Q is not formed.
2. **Laguerre's iteration** on the characteristic polynomial p(x) = det(xI − T), started
   outside the spectrum at a Gershgorin bound. For a polynomial whose roots are all real,
   Laguerre's method converges monotonically from such a start to the nearest root, i.e.
   to λ_max from above and λ_min from below, and cubically at a simple root (Wilkinson,
   *The Algebraic Eigenvalue Problem*, §7.8; Parlett, *The Symmetric Eigenvalue Problem*,
   §3.8). p, p' and p'' come from the three-term recurrence of the leading principal
   minors of xI − T, pᵢ = (x − aᵢ) pᵢ₋₁ − bᵢ₋₁² pᵢ₋₂, differentiated (no division on
   the recurrence's path), and G = p'/p, H = G² − p''/p; the signs of the pivots
   pᵢ/pᵢ₋₁ tell whether x is outside the spectrum (Sylvester's inertia).
   A step is x ← x − n / (G ± √((n − 1)(nH − G²))), the sign that of G.

Both steps are backward stable; the results agree with LAPACK's to a few units of
rounding of the largest eigenvalue (``tests/locomotion/test_spectrum.py``), not bit for
bit. The matrix is first scaled by a power of two (exact) to a largest entry in [0.5, 1),
so the routine works alike at any magnitude; a pivot within ``pivmin`` of zero counts as
"not outside the spectrum" (an iterate exactly on a diagonal entry gives one). Where the
iteration does not settle within ``_MAX_STEPS`` or meets a non-finite value, and for a
zero or non-finite matrix, the caller is told to fall back to LAPACK
(:func:`extreme_eigenvalues` returns ok = False).

The functions are plain Python over numpy arrays, compiled by :mod:`.kernels` with numba
(they are slow as Python and only used compiled). The numpy fallback of the kernels keeps
``np.linalg.eigvalsh``. The compiled kernels embed this code; their on-disk cache in the
per-user folder is keyed to this file too (:data:`prtv_bench.numba_support.COMPILED_MODULES`),
so an edit here is compiled afresh. (Where ``NUMBA_CACHE_DIR`` is set, or no per-user folder
can be written, numba keys the cache to ``kernels.py`` alone: delete that cache after
editing this file.)
"""

from __future__ import annotations

import math

import numpy as np

#: Laguerre steps allowed per eigenvalue before the caller falls back to LAPACK
_MAX_STEPS = 80
_EPS = 2.220446049250313e-16
#: the leading minors are rescaled (exactly, by a power of two) outside [_TINY, _HUGE]
_HUGE = 2.0 ** 1000
_TINY = 2.0 ** -1000
#: a plain Laguerre step longer than this fraction of the one before marks linear
#: convergence (a cluster of roots): the next step uses the estimated multiplicity; 0.5 to
#: 0.9 gave the same pivot passes on the matrices of benchmarks/eigen_speed.py and a roll
_SLOW_RATIO = 0.5


def _tridiagonalize(a, d, e, v, p):
    """Reduce the symmetric ``a`` (n×n, overwritten) to tridiagonal form: diagonal ``d``
    (n), off-diagonal ``e`` (n − 1 used); False when a column was too small to reflect
    (entries near the underflow threshold: the caller asks LAPACK instead)."""
    n = a.shape[0]
    for k in range(n - 2):
        s = 0.0
        for i in range(k + 1, n):
            s += a[i, k] * a[i, k]
        d[k] = a[k, k]
        if s == 0.0:
            e[k] = 0.0
            continue
        norm = np.sqrt(s)
        alpha = -norm if a[k + 1, k] >= 0.0 else norm
        e[k] = alpha
        for i in range(k + 1, n):
            v[i] = a[i, k]
        v[k + 1] -= alpha
        vs = 0.0
        for i in range(k + 1, n):
            vs += v[i] * v[i]
        if not vs > 0.0:
            return False
        inv = 1.0 / np.sqrt(vs)
        for i in range(k + 1, n):
            v[i] *= inv
        # A ← HAH with H = I − 2vvᵀ: p = 2Av, q = p − (vᵀp)v, A ← A − vqᵀ − qvᵀ, on the
        # lower triangle only: A stays exactly symmetric (a[i, j] and a[j, i] are the same
        # two products summed, and IEEE addition commutes), so a[j, i] read for j > i is
        # the value a full update would have left in a[i, j], and p is the same to the bit
        kk = 0.0
        for i in range(k + 1, n):
            t = 0.0
            for j in range(k + 1, i + 1):
                t += a[i, j] * v[j]
            for j in range(i + 1, n):
                t += a[j, i] * v[j]
            p[i] = 2.0 * t
            kk += v[i] * p[i]
        for i in range(k + 1, n):
            p[i] -= kk * v[i]
        for i in range(k + 1, n):
            vi = v[i]               # held in registers: a's stores cannot change them
            pi = p[i]
            for j in range(k + 1, i + 1):
                a[i, j] -= vi * p[j] + pi * v[j]
    d[n - 2] = a[n - 2, n - 2]
    d[n - 1] = a[n - 1, n - 1]
    e[n - 2] = a[n - 1, n - 2]
    return True


def _laguerre(d, e, n, x, pivmin, tol, below):
    """The eigenvalue of the tridiagonal (d, e) nearest to ``x``, which lies outside the
    spectrum (above it, or below it when ``below``), and whether the iteration settled.

    Near the regular octahedron five of the twelve eigenvalues of RRᵀ are close to 1, and
    at a cluster of m roots plain Laguerre steps only halve the distance. Once a plain step
    is more than ``_SLOW_RATIO`` of the one before (linear convergence: a cluster), the step
    is taken with the multiplicity m = ⌊G²/H⌋ it estimates (exact at an m-fold root). Not
    before: far from the spectrum every root looks equally near and m ≈ n, so that step
    overshoots (plain steps first: 11.25 instead of 18.04 pivot passes per matrix on the
    4917 Gram matrices of a PRT-V roll, ``benchmarks/eigen_speed.py --plan``, and 14
    instead of 22 at the regular octahedron itself). A multiplicity step may pass the root,
    which the inertia of xI − T at the new point (the signs of the pivots) shows. The root
    is then bracketed by the last point outside the spectrum (``outer``) and the first
    inside (``inner``): the next points stay strictly between
    them, and the iteration ends when they are within ``tol`` of each other."""
    toward = 1.0 if below else -1.0        # the direction of the root from the start
    outer = x
    inner = np.nan                          # none known yet
    last = np.inf                           # the previous plain step's length
    for step in range(_MAX_STEPS):
        crossed, g, h = _pivot_sums(d, e, n, x, pivmin, below)
        if crossed:
            if step == 0:
                return x, False     # the start is not outside the spectrum
            inner = x
        else:
            outer = x
        if inner == inner and abs(inner - outer) <= tol:
            return 0.5 * (inner + outer), True
        if inner == inner and x == inner:
            # just crossed: probe a point within rounding of the crossing, then halve
            probe = inner - toward * 2.0 * tol
            if toward * (probe - outer) > 0.0 and not _pivot_sums(d, e, n, probe, pivmin,
                                                                  below)[0]:
                return 0.5 * (probe + inner), True
            x = 0.5 * (outer + inner)
            continue
        spread = n * h - g * g
        if not (np.isfinite(g) and np.isfinite(spread)) or g == 0.0:
            return x, False
        spread = spread if spread > 0.0 else 0.0
        plain = n / (g + np.sqrt((n - 1) * spread) if g > 0.0
                     else g - np.sqrt((n - 1) * spread))
        if abs(plain) <= tol:
            return x - plain, True
        m = np.floor(g * g / h) if h > 0.0 else 1.0
        slow = abs(plain) > _SLOW_RATIO * last
        last = abs(plain)
        if m >= 2.0 and slow:
            root = np.sqrt((n - m) / m * spread)
            nxt = x - n / (g + root if g > 0.0 else g - root)
        else:
            nxt = x - plain
        if inner == inner and not (toward * (nxt - outer) > 0.0
                                   and toward * (inner - nxt) > 0.0):
            nxt = 0.5 * (outer + inner)     # keep within the bracket
        x = nxt
    return x, False


def _pivot_sums(d, e, n, x, pivmin, below):
    """(crossed, G, H) at x, from one pass over the leading principal minors of xI − T.

    The minors follow the three-term recurrence pᵢ = (x − aᵢ) pᵢ₋₁ − bᵢ₋₁² pᵢ₋₂ (p₀ = 1),
    and their first and second derivatives in x the recurrences it implies; the pivots of
    the LDLᵀ factorisation of xI − T are qᵢ = pᵢ / pᵢ₋₁. The recurrence carries no
    division, so a pass is a chain of multiplications and additions: the pivot recurrence
    qᵢ = x − aᵢ − bᵢ₋₁²/qᵢ₋₁ had a division on its critical path and was the slower
    (``benchmarks/eigen_speed.py``). Each pivot is still formed, off that path, for the
    test below. Where a minor grows past 2¹⁰⁰⁰ or shrinks below 2⁻¹⁰⁰⁰ the last two minors
    and their derivatives are scaled by the same power of two (exact: the pivots, G and H
    are the same), so no magnitude of x or of the matrix overflows.

    ``crossed``: x is not strictly outside the spectrum of the tridiagonal (d, e) on its
    side. The pivots of xI − T are all negative below the spectrum and all positive above
    it (Sylvester's inertia), so one of the other sign, or within ``pivmin`` of zero, means
    an eigenvalue at or beyond x. (A zero pivot means x is an eigenvalue of a leading
    block, and those interlace with T's: x is then not outside.) G and H are then not
    computed (0).

    Else G = p'/p and H = G² − p''/p of p = pₙ, the characteristic polynomial."""
    p1 = 1.0        # p_{i-1} and its derivatives
    dp1 = 0.0
    ddp1 = 0.0
    p2 = 0.0        # p_{i-2} and its derivatives
    dp2 = 0.0
    ddp2 = 0.0
    b2 = 0.0
    for i in range(n):
        c = x - d[i]
        p = c * p1 - b2 * p2
        dp = p1 + c * dp1 - b2 * dp2
        ddp = 2.0 * dp1 + c * ddp1 - b2 * ddp2
        q = p / p1
        if q > -pivmin if below else q < pivmin:
            return True, 0.0, 0.0
        mag = abs(p)
        if mag > _HUGE or mag < _TINY:
            f = _TINY if mag > _HUGE else _HUGE
            p, dp, ddp, p1, dp1, ddp1 = p * f, dp * f, ddp * f, p1 * f, dp1 * f, ddp1 * f
        p2, dp2, ddp2 = p1, dp1, ddp1
        p1, dp1, ddp1 = p, dp, ddp
        if i < n - 1:
            b2 = e[i] * e[i]
    g = dp1 / p1
    return False, g, g * g - ddp1 / p1


def extreme_eigenvalues(g, a, d, e, v, p):
    """(λ_min, λ_max, ok) of the symmetric matrix ``g`` (n×n, n ≥ 3; not modified):
    ``a`` (n×n), ``d``, ``e``, ``v``, ``p`` (n) are scratch space. ok is False when the
    iteration did not settle (the caller then asks LAPACK)."""
    n = g.shape[0]
    # scaled by a power of two to a largest entry in [0.5, 1), as LAPACK scales too: the
    # scaling and its undoing are exact, every operation below is homogeneous in the scale,
    # and no square or threshold can overflow or underflow at any magnitude
    amax = 0.0
    for i in range(n):
        for j in range(n):
            value = g[i, j]
            if not abs(value) < np.inf:         # inf or NaN
                return 0.0, 0.0, False
            amax = max(amax, abs(value))
    if amax == 0.0:
        return 0.0, 0.0, False
    scale = math.ldexp(1.0, -math.frexp(amax)[1])
    for i in range(n):
        for j in range(n):
            a[i, j] = g[i, j] * scale
    if not _tridiagonalize(a, d, e, v, p):
        return 0.0, 0.0, False
    lo = np.inf
    hi = -np.inf
    big = 0.0
    for i in range(n):
        r = 0.0
        if i > 0:
            r += abs(e[i - 1])
        if i < n - 1:
            r += abs(e[i])
        if d[i] - r < lo:
            lo = d[i] - r
        if d[i] + r > hi:
            hi = d[i] + r
        big = max(big, abs(d[i]), abs(e[i]) if i < n - 1 else 0.0)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return lo, hi, False
    # the smallest pivot magnitude taken as non-zero, in the units of the eigenvalues
    pivmin = max(big * _EPS * _EPS, 1e-300)
    # converged when a step is below a few roundings of the largest |eigenvalue| (what a
    # backward-stable method can resolve); the starts lie just outside the Gershgorin
    # interval (a start on an eigenvalue would be accepted at once only by chance)
    size = max(abs(hi), abs(lo), 1e-300)
    tol = 4.0 * _EPS * size
    high, ok_hi = _laguerre(d, e, n, hi + 1e-8 * size, pivmin, tol, False)
    low, ok_lo = _laguerre(d, e, n, lo - 1e-8 * size, pivmin, tol, True)
    return low / scale, high / scale, ok_hi and ok_lo and low <= high
