"""The Dubins words: lengths of the six shortest-path words to a pose, vectorised and scalar.

``L``/``R`` is an arc of the turn radius turning left/right, ``S`` a straight segment; the shortest
path to a pose (position and course) is the shortest of ``LSL``, ``RSR``, ``LSR``, ``RSL``, ``RLR``,
``LRL``. :func:`dubins_lengths` evaluates them for many queries at once with NumPy,
:func:`dubins_length_scalar` for one. Also the angle conventions the other min_time modules share:
courses clockwise from north outside, angles counter-clockwise from east inside (:func:`_theta`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ... import checks
from ...geometry import Pose

__all__ = ["WORDS", "POINT_WORDS", "dubins_lengths", "shortest_word", "dubins_length_scalar"]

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
    return checks.positive(turn_radius, "turn_radius", "m")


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
        Length of each word of :data:`WORDS`, m; NaN where the word does not exist, and in every
        column of a query with a NaN among its numbers (NaN in, NaN out, as NumPy; nothing is checked
        but the turn radius: the scalar entry points check their arguments).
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
    checks.place(start, Pose, "start"), checks.place(goal, Pose, "goal")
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
