"""Campaigns under data a user did not expect (issue 30): dispersions checked against what the aircraft
can fly at load, runs whose drawn world cannot be flown failed in words, and reports that say what the
data are where there is no distribution to draw."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.logs.summary import RunRecord, VehicleRecord
from rosefly.sim.reports.campaign_report import write_campaign_report
from rosefly.sim.runs.campaign import read_run_records, run_campaign
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

REPO = Path(__file__).resolve().parent.parent
BASE = """
name = "robust"
[world]
origin = { lat = 39.78, lon = -84.05 }
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "c172"
start = { east = 10000.0, north = 0.0 }
goal = { east = 7071.068, north = 7071.068 }
altitude = 1500.0
speed = 52.0
[run]
timeout = 400.0
[dispersions]
runs = 2
seed = 1
"""


def _vary(quantity: str, distribution: str) -> str:
    return f'[[dispersions.vary]]\nquantity = "{quantity}"\n{distribution}\n'


@pytest.mark.parametrize("distribution, words", [
    ('distribution = "normal"\nmean = 0.0\nsd = 100.0', "can be drawn in [-inf, inf] m/s"),
    ('distribution = "uniform"\nlow = -5.0\nhigh = 20.0', "can be drawn in [-5, 20] m/s"),
    ('distribution = "truncated-normal"\nmean = 0.0\nsd = 10.0\nlow = -40.0\nhigh = 0.0', "[-40, 0] m/s"),
])
def test_an_airspeed_dispersion_the_aircraft_cannot_fly_is_refused_at_load(distribution, words):
    """The c172x at 1500 m and 30 deg bank was measured to fly 30-64.21 m/s: from 52 m/s an error may be
    -22 to +12.21 m/s (the same check wind speed had; an airspeed sd of 100 m/s failed every run in trim)."""
    with pytest.raises(ScenarioError) as info:
        parse_scenario(BASE + _vary("airspeed", distribution), source="c.toml")
    assert info.value.field == "dispersions.vary[0].distribution"
    assert words in info.value.reason and "within [-22, 12.21] m/s" in info.value.reason


def test_an_airspeed_dispersion_inside_the_envelope_loads():
    scenario = parse_scenario(BASE + _vary("airspeed", 'distribution = "uniform"\nlow = -3.0\nhigh = 3.0'), "c.toml")
    assert scenario.dispersions.vary["airspeed"].bounds == (-3.0, 3.0)


@pytest.mark.parametrize("quantity, value, at", [("threats.east", 10000.0, "(10000, 0) m is 0 m from"),
                                                 ("start.east", -10000.0, "(0, 0) m is 0 m from")])
def test_a_threat_drawn_onto_the_start_fails_the_runs_in_words_and_the_report_is_written(quantity, value, at,
                                                                                          tmp_path):
    """The true radar drawn onto the start, or the start drawn onto the radar: each run fails saying so
    (it was a bare ZeroDivisionError, or a flight metering an infinite exposure), the records are written,
    and the report says there is no distribution (it was a traceback from the histogram)."""
    path = tmp_path / "onto.toml"
    path.write_text(BASE + _vary(quantity, f'distribution = "uniform"\nlow = {value}\nhigh = {value}'))
    result = run_campaign(path, jobs=1, logs_dir=tmp_path / "out", replay=False)
    assert result.failed == 2 and result.report is not None and result.report.is_file()
    records = read_run_records(tmp_path / "out" / "parts")
    assert len(records) == 2
    for r in records:
        assert r.vehicle.status.startswith("failed: RunWorldError: run ")
        assert f"the true radar threats[0] at {at} vehicle 'c172''s true start" in r.vehicle.status
    report = result.report.read_text()
    assert "failed 2" in report and (tmp_path / "out" / "histograms.png").is_file()
    stats = json.loads((tmp_path / "out" / "statistics.json").read_text())
    assert stats["metrics"]["ratio"]["count"] == 0


def _record(run: int, ratio: float | None, status: str = "arrived") -> RunRecord:
    vehicle = VehicleRecord(name="c172", status=status, ratio=ratio, miss_distance=1.0 if ratio is not None else None,
                            flight_time=250.0 if ratio is not None else None)
    return RunRecord(run=run, vehicle=vehicle)


@pytest.mark.parametrize("ratios", [
    [1.0] * 5,  # every run the same
    [1.2],  # a single run
    [None, None],  # every run failed
    [1e300, 1e300 * (1 + 1e-15), 1e300],  # a spread too narrow to bin at this magnitude
    [1.0, math.inf, 1.0001],  # an infinity among finite values
])
def test_a_degenerate_distribution_gives_a_report_not_a_traceback(ratios, tmp_path):
    scenario = load_scenario(REPO / "campaigns" / "radar_symmetric_turbulence.toml")
    records = [_record(i, r, "arrived" if r is not None else "failed: x") for i, r in enumerate(ratios)]
    path = write_campaign_report(scenario, records, tmp_path, seed=1)
    assert path.is_file() and (tmp_path / "histograms.png").is_file() and (tmp_path / "ecdf.png").is_file()
    stats = json.loads((tmp_path / "statistics.json").read_text())
    finite = [r for r in ratios if r is not None and math.isfinite(r)]
    assert stats["metrics"]["ratio"]["count"] == len(finite)
    if finite:
        assert stats["metrics"]["ratio"]["percentiles"]["P50"] == pytest.approx(float(np.median(finite)), rel=1e-12)
