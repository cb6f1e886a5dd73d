"""Flight pictures, batch reports and the dissertation figures: real PNG files, plotted data equal to
the logged data and to independent numerics."""

from __future__ import annotations

import math
import os
import re
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from rosefly import guidance
from rosefly.guidance import single_threat
from rosefly.sim.reports.figures import (FIGURES, RANGE_RATIOS, r_max_label, radar_length, radar_paths, radar_r_max,
                         radar_versus_passive, write_figures)
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.summary import BatchInfo, RunSummary, ScenarioRecord, SummaryError, VehicleRecord, parse_summary
from rosefly.sim.logs.writer import FlightLogWriter
from rosefly.sim.reports.batch_report import REPORT_NAME, batch_report
from rosefly.sim.reports.pictures import PLAN_LABEL, TRACK_LABEL, flight_figure, flight_png, scale_bar_length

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
    from rosefly.sim.flight import fly
    from rosefly.sim.scenario import load_scenario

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


def test_drawing_a_flight_png_never_loads_rerun(real_flight, tmp_path):
    """In a fresh interpreter: the PNG of a real flight drawn, then ``sys.modules`` looked at."""
    out = tmp_path / "flight.png"
    code = ("import sys\nfrom pathlib import Path\nfrom rosefly.sim.reports.pictures import flight_png\n"
            f"flight_png(Path({str(real_flight)!r}), Path({str(out)!r}))\n"
            "print(sorted(m for m in ('rerun', 'matplotlib', 'jsbsim') if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True,
                          env={**os.environ, "CI": "1", "OPENBLAS_NUM_THREADS": "1"})
    assert done.stdout.splitlines() == ["['matplotlib']"]  # matplotlib drew it; neither Rerun nor JSBSim came along
    assert png_size(out) == (800, 1000)


def test_scale_bar_length_is_a_round_fifth():
    assert scale_bar_length(20.0) == 2.0
    assert scale_bar_length(7.0) == 1.0
    assert scale_bar_length(30.0) == 5.0
    assert scale_bar_length(0.4) == pytest.approx(0.05)


def _vehicle(name: str, **values) -> VehicleRecord:
    base = {"name": name, "aircraft": "OV10", "status": "arrived", "method": "closed-form",
            "guidance_law": "feedback", "planned_cost": 6.56e-13, "planned_length": 12136.7,
            "realised_planar": 6.57e-13, "realised_slant": 5.8e-13, "realised_time": 7.3e-15, "ratio": 1.00004,
            "flown_length": 12149.4, "flight_time": 135.0, "miss_distance": 0.49, "max_saturation_time": 0.1,
            "max_altitude_error": 0.04, "max_airspeed_error": 0.03}
    base.update(values)
    return VehicleRecord(**base)


def test_batch_report(real_flight, failed_log, tmp_path):
    root = tmp_path / "repo"
    pictures = root / "logs" / "batch"
    flight_png(real_flight, pictures / "ov10.png")
    flight_png(failed_log, pictures / "failed.png")
    summary = RunSummary(batch=BatchInfo(scenarios=3, failed=1, wall_time=12.5, jobs=2), scenarios=(
        ScenarioRecord(scenario="radar_asymmetric_ov10", file="scenarios/radar_asymmetric_ov10.toml",
                       log="logs/batch/ov10.mcap", png="logs/batch/ov10.png",
                       vehicles=(_vehicle("OV10"), _vehicle("wing", ratio=1.2, status="timeout", aircraft="c172|x"))),
        ScenarioRecord(scenario="broken", file="scenarios/broken.toml",
                       error="ScenarioError: vehicles[0].speed | must be > 0\nsecond line"),
        # A record that holds little: only the vehicle's name, no log.
        ScenarioRecord(scenario="partial", file=str(root / "partial.toml"), png=str(pictures / "failed.png"),
                       vehicles=(VehicleRecord(name="uav1"),)),
    ))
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


def test_batch_report_of_a_summary_read_back_and_of_none(real_flight, tmp_path):
    # A summary.json written by hand (as a batch writes it), read back: the report shows what it holds.
    vehicle = _vehicle("OV10").to_dict()
    entry = {"scenario": "ov10", "file": "ov10.toml", "log": str(real_flight), "png": None, "rrd": None,
             "error": None, "vehicles": [vehicle]}
    text = batch_report(parse_summary({"scenarios": [entry]}), tmp_path / "read").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| [ov10]"))
    assert _cells(row)[1:4] == ["OV10", "OV10", "arrived"] and "1 scenario, 0 failed." in text
    with pytest.raises(TypeError, match="RunSummary"):
        batch_report({"scenarios": []}, tmp_path)
    empty = batch_report(RunSummary(scenarios=()), tmp_path / "empty")
    assert "0 scenarios, 0 failed" in empty.read_text()


@pytest.mark.parametrize(("data", "field"), [
    ([], "scenarios"),
    ({"scenarios": "x"}, "scenarios"),
    ({"scenarios": [{"scenario": "a", "vehicles": []}]}, "scenarios[0].file"),
    ({"scenarios": [{"file": "a.toml", "vehicles": [1]}]}, "scenarios[0].vehicles[0].name"),
    ({"scenarios": [{"file": "a.toml", "vehicles": [{"name": "v", "status": "arrived"}]}]},
     "scenarios[0].vehicles[0].aircraft"),
    ({"scenarios": [{"file": "a.toml", "vehicles": [{**_vehicle("v").to_dict(), "flight_time": "135 s"}]}]},
     "scenarios[0].vehicles[0].flight_time"),
    ({"scenarios": [{"file": "a.toml", "vehicles": [_vehicle("v").to_dict()] * 2}]}, "scenarios[0].vehicles[1].name"),
    ({"batch": {"scenarios": 1.5}, "scenarios": []}, "batch.scenarios"),
])
def test_malformed_summaries_are_rejected_naming_the_field(data, field):
    with pytest.raises(SummaryError) as caught:
        parse_summary(data, "summary.json")
    assert caught.value.source == "summary.json" and caught.value.field == field
    assert str(caught.value).startswith(f"summary.json: {field}: ")


# --- figures of the dissertation ---------------------------------------------------------------

def _lines(draw) -> tuple[Figure, dict[str, object]]:
    """Draw a registered figure function into a fresh Figure; its lines by label."""
    fig = Figure()
    draw(fig)
    return fig, {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}


def test_write_figures(tmp_path):
    # every figure at the default dpi: tests/test_cli.py's test_figures_are_written_with_content
    # (rosefly figures, exact sizes); here the first three at another dpi, in order
    written = write_figures(tmp_path / "figures", FIGURES[:3], dpi=60)
    assert [p.name for p in written] == [name for name, _ in FIGURES[:3]]
    for path in written:
        width, height = png_size(path)
        assert 300 <= width <= 3000 and 200 <= height <= 3000, path


def test_registry_takes_more_figures_and_rejects_bad_names(tmp_path):
    def circle(fig: Figure) -> None:
        ax = fig.subplots()
        t = np.linspace(0.0, 2.0 * math.pi, 50)
        ax.plot(np.cos(t), np.sin(t), label="unit circle")
        ax.set_xlabel("x")
        ax.legend()

    [path] = write_figures(tmp_path, (("circle.png", circle),), dpi=40)
    assert path == tmp_path / "circle.png" and png_size(path)[0] > 0
    with pytest.raises(ValueError, match="unique"):
        write_figures(tmp_path, (("a.png", circle), ("a.png", circle)))
    with pytest.raises(ValueError, match="ending in .png"):
        write_figures(tmp_path, (("sub/a.svg", circle),))


def test_r_max_curves_equal_the_closed_form_and_the_sampled_path():
    fig, lines = _lines(radar_r_max)
    ax = fig.axes[0]
    assert ax.get_xlabel() and ax.get_ylabel() and ax.get_legend() is not None
    for ratio in RANGE_RATIOS:
        line = lines[r_max_label(ratio)]
        theta_deg, r_max = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        assert theta_deg.min() > 0.0 and theta_deg.max() == pytest.approx(59.0)
        expected = [single_threat(1.0, ratio, math.radians(t), 4).r_max for t in theta_deg]
        np.testing.assert_allclose(r_max, expected, rtol=1e-12)
        # Independently: the largest range of Eq. 3.4 sampled densely along the path.
        for t in theta_deg[::40]:
            solution = single_threat(1.0, ratio, math.radians(t), 4)
            sampled = solution.radius(np.linspace(0.0, solution.theta_f, 20001)).max()
            assert r_max[list(theta_deg).index(t)] == pytest.approx(sampled, rel=1e-6, abs=0.0)


def test_length_curves_equal_the_polyline_length_of_the_path():
    _, lines = _lines(radar_length)
    for ratio in RANGE_RATIOS:
        line = lines[r_max_label(ratio)]
        theta_deg, length = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        for i in range(0, len(theta_deg), 47):
            solution = single_threat(1.0, ratio, math.radians(theta_deg[i]), 4)
            theta = np.linspace(0.0, solution.theta_f, 200001)
            r = solution.radius(theta)
            xy = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
            polyline = np.sum(np.hypot(*np.diff(xy, axis=0).T))
            assert length[i] == pytest.approx(polyline, rel=1e-5, abs=0.0)


def test_radar_paths_end_at_the_goals():
    fig, lines = _lines(radar_paths)
    assert len(fig.axes) == 4
    for ax in fig.axes:
        theta_f = math.radians(float(ax.get_title().split("=")[1].strip(" °")))
        paths = {line.get_label(): line for line in ax.get_lines()}
        for ratio in RANGE_RATIOS:
            line = paths[r_max_label(ratio)]
            x, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
            assert (x[0], y[0]) == pytest.approx((1.0, 0.0), abs=1e-9)
            assert (x[-1], y[-1]) == pytest.approx((ratio * math.cos(theta_f), ratio * math.sin(theta_f)), abs=1e-9)


def test_passive_optimum_is_the_circle_through_sensor_start_and_goal():
    fig, _ = _lines(radar_versus_passive)
    for ax in fig.axes:
        passive = next(line for line in ax.get_lines() if line.get_label().startswith("passive"))
        xy = np.column_stack([passive.get_xdata(), passive.get_ydata()])
        start, goal = xy[0], xy[-1]
        # Circumcentre of the sensor (origin), start and goal (Theorem 4.2.1).
        a = np.array([start, goal])
        centre = np.linalg.solve(2.0 * a, np.sum(a * a, axis=1))
        np.testing.assert_allclose(np.hypot(*(xy - centre).T), np.hypot(*centre), rtol=1e-6)
        radar = next(line for line in ax.get_lines() if line.get_label().startswith("radar"))
        assert np.hypot(radar.get_xdata(), radar.get_ydata()).max() > np.hypot(*xy.T).max()
