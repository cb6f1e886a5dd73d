"""The direct method's last step: Newton on the optimality conditions of SLSQP's active set.

SLSQP stops when the cost stalls, so its knots are known to about the square root of its
tolerance and where it stops changes with the BLAS kernel; :func:`_kkt_polish` takes Newton steps
on ``grad J = A^T lambda``, ``c_active = 0`` from there, kept only when they help, and
:func:`_polished` applies it to a final solution.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ...plan import CONSTRAINT_TOLERANCE
from .objective import _constraints, _Objective, _scaled_objective
from .slsqp import DirectSolution, _solution
from .transcription import _Family, _Problem

__all__: list[str] = []


def _kkt_residual(objective: _Objective, constraints: list[dict], x: np.ndarray, free: np.ndarray,
                  active: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gradient of the objective, Jacobian and values of the active constraint rows, over ``free``."""
    grad = objective.jac(x)[free]
    rows = [np.atleast_2d(c["jac"](x))[keep][:, free] for c, keep in zip(constraints, active)]
    values = [np.atleast_1d(c["fun"](x))[keep] for c, keep in zip(constraints, active)]
    width = int(np.count_nonzero(free))
    return (grad, np.concatenate(rows, axis=0) if rows else np.zeros((0, width)),
            np.concatenate(values) if values else np.zeros(0))


def _kkt_polish(family: _Family, x: np.ndarray, constraints: list[dict], objective: _Objective) -> np.ndarray:
    """Newton steps on the optimality conditions of SLSQP's active set; ``x`` itself if they do not help.

    SLSQP stops when the cost changes by less than ``ftol`` (1e-12 relative), so the knots are
    known to about its square root: where it stopped changed with the BLAS kernel, and with it
    radar_field_direct's length by 3e-8 relative and its courses by 1e-6 rad, although the cost
    agreed to 1e-12. Newton on ``grad J = A^T lambda``, ``c_active = 0`` (the Hessian of the
    Lagrangian by forward differences of the exact gradients, once) converges to one point from
    each of them (there: lengths to 2e-15, courses to 7e-11 rad on four kernels). Bounds and
    inequalities active at SLSQP's point (within 1e-9) stay active, redundant rows compressed to
    the directions they constrain; a step is kept only if it lowers the residual, keeps every
    constraint within :data:`CONSTRAINT_TOLERANCE` and, from a feasible start, does not raise the
    cost beyond rounding.
    A spline riding a keep-in circle (radar_130_max_range: 969 active samples of rank 77 on 127
    knots) defeats it: the first step raises the cost and SLSQP's point is kept.
    """
    span = family.upper - family.lower
    free = (x - family.lower > 1e-9 * span) & (family.upper - x > 1e-9 * span)
    if not np.any(free):
        return x
    active = []
    for c in constraints:
        value = np.atleast_1d(c["fun"](x))
        active.append(np.ones(value.shape, bool) if c["type"] == "eq" else value < 1e-9)

    def residual(z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Norm, gradient, compressed active Jacobian and values, their multipliers, and the
        multipliers of the raw rows (``A_raw^T lam_raw = A^T lam``)."""
        grad, a, values = _kkt_residual(objective, constraints, z, free, active)
        lam, lam_raw = np.zeros(0), np.zeros(a.shape[0])
        if a.shape[0]:
            u, sigma, vt = np.linalg.svd(a, full_matrices=False)
            keep = sigma > 1e-8 * sigma[0]
            a, values, u = sigma[keep, None] * vt[keep], u[:, keep].T @ values, u[:, keep]
            lam = np.linalg.lstsq(a.T, grad, rcond=None)[0]
            lam_raw = u @ lam
        stationarity = grad - a.T @ lam
        norm = float(max(np.max(np.abs(stationarity)), np.max(np.abs(values), initial=0.0)))
        return norm, grad, a, values, lam, lam_raw

    start_cost, start_within = objective.fun(x), _within(constraints, x)
    best, (best_norm, grad, a, values, lam, lam_raw) = x, residual(x)
    index = np.flatnonzero(free)
    _, a_raw, _ = _kkt_residual(objective, constraints, x, free, active)
    base = grad - a_raw.T @ lam_raw
    columns = []
    for j in index:
        h = 1e-7 * max(abs(float(x[j])), 1e-3 * span)
        shifted = x.copy()
        shifted[j] += h
        g2, a2, _ = _kkt_residual(objective, constraints, shifted, free, active)
        columns.append((g2 - a2.T @ lam_raw - base) / h)
    hessian = np.array(columns).T
    hessian = 0.5 * (hessian + hessian.T)
    z = x
    for _ in range(4):
        m = a.shape[0]
        kkt = np.block([[hessian, -a.T], [a, np.zeros((m, m))]])
        delta = np.linalg.lstsq(kkt, -np.concatenate([grad - a.T @ lam, values]), rcond=1e-13)[0]
        z = z.copy()
        z[index] += delta[:index.size]
        if np.any(z[index] <= family.lower) or np.any(z[index] >= family.upper):
            break
        norm, grad, a, values, lam, lam_raw = residual(z)
        # from a feasible start the cost may not rise beyond rounding; from an infeasible one it
        # rises as the step restores the constraints
        cost_ok = objective.fun(z) <= start_cost * (1 + 1e-12) or not start_within
        if not (norm < best_norm and _within(constraints, z) and cost_ok):
            break
        best, best_norm = z, norm
        if norm < 1e-13:
            break
    return best


def _within(constraints: list[dict], x: np.ndarray) -> bool:
    """Whether ``x`` meets every constraint to :data:`CONSTRAINT_TOLERANCE`."""
    for c in constraints:
        value = np.atleast_1d(c["fun"](x))
        if np.any(np.abs(value) > CONSTRAINT_TOLERANCE) if c["type"] == "eq" else np.any(value < -CONSTRAINT_TOLERANCE):
            return False
    return True


def _polished(problem: _Problem, family: _Family, x: np.ndarray,
              solution: DirectSolution) -> tuple[DirectSolution, np.ndarray]:
    """The final solution after :func:`_kkt_polish` (range constraints at every vertex)."""
    objective = _scaled_objective(problem, family, x)
    rows = np.arange(family.base.shape[0])
    polished = _kkt_polish(family, x, _constraints(problem, objective, rows), objective)
    if polished is x:
        return solution, x
    status = SimpleNamespace(success=solution.success, message=solution.message)
    return _solution(problem, family, polished, status, objective, solution.iterations), polished
