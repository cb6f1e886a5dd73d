"""Minimum-time paths in a steady wind: the time ``T`` with ``D(T) = V T`` and the path over ground.

In the frame of the air mass the path is a Dubins path at the airspeed to a goal that drifts with
``-wind``; :func:`wind_times` solves ``D(T) = V T`` (``D`` the air-frame Dubins length to the goal's
air position at ``T``; smallest root, bracketed on a grid and polished by the Illinois method) for
many queries, :func:`shortest_path_in_wind` for one, and the path over ground is the air path plus
``wind * t`` (trochoidal arcs). At zero wind ``D`` is constant and the calm path results.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ... import checks
from ...errors import KinematicsError
from ...geometry import Pose, Wind
from .path import MinTimePath, _wind, air_heading
from .words import WORDS, _check_radius, dubins_lengths, shortest_word

__all__ = ["wind_times", "shortest_path_in_wind"]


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
        T, s: the smallest root of ``D(T) = V T`` (NaN in, NaN out: a query with a NaN among its
        numbers gives NaN; only the scalars turn radius, airspeed and wind are checked).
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
    checks.place(start, Pose, "start"), checks.place(goal, Pose, "goal")
    checks.positive(airspeed, "airspeed", "m/s")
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
