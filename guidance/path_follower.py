"""A vector-field path follower for plans that are only a polyline (constrained, direct planners).

Near the path the commanded course is the path's course at the closest point turned towards the
path by ``course_approach * (2/pi) * atan(cross_track / approach_distance)``; far away it
approaches the path at ``course_approach`` (Nelson et al., "Vector field path following for
miniature air vehicles", IEEE T-RO 2007). The path's curvature at the closest point is fed
forward, so on the path the command is exactly the plan's course profile.

The follower is a pure function of position and of the arc length ``hint`` where the previous
call found the closest point: the search for the closest point is confined to a window ahead of
and behind the hint so that paths that come back near themselves are followed in order. Behind
the law interface (:func:`rosefly.guidance.laws.build_law`) the law object keeps the hint itself.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .frame import wrap_angle
from .plan import Plan

__all__ = ["PathFollower", "FollowerCommand"]


class FollowerCommand(NamedTuple):
    """A path follower's command.

    Attributes
    ----------
    course : float
        True course over ground to fly, rad clockwise from north.
    curvature : float
        Feed-forward course rate along the path, rad/m (positive: turning right).
    along : float
        Arc length of the closest point of the path, m (pass it back as the next ``hint``).
    cross_track : float
        Signed distance from the path, m (positive: right of the path).
    """

    course: float
    curvature: float
    along: float
    cross_track: float


class PathFollower:
    """Vector-field follower of a plan's polyline.

    Parameters
    ----------
    plan : Plan
        Any plan (its ``path``, ``arc_length`` and ``course`` profile are used).
    approach_distance : float
        Cross-track distance at which the correction is half of ``course_approach``, m.
        Choose about the vehicle's minimum turn radius.
    course_approach : float
        Course correction far from the path, rad (< pi/2).
    window : float
        Half-width of the closest-point search about the hint, m.
    """

    def __init__(self, plan: Plan, *, approach_distance: float = 300.0,
                 course_approach: float = math.radians(60.0), window: float = 2000.0) -> None:
        if not approach_distance > 0.0:
            raise ValueError(f"approach_distance must be > 0 m, got {approach_distance!r}")
        if not 0.0 < course_approach < math.pi / 2:
            raise ValueError(f"course_approach must lie in (0, pi/2) rad, got {course_approach!r}")
        self._path = np.asarray(plan.path, float)
        self._s = np.asarray(plan.arc_length, float)
        seg = np.diff(self._path, axis=0)
        self._seg = seg
        self._seg_len2 = np.maximum(np.sum(seg * seg, axis=1), 1e-300)
        course = np.unwrap(np.asarray(plan.course, float))
        self._course = course
        # curvature profile d(course)/ds, smoothed over the vertex spacing by central differences
        self._curvature = np.gradient(course, self._s) if len(self._s) > 2 else np.zeros_like(course)
        self._approach_distance = approach_distance
        self._course_approach = course_approach
        self._window = window
        self.length = float(self._s[-1])

    def __call__(self, east: float, north: float, hint: float = 0.0) -> FollowerCommand:
        """Course command at a position (m), searching the closest point near arc length ``hint`` (m)."""
        lo = max(int(np.searchsorted(self._s, hint - self._window)) - 1, 0)
        hi = min(int(np.searchsorted(self._s, hint + self._window)) + 1, len(self._seg))
        a = self._path[lo:hi]
        d = self._seg[lo:hi]
        rel = np.array([east, north]) - a
        t = np.clip(np.sum(rel * d, axis=1) / self._seg_len2[lo:hi], 0.0, 1.0)
        off = rel - t[:, None] * d
        dist2 = np.sum(off * off, axis=1)
        j = int(np.argmin(dist2))
        i = lo + j
        tj = float(t[j])
        along = float(self._s[i] + tj * (self._s[i + 1] - self._s[i]))
        path_course = float(self._course[i] + tj * (self._course[i + 1] - self._course[i]))
        curvature = float(self._curvature[i] + tj * (self._curvature[i + 1] - self._curvature[i]))
        # signed cross-track: positive when the vehicle is right of the path direction
        de, dn = float(d[j, 0]), float(d[j, 1])
        cross = (float(rel[j, 0]) - tj * de) * dn - (float(rel[j, 1]) - tj * dn) * de
        cross /= math.sqrt(de * de + dn * dn) or 1.0
        correction = self._course_approach * (2.0 / math.pi) * math.atan(cross / self._approach_distance)
        return FollowerCommand(wrap_angle(path_course - correction), curvature, along, cross)
