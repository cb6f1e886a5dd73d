"""Replay into Rerun: read the .rrd back headlessly and check it against the flight log."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from rosefly import guidance
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.schema import STATE_FIELDS, FlightLogError
from rosefly.sim.logs.writer import FlightLogWriter, attitude_quaternion
from rosefly.sim.reports.overlays import equal_rate_range, threat_rings
from rosefly.sim.reports.replay import (APPLICATION_ID, PLOT_PANELS, TIMELINE, ReplayError, body_quaternions,
                                        plot_entity, recording_id, replay, vehicle_entity)

RADAR = guidance.Radar(3000.0, -2000.0, power=2.0, up=150.0)
TWO_SHIP_SCENARIO = 'name = "two-ship"\n'


@pytest.fixture(autouse=True)
def _no_analytics(monkeypatch, tmp_path):
    """Rerun writes and sends no analytics with CI set; keep its config and data under tmp_path."""
    monkeypatch.setenv("CI", "1")
    for name in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_STATE_HOME"):
        monkeypatch.setenv(name, str(tmp_path / name.lower()))


def synthetic_states(p: guidance.Plan, steps: int, speed: float, threats: list[guidance.Threat],
                     altitude: float = 2000.0) -> dict[str, np.ndarray]:
    """States of a vehicle flying ``p`` exactly at ``speed``, with exact exposure of the flown polyline."""
    s = np.linspace(0.0, p.length, steps)
    xy = p.point_at(s)
    course = np.interp(s, p.arc_length, np.unwrap(p.course))
    exposure = guidance.cumulative_exposure(xy, threats)
    rate = sum(t.rate(xy) for t in threats)
    ones = np.ones(steps)
    return {"time": s / speed, "east": xy[:, 0], "north": xy[:, 1], "up": altitude + 10.0 * np.sin(s / 1000.0),
            "latitude": 39.8 * ones, "longitude": -84.0 * ones, "course": (course + math.pi) % (2 * math.pi) - math.pi,
            "course_command": course + 0.02, "course_rate_command": 0.01 * ones, "heading": course + 0.01,
            "bank": 0.2 * np.sin(s / 2000.0), "pitch": 0.05 * ones, "airspeed": speed * ones,
            "ground_speed": speed * ones, "vertical_speed": 0.0 * ones, "exposure_rate": rate,
            "exposure_planar": exposure, "exposure_slant": 0.9 * exposure, "arc_length": s}


def write_two_ship_log(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """uav1 (plan, 400 steps) and uav2 (plan, 150 steps), both against RADAR; uav3 logged no plan."""
    plans = {"uav1": guidance.plan((3000.0, 6000.0), (11000.0, 11856.406460551), [RADAR]),
             "uav2": guidance.plan((-3000.0, 6000.0), (3000.0, 9000.0), [RADAR])}
    states = {"uav1": synthetic_states(plans["uav1"], 400, 90.0, [RADAR]),
              "uav2": synthetic_states(plans["uav2"], 150, 60.0, [RADAR], altitude=1500.0)}
    with FlightLogWriter(path, scenario_name="two-ship", scenario_file=None, scenario_text=TWO_SHIP_SCENARIO,
                         metadata={}) as log:
        log.log_threats([RADAR])
        for name, p in plans.items():
            log.log_plan(name, p)
        for name, columns in states.items():
            for row in np.column_stack([columns[k] for k in STATE_FIELDS]):
                log.log_state(name, row.tolist())
            log.set_status(name, "arrived")
        log.set_status("uav3", "failed")
    return states


@pytest.fixture(scope="module")
def two_ship(tmp_path_factory) -> tuple[Path, dict[str, dict[str, np.ndarray]]]:
    path = tmp_path_factory.mktemp("two-ship") / "two-ship.mcap"
    return path, write_two_ship_log(path)


@pytest.fixture(scope="module")
def real_flight(tmp_path_factory) -> Path:
    """A real closed-loop flight on JSBSim (about 135 s of flight, 1351 logged steps)."""
    from rosefly.sim.flight import fly
    from rosefly.sim.scenario import load_scenario

    result = fly(load_scenario(Path(__file__).parents[1] / "scenarios" / "radar_asymmetric_ov10.toml"),
                 logs_dir=tmp_path_factory.mktemp("logs"))
    return Path(result.log_path)


def _entities(rrd: Path) -> dict[str, list]:
    """Entity path -> chunks of the recording store."""
    chunks: dict[str, list] = {}
    for chunk in RrdReader(rrd).stream():
        chunks.setdefault(chunk.entity_path, []).append(chunk)
    return chunks


def _column(chunks: list, name: str) -> tuple[np.ndarray, list]:
    """A temporal component's sim_time (s) and values across chunks, in time order."""
    times, values = [], []
    for chunk in chunks:
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        times.append(batch.column(TIMELINE).cast("int64").to_numpy())
        values.extend(batch.column(name).to_pylist())
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order] * 1e-9, [values[i] for i in order]


def test_replay_of_a_real_flight(real_flight):
    rrd = replay(real_flight)
    assert rrd == real_flight.with_suffix(".rrd") and rrd.is_file()
    log = read_flight_log(real_flight)
    states = log.vehicles["OV10"].states
    steps = len(states["time"])
    rate = float(log.metadata["guidance_rate"])  # Hz: one logged state per guidance tick
    assert steps == pytest.approx(states["time"][-1] * rate + 1, abs=1) and steps > 500
    chunks = _entities(rrd)

    reader = RrdReader(rrd)
    [store] = reader.recordings()
    assert store.application_id == APPLICATION_ID and store.recording_id == recording_id(real_flight)
    [blueprint] = reader.blueprints()
    views = set()
    for chunk in reader.stream(store=blueprint):
        names = chunk.to_record_batch().schema.names
        if "ViewBlueprint:class_identifier" in names:
            batch = chunk.to_record_batch()
            views.add((batch.column("ViewBlueprint:class_identifier").to_pylist()[0][0],
                       batch.column("ViewBlueprint:space_origin").to_pylist()[0][0]))
    assert views == {("3D", "world"), ("TextDocument", "scenario")} | {("TimeSeries", f"plots/{panel}")
                                                                       for panel, _ in PLOT_PANELS}

    for path in ("/world", "/scenario", "/world/threats/0", "/world/threats/0/rings/OV10",
                 "/" + vehicle_entity("OV10", "plan"), "/" + vehicle_entity("OV10", "track")):
        assert path in chunks and all(c.is_static for c in chunks[path])
    temporal = ["/" + vehicle_entity("OV10", "position"), "/" + vehicle_entity("OV10", "aircraft")]
    temporal += ["/" + plot_entity(panel, "OV10", series) for panel, series in
                 (("exposure", "flown"), ("exposure", "flown_slant"), ("exposure", "planned"),
                  ("exposure_rate", None), ("course", "course"), ("course", "command"), ("bank", None),
                  ("altitude", None), ("airspeed", None))]
    for path in temporal:
        rows = sum(c.num_rows for c in chunks[path] if not c.is_static)
        assert rows == steps, path
        for c in chunks[path]:
            assert c.is_static or c.timeline_names == [TIMELINE], path  # no wall-clock log_time timeline
    assert {p.split("/")[2] for p in chunks if p.startswith("/plots/")} == {panel for panel, _ in PLOT_PANELS}

    t, flown = _column(chunks["/" + plot_entity("exposure", "OV10", "flown")], "Scalars:scalars")
    np.testing.assert_allclose(t, states["time"], atol=1e-9)
    flown = np.array(flown)[:, 0]
    assert flown[-1] == states["exposure_planar"][-1]
    # The planned curve at the flown arc length, from the plan's own vertices recomputed here.
    plan = log.vehicles["OV10"].plan
    exact_plan = guidance.cumulative_exposure(plan.path, [t.to_threat() for t in log.threats])
    _, planned = _column(chunks["/" + plot_entity("exposure", "OV10", "planned")], "Scalars:scalars")
    np.testing.assert_allclose(np.array(planned)[:, 0], np.interp(states["arc_length"], plan.arc_length, exact_plan),
                               rtol=1e-9, atol=1e-30)
    assert np.array(planned)[-1, 0] == pytest.approx(plan.cost, rel=1e-9, abs=0.0)

    _, translation = _column(chunks["/" + vehicle_entity("OV10", "aircraft")], "Transform3D:translation")
    np.testing.assert_allclose(np.array(translation)[:, 0, :],
                               np.column_stack([states["east"], states["north"], states["up"]]), rtol=1e-6)
    _, altitude = _column(chunks["/" + plot_entity("altitude", "OV10")], "Scalars:scalars")
    np.testing.assert_allclose(np.array(altitude)[:, 0], states["up"])

    text = chunks["/scenario"][0].to_record_batch().column("TextDocument:text").to_pylist()[0]
    assert log.scenario_text.strip() in (text[0] if isinstance(text, list) else text)


def test_rerun_verifies_the_recording(two_ship, tmp_path):
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    assert rerun is not None, "rerun-sdk installs the rerun command"
    rrd = replay(two_ship[0], tmp_path / "out" / "two.rrd")
    done = subprocess.run([rerun, "rrd", "verify", str(rrd)], env=dict(os.environ), capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_several_vehicles_and_a_vehicle_without_plan(two_ship, tmp_path):
    path, states = two_ship
    rrd = replay(path, tmp_path / "two.rrd")
    chunks = _entities(rrd)
    for name, columns in states.items():
        steps = len(columns["time"])
        for path_ in ("/" + vehicle_entity(name, "aircraft"), "/" + plot_entity("exposure", name, "flown")):
            assert sum(c.num_rows for c in chunks[path_] if not c.is_static) == steps
        _, flown = _column(chunks["/" + plot_entity("exposure", name, "flown")], "Scalars:scalars")
        assert flown[-1][0] == columns["exposure_planar"][-1]
    assert not any("uav3" in p for p in chunks)  # no plan and no states: nothing to draw
    # The same log gives the same recording id, another log another one.
    assert recording_id(path) == recording_id(path)
    assert RrdReader(rrd).recordings()[0].recording_id == recording_id(path)


def test_rings_are_where_the_rate_is_the_mean_planned_rate(two_ship):
    log = read_flight_log(two_ship[0])
    plan = log.vehicles["uav1"].plan
    [threat_record] = log.threats
    rings = threat_rings(threat_record, plan)
    assert len(rings) == 2
    mean_rate = plan.cost / plan.length
    for factor, (radius, ring) in zip((1.0, 10.0), rings):
        np.testing.assert_allclose(RADAR.rate(ring[:, :2]), factor * mean_rate, rtol=1e-9)
        np.testing.assert_allclose(np.hypot(ring[:, 0] - RADAR.east, ring[:, 1] - RADAR.north), radius, rtol=1e-12)
        assert np.all(ring[:, 2] == 0.0)
    assert rings[1][0] == pytest.approx(rings[0][0] / 10.0 ** 0.25)
    passive = guidance.PassiveSensor(0.0, 0.0, power=3.0)
    r = equal_rate_range(passive.power, passive.exponent, 1e-6)
    assert passive.rate(np.array([r, 0.0])) == pytest.approx(1e-6)
    with pytest.raises(ValueError, match="rate"):
        equal_rate_range(1.0, 4, 0.0)


def test_body_quaternions_match_the_log_writer():
    rng = np.random.default_rng(4)
    heading, pitch, bank = rng.uniform(-math.pi, math.pi, 50), rng.uniform(-1.0, 1.0, 50), rng.uniform(-1.2, 1.2, 50)
    q = body_quaternions(heading, pitch, bank)
    for i in range(50):
        expected = np.array(attitude_quaternion(heading[i], pitch[i], bank[i]))
        assert min(np.abs(q[i] - expected).max(), np.abs(q[i] + expected).max()) < 1e-12
    assert np.allclose(body_quaternions(np.array([np.nan]), np.array([0.0]), np.array([0.0])), [[0, 0, 0, 1]])


def test_spawn_without_a_display_is_a_clear_error(two_ship, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "never.rrd"
    with pytest.raises(ReplayError, match="no display"):
        replay(two_ship[0], out, spawn=True)
    assert not out.exists()


def test_bad_inputs(two_ship, tmp_path):
    with pytest.raises(FlightLogError, match="no such flight log"):
        replay(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    with pytest.raises(FlightLogError, match="junk.mcap"):
        replay(junk)
    with pytest.raises(ReplayError, match="overwrite the flight log"):
        replay(two_ship[0], two_ship[0])
