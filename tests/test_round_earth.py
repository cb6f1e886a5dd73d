"""Flights on a round Earth: near a pole, across the antimeridian and far from the world origin.

Each scenario is flown on JSBSim and checked from its log against references that do not go
through rosefly's geodesy: the planning plane is PROJ's azimuthal equidistant projection
(``+proj=aeqd +ellps=WGS84`` through pyproj's transformer), the slant exposure is the trapezoid of
the threats' rates over straight ECEF chords, with the aircraft's ECEF from its logged latitude,
longitude and geodetic height and the threat's from its projected position, both through pyproj's
transformer to geocentric coordinates. Before the projection (the origin's tangent plane, its
``up`` and true courses) these flights were refused (the pole), or logged an ``up`` tens of metres
to kilometres below the altitude flown and a slant exposure off by up to 30%.
"""

from __future__ import annotations

import math

import numpy as np
import pyproj
import pytest

from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import FlightLog, read_flight_log
from rosefly.sim.scenario import Scenario, parse_scenario

_GEOCENTRIC = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)  # lon, lat, h -> ECEF


def _scenario(name: str, lat: float, lon: float, radar: tuple[float, float], start: tuple[float, float],
              goal: tuple[float, float], law: str = "feedback") -> Scenario:
    """A c172x at 1500 m and 52 m/s about one radar 300 m above sea level."""
    return parse_scenario(f"""
name = "{name}"
[world]
origin = {{ lat = {lat}, lon = {lon} }}
[[threats]]
kind = "radar"
east = {radar[0]}
north = {radar[1]}
up = 300.0
[[vehicles]]
name = "c172"
start = {{ east = {start[0]}, north = {start[1]} }}
goal = {{ east = {goal[0]}, north = {goal[1]} }}
altitude = 1500.0
speed = 52.0
[run]
timeout = 400.0
guidance_law = "{law}"
""", source=f"{name} (test)")


def _symmetric(name: str, lat: float, lon: float, radar: tuple[float, float], law: str = "feedback") -> Scenario:
    """Hebert's symmetric case about ``radar`` (start 10 km north of it, goal 10 km at 45 deg clockwise)."""
    e, n = radar
    return _scenario(name, lat, lon, radar, (e, n + 10000.0), (e + 7071.068, n + 7071.068), law)


# The north pole is 55.85 km north of an origin at 89.5 deg N: the radar 3 km short of it, the
# path swinging out to 13.8 km around it, where true north turns by tens of degrees along the way.
POLE_NORTH = 55847.0
SCENARIOS = {
    "pole": lambda: _symmetric("pole", 89.5, 30.0, (0.0, POLE_NORTH - 13000.0)),
    # 0.1 deg of longitude at 20 deg N is 10.46 km: the path crosses from 179.97 to -179.93 deg
    "antimeridian": lambda: _symmetric("antimeridian", 20.0, 179.9, (7000.0, 0.0)),
    # 235 km east at 60 deg N, inside the 250 km a radar's planar exposure allows
    "far": lambda: _symmetric("far", 60.0, 10.0, (235000.0, 0.0)),
    "far_open_loop": lambda: _symmetric("far_open_loop", 60.0, 10.0, (235000.0, 0.0), law="open-loop"),
}


@pytest.fixture(scope="module")
def flights(tmp_path_factory) -> dict[str, tuple[Scenario, object, FlightLog]]:
    logs = tmp_path_factory.mktemp("round_earth")
    out = {}
    for name, build in SCENARIOS.items():
        scenario = build()
        result = fly(scenario, logs_dir=logs)
        out[name] = (scenario, result.vehicles[0], read_flight_log(result.log_path))
    return out


def _aeqd(scenario: Scenario) -> pyproj.Transformer:
    """PROJ's azimuthal equidistant projection about the scenario's origin, geographic -> plane."""
    return pyproj.Transformer.from_crs(
        "EPSG:4326", f"+proj=aeqd +lat_0={scenario.origin_lat} +lon_0={scenario.origin_lon} +ellps=WGS84",
        always_xy=True)


def _independent_slant(scenario: Scenario, log: FlightLog) -> float:
    """Slant exposure from the logged latitude, longitude and up, through pyproj only."""
    s = log.vehicles["c172"].states
    x, y, z = _GEOCENTRIC.transform(s["longitude"], s["latitude"], s["up"])
    track = np.column_stack([x, y, z])
    rate = np.zeros(len(track))
    for t in log.threats:
        lon, lat = _aeqd(scenario).transform(t.east, t.north, direction="INVERSE")
        threat = np.array(_GEOCENTRIC.transform(lon, lat, t.up))
        rate += t.power / np.sum((track - threat) ** 2, axis=1) ** (t.exponent / 2)
    chords = np.linalg.norm(np.diff(track, axis=0), axis=1)
    return float(np.sum(0.5 * (rate[1:] + rate[:-1]) * chords))


@pytest.mark.parametrize("name", ["pole", "antimeridian", "far"])
def test_round_earth_flights_arrive_on_plan(flights, name):
    scenario, report, log = flights[name]
    assert report.status == "arrived"
    # realised over planned exposure: observed 1.0006-1.0010, as near the origin; the bound
    assert abs(report.ratio - 1.0) < 0.02
    assert report.miss_distance < 2.0  # observed <= 0.6 m


@pytest.mark.parametrize("name", ["pole", "antimeridian", "far", "far_open_loop"])
def test_round_earth_track_is_in_the_projection_at_geodetic_height(flights, name):
    scenario, report, log = flights[name]
    s = log.vehicles["c172"].states
    east, north = _aeqd(scenario).transform(s["longitude"], s["latitude"])
    # observed <= 6e-9 m: the logged position is PROJ's projection of JSBSim's latitude and longitude
    assert np.max(np.hypot(east - s["east"], north - s["north"])) < 1e-3
    # up is the height flown, not that above the origin's tangent plane (4.3 km below at 235 km)
    assert np.max(np.abs(s["up"] - 1500.0)) < 3.0  # observed <= 1.44 m: the altitude hold's own error
    # the course is the direction in which the projected position advances (not true north's)
    track = np.arctan2(np.diff(east), np.diff(north))
    mean_course = np.angle(np.exp(1j * s["course"][1:]) + np.exp(1j * s["course"][:-1]))
    assert np.max(np.abs(np.angle(np.exp(1j * (track - mean_course))))) < 2e-3  # observed <= 2.5e-5 rad


@pytest.mark.parametrize("name", ["pole", "antimeridian", "far", "far_open_loop"])
def test_round_earth_slant_exposure_is_the_true_3d_one(flights, name):
    scenario, report, log = flights[name]
    independent = _independent_slant(scenario, log)
    # observed <= 1.6e-8: JSBSim's ECEF against that of its logged latitude, longitude and height
    assert report.realised_slant == pytest.approx(independent, rel=1e-6, abs=0.0)
    # 1200 m above the radar over 10-14 km ranges: observed 0.979-0.980 of the planar exposure (it
    # was 13 times below it 500 km east of the origin)
    assert 0.9 < report.realised_slant / report.realised_planar < 1.0


def test_open_loop_law_far_from_the_origin_flies_its_plan(flights):
    """The open-loop law compares the plan's course with the course flown: both in the plane."""
    _, report, _ = flights["far_open_loop"]
    assert report.status == "arrived"
    assert report.miss_distance < 20.0  # observed 0.5 m (with true courses it missed at 235 km, by 790 m at 500 km)
    assert abs(report.ratio - 1.0) < 0.02


def test_antimeridian_flight_crosses_it(flights):
    _, _, log = flights["antimeridian"]
    longitude = log.vehicles["c172"].states["longitude"]
    assert longitude.max() > 179.95 and longitude.min() < -179.9


def test_polar_flight_turns_with_true_north(flights):
    """Around the pole the true course turns by far more than the course in the plane."""
    scenario, _, log = flights["pole"]
    s = log.vehicles["c172"].states
    geod = pyproj.Geod(ellps="WGS84")
    true_course, _, _ = geod.inv(s["longitude"][:-1], s["latitude"][:-1], s["longitude"][1:], s["latitude"][1:])
    true_turn = np.degrees(np.ptp(np.unwrap(np.radians(true_course))))
    plane_turn = np.degrees(np.ptp(np.unwrap(s["course"])))
    assert true_turn > plane_turn + 30.0  # observed 230 deg against 180 deg
