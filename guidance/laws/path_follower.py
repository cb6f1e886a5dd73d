"""A vector-field path follower for plans that are only a polyline (constrained, direct planners).

Near the path the commanded course is the path's course at the closest point turned towards the
path by ``course_approach * (2/pi) * atan(cross_track / approach_distance)``; far away it
approaches the path at ``course_approach`` (Nelson et al., "Vector field path following for
miniature air vehicles", IEEE T-RO 2007). The path's curvature at the closest point is fed
forward, so on the path the command is exactly the plan's course profile.

The follower is a pure function of position and of the arc length ``hint`` where the previous
call found the closest point: the search for the closest point is confined to a window ahead of
and behind the hint so that paths that come back near themselves are followed in order. Behind
the law interface (:func:`rosefly.guidance.laws.build_law`) the law object keeps the hint itself,
and bounds the window by how far the vehicle can have moved since its last call (``reach``, see
:func:`search_reach`): a plan of thousands of vertices is then searched over a handful of
segments at each tick, in plain Python (NumPy's per-call cost would exceed the work), by one
routine, :meth:`PathFollower.bounded`, that gives the same bits as :meth:`PathFollower.__call__`
with that reach.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple

import numpy as np

from .. import checks
from ..plan import Plan

__all__ = ["PathFollower", "FollowerCommand", "search_reach", "REACH_MARGIN", "REACH_LIMIT"]

REACH_MARGIN = 1.0
"""Arc length searched about the last closest point beyond the bound of :func:`search_reach`, m (the
window holds one more segment at each end anyway)."""
REACH_LIMIT = 0.5
"""Largest ``max_curvature * (|cross_track| + flown)`` for which the bound of :func:`search_reach` is used."""
# Windows of at most this many segments are scanned in plain Python, larger ones with NumPy.
_SCALAR_SEGMENTS = 64
_PI, _TWO_PI = math.pi, 2.0 * math.pi  # for wrap_angle written out (doubling is exact)


def search_reach(flown: float, cross_track: float, max_curvature: float) -> float | None:
    """Half-width of the closest-point search about the last closest point, m (None: the whole window).

    The closest point of a vehicle ``c`` m off a path of curvature at most ``k`` moves along the
    path by ``ds = dp / (1 - k c)`` as the vehicle moves by ``dp`` (the nearest-point projection's
    gradient, ``c`` counted towards the centre of curvature); over a move of ``flown`` m from
    ``|cross_track|`` m off the path, ``c <= |cross_track| + flown``, so the closest point moved by
    at most ``flown / (1 - k (|cross_track| + flown))``. Near the path that is the distance flown
    (the path's own turns are wide); far from it (``k (|cross_track| + flown) >=``
    :data:`REACH_LIMIT`) the projection may jump and the whole window is searched. A polyline's
    vertices move it by a little more (a jump of about ``c`` times half the turn at a vertex,
    inside the turn): :data:`REACH_MARGIN` and the extra segment at each end of the window.

    Parameters
    ----------
    flown : float
        Distance from the position of the last call, m.
    cross_track : float
        Distance from the path at the last call, m (either sign).
    max_curvature : float
        Largest curvature of the path, rad/m (:attr:`PathFollower.max_curvature`).
    """
    spread = max_curvature * (flown + abs(cross_track))
    if not spread < REACH_LIMIT:  # NaN too
        return None
    return flown / (1.0 - spread) + REACH_MARGIN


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
        checks.instance(plan, Plan, "plan")
        if not approach_distance > 0.0:
            raise ValueError(f"approach_distance must be > 0 m, got {approach_distance!r}")
        if not 0.0 < course_approach < math.pi / 2:
            raise ValueError(f"course_approach must lie in (0, pi/2) rad, got {course_approach!r}")
        if not window > 0.0:
            raise ValueError(f"window must be > 0 m, got {window!r}")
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
        self.max_curvature = float(np.max(np.abs(self._curvature)))
        """Largest curvature of the path's course profile, rad/m (for :func:`search_reach`)."""
        # the same numbers as Python floats, for the scalar scan of small windows (:meth:`_command`):
        # each segment's start, direction and squared length in one tuple (one subscript per
        # segment), the lengths the cross-track is divided by, and the gain of the correction
        # (``a * b * c`` is ``(a * b) * c``: precomputing ``a * b`` keeps the bits)
        self._s_list = self._s.tolist()
        self._course_list, self._curvature_list = course.tolist(), self._curvature.tolist()
        self._segments = list(zip(self._path[:-1, 0].tolist(), self._path[:-1, 1].tolist(), seg[:, 0].tolist(),
                                  seg[:, 1].tolist(), self._seg_len2.tolist()))
        self._seg_len_list = [math.sqrt(de * de + dn * dn) or 1.0 for _, _, de, dn, _ in self._segments]
        self._gain = course_approach * (2.0 / math.pi)

    def _closest_array(self, east: float, north: float, lo: int, hi: int) -> tuple[int, float]:
        """Segment and fraction of the closest point among segments ``lo:hi``, vectorised."""
        d = self._seg[lo:hi]
        rel = np.array([east, north]) - self._path[lo:hi]
        t = np.clip(np.sum(rel * d, axis=1) / self._seg_len2[lo:hi], 0.0, 1.0)
        off = rel - t[:, None] * d
        j = int(np.argmin(np.sum(off * off, axis=1)))
        return lo + j, float(t[j])

    def __call__(self, east: float, north: float, hint: float = 0.0, reach: float | None = None) -> FollowerCommand:
        """Course command at a position (m), searching the closest point near arc length ``hint`` (m).

        ``reach`` (m) bounds the search to that arc length about ``hint`` (at most the follower's
        ``window``; by default the whole window): :func:`search_reach` of the distance flown
        since the last call.
        """
        half = self._window if reach is None else min(reach, self._window)
        s = self._s_list
        lo = max(bisect.bisect_left(s, hint - half) - 1, 0)  # bisect_left: numpy's searchsorted
        hi = min(bisect.bisect_left(s, hint + half) + 1, len(s) - 1)
        return FollowerCommand(*self._command(east, north, lo, hi))

    def bounded(self, east: float, north: float, hint: float, flown: float,
                cross_track: float) -> tuple[float, float, float, float]:
        """The command of ``self(east, north, hint, search_reach(flown, cross_track, max_curvature))``, bit for bit.

        What :class:`~rosefly.guidance.laws.PathFollowerLaw` calls at every guidance tick: the reach
        and the window written out in one routine (inside a flight, where JSBSim evicts the
        interpreter's caches between ticks, every call, tuple and attribute look-up counts).

        Parameters
        ----------
        east, north : float
            Position, m.
        hint : float
            Arc length of the closest point found by the last call, m.
        flown : float
            Distance from the position of the last call, m (NaN: the whole window is searched).
        cross_track : float
            Signed distance from the path at the last call, m.

        Returns
        -------
        tuple of float
            ``(course, curvature, along, cross_track)`` as in :class:`FollowerCommand` (rad, rad/m,
            m, m).
        """
        # search_reach, written out: the same operations in the same order
        spread = self.max_curvature * (flown + abs(cross_track))
        half = self._window
        if spread < REACH_LIMIT:  # not NaN either
            reach = flown / (1.0 - spread) + REACH_MARGIN
            if reach < half:
                half = reach
        s = self._s_list
        lo = bisect.bisect_left(s, hint - half) - 1
        if lo < 0:
            lo = 0
        hi = bisect.bisect_left(s, hint + half) + 1
        if hi >= len(s):
            hi = len(s) - 1
        return self._command(east, north, lo, hi)

    def _command(self, east: float, north: float, lo: int, hi: int) -> tuple[float, float, float, float]:
        """Course, curvature, along and cross-track (rad, rad/m, m, m) at the closest point among segments ``lo:hi``.

        A small window is scanned one segment at a time, with the same operations in the same
        order as :meth:`_closest_array` (the same bits; the clamped cases skip products whose value
        is known: ``re - 0.0 * de`` is ``re`` up to the sign of a zero, which squaring drops, and
        ``re - 1.0 * de`` is ``re - de``), a larger one with NumPy.
        """
        if hi - lo > _SCALAR_SEGMENTS:
            j, tj = self._closest_array(east, north, lo, hi)
        else:
            segments = self._segments
            best, j, tj = math.inf, lo, 0.0
            for i in range(lo, hi):
                ae, an, de, dn, l2 = segments[i]
                re = east - ae
                rn = north - an
                t = (re * de + rn * dn) / l2
                if t < 0.0:
                    d2 = re * re + rn * rn
                    if d2 < best:  # the first of equal distances, as argmin
                        best, j, tj = d2, i, 0.0
                elif t > 1.0:
                    oe = re - de
                    on = rn - dn
                    d2 = oe * oe + on * on
                    if d2 < best:
                        best, j, tj = d2, i, 1.0
                else:
                    oe = re - t * de
                    on = rn - t * dn
                    d2 = oe * oe + on * on
                    if d2 < best:
                        best, j, tj = d2, i, t
        ae, an, de, dn, _ = self._segments[j]
        s = self._s_list
        along = s[j] + tj * (s[j + 1] - s[j])
        c, k = self._course_list, self._curvature_list
        path_course = c[j] + tj * (c[j + 1] - c[j])
        curvature = k[j] + tj * (k[j + 1] - k[j])
        # signed cross-track: positive when the vehicle is right of the path direction
        cross = ((east - ae) - tj * de) * dn - ((north - an) - tj * dn) * de
        cross /= self._seg_len_list[j]
        course = path_course - self._gain * math.atan(cross / self._approach_distance)
        return _PI - (_PI - course) % _TWO_PI, curvature, along, cross  # wrap_angle, written out
