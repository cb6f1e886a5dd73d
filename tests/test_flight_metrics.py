"""Every number a flight reports, recomputed independently from its MCAP log (issue 14).

The references never go through the code that produced the report: the planar exposure is
SciPy's adaptive quadrature of the threats' rate along each logged chord (the meter uses the
closed-form segment integrals of ``guidance.exposure``); the slant exposure is a 3D trapezoid
and a 3D quadrature over straight chords in WGS84 ECEF (the track's from its logged latitude,
longitude and geodetic height through the ellipsoid written out here, the threat's from PROJ's
azimuthal equidistant projection through pyproj); the time exposure is NumPy's trapezoid of the rate over the logged time;
the altitude is the logged geodetic ``up``; the turn limit is ``g tan(max_bank) / V`` with SciPy's standard gravity. The flights
include the off-nominal cases of the issue: a goal that lies the other way round for the
feedback law; starts 90, 148 and 150 deg off the departure course, which put the vehicle 1 to
2 km off its plan (the scenario format has no start off the plan itself: the plan is made from
the start); the path follower started 137 deg off; and winds just inside the allowed limit of
0.8 times the airspeed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pyproj
import pytest
from scipy import integrate
from scipy.constants import g as STANDARD_GRAVITY

from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import FlightLog, ThreatRecord, read_flight_log
from rosefly.sim.logs.summary import VehicleRecord
from rosefly.sim.scenario import Scenario, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"

# The WGS84 ellipsoid (its definition, NIMA TR8350.2), for heights from the logged ENU track.
_WGS84_A = 6378137.0  # m
_WGS84_F = 1.0 / 298.257223563


# --- independent computations from a logged track ------------------------------------------------

def _rate(threats: tuple[ThreatRecord, ...], east: np.ndarray, north: np.ndarray,
          up: np.ndarray | None = None) -> np.ndarray:
    """Sum of power / range**exponent, planar range (or 3D range with ``up``), per m of path."""
    total = np.zeros(np.broadcast(east, north).shape)
    for t in threats:
        r2 = (east - t.east) ** 2 + (north - t.north) ** 2
        if up is not None:
            r2 = r2 + (up - t.up) ** 2
        total = total + t.power / r2 ** (t.exponent / 2)
    return total


def _chord_quadrature(threats: tuple[ThreatRecord, ...], points: np.ndarray, planar: bool) -> np.ndarray:
    """Exposure of each chord between consecutive points (rows east, north, up; m).

    SciPy's adaptive quadrature of the rate along every chord at once (``quad_vec``, to 1e-13 of
    the largest chord); the rate is planar (ground range, ground length) or 3D.
    """
    a, d = points[:-1], np.diff(points, axis=0)
    length = np.hypot(d[:, 0], d[:, 1]) if planar else np.linalg.norm(d, axis=1)

    def integrand(u: float) -> np.ndarray:
        p = a + u * d
        return _rate(threats, p[:, 0], p[:, 1], None if planar else p[:, 2]) * length

    return integrate.quad_vec(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, norm="max")[0]


def _distance_to_chords(goal: tuple[float, float], east: np.ndarray, north: np.ndarray) -> np.ndarray:
    """Ground distance from ``goal`` to each chord between consecutive samples, m."""
    ae, an, de, dn = east[:-1], north[:-1], np.diff(east), np.diff(north)
    d2 = de * de + dn * dn
    t = np.clip(((goal[0] - ae) * de + (goal[1] - an) * dn) / np.where(d2 > 0.0, d2, 1.0), 0.0, 1.0)
    return np.hypot(ae + t * de - goal[0], an + t * dn - goal[1])


def _stretches(mask: np.ndarray) -> list[int]:
    """Lengths of the runs of consecutive True values."""
    runs, n = [], 0
    for x in mask:
        if x:
            n += 1
        elif n:
            runs.append(n)
            n = 0
    return runs + [n] if n else runs


def _ecef(latitude_deg: np.ndarray, longitude_deg: np.ndarray, height: np.ndarray) -> np.ndarray:
    """WGS84 ECEF points (rows x, y, z; m) of geodetic ones (deg, deg, m above the ellipsoid)."""
    e2 = _WGS84_F * (2.0 - _WGS84_F)
    lat, lon = np.radians(latitude_deg), np.radians(longitude_deg)
    n = _WGS84_A / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)  # prime-vertical radius
    return np.column_stack([(n + height) * np.cos(lat) * np.cos(lon), (n + height) * np.cos(lat) * np.sin(lon),
                            (n * (1.0 - e2) + height) * np.sin(lat)])


def _threats_ecef(f: "Flight") -> np.ndarray:
    """ECEF of each threat (rows; m): its projected east/north through PROJ's aeqd, at its height up."""
    aeqd = pyproj.Transformer.from_crs(f"+proj=aeqd +lat_0={f.scenario.origin_lat} +lon_0={f.scenario.origin_lon} "
                                       "+ellps=WGS84", "EPSG:4326", always_xy=True)
    rows = []
    for t in f.log.threats:
        lon, lat = aeqd.transform(t.east, t.north)
        rows.append(_ecef(np.array([lat]), np.array([lon]), np.array([t.up]))[0])
    return np.array(rows)


def _slant_rate(threats: tuple[ThreatRecord, ...], threat_points: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Sum of power / (true 3D range)**exponent at ECEF points (rows; m)."""
    total = np.zeros(len(points))
    for t, at in zip(threats, threat_points):
        total = total + t.power / np.sum((points - at) ** 2, axis=1) ** (t.exponent / 2)
    return total


def _turn_limit(speed: float, max_bank: float) -> float:
    """Largest turn rate of a level coordinated turn, rad/s."""
    return STANDARD_GRAVITY * math.tan(max_bank) / speed


@dataclass
class Flight:
    """One flown scenario (a single vehicle), its report and its log read back."""

    scenario: Scenario
    report: VehicleRecord
    log: FlightLog
    states: dict[str, np.ndarray] = field(init=False)

    def __post_init__(self) -> None:
        self.states = self.log.vehicles[self.report.name].states

    @property
    def spec(self):
        return self.scenario.vehicles[0]

    @property
    def tick(self) -> float:
        """s between guidance ticks."""
        return self.scenario.run.steps_per_guidance * self.scenario.run.dt

    @cached_property
    def planar_chords(self) -> np.ndarray:
        s = self.states
        return _chord_quadrature(self.log.threats, np.column_stack([s["east"], s["north"], s["up"]]), planar=True)

    @cached_property
    def miss(self) -> float:
        return float(_distance_to_chords(self.spec.goal, self.states["east"], self.states["north"]).min())

    @property
    def range_to_goal(self) -> np.ndarray:
        return np.hypot(self.states["east"] - self.spec.goal[0], self.states["north"] - self.spec.goal[1])

    @cached_property
    def saturated(self) -> np.ndarray:
        limit = _turn_limit(self.spec.speed, self.spec.max_bank)
        return np.abs(self.states["course_rate_command"]) >= limit * (1.0 - 1e-12)


# --- the flights ---------------------------------------------------------------------------------

def _scenario(name: str, *, kind: str = "radar", threat_up: float = 0.0,
              goal: tuple[float, float] = (7071.068, 7071.068), heading: str = '"plan"',
              wind: tuple[float, float] = (0.0, 0.0), timeout: float = 600.0,
              guidance_rate: float = 5.0) -> Scenario:
    """A c172x at 52 m/s and 1500 m starting 10 km east of a threat at the origin."""
    return parse_scenario(f"""
name = "{name}"
[world]
origin = {{ lat = 39.78, lon = -84.05 }}
[[threats]]
kind = "{kind}"
east = 0.0
north = 0.0
up = {threat_up}
[[vehicles]]
name = "c172"
start = {{ east = 10000.0, north = 0.0 }}
goal = {{ east = {goal[0]}, north = {goal[1]} }}
altitude = 1500.0
speed = 52.0
heading = {heading}
[environment]
wind = {{ from = {wind[0]}, speed = {wind[1]} }}
[run]
timeout = {timeout}
guidance_rate = {guidance_rate}
""", source=f"{name} (test)")


def _follower_heading_offset() -> Scenario:
    """The exact-length plan (path follower) started on 300 deg true, 137 deg left of its 77 deg course."""
    text = (SCENARIOS / "radar_exact_length.toml").read_text()
    assert "speed = 52.0 " in text
    text = text.replace("speed = 52.0 ", "heading = 300.0\nspeed = 52.0 ", 1)
    return parse_scenario(text.replace('name = "radar_exact_length"', 'name = "follower_heading_300"', 1))


# Wind at 41.5 m/s, 0.798 of the 52 m/s airspeed; the scenario limit is 0.8 (aircraft.MAX_WIND_FRACTION).
_LIMIT_WIND = 41.5

BUILDERS = {
    "symmetric": lambda: load_scenario(SCENARIOS / "radar_symmetric.toml"),
    # a passive sensor 800 m above sea level, 90 deg round: exponent 2, and a slant range that counts
    "passive_raised": lambda: _scenario("passive_raised", kind="passive", threat_up=800.0, goal=(0.0, 10000.0),
                                        timeout=640.0),
    # blowing towards 337.5 deg, along the goal's side; and from 67.5 deg, head-on to the departure
    "wind_from_157": lambda: _scenario("wind_from_157", wind=(157.5, _LIMIT_WIND)),
    "wind_from_67": lambda: _scenario("wind_from_67", wind=(67.5, _LIMIT_WIND), timeout=900.0),
    # started 90 and 150 deg to the right of the 67.5 deg departure course
    "heading_90_off": lambda: _scenario("heading_90_off", heading="157.5"),
    "heading_150_off": lambda: _scenario("heading_150_off", heading="217.5"),
    # the goal 1.4 km away (8 deg round) and the start 148 deg off its 12 deg departure course:
    # the range to the goal grows for the first 700 m, and that is no pass by the goal
    "near_goal_turned_away": lambda: _scenario("near_goal_turned_away", goal=(9902.681, 1391.731), heading="160.0",
                                               timeout=200.0),
    # The goal 5 km from the radar, 3 deg round from the start. Leaving on 60 deg true (140 deg right
    # of the planned 280 deg), the vehicle's turn carries it across the goal's radial, and it spends
    # most of its flight with the goal the other way round (clockwise) from the plan's
    # counter-clockwise rotation.
    "other_way_round": lambda: _scenario("other_way_round", goal=(4993.148, 261.68), heading="60.0", timeout=400.0),
    "follower_heading_300": _follower_heading_offset,
    # guidance at 60 Hz: chords of 0.87 m, shorter than the metre by which the loop's closest-approach
    # shortcut keeps looking (sim.flight._guide); at 5 Hz a chord is 10 m and the shortcut never binds
    "guidance_60_hz": lambda: _scenario("guidance_60_hz", guidance_rate=60.0),
}
NAMES = list(BUILDERS)


@pytest.fixture(scope="module")
def flights(tmp_path_factory) -> dict[str, Flight]:
    logs = tmp_path_factory.mktemp("metrics")
    out = {}
    for name, build in BUILDERS.items():
        scenario = build()
        result = fly(scenario, logs_dir=logs)
        (report,) = result.vehicles
        out[name] = Flight(scenario, report, read_flight_log(result.log_path))
    return out


# --- every reported metric against the log -------------------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_planar_exposure_is_the_quadrature_along_the_logged_track(flights, name):
    f = flights[name]
    s = f.states
    chords = f.planar_chords
    assert f.report.realised_planar == pytest.approx(chords.sum(), rel=1e-12, abs=0.0)  # observed <= 1.6e-14
    cumulative = np.concatenate([[0.0], np.cumsum(chords)])
    assert np.max(np.abs(s["exposure_planar"] - cumulative)) <= 1e-12 * cumulative[-1]  # observed <= 1.9e-14
    rate = _rate(f.log.threats, s["east"], s["north"])
    assert np.max(np.abs(s["exposure_rate"] / rate - 1.0)) <= 1e-13  # observed 0
    # the ratio over the plan's cost, that cost by quadrature along the logged plan's polyline
    plan = f.log.vehicles[f.report.name].plan
    plan_points = np.column_stack([plan.path, np.zeros(len(plan.path))])
    planned = _chord_quadrature(f.log.threats, plan_points, planar=True).sum()
    assert f.report.planned_cost == pytest.approx(planned, rel=1e-12, abs=0.0)  # observed <= 1.1e-14
    assert f.report.ratio == pytest.approx(chords.sum() / planned, rel=1e-12, abs=0.0)  # observed <= 2e-14


@pytest.mark.parametrize("name", NAMES)
def test_slant_exposure_is_the_3d_trapezoid_and_close_to_the_3d_quadrature(flights, name):
    f = flights[name]
    s = f.states
    track, threats = _ecef(s["latitude"], s["longitude"], s["up"]), _threats_ecef(f)
    rate = _slant_rate(f.log.threats, threats, track)
    chords = 0.5 * (rate[1:] + rate[:-1]) * np.linalg.norm(np.diff(track, axis=0), axis=1)
    # JSBSim's ECEF against that of its logged latitude, longitude and height (0.04 mm apart)
    assert f.report.realised_slant == pytest.approx(chords.sum(), rel=1e-8, abs=0.0)
    assert s["exposure_slant"][1:] == pytest.approx(np.cumsum(chords), rel=1e-8, abs=0.0)
    # the trapezoid's own error over a 10 m chord, against 3D quadrature along the ECEF chords
    a, d = track[:-1], np.diff(track, axis=0)
    length = np.linalg.norm(d, axis=1)
    exact = integrate.quad_vec(lambda w: _slant_rate(f.log.threats, threats, a + w * d) * length, 0.0, 1.0,
                               epsabs=0.0, epsrel=1e-13, norm="max")[0].sum()
    assert f.report.realised_slant == pytest.approx(exact, rel=2e-5, abs=0.0)  # observed <= 3.9e-6; 5x margin
    assert f.report.realised_slant < f.report.realised_planar  # 700-1500 m above the threat


@pytest.mark.parametrize("name", NAMES)
def test_time_exposure_is_the_rate_integrated_over_logged_time(flights, name):
    f = flights[name]
    s = f.states
    rate = _rate(f.log.threats, s["east"], s["north"])
    expected = np.trapezoid(rate, s["time"])  # per second, not per metre
    assert f.report.realised_time == pytest.approx(expected, rel=1e-12, abs=0.0)  # observed <= 1.1e-16


def test_time_exposure_differs_from_path_exposure_over_airspeed_in_wind(flights):
    # In a 41.5 m/s wind the ground speed runs from 11 to 93 m/s: the time exposure is far from the
    # planar exposure over the airspeed (which it equals in calm air to 2e-4).
    calm, windy = flights["symmetric"].report, flights["wind_from_67"].report
    assert calm.realised_time * 52.0 / calm.realised_planar == pytest.approx(1.0, abs=1e-3)  # observed 1.0001
    assert windy.realised_time * 52.0 / windy.realised_planar > 1.5  # observed 2.41


@pytest.mark.parametrize("name", NAMES)
def test_flown_length_and_flight_time_from_the_log(flights, name):
    f = flights[name]
    s = f.states
    steps = np.hypot(np.diff(s["east"]), np.diff(s["north"]))
    assert f.report.flown_length == pytest.approx(steps.sum(), rel=1e-12, abs=0.0)  # observed <= 4.4e-16
    assert s["arc_length"][1:] == pytest.approx(np.cumsum(steps), rel=1e-12, abs=0.0)  # observed <= 2.9e-15
    # a sample every guidance tick from t = 0, the last one at the reported flight time
    ticks = np.arange(len(s["time"])) * f.tick
    assert np.max(np.abs(s["time"] - ticks)) < 1e-9  # observed <= 1.1e-13
    assert f.report.flight_time == pytest.approx(s["time"][-1], abs=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_miss_distance_is_the_goals_distance_to_the_logged_chords(flights, name):
    f = flights[name]
    assert f.report.miss_distance == pytest.approx(f.miss, abs=1e-9)  # observed 0


@pytest.mark.parametrize("name", NAMES)
def test_max_saturation_time_is_the_longest_stretch_at_the_turn_limit(flights, name):
    f = flights[name]
    limit = _turn_limit(f.spec.speed, f.spec.max_bank)
    assert np.max(np.abs(f.states["course_rate_command"])) <= limit * (1.0 + 1e-12)
    stretches = _stretches(f.saturated)
    assert f.report.max_saturation_time == pytest.approx(max(stretches, default=0) * f.tick, abs=1e-9)


def test_saturation_comes_in_separate_stretches_and_the_longest_counts(flights):
    # The head wind at the limit drives the course loop to the turn limit again and again, the
    # 150 deg start once at length; the report must give the longest stretch, not their sum.
    windy = flights["wind_from_67"]
    stretches = _stretches(windy.saturated)
    assert len(stretches) >= 20 and sorted(stretches)[-2] >= 10  # observed 52, the two longest 19 ticks
    assert windy.report.max_saturation_time == pytest.approx(max(stretches) * windy.tick, abs=1e-9)
    assert windy.report.max_saturation_time < 0.1 * sum(stretches) * windy.tick  # observed 3.8 of 160 s
    turned = flights["heading_150_off"]
    stretches = _stretches(turned.saturated)
    # observed [114, 1]: the turn from 217.5 to about 90 deg true at 6.2 deg/s, then the last tick
    # past the goal, where the law asks to turn back
    assert len(stretches) == 2 and max(stretches) * turned.tick > 20.0
    assert turned.report.max_saturation_time == pytest.approx(max(stretches) * turned.tick, abs=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_altitude_and_airspeed_errors_from_the_log(flights, name):
    f = flights[name]
    s = f.states
    # the logged up is the geodetic height, not the height above the origin's tangent plane (7.7-19 m
    # lower at 10 km); JSBSim's altitude above sea level, which the meter takes, differs from it by
    # 8.2 mm in every flight (observed 8.18e-3 to 8.21e-3 m); 2.5x margin
    assert f.report.max_altitude_error == pytest.approx(np.max(np.abs(s["up"] - f.spec.altitude)), abs=0.02)
    assert f.report.max_airspeed_error == pytest.approx(np.max(np.abs(s["airspeed"] - f.spec.speed)), abs=1e-12)
    assert f.report.max_altitude_error < 3.0 and f.report.max_airspeed_error < 0.7  # observed 2.13 m, 0.57 m/s


@pytest.mark.parametrize("name", NAMES)
def test_status_follows_from_the_logged_track(flights, name):
    f = flights[name]
    here = f.range_to_goal
    # arrived: the closest approach inside the capture radius, and the vehicle past it
    arrived = f.miss <= f.scenario.run.capture_radius and here[-1] > f.miss
    assert (f.report.status == "arrived") == arrived
    assert arrived  # every one of these flights arrives
    assert f.log.statuses[f.report.name] == f.report.status


# --- arrival: at the closest approach, never earlier ---------------------------------------------

@pytest.mark.parametrize("name", NAMES)
def test_the_flight_ends_just_past_its_closest_approach(flights, name):
    f = flights[name]
    s = f.states
    distances = _distance_to_chords(f.spec.goal, s["east"], s["north"])
    here = f.range_to_goal
    # the closest approach lies on the last chord, strictly before its end: the vehicle stops at
    # the first tick after passing the goal, within one tick of travel of it
    assert int(np.argmin(distances)) == len(distances) - 1
    assert here[-1] > f.miss and here[-2] > f.miss
    past = math.sqrt(here[-1] ** 2 - f.miss**2)  # along the last chord, beyond the closest point
    last_chord = math.hypot(s["east"][-1] - s["east"][-2], s["north"][-1] - s["north"][-2])
    assert 0.0 < past < last_chord  # observed 0.27 to 0.69 of the chord


# observed miss, m: symmetric 0.34, passive_raised 0.33, wind_from_157 0.02, wind_from_67 16.7,
# heading_90_off 0.66, heading_150_off 0.14, near_goal_turned_away 0.28, other_way_round 0.31,
# follower_heading_300 1.76; bounds about 2-3x (the wind case, whose course loop hunts, 1.8x)
MISS_BOUNDS = {"symmetric": 1.0, "passive_raised": 1.0, "wind_from_157": 1.0, "wind_from_67": 30.0,
               "heading_90_off": 2.0, "heading_150_off": 1.0, "near_goal_turned_away": 1.0, "other_way_round": 1.0,
               "follower_heading_300": 4.0, "guidance_60_hz": 1.0}
# observed realised/planned: 1.0009, 1.0002, 1.0009, 1.0232, 1.0558, 1.1879, 1.9107, 1.0523, 1.1886, 1.0001
RATIO_BOUNDS = {"symmetric": 1.003, "passive_raised": 1.003, "wind_from_157": 1.003, "wind_from_67": 1.04,
                "heading_90_off": 1.07, "heading_150_off": 1.21, "near_goal_turned_away": 1.95, "other_way_round": 1.07,
                "follower_heading_300": 1.21, "guidance_60_hz": 1.003}


@pytest.mark.parametrize("name", NAMES)
def test_arrival_is_within_a_tight_miss_and_the_exposure_near_the_optimum(flights, name):
    f = flights[name]
    assert f.miss < MISS_BOUNDS[name]
    # nothing from start to goal beats the optimum; the flight ends within a metre of the goal
    assert 0.9995 < f.report.ratio < RATIO_BOUNDS[name]


@pytest.mark.parametrize("name", ["symmetric", "passive_raised"])
def test_calm_flights_fly_the_planned_length(flights, name):
    f = flights[name]
    # observed -0.087% and -0.097%: the vehicle cuts the plan's curve by its turn lag; 3x margin
    assert f.report.flown_length == pytest.approx(f.report.planned_length, rel=3e-3, abs=0.0)


# --- off-nominal guidance ------------------------------------------------------------------------

def test_the_feedback_law_turns_back_for_a_goal_the_other_way_round(flights):
    f = flights["other_way_round"]
    s = f.states
    goal_angle = math.atan2(f.spec.goal[1], f.spec.goal[0])
    remaining = np.angle(np.exp(1j * (goal_angle - np.arctan2(s["north"], s["east"]))))
    # the plan turns counter-clockwise about the radar (remaining > 0); most of the flight is spent
    # clockwise of the goal (observed 542 of 608 samples, down to -2.7 deg)
    assert np.mean(remaining < 0.0) > 0.7 and remaining.min() < math.radians(-2.0)
    assert f.report.status == "arrived" and f.miss < MISS_BOUNDS["other_way_round"]


@pytest.mark.parametrize("name, least", [("heading_90_off", 800.0), ("heading_150_off", 1500.0),
                                          ("near_goal_turned_away", 700.0), ("follower_heading_300", 600.0)])
def test_far_off_starts_get_back_to_the_goal_from_far_off_the_plan(flights, name, least):
    f = flights[name]
    plan = f.log.vehicles[f.report.name].plan.path
    off = max(_distance_to_chords((e, n), plan[:, 0], plan[:, 1]).min()  # every 5th sample: 1 s apart
              for e, n in zip(f.states["east"][::5], f.states["north"][::5]))
    assert off > least  # observed 1170 (90 deg), 2240 (150 deg), 985 (near goal), 910 m (follower)
    assert f.report.status == "arrived" and f.miss < MISS_BOUNDS[name]
    # the turn-back counts in the exposure: more than a nominal flight
    assert f.report.ratio > 1.03


@pytest.mark.parametrize("name", ["wind_from_157", "wind_from_67"])
def test_wind_just_inside_the_limit_is_flown_to_the_goal(flights, name):
    f = flights[name]
    wind = f.scenario.wind.speed
    assert 0.79 * f.spec.speed < wind < 0.8 * f.spec.speed
    assert f.report.status == "arrived" and f.miss < MISS_BOUNDS[name]
    # the ground speed varies with the wind's angle to the track: from 52 - 41.5 to 52 + 41.5 m/s
    ground = f.states["ground_speed"]
    assert ground.min() > 52.0 - wind - 1.0 and ground.max() < 52.0 + wind + 1.0
