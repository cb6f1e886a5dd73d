"""Exact exposure of polylines.

The exposure of a path to a threat is the line integral of its rate ``P / r**n`` over arc
length. Along a straight segment both integrals have closed forms. Writing ``h`` for the
distance of the threat from the segment's line and ``beta`` for the angle at the vehicle
between the track and the line of sight (``cot(beta) = u/h`` with ``u`` the along-track
coordinate measured from the closest point), ``ds = -h / sin(beta)**2 dbeta`` and

* n = 2: ``int ds / r**2 = (beta0 - beta1) / h``,
* n = 4: ``int ds / r**4 = (g(beta0) - g(beta1)) / h**3`` with ``g(b) = (2b - sin 2b) / 4``.

Both are evaluated in a form that stays accurate when ``h -> 0`` (near-radial segments), where
the naive antiderivatives cancel catastrophically: ``g`` uses its series for small angles and
angles are always taken on the side of the closest point that keeps them small.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .signature import Signature
from .signature_exposure import signature_cumulative_exposure, signature_path_exposure
from .threats import Threat, as_path as _as_path, threat_list as _threat_list

__all__ = ["segment_exposure", "chord_exposure", "segment_exposure_gradient", "path_exposure", "cumulative_exposure",
           "path_length", "arc_length"]

# Series of (y - sin y) / 4 in y = 2b, used below this angle (rad): truncation error < 1e-20 relative.
_SERIES_LIMIT = 0.25


def _g_small(b: np.ndarray) -> np.ndarray:
    """``(2b - sin 2b) / 4`` for angles in [0, pi/2], accurate to a few ulp also for tiny ``b``."""
    y = 2.0 * b
    y2 = y * y
    # y - sin y = y^3/3! - y^5/5! + y^7/7! - ...  (Horner form, 7 terms)
    series = y * y2 * (1 / 6 - y2 * (1 / 120 - y2 * (1 / 5040 - y2 * (1 / 362880 - y2 * (
        1 / 39916800 - y2 * (1 / 6227020800 - y2 / 1307674368000))))))
    direct = y - np.sin(y)
    return 0.25 * np.where(b < _SERIES_LIMIT, series, direct)


def _through_threat(u0: np.ndarray, u1: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Segments on the line through the threat (``h`` within round-off) that cross it."""
    return (u0 < 0.0) & (u1 > 0.0) & (h <= 1e-12 * np.maximum(np.abs(u0), np.abs(u1)))


def segment_exposure(start: ArrayLike, end: ArrayLike, threat: Threat) -> np.ndarray:
    """Exact exposure of straight segments to one threat.

    Parameters
    ----------
    start, end : array_like, shape (..., 2)
        Segment end points, east/north m.
    threat : Threat
        The sensor (its exponent selects the integral).

    Returns
    -------
    numpy.ndarray, shape (...)
        Exposure of each segment (m**-3 for a radar of power 1, m**-1 for a passive sensor);
        ``inf`` for a segment through the threat.
    """
    a = np.asarray(start, dtype=float) - threat.position
    b = np.asarray(end, dtype=float) - threat.position
    d = b - a
    length = np.hypot(d[..., 0], d[..., 1])
    safe_length = np.where(length > 0.0, length, 1.0)
    t = d / safe_length[..., None]
    u0 = np.sum(a * t, axis=-1)  # along-track coordinates of the end points
    u1 = u0 + length
    h = np.abs(a[..., 0] * t[..., 1] - a[..., 1] * t[..., 0])  # distance of the line from the threat
    if threat.exponent not in (2, 4):  # pragma: no cover - threats are defined with exponents 2 and 4 only
        raise ValueError(f"no closed-form segment exposure for exponent {threat.exponent}")
    exposure = _line_integral(u0, u1, h, threat.exponent)
    # A segment on the line through the threat (h within round-off) that crosses it is infinite;
    # _line_integral's radial limit would give the finite |u0**(1-n) - u1**(1-n)| there. (One that
    # starts or ends on the threat is already infinite by that limit: u = 0 at an end.)
    exposure = np.where(_through_threat(u0, u1, h) & (length > 0.0), np.inf, exposure)
    return threat.power * np.where(length > 0.0, exposure, 0.0)


def chord_exposure(start_east: float, start_north: float, end_east: float, end_north: float,
                   threats: Sequence[Threat]) -> float:
    """Exact exposure of one straight segment to the sum of ``threats``: :func:`segment_exposure`
    for a single chord, in scalar Python arithmetic.

    The same closed form, the same branches and the same order of operations as
    :func:`segment_exposure` (and :func:`_line_integral`); only the elementary functions are the
    ``math`` module's instead of NumPy's, so the two agree to a few ulp (tests: 1e-12 relative).
    A guidance tick's chord costs about 1 us a threat here against about 25 us through NumPy's
    array machinery (:mod:`rosefly.sim.gym` integrates one chord a step).

    Parameters
    ----------
    start_east, start_north, end_east, end_north : float
        The segment's end points, m.
    threats : sequence of Threat
        Their rates are summed (exponents 2 and 4).

    Returns
    -------
    float
        Exposure of the segment (m**-3 for radars of power 1, m**-1 for passive sensors); ``inf``
        for a segment through a threat, 0 for a segment of zero length.
    """
    try:
        return _chord_sum(start_east, start_north, end_east, end_north, threats)
    except (OverflowError, ZeroDivisionError):
        # within ~1e-103 m of a threat Python's float ** and / raise where NumPy gives inf: the
        # exposure is as unbounded as segment_exposure says
        return math.inf


def _chord_sum(start_east: float, start_north: float, end_east: float, end_north: float,
               threats: Sequence[Threat]) -> float:
    """:func:`chord_exposure`'s arithmetic (which turns its overflows into ``inf``)."""
    dx, dy = end_east - start_east, end_north - start_north
    length = math.hypot(dx, dy)
    if not length > 0.0:
        return 0.0
    tx, ty = dx / length, dy / length
    total = 0.0
    for threat in threats:
        m = threat.exponent
        if m != 2 and m != 4:
            raise ValueError(f"no closed-form segment exposure for exponent {m} ({type(threat).__name__})")
        ax, ay = start_east - threat.east, start_north - threat.north
        u0 = ax * tx + ay * ty  # along-track coordinates of the end points
        u1 = u0 + length
        h = abs(ax * ty - ay * tx)  # distance of the line from the threat
        far = max(abs(u0), abs(u1))
        if h > 1e-12 * far:
            # u = h cot(beta): h**(1-m) times the integral of sin(beta)**(m-2), on the closest point's near side
            g0, g1 = _sin_power_scalar(math.atan2(h, abs(u0)), m), _sin_power_scalar(math.atan2(h, abs(u1)), m)
            if u0 < 0.0 and u1 > 0.0:
                angular = 2.0 * (_HALF_4 if m == 4 else _HALF_2) - g0 - g1
            else:
                angular = (1.0 if u1 > 0.0 else -1.0) * (g0 - g1)
            exposure = angular / h ** (m - 1)
        elif (u0 < 0.0 and u1 > 0.0) or u0 == 0.0 or u1 == 0.0:
            return math.inf  # through the threat, or from or to it (the radial integral diverges)
        else:  # the radial limit h -> 0
            exposure = abs(abs(u0) ** (1 - m) - abs(u1) ** (1 - m)) / (m - 1)
        total += threat.power * exposure
    return total


def _sin_power_scalar(b: float, m: int) -> float:
    """:func:`_sin_power_integral` of one angle (rad, in [0, pi/2]) for m in {2, 4}, in ``math``."""
    if m == 2:
        return b
    y = 2.0 * b
    if b < _SERIES_LIMIT:  # _g_small's series, the same Horner form
        y2 = y * y
        return 0.25 * (y * y2 * (1 / 6 - y2 * (1 / 120 - y2 * (1 / 5040 - y2 * (1 / 362880 - y2 * (
            1 / 39916800 - y2 * (1 / 6227020800 - y2 / 1307674368000)))))))
    return 0.25 * (y - math.sin(y))


# Series of int_0^b sin^4 = (1/8) sum_{k>=2} (-1)^k (16^k - 4^(k+1)) b^(2k+1) / ((2k+1) (2k)!), k = 2..10:
# below _SERIES_LIMIT the omitted terms are < 1e-17 relative.
_SIN4_SERIES = tuple((-1) ** k * (16**k - 4 ** (k + 1)) / (8 * (2 * k + 1) * math.factorial(2 * k))
                     for k in range(2, 11))


def _sin_power_integral(b: np.ndarray, m: int) -> np.ndarray:
    """``int_0^b sin(beta)**(m-2) dbeta`` for b in [0, pi/2] and m in {2, 4, 6}, accurate for tiny b."""
    if m == 2:
        return b
    if m == 4:
        return _g_small(b)
    b2 = b * b
    series = np.zeros_like(b)
    for c in reversed(_SIN4_SERIES):
        series = series * b2 + c
    series = series * b**5
    direct = 3.0 * b / 8.0 - np.sin(2.0 * b) / 4.0 + np.sin(4.0 * b) / 32.0
    return np.where(b < _SERIES_LIMIT, series, direct)


# int_0^{pi/2} sin(beta)**(m-2) dbeta for m = 2, 4, as _line_integral takes it (chord_exposure's)
_HALF_2 = float(_sin_power_integral(np.array(np.pi / 2), 2))
_HALF_4 = float(_sin_power_integral(np.array(np.pi / 2), 4))


def _line_integral(u0: np.ndarray, u1: np.ndarray, h: np.ndarray, m: int) -> np.ndarray:
    """``int_{u0}^{u1} du / (u**2 + h**2)**(m/2)`` for u0 <= u1, h >= 0, m in {2, 4, 6}.

    With ``u = h cot(beta)`` the integral is ``h**(1-m) int sin(beta)**(m-2) dbeta``; angles are
    taken on the near side of the closest point (as in :func:`segment_exposure`), and the
    ``h -> 0`` limit is the radial integral ``int du / |u|**m``.
    """
    b0 = np.arctan2(h, np.abs(u0))
    b1 = np.arctan2(h, np.abs(u1))
    spans_closest = (u0 < 0.0) & (u1 > 0.0)
    same_sign = np.where(u1 > 0.0, 1.0, -1.0)
    g0, g1 = _sin_power_integral(b0, m), _sin_power_integral(b1, m)
    half = float(_sin_power_integral(np.array(np.pi / 2), m))
    angular = np.where(spans_closest, 2.0 * half - g0 - g1, same_sign * (g0 - g1))
    far = np.maximum(np.abs(u0), np.abs(u1))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        radial = np.abs(np.abs(u0) ** (1 - m) - np.abs(u1) ** (1 - m)) / (m - 1)
        return np.where(h > 1e-12 * far, angular / h ** (m - 1), radial)


def segment_exposure_gradient(start: ArrayLike, end: ArrayLike,
                              threat: Threat) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact exposure of straight segments and its gradient with respect to both end points.

    Parameters
    ----------
    start, end : array_like, shape (..., 2)
        Segment end points, east/north m.
    threat : Threat
        The sensor (its exponent ``n`` selects the integrals).

    Returns
    -------
    value : numpy.ndarray, shape (...)
        Exposure of each segment, as :func:`segment_exposure`.
    d_start, d_end : numpy.ndarray, shape (..., 2)
        Partial derivatives of the exposure with respect to the start and the end point
        (exposure per m). Zero for zero-length segments (where the exposure is not
        differentiable); not finite for segments through the threat.

    Notes
    -----
    With ``p(t) = a + t (b - a)`` relative to the threat, ``l = |b - a|``, the track direction
    ``tau``, the left normal ``nu`` and ``p = u tau + h' nu``, differentiating
    ``E = P int_0^1 l / |p|**n dt`` under the integral gives

    ``dE/db = P/l [tau I_n - n (tau (A2 - u0 A1) + h' nu (A1 - u0 A0))]``,
    ``dE/da = P/l [-tau I_n - n (tau (u1 A1 - A2) + h' nu (u1 A0 - A1))]``,

    with ``I_m = int du / r**m`` over the segment, ``A0 = I_{n+2}``,
    ``A1 = (r0**-n - r1**-n) / n`` and ``A2 = I_n - h**2 A0``.
    """
    a = np.asarray(start, dtype=float) - threat.position
    b = np.asarray(end, dtype=float) - threat.position
    a, b = np.broadcast_arrays(a, b)
    d = b - a
    length = np.hypot(d[..., 0], d[..., 1])
    has_length = length > 0.0
    safe_length = np.where(has_length, length, 1.0)
    tau = d / safe_length[..., None]
    nu = np.stack([-tau[..., 1], tau[..., 0]], axis=-1)
    u0 = np.sum(a * tau, axis=-1)
    u1 = u0 + length
    h_signed = np.sum(a * nu, axis=-1)
    h = np.abs(h_signed)
    n = threat.exponent
    i_n = _line_integral(u0, u1, h, n)
    a0 = _line_integral(u0, u1, h, n + 2)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r0_n = np.sum(a * a, axis=-1) ** (-n / 2)
        r1_n = np.sum(b * b, axis=-1) ** (-n / 2)
        a1 = (r0_n - r1_n) / n
        a2 = i_n - h * h * a0
        scale = threat.power / safe_length
        d_end = scale[..., None] * (tau * (i_n - n * (a2 - u0 * a1))[..., None]
                                    - nu * (n * h_signed * (a1 - u0 * a0))[..., None])
        d_start = scale[..., None] * (-tau * (i_n + n * (u1 * a1 - a2))[..., None]
                                      - nu * (n * h_signed * (u1 * a0 - a1))[..., None])
    # the value as segment_exposure computes it (the same u0, u1, h and I_n, bit for bit), without
    # integrating I_n a second time
    value = threat.power * np.where(has_length, np.where(_through_threat(u0, u1, h), np.inf, i_n), 0.0)
    d_start = np.where(has_length[..., None], d_start, 0.0)
    d_end = np.where(has_length[..., None], d_end, 0.0)
    return value, d_start, d_end


def segment_exposures(path: ArrayLike, threats: Threat | Iterable[Threat]) -> np.ndarray:
    """Exposure of each segment of a polyline to the sum of the threats, shape (N-1,)."""
    p = _as_path(path)
    return sum(segment_exposure(p[:-1], p[1:], threat) for threat in _threat_list(threats))


def path_exposure(path: ArrayLike, threats: Threat | Iterable[Threat], signature: Signature | None = None,
                  altitude: float | None = None) -> float:
    """Exposure of a polyline to one or several threats: exact (isotropic, planar), or signature-weighted.

    Parameters
    ----------
    path : array_like, shape (N, 2)
        East/north vertices, m.
    threats : Threat or iterable of Threat
        The rates of all threats are summed.
    signature : Signature, optional
        None (default): the isotropic planar exposure of Hebert's Eq. 3.1 / 4.1, in closed form per
        segment. Given: the signature-weighted exposure ``integral sigma(aspect) P / r**4 ds`` at slant
        range, level unbanked flight with the heading along each segment, by Gauss-Legendre quadrature
        (:func:`rosefly.guidance.signature_exposure.signature_path_exposure`; passive sensors are not
        weighted by ``sigma``).
    altitude : float, optional
        Flight height, m, in the frame of the threats' ``up``: required with ``signature``, and only
        with it.

    Returns
    -------
    float
        Integral of the summed exposure rate over arc length (m**-3 for radars of power 1; m**-1
        with a signature in m^2).
    """
    if signature is not None or altitude is not None:
        return signature_path_exposure(path, threats, *_weighting(signature, altitude))
    return float(np.sum(segment_exposures(path, threats)))


def _weighting(signature: Signature | None, altitude: float | None) -> tuple[Signature, float]:
    if signature is None or altitude is None:
        raise ValueError("signature-weighted exposure needs both signature and altitude (m); the isotropic planar "
                         f"exposure neither (got signature={signature!r}, altitude={altitude!r})")
    return signature, altitude


def cumulative_exposure(path: ArrayLike, threats: Threat | Iterable[Threat], signature: Signature | None = None,
                        altitude: float | None = None) -> np.ndarray:
    """Exposure accumulated from the first vertex to each vertex, shape (N,), starting at 0.

    ``signature`` and ``altitude`` as for :func:`path_exposure`.
    """
    if signature is not None or altitude is not None:
        return signature_cumulative_exposure(path, threats, *_weighting(signature, altitude))
    return np.concatenate([[0.0], np.cumsum(segment_exposures(path, threats))])


def arc_length(path: ArrayLike) -> np.ndarray:
    """Arc length from the first vertex to each vertex, m, shape (N,), starting at 0."""
    p = _as_path(path)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])


def path_length(path: ArrayLike) -> float:
    """Length of a polyline, m."""
    return float(arc_length(path)[-1])
