"""Map layers in the flight log (``[run] map = true``): plans, threats and exposure-rate rings as
``foxglove.GeoJSON`` messages, read back from a real flight's MCAP with the mcap reader and checked with
the geojson package's validator; positions against pyproj's own aeqd transformer (never rosefly's geodesy).
"""

from __future__ import annotations

import json
from pathlib import Path

import geojson
import numpy as np
import pyproj
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.scenario import parse_scenario

# One radar at the origin, two short closed-form flights (about 60 s each): a second of CPU for both logs.
TEXT = """
name = "map_layers"

[world]
origin = { lat = 39.78, lon = -84.05 }

[[threats]]
kind = "radar"
east = 0.0
north = 0.0
up = 120.0

[[vehicles]]
name = "west"
start = { east = 3000.0, north = 0.0 }
goal = { east = 2121.32, north = 2121.32 }
altitude = 1500.0
speed = 52.0

[[vehicles]]
name = "east"
start = { east = -3000.0, north = 0.0 }
goal = { east = -2121.32, north = -2121.32 }
altitude = 1200.0
speed = 52.0

[run]
timeout = 200.0
"""
MAP_TOPICS = ("/map/plans", "/map/threats", "/map/rings")
# pyproj's aeqd against rosefly's MapProjection: within 1 mm (tests/test_geodesy.py); 1e-8 deg is 1.1 mm north
DEG_TOLERANCE = 2e-8


def _local(east: np.ndarray, north: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Longitudes and latitudes (deg) of east/north points (m), by pyproj."""
    proj = pyproj.Transformer.from_crs("+proj=aeqd +lat_0=39.78 +lon_0=-84.05 +ellps=WGS84 +units=m", "EPSG:4326",
                                       always_xy=True)
    return proj.transform(east, north)


def _fly(tmp_path: Path, text: str, name: str):
    scenario = parse_scenario(text, "map_layers.toml")
    result = fly(scenario, logs_dir=tmp_path / name)
    return scenario, result, next((tmp_path / name).glob("*.mcap"))


def _geojson_messages(path: Path) -> tuple[dict[str, str], dict[str, tuple[str, str]]]:
    """The map layers' texts by topic, and each channel's (schema name, encoding)."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding)
                   for c in summary.channels.values()}
        texts = {}
        for _, channel, record, message in reader.iter_decoded_messages(topics=list(MAP_TOPICS)):
            assert record.log_time == 0 and channel.topic not in texts
            texts[channel.topic] = message.geojson
    return texts, schemas


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("map")
    with_map = _fly(tmp_path, TEXT + "map = true\n", "with")
    without = _fly(tmp_path, TEXT, "without")
    return with_map, without


def test_the_log_holds_plans_threats_and_rings_as_foxglove_geojson(flights):
    (scenario, result, path), _ = flights
    texts, schemas = _geojson_messages(path)
    assert set(texts) == set(MAP_TOPICS)
    assert all(schemas[t] == ("foxglove.GeoJSON", "protobuf") for t in MAP_TOPICS)
    for topic, text in texts.items():
        layer = geojson.loads(text)  # the validator's objects round positions to 1e-6 deg: values from json below
        assert layer.is_valid, (topic, layer.errors())
        assert layer["type"] == "FeatureCollection"
    layers = {topic: json.loads(text) for topic, text in texts.items()}
    log = read_flight_log(path)
    plans = layers["/map/plans"]["features"]
    assert [f["properties"]["vehicle"] for f in plans] == ["west", "east"]
    for feature, spec in zip(plans, scenario.vehicles):
        path_en = log.vehicles[spec.name].plan.path  # the plan logged on /vehicles/<name>/plan
        coords = np.array(feature["geometry"]["coordinates"])
        assert feature["geometry"]["type"] == "LineString" and coords.shape == (len(path_en), 3)
        lon, lat = _local(path_en[:, 0], path_en[:, 1])
        assert np.abs(coords[:, 0] - lon).max() < DEG_TOLERANCE and np.abs(coords[:, 1] - lat).max() < DEG_TOLERANCE
        assert np.all(coords[:, 2] == spec.altitude)
    (threat,) = layers["/map/threats"]["features"]
    assert threat["geometry"]["type"] == "Point" and threat["properties"]["threat_kind"] == "radar"
    assert np.allclose(threat["geometry"]["coordinates"], [-84.05, 39.78, 120.0], rtol=0.0, atol=DEG_TOLERANCE)
    rings = layers["/map/rings"]["features"]
    levels = [f["properties"]["level"] for f in rings]
    assert [f["geometry"]["type"] for f in rings] == ["MultiPolygon"] * 3
    assert levels[1] == pytest.approx(levels[0] / 10) and levels[2] == pytest.approx(levels[0] / 100)
    # the highest level is the highest rate on the plans' vertices, computed here from the radar's r^-4
    peak = max(float(np.max(1.0 / np.sum(log.vehicles[v.name].plan.path ** 2, axis=1) ** 2)) for v in scenario.vehicles)
    assert levels[0] == pytest.approx(peak, rel=1e-12)


def test_the_ring_encloses_the_radar_at_its_level(flights):
    """The outer ring of the highest level around the radar: its points lie at the range where 1/r^4 = level."""
    (_, _, path), _ = flights
    texts, _ = _geojson_messages(path)
    ring = json.loads(texts["/map/rings"])["features"][0]
    (polygon,) = ring["geometry"]["coordinates"]
    outer = np.array(polygon[0])
    proj = pyproj.Transformer.from_crs("EPSG:4326", "+proj=aeqd +lat_0=39.78 +lon_0=-84.05 +ellps=WGS84 +units=m",
                                       always_xy=True)
    east, north = proj.transform(outer[:, 0], outer[:, 1])
    radius = ring["properties"]["level"] ** -0.25
    # contoured on a 401-point grid over the box of plans and threats (about 40 m a cell): within a cell
    assert np.abs(np.hypot(east, north) - radius).max() < 40.0


def test_without_map_the_log_has_no_layer_and_the_same_flight(flights):
    (_, result, path), (_, result_plain, plain) = flights
    texts, schemas = _geojson_messages(plain)
    assert texts == {} and not any(name == "foxglove.GeoJSON" for name, _ in schemas.values())
    a, b = read_flight_log(path), read_flight_log(plain)
    for name in ("west", "east"):
        for field in ("east", "north", "exposure_planar"):
            assert np.array_equal(a.vehicles[name].states[field], b.vehicles[name].states[field])
    assert [r.status for r in result.vehicles] == [r.status for r in result_plain.vehicles] == ["arrived"] * 2


def test_a_map_layer_topic_is_one_of_three_and_written_once(tmp_path):
    from rosefly.sim.logs.schema import FlightLogError
    from rosefly.sim.logs.writer import FlightLogWriter

    with FlightLogWriter(tmp_path / "x.mcap", scenario_name="x", scenario_file=None, scenario_text="",
                         metadata={}) as log:
        with pytest.raises(FlightLogError, match=r"'/map/roads' is not one of /map/plans, /map/threats, /map/rings"):
            log.log_geojson("/map/roads", "{}")
        log.log_geojson("/map/threats", '{"type": "FeatureCollection", "features": []}')
        with pytest.raises(FlightLogError, match=r"the map layer /map/threats was already logged"):
            log.log_geojson("/map/threats", "{}")
    texts, _ = _geojson_messages(tmp_path / "x.mcap")
    assert texts == {"/map/threats": '{"type": "FeatureCollection", "features": []}'}
