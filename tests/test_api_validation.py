"""Issue 30 item 1: the public guidance entry points refuse bad arguments by name, never a silent NaN or a traceback.

Each test here failed before its fix (the defects the issue lists: a NaN target coordinate giving a
path of NaN segments, a target at 1e300 m overflowing, a NaN aspect's NaN probability and
feedback change, starts and goals of different lengths, grid=0).
"""

from __future__ import annotations

import math
import warnings

import pytest

from rosefly.guidance import checks
from rosefly.guidance.errors import PlanningTypeError
from rosefly.guidance.geometry import Point, Pose
from rosefly.guidance.kinematics import min_time as mt
from rosefly.guidance.missions import atr
from rosefly.guidance.missions import classification as cl

NAN, INF = math.nan, math.inf
TARGET = cl.Target(400.0, -200.0, 5.0, 10.0, 0.3)
SENSOR = cl.Sensor(300.0, 150.0)
STARTS = [Pose(-3000.0, -2500.0, 0.5), Pose(3500.0, -2000.0, -0.4)]
GOALS = [Point(3000.0, 3000.0), Point(-3000.0, 3000.0)]


@pytest.mark.parametrize("east", [NAN, INF, -INF])
def test_a_non_finite_target_coordinate_is_refused(east):
    with pytest.raises(ValueError, match="target east"):
        cl.Target(east, 0.0, 5.0, 10.0, 0.0)


@pytest.mark.parametrize("field,args", [("a", (0.0, 0.0, -1.0, 10.0, 0.0)), ("b", (0.0, 0.0, 5.0, 0.0, 0.0)),
                                        ("heading", (0.0, 0.0, 5.0, 10.0, NAN))])
def test_target_sides_and_heading_are_checked(field, args):
    with pytest.raises(ValueError, match=f"target {field}"):
        cl.Target(*args)


def test_a_target_at_1e300_m_is_refused_not_overflowed():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no NumPy overflow warning on the way
        with pytest.raises(ValueError, match=r"target east .*1e\+07"):
            cl.Target(1e300, 0.0, 5.0, 10.0, 0.0)
        for call in (lambda: mt.shortest_path_to_point(Pose(0.0, 0.0, 0.0), Point(1e300, 0.0), 300.0),
                     lambda: mt.shortest_path_to_circle(Pose(0.0, 0.0, 0.0), Point(1e300, 0.0), 100.0, 300.0),
                     lambda: mt.shortest_path_to_pose(Pose(0.0, 0.0, 0.0), Pose(1e300, 0.0, 0.0), 300.0),
                     lambda: mt.dubins_length_scalar(Pose(0.0, 0.0, 0.0), Pose(0.0, -1e300, 0.0), 300.0)):
            with pytest.raises(ValueError, match="within"):
                call()


def test_min_time_entry_points_name_a_wrong_type():
    with pytest.raises(PlanningTypeError, match="target must be a Point"):
        mt.shortest_path_to_point(Pose(0.0, 0.0, 0.0), (1000.0, 0.0), 300.0)
    with pytest.raises(PlanningTypeError, match="goal must be a Pose"):
        mt.shortest_path_in_wind(Pose(0.0, 0.0, 0.0), (1000.0, 0.0, 0.0), 300.0, 50.0, (5.0, 5.0))
    with pytest.raises(ValueError, match="airspeed"):
        mt.shortest_path_in_wind(Pose(0.0, 0.0, 0.0), Pose(1000.0, 0.0, 0.0), 300.0, NAN, (5.0, 5.0))


@pytest.mark.parametrize("theta", [NAN, INF])
def test_a_non_finite_aspect_is_refused(theta):
    with pytest.raises(ValueError, match="theta"):
        atr.rho(theta, 5.0, 10.0)
    with pytest.raises(ValueError, match="theta"):
        atr.rho([0.1, theta], 5.0, 10.0)
    with pytest.raises(ValueError, match="theta_first"):
        atr.feedback_second_look(theta, 5.0, 10.0)
    with pytest.raises(ValueError, match="line_of_sight"):
        TARGET.probability(theta)


def test_cooperative_starts_and_goals_of_different_lengths():
    with pytest.raises(ValueError, match=r"goals .*2 starts"):
        cl.plan_cooperative(STARTS, GOALS[:1], TARGET, SENSOR, [300.0, 300.0], [50.0, 50.0])
    with pytest.raises(ValueError, match=r"turn_radii .*2 starts"):
        cl.plan_cooperative(STARTS, GOALS, TARGET, SENSOR, [300.0], [50.0, 50.0])
    with pytest.raises(ValueError, match=r"airspeeds .*2 starts"):
        cl.plan_cooperative(STARTS, GOALS, TARGET, SENSOR, [300.0, 300.0], [50.0, 50.0, 50.0])


@pytest.mark.parametrize("grid", [0, 3, -5, 2.5])
def test_cooperative_grid_must_be_an_integer_of_at_least_4(grid):
    with pytest.raises(ValueError, match="grid"):
        cl.plan_cooperative(STARTS, GOALS, TARGET, SENSOR, [300.0, 300.0], [50.0, 50.0], grid=grid)


def test_cooperative_refuses_beyond_its_limit_up_front():
    n = cl.MAX_VEHICLES + 1
    with pytest.raises(ValueError, match=f"at most {cl.MAX_VEHICLES} vehicles"):
        cl.plan_cooperative([STARTS[0]] * n, [GOALS[0]] * n, TARGET, SENSOR, [300.0] * n, [50.0] * n)
    with pytest.raises(ValueError, match="at least one"):
        cl.plan_cooperative([], [], TARGET, SENSOR, [], [])


@pytest.mark.parametrize("radii,speeds,field", [([300.0, NAN], [50.0, 50.0], "turn_radii"),
                                                ([300.0, 300.0], [50.0, -1.0], "airspeeds")])
def test_cooperative_radii_and_speeds(radii, speeds, field):
    with pytest.raises(ValueError, match=field):
        cl.plan_cooperative(STARTS, GOALS, TARGET, SENSOR, radii, speeds)


def test_single_vehicle_checks_its_numbers():
    with pytest.raises(ValueError, match="airspeed"):
        cl.plan_single_vehicle(STARTS[0], GOALS[0], TARGET, SENSOR, 300.0, NAN)
    with pytest.raises(ValueError, match="turn_radius"):
        cl.plan_single_vehicle(STARTS[0], GOALS[0], TARGET, SENSOR, 0.0, 50.0)
    with pytest.raises(PlanningTypeError, match="start must be a Pose"):
        cl.plan_single_vehicle((0.0, 0.0, 0.0), GOALS[0], TARGET, SENSOR, 300.0, 50.0)
    with pytest.raises(ValueError, match="looks"):
        cl.plan_single_vehicle(STARTS[0], GOALS[0], TARGET, SENSOR, 300.0, 50.0, looks=1.5)


def test_the_checks_vocabulary():
    assert checks.finite(2, "x", "m") == 2.0
    assert checks.positive(3.5, "x", "m") == 3.5
    with pytest.raises(PlanningTypeError, match="x must be a finite number"):
        checks.finite("2", "x", "m")
    with pytest.raises(ValueError, match=r"x must be finite and > 0 m, got 0.0"):
        checks.positive(0.0, "x", "m")
    with pytest.raises(ValueError, match=r"x must be finite and >= 0 m"):
        checks.non_negative(-1.0, "x", "m")
    with pytest.raises(ValueError, match=r"n must be an integer >= 1, got True"):
        checks.integer(True, "n", minimum=1)
    with pytest.raises(ValueError, match=r"b has 1 entries for 2 a"):
        checks.same_length(("a", [1, 2]), ("b", [1]))


def test_huge_sides_do_not_overflow():
    # found by tests/test_fuzz_api.py: two_look_probability(1e300) overflowed r * r; Eq. 7.8 squared the sides
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert atr.second_look_angle(1e200, 1e300) == atr.second_look_angle(1.0, 1e100)
        assert math.isfinite(atr.second_look_angle(1e200, 2e200)) and atr.second_look_angle(1e200, 2e200) > 0.0
        assert float(atr.two_look_probability(1e300)) == 1.0


def test_the_laws_constructors_refuse_what_is_not_a_plan_by_name():
    """A heading law or the path follower given a tuple raised AttributeError from inside the law."""
    from rosefly import guidance as g
    from rosefly.guidance.errors import PlanningTypeError

    plan = g.plan((10000.0, 0.0), (7071.068, 7071.068), g.Radar(0.0, 0.0))
    for build in (g.FeedbackHeadingLaw, g.OpenLoopHeadingLaw, lambda p: g.PathFollower(p, approach_distance=300.0)):
        with pytest.raises(PlanningTypeError, match=r"^plan must be a Plan, got \(1, 2\)$"):
            build((1, 2))
        assert build(plan) is not None
    with pytest.raises(ValueError, match=r"^window must be > 0 m, got nan$"):
        g.PathFollower(plan, approach_distance=300.0, window=float("nan"))
