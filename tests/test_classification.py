"""guidance.missions.classification: looks where and when planned, Delta* apart, cooperative candidates
against a fine search of the common approach course."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rosefly.guidance.missions import atr
from rosefly.guidance.missions import classification as cl
from rosefly.guidance.kinematics import min_time as mt
from rosefly.guidance.errors import KinematicsError
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.geometry import Point, Pose, Wind

TARGET = cl.Target(east=400.0, north=-200.0, a=5.0, b=10.0, heading=math.radians(30.0))
SENSOR = cl.Sensor(look_range=300.0, footprint_radius=150.0)
R, V = 250.0, 50.0


def _check_looks(mission, n):
    assert len(mission.looks) == n
    for lk in mission.looks:
        rng = math.hypot(lk.position[0] - TARGET.east, lk.position[1] - TARGET.north)
        assert rng == pytest.approx(SENSOR.look_range, rel=1e-9)
        bearing = math.atan2(TARGET.east - lk.position[0], TARGET.north - lk.position[1])
        assert abs(wrap_angle(bearing - lk.course)) < 1e-9
        assert lk.probability == pytest.approx(float(atr.rho(bearing - TARGET.heading, 5.0, 10.0)), rel=1e-12)


@pytest.mark.parametrize("wind", [(0.0, 0.0), (6.0, -8.0)])
def test_single_vehicle_two_looks_delta_star_apart_at_the_least_time(wind):
    start, course, goal = (-3000.0, -2500.0), 0.5, (3000.0, 3000.0)
    m = cl.plan_single_vehicle(Pose(*start, course), Point(*goal), TARGET, SENSOR, R, V, wind=Wind(*wind))
    _check_looks(m, 2)
    delta = atr.second_look_angle(5.0, 10.0)
    change = abs(wrap_angle(m.looks[1].course - m.looks[0].course))
    assert min(abs(change - delta), abs(change - (math.pi - delta))) < 1e-9
    # The first look: no approach course on a 0.05-deg grid is reached sooner (the look time is
    # a minimum over the entry course, searched here by brute force).
    grid = np.radians(np.arange(-180.0, 180.0, 0.05))
    t = cl.look_times(start, course, TARGET, SENSOR, grid, R, V, wind)
    slope = 2 * math.pi * (R + SENSOR.entry_range) / V  # s/rad: at most a turn circle per radian
    assert m.looks[0].time <= t.min() + 1e-9 * t.min() + (0.0 if wind == (0.0, 0.0) else slope * math.radians(0.5) / 100)
    # The second look is the best of its four candidate courses.
    cands = np.array([m.looks[0].course + o for o in cl.approach_offsets(delta)])
    t2 = cl.look_times(m.looks[0].position, m.looks[0].course, TARGET, SENSOR, cands, R, V, wind)
    assert m.looks[1].time - m.looks[0].time == pytest.approx(t2.min(), rel=1e-9)
    # The legs join: each starts where the previous ended, the plan's time is the legs' sum.
    for a, b in zip(m.legs[:-1], m.legs[1:]):
        e = a.end()
        assert math.hypot(e[0] - b.start[0], e[1] - b.start[1]) < 1e-6
        assert abs(wrap_angle(e[2] - b.course)) < 1e-8
    end = m.legs[-1].end()
    assert math.hypot(end[0] - goal[0], end[1] - goal[1]) < 1e-6
    plan = m.plan()
    assert plan.details["last_look_time"] == m.looks[-1].time
    assert plan.path[-1] == pytest.approx(goal, abs=1e-6)


def test_zero_wind_single_mission_is_the_calm_one():
    a = cl.plan_single_vehicle(Pose(-3000.0, -2500.0, 0.5), Point(3000.0, 3000.0), TARGET, SENSOR, R, V)
    assert a.looks[0].time == pytest.approx(
        mt.shortest_path_to_circle(Pose(-3000.0, -2500.0, 0.5), Point(400.0, -200.0), 450.0, R).length / V + 150.0 / V,
        rel=1e-12)


def test_cooperative_best_candidate_against_a_fine_search():
    starts = [(-3000.0, -2500.0), (3500.0, -2000.0)]
    courses, goals = [0.5, -0.4], [(3000.0, 3000.0), (-3000.0, 3000.0)]
    missions, ranked = cl.plan_cooperative([Pose(*s, c) for s, c in zip(starts, courses)], [Point(*g) for g in goals],
                                           TARGET, SENSOR, [R, 300.0], [V, 55.0])
    delta = atr.second_look_angle(5.0, 10.0)
    best = ranked[0]
    assert [c.last_look_time for c in ranked] == sorted(c.last_look_time for c in ranked)
    assert best.last_look_time == pytest.approx(max(lk.time for m in missions for lk in m.looks), rel=1e-13)
    change = abs(wrap_angle(best.courses[1] - best.courses[0]))
    assert min(abs(change - delta), abs(change - (math.pi - delta))) < 1e-9
    for m in missions:
        _check_looks(m, 1)
    # Brute force: every common course on a 0.02-deg grid, every change of Fig. 7.23, both assignments.
    psi = np.radians(np.arange(-180.0, 180.0, 0.02))
    brute = math.inf
    for o in cl.approach_offsets(delta):
        t0 = cl.look_times(starts[0], courses[0], TARGET, SENSOR, psi, R, V)
        t1 = cl.look_times(starts[1], courses[1], TARGET, SENSOR, psi + o, 300.0, 55.0)
        brute = min(brute, float(np.max([t0, t1], axis=0).min()))
        t0 = cl.look_times(starts[0], courses[0], TARGET, SENSOR, psi + o, R, V)
        t1 = cl.look_times(starts[1], courses[1], TARGET, SENSOR, psi, 300.0, 55.0)
        brute = min(brute, float(np.max([t0, t1], axis=0).min()))
    # the grid is within 0.01 deg of the optimum: at most (nu + R) * 1.7e-4 rad / V later
    assert brute - 450.0 * 1.8e-4 / 50.0 <= best.last_look_time <= brute + 1e-9


def test_bad_input():
    with pytest.raises(KinematicsError, match="inside the look circle"):
        cl.plan_single_vehicle(Pose(400.0, 0.0, 0.0), Point(0.0, 0.0), TARGET, SENSOR, R, V)
    with pytest.raises(ValueError, match="looks"):
        cl.plan_single_vehicle(Pose(-3000.0, 0.0, 0.0), Point(0.0, 0.0), TARGET, SENSOR, R, V, looks=0)
