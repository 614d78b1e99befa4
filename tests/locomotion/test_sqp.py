"""The compiled keyframe SQP: its subproblem solver against an exhaustive active-set search,
the whole method against scipy's SLSQP on the gait's own keyframe problems, and the gait's
fall-back to SLSQP."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

import prtv_bench.locomotion.gait as gait_module
import prtv_bench.locomotion.keyframes as keyframes
from prtv_bench.locomotion import LocomotionParams, dual_qp, kernels, simulate_plan, sqp
from prtv_bench.locomotion.synthetic import make_plan, strip
from prtv_bench.plan import read_plan

needs_numba = pytest.mark.skipif(kernels.backend() != "numba",
                                 reason="numba is not available (SLSQP solves every keyframe)")


def _brute_force_qp(hess, lin, rows, rhs):
    """The optimum of the strictly convex QP by trying every active set (KKT), or None."""
    n, m = len(lin), len(rhs)
    best = None
    for k in range(min(n, m) + 1):
        for subset in itertools.combinations(range(m), k):
            s = list(subset)
            kkt = np.zeros((n + k, n + k))
            kkt[:n, :n] = hess
            kkt[:n, n:] = -rows[s].T
            kkt[n:, :n] = rows[s]
            try:
                sol = np.linalg.solve(kkt, np.concatenate([-lin, rhs[s]]))
            except np.linalg.LinAlgError:
                continue
            x, lam = sol[:n], sol[n:]
            scale = 1.0 + np.abs(sol).max()     # (some optima lie far out: relative)
            if (rows @ x - rhs >= -1e-9 * scale).all() and (lam >= -1e-9 * scale).all():
                value = 0.5 * x @ hess @ x + lin @ x
                if best is None or value < best[0]:
                    best = (value, x)
    return best


@pytest.fixture(scope="module")
def compiled_qp():
    if kernels.backend() != "numba":
        pytest.skip("numba is not available")
    sqp._build()
    return sqp._qp_jit


@pytest.mark.parametrize("compiled", [False, True], ids=["python", "numba"])
@settings(max_examples=150, deadline=None)
@example(seed=354, n=2, m=5)        # feasible only far out (x ~ 1e4): tolerances relative
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 5), m=st.integers(1, 7))
def test_the_subproblem_solver_finds_the_optimum_or_reports_infeasibility(compiled, seed, n,
                                                                          m, request):
    solve = request.getfixturevalue("compiled_qp") if compiled else dual_qp._dual_qp_py
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    hess = a @ a.T + 0.1 * np.eye(n)
    lin, rows, rhs = rng.normal(size=n), rng.normal(size=(m, n)), rng.normal(size=m)
    d, lam = np.empty(n), np.empty(m)
    status = solve(hess, lin, rows, rhs, d, lam, 1e-12)
    ref = _brute_force_qp(hess, lin, rows, rhs)
    if ref is None:
        assert status == 1                  # infeasible
        return
    assert status == 0
    scale = 1.0 + np.abs(ref[1]).max() + np.abs(lam).max()
    assert np.allclose(d, ref[1], atol=1e-7 * scale)
    # KKT: stationarity with non-negative multipliers, complementary slackness
    assert np.abs(hess @ d + lin - rows.T @ lam).max() < 1e-8 * scale
    assert lam.min() >= 0.0
    assert np.abs(lam * (rows @ d - rhs)).max() < 1e-8 * scale * scale


def test_an_inconsistent_subproblem_is_reported_and_a_non_convex_one_refused():
    d, lam = np.empty(1), np.empty(2)
    rows, rhs = np.array([[1.0], [-1.0]]), np.array([1.0, 0.0])      # x >= 1 and x <= 0
    assert dual_qp._dual_qp_py(np.eye(1), np.zeros(1), rows, rhs, d, lam, 1e-12) == 1
    assert dual_qp._dual_qp_py(-np.eye(1), np.zeros(1), rows, rhs, d, lam, 1e-12) == 2


def _recorded_problems(plan, monkeypatch):
    """(problem, x0, weight) of every keyframe the gait hands to the solver in a roll."""
    seen = []
    solver = keyframes.keyframe_sqp

    def recording(problem, x0, guess, weight, *args):
        seen.append((problem, np.array(x0), weight))
        return solver(problem, x0, guess, weight, *args)

    monkeypatch.setattr(keyframes, "keyframe_sqp", recording)
    simulate_plan(plan)
    monkeypatch.setattr(keyframes, "keyframe_sqp", solver)
    return seen


def _slsqp(problem, x0, weight):
    eye = 1e-6 * np.eye(len(x0))
    res = minimize(lambda y: float(problem.objective(y, x0, weight)[0]), x0,
                   jac=lambda y: problem.objective_gradient(y, x0, weight), method="SLSQP",
                   constraints=[{"type": "ineq",
                                 "fun": lambda y: keyframes._forward_jacobian(problem, y,
                                                                              eye)[0],
                                 "jac": lambda y: keyframes._forward_jacobian(problem, y,
                                                                              eye)[1]}],
                   options={"maxiter": 80, "ftol": 1e-7})
    return res.x


@needs_numba
def test_the_compiled_sqp_reaches_slsqps_optima_on_the_gaits_keyframes(monkeypatch):
    """A PRT-V plan of Table I (workspace 1, condition 3, seed 1; its size changes make
    keyframes no template fits): every keyframe the gait had to solve, solved by both
    methods from the same guess. The compiled one converges on nearly all of them, its
    points meet the constraints wherever SLSQP's do, and nearly all reach the same
    optimum."""
    plan = read_plan(Path(__file__).with_name("data") / "table1_prtv_ws1_c3_s1.json")
    problems = _recorded_problems(plan, monkeypatch)
    assert len(problems) >= 15
    converged = same = 0
    for problem, x0, weight in problems:
        x, status = sqp.keyframe_sqp(problem, x0, x0, weight, 80, 1e-7, 1e-6)
        assert x is not None and np.isfinite(x).all()       # the last iterate, at least
        if status != sqp.CONVERGED:
            assert status in (sqp.SUBPROBLEM_FAILED, sqp.LINE_SEARCH_FAILED,
                              sqp.ITERATION_LIMIT, sqp.NO_FEASIBLE_STEP)
            continue
        converged += 1
        # converged: the (tightened) limits hold to SLSQP's tolerance, whatever SLSQP does
        assert problem.values(problem.poses(x))[0].min() >= -1e-7
        ref = _slsqp(problem, x0, weight)
        ours = float(problem.objective(x, x0, weight)[0])
        theirs = float(problem.objective(ref, x0, weight)[0])
        same += abs(ours - theirs) <= 1e-6 * max(1.0, abs(theirs))
    assert converged >= 0.9 * len(problems)
    assert same >= 0.8 * len(problems)


@needs_numba
def test_the_compiled_projection_is_the_numpy_one(monkeypatch):
    """The Gauss-Newton projection of a template pushed past a margin, compiled and in
    numpy, on every keyframe a PRT-V plan of Table I projects: the same verdict and the
    same point (both ask LAPACK's least-squares for the minimum-norm step)."""
    seen = []
    numpy_project = keyframes._project

    def recording(problem, accept, x0, eye, *args):
        seen.append((problem, accept, np.array(x0), eye))
        return numpy_project(problem, accept, x0, eye, *args)

    monkeypatch.setattr(keyframes, "_project", recording)
    simulate_plan(read_plan(Path(__file__).with_name("data") / "table1_prtv_ws1_c3_s1.json"))
    monkeypatch.setattr(keyframes, "_project", numpy_project)
    assert len(seen) >= 20
    found = 0
    for problem, accept, x0, eye in seen:
        done, compiled = sqp.keyframe_projection(problem, accept, x0, eye[0, 0], 4, 0.05,
                                                 1e-3)
        assert done
        monkeypatch.setattr(sqp, "_project", None)      # the numpy code
        reference = keyframes._project(problem, accept, x0, eye)
        monkeypatch.undo()
        assert (compiled is None) == (reference is None)
        if compiled is not None:
            found += 1
            assert np.allclose(compiled, reference, rtol=0.0, atol=1e-12)
    assert found >= 10


@needs_numba
def test_the_compiled_sqp_is_deterministic():
    plan = make_plan(strip([1.0, 1.15, 1.3, 1.3], distortion=0.12, seed=5))
    a, b = simulate_plan(plan), simulate_plan(plan)
    assert a.metrics["locomotion_time_s"] == b.metrics["locomotion_time_s"]
    assert np.array_equal(a.series.poses, b.series.poses)


@pytest.mark.parametrize("status", [sqp.LINE_SEARCH_FAILED, sqp.ITERATION_LIMIT,
                                    sqp.NOT_FINITE, sqp.SUBPROBLEM_FAILED, -1])
def test_keyframes_the_compiled_sqp_does_not_solve_go_to_slsqp(monkeypatch, status):
    """When the compiled method stops without converging (here: always; -1: numba not in
    use), every keyframe is solved by scipy's SLSQP as before, and the strip still rolls."""
    calls = []
    real = keyframes.minimize

    def counting(*args, **kwargs):
        calls.append("phase 1" if kwargs.get("bounds") else kwargs.get("method"))
        return real(*args, **kwargs)

    monkeypatch.setattr(keyframes, "keyframe_sqp", lambda *args: (None, status))
    monkeypatch.setattr(keyframes, "minimize", counting)
    plan = make_plan(strip([1.0, 1.1, 1.25, 1.25, 1.1], distortion=0.12, seed=3))
    result = simulate_plan(plan, LocomotionParams())
    assert result.feasible
    assert calls and set(calls) == {"SLSQP"}
    assert result.metrics["keyframes_solved"] >= len(calls)
    assert gait_module.solve_keyframe is keyframes.solve_keyframe


def test_a_keyframe_without_a_step_toward_feasibility_is_not_handed_to_slsqp(monkeypatch):
    """NO_FEASIBLE_STEP (not even a step toward feasibility alone): the guess is kept and
    only the phase-1 search for the most feasible pose runs, no SLSQP of the shape cost."""
    calls = []
    real = keyframes.minimize

    def counting(*args, **kwargs):
        calls.append("phase 1" if kwargs.get("bounds") else kwargs.get("method"))
        return real(*args, **kwargs)

    monkeypatch.setattr(keyframes, "keyframe_sqp",
                        lambda problem, x0, *args: (np.array(x0), sqp.NO_FEASIBLE_STEP))
    monkeypatch.setattr(keyframes, "minimize", counting)
    plan = make_plan(strip([1.0, 1.1, 1.25, 1.25, 1.1], distortion=0.12, seed=3))
    simulate_plan(plan, LocomotionParams())
    assert "SLSQP" not in calls
    assert "phase 1" in calls       # the guesses missed, so phase 1 looked for the best pose


@needs_numba
def test_the_compiled_solver_is_in_use_where_numba_is():
    """A solver that failed to compile would fall back to SLSQP without a word but the
    log's: where numba works, both entry points must be compiled."""
    if sqp._state == "unset":
        sqp._build()
    assert sqp._state == "numba"
    assert sqp._sqp is not None and sqp._project is not None


def test_a_solver_that_does_not_compile_leaves_every_keyframe_to_slsqp(monkeypatch, caplog):
    def broken(fn):
        raise RuntimeError("no compiler here")

    for name in ("_values_jit", "_qp_jit", "_relaxed_jit", "_objective_jit", "_batch_jit",
                 "_linearise_jit", "_sqp", "_project"):
        monkeypatch.setattr(sqp, name, getattr(sqp, name))   # restored after
    monkeypatch.setattr(dual_qp, "_qp_jit", dual_qp._qp_jit)
    monkeypatch.setattr(sqp, "_state", "unset")
    monkeypatch.setattr(sqp, "njit", broken)
    plan = make_plan(strip([1.0, 1.1, 1.25, 1.25], distortion=0.12, seed=3))
    with caplog.at_level("WARNING", logger="prtv_bench.locomotion.sqp"):
        result = simulate_plan(plan)
    assert result.feasible
    if kernels.backend() == "numba":
        assert sqp._state == "off" and sqp._sqp is None
        assert "SLSQP (scipy) solves every keyframe" in caplog.text
    assert sqp.keyframe_sqp(None, np.zeros(6), np.zeros(6), 0.05, 80, 1e-7, 1e-6) == (None, -1)


def test_the_relaxed_subproblem_steps_toward_feasibility(monkeypatch):
    """The violated row d ≥ 1 (g = −1) relaxed to d ≥ 1 − δ: with no objective, ½d² +
    ½w·δ² on d = 1 − δ is least at δ = 1/(1 + w); an objective pulling the other way wins
    over a small weight, and the answer is δ = 1 (no step)."""
    monkeypatch.setattr(dual_qp, "_qp_jit", dual_qp._dual_qp_py)    # the Python code, uncompiled
    hess, jac, g = np.eye(1), np.array([[1.0]]), np.array([-1.0])
    d, lam = np.empty(1), np.empty(1)
    for weight in (1.0, 100.0, 1e4):
        delta = dual_qp._relaxed_step_py(hess, np.zeros(1), jac, g, d, lam, weight)
        assert delta == pytest.approx(1.0 / (1.0 + weight), rel=1e-9)
        assert d[0] == pytest.approx(1.0 - delta, rel=1e-9)
    assert dual_qp._relaxed_step_py(hess, np.array([10.0]), jac, g, d, lam, 1.0) == 1.0
    assert d[0] <= 1e-12


def test_solve_keyframe_keeps_the_better_of_the_compiled_and_the_slsqp_point(monkeypatch):
    """A compiled result that is not accepted (here: the guess pushed far off, reported as
    converged) must not win over SLSQP's admissible optimum from the same guess."""
    plan = make_plan(strip([1.0, 1.1, 1.25, 1.25, 1.1], distortion=0.12, seed=3))
    bad_calls = []

    def far_off(problem, x0, *args):
        bad_calls.append(1)
        return np.array(x0) + 5.0, sqp.CONVERGED

    reference = simulate_plan(plan)
    monkeypatch.setattr(keyframes, "keyframe_sqp", far_off)
    result = simulate_plan(plan)
    assert bad_calls
    assert result.feasible == reference.feasible
    assert result.metrics["infeasible_steps"] == []
