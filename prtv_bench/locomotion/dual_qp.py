"""The quadratic subproblem of the compiled keyframe SQP (:mod:`.sqp`), and its relaxation.

``_dual_qp_py`` minimises ½dᵀHd + cᵀd subject to A d ≥ b by the dual active-set method of
Goldfarb and Idnani (*Math. Programming* 27, 1983): it starts from the unconstrained minimum
−H⁻¹c and adds the most violated constraint at a time, keeping the active normals N in the
factorisation J_Gᵀ N = [R; 0] with J_G = L⁻ᵀQ (H = LLᵀ), updated by Givens rotations when a
constraint enters or leaves; it needs no feasible start and reports an inconsistent set of
constraints as infeasible. ``_relaxed_step_py`` relaxes an inconsistent linearisation as
SLSQP does (Kraft, DFVLR-FB 88-28, 1988): one more variable δ ∈ [0, 1] scales the violated
constraints' offsets.

Plain Python over numpy arrays, compiled by :func:`.sqp._build` with numba (slow as Python,
used so only by the tests); the on-disk cache is keyed to this file too
(:data:`prtv_bench.numba_support.COMPILED_MODULES`).
"""

from __future__ import annotations

import numpy as np

#: the compiled _dual_qp_py, which the compiled _relaxed_step_py calls (set by sqp._build;
#: the Python code of _relaxed_step_py calls whatever is here: the tests set _dual_qp_py)
_qp_jit = None


def _dual_qp_py(hess, lin, rows, rhs, d, lam, tol):
    """Minimise ½dᵀ·hess·d + linᵀd subject to rows·d ≥ rhs (Goldfarb-Idnani, see the module
    docstring); ``d`` (n,) and ``lam`` (m,) receive the solution and the multipliers.
    Returns 0 (solved), 1 (infeasible), 2 (hess not positive definite) or 3 (no end after
    an iteration limit)."""
    n = hess.shape[0]
    m = rows.shape[0]
    low = np.zeros((n, n))
    for i in range(n):                      # Cholesky hess = low·lowᵀ
        for j in range(i + 1):
            s = hess[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            if i == j:
                if not s > 0.0:
                    return 2
                low[i, i] = np.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    jg = np.zeros((n, n))                   # jg = low⁻ᵀ (then rotated: low⁻ᵀQ)
    for c in range(n):
        for i in range(c, n):
            s = 1.0 if i == c else 0.0
            for k in range(c, i):
                s -= low[i, k] * jg[c, k]
            jg[c, i] = s / low[i, i]        # (low⁻¹)[i, c], stored transposed
    tmp = np.zeros(n)
    for i in range(n):                      # d = −hess⁻¹·lin = −jg·jgᵀ·lin
        s = 0.0
        for k in range(n):
            s += jg[k, i] * lin[k]
        tmp[i] = s
    for i in range(n):
        s = 0.0
        for k in range(n):
            s += jg[i, k] * tmp[k]
        d[i] = -s
    r_mat = np.zeros((n, n))
    act = np.zeros(n, dtype=np.int64)
    u = np.zeros(n + 1)
    is_active = np.zeros(m, dtype=np.bool_)
    dv = np.zeros(n)
    z = np.zeros(n)
    r = np.zeros(n)
    for i in range(m):
        lam[i] = 0.0
    q = 0
    for _ in range(10 * (m + n) + 10):
        p = -1
        worst = 0.0
        size = 0.0                          # the violation test is relative to |d|, |rhs|
        for k in range(n):
            size = max(size, abs(d[k]))
        for i in range(m):
            if is_active[i]:
                continue
            s = -rhs[i]
            norm = 0.0
            for k in range(n):
                s += rows[i, k] * d[k]
                norm += rows[i, k] * rows[i, k]
            if s < -tol * (1.0 + abs(rhs[i]) + np.sqrt(norm) * size) and s < worst:
                worst = s
                p = i
        if p < 0:
            for j in range(q):
                lam[act[j]] = u[j]
            return 0
        up = 0.0
        while True:
            for i in range(n):
                s = 0.0
                for k in range(n):
                    s += jg[k, i] * rows[p, k]
                dv[i] = s
            for k in range(n):
                s = 0.0
                for i in range(q, n):
                    s += jg[k, i] * dv[i]
                z[k] = s
            for i in range(q - 1, -1, -1):
                s = dv[i]
                for j in range(i + 1, q):
                    s -= r_mat[i, j] * r[j]
                r[i] = s / r_mat[i, i]
            t1 = np.inf
            drop = -1
            for j in range(q):
                if r[j] > 1e-14 and u[j] / r[j] < t1:
                    t1 = u[j] / r[j]
                    drop = j
            zz = 0.0
            total = 0.0
            for i in range(n):
                total += dv[i] * dv[i]
                if i >= q:
                    zz += dv[i] * dv[i]
            t2 = np.inf
            if zz > 1e-20 * total:
                s = -rhs[p]
                for k in range(n):
                    s += rows[p, k] * d[k]
                t2 = -s / zz
            t = t1 if t1 < t2 else t2
            if t == np.inf:
                return 1
            if t2 < np.inf:
                for k in range(n):
                    d[k] += t * z[k]
            for j in range(q):
                u[j] -= t * r[j]
            up += t
            if t2 <= t1:                    # full step: p becomes active
                for j in range(n - 1, q, -1):
                    a, b = dv[j - 1], dv[j]
                    if b == 0.0:
                        continue
                    h = np.hypot(a, b)
                    c, sn = a / h, b / h
                    dv[j - 1] = h
                    dv[j] = 0.0
                    for k in range(n):
                        x1, x2 = jg[k, j - 1], jg[k, j]
                        jg[k, j - 1] = c * x1 + sn * x2
                        jg[k, j] = -sn * x1 + c * x2
                for i in range(q + 1):
                    r_mat[i, q] = dv[i]
                act[q] = p
                u[q] = up
                is_active[p] = True
                q += 1
                break
            # partial step: constraint `drop` leaves the active set, p is tried again
            is_active[act[drop]] = False
            for j in range(drop, q - 1):
                act[j] = act[j + 1]
                u[j] = u[j + 1]
                for i in range(q):
                    r_mat[i, j] = r_mat[i, j + 1]
            q -= 1
            for j in range(drop, q):
                a, b = r_mat[j, j], r_mat[j + 1, j]
                if b == 0.0:
                    continue
                h = np.hypot(a, b)
                c, sn = a / h, b / h
                for col in range(j, q):
                    x1, x2 = r_mat[j, col], r_mat[j + 1, col]
                    r_mat[j, col] = c * x1 + sn * x2
                    r_mat[j + 1, col] = -sn * x1 + c * x2
                for k in range(n):
                    x1, x2 = jg[k, j], jg[k, j + 1]
                    jg[k, j] = c * x1 + sn * x2
                    jg[k, j + 1] = -sn * x1 + c * x2
            for i in range(q + 1):
                r_mat[i, q] = 0.0
    return 3


def _relaxed_step_py(hess, grad, jac, g, d, lam, weight):
    """The subproblem of an inconsistent linearisation, relaxed as SLSQP relaxes it: one
    more variable δ ∈ [0, 1] moves every violated constraint's linearisation
    ``Jᵢd + gᵢ ≥ 0`` to ``Jᵢd + gᵢ(1 − δ) ≥ 0`` (d = 0, δ = 1 is feasible), at a cost
    ½·weight·δ². Fills d and lam (the first m multipliers); returns δ (1.0: no step toward
    feasibility is worth its cost, or the relaxed problem failed too)."""
    n = grad.shape[0]
    m = g.shape[0]
    hess_a = np.zeros((n + 1, n + 1))
    for i in range(n):
        for j in range(n):
            hess_a[i, j] = hess[i, j]
    hess_a[n, n] = weight
    lin = np.zeros(n + 1)
    rows = np.zeros((m + 2, n + 1))
    rhs = np.empty(m + 2)
    for i in range(n):
        lin[i] = grad[i]
    for c in range(m):
        for i in range(n):
            rows[c, i] = jac[c, i]
        rows[c, n] = -g[c] if g[c] < 0.0 else 0.0
        rhs[c] = -g[c]
    rows[m, n] = 1.0                        # δ ≥ 0
    rhs[m] = 0.0
    rows[m + 1, n] = -1.0                   # δ ≤ 1
    rhs[m + 1] = -1.0
    d_a = np.empty(n + 1)
    lam_a = np.empty(m + 2)
    if _qp_jit(hess_a, lin, rows, rhs, d_a, lam_a, 1e-12) != 0:
        return 1.0
    for i in range(n):
        d[i] = d_a[i]
    for c in range(m):
        lam[c] = lam_a[c]
    return d_a[n]
