"""The plan type every planner returns, and ``plan()``, the one entry point to the planners."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike

from .closed_form import SingleThreatSolution, single_threat
from .errors import NoOptimalPathError, PlanningError
from .exposure import arc_length, cumulative_exposure
from .frame import ThreatFrame, course_of_direction
from .threats import Threat

__all__ = ["Plan", "ClosedFormGeometry", "plan", "METHODS", "plan_closed_form", "polyline_plan"]

METHODS = ("auto", "closed-form", "constrained", "direct")
"""Planner names accepted by :func:`plan`."""

# Vertices of a closed-form path: equal steps of exposure, merged with equal steps of polar angle
# so that low-exposure stretches far from the threat are sampled finely too.
_CLOSED_FORM_SAMPLES = 1500


@dataclass(frozen=True)
class ClosedFormGeometry:
    """What a heading law needs to fly a closed-form plan: the threat frame and the solution."""

    threat: Threat
    frame: ThreatFrame
    solution: SingleThreatSolution
    goal: tuple[float, float]


def _frozen(a: ArrayLike) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Plan:
    """A planned path and what it costs.

    Attributes
    ----------
    start, goal : tuple of float
        East/north end points, m.
    threats : tuple of Threat
        The threats the plan was made against.
    path : numpy.ndarray, shape (N, 2)
        East/north vertices, m (read-only).
    cost : float
        Planned exposure, m**-3 for radars of power 1 (m**-1 for passive sensors).
    length : float
        Path length, m.
    method : str
        The planner that made it, e.g. ``"closed-form"``.
    departure_course, arrival_course : float
        True course at the start and at the goal, rad clockwise from north.
    arc_length : numpy.ndarray, shape (N,)
        Distance along the path to each vertex, m.
    cumulative_exposure : numpy.ndarray, shape (N,)
        Planned exposure accumulated to each vertex.
    course : numpy.ndarray, shape (N,)
        True course at each vertex, rad (the course profile path followers feed forward).
    diagnostics : Mapping[str, float]
        Planner-specific numbers (e.g. ``phi``, ``theta_f``, ``r_max``, a multiplier).
    closed_form : ClosedFormGeometry or None
        Present for closed-form plans: what the heading laws fly.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    threats: tuple[Threat, ...]
    path: np.ndarray
    cost: float
    length: float
    method: str
    departure_course: float
    arrival_course: float
    arc_length: np.ndarray
    cumulative_exposure: np.ndarray
    course: np.ndarray
    diagnostics: Mapping[str, float] = field(default_factory=dict)
    closed_form: ClosedFormGeometry | None = None

    def exposure_at(self, s: ArrayLike) -> np.ndarray:
        """Planned exposure accumulated over the first ``s`` metres of path (clipped to the ends)."""
        return np.interp(s, self.arc_length, self.cumulative_exposure)

    def point_at(self, s: ArrayLike) -> np.ndarray:
        """East/north point ``s`` metres along the path, shape (..., 2)."""
        return np.stack([np.interp(s, self.arc_length, self.path[:, 0]),
                         np.interp(s, self.arc_length, self.path[:, 1])], axis=-1)

    def summary(self) -> dict[str, float | str]:
        """Scalar description for tables and JSON (SI units, courses in rad)."""
        return {"method": self.method, "cost": self.cost, "length": self.length,
                "departure_course": self.departure_course, "arrival_course": self.arrival_course,
                **dict(self.diagnostics)}


def _point(value: ArrayLike, name: str) -> tuple[float, float]:
    a = np.asarray(value, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite (east, north) pair in m, got {value!r}")
    return float(a[0]), float(a[1])


def _check_clear_of_threats(point: tuple[float, float], name: str, threats: Iterable[Threat], scale: float) -> None:
    """A start or goal within 1e-9 of the problem's size (``scale``, m) of a threat is on it."""
    for threat in threats:
        if math.hypot(point[0] - threat.east, point[1] - threat.north) <= 1e-9 * max(scale, 1.0):
            raise PlanningError(f"the {name} ({point[0]:.9g}, {point[1]:.9g}) m lies on a {threat.label} at "
                                f"({threat.east:.9g}, {threat.north:.9g}) m: its exposure is infinite")


def polyline_plan(path: ArrayLike, threats: tuple[Threat, ...], method: str, *,
                  course: ArrayLike | None = None, length: float | None = None,
                  diagnostics: Mapping[str, float] | None = None,
                  closed_form: ClosedFormGeometry | None = None) -> Plan:
    """Build a :class:`Plan` from its vertices: cost, arc length and exposure profile are exact.

    Parameters
    ----------
    path : array_like, shape (N, 2)
        East/north vertices, m, from start to goal.
    threats : tuple of Threat
    method : str
        Planner name.
    course : array_like, shape (N,), optional
        True course at each vertex, rad; by default from the polyline (central differences).
    length : float, optional
        Exact length of the curve the vertices sample, m; by default the polyline length.
    diagnostics : mapping, optional
    closed_form : ClosedFormGeometry, optional
    """
    p = _frozen(path)
    s = _frozen(arc_length(p))
    e = _frozen(cumulative_exposure(p, threats))
    if course is None:
        d = np.gradient(p, s, axis=0)
        course = course_of_direction(d[:, 0], d[:, 1])
    c = _frozen(course)
    return Plan(start=(float(p[0, 0]), float(p[0, 1])), goal=(float(p[-1, 0]), float(p[-1, 1])),
                threats=tuple(threats), path=p, cost=float(e[-1]),
                length=float(s[-1] if length is None else length), method=method,
                departure_course=float(c[0]), arrival_course=float(c[-1]), arc_length=s,
                cumulative_exposure=e, course=c,
                diagnostics=MappingProxyType(dict(diagnostics or {})), closed_form=closed_form)


def plan_closed_form(start: tuple[float, float], goal: tuple[float, float], threat: Threat) -> Plan:
    """Closed-form optimum around one threat anywhere in the plane (Theorems 3.3.1 and 4.2.1).

    Raises :class:`~guidance.errors.NoOptimalPathError` beyond the existence limit.
    """
    frame, r0, rf, theta_f = ThreatFrame.from_points(threat.position, start, goal)
    try:
        solution = single_threat(r0, rf, theta_f, threat.exponent)
    except NoOptimalPathError as exc:  # report the infimum of this threat, its power included
        raise NoOptimalPathError(exc.theta_f, exc.exponent, exc.infimum_cost * threat.power) from None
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
    points[0], points[-1] = start, goal  # exact end points
    from_radial = solution.k * theta + solution.phi
    geometry = ClosedFormGeometry(threat=threat, frame=frame, solution=solution, goal=goal)
    result = polyline_plan(points, (threat,), "closed-form", course=frame.course(theta, from_radial),
                           length=solution.length,
                           diagnostics={"phi": solution.phi, "theta_f": theta_f, "r0": r0, "rf": rf,
                                        "r_max": solution.r_max,
                                        "arrival_angle": solution.arrival_angle,
                                        "exact_cost": solution.cost * threat.power},
                           closed_form=geometry)
    return result


def _planner(module: str, function: str):
    """The planner function of a later module, or a clear error when this version lacks it."""
    import importlib

    try:
        return getattr(importlib.import_module(f"{__package__}.{module}"), function)
    except (ImportError, AttributeError) as exc:
        raise PlanningError(f"this problem needs the {module} planner (guidance.{module}.{function}), "
                            "which this version of rosefly does not have") from exc


def plan(start: ArrayLike, goal: ArrayLike, threats: Threat | Iterable[Threat], *,
         method: str = "auto", max_length: float | None = None, length: float | None = None,
         max_range: float | None = None) -> Plan:
    """Plan a minimum-exposure path from ``start`` to ``goal``.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m.
    threats : Threat or iterable of Threat
        The sensors to avoid.
    method : str
        ``"auto"`` picks the planner: the closed form for one threat when no constraint is
        active, ``"constrained"`` for one threat with an active length constraint, ``"direct"``
        for several threats or a range constraint. Any of the names in :data:`METHODS` forces
        that planner.
    max_length : float, optional
        Fuel limit: the plan is no longer than this, m (the direct method holds it to 1e-8
        relative, its solver's feasibility tolerance).
    length : float, optional
        Exact path length (arrival time times speed), m.
    max_range : float, optional
        Keep-in: the path stays within this distance of every threat, m (Sec. 5.2.2).

    Returns
    -------
    Plan
        ``plan.cost`` is the exact exposure of ``plan.path`` (power-weighted, m**-3 for a radar
        of power 1); for closed-form plans it equals the analytic optimum to about 1e-7
        (``plan.diagnostics["exact_cost"]``).

    Raises
    ------
    NoOptimalPathError
        A radar with ``theta_f >= 60 deg`` (or a passive sensor at 180 deg) and no length limit.
    PlanningError
        Start or goal on a threat, start equal to goal, bad options, or a method that cannot
        solve the problem as posed.
    """
    start_p, goal_p = _point(start, "start"), _point(goal, "goal")
    threat_list = (threats,) if isinstance(threats, Threat) else tuple(threats)
    if not threat_list:
        raise PlanningError("plan() needs at least one threat")
    for t in threat_list:
        if not isinstance(t, Threat):
            raise TypeError(f"threats must be Radar or PassiveSensor objects, got {type(t).__name__}")
    if method not in METHODS:
        raise PlanningError(f"unknown planning method {method!r}; available: {', '.join(METHODS)}")
    distance = math.hypot(goal_p[0] - start_p[0], goal_p[1] - start_p[1])
    if distance == 0.0:
        raise PlanningError(f"start and goal are the same point {start_p} m: nothing to plan")
    _check_clear_of_threats(start_p, "start", threat_list, distance)
    _check_clear_of_threats(goal_p, "goal", threat_list, distance)
    for name, value in (("max_length", max_length), ("length", length), ("max_range", max_range)):
        if value is not None and not (math.isfinite(value) and value > 0.0):
            raise PlanningError(f"{name} must be a finite length > 0 m, got {value!r}")
    if max_length is not None and length is not None:
        raise PlanningError("give either max_length (a fuel limit) or length (an exact length), not both")

    if method == "direct" or (method == "auto" and (len(threat_list) > 1 or max_range is not None)):
        return _planner("direct", "plan_direct")(start_p, goal_p, threat_list, max_length=max_length,
                                                 length=length, max_range=max_range)
    if len(threat_list) != 1:
        raise PlanningError(f"method {method!r} handles exactly one threat, got {len(threat_list)}; "
                            "use method 'direct' (or 'auto') for several threats")
    if max_range is not None:
        raise PlanningError(f"method {method!r} does not take max_range; use method 'direct' (or 'auto')")
    threat = threat_list[0]
    if method == "constrained" or length is not None:
        if method == "closed-form":
            raise PlanningError("the closed form has no exact-length variant; use method 'constrained' "
                                "(or 'auto') with length")
        return _planner("constrained", "plan_constrained")(start_p, goal_p, threat,
                                                           max_length=max_length, length=length)
    try:
        result = plan_closed_form(start_p, goal_p, threat)
    except NoOptimalPathError:
        if max_length is None or method == "closed-form":
            raise
        # Beyond 60 deg the fuel limit is always active (Sec. 5.2.2).
        return _planner("constrained", "plan_constrained")(start_p, goal_p, threat,
                                                           max_length=max_length, length=None)
    if max_length is not None and result.length > max_length:
        if method == "closed-form":
            raise PlanningError(f"the closed-form optimum is {result.length:.6g} m long, above max_length = "
                                f"{max_length:.6g} m; use method 'constrained' (or 'auto')")
        return _planner("constrained", "plan_constrained")(start_p, goal_p, threat,
                                                           max_length=max_length, length=None)
    return result
