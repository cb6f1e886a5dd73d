"""The keep-in closed form (guidance.planners.keep_in) against an independent direct optimisation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from rosefly import guidance as g
from rosefly.guidance.planners.keep_in import plan_keep_in, tangent_angle


def _bounded_optimum(r0: float, rf: float, theta_f: float, threat: g.Threat, max_range: float, segments: int) -> float:
    """Independent check: a polyline at equal polar angles, its log-ranges bounded by log(max_range),
    minimising the exact polyline exposure with its exact gradient (L-BFGS-B, box bounds only: no
    rosefly planner)."""
    theta = np.linspace(0.0, theta_f, segments + 1)

    def path(log_r):
        r = np.concatenate([[r0], np.exp(log_r), [rf]])
        return np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)

    scale = max_range ** (threat.exponent - 1)

    def cost_and_gradient(log_r):
        p = path(log_r)
        value, d_start, d_end = g.segment_exposure_gradient(p[:-1], p[1:], threat)
        d_point = np.zeros_like(p)
        d_point[:-1] += d_start
        d_point[1:] += d_end
        # d p / d log r = p at each interior vertex
        return float(np.sum(value)) * scale, np.sum(d_point[1:-1] * p[1:-1], axis=1) * scale

    guess = np.full(segments - 1, math.log(0.9 * max_range))
    result = minimize(cost_and_gradient, guess, jac=True, method="L-BFGS-B",
                      bounds=[(math.log(0.01 * max_range), math.log(max_range))] * guess.size,
                      options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 20000, "maxfun": 200000})
    assert result.success, result.message
    return float(result.fun) / max_range ** (threat.exponent - 1)


@pytest.mark.parametrize("threat, r0, rf, theta_f_deg, max_range", [
    (g.Radar(0.0, 0.0), 1.0, 1.0, 130.0, 2.0),     # radar_130_max_range's geometry, in units of 10 km
    (g.Radar(0.0, 0.0), 1.0, 1.5, 100.0, 2.5),
    (g.PassiveSensor(0.0, 0.0), 1.0, 1.2, 200.0, 1.6),  # passive: beyond 180 deg no optimum without it
])
def test_the_closed_form_is_the_bounded_optimum(threat, r0, rf, theta_f_deg, max_range):
    theta_f = math.radians(theta_f_deg)
    start, goal = (r0, 0.0), (rf * math.cos(theta_f), rf * math.sin(theta_f))
    if theta_f_deg > 180.0:  # the short way round is the other sense: mirror the goal
        goal = (rf * math.cos(theta_f), -rf * math.sin(theta_f))
        theta_f = 2 * math.pi - theta_f
    p = plan_keep_in(start, goal, threat, max_range=max_range)
    assert p.method == "keep-in" and p.converged
    assert np.max(np.hypot(*p.path.T)) <= max_range * (1 + 1e-12)  # chords inside the circle
    coarse, fine = (_bounded_optimum(r0, rf, theta_f, threat, max_range, m) for m in (128, 256))
    extrapolated = (4.0 * fine - coarse) / 3.0  # polyline error ~ 1/m**2
    assert fine > p.cost
    # observed -6.9e-8 and -8.2e-8 (radar), -3.8e-8 (passive, at 160 deg): the extrapolation's error at
    # N = 128 and 256; the plan's chords of 5e-4 rad sit ~1e-8 above the curve
    assert p.cost == pytest.approx(extrapolated, rel=5e-7, abs=0.0)


def test_radar_130_max_range_is_planned_in_closed_form_and_beats_the_direct_method():
    radar = g.Radar(0.0, 0.0)
    start, goal = (10000.0, 0.0), (-6427.876, 7660.444)
    problem = g.PlanningProblem(start, goal, (radar,), max_range=20000.0)
    p = g.plan(problem)
    assert p.method == "keep-in"
    direct = g.plan(problem, method="direct")
    assert p.cost <= direct.cost  # the direct method's spline is a feasible path (observed 7.9e-7 above)
    assert direct.cost == pytest.approx(p.cost, rel=2e-6, abs=0.0)
    # the pieces: tangent to the circle where the extremal from each end peaks (sin phi = (r/R)**3)
    phi, theta_1 = tangent_angle(10000.0, 20000.0, 3)
    assert math.sin(phi) == pytest.approx(0.125, rel=1e-15, abs=0.0) and 3 * theta_1 + phi == pytest.approx(math.pi / 2)
    s = p.arc_length
    on_circle = np.abs(np.hypot(*p.path.T) - 20000.0) < 1e-6
    assert on_circle.sum() > 100 and s[on_circle][-1] - s[on_circle][0] == pytest.approx(
        20000.0 * p.details["arc_angle"], rel=1e-6, abs=0.0)
    # the course leaves along the extremal's heading law: phi from the outward radial (east)
    assert p.departure_course == pytest.approx(math.pi / 2 - phi, abs=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    ({"max_range": 20000.0, "threats": 2}, "exactly one threat"),
    ({"theta": 40.0}, "needs max_range"),
    ({"max_range": 20000.0, "length": 60000.0}, "neither an exact length"),
    ({"max_range": 20000.0, "max_length": 50000.0}, "above max_length"),
])
def test_problems_it_refuses_name_the_planner_that_solves_them(kwargs, match):
    theta = math.radians(kwargs.pop("theta", 130.0))
    threats = [g.Radar(0.0, 0.0)] + ([g.Radar(0.0, 5000.0)] if kwargs.pop("threats", 1) == 2 else [])
    problem = g.PlanningProblem((10000.0, 0.0), (10000.0 * math.cos(theta), 10000.0 * math.sin(theta)), threats,
                                **kwargs)
    with pytest.raises(g.PlanningError, match=match):
        g.plan(problem, method="keep-in")
    if len(threats) == 1 and "length" not in kwargs:
        assert g.plan(problem).method in ("direct", "closed-form")  # auto still plans it


def test_a_range_that_does_not_bind_gives_the_closed_form():
    start, goal = (10000.0, 0.0), (10000.0 * math.cos(0.7), 10000.0 * math.sin(0.7))
    free = g.plan(start, goal, g.Radar(0.0, 0.0))
    assert free.method == "closed-form" and free.details["r_max"] < 50000.0
    kept = g.plan(start, goal, g.Radar(0.0, 0.0), max_range=50000.0)
    assert kept.method == "keep-in" and kept.details["binding"] is False
    assert kept.cost == free.cost and np.array_equal(kept.path, free.path)
    # just inside the free optimum's peak the range binds, and the plan costs a little more
    tight = g.plan(start, goal, g.Radar(0.0, 0.0), max_range=0.999 * free.details["r_max"])
    assert tight.details["binding"] is True and free.cost < tight.cost < free.cost * (1 + 1e-4)


def test_start_and_goal_on_the_circle_ride_it_by_hand():
    """Both ends on the keep-in circle: the whole path is the arc, exposure theta_f R**(1-n) (by hand)."""
    theta_f, radius = math.radians(130.0), 20000.0
    p = g.plan((radius, 0.0), (radius * math.cos(theta_f), radius * math.sin(theta_f)), g.Radar(0.0, 0.0, power=2.0),
               max_range=radius)
    assert p.method == "keep-in" and p.details["arc_angle"] == pytest.approx(theta_f, rel=1e-15, abs=0.0)
    assert np.min(np.hypot(*np.diff(p.path, axis=0).T)) > 0.0  # no empty extremal piece at either end
    # chords of 5e-4 rad sit inside the arc: observed 7.3e-8 above the arc's exposure, 1.0e-8 shorter
    assert p.cost == pytest.approx(2.0 * theta_f / radius**3, rel=1e-7, abs=0.0)
    assert p.length == pytest.approx(radius * theta_f, rel=2e-8, abs=0.0)


@pytest.mark.parametrize("k, ratio", [(1, 0.5), (1, 0.001), (3, 0.5), (3, 0.1)])
def test_the_extremal_length_in_closed_form_against_quadrature(k, ratio):
    """(R/k) int_phi^(pi/2) sin(psi)**(1/k-1) dpsi as an incomplete beta function, against adaptive
    quadrature where the integrand is smooth enough for it (k = 3 near the threat defeats quad)."""
    from scipy.integrate import quad

    from rosefly.guidance.planners.keep_in import extremal_length

    phi, _ = tangent_angle(ratio, 1.0, k)
    by_quad = quad(lambda psi: math.sin(psi) ** (1.0 / k - 1.0), phi, math.pi / 2, epsabs=0.0, epsrel=1e-13,
                   limit=200)[0] / k
    assert extremal_length(phi, 1.0, k) == pytest.approx(by_quad, rel=1e-11, abs=0.0)  # observed 1.2e-12


def test_a_start_near_the_threat_is_sampled_and_measured_to_its_fuel_limit():
    """100 m from the radar and 10 km of keep-in: the extremal leaves almost radially. The curve is
    36,304 m long (a Gauss-Legendre rule had made it 35,609 m and accepted a 36 km fuel limit)."""
    theta_f, radar = math.radians(130.0), g.Radar(0.0, 0.0)
    start, goal = (100.0, 0.0), (100.0 * math.cos(theta_f), 100.0 * math.sin(theta_f))
    p = g.plan(start, goal, radar, max_range=1e4)
    assert p.method == "keep-in"
    assert p.length == pytest.approx(p.details["curve_length"], rel=1e-8, abs=0.0)  # observed 3.5e-10
    with pytest.raises(g.PlanningError, match="above max_length"):
        g.plan(start, goal, radar, max_range=1e4, max_length=36000.0, method="keep-in")


def test_ends_an_ulp_outside_or_an_angle_at_the_existence_margin_do_not_make_overlapping_pieces():
    radius = 1e4
    # the start on the circle by cos/sin, an ulp outside it; the goal well inside, 24.3 deg on
    start = (radius * (1 + 2.2e-16), 0.0)
    goal = (2000.0 * math.cos(math.radians(24.3)), 2000.0 * math.sin(math.radians(24.3)))
    p = g.plan(start, goal, g.Radar(0.0, 0.0), max_range=radius)
    assert p.method == "keep-in" and p.details["binding"] is False  # the free optimum, heading inwards
    # just within the existence margin below 60 deg the free optimum stays near the threat, but no
    # longer counts as existing: the extremals to the circle would overlap, and the direct method plans
    theta = math.pi / 3 - 5e-7
    problem = g.PlanningProblem((10.0, 0.0), (10.0 * math.cos(theta), 10.0 * math.sin(theta)), (g.Radar(0.0, 0.0),),
                                max_range=radius)
    with pytest.raises(g.PlanningError, match="overlap"):
        g.plan(problem, method="keep-in")
    assert g.check_problem(problem) == "direct"
