"""guidance.build_law: one interface for the heading laws, the path follower and laws registered later."""

import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.laws import is_closed_form
from rosefly.guidance.plan import polyline_plan

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

RADAR = g.Radar(0.0, 0.0)
START, GOAL_45, GOAL_130 = (10000.0, 0.0), (7071.068, 7071.068), (-6427.876, 7660.444)


def _state(east, north, time=0.0, course=0.0, ground_speed=50.0):
    return g.LawState(east=east, north=north, time=time, course=course, ground_speed=ground_speed)


def _fly(law, plan, speed=50.0, dt=0.2, max_turn_rate=math.radians(6.0)):
    """A unicycle flown by ``law`` through the interface from the plan's start: miss distance and commands.

    It stops at 1.5 times the planned flight time, or once past its closest approach to the goal
    after flying half the plan.
    """
    (e, n), course, t, miss, commands = plan.start, plan.departure_course, 0.0, math.inf, []
    while t < 1.5 * plan.length / speed:
        c = law(_state(e, n, t, course, speed))
        commands.append(c)
        turn = g.turn_rate_command(c.course, c.curvature, course, speed, max_turn_rate)
        course += turn.turn_rate * dt
        e, n, t = e + speed * dt * math.sin(course), n + speed * dt * math.cos(course), t + dt
        here = math.dist((e, n), plan.goal)
        if t * speed > 0.5 * plan.length and here > miss + 50.0:
            break
        miss = min(miss, here)
    return miss, commands


def test_law_names_and_state():
    assert g.LAW_NAMES == ("feedback", "open-loop") and "feedback" in g.LAW_NAMES
    s = _state(1.0, 2.0, 3.0, 0.5, 50.0)
    with pytest.raises(AttributeError):  # immutable
        s.east = 5.0


@pytest.mark.parametrize("preference, cls", [("feedback", g.FeedbackHeadingLaw), ("open-loop", g.OpenLoopHeadingLaw)])
def test_closed_form_plans_fly_the_named_heading_law(preference, cls):
    p = g.plan(START, GOAL_45, [RADAR])
    law = g.build_law(p, preference, turn_radius=500.0)
    assert law.name == preference and isinstance(law, g.GuidanceLaw)
    reference = cls(p)
    for point in ((9000.0, 3000.0), (8000.0, 7000.0), tuple(p.point_at(0.5 * p.length))):
        for time_s, course in ((0.0, 0.0), (100.0, 2.0)):  # a heading law sees the position only
            assert law(_state(*point, time_s, course)) == reference(*point)
    # an inactive fuel limit leaves the closed form, and so the heading law
    loose = g.plan_constrained(START, GOAL_45, RADAR, max_length=20e3)
    assert g.build_law(loose, preference).name == preference


def test_polyline_plans_fly_the_path_follower_which_keeps_its_progress():
    p = g.plan(START, GOAL_130, [RADAR], max_length=40e3)
    for preference in ("feedback", "open-loop"):
        assert g.build_law(p, preference).name == "path-follower"
    for radius, approach in ((30.0, 100.0), (200.0, 400.0)):  # max(2 r, 100 m)
        law = g.build_law(p, turn_radius=radius)
        follower = g.PathFollower(p, approach_distance=approach)
        hint = 0.0
        for s in np.linspace(0.0, p.length, 40):
            point = p.point_at(s) + np.array([150.0, -80.0])  # off the path, in order along it
            c = follower(*point, hint)
            hint = c.along
            assert law(_state(*point)) == (c.course, c.curvature)
            assert law.along == c.along and law.cross_track == c.cross_track
        assert law.along > 0.9 * p.length


def test_every_law_flies_its_plan_to_the_goal():
    closed = g.plan(START, GOAL_45, [RADAR])
    constrained = g.plan(START, GOAL_130, [RADAR], max_length=40e3)
    for p, preference in ((closed, "feedback"), (closed, "open-loop"), (constrained, "feedback")):
        miss, _ = _fly(g.build_law(p, preference, turn_radius=150.0), p)
        assert miss < 15.0, (p.method, preference, miss)  # 10 m steps: observed 1.2, 7.0 and 1.2 m


def test_bad_requests():
    p = g.plan(START, GOAL_45, [RADAR])
    with pytest.raises(ValueError, match="unknown guidance law 'pure-pursuit'; allowed: 'feedback', 'open-loop'"):
        g.build_law(p, "pure-pursuit")
    with pytest.raises(ValueError, match="turn_radius"):
        g.build_law(p, turn_radius=-1.0)
    with pytest.raises(ValueError, match="heading laws fly closed-form plans"):
        g.OpenLoopHeadingLaw(polyline_plan(np.array([[5000.0, 0.0], [5000.0, 5000.0]]), (RADAR,), "test"))


# --- a law added without editing guidance ---------------------------------------------------

class HoldCourse:
    """A trivial law: the plan's departure course, whatever the state (counts its calls)."""

    name = "hold-course"

    def __init__(self, plan: g.Plan) -> None:
        self.course = plan.departure_course
        self.calls = 0

    def __call__(self, state: g.LawState) -> g.CourseCommand:
        self.calls += 1
        return g.CourseCommand(self.course, 0.0)


@pytest.fixture
def polyline_only_law():
    g.register_law("hold-course", lambda plan: not is_closed_form(plan), lambda plan, _: HoldCourse(plan))
    yield
    g.unregister_law("hold-course")


def test_a_registered_law_is_flown_when_named_and_it_flies_the_plan(polyline_only_law):
    assert g.LAW_NAMES == ("feedback", "open-loop", "hold-course")
    two = [g.Radar(0.0, 5e3), g.Radar(0.0, -5e3)]
    # the straight line between two radars has no optimum (direct would refuse), so fly a polyline of it
    line = polyline_plan(np.array([[-30e3, 0.0], [30e3, 0.0]]), tuple(two), "line")
    law = g.build_law(line, "hold-course")
    assert law.name == "hold-course" and law(_state(-30e3, 0.0)) == (math.pi / 2, 0.0)
    flown = g.build_law(line, "hold-course")
    miss, commands = _fly(flown, line)
    assert miss < 1.0 and flown.calls == len(commands) and law.calls == 1  # each law keeps its own state
    # a closed-form plan is not flown by it: the preference falls back to the feedback law
    closed = g.plan(START, GOAL_45, [RADAR])
    assert g.build_law(closed, "hold-course").name == "feedback"
    g.unregister_law("hold-course")
    assert g.LAW_NAMES == ("feedback", "open-loop")
    with pytest.raises(ValueError, match="unknown guidance law 'hold-course'"):
        g.build_law(line, "hold-course")
    with pytest.raises(ValueError, match="no guidance law named 'hold-course'"):
        g.unregister_law("hold-course")
    g.register_law("hold-course", lambda plan: True, lambda plan, _: HoldCourse(plan))  # for the fixture


def test_a_registered_law_may_replace_a_built_in_one():
    g.register_law("feedback", is_closed_form, lambda plan, _: HoldCourse(plan))
    try:
        p = g.plan(START, GOAL_45, [RADAR])
        assert isinstance(g.build_law(p), HoldCourse) and g.LAW_NAMES == ("feedback", "open-loop")
    finally:
        g.unregister_law("feedback")
    assert g.build_law(p).name == "feedback" and not isinstance(g.build_law(p), HoldCourse)
