"""Minimum-time paths to a point with free final course, or onto a look circle entered orthogonally (Secs. 7.4-7.5).

To a point: turn then dash (Prop. 7.4.1) when the point is outside the turn circle on its side,
else a swerve (Theorem 7.4.1). To a target circle of radius ``nu`` (the look range), heading at its
centre: turn then dash (Type 1, Prop. 7.5.1) outside the critical circle of radius
``sqrt(nu**2 + R**2)`` about the turn centre, else a swerve and a turn into it (Type 2, Theorem
7.5.1); the point is ``nu = 0``. Both are solved over the candidate words ``LS``, ``RS``, ``LR``,
``RL`` (:data:`~.words.POINT_WORDS`), the shortest feasible one chosen.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ... import checks
from ...errors import KinematicsError
from ...geometry import Point, Pose
from .path import MinTimePath
from .words import POINT_WORDS, _check_radius, _mod, _theta, shortest_word

__all__ = ["point_lengths", "shortest_path_to_point", "shortest_path_to_circle", "critical_circle_type"]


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
        Length of each candidate of :data:`POINT_WORDS`, m (NaN where it does not exist; NaN in,
        NaN out: a query with a NaN among its numbers gives NaN, nothing but the turn radius is checked).
    segments : numpy.ndarray, shape (..., 6, 3)
        Each candidate's (first arc, second arc or dash) in m, and a zero third entry.

    Notes
    -----
    ``CS``: from the first turn circle ``C1`` (at ``R`` to the side) the tangent to the target has
    length ``l = sqrt(|P - C1|**2 - R**2)``; it exists when ``l >= nu`` and the dash is ``l - nu``.
    ``CC``: the second circle's centre ``C2`` lies at ``2R`` from ``C1`` (the circles touch) and at
    ``nu' = sqrt(nu**2 + R**2)`` from the target, so that the turn on it ends heading at the target
    at range ``nu`` (the construction of Fig. 7.9 and Fig. 7.21); two intersections each.

    Type 2 length (Eq. 7.15). In Hebert's frame (left turn circle about the origin, start at (R, 0) heading
    north, ``Pf = d (cos phi, sin phi)``), with the solution triangle's angles ``beta`` (between ``d`` and
    ``2R``) and ``alpha`` (between ``2R`` and ``nu'``), the swerve turns ``phi + beta`` left then
    ``2 pi - alpha - Arctan(nu/R)`` right: ``l/R = beta + phi + 2 pi - alpha - Arctan(nu/R)``. The
    transcript prints the first line of Eq. 7.15 garbled (``beta + phi + 2 pi [alpha + Arctan(nu/R)]``)
    and heads the formula of ``alpha`` "beta"; its second line is right. This construction does not use the
    equation; tests/test_swerve_length.py checks it against both Type 2 formulas and an integration of the arcs.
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
    checks.place(start, Pose, "start"), checks.place(target, Point, "target")
    checks.non_negative(look_range, "look_range", "m")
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
    checks.place(start, Pose, "start"), checks.place(target, Point, "target")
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
    checks.place(start, Pose, "start"), checks.place(target, Point, "target")
    return _point_path((start.east, start.north), start.course, (target.east, target.north), turn_radius,
                       checks.non_negative(look_range, "look_range", "m"), "circle")
