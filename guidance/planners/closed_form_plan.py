"""The closed-form planner: the analytic optimum around one threat anywhere in the plane, as a Plan.

It solves a problem with one threat, no exact length and no keep-in range, whose goal lies
within the existence limit about the threat (Theorems 3.3.1 and 4.2.1, less
:data:`~rosefly.guidance.problem.EXISTENCE_MARGIN`), and whose fuel limit, if any, is no shorter than the
optimum.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..closed_form import SingleThreatSolution, single_threat
from ..plan import Plan, polyline_plan
from ..problem import PlannerEntry, PlanningProblem, as_problem, no_optimum, one_threat_refusal, require
from ..threats import Threat

__all__ = ["METHOD", "ENTRY", "accepts", "solve", "plan_closed_form", "closed_form_details"]

METHOD = "closed-form"

# Vertices of a closed-form path: equal steps of exposure, merged with equal steps of polar angle
# so that low-exposure stretches far from the threat are sampled finely too.
_CLOSED_FORM_SAMPLES = 1500


def accepts(problem: PlanningProblem) -> str | None:
    """None when the closed form solves ``problem``, else why not."""
    refusal = one_threat_refusal(problem, METHOD)
    if refusal is not None:
        return refusal
    if problem.length is not None:
        return "the closed form has no exact-length variant; use method 'constrained' (or 'auto') with length"
    error = no_optimum(problem)
    if error is not None:
        return f"{error} The closed form has no fuel-limited variant: use method 'constrained' (or 'auto')"
    _, r0, rf, theta_f = problem.polar()
    length = single_threat(r0, rf, theta_f, problem.threats[0].exponent).length
    if problem.max_length is not None and length > problem.max_length:
        return (f"the closed-form optimum is {length:.6g} m long, above max_length = "
                f"{problem.max_length:.6g} m; use method 'constrained' (or 'auto')")
    return None


def closed_form_details(solution: SingleThreatSolution, threat: Threat) -> dict[str, float]:
    """The scalar results of a closed-form plan (``exact_cost`` for the threat's power)."""
    return {"phi": solution.phi, "theta_f": solution.theta_f, "r0": solution.r0, "rf": solution.rf,
            "r_max": solution.r_max, "arrival_angle": solution.arrival_angle,
            "exact_cost": solution.cost * threat.power}


def solve(problem: PlanningProblem) -> Plan:
    """The closed-form plan of a problem :func:`accepts` (Theorems 3.3.1 and 4.2.1)."""
    threat = problem.threats[0]
    frame, r0, rf, theta_f = problem.polar()
    solution = single_threat(r0, rf, theta_f, threat.exponent)
    n = _CLOSED_FORM_SAMPLES
    r, theta = solution.polar_points(np.linspace(0.0, 1.0, n))
    if theta_f > 0.0:  # add equal steps of angle (exact points via Eq. 3.4 / 4.4) and merge
        theta_even = np.linspace(0.0, theta_f, n)
        theta = np.concatenate([theta, theta_even])
        r = np.concatenate([r, solution.radius(theta_even)])
        order = np.argsort(theta, kind="stable")
        theta, r = theta[order], r[order]
        keep = np.concatenate([[True], np.diff(theta) > 1e-12 * theta_f])
        theta, r = theta[keep], r[keep]
        theta[-1], r[-1] = theta_f, rf
    points = frame.to_local(r, theta)
    points[0], points[-1] = problem.start, problem.goal  # exact end points
    from_radial = solution.k * theta + solution.phi
    return polyline_plan(points, (threat,), METHOD, course=frame.course(theta, from_radial),
                         length=solution.length, details=closed_form_details(solution, threat),
                         solution=solution)


def plan_closed_form(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                     threat: Threat | None = None) -> Plan:
    """Closed-form optimum around one threat anywhere in the plane (Theorems 3.3.1 and 4.2.1).

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem, or the start (east, north), m.
    goal : array_like, optional
        The goal, m, when ``start`` is a point.
    threat : Threat, optional
        The one threat, when ``start`` is a point.

    Raises
    ------
    NoOptimalPathError
        Beyond the existence limit (``theta_f >= 60 deg`` radar, ``180 deg`` passive).
    PlanningError
        A problem the closed form does not solve (see :func:`accepts`).

    Examples
    --------
    >>> from rosefly.guidance import Radar
    >>> from rosefly.guidance.planners.closed_form_plan import plan_closed_form
    >>> p = plan_closed_form((10000.0, 0.0), (7071.07, 7071.07), [Radar(0.0, 0.0)])
    >>> p.method, f"{p.cost:.4e}", p.path[0].tolist(), p.path[-1].tolist()
    ('closed-form', '6.1592e-13', [10000.0, 0.0], [7071.07, 7071.07])
    """
    problem = as_problem(start, goal, threat)
    require(problem, ENTRY)
    return solve(problem)


ENTRY = PlannerEntry(METHOD, accepts, solve)
"""The closed-form planner's registry entry."""

