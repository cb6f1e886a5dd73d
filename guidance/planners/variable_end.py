"""Variable end points (Hebert Sec. 8.3, Figs. 8.1-8.2): the least-exposure path to a line or a circle.

The end point is free on a goal curve ``c(t)`` (:mod:`rosefly.guidance.goal_curves`). With ``J*(t)`` the
optimum of the fixed-end problem to ``c(t)`` (any planner), the variable-end optimum is
``min_t J*(t)``; at an interior minimum ``dJ*/dt = 0``, and since the end-point sensitivity of an
isotropic cost ``integral (G + w) ds`` is ``dJ*/dx_f = (G + w)(x_f) x'(s_f)`` (the momentum of the
extremal), ``dJ*/dt = (G + w) x'(s_f) . c'(t) = 0``: the transversality condition, the path meeting the
curve orthogonally (Gelfand and Fomin Sec. 12; Hebert Sec. 8.3 anticipates it, "satisfying the
transversality condition may result in the extremal curve and the Voronoi edge meeting orthogonally").
The minimisation here does not assume it: ``J*`` is scanned at :data:`SCAN_POINTS` parameters and the
best bracket refined by bounded Brent, and the plan reports ``details["transversality"]``, the cosine of
the angle between its arrival direction and the curve (0 when orthogonal), for a test to check.

One radar escaping its circle of radius ``R`` from inside at range ``r0``: the radial path, cost
``P (1/r0**3 - 1/R**3) / 3`` (the straight-segment integral of ``P / r**4``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from ..errors import PlanningError
from ..goal_curves import GoalCurve
from ..plan import Plan

__all__ = ["SCAN_POINTS", "plan_to_curve", "transversality"]

SCAN_POINTS = 33
"""Parameters at which ``J*(t)`` is first evaluated (the best one's neighbours bracket the minimum)."""

# Brent's tolerance on the parameter, relative to the scan's spacing.
_XTOL = 1e-7


def transversality(plan: Plan, curve: GoalCurve, t: float) -> float:
    """Cosine of the angle between the plan's arrival direction and the curve's tangent at ``t`` (0: orthogonal)."""
    course = plan.arrival_course  # clockwise from north
    arrival = np.array([math.sin(course), math.cos(course)])
    return float(np.dot(arrival, curve.tangent_at(t)))


def plan_to_curve(solve_to: Callable[[np.ndarray], Plan], start: ArrayLike, curve: GoalCurve, scale: float, *,
                  length_weight: float | None = None, scan: int = SCAN_POINTS) -> Plan:
    """The least-cost plan from ``start`` to a point of ``curve``: ``min_t J*(t)`` of a fixed-end planner.

    Parameters
    ----------
    solve_to : callable
        ``solve_to(end) -> Plan``: the fixed-end optimum to an east/north point (m); a
        :class:`~rosefly.guidance.errors.PlanningError` counts as no path to that point.
    start : array_like, shape (2,)
        East/north start, m (not on the curve).
    curve : GoalCurve
    scale : float
        The field's size, m (the extent of a line's search: :meth:`GoalLine.interval`).
    length_weight : float, optional
        The problem's weight on length: the objective is then ``cost + length_weight * length``.
    scan : int
        See :data:`SCAN_POINTS` (at least 5).

    Returns
    -------
    Plan
        The fixed-end plan to the best point, with ``details`` added: ``end_parameter`` (m along a line,
        rad about a circle), ``transversality`` (:func:`transversality`), ``end_evaluations``.

    Raises
    ------
    PlanningError
        The start on the curve, no end point that any plan reaches, or a line's best end point at the
        end of its search interval (the optimum runs away along the line: add a length term).
    """
    start = np.asarray(start, dtype=float)
    if curve.distance_to(start) <= 1e-9 * max(scale, 1.0):
        raise PlanningError("the start lies on the goal curve: nothing to plan", field="goal")
    if not isinstance(scan, int) or scan < 5:
        raise PlanningError(f"scan must be an integer >= 5, got {scan!r}", field="scan")
    weight = length_weight or 0.0
    plans: dict[float, Plan] = {}

    def objective(t: float) -> float:
        t = float(t)
        if t not in plans:
            try:
                plans[t] = solve_to(curve.point_at(t))
            except PlanningError:
                return math.inf
        p = plans[t]
        value = p.cost + weight * p.length
        return value if math.isfinite(value) else math.inf

    lo, hi = curve.interval(start, scale)
    ts = np.linspace(lo, hi, scan)
    values = np.array([objective(t) for t in ts])
    if not np.any(np.isfinite(values)):
        raise PlanningError("no end point on the goal curve can be planned to from the start", field="goal")
    i = int(np.argmin(values))  # the first of equal values: a stated tie rule (the lower parameter)
    if not curve.periodic and i in (0, scan - 1):
        raise PlanningError(f"the best end point runs to the end of the search along the line (t = {ts[i]:.6g} m): "
                            "no optimum at a finite end point; add a length term (max_length or length_weight)",
                            field="goal")
    step = ts[1] - ts[0]
    a, b = ts[i] - step, ts[i] + step
    # Brent's parabolic steps on an infinite value (an end point no plan reaches, e.g. beyond a radar's
    # existence limit next to the best one) made NaNs ("invalid value" warnings; fuzzing, issue 30): such
    # a point is given a finite value above every reached one instead
    worst = float(np.max(values[np.isfinite(values)]))
    penalty = 2.0 * abs(worst) + 1.0

    def bracketed(t: float) -> float:
        value = objective(t)
        return value if math.isfinite(value) else penalty

    result = minimize_scalar(bracketed, bounds=(a, b), method="bounded", options={"xatol": _XTOL * step})
    best_t = float(result.x) if result.fun <= values[i] else float(ts[i])
    objective(best_t)
    p = plans[best_t]
    details = {**p.details, "end_parameter": best_t, "transversality": transversality(p, curve, best_t),
               "end_evaluations": len(plans)}
    return replace(p, details=details)
