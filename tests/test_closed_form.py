"""Closed-form single-threat optima (Hebert ch. III and IV) against independent numerics."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from rosefly import guidance as g

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

DEG = math.pi / 180.0


def _quadrature_cost_and_length(sol):
    """Cost and length of R(theta) by adaptive quadrature of the polar integrands (Eqs. 3.2, 3.6)."""
    def drdtheta(t, h=1e-6):
        lo, hi = max(t - h, 0.0), min(t + h, sol.theta_f)
        return (sol.radius(hi) - sol.radius(lo)) / (hi - lo)

    def speed(t):  # sqrt(R^2 + R'^2) = R / sin(k theta + phi), exact for the extremal
        return float(sol.radius(t)) / math.sin(sol.k * t + sol.phi)

    length = quad(speed, 0.0, sol.theta_f, epsrel=1e-12, limit=400)[0]
    cost = quad(lambda t: speed(t) / float(sol.radius(t)) ** sol.exponent, 0.0, sol.theta_f,
                epsrel=1e-12, limit=400)[0]
    # the heading identity itself, checked by a finite-difference derivative of R(theta)
    t = 0.37 * sol.theta_f
    assert math.atan2(float(sol.radius(t)), drdtheta(t)) == pytest.approx(sol.k * t + sol.phi, abs=1e-5)
    return cost, length


def test_paper_examples():
    sym = g.single_threat(1.0, 1.0, 45 * DEG)
    assert sym.cost == pytest.approx(0.615920, abs=5e-7)  # Table 5.1
    assert sym.length == pytest.approx(1.322899, abs=5e-7)  # Table 5.1, Sec. 3.8.2
    assert math.sin(sym.phi) == pytest.approx(0.382683, abs=5e-7)  # Sec. 3.8.2
    assert g.single_threat(1.0, 10.0, 20 * DEG).length == pytest.approx(9.85108, abs=5e-6)  # Sec. 3.8.1


def test_cost_matches_eq_3_7():
    for r0, rf, th in [(1.0, 1.0, 45.0), (1.0, 3.0, 20.0), (2.0, 1.0, 50.0)]:
        sol = g.single_threat(r0, rf, th * DEG)
        a = th * DEG
        phi = math.atan2(r0**3 * math.sin(3 * a), rf**3 - r0**3 * math.cos(3 * a))  # Eq. 3.5, typed here
        assert sol.phi == pytest.approx(phi, abs=1e-15)  # observed 0
        eq37 = math.sin(3 * a) / (3 * r0**3 * math.sin(3 * a + phi))
        assert sol.cost == pytest.approx(eq37, rel=3e-14, abs=0.0)  # observed 2.9e-15; 10x


@pytest.mark.parametrize("exponent", [4, 2])
def test_random_cases_against_quadrature(exponent):
    rng = np.random.default_rng(exponent)
    limit = math.pi / (exponent - 1)
    for _ in range(40):
        r0, rf = rng.uniform(0.2, 5.0, size=2)
        theta_f = rng.uniform(0.01, 0.99) * limit
        sol = g.single_threat(r0, rf, theta_f, exponent)
        cost, length = _quadrature_cost_and_length(sol)
        # quadrature at epsrel 1e-12: observed 9.7e-14 (cost) and 4.4e-15 (length); 10x or more
        assert sol.cost == pytest.approx(cost, rel=1e-12, abs=0.0)
        assert sol.length == pytest.approx(length, rel=1e-13, abs=0.0)
        assert float(sol.radius(0.0)) == pytest.approx(r0, rel=2e-14, abs=0.0)  # observed 1.8e-15
        assert float(sol.radius(theta_f)) == pytest.approx(rf, rel=2e-14, abs=0.0)
        # the largest range by a bounded search of R(theta) (Eq. 3.46 / 4.21): observed 3.3e-16; 15x
        peak = minimize_scalar(lambda t: -float(sol.radius(t)), bounds=(0.0, theta_f), method="bounded",
                               options={"xatol": 1e-12})
        assert sol.r_max == pytest.approx(max(-peak.fun, r0, rf), rel=5e-15, abs=0.0)


def test_elliptic_length_branches_and_symmetry():
    rising = g.single_threat(1.0, 10.0, 20 * DEG)  # monotone: 3 theta_f + phi <= pi/2
    assert 3 * rising.theta_f + rising.phi <= math.pi / 2
    unimodal = g.single_threat(1.0, 1.5, 40 * DEG)
    assert 3 * unimodal.theta_f + unimodal.phi > math.pi / 2
    for sol in (rising, unimodal):
        # observed 1.2e-15 against quadrature, 2.2e-16 backwards; 10x
        assert sol.length == pytest.approx(_quadrature_cost_and_length(sol)[1], rel=1.2e-14, abs=0.0)
        backwards = g.single_threat(sol.rf, sol.r0, sol.theta_f)
        assert backwards.length == pytest.approx(sol.length, rel=2e-15, abs=0.0)
        assert backwards.cost == pytest.approx(sol.cost, rel=2e-15, abs=0.0)


def test_radial_segment():
    out = g.single_threat(1.0, 4.0, 0.0)
    assert out.length == 3.0 and out.phi == 0.0
    assert out.cost == pytest.approx((1.0 - 4.0**-3) / 3.0, rel=1e-14, abs=0.0)  # Eq. 3.44
    inward = g.single_threat(4.0, 1.0, 0.0, exponent=2)
    assert inward.phi == math.pi and inward.cost == pytest.approx(0.75, rel=1e-15, abs=0.0)  # 1/1 - 1/4


def test_no_optimum_at_and_beyond_60_degrees():
    for th in (60.0, 75.0, 180.0):
        with pytest.raises(g.NoOptimalPathError) as info:
            g.single_threat(1.0, 2.0, th * DEG)
        message = str(info.value)
        assert f"{th:.3f} deg" in message and "Theorem 3.3.1" in message and "max_length" in message
        assert info.value.infimum_cost == pytest.approx((1.0 + 2.0**-3) / 3.0, rel=1e-15, abs=0.0)  # Eq. 3.45
        assert isinstance(info.value, ValueError)
    with pytest.raises(g.NoOptimalPathError, match="Theorem 4.2.1"):
        g.single_threat(1.0, 2.0, math.pi, exponent=2)


def test_costs_approach_go_around_value():
    infimum = (1.0 + 2.0**-3) / 3.0  # Eq. 3.45 by hand
    assert g.go_around_cost(1.0, 2.0) == pytest.approx(infimum, rel=1e-15, abs=0.0)
    assert g.go_around_cost(1.0, 2.0, exponent=2) == pytest.approx(1.5, rel=1e-15, abs=0.0)  # 1/1 + 1/2
    gaps = [infimum - g.single_threat(1.0, 2.0, (60.0 - d) * DEG).cost for d in (1.0, 0.1, 0.01, 0.001)]
    assert all(gap > 0 for gap in gaps)
    assert all(b < a for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] < 1e-6 * infimum


def test_passive_sensor_is_circumcircle_arc():
    sol = g.single_threat(2.0, 3.0, 100 * DEG, exponent=2)
    theta = np.linspace(0.0, sol.theta_f, 50)
    pts = np.stack([sol.radius(theta) * np.cos(theta), sol.radius(theta) * np.sin(theta)], axis=1)
    # circle through origin, start and goal: fit the centre from three points, check all others
    a, b = np.array([2.0, 0.0]), 3.0 * np.array([math.cos(sol.theta_f), math.sin(sol.theta_f)])
    centre = np.linalg.solve(2 * np.array([a, b]), [a @ a, b @ b])
    # observed 8.9e-16, 0 and 0; 10x or more
    np.testing.assert_allclose(np.hypot(*(pts - centre).T), np.hypot(*centre), rtol=1e-14)
    chord = math.dist(a, b)
    assert sol.cost == pytest.approx(chord / (2.0 * 3.0), rel=1e-14, abs=0.0)  # Eq. 4.18
    assert sol.length == pytest.approx(sol.theta_f * chord / math.sin(sol.theta_f), rel=1e-14, abs=0.0)  # Eq. 4.14


def test_bad_arguments():
    with pytest.raises(ValueError, match="r0"):
        g.single_threat(0.0, 1.0, 0.1)
    with pytest.raises(ValueError, match=r"\[0, pi\]"):
        g.single_threat(1.0, 1.0, 4.0)
    with pytest.raises(ValueError, match="exponent"):
        g.single_threat(1.0, 1.0, 0.1, exponent=3)


def test_symmetric_passive_cost_is_2_sin_not_eq_4_20():
    """Eq. 4.20 prints J = 2 tan(theta_f/2)/Ro for Ro = Rf; quadrature says 2 sin(theta_f/2)/Ro.

    The general Eq. 4.18 (chord / (Ro Rf)) is right and gives 2 sin(theta_f/2)/Ro; the last step
    of the proof of Remark 4.2.5 turns sqrt(2 - 2 cos) into 2 tan instead of 2 sin.
    """
    for th in (30.0, 90.0, 150.0):
        sol = g.single_threat(2.0, 2.0, th * DEG, exponent=2)
        by_quadrature, _ = _quadrature_cost_and_length(sol)
        assert by_quadrature == pytest.approx(2 * math.sin(th * DEG / 2) / 2.0, rel=2e-15, abs=0.0)  # observed 2.2e-16
        assert abs(by_quadrature - 2 * math.tan(th * DEG / 2) / 2.0) > 1e-3


@pytest.mark.parametrize("exponent", [4, 2])
@pytest.mark.parametrize("theta_f", [1e-9, 1e-6, 1e-4, 2e-3])
@pytest.mark.parametrize("rf", [0.5, 3.0])
def test_nearly_radial_paths_keep_their_digits(exponent, theta_f, rf):
    """Small angles, where sin(phi) and the elliptic form lose digits: against the dense polyline."""
    sol = g.single_threat(1.0, rf, theta_f, exponent)
    r, theta = sol.polar_points(np.linspace(0.0, 1.0, 20001))
    xy = np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)
    # a nearly straight curve: its dense polyline is within 5.6e-13 (length), 2.5e-13 (cost); 10x
    assert sol.length == pytest.approx(g.path_length(xy), rel=6e-12, abs=0.0)
    assert sol.cost == pytest.approx(g.path_exposure(xy, g.Radar(0, 0) if exponent == 4 else g.PassiveSensor(0, 0)),
                                     rel=3e-12, abs=0.0)
    np.testing.assert_allclose(sol.radius(theta), r, rtol=1e-14)  # observed 1.1e-15


@pytest.mark.parametrize("rf, tolerance", [
    # observed: 1.1e-16, 2.5e-16, 0, 1.1e-16, 1.8e-15, 8.6e-13 (the integrand peaks sharply at the
    # far end when rf >> r0); 2x each. Default quadrature tolerances would give 4e-8 at rf = 0.02.
    (0.02, 5e-16), (0.1, 5e-16), (0.5, 5e-16), (2.0, 5e-16), (10.0, 4e-15), (50.0, 2e-12)])
def test_a_radial_radar_path_is_as_long_as_the_range_change(rf, tolerance):
    # theta_f = 1e-9 rad: the optimum is the radial segment up to O(theta_f**2) = 1e-18 relative,
    # so its length is |rf - r0| (the nearly-radial branch integrates |dz| in the w plane)
    solution = g.single_threat(1.0, rf, 1e-9, exponent=4)
    assert solution.length == pytest.approx(abs(rf - 1.0), rel=tolerance, abs=0.0)
