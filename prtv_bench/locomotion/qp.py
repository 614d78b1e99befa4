"""The small constrained least-squares problem of one time step.

    minimise  ½‖z − z_des‖² + ½ρ(1 − s)²
    subject to  E z = s·d,   |C z| ≤ β (element-wise),   0 ≤ s ≤ 1

``z`` are the displacements of the free nodes (ground nodes are not variables), ``E z = s·d``
holds the x_C increment (and, when landing or lifting, the prescribed displacement of one node),
``C`` are the rows of R with a free end and β = v_max·dt. ``s`` is the fraction of the nominal
increment that is achieved in this time step.

Method (dense numpy, no general-purpose solver):

1. With s = 1 the problem without the bound is an equality-constrained least-squares problem,
   solved in closed form through its KKT system (Schur complement E Eᵀ). When that step obeys
   the bound, it *is* the optimum of the spec's problem (x_C advances by exactly its increment)
   and we are done; this is the common case.
2. Otherwise the bound is active and the full increment may be infeasible, so ``s`` becomes a
   variable (time scaling) with a strong preference ρ for progress. A primal active-set method
   (Nocedal & Wright, Algorithm 16.3) starts from the feasible, uniformly time-scaled step
   α·(z₁, 1) and improves it: it keeps x_C and the prescribed node exactly on their paths
   (equalities are homogeneous in (z, s)) while redistributing the motion among the free
   nodes so that as much of the increment as the speed bound allows is achieved. Every
   iterate is feasible, so an iteration cap only costs optimality, never feasibility.
"""

from __future__ import annotations

import numpy as np

PROGRESS_WEIGHT = 100.0
MAX_ITERATIONS = 25


def equality_pinv(e_rows: np.ndarray) -> np.ndarray:
    """Eᵀ(E Eᵀ)⁻¹, the part of the KKT solution that is constant within a phase."""
    return e_rows.T @ np.linalg.inv(e_rows @ e_rows.T)


def solve_step(z_des: np.ndarray, c_rows: np.ndarray, beta: float, e_rows: np.ndarray,
               d: np.ndarray, e_pinv: np.ndarray | None = None
               ) -> tuple[np.ndarray, float, int]:
    """Solve the time-step QP; return (z, s, active-set iterations).

    ``e_pinv`` is :func:`equality_pinv` of ``e_rows`` when the caller has it.
    """
    # 1. equality-constrained least squares with the full increment (s = 1):
    #    z = z_des − Eᵀ(EEᵀ)⁻¹(E z_des − d)
    if e_pinv is None:
        e_pinv = equality_pinv(e_rows)
    z1 = z_des - e_pinv @ (e_rows @ z_des - d)
    rates = c_rows @ z1
    peak = np.abs(rates).max() if len(rates) else 0.0
    if peak <= beta:
        return z1, 1.0, 0
    return _active_set(z_des, c_rows, beta, e_rows, d, z1, peak)


def _active_set(z_des, c_rows, beta, e_rows, d, z1, peak):
    n = len(z_des)
    q = len(c_rows)
    rho = PROGRESS_WEIGHT * max(float(z1 @ z1), 1e-30)
    hinv = np.ones(n + 1)
    hinv[n] = 1.0 / rho
    hdiag = 1.0 / hinv
    y_des = np.append(z_des, 1.0)
    a_eq = np.hstack([e_rows, -d[:, None]])
    # inequality rows G y ≤ h: C z ≤ β, −C z ≤ β, s ≤ 1, −s ≤ 0
    g_rows = np.zeros((2 * q + 2, n + 1))
    g_rows[:q, :n] = c_rows
    g_rows[q:2 * q, :n] = -c_rows
    g_rows[2 * q, n] = 1.0
    g_rows[2 * q + 1, n] = -1.0
    h = np.concatenate([np.full(2 * q, beta), [1.0, 0.0]])
    alpha = beta / peak
    y = alpha * np.append(z1, 1.0)
    rates = c_rows @ z1
    k = int(np.abs(rates).argmax())
    working = [k if rates[k] > 0 else q + k]
    m_eq = len(a_eq)
    tol = 1e-12 * max(beta, 1e-12)
    iterations = 0
    for iterations in range(1, MAX_ITERATIONS + 1):  # noqa: B007 - returned below
        grad = hdiag * (y - y_des)
        b = np.vstack([a_eq, g_rows[working]]) if working else a_eq
        bh = b * hinv
        schur = bh @ b.T
        rhs = -(bh @ grad)
        try:
            nu = np.linalg.solve(schur, rhs)
        except np.linalg.LinAlgError:
            nu = np.linalg.lstsq(schur, rhs, rcond=None)[0]
        p = -hinv * (grad + b.T @ nu)
        if np.abs(p).max() > tol:
            gp = g_rows @ p
            gp[working] = 0.0
            moving = np.nonzero(gp > 1e-15)[0]
            if len(moving):
                ratios = np.maximum(h[moving] - g_rows[moving] @ y, 0.0) / gp[moving]
                at = int(ratios.argmin())
                if ratios[at] < 1.0:  # blocked: step to the constraint, add it
                    y = y + float(ratios[at]) * p
                    working.append(int(moving[at]))
                    continue
            y = y + p  # full step: y minimises the QP on the working set
        # at the working-set minimiser ν holds the multipliers (H(y − y_d) = −Bᵀν there)
        lam = nu[m_eq:]
        if len(lam) == 0 or lam.min() >= -1e-12 * max(1.0, np.abs(lam).max()):
            break
        working.pop(int(lam.argmin()))
    return y[:n], float(min(max(y[n], 0.0), 1.0)), iterations
