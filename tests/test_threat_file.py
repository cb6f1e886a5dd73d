"""Threats from a GeoJSON file and starts and goals in latitude and longitude (sim/scenario/threat_file.py,
sim/scenario/loading.py).

Positions are checked against pyproj's own aeqd transformer (never rosefly's geodesy); the shipped
radar_field_geojson.toml against radar_field_global.toml, the same field written inline.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyproj
import pytest

from rosefly.sim.missions.plan import plan_scenario
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
ORIGIN = (39.78, -84.05)
# pyproj's aeqd against rosefly's: 1 mm (tests/test_geodesy.py); the file holds lat/lon to 1e-14 deg (1e-9 m)
POSITION_TOLERANCE = 1e-3


def _to_local(lat: float, lon: float) -> tuple[float, float]:
    proj = pyproj.Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={ORIGIN[0]} +lon_0={ORIGIN[1]} "
                                       "+ellps=WGS84 +units=m", always_xy=True)
    return proj.transform(lon, lat)


BASE = """
name = "geo"
threats = { file = "threats.geojson" }

[world]
origin = { lat = 39.78, lon = -84.05 }

[[vehicles]]
name = "c172"
start = { east = -10000.0, north = 0.0 }
goal = { east = 10000.0, north = 0.0 }
altitude = 1500.0
speed = 52.0
plan = { max_length = 26000.0 }

[run]
timeout = 800.0
"""


def _feature(lon: float, lat: float, **properties) -> dict:
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat]}, "properties": properties}


def _write(tmp_path: Path, document: object, text: str = BASE) -> Path:
    (tmp_path / "threats.geojson").write_text(document if isinstance(document, str) else json.dumps(document))
    scenario = tmp_path / "geo.toml"
    scenario.write_text(text)
    return scenario


NORTH_OF_ORIGIN = (-84.05, 39.80)  # a radar about 2.2 km north of the origin


def test_the_shipped_geojson_field_plans_as_the_inline_one():
    inline = load_scenario(SCENARIOS / "radar_field_global.toml")
    from_file = load_scenario(SCENARIOS / "radar_field_geojson.toml")
    features = json.loads((SCENARIOS / "radar_field.geojson").read_text())["features"]
    assert len(from_file.threats) == len(features) == len(inline.threats) == 8
    for t, f, ref in zip(from_file.threats, features, inline.threats):
        lon, lat = f["geometry"]["coordinates"]
        assert math.dist((t.east, t.north), _to_local(lat, lon)) < POSITION_TOLERANCE  # the file's own reading
        assert math.dist((t.east, t.north), (ref.east, ref.north)) < 1e-6  # the inline field (written from it)
        assert (type(t), t.power, t.up) == (type(ref), ref.power, ref.up)
    assert np.allclose(from_file.vehicles[0].start, inline.vehicles[0].start, rtol=0.0, atol=1e-6)
    assert np.allclose(from_file.vehicles[0].goal, inline.vehicles[0].goal, rtol=0.0, atol=1e-6)
    a, b = plan_scenario(inline)[0].plan, plan_scenario(from_file)[0].plan
    # positions 1e-9 m apart: the same grid search, the same refinement, paths within a micrometre
    assert a.method == b.method == "global" and a.path.shape == b.path.shape
    assert np.abs(a.path - b.path).max() < 1e-6
    assert b.cost == pytest.approx(a.cost, rel=1e-9)


def test_properties_are_the_threat_keys(tmp_path):
    detection = {"snr_db": 13.0, "range_ref": 20000.0, "scan_period": 10.0}
    doc = {"type": "FeatureCollection", "features": [
        _feature(*NORTH_OF_ORIGIN, kind="radar", power=2.5, up=300.0, detection=detection),
        {"type": "Feature", "id": 7, "geometry": {"type": "Point", "coordinates": [-84.06, 39.77]},
         "properties": {"kind": "passive"}}]}
    s = load_scenario(_write(tmp_path, doc))
    radar, passive = s.threats
    assert (type(radar).__name__, radar.power, radar.up) == ("Radar", 2.5, 300.0)
    assert math.dist((radar.east, radar.north), _to_local(39.80, -84.05)) < POSITION_TOLERANCE
    assert (type(passive).__name__, passive.power, passive.up) == ("PassiveSensor", 1.0, 0.0)
    assert math.dist((passive.east, passive.north), _to_local(39.77, -84.06)) < POSITION_TOLERANCE
    assert s.detectors[0] is not None and s.detectors[1] is None


def test_start_and_goal_in_latitude_and_longitude(tmp_path):
    text = (BASE.replace("start = { east = -10000.0, north = 0.0 }", "start = { lat = 39.77, lon = -84.17 }")
            .replace("goal = { east = 10000.0, north = 0.0 }", "goal = { lon = -83.93, lat = 39.79 }"))
    s = load_scenario(_write(tmp_path, {"type": "FeatureCollection", "features": [_feature(*NORTH_OF_ORIGIN,
                                                                                           kind="radar")]}, text))
    assert math.dist(s.vehicles[0].start, _to_local(39.77, -84.17)) < POSITION_TOLERANCE
    assert math.dist(s.vehicles[0].goal, _to_local(39.79, -83.93)) < POSITION_TOLERANCE


GOOD = _feature(*NORTH_OF_ORIGIN, kind="radar")
BAD_FILES = [
    pytest.param({"type": "Feature", "geometry": GOOD["geometry"]}, "type", "FeatureCollection", id="not-a-collection"),
    pytest.param([GOOD], "type", "FeatureCollection", id="a-bare-list"),
    pytest.param({"type": "FeatureCollection", "features": []}, "features", "at least one", id="no-feature"),
    pytest.param({"type": "FeatureCollection", "features": [GOOD, {"type": "Feature", "geometry": {
        "type": "LineString", "coordinates": [[-84.0, 39.7], [-84.1, 39.8]]}, "properties": {"kind": "radar"}}]},
        "features[1].geometry", "'LineString'", id="a-line"),
    pytest.param({"type": "FeatureCollection", "features": [GOOD, GOOD, {"type": "Feature", "geometry": {
        "type": "Point", "coordinates": [-84.05, 39.8, 120.0]}, "properties": {"kind": "radar"}}]},
        "features[2].geometry.coordinates", "properties.up", id="a-height"),
    pytest.param({"type": "FeatureCollection", "features": [_feature(39.8, -84.05, kind="radar")]},
                 "features[0].geometry.coordinates", "longitude first", id="latitude-first"),
    pytest.param({"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {
        "type": "Point", "coordinates": [-84.05, True]}, "properties": {"kind": "radar"}}]},
        "features[0].geometry.coordinates", "two finite numbers", id="a-boolean"),
    pytest.param({"type": "FeatureCollection", "features": [GOOD, _feature(-84.0, 39.8, kind="radar", power=0)]},
                 "features[1].properties.power", "out of range", id="power-zero"),
    pytest.param({"type": "FeatureCollection", "features": [_feature(-84.0, 39.8, kind="radar", name="Alpha")]},
                 "features[0].properties.name", "allowed keys here", id="unknown-property"),
    pytest.param({"type": "FeatureCollection", "features": [_feature(-84.0, 39.8, power=2.0)]},
                 "features[0].properties.kind", "missing", id="no-kind"),
    pytest.param({"type": "FeatureCollection", "features": [_feature(-84.0, 39.8, kind="laser")]},
                 "features[0].properties.kind", "'radar', 'passive'", id="unknown-kind"),
    pytest.param({"type": "FeatureCollection", "features": [_feature(-84.0, 39.8, kind="radar", east=5.0)]},
                 "features[0].properties.east", "geometry", id="east-in-properties"),
    pytest.param({"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": GOOD["geometry"],
                                                             "properties": None}]},
                 "features[0].properties.kind", "missing", id="null-properties"),
    pytest.param({"type": "FeatureCollection", "features": [_feature(-80.0, 39.8, kind="radar")]},
                 "threats", "km", id="beyond-the-plane"),
    pytest.param('{"type": "FeatureCollection", "features": [', "threats.file", "not JSON", id="not-json"),
    pytest.param('{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {"type": "Point", '
                 '"coordinates": [NaN, 39.8]}, "properties": {"kind": "radar"}}]}', "threats.file", "NaN",
                 id="nan"),
    # an integer too large for a float was an OverflowError out of math.isfinite (a traceback, exit 1)
    pytest.param('{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {"type": "Point", '
                 '"coordinates": [1' + '0' * 320 + ', 39.8]}, "properties": {"kind": "radar"}}]}',
                 "features[0].geometry.coordinates", "two finite numbers", id="huge-integer"),
    # nesting deeper than the parser's recursion was a RecursionError out of json.loads
    pytest.param('{"type": "FeatureCollection", "features": ' + '[' * 100_000 + ']' * 100_000 + '}',
                 "threats.file", "too deeply", id="deep-nesting"),
]


@pytest.mark.parametrize(("document", "field", "words"), BAD_FILES)
def test_a_bad_threat_file_names_the_file_the_feature_and_what_is_allowed(tmp_path, document, field, words):
    path = _write(tmp_path, document)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field is not None and info.value.field.startswith(field), str(info.value)
    assert words in info.value.reason, str(info.value)
    if field.startswith(("features", "type")):  # the GeoJSON file is the source, with the scenario reading it
        assert info.value.source == f"{tmp_path / 'threats.geojson'} (threats.file of {path})"


def test_a_later_check_names_the_threat_of_a_feature(tmp_path):
    detection = {"snr_db": 13.0, "range_ref": 20000.0, "scan_period": 10.0}
    doc = {"type": "FeatureCollection", "features": [GOOD, _feature(-84.0, 39.8, kind="passive", detection=detection)]}
    with pytest.raises(ScenarioError, match=r"threats\[1\]\.detection: a 'passive' threat has no detector"):
        load_scenario(_write(tmp_path, doc))


def test_a_missing_threat_file_and_a_bad_table(tmp_path):
    with pytest.raises(ScenarioError, match=r"threats\.file: no such threat file .*threats\.geojson"):
        parse_scenario(BASE, "geo.toml", tmp_path / "geo.toml")
    with pytest.raises(ScenarioError, match=r"threats\.path: unknown key 'path'; allowed keys here: file"):
        parse_scenario(BASE.replace("{ file =", "{ path ="), "geo.toml")
    with pytest.raises(ScenarioError, match=r"threats: expected \[\[threats\]\] tables .* or a threat file"):
        parse_scenario(BASE.replace('{ file = "threats.geojson" }', "3"), "geo.toml")


LAT_LON_ERRORS = [
    pytest.param("start = { lat = 39.77 }", "vehicles[0].start.lon", "missing required key", id="lat-alone"),
    pytest.param("start = { east = -10000.0, lat = 39.77, lon = -84.17 }", "vehicles[0].start.lat",
                 "one of { east, north }", id="both-pairs"),
    pytest.param("start = { lon = -84.17, north = 0.0 }", "vehicles[0].start.lon", "one of", id="mixed"),
    pytest.param("start = { north = 0.0 }", "vehicles[0].start.east", "missing required key", id="north-alone"),
    pytest.param("start = {}", "vehicles[0].start.east", "lat and lon", id="empty"),
    pytest.param("start = { lat = 95.0, lon = -84.17 }", "vehicles[0].start.lat", "out of range", id="lat-range"),
    pytest.param("start = { lat = 30.0, lon = -84.17 }", "vehicles[0].start", "km from world.origin", id="far"),
]


@pytest.mark.parametrize(("start", "field", "words"), LAT_LON_ERRORS)
def test_a_bad_geodetic_start_names_the_field(tmp_path, start, field, words):
    doc = {"type": "FeatureCollection", "features": [GOOD]}
    path = _write(tmp_path, doc, BASE.replace("start = { east = -10000.0, north = 0.0 }", start))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert (info.value.field, words in info.value.reason) == (field, True), str(info.value)


def test_a_log_of_a_file_threat_exports_as_acmi_without_the_file(tmp_path):
    """ACMI takes the track and threats from the log and only the origin from the attached scenario, so the
    GeoJSON file need not lie beside the log."""
    from rosefly.sim.exports.export import export
    from rosefly.sim.flight import fly

    scenario = load_scenario(_write(tmp_path, {"type": "FeatureCollection", "features": [GOOD]}))
    result = fly(scenario, logs_dir=tmp_path / "logs")
    (tmp_path / "threats.geojson").unlink()
    written = export(Path(result.vehicles[0].log_path), "acmi", tmp_path / "t.acmi")
    lines = written.path.read_text().splitlines()
    assert "0,ReferenceLatitude=39.78" in lines and sum("Type=Ground" in line for line in lines) == 1
