"""The rosefly command line: every command and option, in-process and as the installed console script.

Printed values are checked against computations that do not go through the code that printed them:
the MCAP logs read back with the ``mcap`` library directly (not :mod:`rosefly.sim.logs.reader`), Gauss-Legendre
quadrature of the exposure along the logged chords, the closed-form radar optimum integrated here
with ``scipy.integrate.quad`` from the shape equation (Hebert Eq. 3.4), the dissertation's Table 5.1,
WGS84 geodesy written here, the Rerun recordings read back with Rerun, and the PNGs' own headers and
pixels. Flights are the OV10 scenario (about 135 s of flight, under a second of CPU) and variants of it
that time out or miss, shared through module-scoped fixtures.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tomllib
import warnings
from collections import defaultdict
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyproj
import pytest
from matplotlib.image import imread
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from rerun.chunk import RrdReader
from scipy.integrate import quad
from scipy.optimize import brentq
from threadpoolctl import threadpool_info, threadpool_limits
from log_display import displayed_rows

from rosefly.guidance import CONSTRAINT_TOLERANCE
from rosefly.sim.cli import main

REPO = Path(__file__).resolve().parent.parent
SCENARIOS = REPO / "scenarios"
OV10 = SCENARIOS / "radar_asymmetric_ov10.toml"  # Ro = 8 km, Rf = 16 km, 30 deg clockwise; ~135 s of flight
SCRIPT = Path(sys.executable).with_name("rosefly")
G = 9.80665  # m/s^2, standard gravity (the turn-rate limit g tan(bank) / V)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


# --- running the command line -------------------------------------------------------------------

@dataclass(frozen=True)
class Run:
    """What one invocation of rosefly did: exit status and the text on stdout and stderr."""

    status: int
    out: str
    err: str


def rosefly(*argv: object, cwd: Path | None = None) -> Run:
    """``rosefly ARGV`` in this process (``main``), optionally from ``cwd``; argparse exits become statuses."""
    out, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp, redirect_stdout(out), redirect_stderr(err):
        if cwd is not None:
            mp.chdir(cwd)
        try:
            status = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse: usage errors and --help
            status = exc.code
    return Run(status, out.getvalue(), err.getvalue())


def console_env(tmp: Path) -> dict[str, str]:
    """The environment of a console-script run: no display, Rerun's analytics and config under tmp."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(CI="1", OPENBLAS_NUM_THREADS="1")
    for name in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_STATE_HOME"):
        env[name] = str(tmp / name.lower())
    return env


# --- scenario variants --------------------------------------------------------------------------

def variant(text: str, name: str, **replacements: tuple[str, str]) -> str:
    """The OV10 scenario renamed to ``name`` with lines replaced (each replacement must match once)."""
    text = text.replace('name = "radar_asymmetric_ov10"', f'name = "{name}"')
    for old, new in replacements.values():
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return text


def write_variants(folder: Path, *names: str) -> list[Path]:
    """Write the named OV10 variants into ``folder``: ``ov10`` (as shipped), ``open_loop``,
    ``timeout`` (20 s), ``missed`` (capture radius 5 cm, below the ~0.5 m the feedback law achieves)."""
    base = OV10.read_text()
    texts = {"ov10": base,
             "open_loop": variant(base, "ov10_open_loop",
                                  law=('guidance_law = "feedback"', 'guidance_law = "open-loop"')),
             "timeout": variant(base, "ov10_timeout", timeout=("timeout = 210.0", "timeout = 20.0\ncheck_feasibility = false")),
             "missed": variant(base, "ov10_missed", radius=("capture_radius = 150.0", "capture_radius = 0.005"))}
    files = {"ov10": "radar_asymmetric_ov10.toml", "open_loop": "ov10_open_loop.toml", "timeout": "ov10_timeout.toml",
             "missed": "ov10_missed.toml"}
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for n in names:
        path = folder / files[n]
        path.write_text(texts[n])
        paths.append(path)
    return paths


# --- independent computations -------------------------------------------------------------------

@dataclass(frozen=True)
class RadarOptimum:
    """The closed-form radar optimum (Hebert Thm. 3.3.1) integrated by quadrature, SI units."""

    cost: float
    length: float
    departure_deg: float
    arrival_deg: float


def radar_optimum(start: tuple[float, float], goal: tuple[float, float], radar: tuple[float, float],
                  power: float = 1.0) -> RadarOptimum:
    """Cost, length and end courses of the optimal path around one radar, from the shape equation.

    R(theta)^3 = Ro^3 sin(3 theta + phi) / sin(phi) (Eq. 3.4), phi from R(theta_f) = Rf by root
    finding; ds = R / sin(3 theta + phi) d theta; the tangent makes the angle 3 theta + phi with the
    outward radial. Courses are deg true (clockwise from north), in [0, 360).
    """
    a0 = math.atan2(start[1] - radar[1], start[0] - radar[0])
    af = math.atan2(goal[1] - radar[1], goal[0] - radar[0])
    ro, rf = math.dist(start, radar), math.dist(goal, radar)
    turn = math.remainder(af - a0, 2.0 * math.pi)
    sense, tf = math.copysign(1.0, turn), abs(turn)
    ratio3 = (rf / ro) ** 3
    phi = brentq(lambda p: ratio3 * math.sin(p) - math.sin(3.0 * tf + p), 1e-12, math.pi - 3.0 * tf - 1e-12,
                 xtol=1e-15, rtol=1e-15)

    def radius(t: float) -> float:
        return ro * (math.sin(3.0 * t + phi) / math.sin(phi)) ** (1.0 / 3.0)

    def ds(t: float) -> float:
        return radius(t) / math.sin(3.0 * t + phi)

    cost = power * quad(lambda t: ds(t) / radius(t) ** 4, 0.0, tf, epsabs=0.0, epsrel=1e-13, limit=200)[0]
    length = quad(ds, 0.0, tf, epsabs=0.0, epsrel=1e-13, limit=200)[0]
    departure = (90.0 - math.degrees(a0 + sense * phi)) % 360.0
    arrival = (90.0 - math.degrees(af + sense * (3.0 * tf + phi))) % 360.0
    return RadarOptimum(cost, length, departure, arrival)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(20)


def chord_exposure(east: np.ndarray, north: np.ndarray, threats: list[dict[str, Any]]) -> float:
    """Planar exposure of the polyline through the samples: 20-point Gauss-Legendre on every chord."""
    s = 0.5 * (_GL_X + 1.0)
    de, dn = np.diff(east), np.diff(north)
    pe, pn = east[:-1, None] + de[:, None] * s, north[:-1, None] + dn[:, None] * s
    rate = sum(t.get("power", 1.0) / np.hypot(pe - t["east"], pn - t["north"]) ** exponent_of(t) for t in threats)
    return float(np.sum((rate @ (0.5 * _GL_W)) * np.hypot(de, dn)))


def exponent_of(threat: dict[str, Any]) -> int:
    """Range exponent of a threat table of a scenario file: 4 for a radar, 2 for a passive sensor."""
    return {"radar": 4, "passive": 2}[threat["kind"]]


def slant_rate(states: dict[str, np.ndarray], threats: list[dict[str, Any]]) -> np.ndarray:
    """Exposure rate with the 3D range to each threat (its ``up`` counts) at every sample."""
    return sum(t.get("power", 1.0) / np.sqrt((states["east"] - t["east"]) ** 2 + (states["north"] - t["north"]) ** 2
                                             + (states["up"] - t.get("up", 0.0)) ** 2) ** exponent_of(t)
               for t in threats)


def ecef_points(latitude: np.ndarray, longitude: np.ndarray, height: np.ndarray) -> dict[str, np.ndarray]:
    """WGS84 ECEF x, y, z (m) of geodetic points (deg, deg, m), under the keys east, north, up
    (so that :func:`slant_rate` measures true 3D ranges between them)."""
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2.0 - f)
    la, lo = np.radians(latitude), np.radians(longitude)
    n = a / np.sqrt(1.0 - e2 * np.sin(la) ** 2)
    return {"east": (n + height) * np.cos(la) * np.cos(lo), "north": (n + height) * np.cos(la) * np.sin(lo),
            "up": (n * (1.0 - e2) + height) * np.sin(la)}


def threats_in_ecef(threats: list[dict[str, Any]], origin: dict[str, float]) -> list[dict[str, Any]]:
    """The threats with their east/north/up replaced by ECEF x, y, z: the projected position through
    PROJ's azimuthal equidistant projection about the origin (pyproj), at the height up."""
    aeqd = pyproj.Transformer.from_crs(f"+proj=aeqd +lat_0={origin['lat']} +lon_0={origin['lon']} +ellps=WGS84",
                                       "EPSG:4326", always_xy=True)
    out = []
    for t in threats:
        lon, lat = aeqd.transform(t["east"], t["north"])
        xyz = ecef_points(np.array(lat), np.array(lon), np.array(t.get("up", 0.0)))
        out.append({**t, **{k: float(v) for k, v in xyz.items()}})
    return out


def chord_miss(states: dict[str, np.ndarray], goal: tuple[float, float]) -> float:
    """Closest ground distance from the goal to the polyline through the logged samples, m."""
    e, n = states["east"], states["north"]
    if len(e) == 1:
        return math.hypot(e[0] - goal[0], n[0] - goal[1])
    ae, an, de, dn = e[:-1], n[:-1], np.diff(e), np.diff(n)
    along = np.clip(((goal[0] - ae) * de + (goal[1] - an) * dn) / np.maximum(de * de + dn * dn, 1e-300), 0.0, 1.0)
    return float(np.hypot(ae + along * de - goal[0], an + along * dn - goal[1]).min())


def longest_run(flags: np.ndarray) -> int:
    """Length of the longest run of True in a boolean array."""
    best = run = 0
    for flag in flags:
        run = run + 1 if flag else 0
        best = max(best, run)
    return best


# --- the MCAP log, read with the mcap library directly ------------------------------------------

@dataclass(frozen=True)
class RawLog:
    """A flight log as the mcap library reads it, without rosefly's reader."""

    metadata: dict[str, str]
    counts: dict[str, int]
    attachments: dict[str, bytes]
    plans: dict[str, Any]
    threats: list[Any]
    states: dict[str, dict[str, np.ndarray]]
    log_times: dict[str, np.ndarray]
    """Vehicle -> MCAP log time of each state message, ns."""

    def scenario(self) -> dict[str, Any]:
        """The attached scenario file, parsed with tomllib."""
        return tomllib.loads(self.attachments[self.metadata["scenario_file"]].decode("utf-8"))


def read_raw(path: Path) -> RawLog:
    """Metadata, message counts (from the summary), attachments and decoded messages of an MCAP file."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = {summary.channels[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
        metadata: dict[str, str] = {}
        for record in reader.iter_metadata():
            if record.name == "rosefly":
                metadata.update(record.metadata)
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        rows: dict[str, list[list[float]]] = defaultdict(list)
        log_times: dict[str, list[int]] = defaultdict(list)
        names: list[str] = []
        plans, threats = {}, []
        for _, channel, record, message in reader.iter_decoded_messages():
            parts = channel.topic.split("/")
            if channel.topic == "/threats":
                threats = list(message.threats)
            elif parts[-1] == "plan":
                plans[parts[2]] = message
            elif parts[-1] == "state":
                names = [f.name for f in message.DESCRIPTOR.fields]
                rows[parts[2]].append([getattr(message, f) for f in names])
                log_times[parts[2]].append(record.log_time)
    states = {v: {name: np.array(r)[:, i] for i, name in enumerate(names)} for v, r in rows.items()}
    return RawLog(metadata, counts, attachments, plans, threats, states,
                  {v: np.array(t, dtype=np.int64) for v, t in log_times.items()})


def check_report_against_log(report: dict[str, Any], log_path: Path) -> RawLog:
    """Every number of a vehicle's report recomputed from its log and its scenario file.

    Returns the log read back. Tolerances: observed errors over the flights of this module, with
    the margin named at each check.
    """
    raw = read_raw(log_path)
    scenario = raw.scenario()
    name = report["name"]
    spec = next(v for v in scenario["vehicles"] if v["name"] == name)
    states, plan = raw.states[name], raw.plans[name]
    threats = scenario["threats"]
    steps = len(states["time"])
    assert report["log_path"] == str(log_path)
    assert report["aircraft"] == spec["aircraft"]
    assert report["status"] == raw.metadata[f"status.{name}"]
    assert raw.counts[f"/vehicles/{name}/state"] == steps  # one per guidance tick
    shown = len(displayed_rows(states["time"]))  # the display messages: one a second, and the last state
    assert 0 < shown < steps and raw.counts[f"/vehicles/{name}/location"] == raw.counts[f"/vehicles/{name}/transform"] == shown
    assert [(t.kind, t.east, t.north, t.power) for t in raw.threats] == \
        [(t["kind"], t["east"], t["north"], t.get("power", 1.0)) for t in threats]
    # The plan as logged.
    assert report["method"] == plan.method
    assert report["planned_cost"] == plan.cost and report["planned_length"] == plan.length
    # Time: the last logged tick, at 1 / guidance_rate spacing from 0.
    run = scenario.get("run", {})
    dt, rate = run.get("dt", 1.0 / 120.0), run.get("guidance_rate", 5.0)
    tick = round(1.0 / (dt * rate)) * dt
    assert report["flight_time"] == states["time"][-1]
    np.testing.assert_array_equal(raw.log_times[name], np.round(states["time"] * 1e9))  # log time = sim time
    np.testing.assert_allclose(states["time"], np.arange(steps) * tick, rtol=0, atol=1e-12)  # observed 2.8e-14 s
    # Ground track length: the chords between the logged samples.
    chords = np.hypot(np.diff(states["east"]), np.diff(states["north"]))
    assert report["flown_length"] == pytest.approx(chords.sum(), rel=1e-13, abs=0.0)  # observed 2.2e-16
    assert report["flown_length"] == states["arc_length"][-1]
    # Planar exposure, exact along each chord (the meter's claim): Gauss-Legendre here.
    planar = chord_exposure(states["east"], states["north"], threats)
    assert report["realised_planar"] == pytest.approx(planar, rel=1e-13, abs=0.0)  # observed 6.7e-15; 15x margin
    assert report["realised_planar"] == states["exposure_planar"][-1]
    assert report["ratio"] == pytest.approx(planar / plan.cost, rel=1e-13, abs=0.0)
    # Slant exposure: trapezoidal in the 3D rate over the 3D chords, as documented: true 3D, in ECEF
    # (the track from its logged latitude, longitude and geodetic height) ...
    origin = scenario["world"]["origin"]
    track, threats3 = ecef_points(states["latitude"], states["longitude"], states["up"]), threats_in_ecef(threats, origin)
    slant = slant_rate(track, threats3)
    chords3 = np.sqrt(sum(np.diff(track[k]) ** 2 for k in ("east", "north", "up")))
    trapezoid = float(np.sum(0.5 * (slant[1:] + slant[:-1]) * chords3))
    assert report["realised_slant"] == pytest.approx(trapezoid, rel=1e-7, abs=0.0)  # observed 2.3e-8 (JSBSim's ECEF)
    assert report["realised_slant"] == states["exposure_slant"][-1]
    # ... which is within its discretisation error of the exact 3D line integral (18 m chords).
    s = 0.5 * (_GL_X + 1.0)
    exact = 0.0
    for t in threats3:
        pts = {k: track[k][:-1, None] + np.diff(track[k])[:, None] * s for k in ("east", "north", "up")}
        exact += float(np.sum((slant_rate(pts, [t]) @ (0.5 * _GL_W)) * chords3))
    assert report["realised_slant"] == pytest.approx(exact, rel=1e-5, abs=0.0)  # observed 3.8e-6 .. 5.7e-6
    # Time exposure: the planar rate integrated over time (trapezoid between ticks).
    planar_rate = sum(t.get("power", 1.0) / np.hypot(states["east"] - t["east"], states["north"] - t["north"])
                      ** exponent_of(t) for t in threats)
    np.testing.assert_allclose(states["exposure_rate"], planar_rate, rtol=1e-13)  # observed 6.7e-16
    timed = np.trapezoid(planar_rate, states["time"])
    assert report["realised_time"] == pytest.approx(timed, rel=1e-13, abs=0.0)  # observed 2.2e-16
    # Miss distance: the closest ground approach to the goal of any chord flown.
    miss = chord_miss(states, (spec["goal"]["east"], spec["goal"]["north"]))
    assert report["miss_distance"] == pytest.approx(miss, rel=1e-12, abs=1e-9)  # observed 0
    # Saturation: the longest run of ticks commanding the turn-rate limit g tan(max_bank) / V.
    limit = G * math.tan(math.radians(spec.get("max_bank", 30.0))) / spec["speed"]
    assert np.abs(states["course_rate_command"]).max() <= limit * (1.0 + 1e-12)
    saturated = longest_run(np.abs(states["course_rate_command"]) >= limit * (1.0 - 1e-12))
    assert report["max_saturation_time"] == pytest.approx(saturated * tick, rel=1e-12, abs=1e-12)
    # Holds: airspeed is logged as read (exact); the altitude error is against JSBSim's height
    # above sea level, not logged, so the logged geodetic height up stands in for it: they differ
    # by about 0.01 m (JSBSim's sea level is not exactly the WGS84 ellipsoid), against altitude
    # errors of 0.04 m.
    assert report["max_airspeed_error"] == np.abs(states["airspeed"] - spec["speed"]).max()
    height = states["up"]
    assert report["max_altitude_error"] == pytest.approx(np.abs(height - spec["altitude"]).max(), abs=0.02)
    return raw


# --- tables and pictures ------------------------------------------------------------------------

def parse_table(text: str, header_start: str, rows: int) -> list[dict[str, str]]:
    """``rows`` rows of the fixed-width table whose header line starts with ``header_start``,
    cut at the column positions of its dashes line."""
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(header_start))
    spans = [m.span() for m in re.finditer(r"-+", lines[i + 1])]
    spans[-1] = (spans[-1][0], None)
    headers = [lines[i][a:b].strip() for a, b in spans]
    return [{h: lines[i + 2 + r][a:b].strip() for h, (a, b) in zip(headers, spans)} for r in range(rows)]


def assert_printed(cell: str, value: float, fmt: str) -> None:
    """``cell`` shows ``value`` at the precision of ``fmt`` (e.g. ``.5g``, ``.1f``): within half a unit
    of its last digit (and a hair for the independent value's own rounding)."""
    digits = int(fmt[1:-1])
    if fmt.endswith("f"):
        unit = 10.0 ** -digits
    else:
        unit = 10.0 ** (math.floor(math.log10(abs(value))) - digits + 1) if value else 0.0
    assert abs(float(cell) - value) <= 0.5 * unit * (1.0 + 1e-9) + 1e-12 * abs(value), (cell, value, fmt)


def png_size(path: Path) -> tuple[int, int]:
    """Width and height in pixels from a PNG's IHDR chunk (and that it is a PNG)."""
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_SIGNATURE and head[12:16] == b"IHDR", path
    return struct.unpack(">II", head[16:24])


def pixels(path: Path) -> np.ndarray:
    """RGB pixels of a PNG as uint8, shape (height, width, 3)."""
    return np.round(imread(path)[:, :, :3] * 255.0).astype(np.uint8)


def drawn_fraction(path: Path) -> float:
    """Fraction of a picture's pixels that are not white."""
    rgb = pixels(path)
    return float(np.mean(np.any(rgb < 250, axis=2)))


def colour_pixels(rgb: np.ndarray, colour: tuple[int, int, int]) -> int:
    """How many pixels have exactly this colour."""
    return int(np.sum(np.all(rgb == np.array(colour, dtype=np.uint8), axis=2)))


# --- the Rerun recording, read back with Rerun --------------------------------------------------

def recording_series(rrd: Path, entity: str, component: str = "Scalars:scalars") -> tuple[np.ndarray, np.ndarray]:
    """Times (ns) and first values of a temporal component of one entity of an .rrd, in time order."""
    times, values = [], []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        times.append(batch.column("sim_time").cast("int64").to_numpy())
        values.extend(v[0] for v in batch.column(component).to_pylist())
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], np.array(values)[order]


def check_recording(rrd: Path, raw: RawLog) -> None:
    """The recording has one sample per logged state of each vehicle, at the log's message times (ns)
    and with the logged values."""
    assert rrd.is_file()
    for name, states in raw.states.items():
        t, flown = recording_series(rrd, f"/plots/exposure/{name}/flown")
        np.testing.assert_array_equal(t, raw.log_times[name])
        np.testing.assert_array_equal(flown, states["exposure_planar"])
        _, altitude = recording_series(rrd, f"/plots/altitude/{name}")
        np.testing.assert_array_equal(altitude, states["up"])
        _, airspeed = recording_series(rrd, f"/plots/airspeed/{name}")
        np.testing.assert_array_equal(airspeed, states["airspeed"])


# --- shared flights -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cli")


@pytest.fixture(scope="module")
def flown(workspace: Path) -> dict[str, Any]:
    """``rosefly fly OV10 --json --replay --logs DIR``: its run and its JSON."""
    logs = workspace / "fly"
    run = rosefly("fly", OV10, "--json", "--replay", "--logs", logs)
    assert run.status == 0, run.err
    return {"run": run, "json": json.loads(run.out), "logs": logs}


@pytest.fixture(scope="module")
def batch(workspace: Path) -> dict[str, Any]:
    """``rosefly batch --json --replay -j 1`` from a folder holding ``scenarios/`` with the OV10 scenario
    and its open-loop variant: the default PATH (``scenarios``) and the default ``--logs`` (``logs/batch``)."""
    cwd = workspace / "batch"
    write_variants(cwd / "scenarios", "ov10", "open_loop")
    run = rosefly("batch", "--json", "--replay", "-j", "1", cwd=cwd)
    assert run.status == 0, run.out + run.err
    return {"run": run, "json": json.loads(run.out), "cwd": cwd, "logs": cwd / "logs" / "batch"}


# --- plan ---------------------------------------------------------------------------------------

def test_plan_json_is_the_closed_form_and_table_5_1():
    run = rosefly("plan", SCENARIOS / "two_vehicles.toml", "--json")
    assert run.status == 0 and run.err == "", run.err
    rows = {r["vehicle"]: r for r in json.loads(run.out)}
    scenario = tomllib.loads((SCENARIOS / "two_vehicles.toml").read_text())
    assert list(rows) == [v["name"] for v in scenario["vehicles"]]
    for spec in scenario["vehicles"]:
        row = rows[spec["name"]]
        best = radar_optimum((spec["start"]["east"], spec["start"]["north"]),
                             (spec["goal"]["east"], spec["goal"]["north"]), (0.0, 0.0))
        assert row["method"] == "closed-form" and "lambda" not in row
        assert row["exact_cost"] == pytest.approx(best.cost, rel=1e-12, abs=0.0)  # observed 3e-16
        # The plan's cost is the exposure of its polyline: a little above the smooth optimum.
        assert best.cost < row["cost"] < best.cost * (1.0 + 1e-6)  # observed 7.8e-8 above
        assert row["length"] == pytest.approx(best.length, rel=1e-12, abs=0.0)  # observed 1e-15
        assert math.degrees(row["departure_course"]) % 360.0 == pytest.approx(best.departure_deg, abs=1e-7)
        assert math.degrees(row["arrival_course"]) % 360.0 == pytest.approx(best.arrival_deg, abs=1e-7)
    # Ro = Rf = 10 km, theta_f = 45 deg: Hebert Table 5.1 prints J* Ro^3 = 0.615920 and l*/Ro = 1.322899
    # (six decimals; the length truncated, 1.3228995 prints as 1.322899): one unit in the last place.
    c172 = rows["c172"]
    assert c172["cost"] * 1e4**3 == pytest.approx(0.615920, abs=1e-6)
    assert c172["length"] / 1e4 == pytest.approx(1.322899, abs=1e-6)
    # Hand-derived courses: phi = (180 - 3 * 45) / 2 = 22.5 deg from the radial; OV10 (40 deg, clockwise
    # from due south) phi = 30 deg.
    assert math.degrees(c172["departure_course"]) % 360.0 == pytest.approx(67.5, abs=1e-5)  # goal rounded to 1 mm
    assert math.degrees(rows["ov10"]["departure_course"]) % 360.0 == pytest.approx(210.0, abs=1e-5)
    assert math.degrees(rows["ov10"]["arrival_course"]) % 360.0 == pytest.approx(10.0, abs=1e-5)


def test_plan_table_shows_the_plans():
    run = rosefly("plan", SCENARIOS / "two_vehicles.toml")
    assert run.status == 0 and run.err == "", run.err
    table = parse_table(run.out, "vehicle", 2)
    assert [r["vehicle"] for r in table] == ["c172", "ov10"]
    for row, start, goal in ((table[0], (10000.0, 0.0), (7071.068, 7071.068)),
                             (table[1], (0.0, -12000.0), (-7713.451, -9192.533))):
        best = radar_optimum(start, goal, (0.0, 0.0))
        assert row["method"] == "closed-form" and row["lambda"] == "-"
        assert_printed(row["cost"], best.cost, ".6g")
        assert_printed(row["length_m"], best.length, ".1f")
        assert_printed(row["departure_deg"], best.departure_deg, ".2f")
        assert_printed(row["arrival_deg"], best.arrival_deg, ".2f")
    # A constrained plan shows its multiplier; the 40 km fuel limit is active (the plan is 40 km long).
    run = rosefly("plan", SCENARIOS / "radar_130_max_length.toml")
    constrained = json.loads(rosefly("plan", SCENARIOS / "radar_130_max_length.toml", "--json").out)[0]
    [row] = parse_table(run.out, "vehicle", 1)
    assert row["method"] == "constrained" and constrained["method"] == "constrained"
    assert_printed(row["length_m"], 40000.0, ".1f")
    assert constrained["lambda"] > 0.0 and row["lambda"] == format(constrained["lambda"], ".4g")


def test_plan_curve_prints_and_draws_j_of_l(workspace):
    out = workspace / "curves"
    run = rosefly("plan", SCENARIOS / "radar_symmetric.toml", "--curve", "--out", out)
    assert run.status == 0, run.err
    lines = run.out.splitlines()
    bounds = re.fullmatch(r"c172: feasible lengths ([\d.]+) m \.\. ([\d.]+) m, unconstrained optimum ([\d.]+) m",
                          lines[0])
    assert bounds, lines[0]
    shortest, longest, optimum = map(float, bounds.groups())
    start, goal = (10000.0, 0.0), (7071.068, 7071.068)
    best = radar_optimum(start, goal, (0.0, 0.0))
    assert_printed(bounds[1], math.dist(start, goal), ".1f")  # the straight line
    assert_printed(bounds[3], best.length, ".1f")
    assert longest > optimum
    assert lines[1].split() == ["length_m", "cost", "lambda"]
    rows = np.array([[float(x) for x in line.split()] for line in lines[2:12]])
    lengths, costs, lambdas = rows.T
    # Every fifth of 50 lengths spread over (shortest, longest).
    expected = shortest + (longest - shortest) * np.linspace(0.002, 0.998, 50)[::5]
    np.testing.assert_allclose(lengths, expected, atol=0.1)  # both printed to 0.1 m
    # J*(L) is never below the unconstrained optimum and falls to it at l*, with lambda = -dJ*/dL
    # positive below l* and negative above; the printed point nearest l* (217 m short) is within 1e-4.
    assert np.all(costs >= best.cost * (1.0 - 1e-6))  # costs printed to 6 digits
    below = lengths < best.length
    assert np.all(np.diff(costs[below]) < 0) and np.all(np.diff(costs[~below]) > 0)
    assert np.all(lambdas[below] > 0) and np.all(lambdas[~below] < 0)
    assert costs.min() == pytest.approx(best.cost, rel=1e-4, abs=0.0)  # observed 6e-5
    picture = out / "radar_symmetric-c172-curve.png"
    assert lines[12] == f"picture: {picture}"
    assert png_size(picture) == (700, 450) and drawn_fraction(picture) > 0.02
    # The plan's own table follows.
    [row] = parse_table(run.out, "vehicle", 1)
    assert_printed(row["cost"], best.cost, ".6g")


def test_plan_curve_default_folder(workspace):
    cwd = workspace / "curve_default"
    cwd.mkdir()
    run = rosefly("plan", SCENARIOS / "radar_exact_length.toml", "--curve", cwd=cwd)
    assert run.status == 0, run.err
    picture = cwd / "logs" / "curves" / "radar_exact_length-c172-curve.png"
    assert f"picture: {Path('logs/curves') / picture.name}" in run.out and png_size(picture) == (700, 450)


TWO_RADARS = ('name = "two_radars"\n[world]\norigin = { lat = 39.78, lon = -84.05 }\n'
              '[[threats]]\nkind = "radar"\neast = 0.0\nnorth = 5000.0\n'
              '[[threats]]\nkind = "radar"\neast = 0.0\nnorth = -5000.0\n'
              '[[vehicles]]\nname = "v"\nstart = { east = -30000.0, north = 0.0 }\n'
              'goal = { east = 30000.0, north = 0.0 }\naltitude = 1500.0\nspeed = 52.0\n'
              '[vehicles.plan]\nmethod = "direct"\nmax_length = 84000.0\n')
"""Two radars 10 km apart, flown past from 30 km either side within 84 km: the direct planner, which
SLSQP stops before converging on this problem (as in tests/test_direct.py)."""


def _blas_threads() -> list[int]:
    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]


def test_a_plan_is_the_same_whatever_blas_threads_its_caller_runs(workspace):
    """The direct planner's iterates depend on the order in which BLAS sums, so a laptop (every
    core), a Dask worker (one thread) and a process pool (the caller's) planned one scenario
    differently. The planners run with one thread (guidance.numerics.blas_threads): the command line and
    the Python API give the same plan, to the bit, under a caller's one and two threads, and give
    the caller's threads back."""
    import rosefly.guidance as guidance

    two = workspace / "two_radars.toml"
    two.write_text(TWO_RADARS)
    assert _blas_threads(), "no BLAS library loaded: nothing to compare"
    radars = [guidance.Radar(0.0, 5000.0), guidance.Radar(0.0, -5000.0)]

    def api_plan(threads: int) -> guidance.Plan:
        with threadpool_limits(limits=threads, user_api="blas"), warnings.catch_warnings():
            warnings.simplefilter("ignore", guidance.PlanningWarning)
            p = guidance.plan((-30000.0, 0.0), (30000.0, 0.0), radars, method="direct", max_length=84000.0)
            assert _blas_threads() == [threads] * len(_blas_threads())  # the caller's threads, back
        return p

    one_thread, two_threads = api_plan(1), api_plan(2)
    assert two_threads.cost == one_thread.cost and np.array_equal(two_threads.path, one_thread.path)
    one = rosefly("plan", two, "--json")
    with threadpool_limits(limits=2, user_api="blas"):
        threaded = rosefly("plan", two, "--json")
        assert _blas_threads() == [2] * len(_blas_threads())
    assert one.status == threaded.status == 0 and threaded.out == one.out
    assert json.loads(one.out)[0]["cost"] == one_thread.cost


def test_a_registered_planner_plans_with_one_blas_thread():
    """What the planners see: a planner added through the registry (no edit of the core) records the
    BLAS threads during its solve, under a caller that runs two; the caller's two come back."""
    import rosefly.guidance as guidance
    from rosefly.guidance.plan import polyline_plan
    from rosefly.guidance.problem import PlannerEntry

    seen = []

    def solve(problem):
        seen.append(_blas_threads())
        return polyline_plan([problem.start, problem.goal], problem.threats, "threads_probe")

    guidance.register_planner(PlannerEntry("threads_probe", lambda problem: None, solve))
    try:
        with threadpool_limits(limits=2, user_api="blas"):
            guidance.plan((0.0, 0.0), (1.0, 0.0), guidance.Radar(0.5, 2.0), method="threads_probe")
            after = _blas_threads()
    finally:
        guidance.unregister_planner("threads_probe")
    assert seen == [[1] * len(after)] and after == [2] * len(after)


def test_nested_planning_shares_one_limit_and_the_outermost_gives_the_callers_back():
    """A plan inside a plan (a rendezvous plans its vehicles) holds one limit: leaving the inner one
    keeps one thread for the rest of the outer plan; leaving the outer one gives the caller's back."""
    from rosefly.guidance.numerics.blas_threads import single_blas_thread

    with threadpool_limits(limits=2, user_api="blas"):
        n = len(_blas_threads())
        with single_blas_thread():
            assert _blas_threads() == [1] * n
            with single_blas_thread():
                pass
            assert _blas_threads() == [1] * n
        assert _blas_threads() == [2] * n


NOT_CONVERGING = ('name = "spiral_past_two"\n[world]\norigin = { lat = 39.78, lon = -84.05 }\n'
                  '[[threats]]\nkind = "radar"\neast = 0.0\nnorth = 0.0\n'
                  '[[threats]]\nkind = "radar"\neast = 0.0\nnorth = 3000.0\n'
                  '[[vehicles]]\nname = "v"\nstart = { east = 10000.0, north = 0.0 }\n'
                  'goal = { east = -8660.254, north = 5000.0 }\naltitude = 1500.0\nspeed = 52.0\n'
                  '[vehicles.plan]\nmethod = "direct"\nmax_length = 60000.0\n')
"""A loiter 150 deg round a radar with a second one 3 km from it, within 60 km: the direct planner's
cost still changes by 1.9e-5 between N = 64 and its largest N = 128, 19 times its tolerance 1e-6 on
every BLAS kernel (a plan far from the threshold, so that "not converged" does not hang on the
last bits)."""


def test_plan_warning_is_one_line_on_stderr(workspace):
    two = workspace / "spiral_past_two.toml"
    two.write_text(NOT_CONVERGING)
    before = warnings.showwarning
    run = rosefly("plan", two, "--json")
    assert warnings.showwarning is before  # main() restores the caller's warning display
    assert run.status == 0
    [row] = json.loads(run.out)
    assert row["method"] == "direct" and row["converged"] is False and row["segments"] == 128
    assert row["cost_change"] > 10 * row["tolerance"]  # far from the threshold (observed 19x)
    assert run.err == (f"rosefly: warning: the direct planner stopped before converging (relative cost change "
                       f"{row['cost_change']:.2g} > tolerance 1e-06 with {row['segments']} segments): the plan may "
                       "be sub-optimal; diagnostics['converged'] is False\n")
    # Still a plan: within the fuel limit and less exposed than the straight line.
    radars = [{"kind": "radar", "east": 0.0, "north": 0.0}, {"kind": "radar", "east": 0.0, "north": 3000.0}]
    straight = chord_exposure(np.linspace(10000.0, -8660.254, 601), np.linspace(0.0, 5000.0, 601), radars)
    assert row["length"] <= 60000.0 * (1.0 + CONSTRAINT_TOLERANCE) and row["cost"] < 0.5 * straight


def test_plan_errors_exit_2_naming_file_and_field(workspace):
    two = workspace / "two_radars_curve.toml"
    two.write_text(TWO_RADARS)
    run = rosefly("plan", two, "--curve", "--out", workspace / "never")
    assert run.status == 2 and run.out == ""
    assert run.err.startswith(f"rosefly: error: {two}: threats:") and "one threat" in run.err and "has 2" in run.err
    assert not (workspace / "never").exists()

    around = workspace / "around.toml"  # 90 deg around a radar without a length limit: no optimum
    around.write_text((SCENARIOS / "radar_symmetric.toml").read_text()
                      .replace("goal = { east = 7071.068, north = 7071.068 }", "goal = { east = 0.0, north = 10000.0 }")
                      .replace("max_length = 30000.0 ", "# "))
    run = rosefly("plan", around)
    assert run.status == 2 and str(around) in run.err and "vehicles[0]" in run.err and "60" in run.err
    run = rosefly("plan", workspace / "missing.toml")
    assert run.status == 2 and str(workspace / "missing.toml") in run.err
    blocker = workspace / "a_file"
    blocker.write_text("")
    run = rosefly("plan", SCENARIOS / "radar_symmetric.toml", "--curve", "--out", blocker)
    assert run.status == 2 and str(blocker) in run.err and "Traceback" not in run.err


# --- fly ----------------------------------------------------------------------------------------

def test_fly_json_is_what_the_log_holds(flown):
    out, logs = flown["json"], flown["logs"]
    log = logs / "radar_asymmetric_ov10.mcap"
    assert out["scenario"] == "radar_asymmetric_ov10" and out["log"] == str(log)
    (vehicle,) = out["vehicles"]
    assert vehicle["status"] == "arrived" and vehicle["guidance_law"] == "feedback"
    raw = check_report_against_log(vehicle, log)
    assert raw.metadata["flight_status"] == "complete" and raw.metadata["scenario"] == out["scenario"]
    assert raw.attachments["radar_asymmetric_ov10.toml"] == OV10.read_bytes()
    # The plan against the closed form: Ro = 8 km, Rf = 16 km, 30 deg: cot(phi) = (Rf/Ro)^3 = 8, and
    # J* = sin(phi) (cot(phi) + tan(phi)) / (3 Ro^3) = sqrt(65) / (24 Ro^3) by hand.
    best = radar_optimum((3000.0, 6000.0), (11000.0, 11856.406460551), (3000.0, -2000.0))
    assert best.cost == pytest.approx(math.sqrt(65.0) / (24.0 * 8000.0**3), rel=1e-12, abs=0.0)
    assert best.cost < vehicle["planned_cost"] < best.cost * (1.0 + 1e-6)  # polyline: observed 2.2e-8 above
    assert vehicle["planned_length"] == pytest.approx(best.length, rel=1e-12, abs=0.0)  # observed 1e-15
    assert math.degrees(raw.plans["OV10"].departure_course) == pytest.approx(math.degrees(math.atan(1 / 8)), abs=1e-9)
    # Arrived: the feedback law arrives within a metre (README; observed 0.49 m), having flown the
    # planned length (observed 0.1% longer) at about 90 m/s.
    assert vehicle["miss_distance"] < 1.0
    assert 1.0 < vehicle["flown_length"] / vehicle["planned_length"] < 1.002
    assert vehicle["flight_time"] == pytest.approx(vehicle["flown_length"] / 90.0, rel=0.01, abs=0.0)
    # The picture: a PNG of the flight (8 x 10 in at 100 dpi) with something drawn.
    assert out["png"] == str(log.with_suffix(".png")) and png_size(Path(out["png"])) == (800, 1000)
    assert drawn_fraction(Path(out["png"])) > 0.05


def test_fly_replay_writes_the_recording(flown):
    rrd = Path(flown["json"]["rrd"])
    assert rrd == flown["logs"] / "radar_asymmetric_ov10.rrd"
    check_recording(rrd, read_raw(flown["logs"] / "radar_asymmetric_ov10.mcap"))


def test_fly_that_misses_exits_1_with_a_table(workspace):
    """Capture radius 5 mm: the vehicle passes the goal 1.7 cm off and is reported as missed."""
    cwd = workspace / "missed"
    [scenario] = write_variants(cwd, "missed")
    run = rosefly("fly", scenario.name, "--replay", cwd=cwd)  # default --logs: logs/
    assert run.status == 1, run.err
    log = cwd / "logs" / "ov10_missed.mcap"
    [row] = parse_table(run.out, "vehicle", 1)
    assert row["status"] == "missed" and row["vehicle"] == "OV10" and row["law"] == "feedback"
    raw = read_raw(log)
    assert raw.metadata["status.OV10"] == "missed"
    states, plan = raw.states["OV10"], raw.plans["OV10"]
    goal = (11000.0, 11856.406460551)
    assert_printed(row["planned"], plan.cost, ".5g")
    assert_printed(row["planar"], chord_exposure(states["east"], states["north"], [{"kind": "radar", "east": 3000.0,
                                                                                     "north": -2000.0}]), ".5g")
    assert_printed(row["length_m"], plan.length, ".0f")
    assert_printed(row["flown_m"], np.hypot(np.diff(states["east"]), np.diff(states["north"])).sum(), ".0f")
    assert_printed(row["time_s"], states["time"][-1], ".1f")
    # Missed: nowhere within the 5 cm capture radius, and flown on past the closest approach.
    miss = chord_miss(states, goal)
    assert miss > 0.005
    assert_printed(row["miss_m"], miss, ".1f")
    assert chord_miss({k: v[-1:] for k, v in states.items()}, goal) > miss + 0.005
    assert run.out.splitlines()[-3:] == [f"log: {Path('logs') / log.name}",
                                         f"picture: {Path('logs') / 'ov10_missed.png'}",
                                         f"recording: {Path('logs') / 'ov10_missed.rrd'}"]
    check_recording(cwd / "logs" / "ov10_missed.rrd", raw)


def test_fly_bad_input_exits_2_with_the_file_named(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((SCENARIOS / "radar_symmetric.toml").read_text().replace("speed = 52.0 ", "speed = -5.0 "))
    run = rosefly("fly", bad, "--logs", tmp_path)
    assert run.status == 2 and str(bad) in run.err and "vehicles[0].speed" in run.err
    assert not list(tmp_path.glob("*.mcap"))
    unknown = tmp_path / "unknown.toml"
    unknown.write_text(OV10.read_text().replace('aircraft = "OV10"', 'aircraft = "Concorde"'))
    run = rosefly("fly", unknown, "--logs", tmp_path)
    assert run.status == 2 and "Concorde" in run.err and "c172x" in run.err  # lists the supported models
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    run = rosefly("fly", OV10, "--logs", blocker)
    assert run.status == 2 and str(blocker) in run.err and "Traceback" not in run.err


# --- batch --------------------------------------------------------------------------------------

def test_batch_json_is_the_summary_and_the_logs(batch):
    out, logs, cwd = batch["json"], batch["logs"], batch["cwd"]
    assert out == json.loads((logs / "summary.json").read_text())
    assert out["batch"]["scenarios"] == 2 and out["batch"]["failed"] == 0 and out["batch"]["jobs"] == 1
    assert 0.0 < out["batch"]["wall_time"] < 120.0
    entries = out["scenarios"]
    assert [e["file"] for e in entries] == ["scenarios/ov10_open_loop.toml", "scenarios/radar_asymmetric_ov10.toml"]
    laws = []
    for entry in entries:
        stem = Path(entry["file"]).stem
        assert entry["log"] == f"logs/batch/{stem}.mcap" and entry["error"] is None
        assert entry["png"] == f"logs/batch/{stem}.png" and png_size(cwd / entry["png"]) == (800, 1000)
        (vehicle,) = entry["vehicles"]
        with pytest.MonkeyPatch.context() as mp:  # paths are as the batch was given them: relative to its folder
            mp.chdir(cwd)
            raw = check_report_against_log(vehicle, Path(entry["log"]))
        assert raw.metadata["scenario"] == entry["scenario"]
        assert entry["rrd"] == f"logs/batch/{stem}.rrd"
        check_recording(cwd / entry["rrd"], raw)
        laws.append(vehicle["guidance_law"])
    assert laws == ["open-loop", "feedback"]
    # The open-loop law cannot null its drift: it arrives farther from the goal than the feedback law.
    assert entries[0]["vehicles"][0]["miss_distance"] > 10.0 * entries[1]["vehicles"][0]["miss_distance"]


def test_batch_csv_holds_the_same_values(batch):
    with (batch["logs"] / "summary.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    entries = batch["json"]["scenarios"]
    assert len(rows) == len(entries) == 2
    for row, entry in zip(rows, entries):
        (vehicle,) = entry["vehicles"]
        assert row["file"] == entry["file"] and row["scenario"] == entry["scenario"] and row["error"] == ""
        assert set(row) == {"file", "scenario", "error"} | set(vehicle)
        for key, value in vehicle.items():
            if isinstance(value, float):
                assert float(row[key]) == value, key  # repr round-trips a float exactly
            else:
                assert row[key] == str(value), key


def test_batch_report_shows_the_flights(batch):
    """The default report.md: a table row per vehicle with the logged ratio, and links that resolve."""
    report = batch["logs"] / "report.md"
    text = report.read_text()
    # stderr is not a terminal here: no progress display (tests/test_scheduler.py shows it on a terminal)
    assert "2/2" not in batch["run"].err and "\r" not in batch["run"].err
    lines = text.splitlines()
    header = next(line for line in lines if line.startswith("| scenario"))
    columns = [c.strip() for c in header.strip("|").split("|")]
    for entry in batch["json"]["scenarios"]:
        raw = read_raw(batch["cwd"] / entry["log"])
        states, plan = raw.states["OV10"], raw.plans["OV10"]
        row = next(line for line in lines if line.startswith(f"| [{entry['scenario']}]"))
        cells = dict(zip(columns, (c.strip() for c in row.strip("|").split("|"))))
        assert cells["status"] == raw.metadata["status.OV10"]
        assert_printed(cells["realised/planned"], states["exposure_planar"][-1] / plan.cost, ".4f")
        assert_printed(cells["flight time (s)"], states["time"][-1], ".1f")
    for link in re.findall(r"\]\(([^)#]+)\)", text):
        assert (report.parent / link).resolve().is_file(), link


def test_batch_with_a_broken_file_and_a_timeout_exits_1_without_report(workspace):
    folder = workspace / "failing" / "scenarios"
    [timeout] = write_variants(folder, "timeout")
    (folder / "broken.toml").write_text('name = "broken"\n')
    logs = workspace / "failing" / "logs"
    run = rosefly("batch", folder, "--jobs", "2", "--logs", logs, "--no-report")
    assert run.status == 1, run.err
    summary = json.loads((logs / "summary.json").read_text())
    assert summary["batch"]["jobs"] == 2 and summary["batch"]["failed"] == 2
    by_file = {Path(s["file"]).name: s for s in summary["scenarios"]}
    assert by_file["broken.toml"]["vehicles"] == [] and "world" in by_file["broken.toml"]["error"]
    (vehicle,) = by_file[timeout.name]["vehicles"]
    raw = check_report_against_log(vehicle, logs / "ov10_timeout.mcap")
    # Timed out at exactly 20 s: 100 ticks after the first, no tick late.
    assert vehicle["status"] == "timeout" and vehicle["flight_time"] == 20.0
    assert len(raw.states["OV10"]["time"]) == 101
    # The table: the flown vehicle's row, the broken file, the count; no report.
    [row] = parse_table(run.out, "scenario", 1)
    assert row["scenario"] == "ov10_timeout" and row["status"] == "timeout"
    assert_printed(row["time_s"], 20.0, ".1f")
    assert_printed(row["ratio"], vehicle["realised_planar"] / vehicle["planned_cost"], ".4f")
    assert_printed(row["miss_m"], vehicle["miss_distance"], ".1f")
    assert f"FAILED {folder / 'broken.toml'}: ScenarioError:" in run.out
    assert re.search(r"^2 scenarios, 2 not ok .* on 2 processes$", run.out, re.M)
    assert "report:" not in run.out and not (logs / "report.md").exists()
    with (logs / "summary.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert [Path(r["file"]).name for r in rows] == ["broken.toml", timeout.name]
    assert rows[0]["status"] == "" and rows[1]["status"] == "timeout" and float(rows[1]["flight_time"]) == 20.0


def test_batch_of_a_file_that_cannot_be_loaded_exits_1(workspace):
    """A scenario that fails is one outcome of the batch (status 1, like a vehicle that did not
    arrive), not bad input to the command (2): the batch goes on and writes its summaries."""
    folder = workspace / "only_broken"
    folder.mkdir()
    (folder / "broken.toml").write_text('name = "broken"\n')
    run = rosefly("batch", folder, "-j", "1", "--logs", folder / "logs")
    assert run.status == 1
    assert f"FAILED {folder / 'broken.toml'}: ScenarioError: {folder / 'broken.toml'}: world: missing" in run.out
    assert re.search(r"^1 scenarios, 1 not ok .* on 1 process$", run.out, re.M)
    assert f"report: {folder / 'logs' / 'report.md'}" in run.out and (folder / "logs" / "report.md").is_file()
    summary = json.loads((folder / "logs" / "summary.json").read_text())
    assert summary["batch"] == {**summary["batch"], "scenarios": 1, "failed": 1, "jobs": 1}


def test_batch_bad_input_exits_2(workspace):
    empty = workspace / "empty"
    empty.mkdir()
    run = rosefly("batch", empty, "--logs", workspace / "empty_logs")
    assert run.status == 2 and str(empty) in run.err and "no scenario files" in run.err
    run = rosefly("batch", workspace / "nowhere", "--logs", workspace / "empty_logs")
    assert run.status == 2 and "no such scenario file or folder" in run.err
    blocker = workspace / "batch_blocker"
    blocker.write_text("")
    run = rosefly("batch", OV10, "--logs", blocker)
    assert run.status == 2 and str(blocker) in run.err and "Traceback" not in run.err


def test_batch_gives_files_with_the_same_name_their_own_logs(tmp_path):
    from rosefly.sim.runs.batch import run_batch

    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        shutil.copy(OV10, tmp_path / sub / "same.toml")
    result = run_batch([tmp_path], jobs=2, logs_dir=tmp_path / "logs", pictures=False)
    assert result.ok
    logs = sorted(Path(o.log).name for o in result.outcomes)
    assert logs == ["a__same.mcap", "b__same.mcap"]


# --- replay -------------------------------------------------------------------------------------

def test_replay_next_to_the_log_and_to_output(flown, workspace):
    log = workspace / "replay" / "copy.mcap"
    log.parent.mkdir()
    shutil.copy(flown["logs"] / "radar_asymmetric_ov10.mcap", log)
    raw = read_raw(log)
    run = rosefly("replay", log)
    assert run.status == 0 and run.out == f"{log.with_suffix('.rrd')}\n"
    check_recording(log.with_suffix(".rrd"), raw)
    out = workspace / "replay" / "deeper" / "named.rrd"
    run = rosefly("replay", log, "-o", out)
    assert run.status == 0 and run.out == f"{out}\n"
    check_recording(out, raw)
    run = rosefly("replay", log, "--output", workspace / "replay" / "long.rrd")
    assert run.status == 0
    check_recording(workspace / "replay" / "long.rrd", raw)


def test_replay_bad_input_exits_2(workspace, flown):
    missing = workspace / "missing.mcap"
    run = rosefly("replay", missing)
    assert run.status == 2 and f"{missing}: no such flight log" in run.err
    junk = workspace / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    run = rosefly("replay", junk)
    assert run.status == 2 and str(junk) in run.err and not junk.with_suffix(".rrd").exists()
    log = flown["logs"] / "radar_asymmetric_ov10.mcap"
    before = log.read_bytes()
    run = rosefly("replay", log, "-o", log)
    assert run.status == 2 and "would overwrite the flight log" in run.err and log.read_bytes() == before


# --- figures ------------------------------------------------------------------------------------

FIGURE_SIZES = {  # px at 100 dpi: the sizes sim.figures draws them at, in the order it writes them
    "radar_paths.png": (1000, 900), "radar_r_max.png": (800, 550), "radar_length.png": (800, 550),
    "passive_paths.png": (1000, 900), "radar_versus_passive.png": (1300, 500),
    "constrained_paths.png": (1200, 700), "cost_length.png": (800, 550),
    "two_radar_decision.png": (1200, 500), "two_radar_classes.png": (1200, 500), "minimax_paths.png": (800, 550),
    "two_radar_off_edge.png": (900, 650), "voronoi_paths.png": (800, 800), "variable_end_paths.png": (1200, 600),
    "exposure_maximisation.png": (800, 550)}
FAMILY_COLOURS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40))  # tab: blue, orange, green, red


@pytest.mark.accept  # every figure of the dissertation drawn, 16 s: make accept (make test stays under 4 minutes)
def test_figures_are_written_with_content(workspace):
    out = workspace / "figures"
    run = rosefly("figures", "--out", out)
    assert run.status == 0, run.err
    assert run.out.splitlines() == [str(out / name) for name in FIGURE_SIZES]
    assert sorted(p.name for p in out.iterdir()) == sorted(FIGURE_SIZES)
    for name, size in FIGURE_SIZES.items():
        path = out / name
        assert png_size(path) == size, name
        assert 0.02 < drawn_fraction(path) < 0.6, name
    # The Rf/Ro = 1..4 families draw one curve per ratio, each in its colour.
    for name in ("radar_paths.png", "radar_r_max.png", "radar_length.png", "passive_paths.png"):
        rgb = pixels(out / name)
        for colour in FAMILY_COLOURS:
            assert colour_pixels(rgb, colour) > 100, (name, colour)
    # Different figures, not one drawn ten times.
    assert len({(out / name).read_bytes() for name in FIGURE_SIZES}) == len(FIGURE_SIZES)


# --- regress ------------------------------------------------------------------------------------

def test_regress_update_compare_and_regression(batch):
    cwd, summary = batch["cwd"], batch["logs"] / "summary.json"
    run = rosefly("regress", "--update", "base.json", summary, cwd=cwd)
    assert run.status == 0 and run.out.strip() == "wrote base.json: 2 scenarios, 2 vehicles"
    written = json.loads((cwd / "base.json").read_text())
    for entry in batch["json"]["scenarios"]:
        raw = read_raw(cwd / entry["log"])
        states = raw.states["OV10"]
        recorded = written["scenarios"][entry["file"]]["vehicles"]["OV10"]
        assert recorded["status"] == raw.metadata["status.OV10"] == "arrived"
        assert recorded["realised_planar"] == states["exposure_planar"][-1]
        assert recorded["realised_slant"] == states["exposure_slant"][-1]
        assert recorded["flight_time"] == states["time"][-1]
        assert recorded["miss_distance"] == entry["vehicles"][0]["miss_distance"]

    run = rosefly("regress", "base.json", summary, cwd=cwd)
    assert run.status == 0 and run.out.strip() == "no change: 2 scenarios, 2 vehicles against base.json"

    key = "scenarios/radar_asymmetric_ov10.toml"
    doctored = json.loads((cwd / "base.json").read_text())
    old = doctored["scenarios"][key]["vehicles"]["OV10"]["realised_planar"]
    doctored["scenarios"][key]["vehicles"]["OV10"]["realised_planar"] = old * 1.01
    (cwd / "doctored.json").write_text(json.dumps(doctored))
    run = rosefly("regress", "doctored.json", summary, cwd=cwd)
    assert run.status == 1
    [row] = [line.split() for line in run.out.splitlines() if line.startswith(key)]
    assert row[1:3] == ["OV10", "realised_planar"] and (row[-3], row[-1]) == ("better", "REGRESSION")
    # baseline and run printed to 10 digits
    assert float(row[3]) == pytest.approx(old * 1.01, rel=1e-9, abs=0.0)
    assert float(row[4]) == pytest.approx(old, rel=1e-9, abs=0.0)
    assert float(row[6]) == pytest.approx(1.0 / 1.01 - 1.0, rel=1e-3, abs=0.0)
    assert "REGRESSION: 1 problems (1 values beyond tolerance, 0 missing, 0 failed scenarios)" in run.out

    del doctored["scenarios"][key]
    doctored["scenarios"]["scenarios/ov10_open_loop.toml"]["vehicles"]["OV10"]["realised_planar"] *= 1.0000001
    (cwd / "one.json").write_text(json.dumps(doctored))
    run = rosefly("regress", "one.json", summary, cwd=cwd)
    assert run.status == 1 and f"NOT IN BASELINE {key}" in run.out
    [row] = [line.split() for line in run.out.splitlines() if line.startswith("scenarios/ov10_open_loop.toml")]
    assert row[2] == "realised_planar" and row[-1] == "ok"  # moved by 1e-7, within the 1e-6 tolerance
    assert "REGRESSION: 1 problems (0 values beyond tolerance, 1 missing, 0 failed scenarios)" in run.out

    doctored["version"] = 2
    (cwd / "bad.json").write_text(json.dumps(doctored))
    run = rosefly("regress", "bad.json", summary, cwd=cwd)
    assert run.status == 2 and run.err.startswith("rosefly: error: bad.json: version:") and run.out == ""
    run = rosefly("regress", "absent.json", summary, cwd=cwd)
    assert run.status == 2 and "absent.json" in run.err and "--update" in run.err


def test_regress_flies_with_jobs_and_logs(batch):
    """``regress --update B PATH -j 1 --logs DIR`` flies the scenario into DIR; the same flight then
    matches the batch's (flights are deterministic)."""
    cwd = batch["cwd"]
    run = rosefly("regress", "--update", "flown.json", "scenarios/radar_asymmetric_ov10.toml", "-j", "1",
                  "--logs", "logs/regress_here", cwd=cwd)
    assert run.status == 0, run.err
    logs = cwd / "logs" / "regress_here"
    assert json.loads((logs / "summary.json").read_text())["batch"]["jobs"] == 1
    states = read_raw(logs / "radar_asymmetric_ov10.mcap").states["OV10"]
    recorded = json.loads((cwd / "flown.json").read_text())["scenarios"]["scenarios/radar_asymmetric_ov10.toml"]
    assert recorded["vehicles"]["OV10"]["realised_planar"] == states["exposure_planar"][-1]
    run = rosefly("regress", "flown.json", batch["logs"] / "summary.json", cwd=cwd)
    assert run.status == 1 and "NOT IN BASELINE scenarios/ov10_open_loop.toml" in run.out
    assert "REGRESSION" in run.out and "values moved" not in run.out


# --- usage errors, in-process -------------------------------------------------------------------

@pytest.mark.parametrize(("argv", "message"), [
    ([], "the following arguments are required: command"),
    (["nonsense"], "invalid choice: 'nonsense'"),
    (["plan"], "the following arguments are required: scenario"),
    (["plan", "a.toml", "--bogus"], "unrecognized arguments: --bogus"),
    (["fly"], "the following arguments are required: scenario"),
    (["fly", "a.toml", "--logs"], "argument --logs: expected one argument"),
    (["fly", "a.toml", "--replay=yes"], "argument --replay: ignored explicit argument 'yes'"),
    (["batch", "-j", "two"], "argument -j/--jobs: must be a whole number >= 1, got 'two'"),
    (["batch", "--no-report=yes"], "argument --no-report: ignored explicit argument 'yes'"),
    (["replay"], "the following arguments are required: log"),
    (["replay", "a.mcap", "-o"], "argument -o/--output: expected one argument"),
    (["figures", "extra"], "unrecognized arguments: extra"),
    (["regress"], "the following arguments are required: baseline"),
    (["regress", "b.json", "--jobs", "1.5"], "argument -j/--jobs: must be a whole number >= 1, got '1.5'"),
])
def test_usage_errors_exit_2(argv, message):
    run = rosefly(*argv)
    assert run.status == 2 and run.out == "" and "usage: rosefly" in run.err and message in run.err


@pytest.mark.parametrize(("command", "options"), [
    ("plan", ["--candidates", "--json", "--curve", "--out OUT"]),
    ("fly", ["--json", "--logs LOGS", "--replay"]),
    ("batch", ["-j JOBS, --jobs JOBS", "--json", "--logs LOGS", "--replay", "--no-report", "--resume"]),
    ("replay", ["-o OUTPUT, --output OUTPUT", "--spawn"]),
    ("figures", ["--out OUT"]),
    ("regress", ["--update", "-j JOBS, --jobs JOBS", "--logs LOGS"]),
])
def test_help_lists_every_option(command, options):
    """``rosefly COMMAND --help`` exits 0 listing exactly the options this module runs."""
    run = rosefly(command, "--help")
    assert run.status == 0 and run.out.startswith(f"usage: rosefly {command}")
    listed = re.findall(r"^  (-[^ ].*?)(?:  |$)", run.out, re.M)
    assert sorted(listed) == sorted(["-h, --help"] + options)


HEAVY = ("rerun", "matplotlib", "jsbsim")
"""What the commands that do not fly, draw or replay must not import."""


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["plan", str(OV10)], ["plan", str(OV10), "--json"]])
def test_help_and_plan_load_neither_jsbsim_rerun_nor_matplotlib(argv, tmp_path):
    """In a fresh interpreter: ``main`` run, then the heavy packages looked up in ``sys.modules``."""
    code = ("import sys\nfrom rosefly.sim.cli import main\n"
            "try:\n    status = main(sys.argv[1:])\nexcept SystemExit as exc:\n    status = exc.code\n"
            f"print('loaded:', sorted(m for m in {HEAVY!r} if m in sys.modules), 'status:', status)\n")
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=REPO,
                          env=console_env(tmp_path), timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "loaded: [] status: 0"
    if argv[-1] == "--json":
        assert json.loads(done.stdout.rsplit("\n", 2)[0])[0]["method"] == "closed-form"


def test_the_package_imports_nothing_heavy_until_a_name_is_used(tmp_path):
    code = ("import sys\nimport rosefly.sim as sim\nfrom rosefly.sim.logs import summary\n"
            f"print(sorted(m for m in {HEAVY + ('foxglove', 'mcap', 'scipy')!r} if m in sys.modules))\n"
            "sim.load_scenario\nprint(sorted(m for m in ('rerun', 'matplotlib') if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                          env=console_env(tmp_path), timeout=120, check=True)
    assert done.stdout.splitlines() == ["[]", "[]"]


# --- the installed console script ---------------------------------------------------------------

@pytest.fixture(scope="module")
def console(workspace: Path, flown: dict[str, Any], batch: dict[str, Any]) -> dict[str, subprocess.CompletedProcess]:
    """Real ``rosefly`` processes, started together (each spends about a second importing)."""
    tmp = workspace / "console"
    tmp.mkdir()
    [timeout] = write_variants(tmp, "timeout")
    (tmp / "empty").mkdir()
    (tmp / "a_file").write_text("")
    log = flown["logs"] / "radar_asymmetric_ov10.mcap"
    shutil.copy(log, tmp / "spawn.mcap")
    assert rosefly("regress", "--update", tmp / "b.json", batch["logs"] / "summary.json", cwd=batch["cwd"]).status == 0
    base = json.loads((tmp / "b.json").read_text())
    base["scenarios"]["scenarios/ov10_open_loop.toml"]["vehicles"]["OV10"]["flight_time"] += 1.0
    (tmp / "moved.json").write_text(json.dumps(base))
    commands = {  # one process per exit status of each command (usage errors: argparse, the same for all)
        "no_command": [],
        "plan": ["plan", SCENARIOS / "radar_symmetric.toml", "--json"],
        "fly_timeout": ["fly", timeout, "--json", "--logs", tmp / "logs"],
        "batch_empty": ["batch", tmp / "empty", "--logs", tmp / "batch_logs"],
        "replay_spawn": ["replay", tmp / "spawn.mcap", "--spawn"],
        "figures_blocked": ["figures", "--out", tmp / "a_file"],
        "regress_moved": ["regress", tmp / "moved.json", batch["logs"] / "summary.json"],
    }
    env = console_env(tmp)
    started = {name: subprocess.Popen([str(SCRIPT), *map(str, argv)], cwd=batch["cwd"], env=env, text=True,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE)
               for name, argv in commands.items()}
    done = {}
    for name, process in started.items():
        out, err = process.communicate(timeout=120)
        done[name] = subprocess.CompletedProcess(process.args, process.returncode, out, err)
    return done


def test_console_usage_error_exit_2(console):
    done = console["no_command"]
    assert done.returncode == 2 and done.stdout == ""
    # argparse wraps the usage line once the commands are many: compare it with its whitespace joined
    assert "usage: rosefly [-h] [--version] {plan,fly,batch,campaign,replay,figures,regress,export,rendezvous} ..." in " ".join(
        done.stderr.split())
    assert "the following arguments are required: command" in done.stderr


def test_console_plan_exit_0(console):
    done = console["plan"]
    assert done.returncode == 0 and done.stderr == ""
    [row] = json.loads(done.stdout)
    assert row["cost"] * 1e4**3 == pytest.approx(0.615920, abs=1e-6)  # Table 5.1
    assert row["length"] / 1e4 == pytest.approx(1.322899, abs=1e-6)


def test_console_fly_timeout_exit_1(console):
    done = console["fly_timeout"]
    assert done.returncode == 1, done.stderr
    out = json.loads(done.stdout)
    (vehicle,) = out["vehicles"]
    assert vehicle["status"] == "timeout" and vehicle["flight_time"] == 20.0 and out["rrd"] is None
    raw = check_report_against_log(vehicle, Path(out["log"]))
    assert raw.metadata["status.OV10"] == "timeout" and len(raw.states["OV10"]["time"]) == 101


def test_console_errors_exit_2_without_traceback(console, workspace):
    tmp = workspace / "console"
    for name, needle in (("batch_empty", f"{tmp / 'empty'}: no scenario files"),
                         ("replay_spawn", "cannot open the Rerun viewer: no display"),
                         ("figures_blocked", str(tmp / "a_file"))):
        done = console[name]
        # Matplotlib's one-off notice on a machine without its font cache is not ours: leave it out.
        lines = [line for line in done.stderr.splitlines() if not line.startswith("Matplotlib is building")]
        assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("rosefly: error: "), name
        assert needle in lines[0] and "Traceback" not in done.stderr and done.stdout == "", name
    assert not (tmp / "spawn.rrd").exists()  # --spawn without a display fails before writing anything
    assert not (tmp / "batch_logs").exists()


def test_console_regress_exit_1(console):
    done = console["regress_moved"]
    assert done.returncode == 1, done.stderr
    [row] = [line.split() for line in done.stdout.splitlines() if line.startswith("scenarios/ov10_open_loop.toml")]
    assert row[1:3] == ["OV10", "flight_time"] and (row[-3], row[-1]) == ("shorter", "REGRESSION")
    assert float(row[5]) == pytest.approx(-1.0, abs=1e-9)  # the run is 1 s shorter than the doctored baseline


# --- plan and fly plan a file the same way ----------------------------------------------------------

@pytest.mark.parametrize("name", ["rendezvous_two_ship", "rendezvous_four_around_radar"])  # (three_two_radars: 7 s)
def test_plan_prints_the_plans_that_fly_flies(name):
    """A rendezvous's vehicles fly the coordinated plans (one length each for one arrival time):
    `rosefly plan` printed each vehicle's own optimum instead (13229.0 and 11876.4 m for the two
    ships, which fly 12543.77 m each). Both now plan through sim.missions.plan_scenario."""
    from rosefly.sim.missions import plan_scenario
    from rosefly.sim.scenario import load_scenario

    path = SCENARIOS / f"{name}.toml"
    run = rosefly("plan", path, "--json")
    assert run.status == 0, run.err
    rows = json.loads(run.out)
    flown = plan_scenario(load_scenario(path))
    assert [r["length"] for r in rows] == [t.plan.length for t in flown]
    assert [r["cost"] for r in rows] == [t.plan.cost for t in flown]
    assert all(r["scheduled_arrival"] == rows[0]["scheduled_arrival"] for r in rows)  # one arrival time


def test_plan_and_fly_report_the_same_planned_lengths_and_costs(workspace):
    path = SCENARIOS / "rendezvous_two_ship.toml"
    planned = json.loads(rosefly("plan", path, "--json").out)
    flown = rosefly("fly", path, "--json", "--logs", workspace / "logs")
    assert flown.status == 0, flown.err
    vehicles = json.loads(flown.out)["vehicles"]
    assert [v["planned_length"] for v in vehicles] == [r["length"] for r in planned]
    assert [v["planned_cost"] for v in vehicles] == [r["cost"] for r in planned]
    # 12543.77 m each: the same length for the same speed and arrival time, each met by its
    # constrained plan within the plans' constraint tolerance (observed 3.1e-11 apart)
    assert planned[0]["length"] == pytest.approx(planned[1]["length"], rel=CONSTRAINT_TOLERANCE, abs=0.0)
