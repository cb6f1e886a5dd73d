"""guidance.analysis.two_radar: go between or go around two radars (Sec. 6.3.1, App. C, Table 6.1)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from rosefly import guidance as g
from rosefly.guidance.analysis import two_radar as tr
from rosefly.guidance.planners.extremal import plan_extremal
from rosefly.guidance.plan import polyline_plan

from test_extremal import _stationarity

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

QUAD = {"epsabs": 0.0, "epsrel": 1e-13, "limit": 400}


def _line_cost(p0, p1, threats):
    """Exposure of a segment by adaptive quadrature in Cartesian coordinates."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.hypot(*(p1 - p0)))
    return quad(lambda t: sum(float(th.rate(p0 + t * (p1 - p0))) for th in threats) * length, 0.0, 1.0, **QUAD)[0]


def _circle_cost(circle, t0, t1):
    """Exposure along the Apollonius circle by quadrature of x(t), y(t) and |(x', y')| in Cartesian coordinates."""
    threats = circle.threats()

    def integrand(t):
        x = circle.centre + circle.radius * math.cos(t)
        y = circle.radius * math.sin(t)
        speed = math.hypot(-circle.radius * math.sin(t), circle.radius * math.cos(t))
        return sum(float(th.rate((x, y))) for th in threats) * speed
    return quad(integrand, t0, t1, **QUAD)[0]


# --- equal powers ---------------------------------------------------------------------------

@pytest.mark.parametrize("theta_o, theta_f", [(0.1, 0.2), (0.4, 0.4), (1.2, 0.3), (0.0, 1.4)])
def test_bisector_costs_by_quadrature(theta_o, theta_f):
    a = 0.5
    threats = (g.Radar(0.0, a), g.Radar(0.0, -a))
    between, around = tr.bisector_costs(theta_o, theta_f, a)
    start, goal = (-a * math.tan(theta_o), 0.0), (a * math.tan(theta_f), 0.0)
    assert between == pytest.approx(_line_cost(start, goal, threats), rel=1e-12, abs=0.0)
    far = 1e4   # the tails beyond 1e4 add 2 / (3 x**3) = 7e-13: negligible at 1e-9
    tails = _line_cost((-far, 0.0), start, threats) + _line_cost(goal, (far, 0.0), threats)
    assert around == pytest.approx(tails, rel=1e-9, abs=0.0)
    # Corollary 6.3.1 (a = 1/2): D < 1 exactly when J_between < 4 pi
    assert (tr.decision_variable(theta_o, theta_f) < 1.0) == (between < 4.0 * math.pi)


def test_lemma_6_3_1_critical_angle():
    x = tr.critical_angle(1.0)
    assert math.degrees(x) == pytest.approx(47.6535, abs=5e-5)   # the transcript's four digits
    a = 0.5
    threats = (g.Radar(0.0, a), g.Radar(0.0, -a))
    end = a * math.tan(x / 2.0)
    between = _line_cost((-end, 0.0), (end, 0.0), threats)
    assert between == pytest.approx(math.pi / (2.0 * a**3), rel=1e-12, abs=0.0)   # half the whole line
    assert tr.decision_variable(x / 2.0, x / 2.0) == pytest.approx(1.0, rel=1e-12, abs=0.0)
    assert tr.decision_variable(0.9 * x / 2, 0.9 * x / 2) < 1.0 < tr.decision_variable(1.1 * x / 2, 1.1 * x / 2)


# --- unequal powers: the Apollonius circle ------------------------------------------------

@pytest.mark.parametrize("alpha", [1.5, 2.0, 4.0, 10.0, 100.0])
def test_apollonius_circle_has_equal_rates_and_eq_6_40(alpha):
    circle = tr.apollonius_circle(alpha, separation=1.7)
    t = np.linspace(0.0, 2.0 * math.pi, 37)
    p = circle.point(t)
    strong, weak = circle.threats()
    assert np.allclose(strong.rate(p), weak.rate(p), rtol=1e-12, atol=0.0)
    assert np.allclose(np.hypot(*(p - weak.position).T), circle.range_to_weaker(t), rtol=1e-13, atol=0.0)


@pytest.mark.parametrize("alpha, t0, t1", [(2.0, 0.3, 2.9), (3.0, 2.0, 4.5), (4.0, 0.0, 2 * math.pi),
                                           (10.0, 3.0, 3.3), (2.5, 5.0, 5.0 + 2 * math.pi), (1.2, -1.0, 4.0)])
def test_arc_cost_by_cartesian_quadrature(alpha, t0, t1):
    circle = tr.apollonius_circle(alpha)
    assert tr.arc_cost(t0, t1, alpha) == pytest.approx(_circle_cost(circle, t0, t1), rel=1e-11, abs=0.0)


def test_table_6_1_recomputed_and_the_transcripts_values_traced():
    transcript = {2.0: 14.37, 3.0: 21.91, 4.0: 27.05, 10.0: 43.40}
    for alpha, wrong in transcript.items():
        circle = tr.apollonius_circle(alpha)
        theta_c = tr.critical_angle(alpha)
        phi = theta_c / 2.0
        # at the critical angle between and around cost the same, by Cartesian quadrature
        between = _circle_cost(circle, math.pi - phi, math.pi + phi)
        around = _circle_cost(circle, math.pi + phi, 3.0 * math.pi - phi)
        assert between == pytest.approx(around, rel=1e-11, abs=0.0)
        # the transcript's angle is not the break-even one: between costs more than around there
        phi_t = math.radians(wrong) / 2.0
        assert _circle_cost(circle, math.pi - phi_t, math.pi + phi_t) > 1.2 * _circle_cost(
            circle, math.pi + phi_t, 3.0 * math.pi - phi_t)
        # ... and it is what the polar element about radar 2, sqrt(R**2 + R'**2) dtheta with theta
        # at the centre, gives (the transcript's error): to its 4 digits.
        r2 = circle.range_to_weaker
        dr = lambda t: (r2(t + 1e-6) - r2(t - 1e-6)) / 2e-6  # noqa: E731
        f = lambda t: math.sqrt(r2(t) ** 2 + dr(t) ** 2) / r2(t) ** 4  # noqa: E731
        full = quad(f, 0.0, 2.0 * math.pi, limit=200)[0]
        half = brentq(lambda p: quad(f, math.pi - p, math.pi + p, limit=200)[0] - full / 2, 1e-6, math.pi - 1e-6)
        assert math.degrees(2.0 * half) == pytest.approx(wrong, abs=0.006)
    assert [round(math.degrees(tr.critical_angle(a)), 4) for a in transcript] == [8.8211, 14.1028, 17.9424, 30.8626]


def test_critical_angle_symmetric_in_the_ratio_and_bad_input():
    assert tr.critical_angle(0.25) == tr.critical_angle(4.0)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(g.PlanningError, match="power_ratio"):
            tr.critical_angle(bad)
    with pytest.raises(g.PlanningError, match="power_ratio must be > 1"):
        tr.apollonius_circle(1.0)
    with pytest.raises(g.PlanningError, match="theta_b"):
        tr.decision_variable_unequal(1.0, 0.5, 2.0)


@pytest.mark.parametrize("alpha", [2.0, 10.0])
def test_break_even_locus_fig_6_17(alpha):
    for theta_b in (13 * math.pi / 12, 1.5 * math.pi, 1.9 * math.pi):
        theta_a = tr.break_even_angle(theta_b, alpha)
        assert tr.decision_variable_unequal(theta_a, theta_b, alpha) == pytest.approx(1.0, rel=1e-9, abs=0.0)
        # D falls as A approaches the point between the radars (Fig. 6.15)
        assert tr.decision_variable_unequal(0.5 * theta_a, theta_b, alpha) > 1.0
        assert tr.decision_variable_unequal(0.5 * (theta_a + math.pi), theta_b, alpha) < 1.0


# --- the Voronoi edge as an extremal ------------------------------------------------------

def _normal_log_rate_derivative(threats, point, normal, h=1e-6):
    rate = lambda p: sum(float(t.rate(p)) for t in threats)  # noqa: E731
    return (math.log(rate(point + h * normal)) - math.log(rate(point - h * normal))) / (2 * h)


def test_bisector_satisfies_euler_lagrange_and_apollonius_circle_does_not():
    # Euler-Lagrange: curvature vector = the normal gradient of ln G (kappa_n = d ln G / dn).
    bisector = (g.Radar(0.0, 0.5), g.Radar(0.0, -0.5))
    for x in (-2.0, -0.3, 0.0, 0.7):
        assert abs(_normal_log_rate_derivative(bisector, np.array([x, 0.0]), np.array([0.0, 1.0]))) < 1e-8
    for alpha in (2.0, 4.0, 10.0):
        circle = tr.apollonius_circle(alpha)
        threats = circle.threats()
        for t in (0.0, 1.0, math.pi, 4.0):
            outward = np.array([math.cos(t), math.sin(t)])
            d = _normal_log_rate_derivative(threats, circle.point(t), outward)
            # the circle bends towards its centre with curvature 1/r, an extremal would need
            # -d ln G/dn = 1/r; it is 2/r (observed to 1e-9)
            assert d * circle.radius == pytest.approx(-2.0, rel=1e-6, abs=0.0)


def test_bvp_on_the_apollonius_arc_leaves_it_and_costs_less():
    circle = tr.apollonius_circle(4.0)
    threats = circle.threats()
    t = np.linspace(math.pi - 0.6, math.pi + 0.6, 2049)
    arc = circle.point(t)
    e = plan_extremal(tuple(arc[0]), tuple(arc[-1]), threats, guess=arc)
    off = np.max(np.abs(np.hypot(*(e.path - [circle.centre, 0.0]).T) - circle.radius))
    assert off > 1e-2 * circle.radius        # observed 0.025 (r = 1.41)
    arc_cost = tr.arc_cost(t[0], t[-1], 4.0)
    assert e.cost < (1.0 - 2e-3) * arc_cost  # observed 0.51 % less
    residual, scale = _stationarity(e, 0.0)   # a true extremal: the exact first variation vanishes
    assert np.max(np.abs(residual) / scale) < 1e-4   # observed 1.0e-5 (O(h**2) at 2048 samples)
    # The arc is not stationary: its exact first variation per unit G is kappa + d ln G/dn = 1/r - 2/r
    residual, scale = _stationarity(polyline_plan(arc, threats, "arc"), 0.0)
    assert np.allclose(np.abs(residual) / scale, 1.0 / circle.radius, rtol=1e-5, atol=0.0)   # observed 1.3e-6


# --- between and around with a length (Figs. 6.11, 6.12) -----------------------------------

def test_class_cost_length_curves_fig_6_12():
    threats = (g.Radar(0.0, 0.0), g.Radar(1.0, 0.0))
    start, goal = (-0.5, 0.0), (0.5, 0.5)
    # The straight segment (the around class at lambda -> inf): 138.144 by quadrature (the transcript
    # says 145.782 and a length of sqrt(2)/2; the segment is sqrt(5)/2 long).
    assert g.path_exposure(np.array([start, goal]), threats) == pytest.approx(
        _line_cost(start, goal, threats), rel=1e-12, abs=0.0)
    around_guess = np.array([start, (-0.45, 0.4), goal])
    between_guess = np.array([start, (-0.3, -0.4), (0.3, -0.4), (0.5, 0.0), goal])
    lengths = np.array([1.5, 2.0, 3.0, 4.5])
    around = tr.class_cost_length_curve(start, goal, threats, around_guess, lengths)
    between = tr.class_cost_length_curve(start, goal, threats, between_guess, lengths)
    assert np.all(around.costs < between.costs)          # Fig. 6.12: around wins at every length
    assert np.all(np.diff(around.costs) < 0) and np.all(np.diff(between.costs) < 0)
    assert np.all(around.lambdas > 0) and np.all(between.lambdas > 0)
    for curve, side in ((around, 1.0), (between, -1.0)):
        for p in curve.plans:   # the class: above (around) or below (between) radar 1 where x = 0
            near = np.abs(p.path[:, 0]) < 2e-3
            assert np.all(side * p.path[near, 1] > 0.0)
    # lambda = -dJ/dL: against a central difference of the costs of two extremals
    h = 1e-3
    pair = tr.class_cost_length_curve(start, goal, threats, around.plans[1].path, [2.0 - h, 2.0 + h])
    slope = -(pair.costs[1] - pair.costs[0]) / (2 * h)
    assert around.lambdas[1] == pytest.approx(slope, rel=1e-4, abs=0.0)    # observed 2e-6
    # the around member at L = 2 against the direct method
    direct = g.plan_direct(start, goal, threats, length=2.0)
    assert around.costs[1] == pytest.approx(direct.cost, rel=1e-6, abs=0.0)
