"""Closed-loop flights on the real JSBSim: acceptance of the flight testbed (issue 3), the
statuses a flight can end with and its exact timeout (issue 14).

Every reported metric is recomputed independently from the logs in ``test_flight_metrics.py``;
the tolerances here are set from what the shipped scenarios realise (observed values in the
comments).
"""

import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.constants import g as STANDARD_GRAVITY

from rosefly import guidance
from rosefly.aircraft import Aircraft, TrimError, UnknownAircraftError
from rosefly.aircraft.properties import WIND_NORTH
from rosefly.sim import flight
from rosefly.guidance.geometry import Wind, air_heading
from rosefly.sim.flight import fly
from rosefly.sim.missions import VehicleTask, plan_scenario
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.writer import FlightLogWriter
from rosefly.sim.meters import build_meters
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _variant(name: str, old: str, new: str, scenario_name: str, feasibility: bool = True) -> object:
    """A shipped scenario with one piece of text replaced (and a new name); ``feasibility`` False
    adds ``check_feasibility = false`` to its [run] table (the last table of the shipped files)."""
    path = SCENARIOS / name
    text = path.read_text()
    assert old in text, f"{old!r} not in {name}"
    text = text.replace(old, new, 1) + ("" if feasibility else "\ncheck_feasibility = false\n")
    text = text.replace(f'name = "{load_scenario(path).name}"', f'name = "{scenario_name}"', 1)
    return parse_scenario(text, source=f"{name} (variant)")


@pytest.fixture(scope="module")
def nominal(tmp_path_factory):
    logs = tmp_path_factory.mktemp("nominal")
    return {name: fly(load_scenario(SCENARIOS / f"{name}.toml"), logs_dir=logs)
            for name in ("radar_symmetric", "radar_asymmetric", "passive_90")}


@pytest.mark.parametrize("name", ["radar_symmetric", "radar_asymmetric", "passive_90"])
def test_nominal_flights_realise_the_plan(nominal, name):
    result = nominal[name]
    (v,) = result.vehicles
    assert v.status == "arrived"
    # observed: ratio 1.00087, 1.00012, 1.00020; miss 0.34, 0.35, 0.33 m; flown/planned -0.087%,
    # +0.089%, -0.097%; altitude within 1.52 m and airspeed within 0.36 m/s; about 3x margins
    assert v.ratio == pytest.approx(1.0, abs=3e-3)
    assert v.miss_distance < 1.0
    assert v.flown_length == pytest.approx(v.planned_length, rel=3e-3, abs=0.0)
    assert v.max_altitude_error < 3.0
    assert v.max_airspeed_error < 0.6
    assert v.realised_slant < v.realised_planar  # flying 1500 m above the threat only lowers the rate


@pytest.mark.parametrize("name", ["radar_symmetric", "passive_90"])
def test_the_log_holds_the_flight_as_reported(nominal, name):
    result = nominal[name]
    log = read_flight_log(result.log_path)
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    (v,) = result.vehicles
    states = log.vehicles[v.name].states
    assert states["exposure_planar"][-1] == pytest.approx(v.realised_planar, rel=1e-15, abs=0.0)
    assert states["exposure_slant"][-1] == pytest.approx(v.realised_slant, rel=1e-15, abs=0.0)
    assert states["arc_length"][-1] == pytest.approx(v.flown_length, rel=1e-15, abs=0.0)
    assert log.statuses[v.name] == "arrived"
    assert log.scenario_text == scenario.text
    # exposure and time columns increase
    assert np.all(np.diff(states["time"]) > 0) and np.all(np.diff(states["exposure_planar"]) > 0)


def test_course_rate_command_never_exceeds_the_turn_limit(nominal):
    for name, result in nominal.items():
        spec = load_scenario(SCENARIOS / f"{name}.toml").vehicles[0]
        limit = STANDARD_GRAVITY * math.tan(spec.max_bank) / spec.speed  # level coordinated turn
        states = read_flight_log(result.log_path).vehicles[spec.name].states
        assert np.max(np.abs(states["course_rate_command"])) <= limit * (1 + 1e-12)


@pytest.mark.parametrize("disturbance", ["radar_crosswind", "radar_heading_offset"])
def test_disturbed_cases_under_both_laws(tmp_path, disturbance):
    feedback = fly(load_scenario(SCENARIOS / f"{disturbance}.toml"), logs_dir=tmp_path).vehicles[0]
    open_loop = fly(load_scenario(SCENARIOS / f"{disturbance}_open_loop.toml"), logs_dir=tmp_path).vehicles[0]
    assert (feedback.guidance_law, open_loop.guidance_law) == ("feedback", "open-loop")
    # observed: feedback miss 0.43 and 0.41 m, ratio 1.0013 and 1.0044
    assert feedback.status == "arrived" and feedback.miss_distance < 1.5
    assert feedback.ratio == pytest.approx(1.0, abs=0.01)
    # the open-loop law keeps the nominal phi and so cannot null a displacement: it misses by
    # more (observed 22.3 and 99.6 m), still inside the 150 m capture radius
    assert open_loop.miss_distance > 10.0 * feedback.miss_distance
    assert open_loop.status == "arrived" and open_loop.ratio == pytest.approx(1.0, abs=0.01)


def test_the_initial_heading_offsets_the_crosswind():
    course = math.radians(67.5)
    wind_e, wind_n = -10.0 * math.sin(math.radians(337.5)), -10.0 * math.cos(math.radians(337.5))
    h = air_heading(course, 52.0, Wind(wind_e, wind_n))  # what fly gives a vehicle whose heading is "plan"
    ground = np.array([52.0 * math.sin(h) + wind_e, 52.0 * math.cos(h) + wind_n])
    assert math.atan2(ground[0], ground[1]) == pytest.approx(course, abs=1e-12)


def test_the_initial_heading_refuses_a_crosswind_as_fast_as_the_aircraft():
    """A crosswind of the airspeed or more leaves no heading that holds the course (asin's argument
    reaches 1: at exactly the airspeed the aircraft would crab at 90 deg and make no way along it).
    Course north, wind from the west: the crosswind is the wind's east component, exactly."""
    for speed in (52.0, 60.0):
        with pytest.raises(ValueError, match=rf"^a crosswind of {speed:.1f} m/s cannot be flown at 52.0 m/s airspeed$"):
            air_heading(0.0, 52.0, Wind(speed, 0.0))
    h = air_heading(0.0, 52.0, Wind(51.9, 0.0))  # just below: a heading 86.5 deg into the wind
    assert h == pytest.approx(-math.asin(51.9 / 52.0), abs=1e-15)


def test_two_runs_give_identical_logs_and_reports(tmp_path):
    scenario = load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml")
    first = fly(scenario, logs_dir=tmp_path / "a")
    second = fly(scenario, logs_dir=tmp_path / "b")
    assert first.log_path.read_bytes() == second.log_path.read_bytes()
    strip = lambda r: [{k: v for k, v in x.to_dict().items() if k != "log_path"} for x in r.vehicles]  # noqa: E731
    assert strip(first) == strip(second)


def test_a_flight_without_a_log_reports_what_the_logged_flight_reports_and_writes_nothing(tmp_path):
    scenario = load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml")
    logged = fly(scenario, logs_dir=tmp_path / "logged")
    unlogged = fly(scenario, logs_dir=tmp_path / "unlogged", log=False)
    assert unlogged.log_path is None and all(v.log_path is None for v in unlogged.vehicles)
    assert list((tmp_path / "unlogged").iterdir()) == []  # no log, no .partial, JSBSim's folder gone
    strip = lambda r: [{k: v for k, v in x.to_dict().items() if k != "log_path"} for x in r.vehicles]  # noqa: E731
    assert strip(unlogged) == strip(logged)
    assert unlogged.fdm_steps == logged.fdm_steps > 0


def test_a_meter_column_the_log_would_refuse_fails_the_flight_without_a_log_too(tmp_path):
    from rosefly.sim.logs.schema import FlightLogError
    from rosefly.sim.meters import NullMeter, register_meter, unregister_meter

    class BadColumn(NullMeter):
        columns = ("Bad-Name",)

        def measure(self, block):
            return {"Bad-Name": 0.0}

    factory = register_meter(lambda context: BadColumn())
    try:
        scenario = load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml")
        for log in (True, False):  # the same refusal, before anything is flown
            with pytest.raises(FlightLogError, match="state field 'Bad-Name': a field name is lower-case letters"):
                fly(scenario, logs_dir=tmp_path / str(log), log=log)
    finally:
        unregister_meter(factory)


def _run_options(timeout: str, guidance_rate: str, dt: str, capture_radius: str = "150.0",
                 law: str = "feedback") -> str:
    return (f"[run]\ntimeout = {timeout}\ncapture_radius = {capture_radius}\nguidance_law = \"{law}\"\n"
            f"dt = {dt}\nguidance_rate = {guidance_rate}\ncheck_feasibility = false\n")  # timeouts shorter than the plan


def _with_run(name: str, scenario_name: str, run: str) -> object:
    """A shipped scenario with its [run] table replaced."""
    text = (SCENARIOS / name).read_text()
    head = text[:text.index("[run]")]
    head = head.replace(f'name = "{load_scenario(SCENARIOS / name).name}"', f'name = "{scenario_name}"', 1)
    return parse_scenario(head + run, source=f"{name} (variant)")


# (timeout s, guidance rate Hz, dt as written, dt exactly): the first tick at or after the timeout,
# on ticks of 1/5, 1/4, 1/3, 1/6, 1/120 and 1/10 s; JSBSim's clock, a sum of dt, reads
# 19.99999999999 after 2400 steps of 1/120 s
TIMEOUTS = [("20.0", "5.0", "0.008333333333333333", Fraction(1, 120)),
            ("20.1", "5.0", "0.008333333333333333", Fraction(1, 120)),
            ("7.3", "4.0", "0.008333333333333333", Fraction(1, 120)),
            ("10.0", "3.0", "0.008333333333333333", Fraction(1, 120)),
            ("0.7", "6.0", "0.008333333333333333", Fraction(1, 120)),
            ("1.0", "120.0", "0.008333333333333333", Fraction(1, 120)),
            ("5.0", "10.0", "0.01", Fraction(1, 100))]


@pytest.mark.parametrize("timeout, rate, dt, exact_dt", TIMEOUTS)
def test_a_timeout_ends_the_flight_at_the_first_tick_at_or_after_it(tmp_path, timeout, rate, dt, exact_dt):
    scenario = _with_run("radar_symmetric.toml", "short_timeout", _run_options(timeout, rate, dt))
    steps = round(1 / (exact_dt * Fraction(rate)))  # FDM steps per guidance tick
    tick = steps * exact_dt
    ticks = math.ceil(Fraction(timeout) / tick)
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.status == "timeout"
    assert v.flight_time == pytest.approx(float(ticks * tick), abs=1e-9)
    log = read_flight_log(result.log_path)
    assert log.statuses["c172"] == "timeout"
    times = log.vehicles["c172"].states["time"]
    assert len(times) == ticks + 1  # t = 0 and every tick up to the timeout
    assert times[-1] == pytest.approx(float(ticks * tick), abs=1e-9)
    assert times[-2] < float(Fraction(timeout)) - 1e-9
    assert result.fdm_steps == ticks * steps
    assert not list(tmp_path.glob("*.partial")) and not list(tmp_path.glob(".*jsbsim*"))


@pytest.mark.parametrize("name, old, new, capture", [
    # the open-loop law drifts 100 m off after a 30 deg heading error: outside 50 m
    ("radar_heading_offset_open_loop.toml", "capture_radius = 150.0", "capture_radius = 50.0", 50.0),
    # the feedback law arrives within 0.34 m: a capture radius of 0.1 m is too small for it
    ("radar_symmetric.toml", "capture_radius = 150.0 ", "capture_radius = 0.1 ", 0.1)])
def test_a_vehicle_that_goes_by_its_goal_outside_the_capture_radius_has_missed(tmp_path, name, old, new, capture):
    scenario = _variant(name, old, new, "missed")
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.status == "missed"
    log = read_flight_log(result.log_path)
    assert log.statuses["c172"] == "missed"
    states = log.vehicles["c172"].states
    goal = np.array(scenario.vehicles[0].goal)
    track = np.column_stack([states["east"], states["north"]])
    chord = np.diff(track, axis=0)
    u = np.clip(np.sum((goal - track[:-1]) * chord, axis=1) / np.sum(chord * chord, axis=1), 0.0, 1.0)
    distances = np.hypot(*(track[:-1] + u[:, None] * chord - goal).T)
    miss, closest = float(np.min(distances)), int(np.argmin(distances))
    assert miss > capture and v.miss_distance == pytest.approx(miss, abs=1e-9)
    # it went by the goal (closest on chord 1361 of 1373 and 1270 of 1271), and stopped at the
    # first tick after that farther than the capture radius beyond it
    here = np.hypot(*(track - goal).T)
    after = here[closest + 1:]
    assert closest > 0.9 * len(distances)
    assert after[-1] > miss + capture and np.all(after[:-1] <= miss + capture)
    assert v.flight_time < 0.75 * scenario.run.timeout


def test_a_stall_in_a_steep_turn_fails_the_flight(tmp_path):
    # a c172x at 32 m/s and 3000 m, banking to 60 deg to turn 150 deg: the airspeed hold cannot
    # keep the speed in the turn, and the calibrated airspeed drops below the stall limit
    scenario = parse_scenario(_VEHICLE_TEMPLATE.format(name="stall", aircraft="c172x", altitude=3000.0,
                                                       speed=32.0, max_bank=60.0, heading=217.5))
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.status.startswith("failed: stalled: calibrated airspeed")
    log = read_flight_log(result.log_path)
    assert log.statuses["v"] == v.status and log.metadata["flight_status"] == "complete"
    states = log.vehicles["v"].states
    assert v.flight_time == pytest.approx(states["time"][-1], abs=1e-9) and v.flight_time < 60.0  # observed 14.6 s
    # the equivalent airspeed of the last logged state (ISA density at the logged height) is the
    # calibrated airspeed the status names (observed 25.07 against 25.1), and below every earlier one
    height = states["up"]  # the geodetic height
    equivalent = states["airspeed"] * np.sqrt((1.0 - 0.0065 * height / 288.15) ** 4.25588)
    named = float(re.search(r"calibrated airspeed ([0-9.]+) m/s", v.status).group(1))
    assert equivalent[-1] == pytest.approx(named, abs=0.1)
    assert equivalent[-1] < np.min(equivalent[:-1])
    assert np.isfinite([v.realised_planar, v.realised_slant, v.realised_time, v.flown_length]).all()


def test_a_crash_into_the_ground_fails_the_flight(tmp_path):
    # a 787-8 at 110 m/s, 100 m above the sea-level ground, in a 60 deg bank: it cannot hold
    # its height in the turn and touches the ground
    scenario = parse_scenario(_VEHICLE_TEMPLATE.format(name="crash", aircraft="787-8", altitude=100.0,
                                                       speed=110.0, max_bank=60.0, heading=217.5))
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.status.startswith("failed: crashed: touched the ground")
    states = read_flight_log(result.log_path).vehicles["v"].states
    height = states["up"]  # the geodetic height (the sea-level ground is the ellipsoid)
    named = float(re.search(r"height above ground (-?[0-9.]+) m", v.status).group(1))
    # observed: the last logged height -0.895 m (the status says -0.9), every earlier one above ground
    assert height[-1] == pytest.approx(named, abs=0.1) and height[-1] <= 0.0 < np.min(height[:-1])
    assert v.max_altitude_error == pytest.approx(100.0 - height[-1], abs=0.1)
    assert v.flight_time < 60.0  # observed 22.4 s


def test_a_non_finite_jsbsim_state_ends_the_vehicle_as_failed(tmp_path):
    """No scenario the loader accepts was found to drive JSBSim to NaN (dt up to 0.05 s, every
    model at the edges of its envelope, steep turns, crashes and stalls, a flight over the pole:
    JSBSim stays finite until the flight fails otherwise). The nearest real path: JSBSim accepts a
    NaN wind, as it accepts NaN initial conditions, and its whole state is NaN after the next step.
    The real flight loop must then end the vehicle as failed, its log and report finite.
    """
    scenario = load_scenario(SCENARIOS / "radar_symmetric.toml")
    (task,) = plan_scenario(scenario)
    plan = task.plan
    spec, run = scenario.vehicles[0], scenario.run
    path = tmp_path / "nan.mcap"
    with Aircraft(spec.aircraft, scenario.origin_lat, scenario.origin_lon, tmp_path, dt=run.dt) as plane:
        plane.initialise(*spec.start, spec.altitude, spec.speed, plan.departure_course, max_bank=spec.max_bank)
        meters = build_meters(flight.meter_context(scenario, 0, plan))
        vehicle = flight._Vehicle(spec, task, scenario, plane, meters)
        plane.properties.set(WIND_NORTH, math.nan)  # the state is still finite until JSBSim steps
        with FlightLogWriter(path, scenario_name=scenario.name, scenario_file=None, scenario_text=scenario.text,
                             metadata={}) as log:
            fdm_steps = flight._loop([vehicle], scenario, log)
            log.set_status(spec.name, vehicle.status)
        report = flight._report(vehicle, path)
    assert fdm_steps == run.steps_per_guidance  # one step of the loop, then the state is NaN
    assert report.status.startswith("failed: the JSBSim state is not finite (ecef x")
    states = read_flight_log(path).vehicles[spec.name].states
    assert len(states["time"]) == 1 and all(np.isfinite(column).all() for column in states.values())
    assert report.flight_time == pytest.approx(run.steps_per_guidance * run.dt, abs=1e-12)
    values = [getattr(report, k) for k in ("realised_planar", "realised_slant", "realised_time", "flown_length",
                                            "miss_distance", "max_altitude_error", "max_airspeed_error")]
    assert np.isfinite(values).all() and report.miss_distance == pytest.approx(math.dist(spec.start, spec.goal))


_VEHICLE_TEMPLATE = """
name = "{name}"
[world]
origin = {{ lat = 39.78, lon = -84.05 }}
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "v"
aircraft = "{aircraft}"
start = {{ east = 10000.0, north = 0.0 }}
goal = {{ east = 7071.068, north = 7071.068 }}
altitude = {altitude}
speed = {speed}
max_bank = {max_bank}
heading = {heading}
[run]
timeout = 120.0
check_feasibility = false  # starts outside the measured envelope: to see the flight fail
"""


def test_trim_failure_closes_the_log_as_failed(tmp_path):
    # outside the measured envelope (rejected at load unless check_feasibility = false): trim fails in flight
    scenario = _variant("radar_symmetric.toml", "speed = 52.0 ", "speed = 75.0 ", "too_fast",
                        feasibility=False)
    with pytest.raises(TrimError, match="c172x"):
        fly(scenario, logs_dir=tmp_path)
    log = read_flight_log(tmp_path / "too_fast.mcap")
    assert log.failed and "TrimError" in log.metadata["error"]


def test_unknown_aircraft_is_a_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.aircraft: 'c173' is not a JSBSim model.*c172x"):
        _variant("radar_symmetric.toml", 'aircraft = "c172x"', 'aircraft = "c173"', "no_such_plane")
    with pytest.raises(UnknownAircraftError, match="c172x"):  # and the aircraft package says the same
        Aircraft("c173", 39.78, -84.05, tmp_path)


def test_impossible_plan_is_rejected_before_flying():
    with pytest.raises(ScenarioError, match=r"vehicles\[0\].*60 deg"):
        _variant("radar_crosswind.toml", "goal = { east = 7071.068, north = 7071.068 }",
                 "goal = { east = 0.0, north = 10000.0 }", "too_wide")


@pytest.mark.parametrize("name, method", [("radar_exact_length", "constrained"), ("radar_130_max_length", "constrained"),
                                          ("passive_fuel_limit", "constrained"), ("radar_130_max_range", "keep-in")])
def test_numerical_plans_are_flown_by_the_path_follower(tmp_path, name, method):
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.method == method and v.guidance_law == "path-follower"
    # observed: miss 1.95, 1.66, 0.66, 1.37 m; ratio - 1 at most 4.2e-4; flown/planned within 0.037%
    assert v.status == "arrived" and v.miss_distance < 4.0
    assert v.ratio == pytest.approx(1.0, abs=2e-3)
    assert v.flown_length == pytest.approx(v.planned_length, rel=2e-3, abs=0.0)
    options = scenario.vehicles[0].plan
    if options.length is not None:
        assert v.planned_length == pytest.approx(options.length, rel=1e-6, abs=0.0)
    elif options.max_length is not None:
        assert v.planned_length <= options.max_length * (1 + guidance.CONSTRAINT_TOLERANCE)
    else:  # a keep-in range: planned within it, flown within it to the follower's accuracy
        states = read_flight_log(result.log_path).vehicles[v.name].states
        radar = scenario.threats[0]
        assert np.max(np.hypot(states["east"] - radar.east, states["north"] - radar.north)) < options.max_range + 20.0


def test_vehicles_share_one_loop_without_influencing_each_other(nominal, tmp_path):
    result = fly(load_scenario(SCENARIOS / "two_vehicles.toml"), logs_dir=tmp_path)
    c172, ov10 = result.vehicles
    assert (c172.status, ov10.status) == ("arrived", "arrived")
    assert ov10.aircraft == "OV10" and ov10.ratio == pytest.approx(1.0, abs=0.02)
    alone = nominal["radar_symmetric"].vehicles[0]  # the same c172 flight, flown on its own
    assert c172.realised_planar == alone.realised_planar and c172.flight_time == alone.flight_time
    log = read_flight_log(result.log_path)
    assert set(log.vehicles) == {"c172", "ov10"} and log.statuses == {"c172": "arrived", "ov10": "arrived"}
    assert log.vehicles["ov10"].states["time"][-1] == pytest.approx(ov10.flight_time)


def test_a_goal_mirrored_across_the_east_axis_is_flown_to_and_the_result_names_its_file(tmp_path):
    # Start (6, -4) km and goal (6, 4) km, mirror images in north, around the passive sensor at the
    # origin: the miss distance is measured from the first sample on (a sign slip there, north + gn,
    # would read 0 m and "arrive" at the start). The logs go into folders that do not exist yet; the
    # result names its scenario file and the loop's wall and CPU time.
    text = (SCENARIOS / "passive_90.toml").read_text()
    for old, new in (("start = { east = 10000.0, north = 0.0 }", "start = { east = 6000.0, north = -4000.0 }"),
                     ("goal = { east = 0.0, north = 10000.0 }", "goal = { east = 6000.0, north = 4000.0 }")):
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "mirrored.toml"
    path.write_text(text)
    scenario = load_scenario(path)
    logs = tmp_path / "a" / "b" / "logs"
    result = fly(scenario, logs_dir=logs)
    (v,) = result.vehicles
    assert v.status == "arrived" and v.miss_distance < 1.0
    assert v.flown_length == pytest.approx(v.planned_length, rel=3e-3, abs=0.0)  # not stopped at the start
    assert v.flight_time > 0.9 * v.planned_length / scenario.vehicles[0].speed
    assert result.scenario_file == str(path) and result.log_path.parent == logs and result.log_path.exists()
    assert 0.0 < result.loop_cpu_seconds and 0.0 < result.loop_seconds


def test_tasks_given_are_flown_and_must_be_one_per_vehicle(tmp_path):
    """A campaign plans once and passes the tasks to every run: the flight is the one fly plans itself."""
    scenario = load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml")
    tasks = plan_scenario(scenario)
    own = fly(scenario, logs_dir=tmp_path / "own", log=False)
    given = fly(scenario, logs_dir=tmp_path / "given", log=False, tasks=tasks)
    assert [v.realised_planar for v in given.vehicles] == [v.realised_planar for v in own.vehicles]
    assert given.vehicles[0].status == "arrived"
    with pytest.raises(ValueError, match=r"^2 tasks given for the 1 vehicles of 'radar_asymmetric_ov10'; allowed: one "
                       r"VehicleTask per vehicle"):
        fly(scenario, logs_dir=tmp_path / "two", log=False, tasks=tasks * 2)
    with pytest.raises(ValueError, match=r"^1 tasks given"):  # a bare plan is not a task
        fly(scenario, logs_dir=tmp_path / "plan", log=False, tasks=[tasks[0].plan])
    assert isinstance(tasks[0], VehicleTask)


# --- the closest approach that ends a flight ---------------------------------------------------

def test_a_chord_ending_nearest_the_goal_is_approaching_even_across_zero():
    """The chord's end is its nearest point to a goal on the north axis and the chord crosses east = 0,
    where ae + (east - ae) rounds to an east one ulp off: the old test `here > miss` took that ulp
    for 'past the closest approach' and ended flights 7 m short on some BLAS kernels."""
    a, b, goal = (-4.724507620467719, -60.0), (5.101380514788434, -7.0), (0.0, 0.0)
    assert a[0] + (b[0] - a[0]) != b[0]  # the rounding the old rule tripped on
    nearest, _, receding = flight.chord_approach(a, b, goal)
    assert not receding
    assert nearest == pytest.approx(math.hypot(*b), rel=1e-15, abs=0.0)  # the end point, to rounding
    nearest, _, receding = flight.chord_approach(b, (10.0, 40.0), goal)  # on through the goal's abeam
    assert receding and nearest < math.hypot(*b) and nearest < math.hypot(10.0, 40.0)


_COORD = st.floats(-200.0, 200.0, allow_subnormal=False)
_STEP = st.floats(-30.0, 30.0, allow_subnormal=False)


@given(_COORD, _COORD, _STEP, _STEP)
def test_receding_is_the_sign_of_the_range_rate_at_the_chord_end(e, n, de, dn):
    a, b = (e - de, n - dn), (e, n)
    nearest, _, receding = flight.chord_approach(a, b, (0.0, 0.0))
    de, dn = b[0] - a[0], b[1] - a[1]  # the chord as rounded
    rate = e * de + n * dn
    assert receding == (rate > 0.0)
    # brute force: 2001 points of the chord; the nearest lies within half a spacing of one of them
    f = np.linspace(0.0, 1.0, 2001)
    sampled = float(np.min(np.hypot(a[0] + f * de, a[1] + f * dn)))
    assert sampled - 0.5e-3 * math.hypot(de, dn) - 1e-12 <= nearest <= sampled + 1e-12  # m, rounding
