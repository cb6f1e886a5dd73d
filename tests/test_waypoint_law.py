"""The L1 waypoint law (guidance/laws/waypoint_law.py) and flying a plan's exported waypoints with it on
JSBSim (sim/exports/waypoint_flight.py, ``run.guidance_law = "waypoints"``).

The L1 geometry is checked against the reference point constructed here (the point of the leg L1 ahead of
the vehicle, found by intersecting the circle of radius L1 with the leg), not against the law's asin form.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.guidance import LawState, turn_rate_command
from rosefly.guidance.laws.waypoint_law import DEFAULT_DAMPING, DEFAULT_PERIOD, WaypointLaw
from rosefly.sim.exports.routes import scenario_routes
from rosefly.sim.flight import fly
from rosefly.sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
V = 52.0
L1 = DEFAULT_DAMPING * DEFAULT_PERIOD * V / math.pi
K = 4.0 * DEFAULT_DAMPING ** 2
R = 477.0


def _turn_rate(law: WaypointLaw, state: LawState) -> float:
    command = law(state)
    return turn_rate_command(command.course, command.curvature, state.course, state.ground_speed, 10.0).turn_rate


def _reference_angle(east: float, north: float, course: float) -> float:
    """Angle from the velocity to the point of the leg y = 0 (flown eastwards) L1 ahead of (east, north)."""
    cross = -north  # north of an eastward leg is left of it
    ahead = east + math.sqrt(L1 * L1 - cross * cross)
    bearing = math.atan2(ahead - east, 0.0 - north)  # clockwise from north
    return (bearing - course + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize(("north", "course_deg"), [(30.0, 90.0), (-50.0, 80.0), (100.0, 100.0), (0.0, 95.0)])
def test_the_turn_rate_is_the_l1_demand_towards_the_reference_point(north, course_deg):
    law = WaypointLaw([[0.0, 0.0], [10000.0, 0.0]], 100.0)  # a tight turn radius: the L1 demand unlimited
    course = math.radians(course_deg)
    state = LawState(east=2000.0, north=north, time=0.0, course=course, ground_speed=V)
    eta = _reference_angle(2000.0, north, course)
    expected = K * V / L1 * math.sin(eta)  # a / V with a = K V^2 / L1 sin(eta)
    assert _turn_rate(law, state) == pytest.approx(expected, rel=1e-12, abs=1e-15)
    assert law(state).course == pytest.approx(course + eta, abs=1e-12)  # the L1 bearing
    assert law.cross_track == pytest.approx(-north, abs=1e-12)


def test_the_turn_rate_is_limited_by_the_turn_radius():
    law = WaypointLaw([[0.0, 0.0], [10000.0, 0.0]], 2000.0)  # a wide turn radius: 52 / 2000 rad/s at most
    state = LawState(east=2000.0, north=150.0, time=0.0, course=math.radians(135.0), ground_speed=V)
    assert _turn_rate(law, state) == pytest.approx(-V / 2000.0, rel=1e-12)


def test_far_behind_the_leg_it_flies_at_its_start():
    law = WaypointLaw([[0.0, 0.0], [10000.0, 0.0]], R)
    state = LawState(east=-3000.0, north=-3000.0, time=0.0, course=0.0, ground_speed=V)
    command = law(state)
    assert command.course == pytest.approx(math.radians(45.0), abs=1e-12)  # the bearing of (0, 0)


def test_switching_at_the_turn_distance_and_the_finish_line():
    # a 90 deg turn at (5000, 0), then straight on through (5000, 5000) to (5000, 9000)
    law = WaypointLaw([[0.0, 0.0], [5000.0, 0.0], [5000.0, 5000.0], [5000.0, 9000.0]], R, acceptance_radius=150.0)
    assert law.turn_distance(0, L1) == pytest.approx(min(150.0, L1))  # 90 deg: the whole acceptance radius
    assert law.turn_distance(1, L1) == 0.0  # straight on: only the finish line
    at = lambda e, n, c=90.0: law(LawState(e, n, 0.0, math.radians(c), V))  # noqa: E731
    at(5000.0 - 151.0, 0.0)
    assert law.leg == 0
    at(5000.0 - 149.0, 0.0)
    assert law.leg == 1
    at(5010.0, 4999.0, 0.0)
    assert law.leg == 1  # within the acceptance radius of a straight-on waypoint, before its finish line
    at(5010.0, 5000.5, 0.0)
    assert law.leg == 2
    at(5000.0, 9500.0, 0.0)  # past the goal: the last leg flown on
    assert law.leg == 2 and law.cross_track == pytest.approx(0.0, abs=1e-9)


def test_a_point_mass_captures_each_leg_of_a_square():
    """A unicycle at constant speed turning at the commanded rate: each leg is joined within a metre by its
    last third (a 90 deg corner at a 477 m radius, begun L1 = 248 m before the corner, overshoots outwards)."""
    corners = [[0.0, 0.0], [4000.0, 0.0], [4000.0, 4000.0], [0.0, 4000.0], [0.0, 0.0]]
    law = WaypointLaw(corners, R)
    east, north, course, dt = 0.0, -300.0, 0.0, 0.1  # 300 m south of the first leg, heading north
    signed = {0: [], 1: [], 2: [], 3: []}
    for _ in range(int(18000 / V / dt)):
        rate = _turn_rate(law, LawState(east, north, 0.0, course, V))
        course += rate * dt
        east, north = east + V * dt * math.sin(course), north + V * dt * math.cos(course)
        signed[law.leg].append(law.cross_track)
    for leg in (1, 2, 3):
        samples = np.array(signed[leg])
        # switched L1 before the corner: that far from the new leg, on its left (the square turns left)
        assert samples[0] == pytest.approx(-L1, abs=5.0)
        assert np.abs(samples[2 * len(samples) // 3:]).max() < 1.0, leg
        # a 90 deg turn at radius R begun L1 before the corner (not R: ArduPilot's turn distance is at most
        # L1) swings out by about R - L1; a badly damped loop would ring further
        assert samples.max() < 1.05 * (R - L1), (leg, samples.max())


def test_bad_waypoints_are_refused():
    with pytest.raises(ValueError, match=r"waypoints 1 and 2 are the same point"):
        WaypointLaw([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]], R)
    with pytest.raises(ValueError, match=r"finite \(M, 2\) array"):
        WaypointLaw([[0.0, 0.0]], R)
    with pytest.raises(ValueError, match=r"turn_radius must be finite and > 0"):
        WaypointLaw([[0.0, 0.0], [1.0, 0.0]], 0.0)


def test_a_scenario_flown_by_its_exported_waypoints_and_by_its_law(tmp_path):
    """radar_exact_length (6,942 vertices) on JSBSim: the path follower on the plan, the L1 law on the
    10 exported waypoints; what the autopilot costs is the ratio's difference."""
    scenario = load_scenario(SCENARIOS / "radar_exact_length.toml")
    (route,) = scenario_routes(scenario)
    own = fly(scenario, logs_dir=tmp_path / "own").vehicles[0]
    autopilot = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, guidance_law="waypoints"))
    l1 = fly(autopilot, logs_dir=tmp_path / "l1").vehicles[0]
    assert (own.guidance_law, l1.guidance_law) == ("path-follower", "waypoints")
    assert own.status == l1.status == "arrived"
    assert own.ratio <= 1.005 and l1.ratio <= 1.02
    # the exported route is within its bound; the flight adds the L1 turns at its corners
    assert route.decimation.within_bound and len(route.decimation.waypoints) <= 100
    assert l1.ratio > own.ratio


def _single_vehicle_scenarios() -> list[Path]:
    return [p for p in sorted(SCENARIOS.glob("*.toml")) if len(load_scenario(p).vehicles) == 1]


@pytest.mark.accept  # every shipped single-vehicle scenario flown three ways on JSBSim, about a minute: make accept
def test_every_single_vehicle_scenario_flown_by_its_exported_waypoints(tmp_path):
    """Realised over planned exposure, the scenario's own law, the path follower and the L1 law on the exported
    waypoints (docs/guides/exports.md tables it): within 1.02 wherever the path follower reaches 1.005."""
    rows = []
    for path in _single_vehicle_scenarios():
        scenario = load_scenario(path)
        ratios = {}
        for law in (scenario.run.guidance_law, "path-follower", "waypoints"):
            flown = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, guidance_law=law))
            (record,) = fly(flown, logs_dir=tmp_path / law).vehicles
            assert record.status == "arrived", (path.stem, law, record.status)
            ratios["own" if law == scenario.run.guidance_law else law] = record.ratio
        rows.append((path.stem, ratios))
        print(f"{path.stem:32s} own {ratios['own']:.5f}  path-follower {ratios.get('path-follower', ratios['own']):.5f}"
              f"  waypoints {ratios['waypoints']:.5f}")
    for name, ratios in rows:
        follower = ratios.get("path-follower", ratios["own"])
        if follower <= 1.005:
            assert ratios["waypoints"] <= 1.02, (name, ratios)
