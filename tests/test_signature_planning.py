"""Signature-weighted planning (issue 23 item 5): the evaluator, the direct method's objective and optimum, refusals.

Independent checks: the evaluator (Gauss-Legendre in the line-of-sight angle) against a brute-force
trapezoid of ``sigma(line_of_sight_body(...)) P / r**4`` on densely resampled points, and against the
exact planar exposure for ``SphereRCS(1)`` at the threat's own height; the direct method's gradient
against central differences; its optimum at fixed ``N`` against Nelder-Mead on the same knots scored by
the evaluator; the thin ellipsoid's route against the isotropic one.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import minimize

from rosefly.guidance import (EllipsoidRCS, PassiveSensor, PlanningError, PlanningProblem, Radar, SphereRCS,
                              check_problem, example_table, line_of_sight_body, path_exposure, plan)
from rosefly.guidance.planners.direct import plan_direct
from rosefly.guidance.planners.direct.transcription import _make_family, _normalised
from rosefly.guidance.planners.direct.weighted_objective import weighted_exposure_gradient

THIN = EllipsoidRCS((6.0, 0.5, 0.5))  # ~113 m^2 broadside, 0.0055 m^2 nose-on
ALTITUDE = 1500.0
RADAR = Radar(0.0, 0.0)
START = (10000.0, 0.0)
GOAL = (10000.0 * math.cos(math.radians(45.0)), 10000.0 * math.sin(math.radians(45.0)))
BUDGET = 20000.0  # without a length term the weighted problem runs away (radial legs nose/tail on)


def _brute(path, threats, signature, altitude, n=100001):
    """Trapezoid of the weighted rate on ``n`` points per segment, heading along the segment."""
    total = 0.0
    for a, b in zip(path[:-1], path[1:]):
        t = np.linspace(0.0, 1.0, n)
        p = a + t[:, None] * (b - a)
        heading = math.atan2(b[0] - a[0], b[1] - a[1])
        aircraft = np.column_stack([p, np.full(n, altitude)])
        for threat in threats:
            radar = np.array([threat.east, threat.north, threat.up])
            r2 = np.sum((aircraft - radar) ** 2, axis=1)
            if threat.exponent == 4:
                rate = signature.rcs(line_of_sight_body(aircraft, radar, heading, 0.0, 0.0)) * threat.power / r2**2
            else:
                rate = threat.power / r2
            total += np.trapezoid(rate, dx=float(np.hypot(*(b - a))) / (n - 1))
    return total


PATH = np.array([[0.0, 0.0], [5000.0, 1000.0], [9000.0, -2000.0], [12000.0, 4000.0]])


@pytest.mark.parametrize("signature", [SphereRCS(2.0), THIN, example_table()], ids=["sphere", "ellipsoid", "table"])
def test_the_weighted_evaluator_matches_a_brute_force_trapezoid(signature):
    threats = [Radar(3000.0, 2000.0, power=2.0, up=100.0), PassiveSensor(1000.0, 500.0, power=0.5)]
    value = path_exposure(PATH, threats, signature, ALTITUDE)
    # the trapezoid's own error at 1e5 points per segment is ~1e-10 relative (the table's kinks)
    assert value == pytest.approx(_brute(PATH, threats, signature, ALTITUDE), rel=1e-8)


def test_a_unit_sphere_at_the_threats_height_is_the_exact_planar_exposure():
    threats = [Radar(3000.0, 2000.0, power=2.0, up=100.0), PassiveSensor(1000.0, 500.0, up=100.0)]
    assert path_exposure(PATH, threats, SphereRCS(1.0), 100.0) == pytest.approx(path_exposure(PATH, threats),
                                                                              rel=1e-12)


def test_the_direct_objective_is_the_evaluator_and_its_gradient_matches_central_differences():
    rng = np.random.default_rng(1)
    points = np.cumsum(rng.normal(size=(12, 2)) * 800.0, axis=0) + [3000.0, -2000.0]
    for signature in (SphereRCS(2.0), THIN):
        cost, grad = weighted_exposure_gradient(points, (RADAR,), (ALTITUDE,), signature)
        assert cost == pytest.approx(path_exposure(points, [RADAR], signature, ALTITUDE), rel=1e-12)
        fd, h = np.zeros_like(points), 1e-3
        for i in range(points.shape[0]):
            for j in range(2):
                up, down = points.copy(), points.copy()
                up[i, j] += h
                down[i, j] -= h
                fd[i, j] = (weighted_exposure_gradient(up, (RADAR,), (ALTITUDE,), signature)[0]
                            - weighted_exposure_gradient(down, (RADAR,), (ALTITUDE,), signature)[0]) / (2 * h)
        assert np.max(np.abs(fd - grad)) <= 1e-7 * np.max(np.abs(grad))  # central differences: ~1e-9 measured


def _problem(signature=THIN):
    return PlanningProblem(START, GOAL, [RADAR], signature=signature, altitude=ALTITUDE, max_length=BUDGET)


def test_the_direct_weighted_optimum_matches_a_nelder_mead_search_scored_by_the_evaluator():
    problem = _problem()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # N fixed at 4: "stopped before converging"
        planned = plan_direct(problem, initial_segments=4, max_segments=4, samples=512)
    normal = _normalised(problem)
    family = _make_family(normal, 4, True, 512)

    def cost(x):
        path = normal.to_physical(family.vertices(x)[0])
        excess = max(0.0, float(np.sum(np.hypot(*np.diff(path, axis=0).T))) / BUDGET - 1.0)
        return path_exposure(path, [RADAR], THIN, ALTITUDE) / planned.cost + 1e6 * excess  # penalty: the budget

    # the plan's knots as the polar family's unknowns: (r / scale)**3 about the radar
    knots = np.asarray(planned.solution.knots)[1:-1]
    x_plan = (np.hypot(*(knots - RADAR.position).T) / normal.scale) ** 3
    best = min((minimize(cost, x_plan * f, method="Nelder-Mead",
                         options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000}) for f in (1.0, 0.9, 1.1)),
               key=lambda r: r.fun)
    # the planner is no worse than the search (SLSQP meets the budget to 1e-8, the penalty to ~1e-9)
    assert planned.cost <= best.fun * planned.cost * (1.0 + 1e-6)
    assert planned.cost == pytest.approx(best.fun * planned.cost, rel=1e-5)


def test_a_long_thin_ellipsoid_flies_a_visibly_different_and_much_less_exposed_route():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        weighted = plan(START, GOAL, [RADAR], signature=THIN, altitude=ALTITUDE, max_length=BUDGET)
    isotropic = plan(START, GOAL, [RADAR], max_length=BUDGET)
    assert (isotropic.method, weighted.method) == ("closed-form", "direct")
    assert weighted.details["signature_weighted"] is True
    assert weighted.cost == pytest.approx(path_exposure(weighted.path, [RADAR], THIN, ALTITUDE), rel=1e-12)
    scored = path_exposure(isotropic.path, [RADAR], THIN, ALTITUDE)
    gain = scored / weighted.cost
    # measured 11.66: the isotropic optimum (13.2 km) shows the radar its beam on the way round; the
    # weighted plan uses the 20 km budget to keep the radar off the beam
    assert gain > 10.0
    deviation = max(float(np.min(np.hypot(*(isotropic.path - p).T))) for p in weighted.path)
    assert deviation > 1000.0  # m: visibly different


def test_the_planners_derived_for_an_isotropic_target_refuse_a_signature_problem():
    problem = _problem()
    for method in ("closed-form", "constrained", "keep-in", "minimax"):
        with pytest.raises(PlanningError, match=f"method '{method}' does not apply to a signature-weighted") as error:
            check_problem(problem, method)
        assert "depends on the heading" in str(error.value) and error.value.field == "method"
    assert check_problem(problem) == "direct"
    two = PlanningProblem(START, GOAL, [RADAR, Radar(5000.0, 8000.0)], signature=THIN, altitude=ALTITUDE,
                          max_length=BUDGET)
    assert check_problem(two) == "global"


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"signature": THIN}, "needs altitude"),
    ({"signature": THIN, "altitude": math.nan}, "finite"),
    ({"signature": THIN, "altitude": 50.0}, "above every threat's up"),
    ({"altitude": 1500.0}, "without a signature"),
])
def test_a_signature_problem_without_a_valid_altitude_is_refused_naming_the_field(kwargs, message):
    with pytest.raises(PlanningError, match=message) as error:
        PlanningProblem(START, GOAL, [Radar(0.0, 0.0, up=100.0)], **kwargs)
    assert error.value.field == "altitude"


def test_a_signature_that_is_not_one_is_refused_naming_the_field():
    with pytest.raises(PlanningError) as error:
        PlanningProblem(START, GOAL, [RADAR], signature="ellipsoid", altitude=ALTITUDE)
    assert error.value.field == "signature"
