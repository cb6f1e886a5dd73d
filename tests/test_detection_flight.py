"""The detection meter in a real JSBSim flight, recomputed from its own MCAP log with the guidance
functions: the RCS toward the radar from the logged attitude, the Pd of every scan, the cumulative
probability of detection and the signature-weighted exposure."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.guidance.detection import Detector
from rosefly.guidance.signature import EllipsoidRCS, line_of_sight_body
from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
DETECTION = SCENARIOS / "radar_detection.toml"


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    scenario = load_scenario(DETECTION)
    result = fly(scenario, logs_dir=tmp_path_factory.mktemp("detection"))
    return scenario, result, read_flight_log(result.log_path).vehicles["c172"].states


def test_the_file_gives_the_radar_a_detector_and_the_aircraft_a_signature():
    scenario = load_scenario(DETECTION)
    (detector,) = scenario.detectors
    assert isinstance(detector, Detector) and detector.scan_period == 10.0
    assert detector.reference_snr_db == -5.0 and detector.range_ref == 15000.0
    assert isinstance(scenario.vehicles[0].signature, EllipsoidRCS)


def test_the_logged_rcs_is_the_ellipsoid_seen_from_the_radar_at_the_logged_attitude(flown):
    scenario, _, st = flown
    radar = scenario.threats[0]
    here = np.column_stack([st["east"], st["north"], st["up"]])
    los = line_of_sight_body(here, [radar.east, radar.north, radar.up], st["heading"], st["pitch"], st["bank"])
    a, b, c = 4.0, 5.0, 0.8
    expected = math.pi * a**2 * b**2 * c**2 / (a**2 * los[:, 0]**2 + b**2 * los[:, 1]**2 + c**2 * los[:, 2]**2)**2
    # the same formula in another order of operations: rounding of a few products (1e-15 relative)
    np.testing.assert_allclose(st["rcs_0"], expected, rtol=1e-12, atol=0.0)
    # seen from a radar on the ground, the aircraft shows mostly its side: the RCS lies between the
    # ellipsoid's side-on (pi a^2 c^2 / b^2 = 1.29 m^2) and its belly (pi a^2 b^2 / c^2) values
    assert np.all(st["rcs_0"] >= math.pi * a**2 * c**2 / b**2 * (1 - 1e-12))


def test_scans_and_the_cumulative_probability_agree_with_the_detector_on_the_log(flown):
    scenario, result, st = flown
    detector, radar, signature = scenario.detectors[0], scenario.threats[0], scenario.vehicles[0].signature
    at_scan = np.isfinite(st["pd_0"])
    scan_times = st["time"][at_scan]
    # a scan every 10 s from t = 0 on guidance ticks, and none between
    np.testing.assert_array_equal(scan_times, 10.0 * np.arange(len(scan_times)))
    assert len(scan_times) == math.floor(st["time"][-1] / 10.0) + 1
    times, pd = detector.scans(st, radar, signature)
    np.testing.assert_array_equal(times, scan_times)
    # the detector interpolates the track at its scan times (they are ticks) with unwrapped angles:
    # the attitude moved by whole turns changes the sines in their last bits
    np.testing.assert_allclose(st["pd_0"][at_scan], pd, rtol=1e-12, atol=1e-15)
    by_hand = 1.0 - np.prod(1.0 - pd)
    (v,) = result.vehicles
    assert v.extra["detection_probability"] == pytest.approx(by_hand, rel=1e-12, abs=0.0)
    assert v.extra["detection_probability"] == pytest.approx(detector.cumulative(st, radar, signature), rel=1e-12)
    assert st["detection_probability"][-1] == v.extra["detection_probability"]
    assert np.all(np.diff(st["detection_probability"]) >= 0.0)  # a cumulative probability never falls
    assert 0.05 < v.extra["detection_probability"] < 0.95  # the example is neither sure nor hopeless


def test_the_signature_exposure_is_the_trapezoid_of_the_weighted_rate_along_the_3d_track(flown):
    scenario, result, st = flown
    radar = scenario.threats[0]
    here = np.column_stack([st["east"], st["north"], st["up"]])
    r = np.linalg.norm(here - [radar.east, radar.north, radar.up], axis=1)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(here, axis=0), axis=1))])
    expected = np.trapezoid(st["rcs_0"] * radar.power / r**4, s)
    (v,) = result.vehicles
    # one sum in another order (cumulative vs NumPy's trapezoid): rounding, 1e-12 relative
    assert v.extra["signature_exposure"] == pytest.approx(expected, rel=1e-12, abs=0.0)
    # a 1 m^2 point target's slant exposure times a cross-section of about 2 m^2
    assert 1.2 < v.extra["signature_exposure"] / v.realised_slant < 4.0


def test_a_scenario_without_detection_or_signature_logs_as_before(tmp_path):
    text = DETECTION.read_text(encoding="utf-8")
    plain = "\n".join(line for line in text.splitlines() if not line.startswith(("detection", "signature")))
    scenario = parse_scenario(plain, source="plain (test)")
    assert scenario.detectors == () and scenario.vehicles[0].signature is None
    result = fly(scenario, logs_dir=tmp_path, log=False)
    assert "detection_probability" not in result.vehicles[0].extra


@pytest.mark.parametrize("old, new, field, words", [
    ("scan_period = 10.0", "scan_period = 0.3", "threats[0].detection.scan_period",
     ["not a whole number of guidance periods (0.2 s", "e.g. 0.2 s"]),
    ("pfa = 1e-6", "pfa = 1.0", "threats[0].detection.pfa", ["out of range"]),
    ('model = "swerling1"', 'model = "swerling5"', "threats[0].detection.model", ["swerling0"]),
    ('kind = "ellipsoid"', 'kind = "sphere"', "vehicles[0].signature.area", ["kind 'sphere' needs area"]),
    ("semi_axes = [4.0, 5.0, 0.8]", "semi_axes = [4.0, 5.0]", "vehicles[0].signature.semi_axes",
     ["three semi-axes [a, b, c] in m", "got array [4.0, 5.0]"]),
    ('kind = "ellipsoid", semi_axes = [4.0, 5.0, 0.8]', 'kind = "table", file = "missing.csv"',
     "vehicles[0].signature.file", ["no such RCS table"]),
    ('kind = "radar"', 'kind = "passive"', "threats[0].detection", ["detection on kind 'radar' only"]),
])
def test_bad_detection_and_signature_fields_are_named(old, new, field, words):
    text = DETECTION.read_text(encoding="utf-8")
    assert old in text
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text.replace(old, new, 1), source="det.toml")
    assert info.value.field == field, info.value
    for word in words:
        assert word in info.value.reason, info.value


def test_a_table_signature_is_read_relative_to_the_scenario_file(tmp_path):
    from rosefly.guidance.signature import TabulatedRCS, example_table

    table_text = (Path(__file__).resolve().parent.parent / "guidance" / "data" / "c172_like_rcs.csv").read_text()
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "rcs.csv").write_text(table_text)
    text = DETECTION.read_text(encoding="utf-8").replace('kind = "ellipsoid", semi_axes = [4.0, 5.0, 0.8]',
                                                         'kind = "table", file = "tables/rcs.csv"')
    path = tmp_path / "det.toml"
    path.write_text(text)
    signature = load_scenario(path).vehicles[0].signature
    assert isinstance(signature, TabulatedRCS)
    los = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_array_equal(signature.rcs(los), example_table().rcs(los))  # the same table, read again
    (tmp_path / "tables" / "rcs.csv").write_text("azimuth_deg,elevation_deg,rcs_m2\n0,0,abc\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == "vehicles[0].signature.file" and "rcs.csv" in info.value.reason
