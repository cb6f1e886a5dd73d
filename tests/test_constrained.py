"""guidance.planners.constrained: minimum-exposure paths of given length around one threat (Eq. 5.11)."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from rosefly import guidance as g
from rosefly.guidance.closed_form import single_threat

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")
from rosefly.guidance.planners.constrained import (FOLD_TOLERANCE, LengthBoundError, constrained_extremal, cost_length_curve,
                                  length_bounds, plan_constrained)


def _polar_problem(r0, rf, theta_f_deg, sense=1):
    """Start and goal around a threat at (300, -200) m, start bearing 20 deg."""
    threat_en = np.array([300.0, -200.0])
    b0 = math.radians(20.0)
    bf = b0 + sense * math.radians(theta_f_deg)
    start = threat_en + r0 * np.array([math.cos(b0), math.sin(b0)])
    goal = threat_en + rf * np.array([math.cos(bf), math.sin(bf)])
    return threat_en, start, goal


def _hand_radar_cost(threat_en, start, goal):
    """Unconstrained optimum around a unit radar by hand: |w_goal - w_start| / 3 with w = z**-3 (Sec. 3.3)."""
    z_start, z_goal = (complex(p[0] - threat_en[0], p[1] - threat_en[1]) for p in (start, goal))
    return abs(z_goal**-3 - z_start**-3) / 3.0


def _segment_first_integral(path, threat, lam):
    """``(P r**-n + lambda) r sin(a)`` at segment midpoints, from the polyline alone."""
    mid = 0.5 * (path[1:] + path[:-1]) - threat.position
    d = np.diff(path, axis=0)
    r = np.hypot(*mid.T)
    sin_a = np.abs(mid[:, 0] * d[:, 1] - mid[:, 1] * d[:, 0]) / (r * np.hypot(*d.T))
    return (threat.power * r ** -threat.exponent + lam) * r * sin_a


CASES = [  # r0, rf, theta_f (deg), exponent, length as a fraction between distance and l* or bound
    (1000.0, 1000.0, 45.0, 4),
    (1000.0, 2500.0, 30.0, 4),
    (3000.0, 1000.0, 50.0, 4),
    (1000.0, 1500.0, 120.0, 2),
    (2000.0, 1000.0, 70.0, 2),
]


@pytest.mark.parametrize("r0, rf, theta_f_deg, exponent", CASES)
def test_zero_multiplier_reproduces_the_closed_form(r0, rf, theta_f_deg, exponent):
    theta_f = math.radians(theta_f_deg)
    closed = single_threat(r0, rf, theta_f, exponent)
    sol = constrained_extremal(r0, rf, theta_f, exponent, multiplier=0.0)
    # collocation against the closed form: observed 4.4e-16 (cost), 6.5e-12 (length), 4.9e-12
    # (range), 8e-12 rad (heading); 10x or more
    assert sol.cost == pytest.approx(closed.cost, rel=1e-14, abs=0.0)
    assert sol.length == pytest.approx(closed.length, rel=1e-10, abs=0.0)
    r, theta, a = sol.polar_points(np.linspace(0.0, 1.0, 201))
    np.testing.assert_allclose(r, closed.radius(theta), rtol=5e-11)
    np.testing.assert_allclose(a, closed.k * theta + closed.phi, atol=1e-10)  # Eq. 3.28
    # and the exact-length problem at l* finds lambda = 0 (observed 3.3e-16, 2.2e-16)
    at_l_star = constrained_extremal(r0, rf, theta_f, exponent, length=closed.length)
    assert abs(at_l_star.multiplier) * r0**exponent < 1e-14
    assert at_l_star.cost == pytest.approx(closed.cost, rel=1e-14, abs=0.0)


@pytest.mark.parametrize("exponent", [4, 2])
def test_constant_range_circle_is_the_extremal_at_lambda_k_over_r_n(exponent):
    # r0 = rf and L = r0 theta_f: the arc of the circle (Sec. 5.2.2, Fig. 5.3) with
    # d/dr((r**-n + lambda) r) = 0 at r0, i.e. lambda = (n - 1) / r0**n; cost = theta_f r0**(1-n).
    r0, theta_f = 2000.0, math.radians(45.0)
    sol = constrained_extremal(r0, r0, theta_f, exponent, length=r0 * theta_f)
    # observed 3.3e-15, 0, 0 and 1.1e-16; 10x or more
    assert sol.multiplier == pytest.approx((exponent - 1) / r0**exponent, rel=3e-14, abs=0.0)
    assert sol.cost == pytest.approx(theta_f * r0 ** (1 - exponent), rel=1e-15, abs=0.0)
    assert sol.r_max == pytest.approx(r0, rel=1e-15, abs=0.0)
    assert sol.r_min == pytest.approx(r0, rel=1e-15, abs=0.0)


@pytest.mark.parametrize("r0, rf, theta_f_deg, exponent", CASES + [(1000.0, 1000.0, 130.0, 4)])
@pytest.mark.parametrize("fraction", [0.3, 0.9, 1.4])
def test_plan_is_consistent_and_conserves_the_first_integral(r0, rf, theta_f_deg, exponent, fraction):
    threat_en, start, goal = _polar_problem(r0, rf, theta_f_deg)
    kind = g.Radar if exponent == 4 else g.PassiveSensor
    threat = kind(*threat_en, power=2.5)
    d, longest = length_bounds(start, goal, threat)
    theta_f = math.radians(theta_f_deg)
    if (exponent - 1) * theta_f < math.pi:
        l_star = single_threat(r0, rf, theta_f, exponent).length
        length = d + fraction * (l_star - d) if fraction < 1 else l_star + (fraction - 1) * (longest - l_star)
    else:
        length = d * (1.0 + fraction)
    p = plan_constrained(start, goal, threat, length=length)
    assert p.method == "constrained"
    np.testing.assert_allclose(p.path[0], start, atol=1e-9)
    np.testing.assert_allclose(p.path[-1], goal, atol=1e-9)
    # the polyline's length and cost against the constraint and the smooth extremal: observed
    # 1.0e-8 and 6.5e-8; 10x and 15x
    assert p.length == pytest.approx(length, rel=1e-7, abs=0.0)
    assert p.length <= length
    assert p.cost == pytest.approx(p.diagnostics["exact_cost"], rel=1e-6, abs=0.0)
    lam = p.diagnostics["lambda"]
    assert (lam > 0) == (fraction < 1 or (exponent - 1) * theta_f >= math.pi)
    assert p.diagnostics["legendre_margin"] > 0.0
    c = _segment_first_integral(p.path, threat, lam)
    assert np.ptp(c) < 1e-6 * np.mean(c)  # observed 6.7e-8; 15x
    assert np.mean(c) == pytest.approx(p.diagnostics["first_integral"], rel=1e-5, abs=0.0)
    # the course profile is the direction of the track
    d_first = p.path[1] - p.path[0]
    assert math.cos(p.departure_course - math.atan2(d_first[0], d_first[1])) > math.cos(1e-3)


@pytest.mark.parametrize("exponent", [4, 2])
def test_dJ_dL_is_minus_lambda(exponent):
    kind = g.Radar if exponent == 4 else g.PassiveSensor
    threat_en, start, goal = _polar_problem(1500.0, 2500.0, 40.0)
    threat = kind(*threat_en, power=3.0)
    d, longest = length_bounds(start, goal, threat)
    for length in (d * 1.02, 0.5 * (d + longest), 0.97 * longest):
        h = 1e-4 * length
        lo, mid, hi = (plan_constrained(start, goal, threat, length=length + s * h) for s in (-1, 0, 1))
        slope = (hi.diagnostics["exact_cost"] - lo.diagnostics["exact_cost"]) / (2 * h)
        assert slope == pytest.approx(-mid.diagnostics["lambda"], rel=1e-5, abs=1e-9 * abs(slope) + 1e-30)
        # the polylines' costs show the same to polyline accuracy
        slope_polyline = (hi.cost - lo.cost) / (hi.length - lo.length)
        assert slope_polyline == pytest.approx(-mid.diagnostics["lambda"], rel=2e-2, abs=1e-3 * mid.cost / length)


def test_large_multiplier_approaches_the_straight_line():
    r0, rf, theta_f = 1.0, 1.3, math.radians(50.0)
    d = math.sqrt(r0**2 + rf**2 - 2 * r0 * rf * math.cos(theta_f))
    excess = [constrained_extremal(r0, rf, theta_f, 4, multiplier=lam).length - d
              for lam in (1.0, 1e2, 1e4, 1e6)]
    assert all(b < a for a, b in zip(excess, excess[1:]))
    assert 0.0 < excess[-1] < 1e-9
    sol = constrained_extremal(r0, rf, theta_f, 4, multiplier=1e6)
    r, theta, _ = sol.polar_points(np.linspace(0.0, 1.0, 101))
    points = np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)
    chord = np.array([rf * math.cos(theta_f) - r0, rf * math.sin(theta_f)]) / d
    offset = np.abs((points[:, 0] - r0) * chord[1] - points[:, 1] * chord[0])
    assert offset.max() < 1e-5


def _direct_optimum(r0, rf, theta_f, exponent, length, segments):
    """Polyline with vertices at equal polar angles minimising the exact exposure at fixed length."""
    threat = g.Radar(0.0, 0.0) if exponent == 4 else g.PassiveSensor(0.0, 0.0)
    theta = np.linspace(0.0, theta_f, segments + 1)

    def path(log_r):
        r = np.concatenate([[r0], np.exp(log_r), [rf]])
        return np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)

    guess = np.log(np.linspace(r0, rf, segments + 1)[1:-1])
    result = minimize(lambda x: g.path_exposure(path(x), [threat]), guess, method="SLSQP",
                      constraints=[{"type": "eq", "fun": lambda x: g.path_length(path(x)) - length}],
                      # ftol 1e-12, not 1e-15: at 1e-15 SLSQP hovers at the rounding floor (29 to 158
                      # iterations by BLAS kernel) and one kernel stopped on a rank-deficient subproblem;
                      # 1e-12 takes 24-65 on every kernel and moves the optimum by < 3e-14 relative,
                      # far inside the 2e-5 of the extrapolation below
                      options={"ftol": 1e-12, "maxiter": 500})
    assert result.success, result.message
    return result.fun


@pytest.mark.parametrize("r0, rf, theta_f_deg, exponent, length", [
    (1.0, 1.5, 45.0, 4, 1.12),   # lambda > 0: between d = 1.062 and l*
    (1.0, 1.0, 45.0, 4, 1.6),    # lambda < 0: loiter
    (1.0, 1.0, 100.0, 4, 3.0),   # beyond 60 deg
    (1.0, 2.0, 100.0, 2, 3.5),
])
def test_direct_optimisation_agrees(r0, rf, theta_f_deg, exponent, length):
    theta_f = math.radians(theta_f_deg)
    sol = constrained_extremal(r0, rf, theta_f, exponent, length=length)
    coarse, fine = (_direct_optimum(r0, rf, theta_f, exponent, length, m) for m in (16, 32))
    extrapolated = (4.0 * fine - coarse) / 3.0  # polyline error ~ 1/m**2
    assert fine > sol.cost
    assert extrapolated == pytest.approx(sol.cost, rel=2e-5, abs=0.0)


@pytest.mark.parametrize("sense", [1, -1])
def test_senses_and_reversal(sense):
    threat_en, start, goal = _polar_problem(2000.0, 800.0, 75.0, sense)
    threat = g.Radar(*threat_en)
    forward = plan_constrained(start, goal, threat, length=4000.0)
    backward = plan_constrained(goal, start, threat, length=4000.0)
    # observed 6.7e-16 and 1.0e-15 (and 6.7e-16 mirrored); 10x
    assert backward.diagnostics["exact_cost"] == pytest.approx(forward.diagnostics["exact_cost"], rel=7e-15, abs=0.0)
    assert backward.diagnostics["lambda"] == pytest.approx(forward.diagnostics["lambda"], rel=1e-14, abs=0.0)
    # the goal is reached on the side the sense says: cross product of start and path points
    rel = forward.path - threat.position
    cross = rel[0, 0] * rel[1:, 1] - rel[0, 1] * rel[1:, 0]
    assert np.all(np.sign(cross[5:]) == sense)
    mirrored = _polar_problem(2000.0, 800.0, 75.0, -sense)
    other = plan_constrained(mirrored[1], mirrored[2], g.Radar(*mirrored[0]), length=4000.0)
    assert other.diagnostics["exact_cost"] == pytest.approx(forward.diagnostics["exact_cost"], rel=7e-15, abs=0.0)


def test_hebert_section_5_2_2_case_beyond_60_degrees():
    # Ro = Rf = 1, theta_f = 130 deg, l = 12.667841: Hebert's direct method gives 0.684614 (a
    # discretisation, from above); the infimum over all lengths is the go-around 2/3 (Eq. 3.45).
    theta_f = math.radians(130.0)
    start, goal = (1.0, 0.0), (math.cos(theta_f), math.sin(theta_f))
    radar = g.Radar(0.0, 0.0)
    with pytest.raises(g.NoOptimalPathError):
        g.plan(start, goal, radar)
    p = g.plan(start, goal, radar, max_length=12.667841)
    assert p.method == "constrained"
    assert p.diagnostics["active"] == 1.0
    assert math.isfinite(p.cost) and p.length == pytest.approx(12.667841, rel=1e-7, abs=0.0)  # observed 8.9e-9
    assert 2.0 / 3.0 < p.cost < 0.684614
    assert p.diagnostics["lambda"] > 0.0
    assert 4.0 < p.diagnostics["r_max"] < 6.0  # the range-constrained path of that length peaks at 4
    # a shorter fuel limit costs more
    shorter = g.plan(start, goal, radar, max_length=6.0)
    assert shorter.cost > p.cost


def test_plan_dispatches_to_the_constrained_planner():
    threat_en, start, goal = _polar_problem(1000.0, 1200.0, 40.0)
    radar = g.Radar(*threat_en)
    via_plan = g.plan(start, goal, [radar], length=1500.0)
    assert via_plan.method == "constrained"
    assert via_plan.length == pytest.approx(1500.0, rel=1e-7, abs=0.0)  # the length it was given: observed 1e-8
    free = _hand_radar_cost(threat_en, start, goal)
    assert via_plan.cost > free and via_plan.diagnostics["exact_cost"] > free  # any other length costs more
    # an inactive fuel limit: the closed form, labelled constrained, lambda 0
    closed = g.plan(start, goal, radar)
    loose = plan_constrained(start, goal, radar, max_length=closed.length * 1.5)
    assert loose.method == "constrained" and loose.diagnostics["lambda"] == 0.0
    assert loose.diagnostics["active"] == 0.0
    assert loose.cost == pytest.approx(free, rel=6e-7, abs=0.0)  # its polyline: observed 6.4e-8 above; 10x
    assert loose.length < closed.length * 1.5
    tight = g.plan(start, goal, radar, max_length=closed.length * 0.9)
    assert tight.method == "constrained" and tight.diagnostics["lambda"] > 0.0
    assert tight.cost > closed.cost and tight.length <= closed.length * 0.9


def test_length_below_the_distance_is_refused():
    threat_en, start, goal = _polar_problem(1000.0, 1200.0, 40.0)
    radar = g.Radar(*threat_en)
    d = float(np.hypot(*(goal - start)))
    for kwargs in ({"length": 0.99 * d}, {"max_length": 0.99 * d}):
        with pytest.raises(LengthBoundError, match=r"straight-line distance .*Remark 5\.3\.1") as info:
            plan_constrained(start, goal, radar, **kwargs)
        assert info.value.which == "distance"
        assert info.value.bound == pytest.approx(d, rel=1e-15, abs=0.0)  # observed 0
        assert f"{d:.9g}" in str(info.value)
    with pytest.raises(g.InfeasiblePlanError, match="straight-line distance"):
        g.plan(start, goal, radar, length=0.5 * d)


def test_length_above_the_longest_minimising_path_is_refused():
    threat_en, start, goal = _polar_problem(1000.0, 1000.0, 45.0)
    radar = g.Radar(*threat_en)
    d, longest = length_bounds(start, goal, radar)
    # Sec. 5.3.2.1 with Ro = Rf = 1, theta_f = 45 deg: l* = 1.3229 < longest, lmin = 0.7654
    assert d == pytest.approx(2000.0 * math.sin(math.radians(22.5)), rel=1e-15, abs=0.0)  # the chord, by hand
    assert 1322.9 < longest < 3000.0
    with pytest.raises(LengthBoundError, match=r"longest minimising path .*Proposition 5\.3\.1") as info:
        plan_constrained(start, goal, radar, length=1.02 * longest)
    assert info.value.which == "longest"
    # the refusal brackets the fold from its own side: equal to the fold's stated accuracy
    # (observed 0 on one BLAS kernel, 1e-10 relative on another)
    assert info.value.bound == pytest.approx(longest, rel=FOLD_TOLERANCE, abs=0.0)
    # just below the bound the multiplier is near its least value lambda_c (the fold)
    curve = cost_length_curve(start, goal, radar, np.linspace(1400.0, 0.999 * longest, 12))
    assert np.all(np.diff(curve.lambdas) < 0.0)
    lam_c = float(str(info.value).split("lambda_c = ")[1].split()[0])
    assert curve.lambdas[-1] == pytest.approx(lam_c, rel=1e-4, abs=0.0)
    assert np.all(curve.lambdas < 0.0)
    with pytest.raises(g.PlanningError, match="critical value"):
        constrained_extremal(1.0, 1.0, math.radians(45.0), 4, multiplier=1.5 * lam_c * 1000.0**4)


def test_beyond_60_degrees_there_is_no_upper_bound_and_no_nonpositive_multiplier():
    threat_en, start, goal = _polar_problem(1000.0, 1000.0, 100.0)
    radar = g.Radar(*threat_en)
    d, longest = length_bounds(start, goal, radar)
    assert longest == math.inf
    long_plan = plan_constrained(start, goal, radar, length=20.0 * d)
    assert long_plan.diagnostics["lambda"] > 0.0
    assert long_plan.cost > 2.0 / 3.0 * 1000.0**-3  # above the go-around infimum (Eq. 3.45)
    with pytest.raises(g.PlanningError, match=r"<= 0 has no minimising extremal .*Theorem 3\.3\.1"):
        constrained_extremal(1.0, 1.0, math.radians(100.0), 4, multiplier=0.0)


def test_bad_requests_name_what_is_wrong():
    threat_en, start, goal = _polar_problem(1000.0, 1200.0, 40.0)
    radar = g.Radar(*threat_en)
    with pytest.raises(g.PlanningError, match="exactly one of max_length"):
        plan_constrained(start, goal, radar)
    with pytest.raises(g.PlanningError, match="exactly one of max_length"):
        plan_constrained(start, goal, radar, length=2000.0, max_length=2000.0)
    with pytest.raises(g.PlanningError, match="length must be a finite length"):
        plan_constrained(start, goal, radar, length=math.nan)
    with pytest.raises(g.PlanningError, match="lies on the radar"):
        plan_constrained(threat_en, goal, radar, length=5000.0)
    with pytest.raises(LengthBoundError, match="not above the straight-line distance"):
        cost_length_curve(start, goal, radar, [100.0, 1500.0])
    collinear_goal = threat_en + 2.0 * (start - threat_en)
    with pytest.raises(LengthBoundError, match="one ray"):
        plan_constrained(start, collinear_goal, radar, length=2000.0)


def test_cost_length_curve_matches_single_solves_and_its_slope():
    threat_en, start, goal = _polar_problem(1000.0, 1477.0, 35.0)  # vehicle 2 of Fig. 6.2 (scaled)
    radar = g.Radar(*threat_en)
    d, longest = length_bounds(start, goal, radar)
    lengths = np.linspace(d * 1.01, 0.99 * longest, 40)
    curve = cost_length_curve(start, goal, radar, lengths[::-1])
    np.testing.assert_array_equal(curve.lengths, lengths)
    assert curve.min_length == pytest.approx(d, rel=1e-15, abs=0.0)
    assert curve.max_length == pytest.approx(longest, rel=1e-15, abs=0.0)  # observed 0
    closed = single_threat(1000.0, 1477.0, math.radians(35.0), 4)
    assert curve.unconstrained_length == pytest.approx(closed.length, rel=1e-15, abs=0.0)
    assert curve.costs.min() >= closed.cost * (1 - 1e-12)
    assert curve.costs.min() == pytest.approx(closed.cost, rel=1e-3, abs=0.0)
    for i in (0, 17, 39):
        single = constrained_extremal(1000.0, 1477.0, math.radians(35.0), 4, length=lengths[i])
        # continuation and a direct solve of the same extremal: observed 3.3e-16 and 1.9e-14; 10x
        assert curve.costs[i] == pytest.approx(single.cost, rel=3e-15, abs=0.0)
        assert curve.lambdas[i] == pytest.approx(single.multiplier, rel=2e-13, abs=0.0)
    slope = np.gradient(curve.costs, curve.lengths, edge_order=2)
    np.testing.assert_allclose(slope[3:-1], -curve.lambdas[3:-1], rtol=2e-2, atol=2e-3 * np.abs(curve.lambdas).max())
    assert np.all(np.diff(curve.lambdas) < 0.0)  # J*(L) convex (Fig. 5.11)
    assert not curve.costs.flags.writeable
