"""guidance.planners.direct: the direct (piecewise-linear / spline) method of Hebert chapter V."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize, minimize_scalar

from rosefly import guidance as g
from rosefly.guidance.planners.direct import plan_direct, solve_direct
from rosefly.guidance.planners.direct.objective import _Objective
from rosefly.guidance.planners.direct.transcription import _make_family, _normalised
from rosefly.guidance.exposure import segment_exposure_gradient

from quadrature import quadrature_exposure

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")  # every warning is asserted

RADAR = g.Radar(0.0, 0.0)
START = (1.0, 0.0)

def _goal(theta_f_deg, rf=1.0):
    t = math.radians(theta_f_deg)
    return (rf * math.cos(t), rf * math.sin(t))


def _max_range(path, threat):
    return float(np.max(np.hypot(*(np.asarray(path) - threat.position).T)))


# --- the exact segment gradient -------------------------------------------------------------

def _closest(a, b, threat):
    """Fraction along a -> b of the point closest to the threat (a breakpoint for quadrature)."""
    d = np.subtract(b, a)
    t = float(np.clip(np.dot(threat.position - a, d) / np.dot(d, d), 0.0, 1.0))
    return [t] if 0.0 < t < 1.0 else None


@pytest.mark.parametrize("threat", [g.Radar(0.3, -0.2, power=2.0), g.PassiveSensor(0.1, 0.4, power=1.5)])
def test_segment_gradient_matches_central_differences(threat):
    rng = np.random.default_rng(7)
    a = rng.normal(size=(300, 2)) * 2.0
    b = rng.normal(size=(300, 2)) * 2.0
    a[0], b[0] = threat.position + [1.0, 0.0], threat.position + [3.0, 1e-9]   # nearly radial
    a[1], b[1] = threat.position + [-2.0, 0.01], threat.position + [3.0, 0.01]  # grazing the threat
    a[2], b[2] = threat.position + [0.5, 0.5], threat.position + [0.52, 0.49]   # short
    value, d_a, d_b = segment_exposure_gradient(a, b, threat)
    for i in (0, 1, 2, 3, 50, 299):  # the value against adaptive quadrature: observed 4.8e-15; 10x
        rate = lambda t: float(threat.rate(a[i] + t * (b[i] - a[i])))  # noqa: E731
        by_quad = quad(rate, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=500, points=_closest(a[i], b[i], threat))[0]
        assert value[i] == pytest.approx(by_quad * math.dist(a[i], b[i]), rel=5e-14, abs=0.0)
    eps = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = eps
        fd_a = (g.segment_exposure(a + e, b, threat) - g.segment_exposure(a - e, b, threat)) / (2 * eps)
        fd_b = (g.segment_exposure(a, b + e, threat) - g.segment_exposure(a, b - e, threat)) / (2 * eps)
        scale = np.abs(d_a).max(axis=1) + np.abs(d_b).max(axis=1)
        assert np.all(np.abs(fd_a - d_a[:, k]) <= 1e-6 * scale)
        assert np.all(np.abs(fd_b - d_b[:, k]) <= 1e-6 * scale)


@pytest.mark.parametrize("threats, smooth, goal", [
    ([RADAR], False, _goal(45)),
    ([RADAR], True, _goal(130)),
    ([g.Radar(0.0, 0.3), g.PassiveSensor(0.6, -0.4, power=0.2)], True, (1.2, 0.1)),
])
def test_planner_gradients_match_finite_differences(threats, smooth, goal):
    problem = _normalised(g.PlanningProblem(START, goal, threats, max_range=4.0))
    family = _make_family(problem, 8, smooth, 256)
    objective = _Objective(problem, family, 1.0)
    rng = np.random.default_rng(3)
    x = (np.linspace(1.0, 1.2, 7) ** family.k if problem.family == "polar"
         else 0.2 * np.sin(np.linspace(0.5, 2.5, 7))) * (1 + 0.05 * rng.normal(size=7))
    objective.evaluate(x)
    jac_cost, jac_length = objective.cost_gradient.copy(), objective.length_gradient.copy()
    jac_range = objective.range_jac(x)
    for i in range(x.size):
        h = 1e-6 * max(1.0, abs(x[i]))
        up, down = x.copy(), x.copy()
        up[i] += h
        down[i] -= h
        cost_up, length_up, range_up = objective.fun(up), objective.length_value(up), objective.range_value(up)
        cost_down, length_down, range_down = (objective.fun(down), objective.length_value(down),
                                              objective.range_value(down))
        assert (cost_up - cost_down) / (2 * h) == pytest.approx(jac_cost[i], rel=1e-5, abs=1e-9)
        assert (length_up - length_down) / (2 * h) == pytest.approx(jac_length[i], rel=1e-5, abs=1e-9)
        np.testing.assert_allclose((range_up - range_down) / (2 * h), jac_range[:, i], rtol=1e-5, atol=1e-8)


# --- Hebert's piecewise-linear method: Table 5.1 and the order of convergence ------------------

def test_table_5_1_discrete_minima():
    # 1 and 3 interior waypoints, Ro = Rf = 1, theta_f = 45 deg: costs 0.681329 and 0.631784
    one = solve_direct(START, _goal(45), RADAR, 2)
    three = solve_direct(START, _goal(45), RADAR, 4)
    assert one.cost == pytest.approx(0.681329, abs=1e-6)
    assert three.cost == pytest.approx(0.631784, abs=1e-6)
    # independent check of the 1-waypoint minimum: a scalar search over its range
    u = np.array([math.cos(math.pi / 8), math.sin(math.pi / 8)])
    best = minimize_scalar(lambda r: g.path_exposure([START, r * u, _goal(45)], RADAR),
                           bounds=(1.0, 2.0), method="bounded", options={"xatol": 1e-10})
    assert one.cost == pytest.approx(best.fun, rel=1e-9, abs=0.0)
    np.testing.assert_allclose(one.knots[1], best.x * u, atol=1e-5)
    assert one.path.shape == (3, 2) and one.course is None


def test_polyline_converges_from_above_with_order_two():
    exact = g.single_threat(1.0, 1.0, math.pi / 4).cost
    ns = np.array([8, 16, 32, 64])
    errors = np.array([solve_direct(START, _goal(45), RADAR, int(n)).cost - exact for n in ns])
    assert np.all(errors > 0.0)
    assert np.all(np.diff(errors) < 0.0)
    order = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.05)


# --- plans --------------------------------------------------------------------------------------

def test_unconstrained_plan_converges_to_closed_form():
    exact = g.single_threat(1.0, 1.0, math.pi / 4)
    p = plan_direct(START, _goal(45), [RADAR])
    assert p.method == "direct"
    assert exact.cost <= p.cost <= exact.cost * (1 + 1e-6)
    assert p.length == pytest.approx(exact.length, rel=1e-5, abs=0.0)
    d = p.diagnostics
    assert d["converged"] and d["cost_change"] < 1e-6 and d["polar"]
    assert d["segments"] >= 8 and d["refinements"] >= 1 and d["iterations"] > 0
    assert "lambda" not in d
    np.testing.assert_allclose(p.path[0], START, atol=1e-12)
    np.testing.assert_allclose(p.path[-1], _goal(45), atol=1e-12)
    # the course profile is the direction of the path
    step = np.diff(p.path, axis=0)
    mid_course = np.arctan2(step[:, 0], step[:, 1])
    assert np.max(np.abs(np.angle(np.exp(1j * (0.5 * (p.course[:-1] + p.course[1:]) - mid_course))))) < 1e-3
    # the spline plan is an excellent path: far below the 64-segment polyline optimum
    assert p.cost < solve_direct(START, _goal(45), RADAR, 64).cost


@pytest.mark.parametrize("threat, theta_f", [(g.Radar(0.0, 0.0), 60.0), (g.Radar(0.0, 0.0), 130.0),
                                             (g.PassiveSensor(0.0, 0.0), 180.0)])
def test_no_optimum_without_constraint(threat, theta_f):
    with pytest.raises(g.NoOptimalPathError) as info:
        plan_direct(START, _goal(theta_f), [threat])
    assert info.value.infimum_cost == pytest.approx(2.0 / (threat.exponent - 1), rel=1e-15, abs=0.0)  # Eq. 3.45


def test_fuel_limit_on_the_circle_sec_5_2_2():
    # l <= Ro theta_f: the constrained optimum is the circle of radius Ro (Fig. 5.3), cost theta_f / Ro**3,
    # and its multiplier is k / r**n = 3 (the circle is the extremal of Eq. 5.11 at constant range)
    p = plan_direct(START, _goal(45), [RADAR], max_length=math.pi / 4)
    assert p.length <= math.pi / 4 * (1 + p.constraint_tolerance)
    assert p.length == pytest.approx(math.pi / 4, rel=1e-6, abs=0.0)
    assert p.cost == pytest.approx(math.pi / 4, rel=1e-6, abs=0.0)
    assert p.diagnostics["lambda"] == pytest.approx(3.0, rel=1e-3, abs=0.0)
    assert _max_range(p.path, RADAR) == pytest.approx(1.0, abs=1e-6)


def test_inactive_fuel_limit_gives_the_free_optimum():
    exact = g.single_threat(1.0, 1.0, math.pi / 4)
    p = plan_direct(START, _goal(45), [RADAR], max_length=2.0)
    assert p.cost == pytest.approx(exact.cost, rel=1e-6, abs=0.0)
    assert "lambda" not in p.diagnostics


@pytest.mark.parametrize("factor", [0.9, 1.3])
def test_exact_length_and_its_multiplier(factor):
    l_star = g.single_threat(1.0, 1.0, math.pi / 4).length
    target = factor * l_star
    p = plan_direct(START, _goal(45), [RADAR], length=target)
    assert p.length == pytest.approx(target, rel=1e-6, abs=0.0)
    assert g.path_length(p.path) == pytest.approx(target, rel=1e-6, abs=0.0)
    lam = p.diagnostics["lambda"]
    assert (lam > 0.0) == (factor < 1.0)  # shorter than l*: length is worth exposure
    # lambda = -dJ*/dL, against a central difference of two more plans
    dl = 1e-3 * l_star
    slope = (plan_direct(START, _goal(45), [RADAR], length=target + dl).cost
             - plan_direct(START, _goal(45), [RADAR], length=target - dl).cost) / (2 * dl)
    assert lam == pytest.approx(-slope, rel=2e-3, abs=0.0)


def test_agrees_with_the_constrained_planner():
    constrained = pytest.importorskip("rosefly.guidance.planners.constrained")
    target = 1.3 * g.single_threat(1.0, 1.0, math.pi / 4).length
    direct = plan_direct(START, _goal(45), [RADAR], length=target)
    other = constrained.plan_constrained(START, _goal(45), RADAR, length=target)
    assert direct.cost == pytest.approx(other.cost, rel=1e-4, abs=0.0)
    assert direct.diagnostics["lambda"] == pytest.approx(other.diagnostics["lambda"], rel=1e-2, abs=0.0)


def test_max_range_beyond_60_deg_sec_5_2_2():
    # theta_f = 130 deg, max R <= 4: Hebert's 1e-4 polyline gives cost 0.687642, from above
    p = plan_direct(START, _goal(130), [RADAR], max_range=4.0)
    assert _max_range(p.path, RADAR) <= 4.0 * (1 + p.constraint_tolerance)
    assert _max_range(p.path, RADAR) == pytest.approx(4.0, rel=1e-6, abs=0.0)  # the constraint is active
    assert g.go_around_cost(1.0, 1.0) < p.cost < 0.687642
    assert p.cost == pytest.approx(0.687642, rel=5e-3, abs=0.0)
    # the same path length as an exact length constraint can only do better (Hebert: 0.684614)
    q = plan_direct(START, _goal(130), [RADAR], length=p.length)
    assert q.cost < p.cost
    assert q.length == pytest.approx(p.length, rel=1e-6, abs=0.0)


def test_plan_dispatches_range_problems_here():
    # one threat: auto takes the keep-in closed form; the direct method, by name, finds the same
    # inactive range's free optimum
    assert g.check_problem(g.PlanningProblem(START, _goal(45), [RADAR], max_range=2.0)) == "keep-in"
    p = g.plan(START, _goal(45), [RADAR], max_range=2.0, method="direct")  # inactive: the free optimum
    assert p.method == "direct"
    assert p.cost == pytest.approx(g.single_threat(1.0, 1.0, math.pi / 4).cost, rel=1e-6, abs=0.0)


# --- several threats ---------------------------------------------------------------------------

TWO = [g.Radar(0.0, 0.6), g.Radar(0.5, -0.9, power=2.0)]
TWO_START, TWO_GOAL = (-3.0, 0.0), (3.0, 0.0)
TWO_FUEL = 1.4 * 6.0


def _crude(x0, threats, max_length):
    """Independent check: COBYLA (no gradients) on 9 lateral offsets of a polyline."""
    s = np.linspace(0.0, 1.0, 11)[1:-1]

    def path(o):
        pts = np.stack([-3.0 + 6.0 * s, o], axis=1)
        return np.vstack([TWO_START, pts, TWO_GOAL])

    res = minimize(lambda o: g.path_exposure(path(o), threats), x0, method="COBYLA",
                   constraints=[{"type": "ineq", "fun": lambda o: max_length - g.path_length(path(o))}],
                   options={"maxiter": 4000, "rhobeg": 0.2})
    return g.path_exposure(path(res.x), threats), g.path_length(path(res.x))


def _stops_early(call):
    """Run a plan that stops before converging, asserting the warning says so (the plans given here
    stop with a cost change well above the tolerance on every BLAS kernel: 1.48e-6 against 1e-6 for
    the keep-in ranges, within 4e-12 of each other on five kernels)."""
    with pytest.warns(g.PlanningWarning, match="stopped before converging") as record:
        p = call()
    assert len(record) == 1 and not p.diagnostics["converged"] and not p.converged
    assert p.message == str(record[0].message)  # the plan records what the warning said
    assert f"relative cost change {p.diagnostics['cost_change']:.2g} > tolerance 1e-06" in str(record[0].message)
    assert f"with {p.solution.segments} segments" in str(record[0].message)
    return p


@pytest.mark.accept  # 12 s of CPU: make accept (make test stays under 4 minutes on 2 cores)
def test_two_radars_no_worse_than_straight_line_or_either_side():
    # converges at N = 128 (cost change 8.7e-8) on every BLAS kernel: before the planner restored
    # feasibility after a failed line search, the N = 128 solve failed on some kernels (1e-8 over
    # the fuel limit) and the plan stopped at N = 64
    p = plan_direct(TWO_START, TWO_GOAL, TWO, max_length=TWO_FUEL)
    assert p.converged and p.details["segments"] == 128
    assert p.method == "direct" and not p.diagnostics["polar"]
    # the plan's cost is the exposure of its path (quadrature: observed 8.9e-16; 10x)
    assert p.cost == pytest.approx(quadrature_exposure(p.path, TWO), rel=1e-14, abs=0.0)
    assert p.length <= TWO_FUEL * (1 + p.constraint_tolerance)
    assert p.cost <= g.path_exposure([TWO_START, TWO_GOAL], TWO)
    bump = np.sin(np.pi * np.linspace(0.0, 1.0, 11)[1:-1])
    for name, x0 in (("above both", 1.5 * bump), ("below both", -1.8 * bump), ("between", -0.2 * bump)):
        cost, length = _crude(x0, TWO, TWO_FUEL)
        assert length <= TWO_FUEL * (1 + 1e-6)
        assert p.cost <= cost * (1 + 1e-6), name


def test_two_radars_without_a_limit_have_no_optimum():
    # seen from each radar, start and goal are > 60 deg apart: the go-around to infinity wins (several
    # threats without a length term or bound are refused before any solve)
    with pytest.raises(g.PlanningError, match=r"Add a length term \(max_length, length or length_weight\) or a bound"):
        plan_direct(TWO_START, TWO_GOAL, TWO)


def test_two_threats_keep_in_every_range():
    threats = [g.Radar(0.0, 1.0), g.Radar(0.0, -1.0)]
    p = _stops_early(lambda: plan_direct(TWO_START, TWO_GOAL, threats, max_range=3.5))
    for t in threats:
        assert _max_range(p.path, t) <= 3.5 * (1 + p.constraint_tolerance)
    assert max(_max_range(p.path, t) for t in threats) == pytest.approx(3.5, rel=1e-6, abs=0.0)  # active
    assert p.cost < g.path_exposure([TWO_START, (0.0, 2.5), TWO_GOAL], threats)


def test_physical_units_scale():
    # the same geometry in km (10 km ranges) and a power of 4: cost scales as power / scale**3
    unit = plan_direct(START, _goal(45), [RADAR], max_length=1.0)
    big = plan_direct((13e3, -5e3), (3e3 + 10e3 * math.cos(math.pi / 4), -5e3 + 10e3 * math.sin(math.pi / 4)),
                      [g.Radar(3e3, -5e3, power=4.0)], max_length=1e4)
    assert big.cost == pytest.approx(4.0 * unit.cost / 1e12, rel=1e-6, abs=0.0)
    assert big.diagnostics["lambda"] == pytest.approx(4.0 * unit.diagnostics["lambda"] / 1e16, rel=1e-4, abs=0.0)


# --- bad input -------------------------------------------------------------------------------

def test_bad_input_gets_clear_errors():
    with pytest.raises(g.InfeasiblePlanError, match="shorter than the straight line"):
        plan_direct(START, _goal(45), [RADAR], length=0.5)
    with pytest.raises(g.InfeasiblePlanError, match="beyond max_range"):
        plan_direct(START, (3.0, 0.0), [RADAR], max_range=2.0)
    with pytest.raises(g.PlanningError, match="not both"):
        plan_direct(START, _goal(45), [RADAR], length=2.0, max_length=2.0)
    with pytest.raises(g.PlanningError, match="segments must be an integer"):
        solve_direct(START, _goal(45), [RADAR], 1)
    with pytest.raises(g.PlanningError, match="lies on the radar"):
        plan_direct((0.0, 0.0), _goal(45), [RADAR])
    with pytest.raises(g.PlanningError, match="tolerance"):
        plan_direct(START, _goal(45), [RADAR], tolerance=0.0)


# --- one dominant threat among several: the polar family about it ---------------------------

DOMINANT = g.Radar(0.0, 0.0)
NEGLIGIBLE = g.Radar(1e6, 1e6, power=1e-30)  # adds nothing, but makes it a two-threat problem
KM_START = (1e4, 0.0)


def _km_goal(theta_f_deg):
    return tuple(1e4 * np.asarray(_goal(theta_f_deg)))


@pytest.mark.parametrize("theta_f", [50.0, 55.0])
def test_dominant_radar_with_fuel_limit_matches_the_single_radar_planner(theta_f):
    # the optimum leaves at 2 theta_f > 90 deg to the start-goal line: the lateral family cannot
    # follow it, the polar family about the dominant radar can
    constrained = pytest.importorskip("rosefly.guidance.planners.constrained")
    fuel = 1.5 * g.single_threat(1e4, 1e4, math.radians(theta_f)).length
    p = plan_direct(KM_START, _km_goal(theta_f), [DOMINANT, NEGLIGIBLE], max_length=fuel)
    single = constrained.plan_constrained(KM_START, _km_goal(theta_f), DOMINANT, max_length=fuel)
    assert p.cost == pytest.approx(single.cost, rel=1e-5, abs=0.0)
    assert p.length <= fuel * (1 + p.constraint_tolerance)
    d = p.diagnostics
    assert d["converged"] and d["polar"] and d["polar_threat"] == 0 and d["families"] == 2


def test_dominant_radar_with_a_slack_limit_has_the_single_radar_optimum():
    # several threats need a length term or bound to be well posed: a fuel limit twice the optimum's length
    exact = g.single_threat(1e4, 1e4, math.pi / 4)
    p = plan_direct(KM_START, _km_goal(45.0), [NEGLIGIBLE, DOMINANT], max_length=2.0 * exact.length)
    assert p.cost == pytest.approx(exact.cost, rel=1e-5, abs=0.0)
    assert p.length == pytest.approx(exact.length, rel=1e-5, abs=0.0)
    assert p.diagnostics["converged"] and p.diagnostics["polar_threat"] == 1
    # a fixed-N solve also picks the polar family: Hebert's 4-segment minimum (Table 5.1, /1e12)
    s = solve_direct((1.0, 0.0), _goal(45), [RADAR, g.Radar(100.0, 100.0, power=1e-30)], 4, max_length=10.0)
    assert s.family == "polar" and s.polar_threat == 0
    assert s.cost == pytest.approx(0.631784, abs=1e-6)


def test_dominant_radar_beyond_the_existence_limit_still_has_no_optimum():
    with pytest.raises(g.PlanningError, match="Add a length term"):
        plan_direct(KM_START, _km_goal(60.0), [DOMINANT, NEGLIGIBLE])


def test_polar_family_counts_every_threat():
    # a second radar beyond the single-radar optimum: the plan about the first one must avoid it
    a = math.radians(50)
    second = g.Radar(2.2 * math.cos(a / 2), 2.2 * math.sin(a / 2), power=0.1)
    alone = plan_direct(START, _goal(50), [RADAR])
    p = plan_direct(START, _goal(50), [RADAR, second], max_length=10.0)  # slack: a length term makes it well posed
    assert p.diagnostics["polar"] and p.diagnostics["converged"]
    assert p.cost < 0.9 * g.path_exposure(alone.path, [RADAR, second])


def test_a_plan_cut_short_warns_and_says_so():
    """A refinement limit that cannot reach the tolerance: a sub-optimal plan and a PlanningWarning."""
    with pytest.warns(g.PlanningWarning, match=r"stopped before converging .* with 16 segments") as record:
        p = plan_direct(START, _goal(45), [RADAR], max_length=2.0, tolerance=1e-14, max_segments=16)
    assert len(record) == 1
    d = p.diagnostics
    assert not d["converged"] and d["segments"] == 16 and d["cost_change"] > 1e-14 and d["tolerance"] == 1e-14
    assert p.cost > g.single_threat(1.0, 1.0, math.pi / 4).cost  # still a path, above the optimum
    # the same problem given room converges without a warning (the module's filter makes one an error)
    assert plan_direct(START, _goal(45), [RADAR], max_length=2.0).diagnostics["converged"]
