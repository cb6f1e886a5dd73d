"""Closed-form minimum-exposure paths around one threat (Hebert chapters III and IV).

The threat sits at the origin, the start at polar ``(r0, 0)`` and the goal at ``(rf, theta_f)``.
For a rate ``1 / r**n`` write ``k = n - 1`` (3 for a radar, 1 for a passive sensor). The map
``w = z**-k`` of the complex plane turns the exposure into arc length,
``|dw| = k |dz| / |z|**(k+1)``, so the optimum is the straight segment from ``w0 = r0**-k`` to
``wf = rf**-k * exp(-i k theta_f)`` mapped back, provided the segment does not pass through
``w = 0`` (infinite range), i.e. ``k * theta_f < pi``. Mapped back, the line is

* radar (k = 3): ``R(theta) = r0 * cbrt(sin(3 theta + phi) / sin(phi))`` (Theorem 3.3.1, Eq. 3.4),
* passive (k = 1): ``R(theta) = r0 * sin(theta + phi) / sin(phi)``, the circle through threat,
  start and goal (Theorem 4.2.1, Eq. 4.4 rewritten),

with ``phi = atan2(r0**k sin(k theta_f), rf**k - r0**k cos(k theta_f))`` (Eq. 3.5 with the branch
taken by atan2) the departure angle from the outward radial, the heading from the radial
``k theta + phi`` (Eq. 3.28) and the cost ``|w0 - wf| / k``, which equals Eq. 3.7/3.42 and
Eq. 4.18.

Checked against quadrature (tests/test_closed_form.py), two printed results of chapter IV are
wrong: Eq. 4.20 gives the symmetric passive cost as ``2 tan(theta_f/2) / Ro``, but Eq. 4.18
gives (and quadrature confirms) ``2 sin(theta_f/2) / Ro``; and the passive length grows without
bound as ``theta_f -> pi``, not ``pi/3`` as the text after Eq. 4.20 says. Eq. 4.21 (the
maximum range, the circle's diameter) holds only when the arc passes its peak
(``phi < pi/2 < theta_f + phi``); otherwise the maximum is the larger end range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import quad
from scipy.special import ellipk, ellipkinc

from .errors import NoOptimalPathError

__all__ = ["SingleThreatSolution", "single_threat", "solve_departure_angle", "go_around_cost"]

# Legendre form of int_0^Y dt / sqrt(1 - t^6) = F(psi, k) / (2 * 3**(1/4)) (Sec. 3.8, from [10]);
# the parameter of scipy's ellipkinc is m = k^2 = (2 - sqrt 3) / 4 (Eq. 3.61, checked by quadrature
# in tests: the "k = (2 - sqrt 3)/4" printed in Remark 3.8.2 is the square, not the modulus).
_ELLIPTIC_M = (2.0 - math.sqrt(3.0)) / 4.0
_ELLIPTIC_SCALE = 1.0 / (2.0 * 3.0**0.25)
_SQRT3 = math.sqrt(3.0)


def _k_of(exponent: int) -> int:
    if exponent not in (2, 4):
        raise ValueError(f"exponent must be 4 (radar) or 2 (passive sensor), got {exponent!r}")
    return exponent - 1


def solve_departure_angle(r0: float, rf: float, theta_f: float, k: int) -> float:
    """Departure angle from the outward radial, rad (Eq. 3.5 for k = 3, Thm 4.2.1 for k = 1).

    Scalar and allocation-free: it is the core of the optimal feedback law.
    """
    a = r0**k
    return math.atan2(a * math.sin(k * theta_f), rf**k - a * math.cos(k * theta_f))


def go_around_cost(r0: float, rf: float, exponent: int = 4) -> float:
    """Infimum cost when no optimum exists: out to infinite range and back (Eq. 3.45).

    ``(r0**-k + rf**-k) / k``, the limit of the optimal cost as ``k * theta_f -> pi``.
    """
    k = _k_of(exponent)
    return (r0**-k + rf**-k) / k


# Below this k*theta_f (rad) the radar length comes from quadrature along the w segment.
_SMALL_ANGLE = 1e-3


def _length_by_quadrature(r0: float, rf: float, theta_f: float, k: int) -> float:
    """Length of the image of the segment w0 -> wf, m: int |dz| = (|d|/k) int_0^1 |w(t)|**(-(k+1)/k) dt.

    Smooth on [0, 1] (the segment stays away from w = 0), so adaptive quadrature is exact to
    round-off; used where the closed forms lose digits. Where ``|d|`` is large (a goal far nearer
    the threat than the start) the integrand falls by ``|d|**(-(k+1)/k)`` within ``t ~ 1/|d|``, and
    a plain adaptive rule missed that spike: at ``r0 = 1e4``, ``rf = 0.25`` m it returned a negative
    integral (a length of -0.25 m for 9999.75, with an IntegrationWarning; fuzzing, issue 30). The
    interval is therefore split at ``1/|d|, 10/|d|, ...``, one decade a piece, where ``|d| > 1e6`` (below
    it the plain rule was right, measured to 3e-16, and its values are kept bit for bit). A goal far
    beyond the start (``|wf| < 1e-6``) puts the spike at ``t = 1`` instead (rf = 1e6 m from r0 = 1e4 m
    gave -1e4 m): the path reversed is the optimum from the goal to the start, of the same length,
    and its spike is at ``t = 0``.
    """
    if (r0 / rf) ** k < 1e-6:
        return _length_by_quadrature(rf, r0, theta_f, k)
    wf = (r0 / rf) ** k * complex(math.cos(k * theta_f), -math.sin(k * theta_f))
    d = wf - 1.0
    size = abs(d)
    points = np.geomspace(1.0 / size, 1.0, int(math.ceil(math.log10(size))) + 1)[:-1] if size > 1e6 else None
    value, _ = quad(lambda t: abs(1.0 + t * d) ** (-(k + 1.0) / k), 0.0, 1.0, epsabs=0.0, epsrel=1e-13,
                    points=points, limit=50 + (0 if points is None else 2 * points.size))
    return r0 * size * value / k


def _psi(x: float) -> float:
    """Amplitude of the Legendre form for ``Y = cbrt(x)`` (Eqs. 3.62-3.63)."""
    y2 = x ** (2.0 / 3.0)
    return math.acos((1.0 - (1.0 + _SQRT3) * y2) / (1.0 + (_SQRT3 - 1.0) * y2))


def _radar_length_rising(r0: float, theta_f: float, phi: float) -> float:
    """Remark 3.8.2 (valid when rf >= r0, i.e. 0 <= phi <= pi/2), m."""
    end = 3.0 * theta_f + phi
    f1 = ellipkinc(_psi(math.sin(end)), _ELLIPTIC_M)
    f2 = ellipkinc(_psi(math.sin(phi)), _ELLIPTIC_M)
    bracket = (4.0 * ellipk(_ELLIPTIC_M) - f1 - f2) if end > math.pi / 2 else (f1 - f2)
    return float(r0 * _ELLIPTIC_SCALE * bracket / math.sin(phi) ** (1.0 / 3.0))


@dataclass(frozen=True)
class SingleThreatSolution:
    """Optimal path around one threat at the origin, in its polar frame.

    Attributes
    ----------
    r0, rf : float
        Start and goal range from the threat (any length unit, here called m).
    theta_f : float
        Polar angle from start to goal, rad, in [0, pi/k).
    exponent : int
        4 for a radar, 2 for a passive sensor.
    phi : float
        Departure angle measured from the outward radial, rad (in [0, pi]).
    arrival_angle : float
        Angle of the velocity from the outward radial at the goal, ``k theta_f + phi``, rad.
    cost : float
        Exposure of the optimal path for unit power, m**-(exponent-1).
    length : float
        Length of the optimal path, m.
    r_max : float
        Largest range from the threat along the path, m (Eq. 3.46 / 4.21).
    """

    r0: float
    rf: float
    theta_f: float
    exponent: int
    phi: float
    arrival_angle: float
    cost: float
    length: float
    r_max: float

    @property
    def k(self) -> int:
        """``exponent - 1``: the heading from the radial is ``k * theta + phi``."""
        return self.exponent - 1

    def radius(self, theta: ArrayLike) -> np.ndarray:
        """Range of the optimal path at polar angles ``theta`` (rad, in [0, theta_f]), m.

        Eq. 3.4 (radar) or Eq. 4.4 (passive). The radial segment (``theta_f = 0``) is not a
        function of ``theta``; use :meth:`polar_points` for it.
        """
        if self.theta_f == 0.0:
            raise ValueError("theta_f = 0: the optimum is the radial segment, which is not a function "
                             "of theta; use polar_points()")
        th = np.asarray(theta, dtype=float)
        if np.any(th < -1e-12) or np.any(th > self.theta_f + 1e-12):
            raise ValueError(f"theta must lie in [0, theta_f = {self.theta_f!r}] rad")
        # Eq. 3.4 / 4.4, evaluated where the ray arg(w) = -k theta meets the segment w0 -> wf
        # (t = sin(k theta) / Im(conj(d) u)): the same curve as r0 (sin(k theta + phi)/sin phi)**(1/k),
        # without its round-off when sin(phi) is tiny (start and goal nearly on one ray).
        k = self.k
        d = self._wf() - 1.0
        u = np.exp(-1j * k * th)
        t = np.sin(k * th) / np.imag(np.conj(d) * u)
        return self.r0 * np.abs(1.0 + t * d) ** (-1.0 / k)

    def _wf(self) -> complex:
        """The goal in the w plane, ``(r0/rf)**k exp(-i k theta_f)`` (the start is at w = 1)."""
        return (self.r0 / self.rf) ** self.k * complex(math.cos(self.k * self.theta_f), -math.sin(self.k * self.theta_f))

    def polar_points(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Points of the path at fractions ``t`` in [0, 1] of its cost.

        The path is the image of the straight segment ``w0 -> wf``; equal steps in ``t`` are
        equal steps of exposure.

        Returns
        -------
        r : numpy.ndarray
            Range, m.
        theta : numpy.ndarray
            Polar angle, rad, from 0 (start) to ``theta_f`` (goal).
        """
        t = np.asarray(t, dtype=float)
        k = self.k
        w = 1.0 + t * (self._wf() - 1.0)  # w scaled by r0**k: the start at 1
        r = self.r0 * np.abs(w) ** (-1.0 / k)
        theta = np.clip(-np.angle(w) / k, 0.0, self.theta_f)
        return r, theta


MIN_RANGE, MAX_RANGE = 1e-6, 1e8
"""m: the ranges the closed form takes (``(rf / r0) ** (k + 1)`` and its kin overflow a float beyond)."""


def single_threat(r0: float, rf: float, theta_f: float, exponent: int = 4) -> SingleThreatSolution:
    """Closed-form minimum-exposure path around one threat at the origin.

    Parameters
    ----------
    r0 : float
        Start range, m (> 0).
    rf : float
        Goal range, m (> 0).
    theta_f : float
        Polar angle between start and goal, rad, ``0 <= theta_f <= pi``.
    exponent : int
        4 for a radar (Theorem 3.3.1), 2 for a passive sensor (Theorem 4.2.1).

    Returns
    -------
    SingleThreatSolution

    Raises
    ------
    NoOptimalPathError
        When ``theta_f >= pi / (exponent - 1)`` (60 deg for a radar, 180 deg for a passive
        sensor): no minimiser exists, only the go-around infimum.
    ValueError
        For ranges outside [MIN_RANGE, MAX_RANGE] or an angle outside [0, pi].
    """
    k = _k_of(exponent)
    for name, value in (("r0", r0), ("rf", rf)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be a finite range > 0 m, got {value!r}")
        if not MIN_RANGE <= value <= MAX_RANGE:  # powers of the range ratio overflow beyond (found by fuzzing)
            raise ValueError(f"{name} must be a range in [{MIN_RANGE:g}, {MAX_RANGE:g}] m, got {value!r}")
    if not (math.isfinite(theta_f) and 0.0 <= theta_f <= math.pi):
        raise ValueError(f"theta_f must be an angle in [0, pi] rad, got {theta_f!r}")
    if k * theta_f >= math.pi:
        raise NoOptimalPathError(theta_f=theta_f, exponent=exponent,
                                 infimum_cost=go_around_cost(r0, rf, exponent))
    r0, rf, theta_f = float(r0), float(rf), float(theta_f)
    phi = solve_departure_angle(r0, rf, theta_f, k)
    arrival = k * theta_f + phi
    # cost = |w0 - wf| / k (equal to Eq. 3.7 / 3.42 and Eq. 4.18)
    rho = (r0 / rf) ** k
    # |1 - rho e^{-ik theta_f}| written without the cancellation of 1 + rho^2 - 2 rho cos at small angles
    cost = math.sqrt((1.0 - rho) ** 2 + 4.0 * rho * math.sin(0.5 * k * theta_f) ** 2) / (k * r0**k)
    chord = math.sqrt((rf - r0) ** 2 + 4.0 * r0 * rf * math.sin(0.5 * theta_f) ** 2)
    if theta_f == 0.0:
        length = abs(rf - r0)
    elif k == 1:  # arc of the circumcircle: its diameter chord / sin(theta_f) times theta_f (Eq. 4.14)
        length = chord * theta_f / math.sin(theta_f)
    elif 3.0 * theta_f < _SMALL_ANGLE:  # nearly radial: the elliptic form cancels, integrate |dz| instead
        length = _length_by_quadrature(r0, rf, theta_f, k)
    elif rf >= r0:
        length = _radar_length_rising(r0, theta_f, phi)
    else:  # Remark 3.8.2 assumes rf >= r0: fly it backwards, the length is the same
        length = _radar_length_rising(rf, theta_f, solve_departure_angle(rf, r0, theta_f, k))
    crosses_peak = theta_f > 0.0 and phi < math.pi / 2 < arrival
    r_max = r0 / math.sin(phi) ** (1.0 / k) if crosses_peak else max(r0, rf)  # Eq. 3.46 / 4.21
    return SingleThreatSolution(r0=r0, rf=rf, theta_f=theta_f, exponent=exponent, phi=phi,
                                arrival_angle=arrival, cost=cost, length=length, r_max=r_max)
