"""The constrained planner's entry: one threat, a fuel limit or an exact length, planned as the extremal.

:func:`plan_constrained` (and the registry's :func:`solve`) returns the closed-form optimum when a
fuel limit does not bind, the straight segment at the distance itself, and otherwise the
length-constrained extremal of :mod:`.extremal` sampled as a polyline (:func:`_polyline`).
:func:`length_bounds` gives the lengths of minimising paths.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InfeasiblePlanError, LengthBoundError, PlanningError
from ...frame import ThreatFrame
from ...numerics.blas_threads import single_blas_thread
from ...plan import Plan, polyline_plan
from ...problem import PlannerEntry, PlanningProblem, as_problem, one_threat_refusal, optimum_exists, require
from ...threats import Threat
from .. import closed_form_plan
from .extremal import (_FINE_SAMPLES, _STRAIGHT_REL, ConstrainedSolution, _check_problem, _fold, _fold_member, _solution,
                       _solve_length, _start)

__all__ = ["length_bounds", "plan_constrained", "METHOD", "ENTRY", "accepts", "solve"]

METHOD = "constrained"

# Vertices of the path: steps of at most _POLYLINE_STEP in both ``ds / r`` (the angle a segment
# spans as seen from the threat) and the turn of the track; chords then keep the polyline's
# exposure and length within ~1e-8 of the curve's.
_POLYLINE_STEP = 5e-4


def _polyline(frame: ThreatFrame, sol: ConstrainedSolution) -> tuple[np.ndarray, np.ndarray]:
    """Vertices at equal steps of ``max(ds / r, turn of the track)`` and their true courses."""
    t = np.linspace(0.0, 1.0, _FINE_SAMPLES)
    r, _, alpha = sol.polar_points(t)
    # The track turns at d(theta + a)/dsigma = sin(a) (1 + G) = n sin(a) / (1 + lambda r**n).
    turn = sol.exponent * np.sin(alpha) / (1.0 + sol.multiplier * r**sol.exponent)
    rate = sol.span * np.maximum(1.0, np.abs(turn))
    measure = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    count = max(int(math.ceil(measure[-1] / _POLYLINE_STEP)), 16) + 1
    t_v = np.interp(np.linspace(0.0, measure[-1], count), measure, t)
    t_v[0], t_v[-1] = 0.0, 1.0
    r, theta, from_radial = sol.polar_points(t_v)
    return frame.to_local(r, theta), frame.course(theta, from_radial)


def _one_threat(problem: PlanningProblem, who: str) -> tuple[Threat, ThreatFrame, float, float, float]:
    """The threat of a one-threat problem, its frame, start and goal range (m) and goal angle (rad)."""
    if len(problem.threats) != 1:
        raise PlanningError(f"{who} handles exactly one threat, got {len(problem.threats)}; use method 'direct' "
                            "(or 'auto') for several threats", field="threats")
    return (problem.threats[0], *problem.polar())


def _details(sol: ConstrainedSolution, threat: Threat, active: bool) -> dict[str, float]:
    return {"lambda": sol.multiplier * threat.power, "theta_f": sol.theta_f, "r0": sol.r0,
            "rf": sol.rf, "r_max": sol.r_max, "r_min": sol.r_min,
            "exact_cost": sol.cost * threat.power, "exact_length": sol.length,
            "first_integral": sol.first_integral * threat.power,
            "legendre_margin": min(1.0 + sol.multiplier * sol.r_max**sol.exponent,
                                   1.0 + sol.multiplier * sol.r_min**sol.exponent),
            "residual": sol.residual, "chebyshev_tail": sol.chebyshev_tail,
            "collocation_nodes": float(sol.nodes), "active": 1.0 if active else 0.0}


def _straight_plan(problem: PlanningProblem, threat: Threat, theta_f: float) -> Plan:
    if math.isclose(theta_f, math.pi, rel_tol=0.0, abs_tol=1e-12):
        raise InfeasiblePlanError(
            "the only path of this length is the straight segment, which passes through the "
            f"{threat.label}: its exposure is infinite", field=problem.length_limit[0])
    return polyline_plan(np.array([problem.start, problem.goal], dtype=float), (threat,), METHOD,
                         details={"lambda": math.inf, "theta_f": theta_f, "active": 1.0})


_NEEDS_ONE = "the constrained planner needs exactly one of max_length (a fuel limit) and length (an exact length)"


def accepts(problem: PlanningProblem) -> str | None:
    """None when the constrained planner solves ``problem`` (one threat, a length constraint), else why not."""
    refusal = one_threat_refusal(problem, METHOD)
    if refusal is not None:
        return refusal
    if problem.length_limit is None:
        return _NEEDS_ONE
    return None


def solve(problem: PlanningProblem) -> Plan:
    """The constrained plan of a well-posed problem :func:`accepts` (see :func:`plan_constrained`)."""
    threat, frame, r0, rf, theta_f = _one_threat(problem, f"method {METHOD!r}")
    name, limit = problem.length_limit
    d = problem.distance
    if problem.max_length is not None and optimum_exists(theta_f, threat.exponent):
        closed = closed_form_plan.solve(problem)
        if closed.length <= problem.max_length:
            return dataclasses.replace(closed, method=METHOD,
                                       details=dict(closed.details, **{"lambda": 0.0, "active": 0.0}))
    if limit <= d * (1.0 + _STRAIGHT_REL):
        return _straight_plan(problem, threat, theta_f)
    if theta_f == 0.0:
        raise LengthBoundError(
            f"length {limit:.9g} m is above the longest minimising path {d:.9g} m: start and goal lie "
            f"on one ray from the {threat.label}, where the only minimising path is the radial "
            "segment", length=limit, bound=d, which="longest", field=name)
    prob = _check_problem(r0, rf, theta_f, threat.exponent)
    sol = _solution(prob, _solve_length(prob, r0, limit, name), r0)
    path, course = _polyline(frame, sol)
    path[0], path[-1] = problem.start, problem.goal
    return polyline_plan(path, (threat,), METHOD, course=course, details=_details(sol, threat, True), solution=sol)


ENTRY = PlannerEntry(METHOD, accepts, solve)
"""The constrained planner's registry entry."""


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_constrained(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None, threat: Threat | None = None,
                     *, max_length: float | None = None, length: float | None = None) -> Plan:
    """Minimum-exposure plan around one threat with a fuel limit or an exact length.

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem (with one threat and one length constraint; nothing else given), or the
        start (east, north), m.
    goal : array_like, optional
        The goal, m, when ``start`` is a point.
    threat : Threat, optional
        The one radar or passive sensor, when ``start`` is a point.
    max_length : float, optional
        Fuel limit, m: the best path no longer than this. When the unconstrained closed-form
        optimum exists and is no longer, the limit is inactive: the plan is the closed-form path
        (its ``solution`` the closed form) under method ``"constrained"``, ``lambda = 0`` and
        ``active = 0``. Beyond 60 deg (radar) the limit is always active.
    length : float, optional
        Exact length (arrival time times speed, loiter), m. Give exactly one of the two.

    Returns
    -------
    Plan
        Method ``"constrained"``, ``solution`` the :class:`ConstrainedSolution` (None for the
        straight segment). ``plan.cost`` is the exact exposure of the polyline, ``plan.length``
        its length (within ~1e-8 of the constraint, never above it).
        Diagnostics: ``lambda`` (multiplier for the threat's power: ``dJ/dL = -lambda``,
        m**-exponent), ``theta_f``, ``r0``, ``rf``, ``r_max``, ``r_min``, ``exact_cost`` and
        ``exact_length`` (of the smooth extremal), ``first_integral``, ``legendre_margin``
        (least ``1 + lambda r**n``), ``residual``, ``chebyshev_tail``, ``collocation_nodes``,
        ``active``.

    Raises
    ------
    LengthBoundError
        The length is below the straight-line distance or above the longest minimising path.
    PlanningError
        Neither or both of ``max_length`` and ``length``, a start or goal on the threat, or a
        solver failure.
    """
    if max_length is not None and length is not None:
        raise PlanningError(_NEEDS_ONE, field="length")
    problem = as_problem(start, goal, threat, max_length=max_length, length=length)
    require(problem, ENTRY)
    return solve(problem)


def length_bounds(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                  threat: Threat | None = None) -> tuple[float, float]:
    """Lengths of minimising paths: (straight-line distance, longest minimising path), m.

    The upper bound is found to a relative :data:`FOLD_TOLERANCE`; it is ``inf`` when no
    unconstrained optimum exists (radar at 60 deg or more,
    passive sensor at 180 deg) and the distance itself when start and goal are on one ray.
    ``start`` may be a one-threat :class:`~rosefly.guidance.problem.PlanningProblem` (its constraints
    are ignored).
    """
    problem = as_problem(start, goal, threat)
    threat, _, r0, rf, theta_f = _one_threat(problem, "length_bounds")
    d = problem.distance
    if theta_f == 0.0:
        return d, d
    prob = _check_problem(r0, rf, theta_f, threat.exponent)
    if prob.k * prob.theta_f >= math.pi:
        return d, math.inf
    return d, _fold_member(prob, *_fold(prob, _start(prob))).param * r0
