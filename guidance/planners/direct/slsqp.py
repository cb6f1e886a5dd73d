"""The direct method's solve at a fixed number of knots: SciPy's SLSQP, with feasibility restoration.

:func:`_solve` minimises a family's objective from one initial guess under its constraints (the
keep-in constraints generated on the vertices found outside); where SLSQP stops short, a
Gauss-Newton step onto the constraints recovers a feasible point (:func:`_restore_feasibility`).
:func:`_best_start` keeps the feasible solution of least cost over several guesses, as a
:class:`DirectSolution` (with the length multiplier from the KKT conditions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ...errors import PlanningError
from ...numerics.ranking import cheapest
from ...plan import CONSTRAINT_TOLERANCE
from .objective import _constraints, _Objective, _scaled_objective
from .transcription import _Family, _Problem

__all__ = ["DirectSolution"]

# SLSQP settings: the objective is normalised to about 1.
_FTOL = 1e-12
_MAX_ITERATIONS = 300
_MAX_CONSTRAINT_ROUNDS = 6
# SLSQP can stop short on a degenerate step (a failed line search) at a point that differs with the
# BLAS kernel, just outside the constraints: radar_field_direct at N = 64 on the Katmai kernel
# stopped with status 8 after 213 iterations, 1.08e-8 above its fuel limit, and the planner took
# that for "no feasible path" (converged on one kernel, not on another). A restart from that point
# measured no better (status 8 again); a Gauss-Newton step onto the constraints recovers it
# (:func:`_restore_feasibility`).


@dataclass(frozen=True)
class DirectSolution:
    """One direct solve with a fixed number of knots.

    Attributes
    ----------
    path : numpy.ndarray, shape (M + 1, 2)
        East/north vertices of the optimised path, m: the knots for a polyline, the spline
        samples for a smooth path.
    knots : numpy.ndarray, shape (N + 1, 2)
        East/north knots (start, the ``N - 1`` optimised waypoints, goal), m.
    course : numpy.ndarray or None, shape (M + 1,)
        True course of the smooth path at its vertices, rad clockwise from north (from the
        spline's derivative); None for a polyline.
    cost : float
        Exact exposure of ``path`` (sum over the threats).
    length : float
        Length of ``path``, m.
    segments : int
        ``N``, the number of pieces between knots.
    smooth : bool
        Whether ``path`` samples the spline through the knots.
    family : str
        ``"polar"`` or ``"lateral"``: what the unknowns are.
    polar_threat : int or None
        Polar family: the index (in the threats given) of the threat the knots turn about;
        None for the lateral family.
    iterations : int
        SLSQP iterations (summed over the initial guesses tried).
    success : bool
        Whether SLSQP reported convergence.
    message : str
        SLSQP's message.
    length_multiplier : float
        ``lambda = -d(cost)/d(length)`` of an active length constraint (the multiplier of the
        augmented integrand ``P / r**n + lambda``, Eq. 5.11), in exposure per m; NaN when no
        length constraint is active.
    at_search_bound : bool
        True when some knot rides the search bound (the path ran away towards infinity).
    """

    path: np.ndarray
    knots: np.ndarray
    course: np.ndarray | None
    cost: float
    length: float
    segments: int
    smooth: bool
    family: str
    polar_threat: int | None
    iterations: int
    success: bool
    message: str
    length_multiplier: float
    at_search_bound: bool



def _length_multiplier(problem: _Problem, objective: _Objective, x: np.ndarray, family: _Family) -> float:
    """``-d cost / d length`` from the KKT conditions, physical units; NaN if no length constraint is active.

    Least squares of ``grad J + lambda grad L + sum mu_i grad c_i = 0`` over the free unknowns,
    with the active range constraints ``c_i`` as further columns.
    """
    objective.evaluate(x)
    target = problem.length if problem.length is not None else problem.max_length
    if target is None or abs(objective.length / target - 1.0) > 1e-7:
        return math.nan
    free = (x > family.lower * (1 + 1e-9) + 1e-12) & (x < family.upper * (1 - 1e-9))
    columns = [objective.length_gradient[free]]
    if problem.max_range is not None:
        values, jac = objective.range_value(x), objective.range_jac(x)
        columns += [row[free] for row in jac[values < 1e-7]]
    a = np.stack(columns, axis=1)
    coefficients, *_ = np.linalg.lstsq(a, -objective.cost_gradient[free], rcond=None)
    # normalised exposure per normalised length -> physical: lengths scale by `scale`, the
    # normalised threats already give physical exposure.
    return float(coefficients[0]) / problem.scale


def _restore_feasibility(objective: _Objective, family: _Family, x: np.ndarray, constraints: list[dict],
                         steps: int = 3) -> np.ndarray:
    """Gauss-Newton steps onto the constraints SLSQP left violated (equalities, and inequalities
    below zero), by the least change of the free unknowns; ``x`` unchanged if they do not help.

    SLSQP that stops short (a failed line search) can leave a fuel limit exceeded by ~1e-8
    relative, just outside :data:`CONSTRAINT_TOLERANCE`; its cost is already stationary, so the
    step onto the constraint moves the cost by the multiplier times ~1e-8 of the length.
    """
    def violation(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows, values = [], []
        for c in constraints:
            value, jac = np.atleast_1d(c["fun"](z)), np.atleast_2d(c["jac"](z))
            bad = np.ones(value.shape, bool) if c["type"] == "eq" else value < 0.0
            values.append(value[bad])
            rows.append(jac[bad])
        return np.concatenate(values), np.concatenate(rows, axis=0)

    if not constraints:  # a length weight alone: nothing to restore
        return x
    free = (x > family.lower) & (x < family.upper)
    best, (c, _) = x, violation(x)
    best_norm = float(np.max(np.abs(c), initial=0.0))
    z = x.copy()
    for _ in range(steps):
        c, a = violation(z)
        if c.size == 0 or not np.any(free):
            break
        step, *_ = np.linalg.lstsq(a[:, free], -c, rcond=None)
        z = z.copy()
        z[free] = np.clip(z[free] + step, family.lower, family.upper)
        norm = float(np.max(np.abs(violation(z)[0]), initial=0.0))
        if norm < best_norm:
            best, best_norm = z, norm
    return best


def _solve(problem: _Problem, family: _Family, x0: np.ndarray) -> tuple[np.ndarray, object, _Objective]:
    x0 = np.clip(x0, family.lower, family.upper)
    objective = _scaled_objective(problem, family, x0)
    vertices = family.base.shape[0]
    # Range constraints on a subset of the vertices (a few per knot interval), and then on every
    # vertex found outside (constraint generation): SLSQP slows down badly with thousands.
    rows = np.unique(np.round(np.linspace(0, vertices - 1, min(vertices, 4 * family.segments + 1))).astype(int))
    iterations, x = 0, x0
    for _ in range(_MAX_CONSTRAINT_ROUNDS):
        result = minimize(objective.fun, x, jac=objective.jac, method="SLSQP",
                          bounds=[(family.lower, family.upper)] * x0.size,
                          constraints=_constraints(problem, objective, rows),
                          options={"ftol": _FTOL, "maxiter": _MAX_ITERATIONS})
        x = np.asarray(result.x, dtype=float)
        iterations += int(result.nit)
        if not result.success and np.all(np.isfinite(x)):
            x = _restore_feasibility(objective, family, x, _constraints(problem, objective, rows))
        if problem.max_range is None:
            break
        outside = np.flatnonzero(np.min(objective.range_value(x).reshape(len(problem.threats), -1), axis=0) < -1e-10)
        if outside.size == 0:
            break
        rows = np.union1d(rows, outside)
    result.nit = iterations
    return x, result, objective


def _feasible(problem: _Problem, objective: _Objective, x: np.ndarray) -> bool:
    objective.evaluate(x)
    ok = math.isfinite(objective.cost)
    if problem.length is not None:
        ok &= abs(objective.length / problem.length - 1.0) <= CONSTRAINT_TOLERANCE
    if problem.max_length is not None:
        ok &= objective.length <= problem.max_length * (1.0 + CONSTRAINT_TOLERANCE)
    if problem.max_range is not None:
        ok &= bool(np.all(objective.range_value(x) >= -CONSTRAINT_TOLERANCE))
    return bool(ok)


def _solution(problem: _Problem, family: _Family, x: np.ndarray, result, objective: _Objective,
              iterations: int) -> DirectSolution:
    objective.evaluate(x)
    at_bound = bool(np.any(np.abs(x) > 0.99 * max(abs(family.upper), abs(family.lower))))
    return DirectSolution(path=problem.to_physical(objective.points),
                          knots=problem.to_physical(family.knot_points(x)), course=family.course(x),
                          cost=float(objective.cost), length=float(objective.length * problem.scale),
                          segments=family.segments, smooth=family.spline_rate is not None,
                          family=problem.family, polar_threat=problem.polar_threat,
                          iterations=iterations, success=bool(result.success),
                          message=str(result.message),
                          length_multiplier=_length_multiplier(problem, objective, x, family),
                          at_search_bound=at_bound)


def _best_start(problem: _Problem, family: _Family, guesses: list[np.ndarray]) -> tuple[DirectSolution, np.ndarray]:
    """Solve from every guess; the feasible solution of least cost and its knot values."""
    feasible: list[tuple[float, np.ndarray, object, _Objective]] = []
    iterations = 0
    for x0 in guesses:
        x, result, objective = _solve(problem, family, x0)
        iterations += int(result.nit)
        if _feasible(problem, objective, x):
            feasible.append((objective.cost, x, result, objective))
    if not feasible:
        raise PlanningError(f"the direct planner found no feasible path with {family.segments} segments from "
                            f"{len(guesses)} initial guesses; the constraints may be too tight")
    # mirror-image guesses (both sides of a threat on the start-goal line) tie: the first wins
    _, x, result, objective = cheapest(feasible, lambda entry: entry[0])
    return _solution(problem, family, x, result, objective, iterations), x
