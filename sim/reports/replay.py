"""Replay a flight log into a Rerun recording (.rrd) that opens laid out and ready to read.

The recording holds one flight on a ``sim_time`` duration timeline (simulation seconds; the
wall-clock log-time timeline is switched off) with every time series sent as columns (one
``send_columns`` call per entity: row-by-row logging is about a hundred times slower). Entities:

``world``
    East-north-up frame, metres, z up.
``world/threats/<i>``
    A marker per threat; ``world/threats/<i>/rings/<vehicle>`` the ground rings where the
    threat's exposure rate equals that vehicle's planned mean rate (``plan.cost / plan.length``)
    and ten times it.
``world/vehicles/<vehicle>/plan``, ``.../track``
    Planned path (at the starting altitude) and flown track, static line strips.
``world/vehicles/<vehicle>/position``
    Flown position over time, one point per logged step.
``world/vehicles/<vehicle>/aircraft``
    Pose over time (Transform3D columns: ENU translation, body-to-ENU quaternion) carrying a
    small box and a nose arrow scaled to the scene.
``plots/<panel>/<vehicle>/<series>``
    Time series: cumulative exposure (flown planar and slant, and planned at the same arc length),
    exposure rate, course and course command (deg), bank (deg), altitude (m), airspeed (m/s).
``scenario``
    The scenario file and the flight's statuses, a Markdown text document.

Nothing is spawned or served while writing: the recording stream is private (never the global
one) and only saves to a file. ``replay(..., spawn=True)`` afterwards opens the file in a local
viewer, with Rerun's usage analytics off.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
import sys
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from ..logs.files import atomic_output
from ..logs.reader import FlightLog, VehicleTrack, read_flight_log
from .overlays import RING_RATE_FACTORS, planned_exposure_at, threat_rings

__all__ = [
    "APPLICATION_ID", "TIMELINE", "PLOT_PANELS", "ReplayError",
    "replay", "write_recording", "recording_id", "body_quaternions", "vehicle_entity", "plot_entity",
]

APPLICATION_ID = "rosefly"
"""Rerun application id of every replay."""

TIMELINE = "sim_time"
"""Name of the duration timeline: simulation time, s."""

PLOT_PANELS: tuple[tuple[str, str], ...] = (
    ("exposure", "Cumulative exposure"),
    ("exposure_rate", "Exposure rate (per m of path)"),
    ("course", "Course and command (deg)"),
    ("bank", "Bank (deg)"),
    ("altitude", "Altitude (m)"),
    ("airspeed", "True airspeed (m/s)"),
)
"""Time-series panels, ``(name under plots/, title)``, top to bottom in the default layout."""

_SCENE_FRACTION = 0.012  # aircraft box length as a fraction of the scene's extent (visible at any zoom-out)
_COLOURS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189), (140, 86, 75), (227, 119, 194))
_PLANNED_COLOUR = (150, 150, 150)
_THREAT_COLOURS = {"radar": (214, 39, 40), "passive": (188, 189, 34)}


class ReplayError(RuntimeError):
    """A replay that cannot be made or shown (e.g. no display for the viewer)."""


# --- names --------------------------------------------------------------------------------------

def vehicle_entity(vehicle: str, part: str) -> str:
    """Entity path of a vehicle's 3D ``part`` (``plan``, ``track``, ``position``, ``aircraft``)."""
    return f"world/vehicles/{vehicle}/{part}"


def plot_entity(panel: str, vehicle: str, series: str | None = None) -> str:
    """Entity path of a time series: ``plots/<panel>/<vehicle>[/<series>]``."""
    return f"plots/{panel}/{vehicle}" + (f"/{series}" if series else "")


def recording_id(log_path: Path) -> str:
    """Deterministic recording id of a log: a UUID made from the SHA-256 of its bytes.

    Replaying the same log twice gives the same id, so the viewer treats them as one recording.
    """
    digest = hashlib.sha256()
    with open(log_path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return str(uuid.UUID(bytes=digest.digest()[:16]))


# --- geometry -----------------------------------------------------------------------------------

def body_quaternions(heading: np.ndarray, pitch: np.ndarray, bank: np.ndarray) -> np.ndarray:
    """Body-to-ENU rotations ``(x, y, z, w)``, shape (N, 4), for body axes x forward, y left, z up.

    The same rotation as :func:`rosefly.sim.logs.writer.attitude_quaternion` (intrinsic z-y-x: yaw
    ``pi/2 - heading``, then ``-pitch``, then ``+bank``), vectorised. Inputs in rad; non-finite
    attitudes give the identity so that a diverged step still has a valid transform.
    """
    angles = np.column_stack([0.5 * math.pi - np.asarray(heading, dtype=float),
                              -np.asarray(pitch, dtype=float), np.asarray(bank, dtype=float)])
    finite = np.all(np.isfinite(angles), axis=1)
    angles[~finite] = 0.0
    quaternions = Rotation.from_euler("ZYX", angles).as_quat()
    quaternions[~finite] = (0.0, 0.0, 0.0, 1.0)
    return quaternions


def _unwrapped_degrees(course: np.ndarray, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Course unwrapped (no 360 deg jumps) and the command expressed next to it, deg."""
    finite = np.isfinite(course)
    unwrapped = np.full_like(course, np.nan)
    unwrapped[finite] = np.unwrap(course[finite])
    offset = (command - course + math.pi) % (2.0 * math.pi) - math.pi
    return np.degrees(unwrapped), np.degrees(unwrapped + offset)


def _scene_extent(log: FlightLog) -> float:
    """Largest planar extent of threats, plans and tracks, m (at least 1 km)."""
    points = [np.array([[t.east, t.north] for t in log.threats]).reshape(-1, 2)]
    for track in log.vehicles.values():
        if track.plan is not None:
            points.append(track.plan.path)
        points.append(np.column_stack([track.states["east"], track.states["north"]]))
    stacked = np.concatenate(points)
    stacked = stacked[np.all(np.isfinite(stacked), axis=1)]
    if len(stacked) == 0:
        return 1000.0
    return max(1000.0, float(np.max(np.ptp(stacked, axis=0))))


# --- recording ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Series:
    panel: str
    series: str | None
    values: np.ndarray
    label: str


def _vehicle_series(track: VehicleTrack) -> list[_Series]:
    s = track.states
    name = track.name
    course, command = _unwrapped_degrees(s["course"], s["course_command"])
    series = [
        _Series("exposure", "flown", s["exposure_planar"], f"{name} flown (planar)"),
        _Series("exposure", "flown_slant", s["exposure_slant"], f"{name} flown (slant range)"),
    ]
    if track.plan is not None:
        series.append(_Series("exposure", "planned", planned_exposure_at(track.plan, s["arc_length"]),
                              f"{name} planned at the flown arc length"))
    series += [
        _Series("exposure_rate", None, s["exposure_rate"], f"{name} exposure rate"),
        _Series("course", "course", course, f"{name} course"),
        _Series("course", "command", command, f"{name} course command"),
        _Series("bank", None, np.degrees(s["bank"]), f"{name} bank"),
        _Series("altitude", None, s["up"], f"{name} altitude"),
        _Series("airspeed", None, s["airspeed"], f"{name} airspeed"),
    ]
    return series


def _log_threats(rec: rr.RecordingStream, log: FlightLog) -> None:
    for i, threat in enumerate(log.threats):
        colour = _THREAT_COLOURS.get(threat.kind, (0, 0, 0))
        path = f"world/threats/{i}"
        rec.log(path, rr.Points3D([[threat.east, threat.north, threat.up]], radii=[-8.0], colors=[colour],
                                  labels=[f"{threat.kind} {i} (power {threat.power:g})"]), static=True)
        for vehicle, track in log.vehicles.items():
            if track.plan is None:
                continue
            rings = threat_rings(threat, track.plan)
            if rings:
                rec.log(f"{path}/rings/{vehicle}",
                        rr.LineStrips3D([ring for _, ring in rings], colors=[colour], radii=[-1.0],
                                        labels=[f"{vehicle}: {f:g} x mean planned rate, r = {r / 1000:.2f} km"
                                                for f, (r, _) in zip(RING_RATE_FACTORS, rings)]),
                        static=True)


def _log_vehicle(rec: rr.RecordingStream, track: VehicleTrack, colour: tuple[int, int, int],
                 box_length: float) -> None:
    s = track.states
    steps = len(s["time"])
    name = track.name
    if track.plan is not None and len(track.plan.path) >= 2:
        altitude = float(s["up"][0]) if steps and math.isfinite(s["up"][0]) else 0.0
        plan_points = np.column_stack([track.plan.path, np.full(len(track.plan.path), altitude)])
        rec.log(vehicle_entity(name, "plan"),
                rr.LineStrips3D([plan_points], colors=[_PLANNED_COLOUR], radii=[-1.5],
                                labels=[f"{name} plan ({track.plan.method})"]), static=True)
    if steps == 0:
        return
    positions = np.column_stack([s["east"], s["north"], s["up"]])
    finite = np.all(np.isfinite(positions), axis=1)
    if np.count_nonzero(finite) >= 2:
        rec.log(vehicle_entity(name, "track"),
                rr.LineStrips3D([positions[finite]], colors=[colour], radii=[-2.0], labels=[f"{name} flown"]),
                static=True)
    # Whole nanoseconds, rounded as the log's own message times are: Rerun truncates float seconds,
    # which put 7.4 s (7.3999999999999995 in binary) at 7.399999999 s.
    times = rr.TimeColumn(TIMELINE, duration=np.round(s["time"] * 1e9).astype("timedelta64[ns]"))
    rec.send_columns(vehicle_entity(name, "position"), indexes=[times],
                     columns=rr.Points3D.columns(positions=positions))
    rec.log(vehicle_entity(name, "position"), rr.Points3D.from_fields(colors=[colour], radii=[-4.0]),
            static=True)
    aircraft = vehicle_entity(name, "aircraft")
    rec.send_columns(aircraft, indexes=[times], columns=rr.Transform3D.columns(
        translation=np.where(finite[:, None], positions, 0.0),
        quaternion=body_quaternions(s["heading"], s["pitch"], s["bank"])))
    # Body axes: x forward, y left, z up; a flat box with an arrow off the nose.
    half = 0.5 * box_length
    rec.log(aircraft, rr.Boxes3D(half_sizes=[[half, 0.6 * half, 0.15 * half]], colors=[colour],
                                 fill_mode=rr.components.FillMode.Solid), static=True)
    rec.log(f"{aircraft}/nose", rr.Arrows3D(origins=[[half, 0.0, 0.0]], vectors=[[1.5 * box_length, 0.0, 0.0]],
                                             colors=[colour]), static=True)
    for item in _vehicle_series(track):
        path = plot_entity(item.panel, name, item.series)
        rec.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=item.values))
        planned = item.series == "planned" or item.series == "command"
        rec.log(path, rr.SeriesLines(names=[item.label], colors=[_PLANNED_COLOUR if planned else colour],
                                     widths=[1.5 if planned else 2.0]), static=True)


def _scenario_document(log: FlightLog) -> str:
    lines = [f"# {log.scenario_name}", "",
             f"Flight status: **{log.metadata.get('flight_status', 'unknown')}**"]
    if log.metadata.get("error"):
        lines.append(f"Error: `{log.metadata['error']}`")
    lines.append("")
    for vehicle, track in log.vehicles.items():
        status = log.statuses.get(vehicle, "unknown")
        if track.plan is not None and len(track.states["time"]):
            flown = float(track.states["exposure_planar"][-1])
            lines.append(f"- {vehicle}: {status}; planned exposure {track.plan.cost:.4g}, "
                         f"flown {flown:.4g} (ratio {track.realised_ratio:.4f}), plan {track.plan.method}, "
                         f"{track.plan.length / 1000:.3f} km")
        else:
            lines.append(f"- {vehicle}: {status}")
    lines += ["", f"Log: `{log.path.name}`", "", "```toml", log.scenario_text.rstrip("\n"), "```", ""]
    return "\n".join(lines)


def _blueprint() -> rrb.Blueprint:
    plots = [rrb.TimeSeriesView(origin=f"plots/{panel}", name=title) for panel, title in PLOT_PANELS]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin="world", name="World (east, north, up; m)"),
                         rrb.TextDocumentView(origin="scenario", name="Scenario"),
                         row_shares=[4, 1]),
            rrb.Vertical(*plots),
            column_shares=[3, 2]),
        rrb.TimePanel(timeline=TIMELINE, expanded=True),
        collapse_panels=False)


def write_recording(log: FlightLog, out: Path, *, rec_id: str | None = None) -> Path:
    """Write an already-read flight log as a Rerun recording at ``out``.

    Parameters
    ----------
    log : FlightLog
        From :func:`rosefly.sim.logs.reader.read_flight_log`.
    out : pathlib.Path
        The .rrd file to write (parent directories are created; an existing file is replaced
        once the new one is complete: it is written to ``<out>.partial`` and renamed).
    rec_id : str, optional
        Recording id; by default :func:`recording_id` of ``log.path``.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    out = Path(out)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=rec_id or recording_id(log.path))
    # Recorded in memory and written by us: Rerun's file sink only logs a failed write, which
    # left a truncated .rrd under its final name on a full disk.
    memory = rec.memory_recording()
    try:
        rr.set_log_time_enabled(False, recording=rec)
        rec.send_blueprint(_blueprint(), make_active=True, make_default=True)
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("scenario", rr.TextDocument(_scenario_document(log), media_type=rr.MediaType.MARKDOWN),
                static=True)
        _log_threats(rec, log)
        box_length = _SCENE_FRACTION * _scene_extent(log)
        for i, track in enumerate(log.vehicles.values()):
            _log_vehicle(rec, track, _COLOURS[i % len(_COLOURS)], box_length)
        rec.flush()
        data = memory.drain_as_bytes()
    finally:
        rec.disconnect()
    with atomic_output(out) as stream:  # out.partial, renamed when complete
        stream.write(data)
    return out


def _open_viewer(path: Path, environ: Mapping[str, str]) -> subprocess.Popen:
    if not (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        raise ReplayError(f"cannot open the Rerun viewer for {path}: no display (neither DISPLAY nor "
                          "WAYLAND_DISPLAY is set); the recording was written, open it where a display exists "
                          f"with `rerun {path}`")
    executable = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if executable is None:
        raise ReplayError(f"cannot open the Rerun viewer for {path}: the `rerun` command (rerun-sdk) is not "
                          "installed")
    env = dict(environ)
    env.setdefault("CI", "1")  # Rerun writes and sends no usage analytics when CI is set
    # The viewer always runs a local server for SDKs; keep it off other interfaces.
    return subprocess.Popen([executable, "--bind", "127.0.0.1", str(path)], env=env,
                            stdin=subprocess.DEVNULL, start_new_session=True)


def replay(log_path: Path, out: Path | None = None, *, spawn: bool = False) -> Path:
    """Replay a flight log into a Rerun recording.

    Parameters
    ----------
    log_path : pathlib.Path
        An MCAP flight log written by :class:`rosefly.sim.logs.writer.FlightLogWriter`.
    out : pathlib.Path, optional
        The .rrd to write; by default next to the log with the same stem (``x.mcap`` -> ``x.rrd``).
    spawn : bool
        After writing, open the recording in a Rerun viewer (needs ``DISPLAY`` or
        ``WAYLAND_DISPLAY``; the viewer is started detached with analytics off).

    Returns
    -------
    pathlib.Path
        The recording written.

    Raises
    ------
    sim.logs.schema.FlightLogError
        The log is missing, damaged or not a flight log.
    ReplayError
        ``spawn`` without a display, or ``out`` equal to the log itself.
    """
    log_path = Path(log_path)
    target = Path(out) if out is not None else log_path.with_suffix(".rrd")
    if target.resolve() == log_path.resolve():
        raise ReplayError(f"the recording {target} would overwrite the flight log; choose another out path")
    if target.is_dir():  # bad input (exit 2), not a failed write
        raise ReplayError(f"the recording {target} is a folder; give the .rrd file to write, e.g. "
                          f"{target / log_path.with_suffix('.rrd').name}")
    if spawn and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):  # fail before the work
        raise ReplayError(f"cannot open the Rerun viewer: no display (neither DISPLAY nor WAYLAND_DISPLAY is "
                          f"set); nothing was written. Run without --spawn to write {target}, and open it "
                          "where a display exists")
    log = read_flight_log(log_path)
    write_recording(log, target)
    if spawn:
        _open_viewer(target, os.environ)
    return target
