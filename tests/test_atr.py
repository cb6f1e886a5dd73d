"""guidance.missions.atr against independent computations: quadrature (scipy.integrate.quad) of the
integrands written from Eq. 7.1 line by line, and a dense grid search for the maximisers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rosefly.guidance.missions import atr

# Table 7.1 of the transcript: b/a, Delta* (deg).
TABLE_7_1 = [(1, 0.0), (2, 26.0180), (3, 37.8579), (4, 44.4394), (5, 48.5994), (6, 57.3850)]


def rho_eq_7_1(theta: float, a: float, b: float) -> float:
    """Eq. 7.1 as printed, four lines on [0, 2 pi)."""
    t = theta % (2 * math.pi)
    if t <= math.pi / 2:
        return (a * math.cos(t) + b * math.sin(t)) / (a + b)
    if t <= math.pi:
        return (-a * math.cos(t) + b * math.sin(t)) / (a + b)
    if t <= 3 * math.pi / 2:
        return (-a * math.cos(t) - b * math.sin(t)) / (a + b)
    return (a * math.cos(t) - b * math.sin(t)) / (a + b)


def j_quad(delta: float, a: float, b: float, model: str) -> float:
    """J(Delta) of Eq. 7.7 by adaptive quadrature."""
    def r2(t):
        if model == "transcript":
            return (a * math.cos(t) + b * math.sin(t)) / (a + b)
        return rho_eq_7_1(t, a, b)

    def f(t):
        r1 = rho_eq_7_1(t, a, b)
        q = r2(t + delta)
        return r1 + q - r1 * q
    pts = [math.pi / 2 - delta] if 0 < delta < math.pi / 2 else None
    return quad(f, 0.0, math.pi / 2, points=pts, epsabs=1e-13, epsrel=1e-13)[0]


def argmax_grid(a: float, b: float, model: str) -> float:
    """Maximiser of the quadrature J: a 0.05 deg grid, then a 1e-5 deg grid about the best point."""
    g = np.radians(np.arange(0.0, 90.0 + 1e-9, 0.05))
    k = int(np.argmax([j_quad(d, a, b, model) for d in g]))
    fine = np.linspace(g[max(k - 1, 0)], g[min(k + 1, len(g) - 1)], 2001)
    return float(fine[int(np.argmax([j_quad(d, a, b, model) for d in fine]))])


def test_rho_matches_eq_7_1_in_every_quadrant_and_any_side_order():
    rng = np.random.default_rng(1)
    for a, b in [(3.0, 1.0), (1.0, 3.0), (2.0, 2.0)]:
        th = rng.uniform(-4 * math.pi, 4 * math.pi, 500)
        want = [rho_eq_7_1(t, a, b) for t in th]
        assert atr.rho(th, a, b) == pytest.approx(want, rel=1e-14, abs=0.0)
        # The maximum (Eq. 7.4) by a dense search.
        g = np.linspace(0, math.pi / 2, 200001)
        best = g[np.argmax(atr.rho(g, a, b))]
        assert atr.max_probability_aspect(a, b) == pytest.approx(best, abs=1e-5)
        assert float(atr.rho(best, a, b)) == pytest.approx(math.hypot(a, b) / (a + b), rel=1e-10)


def test_probability_of_independent_looks_eq_7_5():
    r = [0.3, 0.6, 0.5]
    # By enumeration of the 2**3 outcomes: classified unless every look fails.
    fail = 1.0
    for p in r:
        fail *= 1 - p
    assert atr.classification_probability(r) == pytest.approx(1 - fail, rel=1e-15)
    assert atr.classification_probability(r[:2]) == pytest.approx(r[0] + r[1] - r[0] * r[1], rel=1e-15)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        atr.classification_probability([1.2])


@pytest.mark.parametrize("model", atr.MODELS)
@pytest.mark.parametrize("a,b", [(1.0, 2.0), (1.0, 5.0), (3.0, 1.0), (1.0, 1.0)])
def test_two_look_cost_against_quadrature(model, a, b):
    for d in np.radians([0.0, 10.0, 26.0, 45.0, 70.0, 90.0]):
        # Gauss-Legendre on smooth pieces / the closed form reproduce quad to its tolerance.
        assert float(atr.two_look_cost(d, a, b, model=model)) == pytest.approx(j_quad(d, a, b, model), rel=1e-12)


def test_table_7_1_recomputed_one_row_does_not_match_eq_7_8():
    """Every row by the numerical maximiser; the b/a = 6 row (57.3850) is Eq. 7.8 at b/a = 10."""
    mismatched = []
    for r, table_deg in TABLE_7_1:
        num = math.degrees(argmax_grid(1.0, float(r), "transcript"))
        eq = math.degrees(atr.second_look_angle(1.0, float(r)))
        # Grid step 4.5e-7 deg; the maximum is flat, so the argmax of J is known to ~1e-4 deg
        # (J'' ~ 0.1 and quad's 1e-13: sqrt(2e-13/0.1) rad = 8e-5 deg).
        assert eq == pytest.approx(num, abs=3e-4)
        if abs(table_deg - eq) > 1e-4:  # the table has four decimals
            mismatched.append(r)
    assert mismatched == [6]
    assert math.degrees(atr.second_look_angle(1.0, 6.0)) == pytest.approx(51.4596, abs=1e-4)
    assert math.degrees(atr.second_look_angle(1.0, 10.0)) == pytest.approx(57.3850, abs=1e-4)


@pytest.mark.parametrize("a,b", [(1.0, 2.0), (1.0, 4.0), (1.0, 1.0), (2.0, 1.0)])
def test_piecewise_optimum_by_search(a, b):
    num = argmax_grid(a, b, "piecewise")
    got = atr.second_look_angle(a, b, model="piecewise")
    # The square's J is flat to 1e-13 over ~1e-6 rad about 45 deg.
    assert got == pytest.approx(num, abs=2e-5)
    # And the two models differ: the transcript's penalises looks past pi/2.
    assert atr.second_look_angle(a, b, model="piecewise") > atr.second_look_angle(a, b) + 0.1


def test_a_greater_than_b_transcript_optimum_is_zero():
    d = np.radians(np.linspace(0.0, 90.0, 901))
    j = [j_quad(x, 3.0, 1.0, "transcript") for x in d]
    assert int(np.argmax(j)) == 0
    assert atr.second_look_angle(3.0, 1.0) == 0.0


def test_feedback_strategy_and_fig_7_5_by_quadrature():
    for r in [0.25, 1.0, 2.0, 7.0]:
        a, b = 1.0, r
        best = math.hypot(a, b) / (a + b)

        def p(theta):
            d = atr.feedback_second_look(theta, a, b)
            r1, r2 = rho_eq_7_1(theta, a, b), rho_eq_7_1(theta + d, a, b)
            assert r2 == pytest.approx(best, rel=1e-14)
            return r1 + r2 - r1 * r2
        avg = quad(p, 0.0, math.pi / 2, epsabs=1e-13)[0] / (math.pi / 2)
        assert float(atr.two_look_probability(r)) == pytest.approx(avg, rel=1e-12)
    assert float(atr.two_look_probability(1e9)) == pytest.approx(1.0, abs=1e-8)  # P(inf) = 1


def test_feedback_turn_is_the_smallest():
    a, b = 1.0, 2.0
    for th in np.linspace(-3, 3, 61):
        d = atr.feedback_second_look(th, a, b)
        grid = np.linspace(-math.pi, math.pi, 72001)
        ok = np.isclose(atr.rho(th + grid, a, b), math.hypot(a, b) / (a + b), rtol=0, atol=1e-9)
        assert abs(d) <= np.min(np.abs(grid[ok])) + 1e-4


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="sides"):
        atr.rho(0.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="model"):
        atr.second_look_angle(1.0, 2.0, model="nope")
    with pytest.raises(ValueError, match="delta"):
        atr.two_look_cost(2.0, 1.0, 2.0)
