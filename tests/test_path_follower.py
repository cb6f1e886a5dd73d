"""The vector-field path follower and the turn-rate command, flown by a kinematic vehicle."""

import math

import numpy as np
import pytest

import guidance as g
from guidance.plan import polyline_plan


def _fly_kinematic(plan, start, heading, speed=50.0, max_turn_rate=math.radians(6.0), dt=0.1):
    """A unicycle with a turn-rate limit following ``plan``; returns its track and commands."""
    follower = g.PathFollower(plan, approach_distance=300.0)
    e, n, course, hint = start[0], start[1], heading, 0.0
    track, rates, cross = [(e, n)], [], []
    for _ in range(int(3 * plan.length / speed / dt)):
        c = follower(e, n, hint)
        hint = c.along
        cross.append(c.cross_track)
        cmd = g.turn_rate_command(c.course, c.curvature, course, speed, max_turn_rate)
        rates.append(cmd.turn_rate)
        course += cmd.turn_rate * dt
        e, n = e + speed * dt * math.sin(course), n + speed * dt * math.cos(course)
        track.append((e, n))
        if math.dist((e, n), plan.goal) < 20.0:
            break
    return np.array(track), np.array(rates), np.array(cross)


def _polyline_copy(plan):
    """The closed-form plan as a bare polyline (no heading law attached)."""
    return polyline_plan(plan.path, plan.threats, "polyline")


def test_follower_on_path_commands_the_plan_course():
    p = _polyline_copy(g.plan((10000.0, 0.0), (7071.068, 7071.068), [g.Radar(0.0, 0.0)]))
    f = g.PathFollower(p)
    for s in (0.1, 0.4, 0.8):
        point = p.point_at(s * p.length)
        c = f(point[0], point[1], s * p.length)
        assert abs(c.cross_track) < 1e-6
        assert c.along == pytest.approx(s * p.length, rel=1e-9)
        assert g.wrap_angle(c.course - np.interp(s * p.length, p.arc_length, np.unwrap(p.course))) == \
            pytest.approx(0.0, abs=1e-6)


def test_follower_converges_from_an_offset_and_realises_the_plan():
    radar = g.Radar(0.0, 0.0)
    closed = g.plan((10000.0, 0.0), (7071.068, 7071.068), [radar])
    p = _polyline_copy(closed)
    track, rates, cross = _fly_kinematic(p, start=(10400.0, -300.0), heading=closed.departure_course + 0.5)
    assert math.dist(track[-1], p.goal) < 20.0
    assert abs(cross[0]) > 200.0
    assert np.max(np.abs(cross[len(cross) // 2:])) < 5.0  # converged onto the path
    assert np.max(np.abs(rates)) <= math.radians(6.0)
    assert g.path_exposure(track, [radar]) == pytest.approx(closed.cost, rel=0.03)


def test_cross_track_sign_and_correction_direction():
    p = polyline_plan(np.array([[0.0, 0.0], [0.0, 1000.0], [0.0, 2000.0]]), (g.Radar(5000.0, 0.0),), "line")
    f = g.PathFollower(p, approach_distance=100.0)
    right = f(50.0, 500.0, 500.0)  # east of a northbound path: right of it
    left = f(-50.0, 500.0, 500.0)
    assert right.cross_track == pytest.approx(50.0) and left.cross_track == pytest.approx(-50.0)
    assert g.wrap_angle(right.course) < 0.0 < g.wrap_angle(left.course)  # both turn back towards the path


def test_turn_rate_command_is_limited():
    c = g.turn_rate_command(math.pi / 2, 0.0, 0.0, 50.0, math.radians(5.0))
    assert c.saturated and c.turn_rate == pytest.approx(math.radians(5.0))
    c = g.turn_rate_command(0.01, 1e-4, 0.0, 50.0, math.radians(5.0))
    assert not c.saturated and c.turn_rate == pytest.approx(50.0 * 1e-4 + 0.4 * 0.01)
    with pytest.raises(ValueError, match="max_turn_rate"):
        g.turn_rate_command(0.0, 0.0, 0.0, 50.0, 0.0)
    with pytest.raises(ValueError, match="approach_distance"):
        g.PathFollower(g.plan((10000.0, 0.0), (7071.068, 7071.068), [g.Radar(0.0, 0.0)]), approach_distance=0.0)
