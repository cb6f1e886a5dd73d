"""Fuzzing the numerical planners (issue 30): a plan that starts and ends where asked, or a refusal in words.

The direct (:mod:`rosefly.guidance.planners.direct`), global, keep-in, extremal, minimax and Voronoi
planners and the variable-end goal curves get random and pathological problems (NaN, +-inf, 0,
negative, 1e300, empty and mismatched arrays, a threat on the start, on the start-goal line or on
another threat, start == goal, powers from 1e-300 to 1e300), through ``guidance.plan(method=...)`` and
their own functions. Each call returns a finite plan that starts at the start and ends at the goal
within 1e-6 of the problem's size, no shorter than the straight line and within its length limit,
or raises ValueError, TypeError or a PlanningError with a message; never another exception, never a
NumPy warning, and never more than ``BOUND`` s of CPU. The planners run with small options (coarse
grids, few segments and samples) so the whole file takes a few seconds; ``test_accept_*`` repeats
the sweeps with the default options and more examples (``make accept``).

The regression tests below each reproduce a defect the fuzzing found (each failed before its fix).
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rosefly import guidance as g
from rosefly.guidance import checks
from rosefly.guidance.errors import InfeasiblePlanError, PlanningError, PlanningWarning
from rosefly.guidance.goal_curves import GoalCircle, GoalLine
from rosefly.guidance.planners import direct, extremal, global_planner, keep_in, minimax, voronoi

BOUND = 10.0
"""s of CPU per call with the small options here (the slowest seen: a two-threat global plan with a keep-in
range, ~1 s on the shared 2-core machine); the default options take up to ~10 s (direct, two threats, keep-in)."""
ACCEPT_BOUND = 60.0
"""s of CPU per call with the default options (``test_accept_*``)."""
EXAMPLES = 12
FUZZ = settings(derandomize=True, max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
ACCEPT = settings(derandomize=True, max_examples=150, deadline=None,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

START, GOAL = (-10000.0, 0.0), (10000.0, 0.0)
PATHOLOGICAL = [math.nan, math.inf, -math.inf, 0.0, -1.0, 1e300, -1e300, 1e-300, 1e7, 1e8, None, "x", True]
XY = st.tuples(st.floats(-12000.0, 12000.0), st.floats(-12000.0, 12000.0))


def _threat(kind, east, north, power=1.0):
    """A Radar or PassiveSensor, or None when it refuses (in words)."""
    try:
        return kind(east, north, power)
    except (ValueError, TypeError) as exc:
        assert str(exc)
        return None


@st.composite
def problems(draw, *, threats=(1, 3), constraints=("max_length",), kinds=(g.Radar, g.PassiveSensor)):
    """A valid problem (start, goal, threats, the constraints asked for), then, in every other example, one
    field made pathological: a non-finite, zero, negative, huge or mistyped value; end points equal, on a
    threat or 1 mm from one; no threats, coincident threats, a threat on the start-goal line, extreme powers;
    a limit at, just below or far beyond the distance."""
    fields = {"start": draw(st.one_of(st.just(START), XY)), "goal": draw(st.one_of(st.just(GOAL), XY))}
    n = draw(st.integers(*threats))
    fields["threats"] = [t for t in (_threat(draw(st.sampled_from(kinds)), *draw(XY), draw(st.sampled_from([1.0, 0.5, 3.0])))
                                     for _ in range(n)) if t is not None]
    d = max(math.dist(fields["start"], fields["goal"]), 1.0)
    if "max_length" in constraints:
        fields["max_length"] = draw(st.floats(1.02, 2.5)) * d
    if "max_range" in constraints:
        reach = max([math.dist(p, t.position) for t in fields["threats"] for p in (fields["start"], fields["goal"])]
                    + [d])
        fields["max_range"] = draw(st.floats(1.0, 1.6)) * reach
    if "length_weight" in constraints:
        fields["length_weight"] = draw(st.sampled_from([1e-17, 1e-16, 1e-15]))
    names = list(fields)
    which = draw(st.integers(0, 2 * len(names) - 1))
    if which < len(names):
        name = names[which % len(names)]
        fields[name] = draw(_pathological(name, fields, d))
    return fields


def _pathological(name, fields, d):
    if name in ("start", "goal"):
        other = fields["goal" if name == "start" else "start"]
        threats = fields["threats"] or [g.Radar(0.0, 0.0)]
        on = [tuple(t.position) for t in threats] + [(t.east, t.north + 1e-3) for t in threats]
        return st.one_of(st.sampled_from([other, (), (1.0,), (1.0, 2.0, 3.0), "ab", None] + on),
                         st.tuples(st.sampled_from(PATHOLOGICAL[:10]), st.floats(-1e4, 1e4)))
    if name == "threats":
        s, f = np.asarray(fields["start"], float), np.asarray(fields["goal"], float)
        t = fields["threats"][0] if fields["threats"] else g.Radar(*(0.5 * (s + f)))
        placed = [[], [t, t], [t, type(t)(t.east, t.north)], "x", [t, "x"], None]
        for point in (s, 0.5 * (s + f), s + (0.0, 1e-3), s + 0.25 * (f - s)):
            placed.append([_threat(g.Radar, *point)] + fields["threats"][1:])
        for power in (1e-100, 1e100, 1e-300, 1e300):
            placed.append([_threat(type(t), t.east, t.north, power)] + fields["threats"][1:])
        return st.sampled_from(placed)
    return st.sampled_from(PATHOLOGICAL + [d, d * (1 + 1e-12), d * (1 - 1e-6), 1e-3])


def _call(bound, function, *args, **kwargs):
    """The call's result, or None after a refusal in words; any other exception, a NumPy warning or more
    than ``bound`` s of CPU fails the test (a PlanningWarning, the stated "stopped before converging", is allowed)."""
    started = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            warnings.simplefilter("ignore", PlanningWarning)
            return function(*args, **kwargs)
    except (ValueError, TypeError, PlanningError) as exc:
        assert str(exc), f"{type(exc).__name__} without a message"
        return None
    finally:
        spent = time.process_time() - started
        assert spent < bound, f"{getattr(function, '__name__', function)} took {spent:.1f} s of CPU (over {bound} s)"


def _check_plan(plan, start, goal, max_length=None, length=None):
    """The cheap check: finite, from the start to the goal, no shorter than the line, within the limit."""
    path = np.asarray(plan.path)
    assert path.ndim == 2 and path.shape[1] == 2 and np.all(np.isfinite(path))
    assert math.isfinite(plan.cost) and plan.cost >= 0.0 and math.isfinite(plan.length)
    d = math.dist(start, goal)
    assert math.dist(path[0], start) <= 1e-6 * d and math.dist(path[-1], goal) <= 1e-6 * d
    assert plan.length >= d * (1.0 - 1e-9)
    limit = length if length is not None else max_length
    if limit is not None:
        assert plan.length <= float(limit) * (1.0 + plan.constraint_tolerance) + 1e-9 * d


def _plan_checked(bound, function, start, goal, threats, **kwargs):
    plan = _call(bound, function, start, goal, threats, **kwargs)
    if plan is not None:
        _check_plan(plan, start, goal, kwargs.get("max_length"), kwargs.get("length"))
    return plan


# --- guidance.plan(method=...) with the default options: the fast planners -----------------------------

def _plan(bound, function, fields, **options):
    fields = dict(fields)
    start, goal, threats = fields.pop("start"), fields.pop("goal"), fields.pop("threats")
    return _plan_checked(bound, function, start, goal, threats, **fields, **options)


@FUZZ
@given(problems(threats=(1, 1), constraints=("max_range",), kinds=(g.Radar, g.PassiveSensor)))
def test_keep_in(fields):
    """The keep-in closed form (extremal, circle, extremal): milliseconds, default options."""
    _plan(BOUND, g.plan, fields, method="keep-in")


@FUZZ
@given(problems(threats=(1, 1), constraints=()), st.sampled_from(["closed-form", "auto"]))
def test_one_threat_free(fields, method):
    _plan(BOUND, g.plan, fields, method=method)


@FUZZ
@given(problems(threats=(1, 1)))
def test_one_threat_fuel_limit(fields):
    _plan(BOUND, g.plan, fields, method="constrained")


@FUZZ
@given(problems(threats=(2, 3), kinds=(g.Radar,)), st.one_of(st.just(0.25), st.sampled_from(PATHOLOGICAL)))
def test_voronoi(fields, margin):
    """The graph path alone (``refine=True``, a direct solve along it, is in the accept sweep)."""
    _plan(BOUND, voronoi.plan_voronoi, fields, margin=margin)


@FUZZ
@given(problems(threats=(1, 2)), st.one_of(st.just(0.25), st.sampled_from(PATHOLOGICAL)))
def test_minimax(fields, step):
    """Minimax re-plans against the worst threat every ``step`` m (one constrained solve per threat per step):
    here a step of a quarter of the distance, or a pathological one (the default 2 % is in the accept sweep)."""
    if step == 0.25 and not isinstance(step, bool):
        try:
            step = 0.25 * max(math.dist(fields["start"], fields["goal"]), 1.0)
        except (TypeError, ValueError):  # a pathological end point: the planner refuses it first
            step = 4000.0
        step = step if math.isfinite(step) else 4000.0
    _plan(BOUND, g.plan, fields, method="minimax", options={"step": step})


# --- the iterative planners with small options -----------------------------------------------------------

CONSTRAINTS = st.sampled_from([("max_length",), ("max_range",), ("length_weight",), ("max_length", "max_range")])


@FUZZ
@given(st.data(), CONSTRAINTS)
def test_direct(data, constraints):
    fields = data.draw(problems(threats=(1, 2), constraints=constraints))
    _plan(BOUND, direct.plan_direct, fields, max_segments=8, samples=64)


@FUZZ
@given(st.data(), CONSTRAINTS)
def test_global(data, constraints):
    fields = data.draw(problems(threats=(1, 3), constraints=constraints))
    try:
        problem = g.PlanningProblem(fields.pop("start"), fields.pop("goal"), fields.pop("threats"), **fields)
    except (ValueError, TypeError) as exc:  # the problem refuses in words; the planner is not reached
        assert str(exc)
        return
    plan = _call(BOUND, global_planner.plan_global, problem, grid_points=31, samples=64)
    if plan is not None:
        _check_plan(plan, problem.start, problem.goal, problem.max_length)


GUESS = st.one_of(st.none(), st.none(), st.just([START, (0.0, 4000.0), GOAL]),
                  st.sampled_from([[], [[math.nan, 0.0], GOAL], np.zeros((3, 3)), "ab", [START, (0.0, 1e300), GOAL]]))


@FUZZ
@given(st.data(), st.sampled_from([("max_length",), ("length",), ()]), GUESS)
def test_extremal(data, constraints, guess):
    fields = data.draw(problems(threats=(1, 2), constraints=("max_length",) if constraints else ()))
    if constraints == ("length",) and "max_length" in fields:
        fields["length"] = fields.pop("max_length")
    _plan(BOUND, extremal.plan_extremal, fields, guess=guess, samples=64)


CURVE = st.one_of(
    st.builds(lambda p, d: _curve(GoalLine, p, d), st.one_of(XY, st.tuples(st.sampled_from(PATHOLOGICAL[:10]),
                                                                            st.just(0.0))),
              st.sampled_from([(0.0, 1.0), (1.0, 0.0), (0.6, 0.8), (0.0, 0.0), (math.nan, 1.0)])),
    st.builds(lambda c, r: _curve(GoalCircle, c, r), XY, st.one_of(st.floats(1.0, 20000.0),
                                                                   st.sampled_from(PATHOLOGICAL))))


def _curve(kind, a, b):
    try:
        return kind(a, b)
    except (ValueError, TypeError) as exc:
        assert str(exc)
        return None


@FUZZ
@given(problems(threats=(1, 1), constraints=()), CURVE, st.sampled_from(["closed-form", "auto"]))
def test_goal_curves(fields, curve, method):
    """The variable end point (Sec. 8.3) over the one-threat closed form: the plan ends on the curve."""
    if curve is None:
        return
    start = fields["start"]
    plan = _call(BOUND, g.plan, start, curve, fields["threats"], method=method)
    if plan is not None:
        path = np.asarray(plan.path)
        assert np.all(np.isfinite(path)) and math.isfinite(plan.cost)
        assert math.dist(path[0], start) <= 1e-6 * max(1.0, plan.length)
        assert curve.distance_to(path[-1]) <= 1e-6 * max(1.0, plan.length)


@FUZZ
@given(r=st.one_of(st.floats(1.0, 1e5), st.sampled_from(PATHOLOGICAL)),
       max_range=st.one_of(st.floats(1.0, 1e5), st.sampled_from(PATHOLOGICAL)),
       phi=st.one_of(st.floats(0.0, 1.5707963), st.sampled_from(PATHOLOGICAL)), k=st.sampled_from([1, 3, 0, -1, 2.5, True]))
def test_keep_in_formulas(r, max_range, phi, k):
    angles = _call(BOUND, keep_in.tangent_angle, r, max_range, k)
    if angles is not None:
        assert 0.0 <= angles[0] <= 0.5 * math.pi and angles[1] >= 0.0
    length = _call(BOUND, keep_in.extremal_length, phi, max_range, k)
    if length is not None:
        assert math.isfinite(length) and length >= 0.0


# --- the defects the fuzzing found: each test failed before its fix ---------------------------------------

TWO = [g.Radar(0.0, 2000.0), g.Radar(0.0, -3000.0)]


@pytest.mark.parametrize("method", ["direct", "global", "keep-in"])
def test_a_keep_in_range_of_1e300_is_refused(method):
    """Before: OverflowError (direct: rr**2), a RuntimeWarning and a NaN path (keep-in), overflow in the grid (global)."""
    with pytest.raises(PlanningError, match=r"max_range must be at most 1e\+08 m") as info:
        g.plan(START, GOAL, TWO[:1] if method == "keep-in" else TWO, method=method, max_range=1e300)
    assert info.value.field == "max_range"


def test_a_fuel_limit_of_1e300_is_refused():
    """Before: OverflowError from the global planner's region (major**2)."""
    with pytest.raises(PlanningError, match=r"max_length must be at most 1e\+08 m"):
        g.plan(START, GOAL, TWO, max_length=1e300)


@pytest.mark.parametrize("power", [1e300, 1e-300, 0.0])
def test_powers_beyond_the_range_are_refused(power):
    """Before: 1e300 overflowed the direct planner's gradient, 1e-300 left exposures subnormal (8 s of CPU)."""
    with pytest.raises(ValueError, match=r"Radar.power must be finite and in \[1e-100, 1e\+100\]"):
        g.Radar(0.0, 2000.0, power)
    assert checks.POWER_RANGE == (1e-100, 1e100)


def test_an_end_point_beyond_the_coordinate_range_is_refused():
    with pytest.raises(PlanningError, match=r"start must lie within \+-1e\+07 m") as info:
        g.PlanningProblem((1e300, 0.0), GOAL, TWO, max_length=3e4)
    assert info.value.field == "start"


def test_a_weak_length_weight_is_refused_by_the_global_planner():
    """Before: OverflowError (a region of 6.8e288 m); a threat 1 mm from the start: 'invalid value' warnings."""
    with pytest.raises(PlanningError, match="too weak a length term") as info:
        g.plan(START, GOAL, TWO, method="global", length_weight=1e-300)
    assert info.value.field == "length_weight"
    with pytest.raises(PlanningError, match="too weak a length term"):
        g.plan(START, GOAL, [g.Radar(-10000.0, 1e-3)], method="global", length_weight=1e-300)


def test_a_region_too_large_for_the_grid_is_refused_in_words():
    """Before: 'the global planner's path descent did not reach its source' (start and goal in one cell)."""
    with pytest.raises(PlanningError, match="too large for a grid of 161 points"):
        g.plan(START, GOAL, TWO, method="global", max_length=1e8)


def test_a_limit_at_the_distance_through_a_threat_is_infeasible():
    """Before: minimax returned a plan of infinite cost (the straight segment through the radar)."""
    with pytest.raises(InfeasiblePlanError, match="runs through the radar") as info:
        g.plan(START, GOAL, [g.Radar(0.0, 0.0)], method="minimax", max_length=20000.0)
    assert info.value.field == "max_length"


def test_minimax_refuses_a_plan_of_more_than_max_steps_up_front():
    """Before: 5000 re-plans (over 10 s of CPU) along a 1e7 m detour, then the refusal."""
    started = time.process_time()
    with pytest.raises(PlanningError, match="more than MAX_STEPS = 5000 steps of 400 m"):
        g.plan(START, GOAL, [g.Radar(0.0, 2000.0)], method="minimax", max_length=1e7)
    assert time.process_time() - started < 2.0


@pytest.mark.parametrize("call", [
    lambda: direct.solve_direct(START, GOAL, TWO, 10**6, max_length=25000.0),
    lambda: direct.solve_direct(START, GOAL, TWO, 4, max_length=25000.0, smooth=True, samples=10**9),
    lambda: direct.plan_direct(START, GOAL, TWO, max_length=25000.0, samples=10**9),
    lambda: global_planner.plan_global(g.PlanningProblem(START, GOAL, TWO, max_length=25000.0), grid_points=10**6),
], ids=["segments", "samples", "plan samples", "grid points"])
def test_options_beyond_their_maxima_are_refused_at_once(call):
    """Before: minutes of CPU (segments), MemoryError of 37 GiB (samples) and of 4 EiB (grid points)."""
    started = time.process_time()
    with pytest.raises(PlanningError, match=r"must be an integer in \["):
        call()
    assert time.process_time() - started < 0.5


@pytest.mark.parametrize("args, match", [((3000.0, 0.0, 3), "max_range must be a finite length > 0 m"),
                                         ((1e300, 5000.0, 3), r"r must be at most 1e\+08 m"),
                                         ((3000.0, 5000.0, 0), r"k \(the threat's exponent less one\)")])
def test_the_keep_in_tangent_angle_refuses_in_words(args, match):
    """Before: ZeroDivisionError (R = 0, k = 0) and OverflowError (r = 1e300)."""
    with pytest.raises(PlanningError, match=match):
        keep_in.tangent_angle(*args)
    with pytest.raises(PlanningError, match=r"k \(the threat's exponent less one\)"):
        keep_in.extremal_length(0.3, 5000.0, 0)


def test_a_voronoi_margin_of_1e300_is_refused():
    """Before: QhullError QH6014 (no finite points to triangulate)."""
    with pytest.raises(PlanningError, match=r"margin must be a fraction in \(0, 100\]"):
        voronoi.plan_voronoi(START, GOAL, TWO, max_length=30000.0, margin=1e300)


def test_an_extremal_tolerance_below_solve_bvps_floor_is_refused():
    """Before: solve_bvp's UserWarning "`tol` is too low, setting to 2.22e-14"."""
    with pytest.raises(PlanningError, match="solve_bvp's floor"):
        extremal.plan_extremal(START, GOAL, TWO[:1], max_length=25000.0, tol=1e-300)


def test_the_closed_form_length_near_the_threat_is_the_radial_distance():
    """Before: a goal 0.25 m from a radar 10 km from the start, at a polar angle of 1e-5 rad, had a length of
    -0.25 m (the length quadrature missed its spike, an IntegrationWarning), and a goal 1e7 m out an
    IntegrationWarning; the path is then almost radial, so its length lies between the chord and the chord
    plus the arc ``max(r0, rf) * theta_f`` (independent bounds)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for k, rf, theta_f in ((4, 0.25, 1e-5), (4, 1.0, 1e-4), (2, 0.25, 1e-5), (4, 1e-6, 1e-6),
                               (4, 1e7, 1e-5), (2, 1e7, 1e-4)):  # the goal far beyond: the spike at the end
            solution = g.single_threat(10000.0, rf, theta_f, k)
            chord = math.dist((10000.0, 0.0), (rf * math.cos(theta_f), rf * math.sin(theta_f)))
            assert chord * (1 - 1e-12) <= solution.length <= chord + max(10000.0, rf) * theta_f


def test_a_goal_curve_beside_unreachable_end_points_gives_a_finite_plan():
    """Before: Brent's bounded search met the infinite values of end points beyond the existence limit and
    made NaNs ('invalid value encountered', from scipy's parabolic step)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan = g.plan(START, GoalCircle((180.0, 0.0), 2981.0), [g.Radar(0.0, 0.0)], method="closed-form")
    assert math.isfinite(plan.cost) and abs(math.dist(plan.path[-1], (180.0, 0.0)) - 2981.0) <= 1e-6 * plan.length


def test_the_class_curve_refuses_what_it_cannot_evaluate():
    """Before: AttributeError for a problem that is not one, IndexError for no lengths, and seconds of global
    planning before a failure for a length of -1 m."""
    from rosefly.guidance.missions.class_curves import ClassCurve

    with pytest.raises(TypeError, match="problem must be a PlanningProblem"):
        ClassCurve(None, "v")
    curve = ClassCurve(g.PlanningProblem(START, GOAL, TWO, max_length=25000.0), "v")
    started = time.process_time()
    for call, match in ((lambda: curve.sample(np.array([])), "non-empty, increasing"),
                        (lambda: curve.sample(np.array([22000.0, math.nan, 23000.0])), "finite lengths"),
                        (lambda: curve.exact(-1.0), "length must be a finite length > 0 m"),
                        (lambda: curve.plan(15000.0), "below the straight-line distance 20000 m"),
                        (lambda: curve.own_optimum(1e300), r"budget must be at most 1e\+08 m")):
        with pytest.raises(PlanningError, match=match):
            call()
    assert time.process_time() - started < 0.5 and curve.global_solves == 0


# --- the long sweeps: default options, more examples (make accept) ----------------------------------------

@pytest.mark.accept  # reason: the default options take seconds per call (direct, global), ~20 min in all
@ACCEPT
@given(st.data(), CONSTRAINTS,
       st.sampled_from(["direct", "global", "auto", "extremal", "minimax", "voronoi", "keep-in"]))
def test_accept_every_planner_with_its_default_options(data, constraints, method):
    fields = data.draw(problems(threats=(1, 1) if method == "keep-in" else (1, 3), constraints=constraints))
    if method == "extremal":
        fields.pop("max_range", None), fields.pop("length_weight", None)
        _plan(ACCEPT_BOUND, extremal.plan_extremal, fields)
        return
    _plan(ACCEPT_BOUND, g.plan, fields, method=method)
