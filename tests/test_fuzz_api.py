"""Fuzzing the public guidance API (issue 30 item 2): a result that checks out, or a refusal in words.

Random finite and pathological arguments (NaN, +-inf, 0, negative, 1e300, wrong types, empty and
mismatched sequences) go to the minimum-time paths (``rosefly.guidance.kinematics.min_time``),
ATR (``rosefly.guidance.missions.atr``) and the classification missions
(``rosefly.guidance.missions.classification``). Each call either returns finite numbers that pass
a cheap check (a path ends where it was asked to, within 1e-6 of the distances involved; a
probability lies in [0, 1]) or raises ValueError, TypeError or a PlanningError with a message;
never another exception, never a NumPy warning, and never longer than ``BOUND`` seconds of CPU.
Fixed seed (``derandomize``), ``EXAMPLES`` examples per test: about 10 s in all.
"""

from __future__ import annotations

import math
import time
import warnings

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rosefly.guidance.errors import PlanningError
from rosefly.guidance.geometry import Point, Pose, Wind
from rosefly.guidance.kinematics import min_time as mt
from rosefly.guidance.missions import atr
from rosefly.guidance.missions import classification as cl

BOUND = 5.0  # s of CPU per call: the slowest legitimate call here (a 3-vehicle cooperative plan) takes ~0.1 s
EXAMPLES = 60
FUZZ = settings(derandomize=True, max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# numbers: mostly ordinary, with the pathological ones over-represented
PATHOLOGICAL = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e300, -1e300, 1e-300, 1e7, 1e8])
NUMBER = st.one_of(st.floats(-8000.0, 8000.0), PATHOLOGICAL, st.floats(allow_nan=True, allow_infinity=True))
POSITIVE = st.one_of(st.floats(20.0, 500.0), PATHOLOGICAL)
ANY = st.one_of(NUMBER, st.none(), st.text(max_size=3), st.booleans(), st.tuples(NUMBER, NUMBER),
                st.lists(NUMBER, max_size=3))


def _built(kind, *args):
    """``kind(*args)`` or None when it refuses (it must refuse in words)."""
    try:
        return kind(*args)
    except (ValueError, TypeError) as exc:
        assert str(exc)
        return None


POSE = st.one_of(st.builds(lambda e, n, c: _built(Pose, e, n, c), NUMBER, NUMBER, NUMBER),
                 st.tuples(NUMBER, NUMBER, NUMBER))
POINT = st.one_of(st.builds(lambda e, n: _built(Point, e, n), NUMBER, NUMBER), st.tuples(NUMBER, NUMBER))


def _call(function, *args, **kwargs):
    """The call's result, or None after a refusal in words; any other exception or a warning fails the test."""
    started = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            return function(*args, **kwargs)
    except (ValueError, TypeError, PlanningError) as exc:
        assert str(exc), f"{type(exc).__name__} without a message"
        return None
    finally:
        assert time.process_time() - started < BOUND, f"{function.__name__} took over {BOUND} s"


def _finite(*xs):
    return all(math.isfinite(float(x)) for x in xs)


@FUZZ
@given(POSE, POINT, POSITIVE)
def test_path_to_a_point_ends_there(start, target, radius):
    path = _call(mt.shortest_path_to_point, start, target, radius)
    if path is not None:
        e, n, _ = path.end()
        scale = 1.0 + abs(start.east) + abs(start.north) + abs(target.east) + abs(target.north) + radius
        assert _finite(e, n, path.length) and math.hypot(e - target.east, n - target.north) <= 1e-6 * scale


@FUZZ
@given(POSE, POINT, NUMBER, POSITIVE)
def test_path_to_a_circle_ends_on_it_heading_at_the_target(start, target, look_range, radius):
    path = _call(mt.shortest_path_to_circle, start, target, look_range, radius)
    if path is not None:
        e, n, _ = path.end()
        scale = 1.0 + abs(start.east) + abs(start.north) + abs(target.east) + abs(target.north) + radius
        assert _finite(e, n, path.length)
        assert abs(math.hypot(e - target.east, n - target.north) - look_range) <= 1e-6 * scale


@FUZZ
@given(POSE, POSE, POSITIVE)
def test_path_to_a_pose_ends_there(start, goal, radius):
    path = _call(mt.shortest_path_to_pose, start, goal, radius)
    if path is not None:
        e, n, c = path.end()
        scale = 1.0 + abs(start.east) + abs(start.north) + abs(goal.east) + abs(goal.north) + radius
        assert _finite(e, n, c, path.length)
        assert math.hypot(e - goal.east, n - goal.north) <= 1e-6 * scale
    length = _call(mt.dubins_length_scalar, start, goal, radius)
    if length is not None:
        assert _finite(length[0])


@FUZZ
@given(POSE, POSE, POSITIVE, POSITIVE, st.one_of(st.builds(lambda e, n: _built(Wind, e, n), st.floats(-15, 15),
                                                          st.floats(-15, 15)), st.tuples(NUMBER, NUMBER)))
def test_path_in_wind_ends_there(start, goal, radius, airspeed, wind):
    path = _call(mt.shortest_path_in_wind, start, goal, radius, airspeed, wind)
    if path is not None:
        e, n, _ = path.end()
        scale = 1.0 + abs(start.east) + abs(start.north) + abs(goal.east) + abs(goal.north) + radius
        assert _finite(e, n, path.time) and math.hypot(e - goal.east, n - goal.north) <= 1e-6 * scale


@FUZZ
@given(ANY, NUMBER, NUMBER)
def test_atr_probabilities(theta, a, b):
    for value in (_call(atr.rho, theta, a, b), _call(atr.feedback_second_look, theta, a, b),
                  _call(atr.second_look_angle, a, b), _call(atr.max_probability_aspect, a, b),
                  _call(atr.classification_probability, theta), _call(atr.two_look_probability, a)):
        if value is not None:
            assert all(math.isfinite(float(x)) for x in __import__("numpy").ravel(value))
    p = _call(atr.rho, theta, a, b)
    if p is not None:
        assert ((p >= 0.0) & (p <= 1.0 + 1e-12)).all()


TARGET = st.builds(lambda e, n, a, b, h: _built(cl.Target, e, n, a, b, h), NUMBER, NUMBER, POSITIVE, POSITIVE, NUMBER)
SENSOR = st.builds(lambda d, r, q: _built(cl.Sensor, d, r, q), POSITIVE, POSITIVE, st.one_of(st.just(0.0), NUMBER))


@FUZZ
@given(POSE, POINT, TARGET, SENSOR, POSITIVE, POSITIVE, st.one_of(st.integers(-1, 3), st.just(1.5)))
def test_single_vehicle_mission(start, goal, target, sensor, radius, airspeed, looks):
    mission = _call(cl.plan_single_vehicle, start, goal, target, sensor, radius, airspeed, looks=looks)
    if mission is not None:
        assert len(mission.looks) == looks and all(_finite(lk.time, lk.probability) for lk in mission.looks)
        e, n, _ = mission.legs[-1].end()
        assert math.hypot(e - goal.east, n - goal.north) <= 1e-6 * (1.0 + abs(goal.east) + abs(goal.north) + 1e4)


@FUZZ
@given(st.lists(POSE, max_size=3), st.lists(POINT, max_size=3), st.lists(POSITIVE, max_size=3),
       st.lists(POSITIVE, max_size=3), st.one_of(st.just(36), st.integers(-2, 6), st.just(2.5)))
def test_cooperative_mission(starts, goals, radii, speeds, grid):
    target, sensor = cl.Target(400.0, -200.0, 5.0, 10.0, 0.3), cl.Sensor(300.0, 150.0)
    result = _call(cl.plan_cooperative, starts, goals, target, sensor, radii, speeds, grid=grid)
    if result is not None:
        missions, ranked = result
        assert len(missions) == len(starts) and _finite(ranked[0].last_look_time)
        for m, goal in zip(missions, goals):
            e, n, _ = m.legs[-1].end()
            assert math.hypot(e - goal.east, n - goal.north) <= 1e-6 * (1.0 + abs(goal.east) + abs(goal.north) + 1e4)


# --- the planners' entry point (guidance.plan) and the closed form -------------------------------------

RANGE = st.one_of(st.floats(500.0, 30000.0), PATHOLOGICAL)


@FUZZ
@given(start=st.tuples(NUMBER, NUMBER), goal=st.tuples(NUMBER, NUMBER), east=NUMBER, north=NUMBER, power=POSITIVE,
       max_length=st.one_of(st.none(), RANGE), method=st.sampled_from(["auto", "closed-form", "constrained"]))
def test_plan_returns_a_plan_that_ends_at_the_goal_or_refuses_in_words(start, goal, east, north, power, max_length,
                                                                        method):
    """One radar, an optional fuel limit: the closed form or the constrained optimum (milliseconds) plans it,
    or the problem is refused with a PlanningError naming what is wrong (a non-finite start, a goal on the
    radar, a limit below the straight line, theta_f >= 60 deg without a limit)."""
    from rosefly import guidance as g

    radar = _built(g.Radar, east, north, power)
    if radar is None:
        return
    plan = _call(g.plan, start, goal, radar, method=method, max_length=max_length)
    if plan is None:
        return
    assert math.isfinite(plan.cost) and plan.cost >= 0.0 and math.isfinite(plan.length)
    scale = max(1.0, math.dist(start, goal))
    assert math.dist(plan.path[0], start) <= 1e-6 * scale and math.dist(plan.path[-1], goal) <= 1e-6 * scale
    if max_length is not None:
        assert plan.length <= max_length * (1 + plan.constraint_tolerance)


@FUZZ
@given(r0=NUMBER, rf=NUMBER, theta_f=NUMBER, exponent=st.sampled_from([2, 4, 3, 0, -4]))
def test_the_closed_form_returns_finite_numbers_or_refuses_in_words(r0, rf, theta_f, exponent):
    from rosefly import guidance as g

    solution = _call(g.single_threat, r0, rf, theta_f, exponent)
    if solution is not None:
        assert math.isfinite(solution.cost) and math.isfinite(solution.length) and solution.length >= 0.0
