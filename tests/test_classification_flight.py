"""Classification missions flown on JSBSim: the looks where and when planned, read back from the MCAP log."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim import fly, load_scenario
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.missions import plan_scenario
from rosefly.sim.scenario import ScenarioError, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
CALM = ["classify_two_looks", "classify_swerve", "classify_cooperative"]
G = 9.80665


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    logs = tmp_path_factory.mktemp("classify")
    # (the mission registers its meter and law: tests/conftest.py restores the registries after the module)
    return {name: fly(load_scenario(SCENARIOS / f"{name}.toml"), logs_dir=logs)
            for name in CALM + ["classify_two_looks_wind"]}


@pytest.mark.parametrize("name", CALM)
def test_calm_looks_within_2_deg_in_the_footprint_and_2_percent_of_the_planned_time(flights, name):
    result = flights[name]
    assert result.ok
    for v in result.vehicles:
        looks = sorted({k.split("_")[0] for k in v.extra if k.startswith("look")})
        assert looks
        for lk in looks:
            assert abs(v.extra[f"{lk}_aspect_error"]) <= 2.0, (v.name, lk)
            assert v.extra[f"{lk}_in_footprint"] == 1.0
        assert abs(v.extra["last_look_time_error"]) <= 0.02
        # Eq. 7.5 from the reported looks
        fail = np.prod([1 - v.extra[f"{lk}_probability"] for lk in looks])
        assert v.extra["mission_probability"] == pytest.approx(1 - fail, rel=1e-12)


def test_the_wind_mission_reports_its_differences(flights):
    v = flights["classify_two_looks_wind"].vehicles[0]
    assert flights["classify_two_looks_wind"].ok
    # Observed: aspects within 0.2 deg, the last look 1.3 % late.
    assert all(v.extra[f"look{k}_in_footprint"] == 1.0 for k in (1, 2))
    assert abs(v.extra["look1_aspect_error"]) <= 2.0 and abs(v.extra["look2_aspect_error"]) <= 2.0
    assert abs(v.extra["last_look_time_error"]) <= 0.05


def test_the_log_holds_the_looks_and_the_plans_use_the_aircrafts_turn_radius(flights):
    scenario = load_scenario(SCENARIOS / "classify_two_looks.toml")
    result = flights["classify_two_looks"]
    log = read_flight_log(result.log_path)
    track = log.vehicles["c172"]
    st = track.states
    spec = scenario.mission
    rng = np.hypot(st["east"] - spec.target[0], st["north"] - spec.target[1])
    assert st["target_range"] == pytest.approx(rng, abs=1e-6)
    # Looks: falls of the range through look_range (found again here from the logged positions).
    falls = np.nonzero((rng[:-1] > spec.look_range) & (rng[1:] <= spec.look_range))[0]
    v = result.vehicles[0]
    assert len(falls) >= 2
    t_first = st["time"][falls[0]] + (rng[falls[0]] - spec.look_range) / (rng[falls[0]] - rng[falls[0] + 1]) * (
        st["time"][falls[0] + 1] - st["time"][falls[0]])
    assert v.extra["look1_time"] == pytest.approx(t_first, abs=1e-9)
    # The mission probability column steps up at each look to the reported value.
    assert st["mission_probability"][-1] == pytest.approx(v.extra["mission_probability"], rel=1e-12)
    # The planning turn radius: V**2 / (g tan(bank)) times the margin.
    vs = scenario.vehicles[0]
    plan = plan_scenario(scenario)[0].plan
    assert plan.details["turn_radius"] == pytest.approx(
        vs.speed**2 / (G * math.tan(vs.max_bank)) * spec.turn_radius_margin, rel=1e-3)


def test_a_start_inside_the_look_circle_is_rejected():
    text = (SCENARIOS / "classify_two_looks.toml").read_text(encoding="utf-8")
    bad = text.replace("start = { east = -2500.0, north = -1500.0 }", "start = { east = -500.0, north = -100.0 }")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(bad, "f.toml")
    assert info.value.field == "vehicles[0].start" and "inside the look circle" in info.value.reason
    bad = text.replace("looks = 2", "looks = 0")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(bad, "f.toml")
    assert info.value.field == "classification.looks"


def test_the_picture_draws_the_looks_the_meter_reported(flights, tmp_path):
    from rosefly.sim.reports.looks import flown_looks
    from rosefly.sim.reports.pictures import flight_figure

    result = flights["classify_cooperative"]
    log = read_flight_log(result.log_path)
    for v in result.vehicles:
        looks = flown_looks(log, v.name)
        assert [t for t, *_ in looks] == pytest.approx([v.extra["look1_time"]], abs=1e-9)
    fig = flight_figure(log)
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert "target" in labels and sum("looks" in lb for lb in labels) == 2
