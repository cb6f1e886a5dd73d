"""Look angles for automatic target recognition (ATR): Hebert (2001), Secs. 7.2-7.3.

The target is a rectangle with sides ``a`` and ``b``. A snapshot taken from the aspect angle
``theta`` (the angle between the line of sight and the target's axis) classifies the target with a
probability proportional to the projection of its visible sides onto the line perpendicular to the
line of sight (Eq. 7.1)::

    rho(theta) = (a |cos theta| + b |sin theta|) / (a + b)

so side ``a`` is the one seen face-on when looking along the axis (``rho(0) = a / (a + b)``) and
side ``b`` the one seen broadside. The four lines of Eq. 7.1 are this expression quadrant by quadrant;
the transcript assumes ``a >= b`` but tabulates ``b / a >= 1``, and nothing here needs an order.

Snapshots are independent events (Eq. 7.5): after looks at ``theta_1 .. theta_n`` the target is
classified with probability ``1 - prod(1 - rho(theta_i))``.

Second look (Sec. 7.3). The first aspect ``theta`` is unknown, uniform on ``[0, pi/2]``; the second
look is taken ``Delta`` later in aspect. The transcript's cost (Eq. 7.7, without its 1/(pi/2))::

    J(Delta) = integral_0^{pi/2} [rho(theta) + rho(theta + Delta) - rho(theta) rho(theta + Delta)] dtheta

is integrated with the *first-quadrant* line of Eq. 7.1 also where ``theta + Delta > pi/2``
(``model="transcript"``); that gives the closed form below Eq. 7.7 and the optimum of Eq. 7.8. The
consistent model (``model="piecewise"``) uses Eq. 7.1 itself beyond ``pi/2``: there the first-quadrant
line undercounts side ``a`` (its ``a cos`` term turns negative) and so penalises large
separations; with the true ``|cos|`` the second look at ``theta + Delta`` past ``pi/2`` sees side
``a`` again, so the piecewise optimum is larger than Eq. 7.8's for ``b > a`` (b/a = 2: 46.47 deg
against 26.02 deg), 45 deg for a square (where Eq. 7.8 gives 0) and pi/2 for ``a > b``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from .. import checks

__all__ = ["rho", "max_probability_aspect", "classification_probability", "two_look_cost",
           "second_look_angle", "signed_second_look_angle", "feedback_second_look", "two_look_probability", "Model", "MODELS"]

Model = Literal["transcript", "piecewise"]
MODELS: tuple[str, ...] = ("transcript", "piecewise")

# Gauss-Legendre nodes on [-1, 1]: the integrands below are trigonometric polynomials of degree 2
# on each smooth piece, which 24 nodes integrate to rounding.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


def _sides(a: float, b: float) -> tuple[float, float]:
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b) and a > 0.0 and b > 0.0):
        raise ValueError(f"target sides a and b must be finite and > 0 m, got a={a!r}, b={b!r}")
    return a, b


def _model(model: str) -> str:
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(map(repr, MODELS))}, got {model!r}")
    return model


def rho(theta: ArrayLike, a: float, b: float) -> np.ndarray:
    """Single-look classification probability (Eq. 7.1, all four quadrants).

    Parameters
    ----------
    theta : array_like
        Aspect angle: line of sight relative to the target's axis, rad (any finite value; period pi).
        A NaN or infinite aspect is refused (ValueError), not passed through.
    a, b : float
        Target sides, m (any order): ``a`` seen face-on along the axis, ``b`` broadside.

    Returns
    -------
    numpy.ndarray
        Probability in ``[min(a, b) / (a + b), sqrt(a**2 + b**2) / (a + b)]``.
    """
    a, b = _sides(a, b)
    t = np.asarray(theta, float)
    if not np.all(np.isfinite(t)):
        raise ValueError(f"theta (aspect) must be finite rad, got {theta!r}")
    return (a * np.abs(np.cos(t)) + b * np.abs(np.sin(t))) / (a + b)


def _rho_first_quadrant(theta: np.ndarray, a: float, b: float) -> np.ndarray:
    # The first line of Eq. 7.1 used for every theta, as the transcript's Eq. 7.7 integral does.
    return (a * np.cos(theta) + b * np.sin(theta)) / (a + b)


def max_probability_aspect(a: float, b: float) -> float:
    """Aspect of the largest single-look probability in the first quadrant, ``atan(b / a)`` (Eq. 7.4), rad.

    The maximum ``sqrt(a**2 + b**2) / (a + b)`` repeats at ``pi - theta*``, ``-theta*`` and ``theta* - pi``.
    """
    a, b = _sides(a, b)
    return math.atan2(b, a)


def classification_probability(rhos: ArrayLike) -> float:
    """Probability that at least one of independent looks classifies the target (Eq. 7.5).

    Parameters
    ----------
    rhos : array_like
        Each look's probability, in [0, 1].
    """
    r = np.asarray(rhos, float).ravel()
    if np.any(~np.isfinite(r)) or np.any((r < 0.0) | (r > 1.0)):
        raise ValueError(f"look probabilities must lie in [0, 1], got {r.tolist()!r}")
    return float(1.0 - np.prod(1.0 - r))


def two_look_cost(delta: ArrayLike, a: float, b: float, *, model: Model = "transcript") -> np.ndarray:
    """The two-look cost J(Delta) of Eq. 7.7 (the integral, without the 1/(pi/2) average), rad.

    Parameters
    ----------
    delta : array_like
        Change of aspect between the looks, rad, in ``[0, pi/2]``.
    a, b : float
        Target sides, m.
    model : {"transcript", "piecewise"}
        ``"transcript"``: the closed form below Eq. 7.7 (first-quadrant rho beyond pi/2);
        ``"piecewise"``: Eq. 7.1 in every quadrant, integrated by Gauss-Legendre on the two smooth
        pieces ``[0, pi/2 - Delta]`` and ``[pi/2 - Delta, pi/2]``.

    Returns
    -------
    numpy.ndarray
        J; the average two-look probability is ``J / (pi / 2)``.
    """
    a, b = _sides(a, b)
    model = _model(model)
    d = np.asarray(delta, float)
    if np.any(~np.isfinite(d)) or np.any((d < 0.0) | (d > math.pi / 2 + 1e-12)):
        raise ValueError("delta must lie in [0, pi/2] rad")
    if model == "transcript":
        s = a + b
        # The second ("equivalently") form below Eq. 7.7.
        return ((4 * a * b - (a * a + b * b) * (math.pi - 4.0)) * np.cos(d)
                + 4 * s * (s - 0.5 * (a - b) * np.sin(d))) / (4 * s * s)
    out = np.empty(d.shape)
    for idx, dv in np.ndenumerate(d):
        total = 0.0
        for lo, hi in ((0.0, math.pi / 2 - dv), (math.pi / 2 - dv, math.pi / 2)):
            if hi <= lo:
                continue
            th = 0.5 * (hi - lo) * _GL_X + 0.5 * (hi + lo)
            r1, r2 = rho(th, a, b), rho(th + dv, a, b)
            total += 0.5 * (hi - lo) * float(np.dot(_GL_W, r1 + r2 - r1 * r2))
        out[idx] = total
    return out


def second_look_angle(a: float, b: float, *, model: Model = "transcript") -> float:
    """Optimal change of aspect for the second look when the first aspect is unknown (Sec. 7.3), rad.

    Parameters
    ----------
    a, b : float
        Target sides, m (any order).
    model : {"transcript", "piecewise"}
        ``"transcript"``: Eq. 7.8, ``atan(2 (a**2 - b**2) / ((a**2 + b**2)(pi - 4) - 4 a b))`` when
        ``b > a``, else 0 (J decreases from Delta = 0 on [0, pi/2] when ``a >= b``). ``"piecewise"``:
        the maximiser of the piecewise J on ``[0, pi/2]`` (bounded Brent on the smooth pieces).

    Returns
    -------
    float
        Delta*, in ``[0, pi/2]``.

    Notes
    -----
    Not symmetric in ``a`` and ``b`` (issue 25 item 8), and by the model, not by a slip: relabelling the
    sides is ``rho(theta; b, a) = rho(pi/2 - theta; a, b)``, and with the first aspect uniform on
    ``[0, pi/2]`` (Sec. 7.3) the substitution ``u = pi/2 - theta`` gives exactly
    ``J(Delta; b, a) = J(-Delta; a, b)``: relabelling reverses the sense of the change of aspect. Sec. 7.3
    allows only ``Delta >= 0``, so for ``a > b``, whose best change is negative, it returns the best
    non-negative one (0 for Eq. 7.8, pi/2 for the piecewise model). With the sign free
    (:func:`signed_second_look_angle`) ``Delta*(b, a) = -Delta*(a, b)``: the same magnitude, as the
    rotation argument expects; tests/test_second_look_symmetry.py checks both by brute force over the
    first aspect. The classification missions keep this function (their plans are unchanged).
    """
    a, b = _sides(a, b)
    if max(a, b) > 1e150:  # Delta* depends on b / a only: scale huge sides so that a**2 cannot overflow
        a, b = a / max(a, b), b / max(a, b)
    if _model(model) == "transcript":
        if b <= a:
            return 0.0
        # Eq. 7.8: numerator and denominator are both negative for b > a, so the angle is in (0, pi/2).
        return math.atan2(-2.0 * (a * a - b * b), -((a * a + b * b) * (math.pi - 4.0) - 4.0 * a * b))
    # The piecewise J is smooth but for a kink in its derivative; a coarse scan picks the basin
    # and Brent polishes it (the maximum lies well inside one scan interval).
    grid = np.linspace(0.0, math.pi / 2, 91)
    j = two_look_cost(grid, a, b, model="piecewise")
    k = int(np.argmax(j))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = minimize_scalar(lambda x: -float(two_look_cost(x, a, b, model="piecewise")), bounds=(lo, hi),
                          method="bounded", options={"xatol": 1e-12})
    best = float(res.x)
    for edge in (0.0, math.pi / 2):  # the maximum may sit on an end of the interval
        if float(two_look_cost(edge, a, b, model="piecewise")) > -float(res.fun):
            best = edge
    return best


def _signed_cost(delta: float, a: float, b: float) -> float:
    """J(Delta) of the piecewise model for a signed change of aspect, Delta in [-pi/2, pi/2] (first aspect
    uniform on [0, pi/2]); the second look's kink in [0, pi/2] is at pi/2 - Delta (Delta > 0) or -Delta."""
    kink = math.pi / 2 - delta if delta >= 0.0 else -delta
    total = 0.0
    for lo, hi in ((0.0, kink), (kink, math.pi / 2)):
        if hi <= lo:
            continue
        th = 0.5 * (hi - lo) * _GL_X + 0.5 * (hi + lo)
        r1, r2 = rho(th, a, b), rho(th + delta, a, b)
        total += 0.5 * (hi - lo) * float(np.dot(_GL_W, r1 + r2 - r1 * r2))
    return total


def signed_second_look_angle(a: float, b: float) -> float:
    """The best signed change of aspect for the second look, first aspect unknown (Sec. 7.3 with Delta's sign free).

    The maximiser over ``Delta`` in ``[-pi/2, pi/2]`` of the piecewise model's ``J(Delta)`` (Eq. 7.7 with
    Eq. 7.1 in every quadrant), by a scan and bounded Brent. Symmetric under relabelling the sides:
    ``signed_second_look_angle(b, a) == -signed_second_look_angle(a, b)`` (see :func:`second_look_angle`).

    Parameters
    ----------
    a, b : float
        Target sides, m.

    Returns
    -------
    float
        Delta*, rad, in ``[-pi/2, pi/2]``; equal to ``second_look_angle(a, b, model="piecewise")`` when
        that one is positive and below pi/2.
    """
    a, b = _sides(a, b)
    grid = np.linspace(-math.pi / 2, math.pi / 2, 181)
    j = np.array([_signed_cost(float(x), a, b) for x in grid])
    k = int(np.argmax(j))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = minimize_scalar(lambda x: -_signed_cost(float(x), a, b), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    return float(res.x) if -res.fun >= j[k] else float(grid[k])


def feedback_second_look(theta_first: float, a: float, b: float) -> float:
    """Change of aspect to the best second look when the first look's aspect is known (Sec. 7.3.1), rad.

    The second look is flown at an aspect of maximum probability (``+-atan(b/a)``,
    ``pi +- atan(b/a)``, Eq. 7.4); of those the nearest to ``theta_first`` is returned, as the
    signed change ``theta_second - theta_first`` in ``(-pi/2, pi/2]``.
    """
    a, b = _sides(a, b)
    first = checks.finite(theta_first, "theta_first (the first look's aspect)", "rad")
    t = max_probability_aspect(a, b)
    cands = np.array([t, -t, math.pi - t, t - math.pi])
    d = (cands - first + math.pi) % (2 * math.pi) - math.pi
    return float(d[np.argmin(np.abs(d))])


def two_look_probability(aspect_ratio: ArrayLike) -> np.ndarray:
    """Average probability after two looks with the feedback strategy (Sec. 7.3.1, Fig. 7.5).

    ``P(r) = 2/pi + (1 - 2/pi) sqrt(r**2 + 1) / (r + 1)`` with ``r = b / a``: the first look at a
    uniform unknown aspect averages ``2/pi`` and the second, at the best aspect, classifies with
    ``sqrt(r**2 + 1) / (r + 1)``.

    Parameters
    ----------
    aspect_ratio : array_like
        ``r = b / a`` > 0.
    """
    r = np.asarray(aspect_ratio, float)
    if np.any(~np.isfinite(r)) or np.any(r <= 0.0):
        raise ValueError("aspect_ratio must be finite and > 0")
    best = np.hypot(r, 1.0) / (r + 1.0)  # hypot: no overflow for a huge ratio
    return 2.0 / math.pi + (1.0 - 2.0 / math.pi) * best
