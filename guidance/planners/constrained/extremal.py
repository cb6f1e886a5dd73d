"""Length-constrained extremals about one threat: the collocation system, its continuation and fold (Hebert Sec. 4.6, 5.3.2).

The threat sits at the origin, the start at polar ``(r0, 0)``, the goal at ``(rf, theta_f)``. A
path of length ``L`` that minimises ``J = int r**-n ds`` is an extremal of the augmented functional
(Eq. 5.11, Eq. 4.36 for ``n = 2``)

    J_A = int (r**-n + lambda) sqrt(r**2 + r'**2) dtheta,

with the multiplier ``lambda`` fixed by the length. The integrand ``g(r) ds`` with
``g = r**-n + lambda`` is a refractive index: the extremals are light rays in a radially layered
medium. In log-polar coordinates ``u = ln r`` the metric ``g ds`` becomes
``h(u) sqrt(du**2 + dtheta**2)`` with ``h = g r = r**(1-n) + lambda r``, so with ``u' = du/dtheta``

* the first integral (no explicit theta): ``h / sqrt(1 + u'**2) = g(r) r sin(a) = c`` (Bouguer's
  law), ``a`` the angle of the velocity from the outward radial (``u' = cot a``);
* the Euler equation: ``d/dtheta (h u' / sqrt(1 + u'**2)) = h_u sqrt(1 + u'**2)``, i.e.
  ``u'' = (1 + u'**2) h_u / h`` with ``h_u / h = (lambda r**n - k) / (1 + lambda r**n)``,
  ``k = n - 1``. Equivalently ``da/dtheta = (k - lambda r**n) / (1 + lambda r**n)``: for
  ``lambda = 0`` this is ``a = k theta + phi`` (Eq. 3.28), for ``lambda -> inf`` ``a + theta =
  const``, a straight line, and ``r**n = k / lambda`` is the circle flown at constant range.

This is Hebert's Eq. 5.12-5.13 rewritten in ``u``: both vanish on the same curves. Along the
log-polar arc length ``sigma = int ds / r`` the extremal is ``du/dsigma = cos a``,
``dtheta/dsigma = sin a``, ``da/dsigma = G sin a`` with ``G = (k - lambda r**n) / (1 + lambda
r**n)``; this parametrisation stays smooth where the path leaves radially or loops far out. It is
solved by Chebyshev collocation (:mod:`rosefly.guidance.numerics.collocation`) of the integral form
``a(t) = a(0) + Lambda int_0^t G sin a`` (``t = sigma / Lambda``) with Newton's method:
unknowns ``a`` at the nodes, the span ``Lambda`` and the multiplier as
``beta = atan(lambda r0**n)`` (the straight line is ``beta = pi/2``); equations
``u(1) = ln(rf / r0)``, ``theta(1) = theta_f`` and the length (Clenshaw-Curtis quadrature). Solutions are continued in the length, with tangent predictors, from the closed
form (``lambda = 0``) or, beyond it, from the extremal that crosses the constant-range circle
``r**n = k / lambda`` at ``sqrt(r0 rf)``.

Existence (Sec. 5.3.2.1):

* ``L`` below the straight-line distance: no path (Remark 5.3.1).
* Along every extremal ``c > 0`` and ``h >= c``, so ``r**-n + lambda > 0`` everywhere: the
  Legendre condition of Proposition 5.3.1 holds automatically. What ends the family of minimising
  paths for ``theta_f < 60 deg`` (radar) is the critical multiplier ``lambda_c < 0`` of
  Proposition 5.3.1: continued in the length past ``l*``, ``lambda`` decreases to ``lambda_c``
  and then rises again (a fold of the extremals in ``lambda``, where the goal is conjugate to the
  start). Longer extremals have ``dJ/dL`` decreasing, they are not minima; the length at the fold
  is the longest minimising path, the upper end of the curves of Fig. 5.10-5.11.
* ``theta_f >= 60 deg`` (radar; 180 deg passive): ``lambda > 0`` for every length, ``J*(L)``
  decreases towards the go-around cost (Eq. 3.45), so a fuel limit is always active.

``dJ*/dL = -lambda`` (the multiplier is the price of length).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from ...closed_form import single_threat
from ...errors import LengthBoundError, PlanningError
from ...numerics import collocation
from ...numerics.collocation import (ChebyshevGrid, Point, Settings, chebyshev_coefficients, chebyshev_grid, continue_to,
                                    refine, switch, tail, tangent)

__all__ = ["ConstrainedSolution", "constrained_extremal", "FOLD_TOLERANCE"]

# Collocation sizes: continuation starts on the first grid and doubles it (up to 512) when the
# Chebyshev tail of a(t) exceeds 1e-7 rad; results are refined until it is below 1e-10 rad.
# Newton stops at steps of 1e-13 (final members) or 1e-10 (members on the way), 30 at most.
_NODES_START = 32
_SETTINGS = Settings(max_nodes=512, coarse_tail=1e-7, tail_tol=1e-10, newton_tol=1e-13, continue_tol=1e-10,
                     newton_iterations=30)
FOLD_TOLERANCE = 1e-8
"""Relative accuracy of the longest minimising path (the fold of Proposition 5.3.1) that
:func:`length_bounds` and :class:`LengthBoundError` report. Brent locates ``dbeta/dL = 0`` to
1e-13, but the slope comes from members continued to ``continue_tol`` 1e-10, so the root moves by
about 1e-10 relative with the bracket and the BLAS kernel (1.0e-10 measured); 100x that is stated."""

# Longest scaled length (in units of r0) searched for the fold of the multiplier.
_LONGEST_SEARCH = 1e4
# Samples of a member on which its range extremes and the polyline's spacing are measured.
_FINE_SAMPLES = 4001
# A length this close to the distance is the straight segment (lambda = inf).
_STRAIGHT_REL = 1e-10


# --------------------------------------------------------------------------------------------
# The collocation system in t = sigma / Lambda, sigma = int ds / r the log-polar arc length


@dataclass(frozen=True)
class _Problem:
    """The scaled problem as a collocation system: ranges in units of r0, ``uf = ln(rf / r0)``.

    Unknowns ``z = (alpha_0..alpha_N, Lambda, beta)``: the angle from the radial at the nodes,
    the span ``int ds / r`` and ``beta = atan(lambda r0**n)``. Closing equations: ``"length"``
    (the scaled length) or ``"beta"``.
    """

    n: int
    uf: float
    theta_f: float
    name = "constrained planner"
    fields = 1

    @property
    def k(self) -> int:
        return self.n - 1

    def equations(self, grid: ChebyshevGrid, z: np.ndarray, closing: str, target: float
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Residual and Jacobian in the unknowns ``z``.

        Rows: ``alpha_i - alpha_0 - Lambda int_0^t_i G sin(alpha)`` (i = 1..N), ``u(1) = uf``,
        ``theta(1) = theta_f``, and ``length = target`` or ``beta = target``.
        """
        m = grid.n + 1
        alpha, span, beta = z[:m], z[m], z[m + 1]
        q, w = grid.integral, grid.weights
        sa, ca = np.sin(alpha), np.cos(alpha)
        u = span * (q @ ca)
        g, g_u, g_b, _ = _bend(self, u, beta)
        f = sa * g
        du_da = -span * q * sa[None, :]                  # du_j / dalpha_m
        res = np.empty(m + 2)
        jac = np.empty((m + 2, m + 2))
        res[:m] = alpha - alpha[0] - span * (q @ f)
        jac[:m, :m] = np.eye(m) - span * (q * (ca * g)[None, :] + q @ ((sa * g_u)[:, None] * du_da))
        jac[:m, 0] -= 1.0
        jac[:m, m] = -(q @ f) - q @ (sa * g_u * u)
        jac[:m, m + 1] = -span * (q @ (sa * g_b))
        # Row 0 (alpha_0 - alpha_0 = 0) is empty: it carries u(1) = uf.
        res[0] = span * (w @ ca) - self.uf
        jac[0, :m] = -span * w * sa
        jac[0, m] = w @ ca
        jac[0, m + 1] = 0.0
        res[m] = span * (w @ sa) - self.theta_f
        jac[m, :m] = span * w * ca
        jac[m, m] = w @ sa
        jac[m, m + 1] = 0.0
        if closing == "length":
            er = w * np.exp(u)
            res[m + 1] = span * er.sum() - target
            jac[m + 1, :m] = span * (er @ du_da)
            jac[m + 1, m] = er.sum() + er @ u
            jac[m + 1, m + 1] = 0.0
        else:
            res[m + 1] = beta - target
            jac[m + 1] = 0.0
            jac[m + 1, m + 1] = 1.0
        return res, jac

    def admissible(self, grid: ChebyshevGrid, z: np.ndarray) -> bool:
        """A positive span, ``|beta| < pi/2``, ranges within e**60 and ``1 + lambda r**n > 0`` (Legendre)."""
        m = grid.n + 1
        alpha, span, beta = z[:m], z[m], z[m + 1]
        if not (span > 0.0 and abs(beta) < math.pi / 2 and np.all(np.isfinite(z))):
            return False
        u = span * (grid.integral @ np.cos(alpha))
        return bool(np.all(np.abs(u) < 60.0) and np.all(_bend(self, u, beta)[3] > 0.0))

    def step_scale(self, z: np.ndarray) -> float:
        """Newton steps are relative to the span."""
        return 1.0 + abs(z[-2])

    def closing_value(self, grid: ChebyshevGrid, z: np.ndarray, closing: str) -> float:
        """The scaled length, or beta."""
        span = z[-2]
        if closing == "length":
            return float(span * (grid.weights @ np.exp(span * (grid.integral @ np.cos(z[:grid.n + 1])))))
        return float(z[-1])


def _bend(prob: _Problem, u: np.ndarray, beta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``G = (k - lambda r**n) / (1 + lambda r**n)`` with ``da/dsigma = G sin a``; G_u, G_beta, den."""
    n, k = prob.n, prob.k
    s, c = math.sin(beta), math.cos(beta)
    e = np.exp(n * u)
    den = c + s * e                                  # cos(beta) (1 + lambda r**n) > 0 (Legendre)
    g = (k * c - s * e) / den
    g_u = -n * n * s * c * e / den**2
    g_b = -n * e / den**2
    return g, g_u, g_b, den


# A member of the family: z = (alpha at the nodes, Lambda, beta).
def _alpha(point: Point) -> np.ndarray:
    return point.z[:point.grid.n + 1]


def _span(point: Point) -> float:
    return float(point.z[-2])


def _beta(point: Point) -> float:
    return float(point.z[-1])


def _u(point: Point) -> np.ndarray:
    return _span(point) * (point.grid.integral @ np.cos(_alpha(point)))


def _slope(point: Point) -> float:
    """``dbeta/dL`` along the family (negative while the paths are minima)."""
    return float(tangent(point)[-1])


def _past_fold(point: Point) -> bool:
    return _slope(point) >= 0.0


def _continue(prob: _Problem, point: Point, closing: str, target: float, *, watch_fold: bool = False) -> Point:
    """Continue the family to ``closing = target``; with ``watch_fold`` (length) stop past the fold.

    Past the fold of the multiplier ``dbeta/dL >= 0``: the first member there is returned.
    """
    stop = _past_fold if watch_fold and closing == "length" else None
    return continue_to(prob, point, closing, target, stop=stop, settings=_SETTINGS)


# --------------------------------------------------------------------------------------------
# Starting points of the continuation


def _closed_form_start(prob: _Problem) -> Point | None:
    """The unconstrained optimum (lambda = 0, a = k theta + phi), when it exists and is tame."""
    if prob.k * prob.theta_f >= math.pi:
        return None
    sol = single_threat(1.0, math.exp(prob.uf), prob.theta_f, prob.n)
    if sol.r_max > 8.0 * max(1.0, sol.rf):  # a spike: the constant-range start converges better
        return None
    # sigma(theta) = int dtheta / sin(k theta + phi) = ln tan(a / 2) / k, inverted at the nodes
    k, phi = prob.k, sol.phi
    s0, s1 = math.log(math.tan(phi / 2.0)) / k, math.log(math.tan(sol.arrival_angle / 2.0)) / k
    grid = chebyshev_grid(_NODES_START)
    alpha = 2.0 * np.arctan(np.exp(k * (s0 + (s1 - s0) * grid.t)))
    z = np.concatenate([alpha, [s1 - s0, 0.0]])
    return collocation.solve(prob, grid, z, "beta", 0.0, _SETTINGS.newton_tol, _SETTINGS)


def _circle_start(prob: _Problem) -> Point:
    """The extremal for ``lambda = k / r*^n`` with ``r* = sqrt(r0 rf)`` (a log-spiral guess).

    There the index ``h(u)`` is least at ``r*``: a circle at ``r*`` is an extremal and rays that
    cross it exist for every sweep ``theta_f``, so Newton starts on the family.
    """
    grid = chebyshev_grid(_NODES_START)
    beta = math.atan(prob.k * math.exp(-prob.n * prob.uf / 2.0))
    alpha = np.full(grid.n + 1, math.atan2(prob.theta_f, prob.uf))
    z = np.concatenate([alpha, [math.hypot(prob.uf, prob.theta_f), beta]])
    point = collocation.solve(prob, grid, z, "beta", beta, _SETTINGS.newton_tol, _SETTINGS)
    if point is None:
        raise PlanningError("constrained planner: Newton's method failed from the constant-range "
                            f"start (theta_f = {math.degrees(prob.theta_f):.6g} deg, "
                            f"rf/r0 = {math.exp(prob.uf):.6g})")
    return refine(prob, point, _SETTINGS.coarse_tail, _SETTINGS.continue_tol, _SETTINGS)


def _start(prob: _Problem) -> Point:
    """A member of the family to continue from, closed by the length equation."""
    point = _closed_form_start(prob)
    if point is None:
        point = _circle_start(prob)
    return switch(prob, point, "length", _SETTINGS)


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class ConstrainedSolution:
    """Extremal of the augmented functional (Eq. 5.11) around a threat at the origin, unit power.

    The path is parametrised by ``t``, the fraction of its log-polar arc length
    ``sigma = int ds / r`` (equal steps of ``t`` span equal angles as seen from the threat).

    Attributes
    ----------
    r0, rf : float
        Start and goal range, m.
    theta_f : float
        Polar angle of the goal, rad, in (0, pi].
    exponent : int
        4 for a radar, 2 for a passive sensor.
    multiplier : float
        Lagrange multiplier ``lambda`` for unit power, m**-exponent: ``dJ*/dL = -lambda``.
    length : float
        Length of the path, m.
    cost : float
        Exposure of the path for unit power, m**-(exponent-1).
    r_max, r_min : float
        Largest and smallest range along the path, m.
    first_integral : float
        ``(r**-n + lambda) r sin(a)`` (constant along the path), m**-(exponent-1).
    residual : float
        Largest residual of the collocation equations (scaled).
    chebyshev_tail : float
        Size of the last Chebyshev coefficients of ``a(t)``, rad (truncation error estimate).
    nodes : int
        Collocation size.
    span : float
        ``int ds / r`` over the path (dimensionless).
    alpha_coefficients, u_coefficients, theta_coefficients : numpy.ndarray
        Chebyshev coefficients in ``x = 1 - 2 t`` of ``a`` (rad), ``ln(r / r0)`` and ``theta``.
    """

    r0: float
    rf: float
    theta_f: float
    exponent: int
    multiplier: float
    length: float
    cost: float
    r_max: float
    r_min: float
    first_integral: float
    residual: float
    chebyshev_tail: float
    nodes: int
    span: float
    alpha_coefficients: np.ndarray = dataclasses.field(repr=False)
    u_coefficients: np.ndarray = dataclasses.field(repr=False)
    theta_coefficients: np.ndarray = dataclasses.field(repr=False)

    def polar_points(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Range (m), polar angle (rad) and angle from the outward radial (rad) at fractions ``t``.

        ``t`` in [0, 1] is the fraction of ``int ds / r``; ``t = 0`` is the start.
        """
        t = np.asarray(t, dtype=float)
        if np.any(t < 0.0) or np.any(t > 1.0):
            raise ValueError("t must lie in [0, 1]")
        x = 1.0 - 2.0 * t
        r = self.r0 * np.exp(cheb.chebval(x, self.u_coefficients))
        theta = np.clip(cheb.chebval(x, self.theta_coefficients), 0.0, self.theta_f)
        return r, theta, cheb.chebval(x, self.alpha_coefficients)


def _solution(prob: _Problem, point: Point, r0: float) -> ConstrainedSolution:
    grid, n, span, alpha = point.grid, prob.n, _span(point), _alpha(point)
    lam = math.tan(_beta(point))  # scaled: lambda r0**n
    res, _ = prob.equations(grid, point.z, "beta", _beta(point))
    u = _u(point)
    theta = span * (grid.integral @ np.sin(alpha))
    u[-1], theta[-1] = prob.uf, prob.theta_f
    coeffs = [chebyshev_coefficients(a) for a in (alpha, u, theta)]
    u_fine = cheb.chebval(np.linspace(-1.0, 1.0, _FINE_SAMPLES), coeffs[1])
    first = (np.exp(-prob.k * u) + lam * np.exp(u)) * np.sin(alpha)  # h sin(a) = c
    for a in coeffs:
        a.setflags(write=False)
    return ConstrainedSolution(
        r0=r0, rf=r0 * math.exp(prob.uf), theta_f=prob.theta_f, exponent=n,
        multiplier=lam / r0**n, length=prob.closing_value(grid, point.z, "length") * r0,
        cost=float(span * (grid.weights @ np.exp((1 - n) * u))) * r0 ** (1 - n),
        r_max=r0 * math.exp(max(float(u_fine.max()), float(u.max()))),
        r_min=r0 * math.exp(min(float(u_fine.min()), float(u.min()))),
        first_integral=float(np.mean(first)) * r0 ** (1 - n), residual=float(np.max(np.abs(res))),
        chebyshev_tail=tail(prob, point), nodes=grid.n, span=span, alpha_coefficients=coeffs[0],
        u_coefficients=coeffs[1], theta_coefficients=coeffs[2])


def _check_problem(r0: float, rf: float, theta_f: float, exponent: int) -> _Problem:
    if exponent not in (2, 4):
        raise ValueError(f"exponent must be 4 (radar) or 2 (passive sensor), got {exponent!r}")
    for name, value in (("r0", r0), ("rf", rf)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be a finite range > 0 m, got {value!r}")
    if not (math.isfinite(theta_f) and 0.0 < theta_f <= math.pi):
        raise ValueError(f"theta_f must be an angle in (0, pi] rad, got {theta_f!r} (theta_f = 0 is "
                         "the radial segment: no constrained extremal sweeps no angle)")
    return _Problem(n=exponent, uf=math.log(rf / r0), theta_f=float(theta_f))


def _distance(r0: float, rf: float, theta_f: float) -> float:
    return math.sqrt(max(r0 * r0 + rf * rf - 2.0 * r0 * rf * math.cos(theta_f), 0.0))


def _fold(prob: _Problem, start: Point) -> tuple[Point, Point]:
    """Continue in length from ``start`` past the multiplier's fold: members (before, after) it."""
    point = start
    if _slope(point) >= 0.0:
        raise PlanningError("constrained planner: the start lies beyond the fold of the multiplier")
    step = 0.25 * point.param
    while True:
        nxt = _continue(prob, point, "length", point.param + step, watch_fold=True)
        if _slope(nxt) >= 0.0:
            return point, nxt
        point = nxt
        step *= 1.5
        if point.param > _LONGEST_SEARCH:
            raise PlanningError("constrained planner: no fold of the multiplier found below "
                                f"{point.param:.6g} r0 (theta_f too close to the existence limit)")


def _fold_member(prob: _Problem, before: Point, after: Point) -> Point:
    """The fold itself, ``dbeta/dL = 0``, between two members (Brent on the tangent)."""
    cache: dict[float, Point] = {before.param: before, after.param: after}

    def slope(length: float) -> float:
        base = cache[min(cache, key=lambda known: abs(known - length))]
        cache[length] = _continue(prob, base, "length", length)
        return _slope(cache[length])

    lo, hi = before.param, after.param
    root = brentq(slope, lo, hi, xtol=1e-13 * hi, rtol=1e-15) if slope(hi) > 0.0 else hi
    if root not in cache:
        slope(root)
    return cache[root]


def _longest_error(prob: _Problem, r0: float, fold: Point, length: float, name: str) -> LengthBoundError:
    longest, lam_c = fold.param * r0, math.tan(_beta(fold)) / r0**prob.n
    return LengthBoundError(
        f"{name} {length:.9g} m is above the longest minimising path {longest:.9g} m for this "
        f"geometry (Proposition 5.3.1: the multiplier falls to its critical value lambda_c = "
        f"{lam_c:.6g} m**-{prob.n} for unit power there; longer extremals are not minima)",
        length=length, bound=longest, which="longest", field=name)


def constrained_extremal(r0: float, rf: float, theta_f: float, exponent: int = 4, *,
                         length: float | None = None,
                         multiplier: float | None = None) -> ConstrainedSolution:
    """Minimum-exposure path of a given length (or multiplier) around a threat at the origin.

    Parameters
    ----------
    r0, rf : float
        Start and goal range, m (> 0).
    theta_f : float
        Polar angle of the goal, rad, in (0, pi].
    exponent : int
        4 for a radar, 2 for a passive sensor.
    length : float, optional
        Exact path length, m: above the straight-line distance, below the longest minimising path.
    multiplier : float, optional
        Lagrange multiplier for unit power, m**-exponent (``> 0`` shortens the path below the
        unconstrained optimum, ``< 0`` lengthens it; ``0`` is the closed form). Give exactly one
        of ``length`` and ``multiplier``.

    Returns
    -------
    ConstrainedSolution

    Raises
    ------
    LengthBoundError
        A length not above the distance (Remark 5.3.1) or above the longest minimising path
        (Proposition 5.3.1).
    PlanningError
        A multiplier outside the family of minimising paths, or a solver failure.
    """
    prob = _check_problem(r0, rf, theta_f, exponent)
    if (length is None) == (multiplier is None):
        raise PlanningError("constrained_extremal needs exactly one of length and multiplier")
    if length is not None:
        return _solution(prob, _solve_length(prob, r0, float(length), "length"), r0)
    if not math.isfinite(multiplier):
        raise PlanningError(f"multiplier must be finite, got {multiplier!r}")
    if prob.k * prob.theta_f >= math.pi and multiplier <= 0.0:
        raise PlanningError(
            f"multiplier {multiplier!r} <= 0 has no minimising extremal for theta_f = "
            f"{math.degrees(theta_f):.6g} deg >= {180 // prob.k} deg (Theorem 3.3.1); use lambda > 0")
    beta = math.atan(multiplier * r0**exponent)
    point = _start(prob)
    if beta < 0.0:  # below lambda = 0 the family folds at lambda_c (Proposition 5.3.1)
        fold = _fold_member(prob, *_fold(prob, point))
        if beta <= _beta(fold):
            raise PlanningError(
                f"multiplier {multiplier!r} m**-{exponent} is not above the critical value lambda_c = "
                f"{math.tan(_beta(fold)) / r0**exponent:.6g} m**-{exponent} of Proposition 5.3.1: no "
                "minimising path has it")
    point = switch(prob, _continue(prob, point, "beta", beta), "length", _SETTINGS)
    return _solution(prob, refine(prob, point, settings=_SETTINGS), r0)


def _solve_length(prob: _Problem, r0: float, length: float, name: str) -> Point:
    """Family member of length ``length`` m, with the existence checks."""
    if not (math.isfinite(length) and length > 0.0):
        raise PlanningError(f"{name} must be a finite length > 0 m, got {length!r}")
    d = _distance(r0, r0 * math.exp(prob.uf), prob.theta_f)
    if length <= d * (1.0 + _STRAIGHT_REL):
        raise LengthBoundError(
            f"{name} {length:.9g} m is not above the straight-line distance {d:.9g} m between start "
            "and goal (Remark 5.3.1): no path is shorter, and the distance itself is only the "
            "straight segment (lambda = inf)", length=length, bound=d, which="distance", field=name)
    target = length / r0
    start = _start(prob)
    unconstrained = prob.k * prob.theta_f < math.pi
    watch = unconstrained and target > start.param
    point = _continue(prob, start, "length", target, watch_fold=watch)
    if watch and _slope(point) >= 0.0:
        before = start
        while True:  # the last member before the fold, between start and point
            trial = _continue(prob, before, "length", 0.5 * (before.param + point.param))
            if _slope(trial) >= 0.0:
                point = trial
            else:
                before = trial
            if point.param - before.param < 0.05 * before.param:
                break
        raise _longest_error(prob, r0, _fold_member(prob, before, point), length, name)
    return refine(prob, point, settings=_SETTINGS)
