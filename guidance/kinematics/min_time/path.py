"""A minimum-time path as flown: :class:`MinTimePath` (arcs and segments, trochoids in wind), its plan, the pose problem.

:class:`MinTimePath` samples its word over ground (adding ``wind * t`` to an air-frame path) and
becomes a ``"min-time"`` :class:`~rosefly.guidance.plan.Plan` (:func:`path_plan`);
:func:`air_heading` is the wind triangle it flies by; :func:`shortest_path_to_pose` is the Dubins
path to a pose in calm air.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ... import checks, geometry
from ...exposure import arc_length
from ...geometry import Pose, Wind
from ...plan import Plan, polyline_plan
from ...threats import Threat
from .words import _SIGN, _dubins_scalar

__all__ = ["MinTimePath", "shortest_path_to_pose", "air_heading", "path_plan"]


@dataclass(frozen=True)
class MinTimePath:
    """A minimum-time path: turn-radius arcs and straight segments, in the air frame when windy.

    Attributes
    ----------
    start : tuple of float
        East/north start, m.
    course : float
        Start course over ground, rad clockwise from north.
    turn_radius : float
        R, m.
    word : str
        Segment types in order, e.g. ``"LSR"`` (``S`` straight).
    segments : tuple of float
        Each segment's length in the air frame, m.
    airspeed : float
        Speed through the air, m/s (sets the time).
    wind : tuple of float
        Wind velocity east/north, m/s (the air mass moves with it).
    kind : str
        What it reaches: ``"pose"``, ``"point"``, ``"circle"``.
    problem_type : int
        For circle (and point) targets: 1 if the target is outside the critical circle of the turn
        circle on its side (Prop. 7.5.1), 2 inside (Theorem 7.5.1); 0 for poses.
    """

    start: tuple[float, float]
    course: float
    turn_radius: float
    word: str
    segments: tuple[float, ...]
    airspeed: float = 1.0
    wind: tuple[float, float] = (0.0, 0.0)
    kind: str = "pose"
    problem_type: int = 0

    @property
    def length(self) -> float:
        """Air-frame length, m (the ground length in calm air)."""
        return float(sum(self.segments))

    @property
    def time(self) -> float:
        """Flight time, s."""
        return self.length / self.airspeed

    def sample(self, step: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points of the path over ground with their course and time.

        Parameters
        ----------
        step : float, optional
            Largest spacing of the samples in the air frame, m (default R * 2 deg).

        Returns
        -------
        points : numpy.ndarray, shape (N, 2)
            East/north, m; the first is the start, the last the end.
        course : numpy.ndarray, shape (N,)
            Course over ground at each point, rad clockwise from north.
        time : numpy.ndarray, shape (N,)
            Time from the start, s.
        """
        r = self.turn_radius
        step = r * math.radians(2.0) if step is None else float(step)
        w = np.asarray(self.wind, float)
        th0 = math.atan2(*_air_direction(self.course, self.airspeed, w)[::-1])
        x, y, th = self.start[0], self.start[1], th0
        s_all, xs, ys, ths = [np.zeros(1)], [np.array([x])], [np.array([y])], [np.array([th])]
        s0 = 0.0
        for kind, length in zip(self.word, self.segments):
            if length <= 1e-9 * r:  # an empty segment adds no vertex (arc lengths stay increasing)
                s0 += length
                continue
            n = max(1, int(math.ceil(length / step)))
            u = np.linspace(0.0, length, n + 1)[1:]
            if kind == "S":
                xx, yy, tt = x + u * math.cos(th), y + u * math.sin(th), np.full(n, th)
            else:
                sg = _SIGN[kind]
                cx, cy = x - sg * r * math.sin(th), y + sg * r * math.cos(th)
                tt = th + sg * u / r
                xx, yy = cx + sg * r * np.sin(tt), cy - sg * r * np.cos(tt)
            xs.append(xx), ys.append(yy), ths.append(tt), s_all.append(s0 + u)
            if n:
                x, y, th = float(xx[-1]), float(yy[-1]), float(tt[-1])
            s0 += length
        s = np.concatenate(s_all)
        t = s / self.airspeed
        px, py, th = np.concatenate(xs), np.concatenate(ys), np.concatenate(ths)
        gx, gy = px + w[0] * t, py + w[1] * t
        vx, vy = self.airspeed * np.cos(th) + w[0], self.airspeed * np.sin(th) + w[1]
        return np.stack([gx, gy], axis=1), np.arctan2(vx, vy), t

    def end(self) -> tuple[float, float, float]:
        """Exact end over ground: east, north (m) and course over ground (rad), by composing the segments."""
        r = self.turn_radius
        w = np.asarray(self.wind, float)
        th = math.atan2(*_air_direction(self.course, self.airspeed, w)[::-1])
        x, y = self.start
        for kind, length in zip(self.word, self.segments):
            if kind == "S":
                x, y = x + length * math.cos(th), y + length * math.sin(th)
            else:
                sg = _SIGN[kind]
                cx, cy = x - sg * r * math.sin(th), y + sg * r * math.cos(th)
                th = th + sg * length / r
                x, y = cx + sg * r * math.sin(th), cy - sg * r * math.cos(th)
        t = self.time
        vx, vy = self.airspeed * math.cos(th) + w[0], self.airspeed * math.sin(th) + w[1]
        return x + w[0] * t, y + w[1] * t, math.atan2(vx, vy)

    def plan(self, threats: tuple[Threat, ...] = (), *, step: float | None = None) -> Plan:
        """The path as a :class:`~rosefly.guidance.plan.Plan` (method ``"min-time"``, this object as its solution).

        The vertices carry the exact course over ground, so a path follower feeds the arcs' curvature
        forward. ``details``: ``time`` (s), ``turn_radius`` (m), ``air_length`` (m), ``problem_type``.
        """
        pts, course, _ = self.sample(step)
        calm = self.wind == (0.0, 0.0)
        details = {"time": self.time, "turn_radius": self.turn_radius, "air_length": self.length,
                   "problem_type": self.problem_type}
        return path_plan(pts, course, tuple(threats), length=self.length if calm else None, details=details,
                         solution=self)


def path_plan(points: np.ndarray, course: np.ndarray, threats: tuple[Threat, ...], *, length: float | None,
              details: dict[str, float | int], solution: object) -> Plan:
    """A ``"min-time"`` :class:`Plan` of sampled points and their exact course; with no threats its
    exposure is zero (a classification mission need not have any threat)."""
    if threats:
        return polyline_plan(points, threats, "min-time", course=course, length=length, details=details,
                             solution=solution)
    p = np.array(points, float)
    s = arc_length(p)
    c = np.array(course, float)
    for a in (p, s, c):
        a.setflags(write=False)
    zero = np.zeros(len(s))
    zero.setflags(write=False)
    return Plan(start=(float(p[0, 0]), float(p[0, 1])), goal=(float(p[-1, 0]), float(p[-1, 1])), threats=(),
                path=p, cost=0.0, length=float(s[-1] if length is None else length), method="min-time",
                departure_course=float(c[0]), arrival_course=float(c[-1]), arc_length=s,
                cumulative_exposure=zero, course=c, solution=solution, details=details)


def _air_direction(course: float, airspeed: float, wind: np.ndarray) -> np.ndarray:
    """Unit air-heading vector (east, north) that makes good ``course`` over ground in ``wind``."""
    return np.array(_unit(air_heading(course, airspeed, _wind(wind))))


def _unit(course: float) -> tuple[float, float]:
    return math.sin(course), math.cos(course)


def air_heading(course: float, airspeed: float, wind: Wind) -> float:
    """Air heading (rad clockwise from north) whose velocity plus ``wind`` points along ``course``:
    :func:`rosefly.guidance.geometry.air_heading`, the one wind triangle.

    Raises
    ------
    KinematicsError
        (:class:`~rosefly.guidance.geometry.WindTriangleError`) When the crosswind is at least the
        airspeed or the ground speed along the course would not be positive.
    """
    return geometry.air_heading(course, airspeed, wind)


def _wind(wind: ArrayLike) -> Wind:
    """A wind given as an array (east, north) m/s, as a :class:`Wind`."""
    we, wn = (float(v) for v in np.asarray(wind, float))
    return Wind(we, wn)


def shortest_path_to_pose(start: Pose, goal: Pose, turn_radius: float) -> MinTimePath:
    """Shortest path to a pose (Dubins): the best of the six words.

    Parameters
    ----------
    start, goal : Pose
        East/north (m) and true course (rad).
    turn_radius : float
        R, m.
    """
    checks.place(start, Pose, "start"), checks.place(goal, Pose, "goal")
    return _pose_path((start.east, start.north), start.course, (goal.east, goal.north), goal.course, turn_radius)


def _pose_path(position: ArrayLike, course: float, goal: ArrayLike, goal_course: float,
               turn_radius: float) -> MinTimePath:
    """:func:`shortest_path_to_pose` of plain numbers (any course, not wrapped: the missions' approach courses)."""
    p = (float(position[0]), float(position[1]))
    length, word, seg = _dubins_scalar(p, float(course), (float(goal[0]), float(goal[1])),
                                       float(goal_course), turn_radius)
    r = float(turn_radius)
    return MinTimePath(p, float(course), r, word, tuple(x * r for x in seg))
