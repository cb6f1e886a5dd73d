"""Flight pictures and batch reports: real PNG files, plotted data equal to the logged data."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import pytest

import guidance
from sim.flight_log import FlightLogWriter, read_flight_log
from sim.pictures import (PLAN_LABEL, REPORT_NAME, TRACK_LABEL, batch_report, flight_figure, flight_png,
                          scale_bar_length)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the IHDR chunk of a PNG file; fails on anything that is not a PNG."""
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    width, height = struct.unpack(">II", data[16:24])
    assert data.endswith(b"IEND\xaeB`\x82"), f"{path} is truncated"
    return width, height


@pytest.fixture(scope="module")
def real_flight(tmp_path_factory) -> Path:
    """A real closed-loop flight on JSBSim (about 135 s of flight)."""
    from sim.flight import fly
    from sim.scenario import load_scenario

    result = fly(load_scenario(Path(__file__).parents[1] / "scenarios" / "radar_asymmetric_ov10.toml"),
                 logs_dir=tmp_path_factory.mktemp("logs"))
    return Path(result.log_path)


@pytest.fixture(scope="module")
def failed_log(tmp_path_factory) -> Path:
    """A flight that raised after planning: a plan, no states."""
    radar = guidance.Radar(0.0, 0.0)
    path = tmp_path_factory.mktemp("failed") / "failed.mcap"
    with pytest.raises(RuntimeError):
        with FlightLogWriter(path, scenario_name="failed", scenario_file=None, scenario_text="",
                             metadata={}) as log:
            log.log_threats([radar])
            log.log_plan("uav1", guidance.plan((8000.0, 0.0), (6000.0, 6000.0), [radar]))
            raise RuntimeError("trim failed")
    return path


def test_flight_picture_of_a_real_flight(real_flight, tmp_path):
    log = read_flight_log(real_flight)
    states = log.vehicles["OV10"].states
    fig = flight_figure(log)
    map_axes, exposure_axes = fig.axes[:2]
    lines = {line.get_label(): line for line in map_axes.get_lines()}
    track = lines[TRACK_LABEL.format(vehicle="OV10")]
    np.testing.assert_allclose(track.get_xdata(), states["east"] / 1000.0)
    np.testing.assert_allclose(track.get_ydata(), states["north"] / 1000.0)
    # The picture shows the whole track, in km, with equal axes.
    x0, x1 = map_axes.get_xlim()
    y0, y1 = map_axes.get_ylim()
    assert x0 < states["east"].min() / 1000 and states["east"].max() / 1000 < x1
    assert y0 < states["north"].min() / 1000 and states["north"].max() / 1000 < y1
    assert map_axes.get_aspect() == 1.0 and "km" in map_axes.get_xlabel() and "km" in map_axes.get_ylabel()
    plan = lines[PLAN_LABEL.format(vehicle="OV10")]
    np.testing.assert_allclose(plan.get_xdata(), log.vehicles["OV10"].plan.path[:, 0] / 1000.0)
    assert any("km" in t.get_text() for t in _texts(map_axes))  # the scale bar

    exposure = {line.get_label(): line for line in exposure_axes.get_lines()}
    flown = exposure["OV10 flown"]
    np.testing.assert_allclose(flown.get_xdata(), states["time"])
    np.testing.assert_allclose(flown.get_ydata(), states["exposure_planar"])
    p = log.vehicles["OV10"].plan
    exact = guidance.cumulative_exposure(p.path, [t.to_threat() for t in log.threats])
    planned = exposure["OV10 planned at the flown arc length"]
    np.testing.assert_allclose(planned.get_ydata(), np.interp(states["arc_length"], p.arc_length, exact), rtol=1e-9)

    ratio = states["exposure_planar"][-1] / p.cost
    title = fig.get_suptitle()
    assert log.scenario_name in title and f"{ratio:.4f}" in title

    out = flight_png(real_flight, tmp_path / "pictures" / "flight.png")
    width, height = png_size(out)
    assert 600 <= width <= 2000 and 600 <= height <= 2000


def _texts(axes):
    from matplotlib.offsetbox import AnchoredOffsetbox

    found = []
    for artist in axes.artists:
        if isinstance(artist, AnchoredOffsetbox):
            stack = [artist]
            while stack:
                box = stack.pop()
                if hasattr(box, "get_text"):
                    found.append(box)
                stack.extend(box.get_children())
    return found


def test_picture_of_a_failed_flight(failed_log, tmp_path):
    fig = flight_figure(failed_log)
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert PLAN_LABEL.format(vehicle="uav1") in labels and TRACK_LABEL.format(vehicle="uav1") not in labels
    assert "failed" in fig.get_suptitle() and "n/a" in fig.get_suptitle()
    png_size(flight_png(failed_log, tmp_path / "failed.png"))


def test_scale_bar_length_is_a_round_fifth():
    assert scale_bar_length(20.0) == 2.0
    assert scale_bar_length(7.0) == 1.0
    assert scale_bar_length(30.0) == 5.0
    assert scale_bar_length(0.4) == pytest.approx(0.05)


def _vehicle(name: str, **values) -> dict:
    base = {"name": name, "aircraft": "OV10", "status": "arrived", "method": "closed-form",
            "guidance_law": "feedback", "planned_cost": 6.56e-13, "planned_length": 12136.7,
            "realised_planar": 6.57e-13, "realised_slant": 5.8e-13, "realised_time": 7.3e-15, "ratio": 1.00004,
            "flown_length": 12149.4, "flight_time": 135.0, "miss_distance": 0.49, "max_saturation_time": 0.1,
            "max_altitude_error": 0.04, "max_airspeed_error": 0.03}
    base.update(values)
    return base


def test_batch_report(real_flight, failed_log, tmp_path):
    root = tmp_path / "repo"
    pictures = root / "logs" / "batch"
    flight_png(real_flight, pictures / "ov10.png")
    flight_png(failed_log, pictures / "failed.png")
    summary = {
        "batch": {"scenarios": 3, "failed": 1, "wall_time": 12.5},
        "scenarios": [
            {"scenario": "radar_asymmetric_ov10", "file": "scenarios/radar_asymmetric_ov10.toml",
             "log": "logs/batch/ov10.mcap", "png": "logs/batch/ov10.png", "rrd": None, "error": None,
             "vehicles": [_vehicle("OV10"), _vehicle("wing", ratio=1.2, status="timeout", aircraft="c172|x")]},
            {"scenario": "broken", "file": "scenarios/broken.toml", "log": None, "png": None, "rrd": None,
             "error": "ScenarioError: vehicles[0].speed | must be > 0\nsecond line", "vehicles": []},
            # Only the keys a minimal batch might write.
            {"scenario": "partial", "png": str(pictures / "failed.png"), "vehicles": [{"name": "uav1"}]},
        ]}
    report = batch_report(summary, root / "logs" / "batch", root=root)
    assert report == root / "logs" / "batch" / REPORT_NAME
    text = report.read_text()

    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert images == ["ov10.png", "failed.png"]  # relative to the report
    for image in images:
        width, height = png_size(report.parent / image)
        assert width >= 600 and height >= 600
    links = re.findall(r"(?<!!)\[([^\]]+)\]\(([^)#]+)\)", text)
    assert links[:2] == [("scenario", "../../scenarios/radar_asymmetric_ov10.toml"),
                         ("flight log (MCAP)", "ov10.mcap")]

    table = [line for line in text.splitlines() if line.startswith("|")]
    header, rule, rows = table[0], table[1], table[2:]
    columns = _cells(header)
    assert len(_cells(rule)) == len(columns)
    assert len(rows) == 4  # two vehicles, the failed scenario, the partial vehicle
    assert all(len(_cells(row)) == len(columns) for row in rows)
    first = dict(zip(columns, _cells(rows[0])))
    assert first["vehicle"] == "OV10" and first["realised/planned"] == "1.0000"
    assert first["planned length (km)"] == "12.137"
    assert dict(zip(columns, _cells(rows[1])))["status"] == "timeout"
    assert "**failed**" in rows[2]
    assert set(_cells(rows[3])[2:]) == {"–"}  # missing values are dashes
    assert "3 scenarios, 1 failed, wall time 12.5 s" in text
    assert "`ScenarioError: vehicles[0].speed | must be > 0 second line`" in text  # on one line


def _cells(row: str) -> list[str]:
    return [c.strip() for c in re.split(r"(?<!\\)\|", row.strip())[1:-1]]


def test_batch_report_rejects_malformed_summaries(tmp_path):
    with pytest.raises(TypeError, match="mapping"):
        batch_report([], tmp_path)
    with pytest.raises(ValueError, match=r"summary\['scenarios'\]"):
        batch_report({"scenarios": "x"}, tmp_path)
    with pytest.raises(ValueError, match=r"\['vehicles'\]"):
        batch_report({"scenarios": [{"scenario": "a", "vehicles": [1]}]}, tmp_path)
    empty = batch_report({}, tmp_path / "empty")
    assert "0 scenarios, 0 failed" in empty.read_text()
