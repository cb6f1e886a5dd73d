"""The length-constrained passive-sensor optimum in closed form: elliptic integrals (Hebert Sec. 4.6).

A passive sensor (rate ``1 / r**2``) at the origin, the start at polar ``(r0, 0)``, the goal at
``(rf, theta_f)`` and the path length ``L`` given. The extremals of the augmented functional
(Eq. 4.36) ``J_A = int (r**-2 + lambda) ds`` keep the first integral (the Euler equation
``F - R' F_R' = C`` of Sec. 4.6; Bouguer's law of :mod:`.extremal`)

    (1 / r + lambda r) sin(a) = c,

``a`` the heading from the outward radial. With the log-polar arc length ``sigma = int ds / r``
and ``nu = sqrt(|lambda|)`` the index ``h = 1/r + lambda r`` is ``2 nu cosh(v)`` for
``lambda > 0`` (``v = ln(nu r)``) and ``2 nu sinh(w)`` for ``lambda < 0`` (``w = -ln(nu r) > 0``,
the Legendre condition ``r**-2 + lambda > 0``). Write ``kappa = c / (2 nu)`` and substitute
``s = sinh(v)`` (``lambda > 0``) or ``s = cosh(w)`` (``lambda < 0``). Then ``dsigma`` is elementary
(``ds / sqrt(s**2 + 1 - kappa**2)``, resp. ``ds / sqrt(s**2 - 1 - kappa**2)``) and, with
``phi = gd(sigma)`` (the Gudermannian, ``tan phi = sinh sigma``) measured from the turning point
(or from ``r = 1 / nu`` where the path crosses it), every quantity is a Legendre integral in ``phi``:

==========================  ==========================  =========================================
regime                      ``s(sigma)``                sweep ``theta(sigma)``, parameter ``m``
==========================  ==========================  =========================================
``lambda > 0, kappa < 1``   ``+-q sinh(sigma)``         ``kappa F(phi | m)``, ``m = kappa**2``
(crosses ``r = 1/nu``)      ``q = sqrt(1 - kappa**2)``
``lambda > 0, kappa > 1``   ``+-p cosh(sigma)``         ``F(phi | m)``, ``m = 1 / kappa**2``
(outside / inside it)       ``p = sqrt(kappa**2 - 1)``
``lambda < 0``              ``p cosh(sigma)``           ``F(phi | m)``, ``m = -1 / kappa**2``
                            ``p = sqrt(1 + kappa**2)``
==========================  ==========================  =========================================

and the length and the exposure follow from ``int cosh(v) dsigma`` (``lambda > 0``; it is
``tan(phi) Delta + F - E`` times ``1`` resp. ``kappa``, ``Delta = sqrt(1 - m sin(phi)**2)``) and
``int sinh(v) dsigma = q cosh(sigma)`` resp. ``p sinh(sigma)`` (elementary): ``L = int r dsigma
= (int cosh v + int sinh v) / nu``, ``J = int dsigma / r = nu (int cosh v - int sinh v)``; for
``lambda < 0`` the roles of the two integrals swap (``int sinh(w) dsigma = kappa (tan(phi) Delta
+ F - E)``, ``int cosh(w) dsigma = p sinh(sigma)``; ``L = (int cosh w - int sinh w) / nu``,
``J = nu (int cosh w + int sinh w)``). The range along the path is a Jacobi elliptic function of
the polar angle (inverting ``F``: ``phi = am``), Eq. 4.37's form. ``lambda = 0`` is Sec. 4.2's
circle through the sensor.

As Sec. 4.6 says, ``lambda`` (and here also ``c``) is found iteratively: for a fixed multiplier
the start heading and the span ``int ds / r`` are fixed by Newton's method on the two closed-form
end conditions (range and sweep at the goal), the family is followed in ``beta = atan(lambda
r0**2)`` from the circle, and Brent's method on the closed-form length fixes ``beta``. At
``theta_f = pi`` (no circle) a member is reached from the circle of a smaller sweep, continued in
the sweep at a fixed ``beta``.
:func:`passive_elliptic_extremal` is independent of the collocation of :mod:`.extremal`; the tests
compare the two to 1e-8.

Checked numerically (tests/test_passive_elliptic.py), the transcript's Sec. 4.6 is right up to
Eq. 4.37 but drops a factor: it writes ``(lambda / C)(theta + phi) = F(arcsin(R / a), a / b)``
where the integral is ``(1 / b) F(arcsin(R / a), a / b)``; its Eq. 4.37 ``R = a sn(b lambda
(theta + phi) / C, a / b)`` has the factor back and holds for the inner branch (``kappa > 1``,
``r`` below ``a``, ``a < b`` the roots ``a**2, b**2`` of Sec. 4.6; the transcript's labels put
the larger root first, which the reciprocal-modulus transformation ``k sn(u, k) = sn(k u, 1/k)``
makes the same function). The other two regimes (a path crossing ``r = 1 / sqrt(lambda)``, or
outside it, and ``lambda < 0``) are not in Sec. 4.6; the table above covers them.

The Legendre integrals are evaluated in Carlson's symmetric form (``scipy.special.elliprf``,
``elliprd``) from ``sin(phi) = tanh(sigma)``, ``cos(phi) = 1 / cosh(sigma)`` and ``1 - m
sin(phi)**2 = cos(phi)**2 + (1 - m) sin(phi)**2``: near the separatrix ``kappa = 1`` (where
``phi -> pi/2`` and ``m -> 1``) ``ellipkinc(phi, m)`` would lose digits to the rounding of
``phi``. Accuracy: lengths are differences of terms of size ``1 / (nu r0)``, so near ``lambda = 0``
their relative error grows like ``1e-16 / |lambda r0**2|`` (measured: 3e-14 at ``lambda r0**2 =
1.7e-4``, 7e-13 at 1.7e-5), and the multiplier, fixed by the length, follows: against the collocation
it agrees to 2e-10 (relative) at 1.7e-4 and 2e-7 at 1.7e-5, the cost to 1e-15 throughout. The tests'
geometries have ``|lambda r0**2|`` from 5.5e-4 to 7.2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq
from scipy.special import elliprd, elliprf, ellipj

from ...closed_form import single_threat
from ...errors import LengthBoundError, PlanningError

__all__ = ["PassiveEllipticSolution", "passive_elliptic_extremal", "passive_ray"]

# Newton on (start heading, span) for one multiplier: steps below this (rad, scaled span) stop it.
_NEWTON_TOL = 1e-15
_NEWTON_ITERATIONS = 40
# A member's end conditions (ln r, rad) must hold to this.
_RESIDUAL_TOL = 1e-13
# Central differences for Newton's Jacobian (the residuals are accurate to ~1e-15).
_FD_STEP = 1e-7
# Steps of beta = atan(lambda r0**2) along the family from the circle (beta = 0).
_BETA_STEP = 0.05
_BETA_MIN_STEP = 1e-7
# A length this close to the distance is the straight segment (lambda = inf), as in .extremal.
_STRAIGHT_REL = 1e-10


def _legendre(sin_phi: float, cos_phi: float, m: float, one_minus_m: float) -> tuple[float, float, float]:
    """Legendre ``F(phi | m)``, ``tan(phi) Delta + F - E`` and ``Delta = sqrt(1 - m sin(phi)**2)``.

    Carlson's form: ``F = s R_F(c**2, Delta**2, 1)``, ``F - E = (m / 3) s**3 R_D(c**2, Delta**2, 1)``
    (DLMF 19.25.5, 19.25.9), with ``Delta**2 = c**2 + (1 - m) s**2`` so that nothing cancels near
    ``m = 1, phi = pi/2``. Odd in ``phi`` (``sin_phi`` carries the sign).
    """
    c2 = cos_phi * cos_phi
    d2 = c2 + one_minus_m * sin_phi * sin_phi
    f = sin_phi * float(elliprf(c2, d2, 1.0))
    f_minus_e = m / 3.0 * sin_phi**3 * float(elliprd(c2, d2, 1.0))
    delta = math.sqrt(d2)
    tan_phi_delta = sin_phi / cos_phi * delta
    return f, tan_phi_delta + f_minus_e, delta


@dataclass(frozen=True)
class _Ray:
    """One extremal in units of ``r0`` (``r0 = 1``): its regime, constants and start ``sigma0``."""

    regime: str          # "circle", "crossing", "outer", "inner" or "negative"
    lam: float           # scaled multiplier lambda r0**2
    nu: float            # sqrt(|lam|)
    kappa: float         # c / (2 nu); for the circle the start heading
    sign: float          # orientation of s along sigma (+1 or -1)
    shape: float         # q (crossing) or p (the others)
    m: float
    one_minus_m: float
    sigma0: float

    def at(self, sigma: float) -> tuple[float, float, float, float]:
        """``ln r``, sweep antiderivative ``theta``, and the length and exposure antiderivatives."""
        if self.regime == "circle":
            a = 2.0 * math.atan(math.exp(sigma))         # heading from the radial: a = theta + phi
            sin_a0 = math.sin(self.kappa)
            return (math.log(math.sin(a) / sin_a0), a, a / sin_a0, -sin_a0 / math.tan(a))
        sh, ch = math.sinh(sigma), math.cosh(sigma)
        f, g, _ = _legendre(math.tanh(sigma), 1.0 / ch, self.m, self.one_minus_m)
        if self.regime == "crossing":
            s, theta, big, small = self.sign * self.shape * sh, self.kappa * f, g, self.sign * self.shape * ch
        elif self.regime == "negative":
            s, theta, big, small = self.shape * ch, f, self.kappa * g, self.shape * sh
        else:  # outer (sign +1) or inner (sign -1), kappa > 1
            s, theta, big, small = self.sign * self.shape * ch, f, self.kappa * g, self.sign * self.shape * sh
        if self.regime == "negative":
            # w = acosh(s) > 0, r = exp(-w) / nu; int cosh(w) = small, int sinh(w) = big
            log_r = -math.acosh(s) - math.log(self.nu)
            return log_r, theta, (small - big) / self.nu, self.nu * (small + big)
        log_r = math.asinh(s) - math.log(self.nu)
        return log_r, theta, (big + small) / self.nu, self.nu * (big - small)


def passive_ray(beta: float, heading: float) -> _Ray:
    """The extremal leaving ``(1, 0)`` at ``heading`` (rad from the outward radial, in (0, pi)).

    ``beta = atan(lambda r0**2)`` in (-pi/2, pi/2); units of ``r0``. Raises PlanningError when
    ``lambda r0**2 <= -1`` (the Legendre condition fails at the start) or the heading is not in (0, pi).
    """
    if not (0.0 < heading < math.pi):
        raise PlanningError(f"heading must lie in (0, pi) rad from the outward radial, got {heading!r}")
    if beta == 0.0:
        return _Ray("circle", 0.0, 0.0, heading, 1.0, 0.0, 0.0, 1.0, math.log(math.tan(heading / 2.0)))
    lam = math.tan(beta)
    nu = math.sqrt(abs(lam))
    outward = 1.0 if heading < math.pi / 2.0 else -1.0   # cos(a) > 0: the range grows
    sin_a = math.sin(heading)
    if lam > 0.0:
        v0 = math.log(nu)
        kappa = math.cosh(v0) * sin_a
        s0 = math.sinh(v0)
        if kappa < 1.0:
            q = math.sqrt((1.0 - kappa) * (1.0 + kappa))
            return _Ray("crossing", lam, nu, kappa, outward, q, kappa * kappa, q * q,
                        math.asinh(outward * s0 / q))
        p = math.sqrt((kappa - 1.0) * (kappa + 1.0))
        branch = 1.0 if s0 > 0.0 else -1.0
        # outer branch: sigma < 0 before the range minimum (inbound); inner: before the maximum
        sigma0 = branch * outward * math.acosh(max(abs(s0) / p, 1.0))
        return _Ray("outer" if branch > 0 else "inner", lam, nu, kappa, branch, p, 1.0 / kappa**2,
                    p * p / kappa**2, sigma0)
    if nu >= 1.0:
        raise PlanningError(f"lambda r0**2 = {lam:.6g} <= -1: the Legendre condition r**-2 + lambda > 0 "
                            "fails at the start")
    w0 = -math.log(nu)
    kappa = math.sinh(w0) * sin_a
    p = math.sqrt(1.0 + kappa * kappa)
    sigma0 = -outward * math.acosh(max(math.cosh(w0) / p, 1.0))  # sigma < 0 before the range maximum
    return _Ray("negative", lam, nu, kappa, 1.0, p, -1.0 / kappa**2, p * p / kappa**2, sigma0)


def _ends(beta: float, heading: float, span: float) -> tuple[float, float, float, float]:
    """``ln(r_end / r0)``, sweep, length and exposure (units of r0) of the ray over ``span``."""
    ray = passive_ray(beta, heading)
    a = ray.at(ray.sigma0)
    b = ray.at(ray.sigma0 + span)
    return b[0], b[1] - a[1], b[2] - a[2], b[3] - a[3]


def _member(beta: float, guess: tuple[float, float], uf: float, theta_f: float) -> tuple[float, float] | None:
    """(heading, span) of the extremal for ``beta`` that reaches ``(e**uf, theta_f)``; None if Newton fails."""
    x = np.array(guess, dtype=float)

    def residual(y: np.ndarray) -> np.ndarray:
        log_r, sweep, _, _ = _ends(beta, float(y[0]), float(y[1]))
        return np.array([log_r - uf, sweep - theta_f])

    for _ in range(_NEWTON_ITERATIONS):
        if not (0.0 < x[0] < math.pi and x[1] > 0.0):
            return None
        try:
            res = residual(x)
            jac = np.empty((2, 2))
            for j in range(2):
                h = _FD_STEP * max(1.0, abs(x[j]))
                e = np.zeros(2)
                e[j] = h
                jac[:, j] = (residual(x + e) - residual(x - e)) / (2.0 * h)
            step = np.linalg.solve(jac, -res)
        except (PlanningError, ValueError, OverflowError, np.linalg.LinAlgError):
            return None
        x = x + step
        if np.max(np.abs(step)) < _NEWTON_TOL * max(1.0, x[1]):
            break
    # Where the Jacobian is small the steps stall at rounding (~1e-15 / |J|) above the step
    # tolerance; the member is accepted on its residual.
    if not (0.0 < x[0] < math.pi and x[1] > 0.0):
        return None
    try:
        final = residual(x)
    except (PlanningError, ValueError, OverflowError):
        return None
    if np.max(np.abs(final)) > _RESIDUAL_TOL:
        return None
    return float(x[0]), float(x[1])


@dataclass(frozen=True)
class PassiveEllipticSolution:
    """The length-constrained passive optimum in closed form (Sec. 4.6), unit sensor power.

    Attributes
    ----------
    r0, rf : float
        Start and goal range, m.
    theta_f : float
        Polar angle of the goal, rad, in (0, pi].
    multiplier : float
        Lagrange multiplier ``lambda``, m**-2: ``dJ*/dL = -lambda``.
    first_integral : float
        ``c = (1 / r + lambda r) sin(a)``, m**-1.
    kappa : float
        ``c / (2 sqrt(|lambda|))`` (dimensionless; 0 when ``lambda = 0``).
    regime : str
        ``"circle"`` (lambda = 0), ``"crossing"``, ``"outer"``, ``"inner"`` (lambda > 0) or
        ``"negative"`` (lambda < 0); see the module's table.
    heading : float
        Departure heading from the outward radial, rad.
    span : float
        ``int ds / r`` over the path.
    length : float
        Path length, m (the closed-form value).
    cost : float
        Exposure for unit power, m**-1.
    r_min, r_max : float
        Smallest and largest range along the path, m.
    """

    r0: float
    rf: float
    theta_f: float
    multiplier: float
    first_integral: float
    kappa: float
    regime: str
    heading: float
    span: float
    length: float
    cost: float
    r_min: float
    r_max: float

    def _ray(self) -> _Ray:
        return passive_ray(math.atan(self.multiplier * self.r0**2), self.heading)

    def range_at(self, theta: ArrayLike) -> np.ndarray:
        """Range, m, at polar angles ``theta`` in [0, theta_f]: Jacobi's ``am`` inverts the sweep (Eq. 4.37's form).

        ``theta(sigma) - theta(sigma0)`` is ``kappa F(phi | m)`` or ``F(phi | m)``, so
        ``phi = am(u | m)`` with ``u`` the sweep from the reference point (divided by ``kappa``
        in the crossing regime), and ``tan(phi) = sn / cn``, ``1 / cos(phi) = 1 / cn`` give ``s``
        and the range. For ``m < 0`` the imaginary-modulus transformation (A&S 16.10.2-3):
        ``sn(u | m) = sqrt(1 - mu) sd(x | mu)``, ``cn(u | m) = cd(x | mu)``, ``mu = -m / (1 - m)``,
        ``x = u sqrt(1 - m)``.
        """
        theta = np.asarray(theta, dtype=float)
        if np.any(theta < 0.0) or np.any(theta > self.theta_f):
            raise ValueError(f"theta must lie in [0, theta_f = {self.theta_f!r}] rad")
        ray = self._ray()
        ref = ray.at(ray.sigma0)[1]
        if ray.regime == "circle":
            return self.r0 * np.sin(theta + self.heading) / math.sin(self.heading)
        u = theta + ref
        if ray.regime == "crossing":
            u = u / ray.kappa
        if ray.m >= 0.0:
            sn, cn, _, _ = ellipj(u, ray.m)
        else:
            mu = -ray.m / (1.0 - ray.m)
            sn_x, cn_x, dn_x, _ = ellipj(u * math.sqrt(1.0 - ray.m), mu)
            sn, cn = math.sqrt(1.0 - mu) * sn_x / dn_x, cn_x / dn_x
        if ray.regime == "crossing":
            s = ray.sign * ray.shape * sn / cn
        else:
            s = ray.sign * ray.shape / cn
        if ray.regime == "negative":
            return self.r0 * np.exp(-np.arccosh(s)) / ray.nu
        return self.r0 * np.exp(np.arcsinh(s)) / ray.nu


def _solution(r0: float, rf: float, theta_f: float, beta: float, member: tuple[float, float]
              ) -> PassiveEllipticSolution:
    heading, span = member
    ray = passive_ray(beta, heading)
    log_rf, _, length, cost = _ends(beta, heading, span)
    lam = ray.lam
    ranges = [0.0, log_rf]
    turning = ray.regime in ("outer", "inner", "negative") and ray.sigma0 < 0.0 < ray.sigma0 + span
    if ray.regime == "circle" and heading < math.pi / 2.0 < heading + theta_f:
        ranges.append(ray.at(0.0)[0])  # the circle's diameter (Eq. 4.21)
    elif turning:
        ranges.append(ray.at(0.0)[0])
    c = (1.0 + lam) * math.sin(heading)  # (1/r + lambda r) sin(a) at r = 1
    return PassiveEllipticSolution(
        r0=r0, rf=rf, theta_f=theta_f, multiplier=lam / r0**2, first_integral=c / r0,
        kappa=0.0 if ray.regime == "circle" else ray.kappa, regime=ray.regime, heading=heading, span=span,
        length=length * r0, cost=cost / r0, r_min=r0 * math.exp(min(ranges)), r_max=r0 * math.exp(max(ranges)))


def _walk(members: dict[float, tuple[float, float]], beta: float, uf: float, theta_f: float
          ) -> tuple[float, float] | None:
    """The member at ``beta``, continued from the nearest known member in halving steps; cached."""
    if beta in members:
        return members[beta]
    known = min(members, key=lambda b: abs(b - beta))
    here, member = known, members[known]
    step = beta - known
    while here != beta:
        trial = beta if abs(beta - here) <= abs(step) else here + step
        got = _member(trial, member, uf, theta_f)
        if got is None:
            step *= 0.5
            if abs(step) < _BETA_MIN_STEP:
                return None
            continue
        here, member = trial, got
        members[here] = member
    return member


# theta_f = pi: the family is reached from Sec. 4.2's circle at this sweep, continued to this beta,
# then in the sweep to pi at that beta.
_HALF_TURN_FROM = 2.6
_HALF_TURN_BETA = 0.3


def _half_turn_member(uf: float) -> tuple[float, tuple[float, float]]:
    """A member for ``theta_f = pi`` (no unconstrained circle: Theorem 4.2.1): (beta, (heading, span)).

    From the circle to ``(e**uf, _HALF_TURN_FROM)`` the family is continued to beta =
    :data:`_HALF_TURN_BETA`, then that multiplier's extremal is continued in the sweep to pi.
    """
    start = {0.0: _circle_member(math.exp(uf), _HALF_TURN_FROM)}
    member = _walk(start, _HALF_TURN_BETA, uf, _HALF_TURN_FROM)
    sweep, step = _HALF_TURN_FROM, 0.05
    while member is not None and sweep < math.pi:
        trial = min(sweep + step, math.pi)
        got = _member(_HALF_TURN_BETA, member, uf, trial)
        if got is None:
            step *= 0.5
            if step < 1e-7:
                member = None
            continue
        sweep, member = trial, got
    if member is None:
        raise PlanningError(f"passive closed form: no member of the theta_f = pi family reached for rf/r0 = "
                            f"{math.exp(uf):.6g} (continuation from the circle at {_HALF_TURN_FROM} rad failed)")
    return _HALF_TURN_BETA, member


def _circle_member(rf: float, theta_f: float) -> tuple[float, float]:
    """Heading and span of the unconstrained optimum (Sec. 4.2's circle): ``sigma = ln tan(a / 2)``."""
    phi = single_threat(1.0, rf, theta_f, 2).phi
    return phi, math.log(math.tan((phi + theta_f) / 2.0)) - math.log(math.tan(phi / 2.0))


def passive_elliptic_extremal(r0: float, rf: float, theta_f: float, length: float) -> PassiveEllipticSolution:
    """The minimum-exposure path of length ``length`` about a passive sensor, in closed form (Sec. 4.6).

    Parameters
    ----------
    r0, rf : float
        Start and goal range from the sensor, m (> 0).
    theta_f : float
        Polar angle of the goal, rad, in (0, pi] (at pi, where no unconstrained optimum exists, the
        family is reached by continuation in the sweep from a circle's; every length above the
        distance has lambda > 0 there).
    length : float
        Exact path length, m: above the straight-line distance and below the longest minimising path.

    Returns
    -------
    PassiveEllipticSolution

    Raises
    ------
    LengthBoundError
        ``length`` not above the distance (Remark 5.3.1), or beyond the last minimising member the
        family reaches (the fold of Proposition 5.3.1, where ``lambda`` meets ``lambda_c``).
    PlanningError
        Ranges or angle out of their domain; or a length so near the unconstrained optimum's (the
        multiplier near 0, where the Legendre forms are singular: measured failing for r0 = rf = 1 m,
        theta_f = 1 rad within about 1e-4 of the arc's 1 m) that Newton's march does not converge, with
        the collocation planner (``constrained_extremal``) named, which solves it.
    """
    try:
        return _passive_elliptic(r0, rf, theta_f, length)
    except (ZeroDivisionError, OverflowError) as exc:  # the march's arithmetic at a singular member
        raise PlanningError(f"passive closed form: no member computed for length {length!r} m ({exc}); near the "
                            "unconstrained optimum's length the elliptic forms are singular: use "
                            "constrained_extremal (collocation)", field="length") from None


def _passive_elliptic(r0: float, rf: float, theta_f: float, length: float) -> PassiveEllipticSolution:
    """:func:`passive_elliptic_extremal`'s work (which words its arithmetic failures)."""
    for name, value in (("r0", r0), ("rf", rf), ("length", length)):
        if not (math.isfinite(value) and value > 0.0):
            raise PlanningError(f"{name} must be finite and > 0 m, got {value!r}")
    if not (math.isfinite(theta_f) and 0.0 < theta_f <= math.pi):
        raise PlanningError(f"theta_f must lie in (0, pi] rad, got {theta_f!r}")
    uf, target = math.log(rf / r0), length / r0
    d = math.sqrt(max(1.0 + (rf / r0) ** 2 - 2.0 * (rf / r0) * math.cos(theta_f), 0.0))
    if target <= d * (1.0 + _STRAIGHT_REL):
        raise LengthBoundError(f"length {length:.9g} m is not above the straight-line distance {d * r0:.9g} m "
                               "(Remark 5.3.1)", length=float(length), bound=d * r0, which="distance")
    if theta_f < math.pi:
        beta, member = 0.0, _circle_member(rf / r0, theta_f)
    else:
        beta, member = _half_turn_member(uf)
    first = _ends(beta, *member)[2]
    if target == first:
        return _solution(r0, rf, theta_f, beta, member)
    direction = 1.0 if target < first else -1.0   # shorter: a larger lambda; longer: a smaller one
    members = {beta: member}
    lengths = {beta: first}
    step = _BETA_STEP
    # March beta away from the start until the length passes the target (L decreases with beta).
    while True:
        trial = beta + direction * step
        if direction > 0.0 and trial >= math.pi / 2.0:
            trial = 0.5 * (beta + math.pi / 2.0)
        if direction < 0.0 and theta_f == math.pi and trial <= 0.0:
            trial = 0.5 * beta  # at theta_f = pi lambda > 0 for every length (L -> inf as lambda -> 0)
        got = _member(trial, member, uf, theta_f)
        ok = got is not None
        if ok:
            trial_length = _ends(trial, *got)[2]
            ok = (trial_length - lengths[beta]) * direction < 0.0  # still on the minimising branch
        if not ok:
            step *= 0.5
            if step < _BETA_MIN_STEP:
                lam_c = math.tan(beta) / r0**2
                raise LengthBoundError(
                    f"length {length:.9g} m is beyond the longest minimising path the closed form reaches, "
                    f"{lengths[beta] * r0:.9g} m (the family folds at lambda ~ {lam_c:.6g} m**-2, "
                    "Proposition 5.3.1)", length=float(length), bound=lengths[beta] * r0, which="longest")
            continue
        beta, member = trial, got
        members[beta], lengths[beta] = member, trial_length
        if (trial_length - target) * direction <= 0.0:
            break
        step = min(step * 1.5, _BETA_STEP) if direction > 0.0 else step

    def excess(b: float) -> float:
        got = _walk(members, b, uf, theta_f)
        if got is None:
            raise PlanningError(f"passive closed form: Newton failed at beta = {b!r} inside the bracket "
                                f"[{lo!r}, {hi!r}] (rf/r0 = {rf / r0:.6g}, theta_f = {theta_f!r} rad); near the "
                                "unconstrained optimum's length the elliptic forms are singular: use "
                                "constrained_extremal (collocation)", field="length")
        return _ends(b, *got)[2] - target

    previous = max(k for k in members if k * direction < beta * direction) if direction > 0 \
        else min(k for k in members if k * direction < beta * direction)
    lo, hi = sorted((previous, beta))
    root = brentq(excess, lo, hi, xtol=1e-16, rtol=4.0 * np.finfo(float).eps, maxiter=200)
    excess(root)
    return _solution(r0, rf, theta_f, root, members[root])
