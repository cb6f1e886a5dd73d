"""Heading laws that fly the closed-form optimum (Hebert Eq. 3.28 and its passive analogue).

Along the optimal path the angle of the velocity from the outward radial is
``phi*(theta) = k theta + phi`` (k = 3 radar, 1 passive sensor), so the course in the threat's
polar frame is ``(k + 1) theta + phi`` and its rate along the path is
``(k + 1) dtheta/ds = (k + 1) sin(k theta + phi) / r``.

* :class:`OpenLoopHeadingLaw` keeps ``phi`` from the plan and measures ``theta``.
* :class:`FeedbackHeadingLaw` re-solves the closed form from the current position to the goal at
  every call (``phi`` from Eq. 3.5 with the current range and remaining angle): on the nominal
  path it equals the open-loop law, off it it is the optimal law from where the vehicle is.

Both are pure functions of position returning a :class:`CourseCommand`: the true course to fly
(rad, clockwise from north) and its rate of change along the path (rad/m; multiply by ground
speed for the feed-forward turn rate). Calls are scalar ``math`` code (about a microsecond);
``commands()`` evaluates arrays.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..closed_form import SingleThreatSolution, solve_departure_angle
from ..frame import ThreatFrame, wrap_angle
from ..plan import Plan

__all__ = ["CourseCommand", "OpenLoopHeadingLaw", "FeedbackHeadingLaw", "heading_law"]


class CourseCommand(NamedTuple):
    """What a guidance law asks for.

    Attributes
    ----------
    course : float
        True course over ground to fly, rad clockwise from north, in (-pi, pi].
    curvature : float
        Rate of change of that course along the path, rad/m (positive: turning right).
    """

    course: float
    curvature: float


def _closed_form(plan: Plan) -> tuple[ThreatFrame, SingleThreatSolution]:
    """The threat frame and the closed-form solution of a closed-form plan."""
    if not isinstance(plan.solution, SingleThreatSolution):
        raise ValueError(f"heading laws fly closed-form plans; this plan's method is {plan.method!r}: "
                         "fly it with guidance.PathFollower")
    frame, _, _, _ = ThreatFrame.from_points(plan.threats[0].position, plan.start, plan.goal)
    return frame, plan.solution


class _ClosedFormLaw:
    """What both heading laws keep of a closed-form plan: its threat frame and solution."""

    def __init__(self, plan: Plan) -> None:
        checks.instance(plan, Plan, "plan")
        self._frame, self._solution = _closed_form(plan)
        self._k = self._solution.k
        self._phi = self._solution.phi                       # open loop: the planned departure angle
        self._course_gain = -self._frame.sense * (self._k + 1)
        self._rf = self._solution.rf                         # feedback: the goal, re-solved from here
        self._theta_f = self._solution.theta_f
        self._limit = math.pi / self._k


class OpenLoopHeadingLaw(_ClosedFormLaw):
    """Eq. 3.28 with ``phi`` fixed from the plan and ``theta`` measured.

    Parameters
    ----------
    plan : Plan
        A closed-form plan.
    """

    def __call__(self, east: float, north: float) -> CourseCommand:
        """Course command at a position (m)."""
        r, theta = self._frame.to_polar(east, north)
        from_radial = self._k * theta + self._phi
        return CourseCommand(self._frame.course_scalar(theta, from_radial),
                             self._course_gain * math.sin(from_radial) / r)

    def commands(self, east: ArrayLike, north: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`__call__`: arrays of course (rad) and curvature (rad/m)."""
        f = self._frame
        r, theta = f.to_polar_array(east, north)
        from_radial = self._k * theta + self._phi
        course = np.angle(np.exp(1j * f.course(theta, from_radial)))
        return course, self._course_gain * np.sin(from_radial) / r


class FeedbackHeadingLaw(_ClosedFormLaw):
    """Optimal feedback: the closed-form departure angle from the current position to the goal.

    Where the remaining angle about the threat is at or beyond the existence limit
    (``k * dtheta >= pi``, e.g. after a large disturbance) no optimum exists; the law then flies
    the limit of the optimum, radially outwards (``phi -> 0``), which lowers the infimum cost.

    Parameters
    ----------
    plan : Plan
        A closed-form plan.

    Examples
    --------
    >>> import math
    >>> from rosefly import guidance as g
    >>> law = g.FeedbackHeadingLaw(g.plan((10000.0, 0.0), (7071.07, 7071.07), [g.Radar(0.0, 0.0)]))
    >>> course, curvature = law(10000.0, 0.0)  # at the start: the optimal departure course
    >>> f"{math.degrees(course):.2f} deg", curvature < 0.0  # away from the radar, curving left to the goal
    ('67.50 deg', True)
    """

    def __call__(self, east: float, north: float) -> CourseCommand:
        """Course command at a position (m)."""
        r, theta = self._frame.to_polar(east, north)
        remaining = wrap_angle(self._theta_f - theta)
        sense = 1.0 if remaining >= 0.0 else -1.0  # the goal may now lie the other way round
        remaining = min(abs(remaining), self._limit)
        phi = solve_departure_angle(r, self._rf, remaining, self._k) if remaining < self._limit else 0.0
        course = self._frame.course_scalar(theta, sense * phi)
        return CourseCommand(course, -self._frame.sense * sense * (self._k + 1) * math.sin(phi) / r)

    def commands(self, east: ArrayLike, north: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`__call__`: arrays of course (rad) and curvature (rad/m)."""
        f, k = self._frame, self._k
        r, theta = f.to_polar_array(east, north)
        remaining = np.angle(np.exp(1j * (self._theta_f - theta)))
        sense = np.where(remaining >= 0.0, 1.0, -1.0)
        remaining = np.minimum(np.abs(remaining), self._limit)
        rk = r**k
        phi = np.where(remaining < self._limit,
                       np.arctan2(rk * np.sin(k * remaining), self._rf**k - rk * np.cos(k * remaining)), 0.0)
        course = np.angle(np.exp(1j * f.course(theta, sense * phi)))
        return course, -f.sense * sense * (k + 1) * np.sin(phi) / r


def heading_law(plan: Plan, law: str = "feedback") -> OpenLoopHeadingLaw | FeedbackHeadingLaw:
    """The heading law named ``law`` (``"feedback"`` or ``"open-loop"``) for a closed-form plan."""
    if law == "feedback":
        return FeedbackHeadingLaw(plan)
    if law == "open-loop":
        return OpenLoopHeadingLaw(plan)
    raise ValueError(f"unknown guidance law {law!r}; allowed: 'feedback', 'open-loop'")
