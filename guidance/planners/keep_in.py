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
  spans less than ``pi / (2 k)``, inside its existence limit. Beyond the existence limit
  ``theta_f >= pi / k > theta_1 + theta_2``; below it the unconstrained optimum peaks above ``R``
  and an extremal that peaks lower departs steeper and peaks sooner, so the pieces fit (0 overlaps
  in 5,692 random binding cases). Where they would overlap all the same (an end point an ulp
  outside the circle, or ``theta_f`` within the existence margin below ``pi / k``) the planner
  refuses and names the direct method.

The cost is the exact exposure of the polyline (chords of at most :data:`_ANGLE_STEP` rad of polar
angle: the curve's cost within ~1e-7, its length within ~1e-8); no iteration, so the plan is the same on every
machine. Checked against an independent direct optimisation in ``tests/test_keep_in.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike
from scipy import special

from .. import checks
from ..closed_form import single_threat
from ..plan import Plan, polyline_plan
from ..problem import (_BEYOND_RANGE, PlannerEntry, PlanningProblem, as_problem, optimum_exists, require,
                        signature_refusal)
from ..threats import Threat
from . import closed_form_plan

__all__ = ["METHOD", "ENTRY", "accepts", "solve", "plan_keep_in", "tangent_angle", "extremal_length"]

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
    r, max_range = checks.distance(r, "r"), checks.distance(max_range, "max_range")
    k = checks.integer(k, "k (the threat's exponent less one)", minimum=1)
    ratio = r / max_range  # (ratio ** k overflowed for r = 1e300 m, found by fuzzing, issue 30)
    phi = 0.5 * math.pi if ratio >= 1.0 else math.asin(ratio**k)
    return phi, (0.5 * math.pi - phi) / k


def accepts(problem: PlanningProblem) -> str | None:
    """None when the keep-in closed form solves ``problem``, else why not."""
    signature = signature_refusal(problem, METHOD)
    if signature is not None:
        return signature
    if len(problem.threats) != 1:
        return f"method {METHOD!r} handles exactly one threat, got {len(problem.threats)}; use method 'direct'"
    if problem.max_range is None:
        return f"method {METHOD!r} needs max_range (the keep-in circle)"
    if problem.length is not None or problem.length_weight is not None:
        return f"method {METHOD!r} takes neither an exact length nor a length weight; use method 'direct'"
    pieces = _pieces(problem)
    if pieces is None:
        length = single_threat(*problem.polar()[1:], problem.threats[0].exponent).length
    elif pieces.overlap > 0.0:
        return (f"the extremals up to the keep-in circle overlap by {math.degrees(pieces.overlap):.3g} deg "
                "(the path only touches the circle, or the unconstrained optimum lies within the existence "
                "margin of Theorems 3.3.1 / 4.2.1): use method 'direct'")
    else:
        length = pieces.length
    if problem.max_length is not None and length > problem.max_length:
        return (f"the keep-in optimum is {length:.6g} m long, above max_length = {problem.max_length:.6g} m; "
                "use method 'direct'")
    return None


@dataclass(frozen=True)
class _Pieces:
    """The three pieces of a binding keep-in optimum, in the threat's polar frame."""

    phi_1: float     # rad from the outward radial at the start
    theta_1: float   # rad of polar angle from the start to the circle
    phi_2: float     # the same from the goal, mirrored
    theta_2: float
    arc: float       # rad of polar angle along the circle (negative: the extremals overlap)
    length: float    # m, the curve's own

    @property
    def overlap(self) -> float:
        """``theta_1 + theta_2 - theta_f``, rad: positive when the extremals up to the circle overlap."""
        return -self.arc


def _pieces(problem: PlanningProblem) -> _Pieces | None:
    """The pieces of the keep-in optimum; None when the unconstrained optimum (Theorems 3.3.1 /
    4.2.1) exists and stays inside the circle, so that the range does not bind."""
    threat = problem.threats[0]
    _, r0, rf, theta_f = problem.polar()
    radius, k = problem.max_range, threat.exponent - 1
    # an end point may lie up to _BEYOND_RANGE outside the circle (problem.check_well_posed): the
    # free optimum whose peak is that end point does not make the range bind
    if optimum_exists(theta_f, threat.exponent) and \
            single_threat(r0, rf, theta_f, threat.exponent).r_max <= radius * (1.0 + _BEYOND_RANGE):
        return None
    (phi_1, theta_1), (phi_2, theta_2) = tangent_angle(r0, radius, k), tangent_angle(rf, radius, k)
    arc = theta_f - theta_1 - theta_2
    length = radius * arc + extremal_length(phi_1, radius, k) + extremal_length(phi_2, radius, k)
    return _Pieces(phi_1, theta_1, phi_2, theta_2, arc, length)


def _extremal_angles(span: float) -> np.ndarray:
    """Polar angles of an extremal's vertices from its end (0) to its peak (``span``), rad: equal
    steps of :data:`_ANGLE_STEP`, merged with steps growing geometrically from the end, where a
    start near the threat leaves almost radially (ds / dtheta ~ sin(psi)**(1/k - 1) is largest)."""
    even = np.linspace(0.0, span, max(int(math.ceil(span / _ANGLE_STEP)), 1) + 1)
    if span == 0.0:
        return even
    return np.unique(np.concatenate([even, np.geomspace(1e-9 * span, span, 400)]))


def _vertices(r0: float, rf: float, theta_f: float, max_range: float, k: int,
              pieces: _Pieces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polar vertices ``(r, theta)`` of the three pieces and each vertex's angle from the outward
    radial (rad)."""
    phi_1, theta_1, phi_2, theta_2 = pieces.phi_1, pieces.theta_1, pieces.phi_2, pieces.theta_2
    up = _extremal_angles(theta_1)
    arc = np.linspace(theta_1, theta_f - theta_2, max(int(math.ceil(pieces.arc / _ANGLE_STEP)), 1) + 1)
    down = theta_f - _extremal_angles(theta_2)[::-1]
    # Eq. 3.4 / 4.4 from each end; the heading law's angle from the radial is k theta + phi (Eq. 3.28)
    r_up = r0 * (np.sin(k * up + phi_1) / math.sin(phi_1)) ** (1.0 / k)
    r_down = rf * (np.sin(k * (theta_f - down) + phi_2) / math.sin(phi_2)) ** (1.0 / k)
    r_up[-1], r_down[0] = max_range, max_range
    r = np.concatenate([r_up, np.full(arc.size - 2, max_range), r_down])
    theta = np.concatenate([up, arc[1:-1], down])
    from_radial = np.concatenate([k * up + phi_1, np.full(arc.size - 2, 0.5 * math.pi),
                                  math.pi - (k * (theta_f - down) + phi_2)])
    return r, theta, from_radial


def extremal_length(phi: float, max_range: float, k: int) -> float:
    """Length (m) of the extremal from departure angle ``phi`` up to its peak on ``max_range``.

    With ``psi = k theta + phi``, ``ds = r dtheta / sin(psi)`` and ``r = R sin(psi)**(1/k)``:
    ``(R / k) int_phi^(pi/2) sin(psi)**(1/k - 1) dpsi = (R / 2k) B(1/2, 1/2k) I_(cos^2 phi)(1/2, 1/2k)``
    (``t = sin^2 psi``; the regularised incomplete beta function). A quadrature of the first form
    was 2% short where ``phi`` is small (a start near the threat: the integrand peaks at ``psi = 0``).
    """
    phi = checks.finite(phi, "phi", "rad")
    if not 0.0 <= phi <= 0.5 * math.pi:
        raise ValueError(f"phi must be a departure angle in [0, pi/2] rad from the outward radial, got {phi!r}")
    max_range = checks.distance(max_range, "max_range")
    k = checks.integer(k, "k (the threat's exponent less one)", minimum=1)
    a = 0.5 / k
    return float(max_range / (2 * k) * special.beta(0.5, a) * special.betainc(0.5, a, math.cos(phi) ** 2))


def solve(problem: PlanningProblem) -> Plan:
    """The keep-in plan of a problem :func:`accepts` (the closed form itself where the range does not bind)."""
    threat = problem.threats[0]
    pieces = _pieces(problem)
    if pieces is None:
        free = closed_form_plan.solve(problem)
        return replace(free, method=METHOD, details={**dict(free.details), "binding": False})
    frame, r0, rf, theta_f = problem.polar()
    r, theta, from_radial = _vertices(r0, rf, theta_f, problem.max_range, threat.exponent - 1, pieces)
    keep = np.concatenate([[True], np.diff(theta) > 0.0])  # a start or goal on the circle: no empty piece
    r, theta, from_radial = r[keep], theta[keep], from_radial[keep]
    points = frame.to_local(r, theta)
    points[0], points[-1] = problem.start, problem.goal  # exact end points
    details = {"phi": pieces.phi_1, "arrival_phi": pieces.phi_2, "theta_f": theta_f, "r0": r0, "rf": rf,
               "r_max": problem.max_range, "tangent_angle": pieces.theta_1,
               "arrival_tangent_angle": pieces.theta_2, "arc_angle": pieces.arc, "curve_length": pieces.length,
               "binding": True}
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
