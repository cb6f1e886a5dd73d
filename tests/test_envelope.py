"""The measured envelope: the table matches the models and JSBSim, and the loader enforces it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rosefly.aircraft import SUPPORTED_MODELS, Aircraft, TrimError
from rosefly.aircraft.envelope import measured_problems, measured_speed_ranges
from rosefly.aircraft.envelope_table import TABLE
from rosefly.aircraft.measure_envelope import capability, grid, measure_point
from rosefly.sim.scenario import ScenarioError, parse_scenario

TEMPLATE = """
name = "corner"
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
[run]
timeout = 600.0
{extra}
"""


def corner(aircraft: str, altitude: float, speed: float, max_bank: float = 30.0, extra: str = "") -> str:
    return TEMPLATE.format(aircraft=aircraft, altitude=altitude, speed=speed, max_bank=max_bank, extra=extra)


def test_the_table_covers_every_supported_model_on_its_grid():
    assert set(TABLE["models"]) == set(SUPPORTED_MODELS)
    for model, entry in TABLE["models"].items():
        altitudes, speeds = grid(model)
        assert (entry["altitudes"], entry["airspeeds"]) == (altitudes, speeds)
        spec = SUPPORTED_MODELS[model]
        assert altitudes[0] == 100.0 and altitudes[-1] == spec.max_altitude
        assert speeds[0] == spec.min_airspeed and speeds[-1] == spec.max_airspeed
        assert len(entry["max_bank"]) == len(altitudes) and {len(r) for r in entry["max_bank"]} == {len(speeds)}
        # every model flies a 30 deg turn somewhere (the shipped scenarios use it)
        assert any(b >= 30.0 for row in entry["max_bank"] for b in row)


@pytest.mark.parametrize("model, altitude, speed", [("c172x", 1518.2, 64.21), ("787-8", 100.0, 108.42),
                                                    ("J3Cub", 2472.7, 21.58)])
def test_measuring_a_grid_point_again_gives_its_table_entry(model, altitude, speed):
    # the table is what the committed script measures (JSBSim is deterministic)
    entry = TABLE["models"][model]
    i, j = entry["altitudes"].index(altitude), entry["airspeeds"].index(speed)
    assert capability(measure_point(model, altitude, speed)) == entry["max_bank"][i][j]


def test_the_edge_of_the_measured_envelope_is_where_jsbsim_stops_trimming(tmp_path):
    # c172x at 1500 m: the table allows up to 64.21 m/s true (30 deg bank); it flies a 30 deg turn
    # there, and at the next grid speed (66.84 m/s) JSBSim's trim fails
    ((low, high),) = measured_speed_ranges("c172x", 1500.0, math.radians(30.0))
    assert (low, high) == (30.0, 64.21)
    with Aircraft("c172x", 39.78, -84.05, tmp_path) as plane:
        plane.initialise(0.0, 0.0, 1500.0, high, 0.0, max_bank=math.radians(30.0))
        for _ in range(40):  # 20 s at the bank limit
            plane.step(10.0 * plane.limits.max_turn_rate, 1500.0, high, steps=60)
        state = plane.state
        assert state.failed is None and abs(state.altitude - 1500.0) < 60.0 and abs(state.bank) > math.radians(25.0)
        with pytest.raises(TrimError):
            plane.initialise(0.0, 0.0, 1500.0, 66.84, 0.0)


def test_interpolation_between_grid_altitudes_takes_the_narrower_range():
    entry = TABLE["models"]["c172x"]
    a, b = entry["altitudes"][4], entry["altitudes"][5]
    bank = math.radians(30.0)
    middle = measured_speed_ranges("c172x", 0.5 * (a + b), bank)
    for low, high in middle:  # every allowed speed is allowed at both neighbours
        for altitude in (a, b):
            assert any(lo <= low and high <= hi for lo, hi in measured_speed_ranges("c172x", altitude, bank))
    assert measured_speed_ranges("c172x", 99.0, bank) == [] and measured_speed_ranges("c172x", 4001.0, bank) == []


@pytest.mark.parametrize("aircraft, altitude, speed, max_bank, allowed", [
    # low altitude at high speed: the c172x cannot trim at 75 m/s (the sanity box allows 80)
    ("c172x", 1500.0, 75.0, 30.0, "allowed: [30, 64.21] m/s true"),
    # an airliner at 100 m and 110 m/s in a 60 deg bank: it cannot hold its height (the crash of test_flight)
    ("787-8", 100.0, 110.0, 60.0, "allowed: [167.37, 260] m/s true"),
    # high altitude for a small aircraft: the J3Cub trims nowhere at 2900 m (the sanity box allows 3000)
    ("J3Cub", 2900.0, 30.0, 30.0, "allowed: a lower altitude or a smaller max_bank"),
    # the c172x at 3000 m and 32 m/s in a 60 deg bank: it stalls in the turn (the stall of test_flight)
    ("c172x", 3000.0, 32.0, 60.0, "holds a 60 deg bank turn"),
])
def test_envelope_corners_are_rejected_at_load_with_the_allowed_speeds(aircraft, altitude, speed, max_bank, allowed):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(corner(aircraft, altitude, speed, max_bank), source="corner.toml")
    error = info.value
    assert error.field == "vehicles[0].speed" and str(error).startswith("corner.toml: vehicles[0].speed: ")
    assert allowed in error.reason and f"at {altitude:g} m" in error.reason and aircraft in error.reason
    assert measured_problems(aircraft, altitude=altitude, airspeed=speed, max_bank=math.radians(max_bank))
    # the same start loads when the file says it wants to see the flight fail
    parse_scenario(corner(aircraft, altitude, speed, max_bank, "check_feasibility = false"), source="corner.toml")


def test_every_shipped_scenario_lies_inside_the_measured_envelope():
    from rosefly.sim.scenario import load_scenario

    for path in sorted((Path(__file__).resolve().parent.parent / "scenarios").glob("*.toml")):
        for v in load_scenario(path).vehicles:
            assert not measured_problems(v.aircraft, altitude=v.altitude, airspeed=v.speed, max_bank=v.max_bank)
