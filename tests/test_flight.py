"""Closed-loop flights on the real JSBSim: acceptance of the flight testbed (issue 3)."""

import math
from pathlib import Path

import numpy as np
import pytest

import guidance
from aircraft import TrimError, UnknownAircraftError
from sim.flight import fly, initial_heading
from sim.flight_log import read_flight_log
from sim.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _variant(name: str, old: str, new: str, scenario_name: str) -> object:
    """A shipped scenario with one piece of text replaced (and a new name)."""
    path = SCENARIOS / name
    text = path.read_text()
    assert old in text, f"{old!r} not in {name}"
    text = text.replace(old, new, 1)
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
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    (v,) = result.vehicles
    assert v.status == "arrived"
    assert v.ratio == pytest.approx(1.0, abs=0.02)
    assert v.miss_distance < scenario.run.capture_radius
    assert v.max_altitude_error < 15.0
    assert v.max_airspeed_error < 1.0
    assert v.flown_length == pytest.approx(v.planned_length, rel=0.01)
    assert v.realised_slant < v.realised_planar  # flying 1500 m above the threat only lowers the rate


@pytest.mark.parametrize("name", ["radar_symmetric", "passive_90"])
def test_reported_exposure_equals_exposure_of_logged_track(nominal, name):
    result = nominal[name]
    log = read_flight_log(result.log_path)
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    (v,) = result.vehicles
    states = log.vehicles[v.name].states
    track = np.stack([states["east"], states["north"]], axis=1)
    recomputed = guidance.path_exposure(track, scenario.threats)
    assert v.realised_planar == pytest.approx(recomputed, rel=0.005)
    assert states["exposure_planar"][-1] == pytest.approx(v.realised_planar, rel=1e-12)
    # slant exposure recomputed by the trapezoidal rule from the logged 3D track
    up = states["up"]
    rate = sum(t.power / ((track[:, 0] - t.east) ** 2 + (track[:, 1] - t.north) ** 2 + (up - t.up) ** 2)
               ** (t.exponent // 2) for t in scenario.threats)
    ds = np.sqrt(np.sum(np.diff(track, axis=0) ** 2, axis=1) + np.diff(up) ** 2)
    assert v.realised_slant == pytest.approx(np.sum(0.5 * (rate[1:] + rate[:-1]) * ds), rel=0.005)
    assert log.statuses[v.name] == "arrived"
    assert log.scenario_text == scenario.text
    # altitude and speed held along the whole flight
    assert np.max(np.abs(states["airspeed"] - scenario.vehicles[0].speed)) < 1.0
    # exposure and time columns increase
    assert np.all(np.diff(states["time"]) > 0) and np.all(np.diff(states["exposure_planar"]) >= 0)


def test_course_rate_command_never_exceeds_the_turn_limit(nominal):
    from aircraft import turn_limits

    for name, result in nominal.items():
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        spec = scenario.vehicles[0]
        limit = turn_limits(spec.speed, spec.max_bank).max_turn_rate
        states = read_flight_log(result.log_path).vehicles[spec.name].states
        assert np.max(np.abs(states["course_rate_command"])) <= limit * (1 + 1e-12)


@pytest.mark.parametrize("disturbance", ["radar_crosswind", "radar_heading_offset"])
def test_disturbed_cases_under_both_laws(tmp_path, disturbance):
    feedback = fly(load_scenario(SCENARIOS / f"{disturbance}.toml"), logs_dir=tmp_path).vehicles[0]
    open_loop = fly(load_scenario(SCENARIOS / f"{disturbance}_open_loop.toml"), logs_dir=tmp_path).vehicles[0]
    capture = load_scenario(SCENARIOS / f"{disturbance}.toml").run.capture_radius
    assert (feedback.guidance_law, open_loop.guidance_law) == ("feedback", "open-loop")
    assert feedback.status == "arrived" and feedback.miss_distance < capture
    assert feedback.ratio == pytest.approx(1.0, abs=0.05)
    # the open-loop law keeps the nominal phi and so cannot null a displacement: it misses by more
    assert open_loop.miss_distance > feedback.miss_distance
    assert math.isfinite(open_loop.ratio) and open_loop.status in ("arrived", "missed")


def test_initial_heading_offsets_the_crosswind():
    course = math.radians(67.5)
    wind_e, wind_n = -10.0 * math.sin(math.radians(337.5)), -10.0 * math.cos(math.radians(337.5))
    h = initial_heading(course, 52.0, wind_e, wind_n)
    ground = np.array([52.0 * math.sin(h) + wind_e, 52.0 * math.cos(h) + wind_n])
    assert math.atan2(ground[0], ground[1]) == pytest.approx(course, abs=1e-12)


def test_two_runs_give_identical_logs_and_reports(tmp_path):
    scenario = load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml")
    first = fly(scenario, logs_dir=tmp_path / "a")
    second = fly(scenario, logs_dir=tmp_path / "b")
    assert first.log_path.read_bytes() == second.log_path.read_bytes()
    strip = lambda r: [{k: v for k, v in x.to_dict().items() if k != "log_path"} for x in r.vehicles]  # noqa: E731
    assert strip(first) == strip(second)


def test_timeout_is_a_status_and_the_log_is_complete(tmp_path):
    scenario = _variant("radar_symmetric.toml", "timeout = 400.0", "timeout = 20.0", "short_timeout")
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.status == "timeout" and v.flight_time == pytest.approx(20.0, abs=0.2)
    log = read_flight_log(result.log_path)
    assert log.statuses["c172"] == "timeout"
    assert not list(tmp_path.glob("*.partial")) and not list(tmp_path.glob(".*jsbsim*"))


def test_trim_failure_closes_the_log_as_failed(tmp_path):
    scenario = _variant("radar_symmetric.toml", "speed = 52.0 ", "speed = 75.0 ", "too_fast")
    with pytest.raises(TrimError, match="c172x"):
        fly(scenario, logs_dir=tmp_path)
    log = read_flight_log(tmp_path / "too_fast.mcap")
    assert log.failed and "TrimError" in log.metadata["error"]


def test_unknown_aircraft_is_a_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.aircraft: 'c173' is not a JSBSim model.*c172x"):
        _variant("radar_symmetric.toml", 'aircraft = "c172x"', 'aircraft = "c173"', "no_such_plane")
    with pytest.raises(UnknownAircraftError, match="c172x"):  # and the aircraft package says the same
        from aircraft import Aircraft

        Aircraft("c173", 39.78, -84.05, tmp_path)


def test_impossible_plan_is_rejected_before_flying():
    with pytest.raises(ScenarioError, match=r"vehicles\[0\].*60 deg"):
        _variant("radar_crosswind.toml", "goal = { east = 7071.068, north = 7071.068 }",
                 "goal = { east = 0.0, north = 10000.0 }", "too_wide")


@pytest.mark.parametrize("name, method", [("radar_exact_length", "constrained"), ("radar_130_max_length", "constrained"),
                                          ("passive_fuel_limit", "constrained"), ("radar_130_max_range", "direct")])
def test_numerical_plans_are_flown_by_the_path_follower(tmp_path, name, method):
    scenario = load_scenario(SCENARIOS / f"{name}.toml")
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.method == method and v.guidance_law == "path-follower"
    assert v.status == "arrived" and v.miss_distance < scenario.run.capture_radius
    assert v.ratio == pytest.approx(1.0, abs=0.02)
    assert v.flown_length == pytest.approx(v.planned_length, rel=0.01)
    options = scenario.vehicles[0].plan
    if options.length is not None:
        assert v.planned_length == pytest.approx(options.length, rel=1e-6)
    elif options.max_length is not None:
        assert v.planned_length <= options.max_length * (1 + 1e-9)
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
