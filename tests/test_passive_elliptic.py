"""Sec. 4.6: the length-constrained passive optimum in closed form, against the collocation and quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.special import ellipj, ellipkinc

from rosefly.guidance.closed_form import single_threat
from rosefly.guidance.errors import LengthBoundError, PlanningError
from rosefly.guidance.planners.constrained import constrained_extremal, passive_elliptic_extremal
from rosefly.guidance.planners.constrained.passive_elliptic import passive_ray

# r0, rf (m), theta_f (rad), length as a fraction of the way from the distance to l* (> 1: of l*),
# and the regime that geometry lands in (the module's table): every regime is covered.
CASES = [
    (1000.0, 2000.0, 0.8, 0.05, "crossing"),
    (1000.0, 500.0, 0.3, 0.7, "crossing"),
    (1000.0, 1000.0, 1.0, 0.05, "outer"),
    (2000.0, 1000.0, 2.0, 0.05, "outer"),
    (1000.0, 1000.0, 1.0, 0.3, "inner"),
    (1000.0, 3000.0, 2.8, 0.7, "inner"),
    (1000.0, 2000.0, 0.8, 1.05, "negative"),
    (2000.0, 1000.0, 2.0, 1.2, "negative"),
]


def _length(r0, rf, theta_f, frac):
    l_star = single_threat(r0, rf, theta_f, 2).length
    d = math.sqrt(r0 * r0 + rf * rf - 2.0 * r0 * rf * math.cos(theta_f))
    return d + frac * (l_star - d) if frac < 1.0 else frac * l_star


@pytest.mark.parametrize("r0, rf, theta_f, frac, regime", CASES)
def test_closed_form_matches_the_collocation(r0, rf, theta_f, frac, regime):
    length = _length(r0, rf, theta_f, frac)
    closed = passive_elliptic_extremal(r0, rf, theta_f, length)
    numeric = constrained_extremal(r0, rf, theta_f, 2, length=length)
    assert closed.regime == regime
    # The two computations share nothing but the problem: Chebyshev collocation with Newton (tail
    # 1e-10 rad) against Legendre integrals with Newton and Brent. Observed agreement: cost 5e-15,
    # multiplier 1.5e-12 (relative), first integral 7e-15 /m, range 1e-11; 1e-8 is the brief's bar.
    assert closed.length == pytest.approx(length, rel=1e-13)
    assert closed.cost == pytest.approx(numeric.cost, rel=1e-8)
    assert closed.multiplier == pytest.approx(numeric.multiplier, rel=1e-8)
    assert closed.first_integral == pytest.approx(numeric.first_integral, rel=1e-8)
    r, theta, _ = numeric.polar_points(np.linspace(0.0, 1.0, 41))
    np.testing.assert_allclose(closed.range_at(theta), r, rtol=1e-8, atol=0.0)
    # r_min / r_max: the closed form's are the turning point itself; the collocation's the largest
    # and smallest of 4001 samples (low by up to ~(spacing)**2 r'' ~ 1e-9 relative, 3e-6 m seen)
    assert closed.r_max >= numeric.r_max - 1e-9 * closed.r_max
    assert closed.r_min <= numeric.r_min + 1e-9 * closed.r_min
    assert closed.r_max == pytest.approx(numeric.r_max, rel=1e-8)
    assert closed.r_min == pytest.approx(numeric.r_min, rel=1e-8)


@pytest.mark.parametrize("beta, heading, span", [(0.3, 1.2, 1.5), (0.9, 1.0, 1.2), (0.8, 2.0, 0.9),
                                                 (0.2, 0.4, 2.0), (-0.4, 0.7, 1.5), (-0.2, 2.5, 1.0)])
def test_each_regime_integrates_the_euler_equation(beta, heading, span):
    """The closed-form ray against an ODE solve of the extremal (module docstring of .extremal).

    In ``sigma = int ds / r``: ``du/dsigma = cos a``, ``dtheta/dsigma = sin a``, ``da/dsigma =
    G sin a`` with ``G = (1 - lambda r**2) / (1 + lambda r**2)`` (k = 1), ``dL = r dsigma``,
    ``dJ = dsigma / r``; r0 = 1. RK45 at rtol 1e-12 is good to ~1e-11 here.
    """
    lam = math.tan(beta)
    ray = passive_ray(beta, heading)

    def rhs(_, y):
        u, _theta, a, _l, _j = y
        r = math.exp(u)
        g = (1.0 - lam * r * r) / (1.0 + lam * r * r)
        return [math.cos(a), math.sin(a), g * math.sin(a), r, 1.0 / r]

    ode = solve_ivp(rhs, (0.0, span), [0.0, 0.0, heading, 0.0, 0.0], rtol=1e-12, atol=1e-13).y[:, -1]
    start, end = ray.at(ray.sigma0), ray.at(ray.sigma0 + span)
    closed = [end[0], end[1] - start[1], end[2] - start[2], end[3] - start[3]]
    np.testing.assert_allclose(closed, ode[[0, 1, 3, 4]], rtol=1e-9, atol=1e-10)


def test_zero_multiplier_is_the_circle_and_dj_dl_is_minus_lambda():
    r0, rf, theta_f = 1000.0, 1500.0, 2.0
    circle = single_threat(r0, rf, theta_f, 2)
    at_l_star = passive_elliptic_extremal(r0, rf, theta_f, circle.length)
    assert at_l_star.regime == "circle" and at_l_star.multiplier == 0.0
    assert at_l_star.cost == pytest.approx(circle.cost, rel=1e-14)
    # dJ*/dL = -lambda (the multiplier is the price of length), by a central difference of the
    # closed form's own costs: h = 1e-3 m, truncation ~h**2 J''' ~ 1e-12, rounding ~1e-16 J / h
    length, h = 0.8 * circle.length + 0.2 * 2.0 * math.sqrt(r0 * rf), 1e-3
    mid = passive_elliptic_extremal(r0, rf, theta_f, length)
    slope = (passive_elliptic_extremal(r0, rf, theta_f, length + h).cost
             - passive_elliptic_extremal(r0, rf, theta_f, length - h).cost) / (2.0 * h)
    assert -slope == pytest.approx(mid.multiplier, rel=1e-6)


def test_eq_4_37_holds_on_the_inner_branch_with_its_factor():
    """Sec. 4.6's ``R = a sn(b lambda (theta + phi) / C, a / b)`` (Eq. 4.37), a < b the roots of Sec. 4.6.

    The transcript's a**2, b**2 (with C**2 - 4 lambda under the root) are checked as the roots of
    ``(1 + lambda R**2)**2 - C**2 R**2``, and its intermediate ``(lambda / C)(theta + phi) =
    F(arcsin(R / a), a / b)`` is shown to miss the factor ``1 / b`` that Eq. 4.37 restores.
    """
    r0, rf, theta_f = 1.0, 2.0, 0.8
    sol = passive_elliptic_extremal(r0, rf, theta_f, _length(r0, rf, theta_f, 0.7))
    assert sol.regime == "inner"
    lam, c = sol.multiplier, sol.first_integral
    root = c * math.sqrt(c * c - 4.0 * lam)
    big2, small2 = ((c * c + root - 2.0 * lam) / (2.0 * lam**2), (c * c - root - 2.0 * lam) / (2.0 * lam**2))
    a, b = math.sqrt(small2), math.sqrt(big2)
    for rr in (a, b):
        assert (1.0 + lam * rr * rr) ** 2 - c * c * rr * rr == pytest.approx(0.0, abs=1e-12)
    # the integral with and without the factor
    r_test = 0.9 * a
    integral = quad(lambda x: 1.0 / math.sqrt((x * x - a * a) * (x * x - b * b)), 0.0, r_test,
                    epsabs=0.0, epsrel=1e-12)[0]
    f = ellipkinc(math.asin(r_test / a), (a / b) ** 2)
    assert integral == pytest.approx(f / b, rel=1e-12)
    assert abs(integral - f) > 0.1 * f
    # Eq. 4.37 with phi fixed by the start: the first quarter period or the second
    m = (a / b) ** 2
    scale = b * lam / c
    u0 = ellipkinc(math.asin(r0 / a), m)
    theta = np.linspace(0.0, theta_f, 9)
    expected = sol.range_at(theta)
    k_full = ellipkinc(math.pi / 2.0, m)
    candidates = [a * ellipj(u + scale * theta, m)[0] for u in (u0, 2.0 * k_full - u0)]
    best = min(candidates, key=lambda cand: float(np.max(np.abs(cand - expected))))
    np.testing.assert_allclose(best, expected, rtol=1e-12)


@pytest.mark.parametrize("factor", [1.05, 1.5, 3.0])
def test_at_a_half_turn_the_family_is_reached_without_the_circle(factor):
    """theta_f = pi: no unconstrained optimum (Theorem 4.2.1), lambda > 0 for every length (Sec. 5.3.2.1)."""
    r0, rf = 1000.0, 1500.0
    length = factor * (r0 + rf)
    closed = passive_elliptic_extremal(r0, rf, math.pi, length)
    numeric = constrained_extremal(r0, rf, math.pi, 2, length=length)
    assert closed.multiplier > 0.0 and closed.length == pytest.approx(length, rel=1e-13)
    # observed: cost 1.4e-14, multiplier 5.6e-14, range 2.2e-12 (relative; regimes outer, crossing, inner)
    assert closed.cost == pytest.approx(numeric.cost, rel=1e-8)
    assert closed.multiplier == pytest.approx(numeric.multiplier, rel=1e-8)
    r, theta, _ = numeric.polar_points(np.linspace(0.0, 1.0, 21))
    np.testing.assert_allclose(closed.range_at(theta), r, rtol=1e-8, atol=0.0)


def test_refusals_name_the_bound():
    r0, rf, theta_f = 1000.0, 500.0, 0.3
    d = math.sqrt(r0 * r0 + rf * rf - 2.0 * r0 * rf * math.cos(theta_f))
    with pytest.raises(LengthBoundError, match="straight-line distance") as below:
        passive_elliptic_extremal(r0, rf, theta_f, d)
    assert below.value.which == "distance"
    with pytest.raises(LengthBoundError, match="longest minimising path") as above:
        passive_elliptic_extremal(r0, rf, theta_f, 1.2 * single_threat(r0, rf, theta_f, 2).length)
    assert above.value.which == "longest"
    with pytest.raises(PlanningError, match=r"theta_f must lie in \(0, pi\]"):
        passive_elliptic_extremal(r0, rf, 3.5, 3000.0)
    with pytest.raises(PlanningError, match="r0 must be finite"):
        passive_elliptic_extremal(-1.0, rf, theta_f, 3000.0)
    with pytest.raises(PlanningError, match="Legendre condition"):
        passive_ray(-math.pi / 4.0 - 0.01, 1.0)


def test_the_radar_quadrature_is_hyperelliptic_for_a_solved_member():
    """docs/explanations/dissertation.md: ``dtheta = (c/2) x dx / sqrt(x Q(x))``, ``x = r**2``, genus 2.

    For a length-constrained radar extremal (collocation), ``Q = lambda**2 x**4 - c**2 x**3 +
    2 lambda x**2 + 1`` in units of r0 has four distinct non-zero roots, so ``x Q(x)`` is a quintic
    without repeated roots; and the relation itself holds along the solved path (d theta / d r by
    differences of the collocation's own samples against the formula, where r is monotone).
    """
    theta_f = math.radians(40.0)
    sol = constrained_extremal(1.0, 1.5, theta_f, 4, length=1.02 * single_threat(1.0, 1.5, theta_f, 4).length)
    lam, c = sol.multiplier, sol.first_integral
    roots = np.roots([lam**2, -c**2, 2.0 * lam, 0.0, 1.0])
    gaps = [abs(a - b) for i, a in enumerate(roots) for b in roots[i + 1:]]
    assert min(gaps) > 1e-2 and min(abs(roots)) > 1e-2
    r, theta, a = sol.polar_points(np.linspace(0.0, 1.0, 2001))
    p = (1.0 + lam * r**4) ** 2 - c * c * r**6
    monotone = np.abs(np.cos(a)) > 0.2
    dtheta_dr = c * r**2 / np.sqrt(p)
    # tan(a) = r dtheta/dr along the path: the first integral in the form the derivation uses
    np.testing.assert_allclose(np.abs(np.tan(a[monotone])), (r * dtheta_dr)[monotone], rtol=1e-8)


@pytest.mark.parametrize("length", [1.0 - 1e-10, 1.0 + 1e-6])
def test_a_length_at_the_singular_member_is_refused_in_words(length):
    # r0 = rf = 1 m, theta_f = 1 rad: the unconstrained optimum is the 1 m arc (multiplier 0), where the
    # Legendre forms are singular; the march raised a bare ZeroDivisionError at 1 - 1e-10 m (the reviewer's
    # case) and fails to converge within about 1e-4 of the arc: both are a PlanningError naming the remedy
    with pytest.raises(PlanningError, match="constrained_extremal") as caught:
        passive_elliptic_extremal(1.0, 1.0, 1.0, length)
    assert caught.value.field == "length"
