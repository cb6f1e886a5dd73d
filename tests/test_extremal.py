"""guidance.planners.extremal: the Euler-Lagrange extremal of the exposure to several threats (a BVP)."""

import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.exposure import segment_exposure_gradient
from rosefly.guidance.planners.extremal import plan_extremal, solve_extremal
from rosefly.guidance.plan import polyline_plan

from quadrature import quadrature_exposure

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

TWO = (g.Radar(0.0, 0.0), g.Radar(1.0, 0.0))
# The dissertation's two-radar problem (Fig. 6.7): it needs a length limit to have a minimiser.
A, B = (-0.5, -0.5), (0.5, 0.5)
AROUND = np.array([A, (-0.7, 0.0), (-0.3, 0.6), B])  # west of radar 1: both radars on the right
BEND = np.array([A, (0.2, -0.6), (0.6, 0.1), B])     # below radar 1, then between the radars


def _stationarity(plan, multiplier):
    """Normal components of the gradient of the exact polyline functional ``J + lambda L`` at the interior
    vertices, per unit length (independent of the BVP: the closed-form segment integrals), and the scale
    ``G`` it is measured against."""
    p = plan.path
    grad = np.zeros_like(p)
    for t in plan.threats:
        _, da, db = segment_exposure_gradient(p[:-1], p[1:], t)
        grad[:-1] += da
        grad[1:] += db
    d = np.diff(p, axis=0)
    seg = np.hypot(*d.T)
    tau = d / seg[:, None]
    grad[:-1] -= multiplier * tau
    grad[1:] += multiplier * tau
    t_mid = tau[:-1] + tau[1:]
    normal = np.stack([-t_mid[:, 1], t_mid[:, 0]], axis=1) / np.hypot(*t_mid.T)[:, None]
    h = 0.5 * (seg[:-1] + seg[1:])
    rate = sum(t.rate(p[1:-1]) for t in plan.threats)
    return np.sum(grad[1:-1] * normal, axis=1) / h, rate + multiplier


def test_length_constrained_two_radars_matches_direct():
    direct = g.plan_direct(A, B, TWO, max_length=2.0)
    for guess in (direct.path, AROUND):
        e = plan_extremal(A, B, TWO, guess=guess, max_length=2.0)
        assert e.solution.constrained and e.length == pytest.approx(2.0, rel=1e-12, abs=0.0)
        # observed 2.4e-7 (the 2048-chord polylines of both): 4x
        assert e.cost == pytest.approx(direct.cost, rel=1e-6, abs=0.0)
        assert e.details["lambda"] == pytest.approx(direct.details["lambda"], rel=1e-4, abs=0.0)  # observed 2e-6
        assert e.cost == pytest.approx(quadrature_exposure(e.path, TWO), rel=1e-12, abs=0.0)
        assert np.max(np.hypot(*(e.point_at(direct.arc_length) - direct.path).T)) < 1e-4
    # From a guess between the radars, the extremal of that class: a local optimum, dearer.
    between = plan_extremal(A, B, TWO, guess=BEND, max_length=2.0)
    assert between.cost > 1.5 * direct.cost
    assert np.min(between.path[:, 1][np.abs(between.path[:, 0]) < 1e-2]) < 0.0   # passes below radar 1


def test_extremal_is_stationary_for_the_exact_polyline_functional():
    worst = []
    for samples in (256, 512, 1024):
        e = plan_extremal(A, B, TWO, guess=BEND, length=1.8, samples=samples, tol=1e-10)
        residual, scale = _stationarity(e, e.details["lambda"])
        worst.append(float(np.max(np.abs(residual) / scale)))
    # The continuum extremal makes the discrete first variation O(h**2) (observed 1.3e-4, 3.3e-5,
    # 8.3e-6 of G + lambda): a ratio of 4 per halving, 3.5 allowed (at tol = 1e-8 the BVP's own
    # error stops it near 1e-5).
    assert worst[0] / worst[1] > 3.5 and worst[1] / worst[2] > 3.5 and worst[2] < 1.2e-5
    # ... while the initial guess is far from stationary.
    residual_guess, scale_guess = _stationarity(polyline_plan(BEND, TWO, "guess"), e.details["lambda"])
    assert np.max(np.abs(residual_guess) / scale_guess) > 1e-2


def test_unequal_powers_exact_length_matches_direct():
    threats = (g.Radar(0.0, 0.0, power=3.0), g.Radar(1.2, 0.3))
    start, goal = (-0.6, -0.4), (0.9, 0.9)
    direct = g.plan_direct(start, goal, threats, max_length=2.1)
    e = plan_extremal(start, goal, threats, guess=direct.path, length=2.1)
    assert direct.length == pytest.approx(2.1, rel=1e-7, abs=0.0)   # the fuel limit is active
    assert e.cost == pytest.approx(direct.cost, rel=1e-6, abs=0.0)


def test_vanishing_second_radar_gives_the_single_radar_optimum():
    start = (1.0, 0.0)
    goal = (1.5 * math.cos(0.7), 1.5 * math.sin(0.7))
    closed = g.single_threat(1.0, 1.5, 0.7, 4)
    errors = []
    for power in (1e-2, 1e-4, 1e-9):
        e = plan_extremal(start, goal, (g.Radar(0.0, 0.0), g.Radar(1.0, -1.0, power=power)))
        assert not e.solution.constrained
        errors.append(e.cost / closed.cost - 1.0)
        # length against the closed form's: |dL| scales with the power too
        assert abs(e.length / closed.length - 1.0) < 3.0 * power + 1e-7
    # The excess falls with the power (observed 1.16e-2, 1.17e-4, 6e-8: the last the chord error)
    assert 0.5e-2 < errors[0] < 2e-2 and 0.5e-4 < errors[1] < 2e-4 and abs(errors[2]) < 2e-7


def test_passive_sensor_free_extremal_matches_closed_form():
    goal = (1.2 * math.cos(2.0), 1.2 * math.sin(2.0))
    closed = g.single_threat(1.0, 1.2, 2.0, 2)
    e = plan_extremal((1.0, 0.0), goal, g.PassiveSensor(0.0, 0.0), guess=np.array([(1.0, 0.0), (0.3, 1.3), goal]))
    assert e.cost == pytest.approx(closed.cost, rel=1e-6, abs=0.0)  # observed 2.5e-7 (chords)


def test_physical_units_and_a_far_radar_change_nothing():
    start, goal = (10000.0, 0.0), (15000.0 * math.cos(0.7), 15000.0 * math.sin(0.7))
    alone = plan_extremal(start, goal, g.Radar(0.0, 0.0, power=2.0))
    far = plan_extremal(start, goal, (g.Radar(0.0, 0.0, power=2.0), g.Radar(1e7, 0.0, power=2.0)))
    closed = g.single_threat(10000.0, 15000.0, 0.7, 4)
    assert alone.cost == pytest.approx(2.0 * closed.cost, rel=2e-7, abs=0.0)
    assert far.cost == pytest.approx(alone.cost, rel=1e-9, abs=0.0)
    assert np.max(np.hypot(*(far.path - alone.path).T)) < 1e-3  # m


def test_mirror_symmetry():
    # The problem of Fig. 6.7 mirrored in the radar axis: the same threats, mirrored end points.
    up = plan_extremal(A, B, TWO, guess=AROUND, max_length=2.2)
    down = plan_extremal((A[0], -A[1]), (B[0], -B[1]), TWO, guess=AROUND * [1, -1], max_length=2.2)
    assert up.cost == pytest.approx(down.cost, rel=1e-9, abs=0.0)
    assert np.max(np.abs(up.path - down.path * [1, -1])) < 1e-7


def test_fuel_limit_inactive_gives_the_free_extremal():
    start, goal = (1.0, 0.0), (1.5 * math.cos(0.7), 1.5 * math.sin(0.7))
    threats = (g.Radar(0.0, 0.0), g.Radar(3.0, 0.0, power=0.1))
    free = plan_extremal(start, goal, threats)
    loose = plan_extremal(start, goal, threats, max_length=2.0 * free.length)
    tight = plan_extremal(start, goal, threats, max_length=0.99 * free.length)
    assert not loose.solution.constrained and loose.cost == pytest.approx(free.cost, rel=1e-9, abs=0.0)
    assert tight.solution.constrained and tight.details["lambda"] > 0.0 and tight.cost > free.cost


def test_length_equal_to_distance_is_the_straight_segment():
    threats = (g.Radar(0.0, 0.5), g.Radar(0.0, -0.5))
    p = plan_extremal((-1.0, 0.0), (1.0, 0.0), threats, length=2.0)
    assert np.max(np.abs(p.path[:, 1])) == 0.0
    assert p.solution.multiplier == math.inf
    assert p.cost == pytest.approx(quadrature_exposure(p.path, threats), rel=1e-12, abs=0.0)


def test_bisector_is_an_extremal_and_the_bvp_returns_to_it():
    threats = (g.Radar(0.0, 0.5), g.Radar(0.0, -0.5))
    guess = np.array([(-1.0, 0.0), (-0.3, 0.25), (0.3, -0.15), (1.0, 0.0)])
    e = plan_extremal((-1.0, 0.0), (1.0, 0.0), threats, guess=guess)
    assert np.max(np.abs(e.path[:, 1])) < 1e-9
    theta = math.atan(1.0 / 0.5)   # Eq. 6.27 with theta_o = theta_f
    assert e.cost == pytest.approx(8.0 * (2.0 * theta + math.sin(2.0 * theta)), rel=1e-9, abs=0.0)
    residual, scale = _stationarity(e, 0.0)
    assert np.max(np.abs(residual) / scale) < 5e-8   # observed 7e-9 (the path's 1e-10 noise)


@pytest.mark.parametrize("kwargs, field", [({"length": 1.0}, "length"), ({"max_length": 0.5}, "max_length"),
                                           ({"max_range": 3.0}, "max_range")])
def test_bad_constraints(kwargs, field):
    with pytest.raises(g.PlanningError) as info:
        plan_extremal(A, B, TWO, guess=BEND, **kwargs)
    assert info.value.field == field


def test_bad_guess_and_no_minimiser():
    with pytest.raises(g.PlanningError, match="guess must run from start to goal"):
        solve_extremal(A, B, TWO, guess=np.array([A, (0.0, 3.0)]))
    with pytest.raises(g.PlanningError, match=r"\(N, 2\)"):
        solve_extremal(A, B, TWO, guess=np.zeros(3))
    with pytest.raises(g.PlanningError, match="passes through a threat"):
        solve_extremal(A, B, TWO, max_length=2.0)   # the straight default guess runs through radar 1
    with pytest.raises(g.PlanningError, match="samples must be an integer"):
        solve_extremal(A, B, TWO, guess=BEND, samples="many")
    # One radar beyond 60 deg, no length: no minimiser (Theorem 3.3.1): the BVP diverges, said so.
    goal = (math.cos(1.6), math.sin(1.6))
    with pytest.raises(g.PlanningError, match="no minimiser"):
        solve_extremal((1.0, 0.0), goal, (g.Radar(0.0, 0.0), g.Radar(5.0, 5.0, power=1e-6)),
                       guess=np.array([(1.0, 0.0), (1.0, 1.0), goal]))
