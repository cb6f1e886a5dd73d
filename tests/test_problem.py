"""guidance.PlanningProblem and guidance.check_problem: one validated problem, and whether it is well posed."""

import dataclasses
import math
import time

import numpy as np
import pytest

from rosefly import guidance as g

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

RADAR = g.Radar(0.0, 0.0)
START = (10000.0, 0.0)
GOAL_45 = (7071.068, 7071.068)
GOAL_130 = (-6427.876, 7660.444)


def _goal(theta_f_deg, r=10000.0):
    t = math.radians(theta_f_deg)
    return (r * math.cos(t), r * math.sin(t))


# --- construction -----------------------------------------------------------------------------

def test_fields_are_normalised_and_frozen():
    p = g.PlanningProblem(np.array([10000, 0]), [7071.068, 7071.068], RADAR, max_length=20000)
    assert p.start == (10000.0, 0.0) and type(p.start[0]) is float and p.goal == GOAL_45
    assert p.threats == (RADAR,) and p.max_length == 20000.0 and type(p.max_length) is float
    assert p.length is None and p.max_range is None and p.bounded
    assert p.length_limit == ("max_length", 20000.0)
    assert p.distance == pytest.approx(math.dist(START, GOAL_45), rel=1e-15, abs=0.0)
    assert p == g.PlanningProblem(START, GOAL_45, [RADAR], max_length=20000.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.max_length = 1.0
    with pytest.raises(TypeError):  # the constraints are keyword-only
        g.PlanningProblem(START, GOAL_45, RADAR, 20000.0)
    free = g.PlanningProblem(START, GOAL_45, [RADAR, g.PassiveSensor(5e3, 5e3)])
    assert not free.bounded and free.length_limit is None and len(free.threats) == 2
    _, r0, rf, theta_f = free.polar(1)
    assert r0 == pytest.approx(math.hypot(5e3, 5e3), rel=1e-15, abs=0.0)
    assert rf == pytest.approx(math.dist(GOAL_45, (5e3, 5e3)), rel=1e-15, abs=0.0)


@pytest.mark.parametrize("kwargs, field, fragment", [
    ({"start": (1.0, 2.0, 3.0)}, "start", "start must be a finite (east, north) pair in m"),
    ({"start": (math.nan, 0.0)}, "start", "start must be a finite (east, north) pair in m"),
    ({"start": "north"}, "start", "start must be a finite (east, north) pair in m"),
    ({"goal": (math.inf, 0.0)}, "goal", "goal must be a finite (east, north) pair in m"),
    ({"goal": START}, "goal", "same point"),
    ({"threats": []}, "threats", "at least one threat"),
    ({"start": (0.0, 0.0)}, "start", "the start (0, 0) m lies on a radar at (0, 0) m (threats[0])"),
    ({"goal": (1e-7, 0.0)}, "goal", "the goal (1e-07, 0) m lies on a radar"),
    ({"max_length": -3.0}, "max_length", "max_length must be a finite length > 0 m, got -3.0"),
    ({"max_length": 0.0}, "max_length", "max_length must be a finite length > 0 m"),
    ({"length": math.nan}, "length", "length must be a finite length > 0 m, got nan"),
    ({"length": "long"}, "length", "length must be a finite length > 0 m, got 'long'"),
    ({"max_range": math.inf}, "max_range", "max_range must be a finite length > 0 m, got inf"),
    ({"max_length": 2e4, "length": 1.5e4}, "length", "give either max_length (a fuel limit) or length"),
])
def test_every_field_error_names_its_field(kwargs, field, fragment):
    fields = {"start": START, "goal": GOAL_45, "threats": [RADAR], **kwargs}
    with pytest.raises(g.PlanningError) as info:
        g.PlanningProblem(fields.pop("start"), fields.pop("goal"), fields.pop("threats"), **fields)
    assert info.value.field == field
    assert fragment in str(info.value)
    assert isinstance(info.value, ValueError)


def test_a_threat_of_the_wrong_type_is_a_type_error_too():
    for threats in ([RADAR, (0.0, 5.0)], 3.0):
        with pytest.raises(TypeError) as info:
            g.PlanningProblem(START, GOAL_45, threats)
        assert isinstance(info.value, g.PlanningError) and info.value.field == "threats"


def test_plan_takes_a_problem_or_its_fields():
    problem = g.PlanningProblem(START, GOAL_130, RADAR, max_length=40e3)
    a = g.plan(problem)
    b = g.plan(START, GOAL_130, [RADAR], max_length=40e3)
    assert a.method == b.method == "constrained"
    np.testing.assert_array_equal(a.path, b.path)
    assert a.cost == b.cost and dict(a.diagnostics) == dict(b.diagnostics)
    with pytest.raises(g.PlanningError, match="not both"):
        g.plan(problem, max_length=30e3)
    with pytest.raises(g.PlanningError, match="needs start, goal and threats") as info:
        g.plan(START, GOAL_45)
    assert info.value.field == "threats"


# --- check_problem ----------------------------------------------------------------------------

TWO = [g.Radar(0.0, 5e3), g.Radar(0.0, -5e3)]
L_STAR = g.single_threat(10000.0, 10000.0, math.radians(45.0)).length  # 13229 m


@pytest.mark.parametrize("start, goal, threats, kwargs, method", [
    (START, GOAL_45, [RADAR], {}, "closed-form"),
    (START, GOAL_45, [RADAR], {"max_length": 20e3}, "closed-form"),           # inactive fuel limit
    (START, GOAL_45, [RADAR], {"max_length": 12e3}, "constrained"),           # active fuel limit
    (START, GOAL_45, [RADAR], {"length": 17198.0}, "constrained"),            # exact length
    (START, GOAL_130, [RADAR], {"max_length": 40e3}, "constrained"),          # beyond 60 deg: always active
    (START, GOAL_130, [RADAR], {"max_range": 20e3}, "keep-in"),               # keep-in, binding
    (START, _goal(170.0), [g.PassiveSensor(0.0, 0.0)], {}, "closed-form"),    # passive below 180 deg
    ((-30e3, 0.0), (30e3, 0.0), TWO, {"max_length": 84e3}, "global"),         # several threats
])
def test_auto_picks_todays_planner(start, goal, threats, kwargs, method):
    problem = g.PlanningProblem(start, goal, threats, **kwargs)
    assert g.check_problem(problem) == method
    assert g.check_problem(problem, method) == method
    if method not in ("direct", "global"):  # these solves take seconds; tests/test_direct.py, test_global.py plan them
        assert g.plan(problem).method == method


def test_check_problem_runs_no_planner():
    # the two-radar plan takes about a second (tests/test_direct.py); its check is arithmetic
    problem = g.PlanningProblem((-30e3, 0.0), (30e3, 0.0), TWO, max_length=84e3)
    started = time.perf_counter()
    for _ in range(100):
        g.check_problem(problem)
    assert (time.perf_counter() - started) / 100 < 1e-3


@pytest.mark.parametrize("threat, theta_f, limit", [(g.Radar(0.0, 0.0), 75.0, 60), (g.Radar(0.0, 0.0), -60.0, 60),
                                                    (g.PassiveSensor(0.0, 0.0), 180.0, 180)])
def test_no_optimum_without_a_constraint(threat, theta_f, limit):
    problem = g.PlanningProblem(START, _goal(theta_f), threat)
    for method in ("auto", "closed-form", "direct", "constrained"):
        with pytest.raises(g.NoOptimalPathError, match=f">= {limit} deg") as info:
            g.check_problem(problem, method)
        assert info.value.field is None
        # the go-around infimum (Eq. 3.45) by hand: (Ro**-k + Rf**-k) / k
        k = threat.exponent - 1
        assert info.value.infimum_cost == pytest.approx(2.0 * 1e4**-k / k, rel=1e-12, abs=0.0)
    for bound in ({"max_length": 40e3}, {"length": 40e3}, {"max_range": 20e3}):
        assert g.check_problem(g.PlanningProblem(START, _goal(theta_f), threat, **bound)) in ("constrained", "keep-in")


@pytest.mark.parametrize("exponent, limit_deg", [(4, 60.0), (2, 180.0)])
def test_within_a_microradian_of_the_limit_counts_as_at_it(exponent, limit_deg):
    threat = g.Radar(0.0, 0.0) if exponent == 4 else g.PassiveSensor(0.0, 0.0)
    limit = math.radians(limit_deg)
    for theta_f, exists in ((limit - 0.9e-6, False), (limit - 1.1e-6, True)):
        problem = g.PlanningProblem(START, _goal(math.degrees(theta_f)), threat)
        assert g.problem.optimum_exists(problem.polar()[3], exponent) is exists
        if exists:
            assert g.check_problem(problem) == "closed-form"
            continue
        with pytest.raises(g.NoOptimalPathError):
            g.check_problem(problem)
        with pytest.raises(g.NoOptimalPathError):
            g.plan(problem)
        # with a fuel limit the constrained planner takes it (the closed form refuses it by name)
        limited = g.PlanningProblem(START, _goal(math.degrees(theta_f)), threat, max_length=60e3)
        assert g.check_problem(limited) == "constrained"
        with pytest.raises(g.PlanningError, match="no optimal path exists") as info:
            g.check_problem(limited, "closed-form")
        assert info.value.field == "method"


@pytest.mark.parametrize("threats", [[RADAR], TWO])
@pytest.mark.parametrize("name", ["max_length", "length"])
def test_a_length_below_the_distance_is_refused(threats, name):
    d = math.dist(START, GOAL_45)
    problem = g.PlanningProblem(START, GOAL_45, threats, **{name: 0.99 * d})
    with pytest.raises(g.LengthBoundError, match=r"shorter than the straight line .*Remark 5\.3\.1") as info:
        g.check_problem(problem)
    assert info.value.field == name and info.value.which == "distance"
    assert info.value.bound == pytest.approx(d, rel=1e-15, abs=0.0) and info.value.length == 0.99 * d
    assert isinstance(info.value, g.InfeasiblePlanError)
    # the distance itself (to round-off) is a length the straight segment has
    assert g.check_problem(g.PlanningProblem(START, GOAL_45, threats, **{name: d})) in ("constrained", "global")


def test_a_keep_in_range_must_hold_the_end_points():
    problem = g.PlanningProblem(START, (0.0, 15e3), [RADAR, g.Radar(0.0, 14e3)], max_range=12e3)
    with pytest.raises(g.InfeasiblePlanError, match="the goal is 15000 m from the radar at .0, 0. m, beyond "
                                                    "max_range = 12000 m") as info:
        g.check_problem(problem)
    assert info.value.field == "max_range"


@pytest.mark.parametrize("method, threats, kwargs, fragment", [
    ("closed-form", TWO, {"max_length": 84e3}, "'closed-form' handles exactly one threat, got 2"),
    ("constrained", TWO, {"max_length": 84e3}, "'constrained' handles exactly one threat, got 2"),
    ("closed-form", [RADAR], {"max_range": 20e3}, "'closed-form' does not take max_range"),
    ("constrained", [RADAR], {"max_range": 20e3}, "'constrained' does not take max_range"),
    ("closed-form", [RADAR], {"length": 17198.0}, "no exact-length variant"),
    ("closed-form", [RADAR], {"max_length": 12e3}, "the closed-form optimum is 13229 m long, above max_length = 12000"),
    ("constrained", [RADAR], {}, "exactly one of max_length (a fuel limit) and length"),
    ("magic", [RADAR], {}, "unknown planning method 'magic'; available: auto, closed-form, constrained, global, keep-in, direct, minimax, voronoi"),
])
def test_a_method_that_cannot_solve_the_problem_names_the_method(method, threats, kwargs, fragment):
    start, goal = ((-30e3, 0.0), (30e3, 0.0)) if len(threats) == 2 else (START, GOAL_45)
    problem = g.PlanningProblem(start, goal, threats, **kwargs)
    with pytest.raises(g.PlanningError) as info:
        g.check_problem(problem, method)
    assert info.value.field == "method" and fragment in str(info.value)
    with pytest.raises(g.PlanningError) as planned:  # plan() refuses it the same way, before solving
        g.plan(problem, method=method)
    assert str(planned.value) == str(info.value)


def test_the_closed_form_beyond_its_limit_says_what_to_use():
    problem = g.PlanningProblem(START, GOAL_130, RADAR, max_length=40e3)
    with pytest.raises(g.PlanningError, match=r"no optimal path exists .* use method 'constrained'") as info:
        g.check_problem(problem, "closed-form")
    assert info.value.field == "method"


def test_check_problem_takes_a_problem():
    with pytest.raises(TypeError, match="PlanningProblem"):
        g.check_problem((START, GOAL_45, [RADAR]))
