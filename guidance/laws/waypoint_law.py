"""An autopilot's way of flying a mission: L1 lateral guidance along straight legs between waypoints.

What ArduPilot's ``AP_L1_Control::update_waypoint`` and PX4's ``ECL_L1_Pos_Controller`` do (after Park,
Deyst and How, "A New Nonlinear Guidance Logic for Trajectory Tracking", AIAA GNC 2004), written in
rosefly's frame (east, north; courses clockwise from north). On the leg from waypoint ``A`` to ``B``
(unit direction ``t``) the vehicle at ``p`` with ground speed ``V`` aims at a reference point the
L1 distance ahead of it on the leg,

    L1 = damping * period * V / pi,

the angle ``eta`` from its ground velocity to that point being ``-(asin(e / L1) + nu2)`` (``e`` the
cross-track distance, positive right of the leg, ``|e| / L1`` capped at sin 45 deg, the capture
angle; ``nu2`` the angle of the velocity from the leg, positive to the right). Far behind ``A`` (more
than L1 from it and more than 45 deg behind the leg's start) it flies straight at ``A``. The demanded
lateral acceleration is

    a = 4 damping^2 * V^2 / L1 * sin(eta)     (|eta| <= 90 deg),

a turn rate ``a / V``, limited to ``V / R`` (the aircraft's minimum turn radius ``R``: its bank limit).

A waypoint ``B`` is reached, and the next leg begins, when the vehicle comes within the turn distance
of it, ArduPilot's ``min(acceptance_radius, L1) * min(turn, 90 deg) / 90 deg`` (``turn`` the course
change at ``B``; a straight-on waypoint is reached at its finish line only), or when it crosses the
finish line through ``B`` square to the leg (ArduPlane's ``past_interval_finish_line``). After the
last waypoint it tracks the last leg on, through the goal.

Behind the law interface the command is the L1 bearing ``course + eta`` (the course the vehicle aims
along) and a curvature whose feed-forward makes
:func:`~rosefly.guidance.laws.course_control.turn_rate_command` (at its default gain) give exactly the
L1 turn rate.
"""

from __future__ import annotations

import math

import numpy as np

from .. import checks
from ..frame import wrap_angle
from .course_control import COURSE_GAIN
from .heading_laws import CourseCommand

__all__ = ["WaypointLaw", "WAYPOINTS", "DEFAULT_PERIOD", "DEFAULT_DAMPING"]

WAYPOINTS = "waypoints"
"""The law's name (``run.guidance_law = "waypoints"`` flies a plan's exported waypoints with it)."""
DEFAULT_PERIOD = 20.0
"""s: the L1 loop's period, PX4's ``FW_L1_PERIOD`` and ArduPilot's original ``NAVL1_PERIOD`` default."""
DEFAULT_DAMPING = 0.75
"""The L1 loop's damping ratio, ArduPilot's ``NAVL1_DAMPING`` and PX4's ``FW_L1_DAMPING`` default."""
_CAPTURE = math.sqrt(0.5)  # sin 45 deg: the largest angle at which a leg is joined (ArduPilot's xtrack limit)
_MIN_SPEED = 0.1  # m/s: below it the ground speed is taken as this (as ArduPilot does)


class WaypointLaw:
    """L1 guidance along the legs of a waypoint list, switching at the turn distance or the finish line.

    Parameters
    ----------
    waypoints : array_like, shape (M, 2)
        East/north of the waypoints, m, start first; M >= 2, no two consecutive ones equal.
    turn_radius : float
        The vehicle's minimum turn radius, m (> 0): the turn rate is limited to ``V / turn_radius``.
    period : float
        The L1 period, s (> 0).
    damping : float
        The L1 damping ratio (> 0).
    acceptance_radius : float, optional
        ArduPilot's ``WP_RADIUS``, m (> 0); default ``turn_radius``.

    Attributes
    ----------
    leg : int
        Index of the leg flown at the last call (from waypoint ``leg`` to ``leg + 1``).
    cross_track : float
        Signed distance from that leg at the last call, m (positive: right of it).
    """

    name = WAYPOINTS

    def __init__(self, waypoints: np.ndarray, turn_radius: float, *, period: float = DEFAULT_PERIOD,
                 damping: float = DEFAULT_DAMPING, acceptance_radius: float | None = None) -> None:
        points = np.asarray(waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2 or not np.all(np.isfinite(points)):
            raise ValueError(f"waypoints must be a finite (M, 2) array of east/north m with M >= 2, got shape "
                             f"{points.shape}")
        legs = np.diff(points, axis=0)
        lengths = np.hypot(legs[:, 0], legs[:, 1])
        if np.any(lengths == 0.0):
            i = int(np.flatnonzero(lengths == 0.0)[0])
            raise ValueError(f"waypoints {i} and {i + 1} are the same point {points[i].tolist()}; allowed: legs of "
                             "positive length")
        self.turn_radius = checks.positive(turn_radius, "turn_radius", "m")
        self.period = checks.positive(period, "period", "s")
        self.damping = checks.positive(damping, "damping", "")
        self.acceptance_radius = (self.turn_radius if acceptance_radius is None else
                                  checks.positive(acceptance_radius, "acceptance_radius", "m"))
        self.waypoints = points
        self._points = [(float(e), float(n)) for e, n in points]
        self._units = [(float(de / s), float(dn / s)) for (de, dn), s in zip(legs, lengths)]
        self._lengths = [float(s) for s in lengths]
        courses = np.arctan2(legs[:, 0], legs[:, 1])
        # course change at each interior waypoint (at the goal: none), rad in [0, pi]
        self._turns = [abs(float(wrap_angle(b - a))) for a, b in zip(courses[:-1], courses[1:])] + [0.0]
        self._gain = 4.0 * self.damping * self.damping  # ArduPilot's K_L1
        self._l1_per_speed = self.damping * self.period / math.pi  # L1 distance per m/s of ground speed
        self.leg = 0
        self.cross_track = 0.0

    def l1_distance(self, ground_speed: float) -> float:
        """The L1 distance at a ground speed (m/s), m."""
        return self._l1_per_speed * max(ground_speed, _MIN_SPEED)

    def turn_distance(self, leg: int, l1: float) -> float:
        """How near the end of ``leg`` a vehicle switches to the next leg, m (ArduPilot's turn_distance)."""
        return min(self.acceptance_radius, l1) * min(self._turns[leg], 0.5 * math.pi) / (0.5 * math.pi)

    def __call__(self, state) -> CourseCommand:
        """The L1 bearing and the feed-forward curvature at ``state`` (a :class:`~.registry.LawState`)."""
        east, north, course, speed = state.east, state.north, state.course, max(state.ground_speed, _MIN_SPEED)
        l1 = self._l1_per_speed * speed
        last = len(self._lengths) - 1
        while self.leg < last:  # switch at the turn distance or past the finish line, several at once if need be
            (ax, ay), (tx, ty) = self._points[self.leg], self._units[self.leg]
            bx, by = self._points[self.leg + 1]
            along = (east - ax) * tx + (north - ay) * ty
            if math.hypot(bx - east, by - north) <= self.turn_distance(self.leg, l1) or along >= self._lengths[self.leg]:
                self.leg += 1
            else:
                break
        (ax, ay), (tx, ty) = self._points[self.leg], self._units[self.leg]
        dx, dy = east - ax, north - ay
        along = dx * tx + dy * ty
        cross = dx * ty - dy * tx  # right of the leg positive (the leg's right normal is (ty, -tx))
        self.cross_track = cross
        distance_a = math.hypot(dx, dy)
        if distance_a > l1 and along < -_CAPTURE * distance_a:
            # far behind the leg's start: fly straight at it
            eta = wrap_angle(math.atan2(-dx, -dy) - course)
        else:
            ve, vn = math.sin(course), math.cos(course)
            nu2 = math.atan2(ve * ty - vn * tx, ve * tx + vn * ty)  # velocity from the leg, right positive
            nu1 = math.asin(min(max(cross / l1, -_CAPTURE), _CAPTURE))
            eta = wrap_angle(-(nu1 + nu2))
        eta = min(max(eta, -0.5 * math.pi), 0.5 * math.pi)
        rate = self._gain * speed / l1 * math.sin(eta)  # a / V, rad/s
        limit = speed / self.turn_radius
        rate = min(max(rate, -limit), limit)
        # course + eta and a feed-forward that makes turn_rate_command's V * k + gain * eta equal to rate
        return CourseCommand(wrap_angle(course + eta), (rate - COURSE_GAIN * eta) / speed)
