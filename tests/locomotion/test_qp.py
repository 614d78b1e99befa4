"""The per-time-step constrained least squares against scipy's general solver."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from prtv_bench.locomotion.qp import PROGRESS_WEIGHT, solve_step


def _problem(seed: int, n: int = 9, q: int = 9, m: int = 2):
    rng = np.random.default_rng(seed)
    c_rows = rng.normal(size=(q, n))
    e_rows = rng.normal(size=(m, n))
    z_des = rng.normal(scale=0.01, size=n)
    d = rng.normal(scale=0.05, size=m)
    beta = 0.03
    return z_des, c_rows, beta, e_rows, d


def _objective(z, s, z_des, z1_norm2):
    rho = PROGRESS_WEIGHT * z1_norm2
    return 0.5 * float((z - z_des) @ (z - z_des)) + 0.5 * rho * (1 - s) ** 2


def test_inactive_bound_gives_the_equality_constrained_least_squares():
    z_des, c_rows, _, e_rows, d = _problem(0)
    z, s, iterations = solve_step(z_des, c_rows, 1e6, e_rows, d)
    assert s == 1.0 and iterations == 0
    np.testing.assert_allclose(e_rows @ z, d, atol=1e-12)
    # optimality: z − z_des is in the row space of E
    resid = z - z_des
    coef = np.linalg.lstsq(e_rows.T, resid, rcond=None)[0]
    np.testing.assert_allclose(e_rows.T @ coef, resid, atol=1e-12)


@pytest.mark.parametrize("seed", range(12))
def test_active_bound_is_feasible_and_optimal(seed):
    z_des, c_rows, beta, e_rows, d = _problem(seed, m=2 if seed % 2 else 5)
    z, s, _ = solve_step(z_des, c_rows, beta, e_rows, d)
    assert 0.0 <= s <= 1.0
    np.testing.assert_allclose(e_rows @ z, s * d, atol=1e-10)
    assert np.abs(c_rows @ z).max() <= beta * (1 + 1e-9)
    gram = e_rows @ e_rows.T
    z1 = z_des - e_rows.T @ np.linalg.solve(gram, e_rows @ z_des - d)
    n = len(z_des)
    cons = [{"type": "eq", "fun": lambda y: e_rows @ y[:n] - y[n] * d},
            {"type": "ineq", "fun": lambda y: beta - c_rows @ y[:n]},
            {"type": "ineq", "fun": lambda y: beta + c_rows @ y[:n]}]
    ref = minimize(lambda y: _objective(y[:n], y[n], z_des, float(z1 @ z1)),
                   np.zeros(n + 1), method="SLSQP", constraints=cons,
                   bounds=[(None, None)] * n + [(0.0, 1.0)],
                   options={"ftol": 1e-14, "maxiter": 500})
    assert ref.success
    ours = _objective(z, s, z_des, float(z1 @ z1))
    assert ours <= ref.fun + 1e-9 * max(1.0, abs(ref.fun))
