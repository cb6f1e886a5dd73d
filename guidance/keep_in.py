"""The keep-in optimum about one threat in closed form: up to the keep-in circle, round it, and down.

Sec. 5.2.2 keeps the path within ``max_range`` of the threat and solves it by the direct method.
Its optimum has a closed form whenever the keep-in range binds over an arc:

* on the circle ``r = R`` the integrand ``ds / r**n = R**(1-n) dtheta`` falls as ``R`` grows, so
  the path presses outward and the constraint holds it: a boundary arc, with a positive
  multiplier (the Euler-Lagrange operator of ``r**-n sqrt(r'**2 + r**2)`` at ``r' = 0`` is
  ``(1 - n) r**-n < 0``);
* a boundary arc of a first-order state constraint is joined tangentially, so each end is the
  free extremal of Eq. 3.4 / 4.4, ``r**k = r0**k sin(k theta + phi) / sin(phi)`` (``k = n - 1``),
  that peaks on the circle: ``sin(phi) = (r0 / R)**k``, reached at ``k theta_1 = pi/2 - phi``;
* the same from the goal, ``theta_2`` with ``rf``. The three pieces are the optimum; each extremal
  spans less than ``pi / (2 k)``, inside its existence limit. They never overlap where the range
  binds: beyond the existence limit ``theta_f >= pi / k > theta_1 + theta_2``; below it the
  unconstrained optimum peaks above ``R``, and an extremal that peaks lower departs steeper and
  peaks sooner (0 overlaps in 5,692 random binding cases, radar and passive, ``rf / r0`` from 0.2
  to 5).

The cost is the exact exposure of the polyline (chords of at most :data:`_ANGLE_STEP` rad of polar
angle: the curve's cost within ~1e-7, its length within ~1e-8); no iteration, so the plan is the same on every
machine. Checked against an independent direct optimisation in ``tests/test_keep_in.py``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from . import closed_form_plan
from .closed_form import single_threat
from .plan import Plan, polyline_plan
from .problem import PlannerEntry, PlanningProblem, as_problem, optimum_exists, require
from .threats import Threat

__all__ = ["METHOD", "ENTRY", "accepts", "solve", "plan_keep_in", "tangent_angle"]

METHOD = "keep-in"

# Polar angle between vertices, rad: a chord is ~step**2 / 24 shorter than its arc (1e-8 at 5e-4
# rad) and, nearer the threat, more exposed: 7.3e-8 above the arc on the circle itself (measured).
_ANGLE_STEP = 5e-4


def tangent_angle(r: float, max_range: float, k: int) -> tuple[float, float]:
    """``(phi, theta)`` of the extremal from range ``r`` that peaks on the circle ``max_range`` (m).

    ``phi`` is its departure angle from the outward radial, ``sin(phi) = (r / R)**k``; ``theta``
    the polar angle it spans to the peak, ``k theta = pi/2 - phi`` (rad). ``r == R`` gives
    ``(pi/2, 0)``.
    """
    phi = math.asin(min((r / max_range) ** k, 1.0))
    return phi, (0.5 * math.pi - phi) / k


def accepts(problem: PlanningProblem) -> str | None:
    """None when the keep-in closed form solves ``problem``, else why not."""
    if len(problem.threats) != 1:
        return f"method {METHOD!r} handles exactly one threat, got {len(problem.threats)}; use method 'direct'"
    if problem.max_range is None:
        return f"method {METHOD!r} needs max_range (the keep-in circle)"
    if problem.length is not None or problem.length_weight is not None:
        return f"method {METHOD!r} takes neither an exact length nor a length weight; use method 'direct'"
    length = _binding_length(problem)
    if length is None:
        length = single_threat(*problem.polar()[1:], problem.threats[0].exponent).length
    if problem.max_length is not None and length > problem.max_length:
        return (f"the keep-in optimum is {length:.6g} m long, above max_length = {problem.max_length:.6g} m; "
                "use method 'direct'")
    return None


def _binding_length(problem: PlanningProblem) -> float | None:
    """The keep-in optimum's length (m) when the range binds; None when the unconstrained optimum
    (Theorems 3.3.1 / 4.2.1) exists and stays inside it."""
    threat = problem.threats[0]
    _, r0, rf, theta_f = problem.polar()
    if optimum_exists(theta_f, threat.exponent) and \
            single_threat(r0, rf, theta_f, threat.exponent).r_max <= problem.max_range:
        return None
    return _pieces(r0, rf, theta_f, problem.max_range, threat.exponent - 1)[2]


def _pieces(r0: float, rf: float, theta_f: float, max_range: float,
            k: int) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """Polar vertices ``(r, theta)`` of the three pieces, the curve's length (m) and each vertex's
    angle from the outward radial (rad)."""
    phi_1, theta_1 = tangent_angle(r0, max_range, k)
    phi_2, theta_2 = tangent_angle(rf, max_range, k)
    up = np.linspace(0.0, theta_1, max(int(math.ceil(theta_1 / _ANGLE_STEP)), 1) + 1)
    arc = np.linspace(theta_1, theta_f - theta_2, max(int(math.ceil((theta_f - theta_1 - theta_2) / _ANGLE_STEP)), 1) + 1)
    down = np.linspace(theta_f - theta_2, theta_f, max(int(math.ceil(theta_2 / _ANGLE_STEP)), 1) + 1)
    # Eq. 3.4 / 4.4 from each end; the heading law's angle from the radial is k theta + phi (Eq. 3.28)
    r_up = r0 * (np.sin(k * up + phi_1) / math.sin(phi_1)) ** (1.0 / k)
    r_down = rf * (np.sin(k * (theta_f - down) + phi_2) / math.sin(phi_2)) ** (1.0 / k)
    r_up[-1], r_down[0] = max_range, max_range
    r = np.concatenate([r_up, np.full(arc.size - 2, max_range), r_down])
    theta = np.concatenate([up, arc[1:-1], down])
    from_radial = np.concatenate([k * up + phi_1, np.full(arc.size - 2, 0.5 * math.pi),
                                  math.pi - (k * (theta_f - down) + phi_2)])
    # the extremal's length: ds = r dtheta / sin(k theta + phi) (Eq. 3.4 differentiated); both
    # arcs by Gauss-Legendre on the smooth integrand, the circle exactly
    length = max_range * (theta_f - theta_1 - theta_2)
    nodes, weights = np.polynomial.legendre.leggauss(64)
    for start, phi, span in ((r0, phi_1, theta_1), (rf, phi_2, theta_2)):
        if span > 0.0:
            t = 0.5 * span * (nodes + 1.0)
            s = np.sin(k * t + phi)
            length += float(0.5 * span * np.sum(weights * start * (s / math.sin(phi)) ** (1.0 / k) / s))
    return r, theta, length, from_radial


def solve(problem: PlanningProblem) -> Plan:
    """The keep-in plan of a problem :func:`accepts` (the closed form itself where the range does not bind)."""
    threat = problem.threats[0]
    if _binding_length(problem) is None:
        free = closed_form_plan.solve(problem)
        return replace(free, method=METHOD, details={**dict(free.details), "binding": False})
    frame, r0, rf, theta_f = problem.polar()
    k = threat.exponent - 1
    r, theta, length, from_radial = _pieces(r0, rf, theta_f, problem.max_range, k)
    keep = np.concatenate([[True], np.diff(theta) > 0.0])  # a start or goal on the circle: no empty piece
    r, theta, from_radial = r[keep], theta[keep], from_radial[keep]
    points = frame.to_local(r, theta)
    points[0], points[-1] = problem.start, problem.goal  # exact end points
    phi_1, theta_1 = tangent_angle(r0, problem.max_range, k)
    phi_2, theta_2 = tangent_angle(rf, problem.max_range, k)
    details = {"phi": phi_1, "arrival_phi": phi_2, "theta_f": theta_f, "r0": r0, "rf": rf,
               "r_max": problem.max_range, "tangent_angle": theta_1, "arrival_tangent_angle": theta_2,
               "arc_angle": theta_f - theta_1 - theta_2, "curve_length": length, "binding": True}
    course = frame.course(theta, from_radial)
    return polyline_plan(points, (threat,), METHOD, course=np.arctan2(np.sin(course), np.cos(course)),
                         details=details)


def plan_keep_in(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None, threat: Threat | None = None, *,
                 max_range: float | None = None, max_length: float | None = None) -> Plan:
    """The keep-in optimum about one threat: extremal up to the circle ``max_range``, round it, extremal down.

    Parameters
    ----------
    start : PlanningProblem or array_like, shape (2,)
        A problem, or the east/north start, m.
    goal : array_like, shape (2,), optional
        East/north goal, m.
    threat : Threat, optional
        The one threat.
    max_range : float
        Keep-in radius about the threat, m.
    max_length : float, optional
        Fuel limit, m (refused if the optimum is longer).

    Returns
    -------
    Plan
        ``method = "keep-in"``; ``cost`` the exact exposure of the polyline; details ``phi`` and
        ``arrival_phi`` (rad from the radial at the start and, mirrored, at the goal),
        ``tangent_angle``, ``arrival_tangent_angle`` and ``arc_angle`` (rad of polar angle of the
        three pieces), ``curve_length`` (m, the curve's own), ``binding`` (False: the range does not
        bind and the plan is the closed form of Theorems 3.3.1 / 4.2.1, with its details).

    Raises
    ------
    PlanningError
        A problem the closed form does not solve (see :func:`accepts`: the reason names the
        planner that does).
    """
    problem = as_problem(start, goal, threat, max_range=max_range, max_length=max_length)
    require(problem, ENTRY)
    return solve(problem)


ENTRY = PlannerEntry(METHOD, accepts, solve)
"""The keep-in planner's registry entry (``"auto"`` tries it before the direct method)."""
