"""Rendezvous flown on JSBSim: every vehicle on time with time-of-arrival control, the report, the baseline.

Arrival times are checked against the logged tracks read back from the MCAP files (the closest
approach to the goal on the chords between logged samples, computed here), and realised exposure
against Gauss-Legendre quadrature of the logged track (tests/quadrature.py), both independent of the
meters.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.reports.rendezvous_report import report_markdown, write_report
from rosefly.sim.runs.rendezvous import fly_rendezvous
from rosefly.sim.scenario import Wind, load_scenario

from quadrature import quadrature_exposure

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"




def logged_arrival(log_path, name, goal):
    """Time of the closest approach to ``goal`` on the logged chords of vehicle ``name``, s."""
    states = read_flight_log(log_path).vehicles[name].states
    t, e, n = states["time"], states["east"], states["north"]
    a = np.stack([e[:-1], n[:-1]], axis=1)
    d = np.stack([np.diff(e), np.diff(n)], axis=1)
    f = np.clip(np.einsum("ij,ij->i", np.asarray(goal) - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300),
                0.0, 1.0)
    gap = a + f[:, None] * d - np.asarray(goal)
    k = int(np.argmin(np.hypot(*gap.T)))
    return float(t[k] + f[k] * (t[k + 1] - t[k]))


def logged_exposure(log_path, name, threats):
    """Planar exposure of the logged track by quadrature."""
    states = read_flight_log(log_path).vehicles[name].states
    return quadrature_exposure(np.stack([states["east"], states["north"]], axis=1), threats)


def check_flight(scenario, flown, tolerance):
    """Every vehicle arrived within ``tolerance`` s of its schedule (logged track), exposure within 2% of plan."""
    for member, row in zip(scenario.mission.vehicles, flown.rows):
        spec = scenario.vehicles[member.index]
        assert row.status == "arrived"
        arrival = logged_arrival(flown.log_path, row.name, spec.goal)
        # the meter's arrival is the same closest approach (observed to 1e-9 s)
        assert row.arrival_time == pytest.approx(arrival, abs=1e-6)
        assert abs(arrival - row.scheduled) <= tolerance, (row.name, arrival, row.scheduled)
        realised = logged_exposure(flown.log_path, row.name, scenario.threats)
        assert row.realised_cost == pytest.approx(realised, rel=1e-6, abs=0.0)  # observed 1e-9 (quadrature)
        assert abs(realised / row.planned_cost - 1.0) <= 0.02, (row.name, realised / row.planned_cost)


@pytest.fixture(scope="module")
def two_ship():
    return load_scenario(SCENARIOS / "rendezvous_two_ship.toml")


def test_two_ship_calm_air_on_time_with_baseline_and_report(two_ship, tmp_path):
    report = fly_rendezvous(two_ship, tmp_path, uncontrolled=True)
    # observed errors 0.02-0.03 s with control (0.06-0.11 s without, in calm air)
    check_flight(two_ship, report.composite, tolerance=1.0)
    check_flight(two_ship, report.baseline, tolerance=1.0)
    assert report.composite.rows[0].scheduled == pytest.approx(report.plan.arrival_time, rel=1e-15, abs=0.0)
    assert report.baseline.rows[0].scheduled == pytest.approx(report.plan.baseline.arrival_time, rel=1e-15,
                                                              abs=0.0)
    # each ship flew its own length: V T* (composite), V T_b (baseline)
    for flown, time in ((report.composite, report.plan.arrival_time),
                        (report.baseline, report.plan.baseline.arrival_time)):
        for member in two_ship.mission.vehicles:
            plan = read_flight_log(flown.log_path).vehicles[member.name].plan
            assert plan.length == pytest.approx(52.0 * time, rel=1e-7, abs=0.0)
    assert report.plan.baseline.total_cost > report.plan.total_cost
    text = report_markdown(report)
    assert f"T* = {report.plan.arrival_time:.2f} s" in text
    assert f"spread {report.composite.spread:.2f}" in text and f"spread {report.baseline.spread:.2f}" in text
    for row in report.composite.rows + report.baseline.rows:
        assert f"| {row.name} | arrived | {row.scheduled:.2f} | {row.arrival_time:.2f} |" in text
        assert f"{row.realised_cost:.5g}" in text and f"{row.planned_cost:.5g}" in text
    assert "could not absorb" not in text
    path = write_report(report, tmp_path / "rendezvous.md")
    assert path.read_text(encoding="utf-8") == text


def test_two_ship_in_wind_control_keeps_the_schedule_and_off_spreads(two_ship, tmp_path):
    windy = dataclasses.replace(two_ship, wind=Wind(from_direction=math.radians(270.0), speed=10.0))
    report = fly_rendezvous(windy, tmp_path, baseline=False, uncontrolled=True)
    # observed 0.02-0.03 s with control; 18 and 37 s late without
    check_flight(windy, report.composite, tolerance=3.0)
    off = report.uncontrolled
    assert off.spread > 5.0 * max(report.composite.spread, 0.1)
    assert off.worst_error > 10.0
    text = report_markdown(report)
    assert f"Arrival spread: {report.composite.spread:.2f} s with control, {off.spread:.2f} s without." in text
    assert "No time-of-arrival control" in text


def test_a_speed_range_too_narrow_for_the_wind_is_reported(two_ship, tmp_path):
    """A headwind the range cannot absorb: the report names the vehicles that arrived late."""
    text = (SCENARIOS / "rendezvous_two_ship.toml").read_text(encoding="utf-8")
    narrow = text.replace("max_speed = 64.0", "max_speed = 54.0", 1)
    assert narrow.count("max_speed = 54.0") == 1  # ship 1's range only
    narrow = narrow.replace("[run]", '[environment]\nwind = { from = 270.0, speed = 10.0 }\n\n[run]', 1)
    path = tmp_path / "narrow.toml"
    path.write_text(narrow, encoding="utf-8")
    scenario = load_scenario(path)
    report = fly_rendezvous(scenario, tmp_path, baseline=False)
    late = report.composite.rows[0]
    assert late.arrival_error > 3.0 and late.speed_limited_time > 10.0
    assert abs(report.composite.rows[1].arrival_error) <= 3.0
    assert ("**ship1**: its speed range could not absorb the arrival error" in report_markdown(report))


def test_four_vehicles_around_a_radar_arrive_together(tmp_path):
    scenario = load_scenario(SCENARIOS / "rendezvous_four_around_radar.toml")
    report = fly_rendezvous(scenario, tmp_path, baseline=False)
    # observed errors below 0.03 s
    check_flight(scenario, report.composite, tolerance=1.0)
    plan = report.plan
    # different speeds: the OV10 flies 90/52 times the c172x's length
    assert plan.lengths[1] / plan.lengths[0] == pytest.approx(90.0 / 52.0, rel=1e-15, abs=0.0)
    assert plan.baseline is not None and plan.total_cost <= plan.baseline.total_cost


def test_cli_rendezvous_writes_the_report(tmp_path, capsys):
    from rosefly.sim.cli import main

    assert main(["rendezvous", str(SCENARIOS / "rendezvous_two_ship.toml"), "--logs", str(tmp_path),
                 "--no-baseline"]) == 0
    out = capsys.readouterr().out
    report = (tmp_path / "rendezvous_two_ship_rendezvous.md").read_text(encoding="utf-8")
    assert out == report and "## Composite optimum, flown with time-of-arrival control" in report
    assert "## Baseline" not in report
    # a scenario without a rendezvous is bad input (exit 2), before anything flies
    assert main(["rendezvous", str(SCENARIOS / "radar_symmetric.toml"), "--logs", str(tmp_path)]) == 2
    assert "no [rendezvous] table" in capsys.readouterr().err


def test_three_vehicles_through_two_radars_arrive_together(tmp_path):
    """The several-threat rendezvous (extremal curves of the global planner's classes), composite and
    baseline flown: every vehicle on time and within 2% of plan; the report shows both."""
    scenario = load_scenario(SCENARIOS / "rendezvous_three_two_radars.toml")
    report = fly_rendezvous(scenario, tmp_path)
    # observed errors 0.00-0.03 s, realised/planned 1.0003-1.0026
    check_flight(scenario, report.composite, tolerance=1.0)
    check_flight(scenario, report.baseline, tolerance=1.0)
    plan = report.plan
    assert [p.method for p in plan.plans] == ["extremal"] * 3
    assert plan.total_cost < plan.baseline.total_cost
    text = report_markdown(report)
    assert f"T* = {plan.arrival_time:.2f} s" in text and "## Baseline" in text
    for row in report.composite.rows + report.baseline.rows:
        assert f"| {row.name} | arrived | {row.scheduled:.2f} | {row.arrival_time:.2f} |" in text
