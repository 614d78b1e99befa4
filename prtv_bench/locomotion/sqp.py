"""A compiled sequential quadratic programme for one keyframe (SLSQP's method, no Python in
its loop).

A keyframe that no template fits is solved by minimising the shape objective under
``g(x) ≥ 0`` (:func:`.keyframes.solve_keyframe`). scipy's SLSQP did that from Python: each of
its ~9 iterations called back into Python for the objective, its gradient, the constraint
values and their Jacobian, and went through scipy's wrapper, for a problem of 6 or 9
variables. The compiled kernel evaluating g was a fraction of the ~2 ms a solve took; the
callbacks, the wrapper and SLSQP's general least-squares subproblem were the rest, and the
solves were a third of the time of rolling a PRT-V plan. This module runs the same method
as one compiled call:

- **Subproblem** (each iteration): the quadratic programme
  ``min ½dᵀBd + ∇fᵀd  s.t.  J d ≥ −g`` (J the forward-difference Jacobian of g, step
  1e-6 in units of L̂, as the Python code used), solved by the dual active-set method of
  Goldfarb and Idnani (*Math. Programming* 27, 1983): it starts from the unconstrained
  minimum −B⁻¹∇f and adds the most violated constraint at a time, keeping the active
  normals in the factorisation J_Gᵀ N = [R; 0] with J_G = L⁻ᵀQ (B = LLᵀ), updated by Givens
  rotations when a constraint enters or leaves. It needs no feasible start and reports an
  inconsistent linearisation as infeasible.
- **Merit and line search** (Han, Powell): the ℓ₁ merit f + Σ μᵢ max(0, −gᵢ) with Powell's
  penalties μᵢ ← max(|λᵢ|, ½(μᵢ + |λᵢ|)); a step α = 1 is shrunk by quadratic
  interpolation (to no less than 0.1 α) until the merit falls by a tenth of its
  directional derivative, at most 10 times, as in Kraft's SLSQP (DFVLR-FB 88-28, 1988).
- **Hessian**: B starts as the identity and takes Powell's damped BFGS update of the
  Lagrangian's gradient, which keeps it positive definite.
- **Stop**: as SLSQP with ``ftol``: when the objective changes by less than ``ftol`` (or
  the step is shorter than it) and the constraints are violated by less than ``ftol`` in
  all.
- **Inconsistent linearisation**: relaxed as SLSQP relaxes it (:func:`.dual_qp._relaxed_step_py`).

The method is SLSQP's, not its code: the iterates differ in their rounding and in details
of the subproblem (SLSQP solves it as a least-squares problem with NNLS), so a keyframe may
come out a little different (a local optimum of the shape cost other than SLSQP's on 3 of
the 23 keyframes of the test's PRT-V plan). When the relaxed subproblem prefers δ = 1 (the
objective outweighs the relaxation), a step toward feasibility alone is sought
(``FEASIBILITY_WEIGHT``, the objective left out, the penalties raised until the step
descends); only when there is none either does the solver stop with
``NO_FEASIBLE_STEP``. When it stops without converging (that, a failed line search, the
iteration limit, a non-finite value, a subproblem it could not solve) or its point is not
accepted, the caller also considers the guess itself and runs scipy's SLSQP from the same
guess, as it always did, keeping the best point; after ``NO_FEASIBLE_STEP`` it does not
run SLSQP (see :func:`.keyframes.solve_keyframe`).
The code is plain Python over numpy arrays compiled
by numba (:func:`keyframe_sqp` compiles it on first use, its on-disk cache keyed to this
file, :data:`prtv_bench.numba_support.COMPILED_MODULES`); without numba (``PRTV_BENCH_NUMBA=0``)
the caller uses scipy's SLSQP as before. ``tests/locomotion/test_sqp.py`` compares the
subproblem solver with an exhaustive active-set search and the whole method with SLSQP.
"""

from __future__ import annotations

import logging

import numpy as np

import prtv_bench.locomotion.dual_qp as dual_qp
from prtv_bench.numba_support import njit

log = logging.getLogger(__name__)

#: return codes of :func:`_sqp_py`
CONVERGED, SUBPROBLEM_FAILED, LINE_SEARCH_FAILED, ITERATION_LIMIT, NOT_FINITE = range(5)
#: return code of :func:`_sqp_py` when no step reduces the linearised violation, even with
#: the objective left out (see _sqp_py)
NO_FEASIBLE_STEP = 5

#: the weight of the relaxation variable of an inconsistent subproblem (dual_qp)
RELAX_WEIGHT = 100.0
#: the same weight when the objective is left out (is there any step toward feasibility?)
FEASIBILITY_WEIGHT = 1e4

#: the compiled functions, once built (see _build); _values_jit is kernels' compiled kernel
_values_jit = None
_relaxed_jit = None
_qp_jit = None
_objective_jit = None
_batch_jit = None
_linearise_jit = None
_sqp = None
_project = None
_state = "unset"    # "unset" | "numba" | "off"


def _objective_py(x, guess, weight, base, free, scale, l_ref, members, ends, grad, pose):
    """The shape objective of :meth:`.keyframes.KeyframeProblem.objective` at x (n,) and
    its exact gradient (into ``grad``); ``pose`` (6, 3) receives the pose of x."""
    for i in range(6):
        for c in range(3):
            pose[i, c] = base[i, c]
    for f in range(free.shape[0]):
        for c in range(3):
            pose[free[f], c] = x[3 * f + c] * scale
    nodes = np.zeros((6, 3))
    value = 0.0
    for q in range(members.shape[0]):
        i, j = ends[members[q], 0], ends[members[q], 1]
        vx = pose[j, 0] - pose[i, 0]
        vy = pose[j, 1] - pose[i, 1]
        vz = pose[j, 2] - pose[i, 2]
        length = np.sqrt(vx * vx + vy * vy + vz * vz)
        ratio = length / l_ref
        over = ratio - 1.1 if ratio > 1.1 else 0.0
        value += 0.1 * (ratio - 1.0) ** 2 + 100.0 * over * over
        den = length * l_ref if length * l_ref > 1e-12 else 1e-12
        coef = (0.2 * (ratio - 1.0) + 200.0 * over) / den
        nodes[j, 0] += coef * vx
        nodes[j, 1] += coef * vy
        nodes[j, 2] += coef * vz
        nodes[i, 0] -= coef * vx
        nodes[i, 1] -= coef * vy
        nodes[i, 2] -= coef * vz
    for f in range(free.shape[0]):
        for c in range(3):
            k = 3 * f + c
            step = x[k] - guess[k]
            value += weight * step * step
            grad[k] = nodes[free[f], c] * scale + 2.0 * weight * step
    return value


def _batch_py(x, count, step, base, free, scale, members, triples, face, pairs, weights,
              sup_n, sup_c, reg_n, reg_c, lim, sign, ends, out, manip, poses):
    """g at x (row 0 of ``out``) and, for ``count`` > 1, at x + step·eᵢ (rows 1..n), from
    one call of the compiled kernel (its near-pair rule then spans the batch, as the
    Python code's forward-difference batches do). False when a value is not finite."""
    for k in range(count):
        for i in range(6):
            for c in range(3):
                poses[k, i, c] = base[i, c]
        for f in range(free.shape[0]):
            for c in range(3):
                v = x[3 * f + c]
                if k == 3 * f + c + 1:
                    v = v + step
                poses[k, free[f], c] = v * scale
    _values_jit(poses[:count], members, triples, face, pairs, free, weights, sup_n, sup_c,
                reg_n, reg_c, lim, scale, sign, ends, out[:count], -np.inf, manip[:count])
    for k in range(count):
        for c in range(out.shape[1]):
            if not np.isfinite(out[k, c]):
                return False
    return True


def _linearise_py(x, step, base, free, scale, members, triples, face, pairs, weights, sup_n,
                  sup_c, reg_n, reg_c, lim, sign, ends, out, manip, poses, g, jac):
    """g at x (into ``g``) and its forward-difference Jacobian (into ``jac``, (m, n)), from
    one batch of n + 1 poses (:func:`_batch_py`); False when a value is not finite."""
    n = x.shape[0]
    if not _batch_jit(x, n + 1, step, base, free, scale, members, triples, face, pairs,
                      weights, sup_n, sup_c, reg_n, reg_c, lim, sign, ends, out, manip,
                      poses):
        return False
    for c in range(g.shape[0]):
        g[c] = out[0, c]
    for i in range(n):
        for c in range(g.shape[0]):
            jac[c, i] = (out[i + 1, c] - g[c]) / step
    return True


def _sqp_py(x0, guess, weight, base, free, scale, l_ref, members, triples, face, pairs,
            weights, sup_n, sup_c, reg_n, reg_c, lim, sign, ends, size, max_iterations,
            ftol, step, x_out):
    """The method of the module docstring from x0; the point into ``x_out``. Returns
    (CONVERGED or the reason it stopped, iterations)."""
    n = x0.shape[0]
    m = size
    poses = np.empty((n + 1, 6, 3))
    out = np.empty((n + 1, m))
    manip = np.empty(n + 1)
    pose = np.empty((6, 3))
    x = x0.copy()
    grad = np.empty(n)
    f = _objective_jit(x, guess, weight, base, free, scale, l_ref, members, ends, grad, pose)
    g = np.empty(m)
    jac = np.empty((m, n))
    if not _linearise_jit(x, step, base, free, scale, members, triples, face, pairs, weights,
                          sup_n, sup_c, reg_n, reg_c, lim, sign, ends, out, manip, poses, g,
                          jac):
        x_out[:] = x
        return NOT_FINITE, 0
    hess = np.eye(n)
    mu = np.zeros(m)
    lam = np.zeros(m)
    d = np.empty(n)
    xt = np.empty(n)
    grad_t = np.empty(n)
    rhs = np.empty(m)
    for it in range(max_iterations):
        for c in range(m):
            rhs[c] = -g[c]
        status = _qp_jit(hess, grad, jac, rhs, d, lam, 1e-12)
        if status == 2:                     # (rounding) restart the Hessian once
            hess = np.eye(n)
            status = _qp_jit(hess, grad, jac, rhs, d, lam, 1e-12)
        relax = 0.0
        restoring = False
        if status == 1:                     # an inconsistent linearisation
            relax = _relaxed_jit(hess, grad, jac, g, d, lam, RELAX_WEIGHT)
            status = 0
            if relax >= 1.0 - 1e-9:
                # the objective outweighs the relaxation: a step toward feasibility alone,
                # if there is one (else the linearisation offers none: NO_FEASIBLE_STEP)
                relax = _relaxed_jit(hess, np.zeros(n), jac, g, d, lam, FEASIBILITY_WEIGHT)
                if relax >= 1.0 - 1e-9:
                    x_out[:] = x
                    return NO_FEASIBLE_STEP, it
                restoring = True
        if status != 0:
            x_out[:] = x
            return SUBPROBLEM_FAILED, it
        violation = 0.0
        plain = 0.0
        for c in range(m):
            if not restoring:               # (a feasibility step's multipliers are not f's)
                mu[c] = max(abs(lam[c]), 0.5 * (mu[c] + abs(lam[c])))
            if g[c] < 0.0:
                violation += mu[c] * -g[c]
                plain -= g[c]
        slope = -(1.0 - relax) * violation
        for k in range(n):
            slope += grad[k] * d[k]
        if restoring and not slope < 0.0:
            # raise the penalties of the violated constraints until the step descends
            extra = slope / ((1.0 - relax) * plain) + 1.0
            for c in range(m):
                if g[c] < 0.0:
                    mu[c] += extra
                    violation += extra * -g[c]
            slope = -(1.0 - relax) * plain
        if restoring:
            lam[:] = 0.0                    # the Hessian then follows f alone
        merit = f + violation
        if not slope < 0.0:
            step_norm = 0.0
            for k in range(n):
                step_norm += d[k] * d[k]
            infeasible = 0.0
            for c in range(m):
                if g[c] < 0.0:
                    infeasible -= g[c]
            x_out[:] = x
            if np.sqrt(step_norm) < ftol and infeasible < ftol:
                return CONVERGED, it
            return LINE_SEARCH_FAILED, it
        alpha = 1.0
        accepted = False
        f_t = 0.0
        for _ in range(10):
            for k in range(n):
                xt[k] = x[k] + alpha * d[k]
            f_t = _objective_jit(xt, guess, weight, base, free, scale, l_ref, members,
                                 ends, grad_t, pose)
            finite = _batch_jit(xt, 1, step, base, free, scale, members, triples, face,
                                pairs, weights, sup_n, sup_c, reg_n, reg_c, lim, sign, ends,
                                out, manip, poses)
            merit_t = np.inf
            if finite and np.isfinite(f_t):
                merit_t = f_t
                for c in range(m):
                    if out[0, c] < 0.0:
                        merit_t += mu[c] * -out[0, c]
            if merit_t - merit <= 0.1 * alpha * slope:
                accepted = True
                break
            shrink = 0.1
            if merit_t < np.inf:
                shrink = max(0.5 * alpha * slope / (alpha * slope - (merit_t - merit)), 0.1)
            alpha *= min(shrink, 1.0)
        if not accepted:
            x_out[:] = x
            return LINE_SEARCH_FAILED, it
        infeasible = 0.0
        for c in range(m):
            if out[0, c] < 0.0:
                infeasible -= out[0, c]
        moved = 0.0
        for k in range(n):
            moved += (alpha * d[k]) ** 2
        if (abs(f_t - f) < ftol or np.sqrt(moved) < ftol) and infeasible < ftol:
            for k in range(n):
                x_out[k] = xt[k]
            return CONVERGED, it + 1
        # the Lagrangian's gradient before and after the step (the same multipliers)
        old_l = np.empty(n)
        for k in range(n):
            s = grad[k]
            for c in range(m):
                s -= jac[c, k] * lam[c]
            old_l[k] = s
        if not _linearise_jit(xt, step, base, free, scale, members, triples, face, pairs,
                              weights, sup_n, sup_c, reg_n, reg_c, lim, sign, ends, out,
                              manip, poses, g, jac):
            x_out[:] = x
            return NOT_FINITE, it + 1
        s_vec = np.empty(n)
        y_vec = np.empty(n)
        for k in range(n):
            grad[k] = grad_t[k]
            s = grad[k]
            for c in range(m):
                s -= jac[c, k] * lam[c]
            y_vec[k] = s - old_l[k]
            s_vec[k] = xt[k] - x[k]
            x[k] = xt[k]
        f = f_t
        # Powell's damped BFGS update (keeps hess positive definite)
        hs = hess @ s_vec
        shs = 0.0
        sy = 0.0
        for k in range(n):
            shs += s_vec[k] * hs[k]
            sy += s_vec[k] * y_vec[k]
        if shs > 1e-300:
            if sy < 0.2 * shs:
                theta = 0.8 * shs / (shs - sy)
                for k in range(n):
                    y_vec[k] = theta * y_vec[k] + (1.0 - theta) * hs[k]
                sy = 0.2 * shs
            if sy > 1e-300:
                for i in range(n):
                    for j in range(n):
                        hess[i, j] += y_vec[i] * y_vec[j] / sy - hs[i] * hs[j] / shs
    for k in range(n):
        x_out[k] = x[k]
    return ITERATION_LIMIT, max_iterations


def _project_py(x0, base, free, scale, members, triples, face, pairs, weights, sup_n, sup_c,
                reg_n, reg_c, lim, accept_lim, sign, ends, size, iterations, reach, slack,
                step, x_out):
    """:func:`.keyframes._project` compiled: a few minimum-norm Gauss-Newton corrections of
    x0 onto the constraints below ``slack`` (kept as they become active); True with the
    point in ``x_out`` when it meets the limits ``accept_lim``, else False."""
    n = x0.shape[0]
    m = size
    poses = np.empty((n + 1, 6, 3))
    out = np.empty((n + 1, m))
    manip = np.empty(n + 1)
    x = x0.copy()
    g = np.empty(m)
    jac = np.empty((m, n))
    active = np.zeros(m, dtype=np.bool_)
    for _ in range(iterations):
        if not _linearise_jit(x, step, base, free, scale, members, triples, face, pairs,
                              weights, sup_n, sup_c, reg_n, reg_c, lim, sign, ends, out, manip,
                              poses, g, jac):
            return False        # not finite: leave the verdict to the full solve
        low = 0
        for c in range(m):
            if not g[c] >= -reach:
                return False    # far from feasible
            if g[c] < slack:
                active[c] = True
                low += 1
        if low == 0:
            break
        k = 0
        for c in range(m):
            if active[c]:
                k += 1
        rows = np.empty((k, n))
        rhs = np.empty(k)
        k = 0
        for c in range(m):
            if active[c]:
                for i in range(n):
                    rows[k, i] = jac[c, i]
                rhs[k] = 2.0 * slack - g[c]
                k += 1
        d = np.linalg.lstsq(rows, rhs, rcond=_EPS64 * max(k, n))[0]
        for i in range(n):
            x[i] += d[i]
    _batch_jit(x, 1, step, base, free, scale, members, triples, face, pairs, weights, sup_n,
               sup_c, reg_n, reg_c, accept_lim, sign, ends, out, manip, poses)
    for c in range(m):
        if not out[0, c] >= -1e-7:
            return False
    for i in range(n):
        x_out[i] = x[i]
    return True


#: the rounding unit of float64 (numpy's lstsq cut-off is this times the larger dimension)
_EPS64 = float(np.finfo(np.float64).eps)


def _build() -> None:
    """Compile this module's functions (numba, cached on disk) over kernels' compiled
    constraint kernel; leaves the module "off" when that kernel is not in use."""
    global _values_jit, _qp_jit, _relaxed_jit, _objective_jit, _batch_jit, _linearise_jit
    global _sqp, _project, _state
    import prtv_bench.locomotion.kernels as kernels

    if kernels.backend() != "numba":
        _state = "off"
        return
    try:
        _values_jit = kernels._kernel
        # the callee first, as a global of its module (compiled code reads it there)
        dual_qp._qp_jit = _qp_jit = njit(dual_qp._dual_qp_py)
        _relaxed_jit = njit(dual_qp._relaxed_step_py)
        _objective_jit = njit(_objective_py)
        _batch_jit = njit(_batch_py)
        _linearise_jit = njit(_linearise_py)
        _sqp = njit(_sqp_py)
        _project = njit(_project_py)
        _warm_up(kernels)       # numba compiles on the first call: fail here, not in a roll
        _state = "numba"
    except Exception as err:  # noqa: BLE001 - any failure to compile: SLSQP (scipy) decides
        _sqp = _project = None
        _state = "off"
        log.warning("compiled keyframe SQP unavailable (%s: %s); SLSQP (scipy) solves "
                    "every keyframe", type(err).__name__, err)


def _warm_up(kernels) -> None:
    """Compile (or load from the cache) both entry points with the argument types of a real
    call: a regular octahedron on its first three nodes, the other three free."""
    from prtv_bench.locomotion.truss import regular_octahedron

    (members, triples, face, pairs, free, weights, sup_n, sup_c, reg_n, reg_c,
     lim), size = kernels.warm_up_problem()
    base = np.ascontiguousarray(regular_octahedron(1.0), dtype=np.float64)
    x0 = base[3:].ravel().copy()
    out = np.empty(len(x0))
    rest = (members, triples, face, pairs, weights, sup_n, sup_c, reg_n, reg_c, lim)
    _sqp(x0, x0, 0.05, base, free, 1.0, 1.0, *rest, kernels._SIGN, kernels._MEMBER_ENDS,
         size, 1, 1e-7, 1e-6, out)
    _project(x0, base, free, 1.0, *rest, lim, kernels._SIGN, kernels._MEMBER_ENDS, size, 1,
             0.05, 1e-3, 1e-6, out)


def keyframe_sqp(problem, x0: np.ndarray, guess: np.ndarray, weight: float,
                 max_iterations: int, ftol: float, step: float
                 ) -> tuple[np.ndarray | None, int]:
    """Minimise ``problem``'s shape objective (:meth:`~.keyframes.KeyframeProblem.objective`
    with ``guess`` and ``weight``) under its constraints from x0 (normalised coordinates)
    with the compiled method: (the point, CONVERGED) when it converged, else (the last
    iterate, the reason it stopped), None for the point when it is not finite. (None, -1)
    when the compiled code is not in use (``PRTV_BENCH_NUMBA=0``, no numba)."""
    if _state == "unset":
        _build()
    if _sqp is None:
        return None, -1
    (members, triples, face, pairs, free, weights, sup_n, sup_c, reg_n, reg_c,
     lim) = problem._kernel_args
    from prtv_bench.locomotion.kernels import _MEMBER_ENDS, _SIGN

    x = np.array(x0, dtype=np.float64)
    status, _ = _sqp(np.ascontiguousarray(x0, dtype=np.float64),
                     np.ascontiguousarray(guess, dtype=np.float64), float(weight),
                     np.ascontiguousarray(problem.base, dtype=np.float64), free,
                     problem.scale, problem.l_ref, members, triples, face, pairs, weights,
                     sup_n, sup_c, reg_n, reg_c, lim, _SIGN, _MEMBER_ENDS, problem.size,
                     int(max_iterations), float(ftol), float(step), x)
    return (x if np.isfinite(x).all() else None), status


def keyframe_projection(problem, accept, x0: np.ndarray, step: float, iterations: int,
                        reach: float, slack: float) -> tuple[bool, np.ndarray | None]:
    """:func:`.keyframes._project` from the compiled code: (True, the point or None), or
    (False, None) when the compiled code is not in use or ``accept`` differs from
    ``problem`` in more than its limits (the caller then runs the numpy code)."""
    if _state == "unset":
        _build()
    if (_project is None or accept.size != problem.size or accept.scale != problem.scale
            or not np.array_equal(accept.base, problem.base)
            or any(a is not b and not np.array_equal(a, b) for a, b in
                   zip(accept._kernel_args[:-1], problem._kernel_args[:-1], strict=True))):
        return False, None
    (members, triples, face, pairs, free, weights, sup_n, sup_c, reg_n, reg_c,
     lim) = problem._kernel_args
    from prtv_bench.locomotion.kernels import _MEMBER_ENDS, _SIGN

    x = np.empty(len(x0))
    ok = _project(np.ascontiguousarray(x0, dtype=np.float64),
                  np.ascontiguousarray(problem.base, dtype=np.float64), free, problem.scale,
                  members, triples, face, pairs, weights, sup_n, sup_c, reg_n, reg_c, lim,
                  accept._kernel_args[-1], _SIGN, _MEMBER_ENDS, problem.size,
                  int(iterations), float(reach), float(slack), float(step), x)
    return True, (x if ok else None)
