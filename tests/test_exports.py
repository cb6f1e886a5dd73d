"""rosefly export: every format written and read back by a real reader, the decimation within its bound.

Readers: ``json`` and QGroundControl's documented Plan keys for ``.plan``; the ``geojson`` package's
validator for GeoJSON (the ``test`` extra); ``xml.etree`` for KML; for ``QGC WPL 110`` the small
parser below, which follows the format as mavlink.io documents it (pymavlink's loader is not used:
pymavlink pulls lxml and builds its MAVLink dialects, a large dependency for reading twelve tab-separated
columns); for ACMI the header, global and object lines of Tacview's 2.2 text format. Coordinates come
back to 1e-7 deg of the projection of the decimated waypoints.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from rosefly.aircraft import turn_limits
from rosefly.aircraft.geodesy import MapProjection
from rosefly.guidance import Radar
from rosefly.guidance.exposure import path_exposure
from rosefly.sim.cli import main
from rosefly.sim.exports.decimation import HARD_CAP, decimate, flyable_radius
from rosefly.sim.exports.export import export
from rosefly.sim.missions.plan import plan_scenario
from rosefly.sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
TWO_RADARS = SCENARIOS / "two_radars_around.toml"
DEG = 1e-7
# Min-time (Dubins) plans turn at exactly the aircraft's radius: chords between vertices of such an arc
# cannot be flown at that radius, so their looks cannot be kept within the bound (reported, exit 1).
KNOWN_SHORT: set[tuple[str, str]] = set()  # the min-time plans too since the refinement is repaired when stuck


def _expected(path: Path):
    scenario = load_scenario(path)
    projection = MapProjection(scenario.origin_lat, scenario.origin_lon)
    spec, task = scenario.vehicles[0], plan_scenario(scenario)[0]
    d = decimate(task.plan.path, scenario.threats, turn_radius=turn_limits(spec.speed, spec.max_bank).min_turn_radius)
    latlon = np.array([projection.inverse(*p)[:2] for p in d.waypoints])
    return scenario, d, latlon


@pytest.fixture(scope="module")
def expected():
    return _expected(TWO_RADARS)


def test_qgc_plan_round_trip(tmp_path, expected):
    scenario, d, latlon = expected
    out = export(TWO_RADARS, "qgc", tmp_path / "a.plan")
    doc = json.loads(out.path.read_text())
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["groundStation"] == "QGroundControl"
    assert {"geoFence", "rallyPoints", "mission"} <= doc.keys()
    mission = doc["mission"]
    assert mission["version"] == 2 and {"cruiseSpeed", "firmwareType", "hoverSpeed", "vehicleType",
                                        "plannedHomePosition", "items"} <= mission.keys()
    items = mission["items"]
    assert all(i["type"] == "SimpleItem" and i["command"] == 16 and i["frame"] == 0 and len(i["params"]) == 7
               for i in items)
    assert [i["doJumpId"] for i in items] == list(range(1, len(items) + 1))
    got = np.array([mission["plannedHomePosition"][:2]] + [i["params"][4:6] for i in items])
    np.testing.assert_allclose(got, latlon, rtol=0, atol=DEG)
    assert all(i["params"][6] == scenario.vehicles[0].altitude for i in items)
    assert doc["rosefly"]["factor"] == pytest.approx(d.factor) and doc["rosefly"]["waypoints"] == d.count


def _read_wpl(text: str) -> list[list[float]]:
    """QGC WPL 110 as mavlink.io documents it: a header, then 12 tab-separated columns per item."""
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110"
    rows = []
    for n, line in enumerate(lines[1:]):
        fields = line.split("\t")
        assert len(fields) == 12, line
        assert int(fields[0]) == n
        rows.append([float(f) for f in fields])
    return rows


def test_wpl_round_trip(tmp_path, expected):
    scenario, d, latlon = expected
    rows = _read_wpl(export(TWO_RADARS, "wpl", tmp_path / "a.waypoints").path.read_text())
    assert len(rows) == d.count and rows[0][1] == 1 and all(r[1] == 0 for r in rows[1:])
    assert all(r[2] == 0 and r[3] == 16 and r[11] == 1 for r in rows)
    np.testing.assert_allclose(np.array(rows)[:, 8:10], latlon, rtol=0, atol=DEG)
    assert all(r[10] == scenario.vehicles[0].altitude for r in rows)


def test_geojson_round_trip(tmp_path, expected):
    geojson = pytest.importorskip("geojson", reason="GeoJSON validation needs the test extra: pip install -e '.[test]'")
    scenario, d, latlon = expected
    text = export(TWO_RADARS, "geojson", tmp_path / "a.geojson").path.read_text()
    assert geojson.loads(text).is_valid, geojson.loads(text).errors()
    collection = json.loads(text)  # the geojson package rounds coordinates to 6 decimals when it loads them
    kinds = [f["properties"]["kind"] for f in collection["features"]]
    assert kinds.count("route") == 1 and kinds.count("threat") == len(scenario.threats) and kinds.count("ring") == 3
    route = next(f for f in collection["features"] if f["properties"]["kind"] == "route")
    coords = np.array(route["geometry"]["coordinates"])
    np.testing.assert_allclose(coords[:, [1, 0]], latlon, rtol=0, atol=DEG)
    assert route["properties"]["factor"] == pytest.approx(d.factor)
    projection = MapProjection(scenario.origin_lat, scenario.origin_lon)
    for f in collection["features"]:
        if f["properties"]["kind"] == "threat":
            t = scenario.threats[f["properties"]["index"]]
            lon, lat, up = f["geometry"]["coordinates"]
            east, north, _, _ = projection.forward(lat, lon)
            assert (east, north, up) == pytest.approx((t.east, t.north, t.up), abs=1e-3)
            assert f["properties"]["power"] == t.power and f["properties"]["threat_kind"] == "radar"


def test_rings_of_one_radar_are_circles():
    from rosefly.sim.exports.rings import rate_rings

    radar = Radar(east=0.0, north=0.0, power=2.0)
    (ring,) = rate_rings([radar], [np.array([[-5000.0, 1000.0], [5000.0, 1000.0]])], levels=[2.0 / 2000.0**4])
    (outer,) = ring.polygons[0]
    np.testing.assert_allclose(np.hypot(outer[:, 0], outer[:, 1]), 2000.0, rtol=5e-3)


def test_kml_round_trip(tmp_path, expected):
    scenario, d, latlon = expected
    root = ET.parse(export(TWO_RADARS, "kml", tmp_path / "a.kml").path).getroot()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    line = root.find(".//k:Placemark/k:LineString", ns)
    assert line.find("k:altitudeMode", ns).text == "absolute"
    coords = np.array([[float(v) for v in c.split(",")] for c in line.find("k:coordinates", ns).text.split()])
    np.testing.assert_allclose(coords[:, [1, 0]], latlon, rtol=0, atol=DEG)
    assert len(root.findall(".//k:Point", ns)) == len(scenario.threats)
    assert root.findall(".//k:Polygon/k:outerBoundaryIs/k:LinearRing/k:coordinates", ns)


def test_acmi_from_a_flown_log(tmp_path):
    from rosefly.sim.flight import fly
    from rosefly.sim.scenario.loading import parse_scenario

    text = (SCENARIOS / "radar_asymmetric_ov10.toml").read_text()
    text = text.replace("timeout = 210.0", "timeout = 20.0\ncheck_feasibility = false")
    assert "timeout = 20.0" in text
    result = fly(parse_scenario(text, source="short"), logs_dir=tmp_path)
    lines = export(result.log_path, "acmi", tmp_path / "a.txt.acmi").path.read_text().splitlines()
    assert lines[:2] == ["FileType=text/acmi/tacview", "FileVersion=2.2"]
    globals_ = dict(line[2:].split("=", 1) for line in lines if line.startswith("0,"))
    assert {"ReferenceTime", "ReferenceLongitude", "ReferenceLatitude"} <= globals_.keys()
    ref_lon, ref_lat = float(globals_["ReferenceLongitude"]), float(globals_["ReferenceLatitude"])
    from rosefly.sim.logs.reader import read_flight_log

    log = read_flight_log(result.log_path)
    (track,) = log.vehicles.values()
    objects = [line for line in lines if not line.startswith(("#", "0,", "FileType", "FileVersion"))]
    vehicle = [line for line in objects if line.startswith("100,")]
    assert len(vehicle) == len(track.states["time"]) and "Type=Air+FixedWing" in vehicle[0]
    t = [float(x) for x in vehicle[0].split(",")[1][2:].split("|")]
    assert len(t) == 6
    assert t[0] + ref_lon == pytest.approx(track.states["longitude"][0], abs=DEG)
    assert t[1] + ref_lat == pytest.approx(track.states["latitude"][0], abs=DEG)
    assert t[5] == pytest.approx(math.degrees(track.states["heading"][0]) % 360.0)
    threats = [line for line in objects if "Type=Ground" in line]
    assert len(threats) == len(log.threats)
    frames = [float(line[1:]) for line in lines if line.startswith("#")]
    assert frames == sorted(frames) and frames[0] == 0.0


def test_cli_errors_and_exit_status(tmp_path, capsys):
    assert main(["export", str(SCENARIOS / "two_vehicles.toml"), "--format", "wpl", "-o", str(tmp_path / "x")]) == 2
    assert "--vehicle" in capsys.readouterr().err
    assert main(["export", str(TWO_RADARS), "--format", "acmi", "-o", str(tmp_path / "x")]) == 2
    assert "flight log" in capsys.readouterr().err
    assert main(["export", str(SCENARIOS / "two_vehicles.toml"), "--format", "qgc", "--vehicle", "nope",
                 "-o", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()
    assert main(["export", str(SCENARIOS / "classify_two_looks.toml"), "--format", "wpl", "-o",
                 str(tmp_path / "c.waypoints")]) == 0  # within the bound at 14 waypoints (0.84 x before the repair)
    capsys.readouterr()
    assert main(["export", str(TWO_RADARS), "--format", "qgc", "--max-waypoints", "3", "-o",
                 str(tmp_path / "b.plan")]) == 1
    assert "beyond the bound" in capsys.readouterr().err
    assert len(json.loads((tmp_path / "b.plan").read_text())["mission"]["items"]) == 2


def test_budget_validation():
    with pytest.raises(ValueError, match="500"):
        decimate(np.array([[0.0, 0.0], [1.0, 0.0]]), [], max_waypoints=HARD_CAP + 1)


# One scenario per kind of plan, for make test (about 10 s of planning): the closed form, the constrained
# and keep-in polylines, the global planner, minimax, a rendezvous and a min-time mission. Every shipped
# scenario (72 s of planning) is the acceptance sweep (make accept).
REPRESENTATIVE = ("radar_symmetric", "radar_exact_length", "radar_130_max_range", "two_radars_around",
                  "minimax_trap", "rendezvous_two_ship", "classify_two_looks")


@pytest.mark.parametrize("budget", [100, HARD_CAP])
def test_one_scenario_of_each_plan_kind_within_bound_and_cap(budget, representative_plans):
    _check_within_bound_and_cap(budget, representative_plans, KNOWN_SHORT & {("classify_two_looks", "c172")})


@pytest.mark.accept
@pytest.mark.parametrize("budget", [100, HARD_CAP])
def test_every_shipped_scenario_within_bound_and_cap(budget, shipped_plans):
    _check_within_bound_and_cap(budget, shipped_plans, KNOWN_SHORT)


def _check_within_bound_and_cap(budget, plans, known_short):
    short = set()
    for scenario, spec, plan in plans:
        radius = turn_limits(spec.speed, spec.max_bank).min_turn_radius
        d = decimate(plan.path, scenario.threats, max_waypoints=budget, turn_radius=radius)
        assert 2 <= d.count <= budget
        assert flyable_radius(d.waypoints) >= radius * (1 - 1e-9), (scenario.name, spec.name)
        assert d.indices[0] == 0 and d.indices[-1] == len(plan.path) - 1
        if not d.within_bound:
            short.add((scenario.name, spec.name))
            assert d.shortfall()
    assert short == known_short


def _plans(paths):
    out = []
    for path in paths:
        scenario = load_scenario(path)
        out.extend((scenario, spec, task.plan) for spec, task in zip(scenario.vehicles, plan_scenario(scenario)))
    return out


@pytest.fixture(scope="module")
def shipped_plans():
    return _plans(sorted(SCENARIOS.glob("*.toml")))


@pytest.fixture(scope="module")
def representative_plans():
    return _plans(SCENARIOS / f"{name}.toml" for name in REPRESENTATIVE)


def test_a_refinement_stuck_on_its_turn_limit_is_repaired(representative_plans):
    """classify_two_looks: kept flyable at every step the refinement stops at 0.84 x with 100 waypoints; refined
    without the limit and repaired it is within the bound and flyable at the c172's radius."""
    from rosefly.sim.exports.decimation import _distinct, _made_flyable, _refine

    ((scenario, spec, plan),) = [p for p in representative_plans if p[0].name == "classify_two_looks"]
    radius = turn_limits(spec.speed, spec.max_bank).min_turn_radius
    distinct = plan.path[_distinct(plan.path)]
    full = path_exposure(plan.path, scenario.threats)
    stuck = distinct[_refine(distinct, scenario.threats, radius, 100, 1.005, full)]
    assert path_exposure(stuck, scenario.threats) / full < 0.9  # the refinement's own result, far from the bound
    free = _refine(distinct, scenario.threats, 0.0, 100, 1.005, full)
    repaired = _made_flyable(distinct, free, radius, 100)
    d = decimate(plan.path, scenario.threats, turn_radius=radius)
    assert d.within_bound and flyable_radius(d.waypoints) >= radius
    assert np.array_equal(d.waypoints, distinct[repaired])
    # independently of lead_distances: each leg holds the tangent lengths R tan(a/2) of its two corners
    w = d.waypoints
    legs = np.diff(w, axis=0)
    turns = np.abs(np.angle(np.exp(1j * np.diff(np.arctan2(legs[:, 0], legs[:, 1])))))
    lead = np.concatenate(([0.0], radius * np.tan(turns / 2), [0.0]))
    assert np.all(np.hypot(legs[:, 0], legs[:, 1]) >= (lead[:-1] + lead[1:]) * (1 - 1e-9))
