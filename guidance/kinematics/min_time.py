"""Minimum-time paths of a constant-speed vehicle with a minimum turn radius (Hebert 2001, Secs. 7.4-7.5).

At constant speed minimum time is minimum length. Three terminal conditions:

* a pose (position and course): the Dubins family, the shortest of the six words LSL, RSR, LSR,
  RSL, RLR, LRL (``L``/``R`` an arc of radius R turning left/right, ``S`` a straight segment);
  :func:`dubins_lengths` evaluates them for many queries at once with NumPy;
* a point with free final course: turn then dash (Prop. 7.4.1) when the point is outside the turn
  circle on its side, else a swerve, a turn away then a turn back (Theorem 7.4.1);
* a target circle of radius ``nu`` (the look range) entered orthogonally, i.e. heading at its centre
  (Sec. 7.5): turn then dash to the circle (Type 1, Prop. 7.5.1) when the target is outside the
  critical circle of radius ``sqrt(nu**2 + R**2)`` about the turn centre, else a swerve that puts the
  target on a new critical circle and a turn into it (Type 2, Theorem 7.5.1). The point is the case
  ``nu = 0``.

Both point and circle are solved over the same candidates, the words ``LS``, ``RS`` (tangent from the
first turn circle) and ``LR``, ``RL`` (the second circle tangent to the first and at ``sqrt(nu**2 + R**2)``
from the target: two constructions each), and the shortest feasible one is chosen; the transcript's
propositions say which wins, the tests check that against a search over the final course.

A steady wind (:func:`shortest_path_in_wind`): in the frame of the air mass the path is a Dubins
path at the airspeed to a goal that drifts with ``-wind``; the time ``T`` solves
``D(T) = V T`` with ``D`` the air-frame Dubins length to the goal's air position at ``T`` (smallest
root, bracketed on a grid and polished by the Illinois method), and the path over ground is the air
path plus ``wind * t`` (trochoidal arcs). At zero wind ``D`` is constant and the calm path results.

Frames: east/north metres, courses clockwise from north (rad), as everywhere in rosefly; internally
angles are counter-clockwise from east (``theta = pi/2 - course``), so ``L`` turns counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import geometry
from ..errors import KinematicsError
from ..exposure import arc_length
from ..geometry import Point, Pose, Wind
from ..plan import Plan, polyline_plan
from ..threats import Threat

__all__ = ["WORDS", "POINT_WORDS", "MinTimePath", "dubins_lengths", "shortest_word", "dubins_length_scalar",
           "shortest_path_to_pose",
           "point_lengths", "shortest_path_to_point", "shortest_path_to_circle", "critical_circle_type",
           "wind_times", "shortest_path_in_wind", "air_heading", "path_plan"]

TWO_PI = 2.0 * math.pi
WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
"""The six Dubins words, in the column order of :func:`dubins_lengths`."""
POINT_WORDS: tuple[str, ...] = ("LS", "RS", "LR", "LR", "RL", "RL")
"""Candidate words of the point/circle problems, in the column order of :func:`point_lengths`."""
_SIGN = {"L": 1.0, "R": -1.0}


def _mod(x: np.ndarray) -> np.ndarray:
    # x mod 2 pi by floor (np.mod is several times slower and this is the inner loop)
    return x - TWO_PI * np.floor(x * (1.0 / TWO_PI))


def _theta(course: ArrayLike) -> np.ndarray:
    """Course clockwise from north -> angle counter-clockwise from east."""
    return np.pi / 2 - np.asarray(course, float)


def _check_radius(turn_radius: float) -> float:
    r = float(turn_radius)
    if not (math.isfinite(r) and r > 0.0):
        raise ValueError(f"turn_radius must be finite and > 0 m, got {turn_radius!r}")
    return r


# --------------------------------------------------------------------------------------------- poses
def dubins_lengths(start: ArrayLike, start_course: ArrayLike, goal: ArrayLike, goal_course: ArrayLike,
                   turn_radius: float, *, segments: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Lengths of the six Dubins words for many queries (vectorised).

    Parameters
    ----------
    start, goal : array_like, shape (..., 2)
        East/north positions, m.
    start_course, goal_course : array_like, shape (...)
        True courses, rad clockwise from north.
    turn_radius : float
        Minimum turn radius R, m.
    segments : bool
        Also return the segments (False saves their stacking).

    Returns
    -------
    lengths : numpy.ndarray, shape (..., 6)
        Length of each word of :data:`WORDS`, m; NaN where the word does not exist.
    segments : numpy.ndarray, shape (..., 6, 3) or None
        Each word's three segment lengths in units of R (turn angles in rad for arcs).

    Notes
    -----
    The closed forms are those of Shkel & Lumelsky (2001) in the frame with the start at the origin
    and the goal on the x axis at ``d = |goal - start| / R``, ``alpha``/``beta`` the start/goal
    headings in it. For the CCC words the middle arc ``p = 2 pi - acos(.)`` > pi is the one that can
    be optimal (the other construction is never shorter).
    """
    r = _check_radius(turn_radius)
    s = np.asarray(start, float)
    g = np.asarray(goal, float)
    dx, dy = g[..., 0] - s[..., 0], g[..., 1] - s[..., 1]
    d = np.hypot(dx, dy) / r
    phi = np.arctan2(dy, dx)
    al = _mod(_theta(start_course) - phi)
    be = _mod(_theta(goal_course) - phi)
    sa, ca, sb, cb = np.sin(al), np.cos(al), np.sin(be), np.cos(be)
    cab = np.cos(al - be)
    dd = d * d
    sa_sb, cb_ca = sa - sb, cb - ca
    spb = sa + sb
    words = []
    # A word that does not exist gets NaN from sqrt or arccos of an out-of-range argument.
    with np.errstate(invalid="ignore"):
        base = 2.0 + dd - 2.0 * cab
        tmp = np.arctan2(cb_ca, d + sa_sb)                                     # LSL
        words.append((_mod(tmp - al), np.sqrt(base + 2.0 * d * sa_sb), _mod(be - tmp)))
        tmp = np.arctan2(-cb_ca, d - sa_sb)                                    # RSR
        words.append((_mod(al - tmp), np.sqrt(base - 2.0 * d * sa_sb), _mod(tmp - be)))
        p = np.sqrt(dd - 2.0 + 2.0 * cab + 2.0 * d * spb)                      # LSR
        tmp = np.arctan2(-ca - cb, d + spb) - np.arctan2(-2.0, p)
        words.append((_mod(tmp - al), p, _mod(tmp - be)))
        p = np.sqrt(dd - 2.0 + 2.0 * cab - 2.0 * d * spb)                      # RSL
        tmp = np.arctan2(ca + cb, d - spb) - np.arctan2(2.0, p)
        words.append((_mod(al - tmp), p, _mod(be - tmp)))
        base = 6.0 - dd + 2.0 * cab
        p = TWO_PI - np.arccos((base + 2.0 * d * sa_sb) / 8.0)                 # RLR
        t = _mod(al - np.arctan2(-cb_ca, d - sa_sb) + 0.5 * p)
        words.append((t, p, _mod(al - be - t + p)))
        p = TWO_PI - np.arccos((base - 2.0 * d * sa_sb) / 8.0)                 # LRL
        t = _mod(-al - np.arctan2(-cb_ca, d + sa_sb) + 0.5 * p)
        words.append((t, p, _mod(be - al - t + p)))
    lengths = np.stack([(t + p + q) * r for t, p, q in words], axis=-1)
    if not segments:
        return lengths, None
    return lengths, np.stack([np.stack(w, axis=-1) for w in words], axis=-2)


def shortest_word(lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shortest feasible word of each query of :func:`dubins_lengths` or :func:`point_lengths`.

    Returns
    -------
    length : numpy.ndarray, shape (...)
        m (inf when no word is feasible).
    index : numpy.ndarray of int, shape (...)
        Its column (into :data:`WORDS` or :data:`POINT_WORDS`).
    """
    filled = np.where(np.isnan(lengths), np.inf, lengths)
    k = np.argmin(filled, axis=-1)
    return np.take_along_axis(filled, k[..., None], axis=-1)[..., 0], k


def dubins_length_scalar(start: Pose, goal: Pose, turn_radius: float) -> tuple[float, str, tuple[float, float, float]]:
    """Shortest Dubins path for one query, in plain Python (no NumPy overhead).

    Parameters
    ----------
    start, goal : Pose
        East/north (m) and true course (rad).
    turn_radius : float
        R, m.

    Returns
    -------
    length : float
        m.
    word : str
        One of :data:`WORDS`.
    segments : tuple of float
        Segment lengths in units of R.
    """
    return _dubins_scalar((start.east, start.north), start.course, (goal.east, goal.north), goal.course, turn_radius)


def _dubins_scalar(start: tuple[float, float], start_course: float, goal: tuple[float, float], goal_course: float,
                   turn_radius: float) -> tuple[float, str, tuple[float, float, float]]:
    """:func:`dubins_length_scalar` of plain numbers (any course, not wrapped)."""
    r = _check_radius(turn_radius)
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    d = math.hypot(dx, dy) / r
    phi = math.atan2(dy, dx)
    al = (math.pi / 2 - start_course - phi) % TWO_PI
    be = (math.pi / 2 - goal_course - phi) % TWO_PI
    sa, ca, sb, cb = math.sin(al), math.cos(al), math.sin(be), math.cos(be)
    cab = math.cos(al - be)
    best = (math.inf, "", (0.0, 0.0, 0.0))
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
    if p2 >= 0.0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        sg = ((-al + tmp) % TWO_PI, math.sqrt(p2), (be - tmp) % TWO_PI)
        best = min(best, (sum(sg), "LSL", sg))
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
    if p2 >= 0.0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        sg = ((al - tmp) % TWO_PI, math.sqrt(p2), (-be + tmp) % TWO_PI)
        best = min(best, (sum(sg), "RSR", sg))
    p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        sg = ((-al + tmp) % TWO_PI, p, (-be + tmp) % TWO_PI)
        best = min(best, (sum(sg), "LSR", sg))
    p2 = d * d - 2.0 + 2.0 * cab - 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        sg = ((al - tmp) % TWO_PI, p, (be - tmp) % TWO_PI)
        best = min(best, (sum(sg), "RSL", sg))
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(c) <= 1.0:
        p = (TWO_PI - math.acos(c)) % TWO_PI
        t = (al - math.atan2(ca - cb, d - sa + sb) + p / 2.0) % TWO_PI
        sg = (t, p, (al - be - t + p) % TWO_PI)
        best = min(best, (sum(sg), "RLR", sg))
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(c) <= 1.0:
        p = (TWO_PI - math.acos(c)) % TWO_PI
        t = (-al - math.atan2(ca - cb, d + sa - sb) + p / 2.0) % TWO_PI
        sg = (t, p, (be - al - t + p) % TWO_PI)
        best = min(best, (sum(sg), "LRL", sg))
    return best[0] * r, best[1], best[2]


# --------------------------------------------------------------------------------------------- paths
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
    return _pose_path((start.east, start.north), start.course, (goal.east, goal.north), goal.course, turn_radius)


def _pose_path(position: ArrayLike, course: float, goal: ArrayLike, goal_course: float,
               turn_radius: float) -> MinTimePath:
    """:func:`shortest_path_to_pose` of plain numbers (any course, not wrapped: the missions' approach courses)."""
    p = (float(position[0]), float(position[1]))
    length, word, seg = _dubins_scalar(p, float(course), (float(goal[0]), float(goal[1])),
                                       float(goal_course), turn_radius)
    r = float(turn_radius)
    return MinTimePath(p, float(course), r, word, tuple(x * r for x in seg))


# ------------------------------------------------------------------------------ points and circles
def point_lengths(position: ArrayLike, course: ArrayLike, target: ArrayLike, turn_radius: float,
                  look_range: ArrayLike = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Candidate paths to a point, or to a circle about it entered orthogonally (vectorised).

    Parameters
    ----------
    position, target : array_like, shape (..., 2)
        East/north, m.
    course : array_like, shape (...)
        Start course, rad.
    turn_radius : float
        R, m.
    look_range : array_like, shape (...)
        Radius nu of the target circle, m (0: the point itself).

    Returns
    -------
    lengths : numpy.ndarray, shape (..., 6)
        Length of each candidate of :data:`POINT_WORDS`, m (NaN where it does not exist).
    segments : numpy.ndarray, shape (..., 6, 3)
        Each candidate's (first arc, second arc or dash) in m, and a zero third entry.

    Notes
    -----
    ``CS``: from the first turn circle ``C1`` (at ``R`` to the side) the tangent to the target has
    length ``l = sqrt(|P - C1|**2 - R**2)``; it exists when ``l >= nu`` and the dash is ``l - nu``.
    ``CC``: the second circle's centre ``C2`` lies at ``2R`` from ``C1`` (the circles touch) and at
    ``nu' = sqrt(nu**2 + R**2)`` from the target, so that the turn on it ends heading at the target
    at range ``nu`` (the construction of Fig. 7.9 and Fig. 7.21); two intersections each.
    """
    r = _check_radius(turn_radius)
    pos = np.asarray(position, float)
    tgt = np.asarray(target, float)
    nu = np.asarray(look_range, float)
    th = _theta(course)
    shape = np.broadcast_shapes(pos.shape[:-1], tgt.shape[:-1], th.shape, nu.shape)
    x, y = np.broadcast_to(pos[..., 0], shape), np.broadcast_to(pos[..., 1], shape)
    px, py = np.broadcast_to(tgt[..., 0], shape), np.broadcast_to(tgt[..., 1], shape)
    th, nu = np.broadcast_to(th, shape), np.broadcast_to(nu, shape)
    nu1 = np.sqrt(nu * nu + r * r)
    lengths = np.full(shape + (6,), np.nan)
    seg = np.zeros(shape + (6, 3))
    with np.errstate(invalid="ignore"):
        for i, s1 in enumerate((1.0, -1.0)):
            cx, cy = x - s1 * r * np.sin(th), y + s1 * r * np.cos(th)
            psi0 = th - s1 * np.pi / 2  # angle of the start on C1
            wx, wy = px - cx, py - cy
            dlt = np.hypot(wx, wy)
            # CS: tangent from C1 through P, turning in the sense s1.
            tl = np.sqrt(dlt * dlt - r * r)
            psi = np.arctan2(wy, wx) - s1 * np.arctan2(tl, r)
            t = _mod(s1 * (psi - psi0))
            ok = tl >= nu
            lengths[..., i] = np.where(ok, r * t + tl - nu, np.nan)
            seg[..., i, 0], seg[..., i, 1] = r * t, tl - nu
            # CC: C2 at 2R from C1 and nu' from P.
            a = (4 * r * r - nu1 * nu1 + dlt * dlt) / (2 * dlt)
            h = np.sqrt(4 * r * r - a * a)
            ex, ey = wx / dlt, wy / dlt
            for j, sh in enumerate((1.0, -1.0)):
                c2x, c2y = cx + a * ex - sh * h * ey, cy + a * ey + sh * h * ex
                phi = np.arctan2(c2y - cy, c2x - cx)
                t1 = _mod(s1 * (phi - psi0))
                s2 = -s1
                q = np.arctan2(py - c2y, px - c2x) - s2 * np.arctan2(nu, r)  # end angle on C2
                t2 = _mod(s2 * (q - (phi + np.pi)))
                col = 2 + 2 * i + j
                okc = np.isfinite(h) & (dlt > 0)
                lengths[..., col] = np.where(okc, r * (t1 + t2), np.nan)
                seg[..., col, 0], seg[..., col, 1] = r * t1, r * t2
    return lengths, seg


def critical_circle_type(start: Pose, target: Point, turn_radius: float, look_range: float = 0.0) -> int:
    """Type of a circle problem (Sec. 7.5): 1 when the target is outside the critical circle, else 2.

    The critical circle has radius ``sqrt(nu**2 + R**2)`` about the centre of the turn circle on the
    target's side (for ``nu = 0`` it is the turn circle itself, Prop. 7.4.1 / Theorem 7.4.1).

    Parameters
    ----------
    start : Pose
        East/north (m) and course (rad).
    target : Point
        East/north, m.
    turn_radius : float
        R, m.
    look_range : float
        nu, m.
    """
    return _circle_type((start.east, start.north), start.course, (target.east, target.north), turn_radius,
                        look_range)


def _circle_type(position: ArrayLike, course: float, target: ArrayLike, turn_radius: float,
                 look_range: float = 0.0) -> int:
    """:func:`critical_circle_type` of plain numbers."""
    r = _check_radius(turn_radius)
    x, y = float(position[0]), float(position[1])
    th = math.pi / 2 - float(course)
    px, py = float(target[0]), float(target[1])
    side = 1.0 if math.cos(th) * (py - y) - math.sin(th) * (px - x) >= 0.0 else -1.0
    cx, cy = x - side * r * math.sin(th), y + side * r * math.cos(th)
    return 1 if math.hypot(px - cx, py - cy) >= math.sqrt(look_range**2 + r * r) else 2


def _point_path(position: ArrayLike, course: float, target: ArrayLike, turn_radius: float, look_range: float,
                kind: str) -> MinTimePath:
    nu = float(look_range)
    if not (math.isfinite(nu) and nu >= 0.0):
        raise ValueError(f"look_range must be finite and >= 0 m, got {look_range!r}")
    pos = np.asarray(position, float)
    tgt = np.asarray(target, float)
    rng = float(np.hypot(*(tgt - pos)))
    if rng <= nu:
        raise KinematicsError(f"the start is {rng:.6g} m from the target, inside the look range {nu:.6g} m: "
                         "the circle cannot be entered from outside")
    lengths, seg = point_lengths(pos, course, tgt, turn_radius, nu)
    best, k = shortest_word(lengths)
    k = int(k)
    w = POINT_WORDS[k]
    first, second = float(seg[k, 0]), float(seg[k, 1])
    word, segments = w, (first, second)
    return MinTimePath((float(pos[0]), float(pos[1])), float(course), float(turn_radius), word, segments,
                       kind=kind, problem_type=_circle_type(pos, course, tgt, turn_radius, nu))


def shortest_path_to_point(start: Pose, target: Point, turn_radius: float) -> MinTimePath:
    """Shortest path to a point with free final course (Prop. 7.4.1, Theorem 7.4.1).

    Parameters
    ----------
    start : Pose
        East/north (m) and start course (rad clockwise from north).
    target : Point
        East/north, m.
    turn_radius : float
        R, m.

    Returns
    -------
    MinTimePath
        Word ``LS``/``RS`` (turn then dash) or ``LR``/``RL`` (swerve); ``.plan()`` gives the Plan,
        ``.length`` the length.
    """
    return _point_path((start.east, start.north), start.course, (target.east, target.north), turn_radius, 0.0,
                       "point")


def shortest_path_to_circle(start: Pose, target: Point, look_range: float, turn_radius: float) -> MinTimePath:
    """Shortest path to the circle of radius ``look_range`` about ``target``, entered heading at it (Sec. 7.5).

    Type 1 (outside the critical circle): turn then dash, word ``LS``/``RS``; Type 2: swerve then
    turn, ``LR``/``RL``, ending on the circle heading at the target (Remark 7.5.1).

    Parameters
    ----------
    start : Pose
        East/north (m) and start course (rad).
    target : Point
        East/north, m.
    look_range : float
        nu, m (>= 0).
    turn_radius : float
        R, m.

    Raises
    ------
    KinematicsError
        If the start is already inside the circle.
    """
    return _point_path((start.east, start.north), start.course, (target.east, target.north), turn_radius,
                       look_range, "circle")


# ---------------------------------------------------------------------------------------------- wind
def _air_theta(course: np.ndarray, v: float, we: float, wn: float) -> np.ndarray:
    ue, un = np.sin(course), np.cos(course)
    cross = we * un - wn * ue
    if np.any(np.abs(cross) >= v):
        raise KinematicsError(f"the crosswind reaches the airspeed {v:.3g} m/s")
    h = course - np.arcsin(cross / v)
    if np.any(v * np.cos(h - course) + we * ue + wn * un <= 0.0):
        raise KinematicsError("the wind leaves no ground speed along a course")
    return h


def _first_root(f, t_hi: np.ndarray, grid: int, iterations: int) -> np.ndarray:
    """Smallest T in (0, t_hi] where f changes from > 0 to <= 0, per element (NaN where none).

    ``f`` is sampled on ``grid`` points, then the first bracket (both ends finite) is polished by the
    Illinois method (modified regula falsi), which keeps a bracket and converges superlinearly.
    """
    shape = t_hi.shape
    lo = np.zeros(shape)
    f_lo = f(lo)
    hi, f_hi = t_hi.copy(), np.full(shape, np.nan)
    found = np.zeros(shape, bool)
    for k in range(1, grid + 1):
        t = t_hi * k / grid
        ft = f(t)
        new = ~found & (ft <= 0.0) & np.isfinite(f_lo) & (f_lo > 0.0)
        hi = np.where(new, t, hi)
        f_hi = np.where(new, ft, f_hi)
        found |= new
        lo = np.where(found, lo, t)
        f_lo = np.where(found, f_lo, ft)
    side = np.zeros(shape)
    for _ in range(iterations):
        with np.errstate(divide="ignore", invalid="ignore"):  # elements without a bracket give NaN
            t = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        t = np.where(np.isfinite(t) & (t > lo) & (t < hi), t, 0.5 * (lo + hi))
        ft = f(t)
        neg = ~(ft > 0.0)  # a NaN (the word ceased to exist) counts as past the root
        # replace the end of the same sign; halve the other end's value after two same-side steps
        f_lo_new = np.where(neg, np.where(side == -1, 0.5 * f_lo, f_lo), ft)
        f_hi_new = np.where(neg, np.where(np.isfinite(ft), ft, f_hi), np.where(side == 1, 0.5 * f_hi, f_hi))
        lo, hi = np.where(neg, lo, t), np.where(neg, t, hi)
        f_lo, f_hi = f_lo_new, f_hi_new
        side = np.where(neg, -1, 1)
        if np.all(~found | (hi - lo <= 1e-13 * hi)):
            break
    return np.where(found, hi, np.nan)


def wind_times(start: ArrayLike, start_course: ArrayLike, goal: ArrayLike, goal_course: ArrayLike,
               turn_radius: float, airspeed: float, wind: ArrayLike, *, grid: int = 24,
               iterations: int = 40, words: bool = False) -> tuple[np.ndarray, ...]:
    """Minimum times to ground poses in a steady wind (vectorised).

    Parameters
    ----------
    start, goal : array_like, shape (..., 2)
        East/north over ground, m.
    start_course, goal_course : array_like, shape (...)
        Courses over ground, rad.
    turn_radius : float
        R in the air frame, m.
    airspeed : float
        V, m/s.
    wind : array_like, shape (2,)
        East/north wind velocity, m/s (``|wind| < V``).
    grid : int
        Samples of ``f(T) = D(T) - V T`` that bracket the first root.
    iterations : int
        Illinois steps after bracketing.
    words : bool
        Also return the index in :data:`WORDS` of the word that arrives.

    Returns
    -------
    time : numpy.ndarray, shape (...)
        T, s: the smallest root of ``D(T) = V T``.
    residual : numpy.ndarray, shape (...)
        ``|L(T) - V T|`` of the arriving word, m (0 up to rounding when the path is exact).
    word : numpy.ndarray of int, shape (...)
        Only with ``words=True``.

    Notes
    -----
    ``D`` jumps where a word appears or disappears, or where one of a word's arcs wraps through 2 pi;
    a sign change of ``D - V T`` at a jump is no arrival (no path has length ``V T`` there). Those
    queries (a few per cent) are solved again word by word: each word's first root of
    ``L_w(T) = V T`` with a residual below 1e-9 (m/m of path), the earliest of them.
    """
    r = _check_radius(turn_radius)
    v = float(airspeed)
    we, wn = (float(x) for x in np.asarray(wind, float))
    wmag = math.hypot(we, wn)
    if not (v > 0.0 and wmag < v):
        raise KinematicsError(f"the wind speed {wmag:.3g} m/s must be below the airspeed {v!r} m/s")
    s = np.asarray(start, float)
    g = np.asarray(goal, float)
    shape = np.broadcast_shapes(s.shape[:-1], g.shape[:-1], np.shape(start_course), np.shape(goal_course))
    s = np.broadcast_to(s, shape + (2,))
    g = np.broadcast_to(g, shape + (2,))
    c0 = np.broadcast_to(_air_theta(np.asarray(start_course, float), v, we, wn), shape)  # air headings
    c1 = np.broadcast_to(_air_theta(np.asarray(goal_course, float), v, we, wn), shape)

    def all_words(t: np.ndarray, s_, g_, c0_, c1_) -> np.ndarray:
        goal_air = np.stack([g_[..., 0] - we * t, g_[..., 1] - wn * t], axis=-1)
        return dubins_lengths(s_, c0_, goal_air, c1_, r, segments=False)[0]

    def f(t: np.ndarray) -> np.ndarray:
        return shortest_word(all_words(t, s, g, c0, c1))[0] - v * t

    if wmag == 0.0:  # D does not depend on T: the calm answer, exactly
        lengths = all_words(np.zeros(shape), s, g, c0, c1)
        d0, k = shortest_word(lengths)
        out = (d0 / v, np.zeros(shape))
        return out + (k,) if words else out
    dist = np.hypot(g[..., 0] - s[..., 0], g[..., 1] - s[..., 1])
    # Dubins lengths exceed the distance by less than 4 pi R (two full turns bound every word).
    t_hi = np.asarray((dist + 4.0 * math.pi * r) / (v - wmag), float)
    t = _first_root(f, t_hi, grid, iterations)
    if np.any(np.isnan(t)):
        raise KinematicsError("no arrival time found within the bound: the wind is too strong for this query")
    lengths = all_words(t, s, g, c0, c1)
    d, k = shortest_word(lengths)
    res = np.abs(d - v * t)
    bad = res > 1e-9 * np.maximum(v * t, r)
    if np.any(bad):
        idx = np.nonzero(bad)
        sb, gb, c0b, c1b = (np.broadcast_to(x[idx][:, None, ...], (len(idx[0]), 6) + x.shape[len(shape):])
                            for x in (s, g, c0, c1))
        cols = np.arange(6)

        def fw(tt: np.ndarray) -> np.ndarray:  # shape (M, 6): word w's own length at its own T
            return all_words(tt, sb, gb, c0b, c1b)[:, cols, cols] - v * tt
        tw = _first_root(fw, np.broadcast_to(t_hi[idx][:, None], (len(idx[0]), 6)).copy(), grid * 2, iterations * 2)
        rw = np.abs(fw(np.nan_to_num(tw, nan=0.0)))
        ok = np.isfinite(tw) & (rw <= 1e-9 * np.maximum(v * np.nan_to_num(tw), r))
        tw = np.where(ok, tw, np.inf)
        kw = np.argmin(tw, axis=1)
        best_t = tw[np.arange(len(kw)), kw]
        fixed = np.isfinite(best_t)
        sel = tuple(i[fixed] for i in idx)
        t = t.copy()
        t[sel] = best_t[fixed]
        k = k.copy()
        k[sel] = kw[fixed]
        res = res.copy()
        res[sel] = rw[np.arange(len(kw)), kw][fixed]
    return (t, res, k) if words else (t, res)


def shortest_path_in_wind(start: Pose, goal: Pose, turn_radius: float, airspeed: float, wind: Wind) -> MinTimePath:
    """Minimum-time path to a ground pose in a steady wind (trochoidal over ground).

    Parameters
    ----------
    start, goal : Pose
        East/north over ground (m) and course over ground (rad).
    turn_radius : float
        Minimum turn radius in the air frame, m (at the airspeed and bank limit).
    airspeed : float
        m/s.
    wind : Wind
        Steady wind, m/s.

    Returns
    -------
    MinTimePath
        The air-frame Dubins path with ``wind`` set; ``.time`` the arrival time, ``.end()`` the exact
        ground end. At zero wind: :func:`shortest_path_to_pose` with ``airspeed``.

    Raises
    ------
    KinematicsError
        If the wind is as strong as the airspeed, or no exact path arrives.
    """
    return _wind_path((start.east, start.north), start.course, (goal.east, goal.north), goal.course, turn_radius,
                      airspeed, (wind.east, wind.north))


def _wind_path(position: ArrayLike, course: float, goal: ArrayLike, goal_course: float, turn_radius: float,
               airspeed: float, wind: ArrayLike) -> MinTimePath:
    """:func:`shortest_path_in_wind` of plain numbers (any course, not wrapped; wind an array east, north m/s)."""
    w = np.asarray(wind, float)
    t, res, k = wind_times(np.asarray(position, float), course, np.asarray(goal, float), goal_course,
                           turn_radius, airspeed, w, words=True)
    t, k = float(t), int(k)
    v = float(airspeed)
    r = float(turn_radius)
    if not res <= 1e-6 * max(v * t, r):
        raise KinematicsError(f"no exact minimum-time path in this wind (|L - V T| = {float(res):.3g} m at T = {t:.6g} s)")
    h0 = air_heading(float(course), v, _wind(w))
    h1 = air_heading(float(goal_course), v, _wind(w))
    g_air = np.array([float(goal[0]) - w[0] * t, float(goal[1]) - w[1] * t])
    p = (float(position[0]), float(position[1]))
    _, seg = dubins_lengths(np.array(p), h0, g_air, h1, r)
    return MinTimePath(p, float(course), r, WORDS[k], tuple(float(x) * r for x in seg[k]), airspeed=v,
                       wind=(float(w[0]), float(w[1])))
