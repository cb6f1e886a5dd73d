"""Radar exposure maximisation (Hebert App. B): the extremals of Eq. B.5 with the other sign of the multiplier.

One radar of unit power at the origin, ``A`` and ``B`` at unit range ``theta_f`` apart (Eq. B.2-B.3,
``Ro = Rf = 1``). With the length constraint of Eq. B.4 adjoined by a multiplier ``lambda``, the
augmented functional is Eq. B.5, ``J_A = integral sqrt(R^2 + R'^2) (1/R^4 - lambda) dtheta``. Its
integrand does not depend on ``theta``, so an extremal has the first integral
``(R^-4 - lambda) R^2 / sqrt(R^2 + R'^2) = K`` and, symmetric about ``theta_f / 2``, a turning range
``Rm`` where ``R' = 0``: ``K = (Rm^-4 - lambda) Rm`` and ``R' = R sqrt((h(R) / K)^2 - 1)`` with
``h(R) = R^-3 - lambda R``. Then, for an extremal that bows towards the radar (``Rm < 1``),

``theta_f / 2 = integral_Rm^1 dR / (R sqrt((h/K)^2 - 1))``,
``l = 2 integral_Rm^1 dR sqrt(1 + 1 / ((h/K)^2 - 1))``,
``J = 2 integral_Rm^1 dR sqrt(1 + 1 / ((h/K)^2 - 1)) / R^4``,

evaluated by quadrature after ``R = Rm + (1 - Rm) sin^2 u`` (which removes the inverse square root at
``Rm``); :func:`exposure_extremals` finds every ``Rm`` that meets ``theta_f``. Legendre's necessary
condition for a maximum (App. B) is ``F_R'R' = R^2 (R^-4 - lambda) / (R^2 + R'^2)^(3/2) <= 0``, i.e.
``R >= lambda^(-1/4)`` along the path: only ``lambda > 0`` can give a maximiser. With ``lambda < 0`` the
same equations give the exposure *minimiser* with a length price ``-lambda`` (Fig. 6.x's length weight),
which bows away from the radar relative to the chord.

Transcript check (issue 25 item 4). App. B says Fig. B.2 (``theta_f = 45 deg``, ``lambda = -8.9``) has a
length of about 0.8418. A careful numerical check (tests/test_exposure_max.py: this quadrature, an
independent ODE shooting of the Euler-Lagrange equation and a fine direct optimisation) does not
reproduce it, with either sign:

* ``lambda = -8.9`` (Eq. B.5 as printed): one extremal, the *minimiser* of ``integral (R^-4 + 8.9) ds``,
  ``Rm = 0.95878``, length 0.76955 (the chord is 0.76537); Legendre's condition for a maximum fails on it;
* ``lambda = +8.9``: two extremals, the near branch ``Rm = 0.83974``, length 0.78795 (a local maximum: a
  direct maximisation converges to it) and the far branch ``Rm = 0.72489``, length 0.87807 (a direct
  maximisation started near it leaves it);
* the branches merge at ``lambda_c = 8.0931`` (length 0.8200); below it no extremal meets 45 deg, which
  is App. B's "range lambda_c > lambda > 0 where a local maximizing solution does not exist";
* the length 0.8418 lies on the far branch, at ``lambda = 8.2420``.

So the printed value is most likely the far branch near the fold, with the sign of Eq. B.5's multiplier
reversed; we trust the check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

__all__ = ["ExposureExtremal", "exposure_extremals", "FIG_B2_LENGTH", "FIG_B2_THETA_F"]

FIG_B2_THETA_F = math.radians(45.0)
"""Fig. B.2's goal angle, rad."""

FIG_B2_LENGTH = 0.8418
"""Fig. B.2's path length as printed (units of ``Ro``)."""

_SCAN = 400


@dataclass(frozen=True)
class ExposureExtremal:
    """One extremal of Eq. B.5 from ``A = (1, 0)`` to ``B`` at unit range and ``theta_f`` (units of ``Ro``).

    Attributes
    ----------
    multiplier : float
        ``lambda`` of Eq. B.5 (exposure per unit length).
    r_min : float
        The turning range ``Rm`` (at ``theta_f / 2``).
    length : float
        Path length ``l`` (Eq. B.4).
    exposure : float
        ``J`` of Eq. B.1.
    legendre_max : bool
        Whether Legendre's condition for a maximum holds along it (``R >= lambda^(-1/4)``).
    path : numpy.ndarray, shape (N, 2)
        East/north points from ``A`` to ``B``.
    """

    multiplier: float
    r_min: float
    length: float
    exposure: float
    legendre_max: bool
    path: np.ndarray


def _integrals(r_min: float, lam: float, upper: float = math.pi / 2) -> tuple[float, float, float] | None:
    """Half angle, half length and half exposure of the extremal turning at ``r_min``; None if it has none."""
    k = (r_min**-4 - lam) * r_min

    def g(r: float) -> float:
        return ((r**-3 - lam * r) / k) ** 2 - 1.0

    def r_of(u: float) -> float:
        return r_min + (1.0 - r_min) * math.sin(u) ** 2

    def dr(u: float) -> float:
        return (1.0 - r_min) * math.sin(2.0 * u)

    us = np.linspace(1e-6, math.pi / 2, 64)
    if k == 0.0 or min(g(r_of(u)) for u in us) <= 0.0:
        return None
    # near u = 0, g ~ g'(Rm)(R - Rm) and dR / sqrt(g) stays finite: the substitution's purpose
    angle = quad(lambda u: dr(u) / (r_of(u) * math.sqrt(g(r_of(u)))) if u > 0 else 0.0, 0.0, upper, limit=200)[0]
    length = quad(lambda u: dr(u) * math.sqrt(1.0 + 1.0 / g(r_of(u))) if u > 0 else 0.0, 0.0, upper, limit=200)[0]
    exposure = quad(lambda u: dr(u) * math.sqrt(1.0 + 1.0 / g(r_of(u))) / r_of(u) ** 4 if u > 0 else 0.0,
                    0.0, upper, limit=200)[0]
    return angle, length, exposure


def _lowest_turning_range(lam: float) -> float:
    """Below this ``Rm`` no extremal turns (``|h|`` must grow from ``Rm`` to 1)."""
    if lam > 0.0:
        return lam ** -0.25 * (1.0 + 1e-9)
    if lam < -3.0:
        return (3.0 / -lam) ** 0.25 * (1.0 + 1e-9)
    raise ValueError(f"extremals bowing towards the radar need lambda > 0 or lambda < -3, got {lam!r}")


def exposure_extremals(theta_f: float, multiplier: float, *, samples: int = 200) -> tuple[ExposureExtremal, ...]:
    """Every extremal of Eq. B.5 that turns inside the unit circle and meets ``theta_f``, nearest the chord first.

    Parameters
    ----------
    theta_f : float
        Goal angle, rad, in (0, pi).
    multiplier : float
        ``lambda`` of Eq. B.5: > 0 for maximisers (App. B), < -3 for the length-priced minimiser.
    samples : int
        Points of each path.

    Returns
    -------
    tuple of ExposureExtremal
        By decreasing ``r_min`` (the branch nearest the chord first); empty when none meets ``theta_f``.
    """
    if not 0.0 < theta_f < math.pi:
        raise ValueError(f"theta_f must lie in (0, pi) rad, got {theta_f!r}")
    low = _lowest_turning_range(multiplier)
    rs = np.linspace(low, 1.0 - 1e-6, _SCAN)[::-1]
    angles = []
    for r in rs:
        got = _integrals(float(r), multiplier)
        angles.append(math.nan if got is None else 2.0 * got[0] - theta_f)
    found = []
    for i in range(len(rs) - 1):
        a, b = angles[i], angles[i + 1]
        if math.isfinite(a) and math.isfinite(b) and a * b < 0.0:
            r_min = brentq(lambda r: 2.0 * _integrals(r, multiplier)[0] - theta_f, rs[i + 1], rs[i], xtol=1e-15)
            found.append(_extremal(r_min, multiplier, theta_f, samples))
    return tuple(found)


def _extremal(r_min: float, lam: float, theta_f: float, samples: int) -> ExposureExtremal:
    _, half_length, half_exposure = _integrals(r_min, lam)
    us = np.linspace(0.0, math.pi / 2, samples // 2 + 1)
    half = np.array([_integrals(r_min, lam, float(u))[0] if u > 0 else 0.0 for u in us])
    radius = r_min + (1.0 - r_min) * np.sin(us) ** 2
    theta = np.concatenate([theta_f / 2 - half[::-1], theta_f / 2 + half[1:]])
    r = np.concatenate([radius[::-1], radius[1:]])
    path = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    legendre = bool(lam > 0.0 and r_min >= lam**-0.25)
    return ExposureExtremal(multiplier=lam, r_min=float(r_min), length=2.0 * half_length,
                            exposure=2.0 * half_exposure, legendre_max=legendre, path=path)
