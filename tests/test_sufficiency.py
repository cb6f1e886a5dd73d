"""Sufficient conditions the dissertation uses but did not test (issue 25 item 7).

* Weierstrass (App. A): the excess function E(R, R', w) = F(R, w) - F(R, R') - (w - R') F_R'(R, R') of the
  polar integrand F = f(R) sqrt(R^2 + R'^2) is >= 0 along the radar optimum (Eq. 3.4), sampled over
  theta and over slopes w, with equality only at w = R' (a strong minimum); <= 0 along App. B's maximiser.
* Jacobi (App. C, Prop. C.2.1): the Voronoi edge between two equal radars has no point conjugate to any
  of its points. Checked by integrating the Jacobi equation derived here independently (the edge as
  y(x) = 0 between radars at (0, +-1): P = F_y'y' / 2 = 1/(1+x^2)^2, Q = F_yy / 2 = (20 - 4x^2)/(1+x^2)^4,
  F_yy' = 0 on the edge) and the transcript's Eq. C.15 in theta, from many starting points: the Jacobi
  field never returns to zero; a control equation (h'' + h = 0) shows the detector finds a conjugate point.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rosefly import guidance as g
from rosefly.guidance.analysis.exposure_max import FIG_B2_THETA_F, exposure_extremals


def _excess(f, r, rp, w):
    s = np.sqrt(r * r + rp * rp)
    return f * (np.sqrt(r * r + w * w) - s - (w - rp) * rp / s)


@pytest.mark.parametrize("r0, rf, theta_f", [(1.0, 1.0, math.radians(45.0)), (1.0, 3.0, math.radians(55.0)),
                                             (2.0, 1.0, math.radians(20.0))])
def test_the_weierstrass_excess_is_nonnegative_on_the_radar_optimum(r0, rf, theta_f):
    sol = g.single_threat(r0, rf, theta_f)
    theta = np.linspace(0.02, 0.98, 49) * theta_f
    h = 1e-6 * theta_f
    r = sol.radius(theta)
    rp = (sol.radius(theta + h) - sol.radius(theta - h)) / (2 * h)   # independent of Eq. 3.4's derivative
    w = np.concatenate([np.linspace(-20.0, 20.0, 401), [0.0]])
    e = _excess(r[:, None] ** -4, r[:, None], rp[:, None], w[None, :])
    assert e.min() >= -1e-12 * np.abs(e).max()
    away = np.abs(w[None, :] - rp[:, None]) > 1e-3
    assert np.all(e[away] > 0.0)
    assert np.all(np.abs(_excess(r**-4, r, rp, rp)) < 1e-15)


def test_the_weierstrass_excess_is_nonpositive_on_the_app_b_maximiser():
    near = exposure_extremals(FIG_B2_THETA_F, 8.9)[0]
    x, y = near.path[:, 0], near.path[:, 1]
    r, th = np.hypot(x, y), np.unwrap(np.arctan2(y, x))
    rp = np.gradient(r, th)
    w = np.linspace(-10.0, 10.0, 201)
    e = _excess((r**-4 - 8.9)[:, None], r[:, None], rp[:, None], w[None, :])
    assert e.max() <= 1e-12


def _first_zero(rhs, x0, x1):
    """The first x in (x0, x1] where the Jacobi field with h(x0) = 0, h'(x0) = 1 returns to zero, or None."""
    event = lambda x, z: z[0]  # noqa: E731
    event.terminal, event.direction = True, -1
    sol = solve_ivp(rhs, (x0, x1), [0.0, 1.0], events=event, rtol=1e-10, atol=1e-14, max_step=(x1 - x0) / 200)
    hits = [t for t in sol.t_events[0] if t > x0 + 1e-9 * (1 + abs(x0))]
    return hits[0] if hits else None


def _edge_jacobi(x, z):
    """-(P h')' + Q h = 0 with P = 1/(1+x^2)^2, Q = (20 - 4x^2)/(1+x^2)^4: h'' = (Q h - P' h') / P."""
    h, hp = z
    p, dp = (1 + x * x) ** -2, -4 * x * (1 + x * x) ** -3
    q = (20 - 4 * x * x) * (1 + x * x) ** -4
    return [hp, (q * h - dp * hp) / p]


def _c15(theta, z):
    """Eq. C.15: h'' - 8 tan(theta) h' + (10 tan^2(theta) - 21) h = 0."""
    h, hp = z
    t = math.tan(theta)
    return [hp, 8 * t * hp - (10 * t * t - 21) * h]


def test_the_edge_coefficients_are_the_second_derivatives_of_the_integrand():
    def F(x, y, yp):
        return ((x * x + (y - 1) ** 2) ** -2 + (x * x + (y + 1) ** 2) ** -2) * math.sqrt(1 + yp * yp)

    for x in (-3.0, -0.4, 0.0, 1.1, 2.5):
        d = 1e-4
        fyy = (F(x, d, 0) - 2 * F(x, 0, 0) + F(x, -d, 0)) / d**2
        fpp = (F(x, 0, d) - 2 * F(x, 0, 0) + F(x, 0, -d)) / d**2
        fyp = (F(x, d, d) - F(x, d, -d) - F(x, -d, d) + F(x, -d, -d)) / (4 * d * d)
        assert fpp / 2 == pytest.approx((1 + x * x) ** -2, rel=1e-6)
        assert fyy / 2 == pytest.approx((20 - 4 * x * x) * (1 + x * x) ** -4, rel=1e-5, abs=1e-9)
        assert abs(fyp) < 1e-6


@pytest.mark.parametrize("x0", [-40.0, -5.0, -2.2, -1.0, 0.0, 0.7, 2.2, 6.0])
def test_no_conjugate_point_on_the_voronoi_edge(x0):
    assert _first_zero(_edge_jacobi, x0, 60.0) is None
    theta0 = math.atan(x0)
    assert _first_zero(_c15, theta0, math.pi / 2 - 1e-3) is None


def test_the_detector_finds_a_conjugate_point_where_one_exists():
    zero = _first_zero(lambda x, z: [z[1], -z[0]], 0.0, 10.0)
    assert zero == pytest.approx(math.pi, rel=1e-8)
