"""A campaign finds the files its scenario names relative to the scenario file, in every worker.

A worker is given the scenario's text: before, it parsed the text without its folder, so that a
``threats = { file = ... }`` (and ``terrain.source``, a signature table) was looked up from the
worker's working directory and every run failed. Real process-pool workers, a real flight each.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from rosefly.aircraft.geodesy import MapProjection
from rosefly.sim.runs.campaign import read_records, run_campaign

ORIGIN = (39.78, -84.05)

SCENARIO = """
name = "threat_file_campaign"
threats = {{ file = "field/radar.geojson" }}

[world]
origin = {{ lat = {lat}, lon = {lon} }}

[[vehicles]]
name = "c172"
start = {{ east = 10000.0, north = 0.0 }}
goal = {{ east = 7071.068, north = 7071.068 }}
altitude = 1500.0
speed = 52.0

[run]
timeout = 400.0

[dispersions]
runs = 2
seed = 7

[[dispersions.vary]]
quantity = "threats.east"
distribution = "normal"
mean = 0.0
sd = 200.0
"""


def test_workers_find_a_threat_file_relative_to_the_scenario(tmp_path, monkeypatch):
    folder = tmp_path / "mission"
    (folder / "field").mkdir(parents=True)
    lat, lon, _ = MapProjection(*ORIGIN).inverse(0.0, 0.0)[:3]
    (folder / "field" / "radar.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat]},
         "properties": {"kind": "radar"}}]}))
    scenario = folder / "campaign.toml"
    scenario.write_text(SCENARIO.format(lat=ORIGIN[0], lon=ORIGIN[1]))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # nothing named field/ here: only the scenario's folder has it
    assert not Path("field").exists() and os.getcwd() == str(elsewhere)
    result = run_campaign(scenario, runs=2, jobs=2, logs_dir=tmp_path / "logs", report=False)
    rows = read_records(result.table)
    assert [(r["status"], r["error"]) for r in rows] == [("arrived", None), ("arrived", None)]
    assert result.failed == 0
