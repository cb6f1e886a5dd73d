"""Writing MCAP flight logs: one file per flight, written during the flight.

The format is :mod:`.schema`'s. Files are written with foxglove-sdk's MCAP writer (Rust: it logs a
message in about half the time of the pure-Python ``mcap`` writer, the largest cost of a guidance
tick). Message log and publish times are simulation time in ns, never the wall clock, so the
same inputs give byte-identical files. A log is written to ``<final>.partial`` (locked while open,
see :mod:`.files`) and only renamed to its final name once it is complete and synced; a flight
that raises still gets a complete log saying it failed. Every CRC of the format is written. The
bytes go through a file object of ours, so that a failed write (a full disk) raises an
:class:`~.files.OutputError` at the next :meth:`FlightLogWriter.log_state` and stops the flight.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import BinaryIO

import foxglove
import numpy as np
from foxglove.mcap import MCAPWriteOptions
from foxglove.messages import FrameTransform, GeoJson, LocationFix
from mcap_protobuf.schema import build_file_descriptor_set

from rosefly.guidance import Plan, Threat

from .encoding import LocationEncoder, StateEncoder, TransformEncoder, attitude_quaternions, timestamp_bytes
from .files import discard_partial, open_partial, output_error
from .schema import (ERROR_KEY, FLIGHT_STATUS_KEY, LOOP_FIELDS, MAP_TOPICS, METADATA_NAME, NS_PER_S, RESERVED_KEYS, SCENARIO_FILE_KEY,
                     SCENARIO_KEY, SCENARIO_MEDIA_TYPE, STATE_FIELDS, STATUS_PREFIX, THREATS_TOPIC, WORLD_FRAME,
                     FlightLogError, location_topic, message_types, partial_path, plan_topic, replan_topic,
                     replan_type, state_topic, transform_topic)

__all__ = ["FlightLogWriter", "attitude_quaternion"]

_VEHICLE_NAME = re.compile(r"[A-Za-z0-9_.\-]+")
# Chunks of 64 KiB (uncompressed, about 50 s of one vehicle at 5 Hz): a flight killed mid-way
# leaves a .partial whose complete chunks can be recovered, and a full disk is found at the next
# chunk. Every CRC is written (the reader checks them all); one compression thread keeps the
# bytes reproducible.
_WRITE_OPTIONS = MCAPWriteOptions(compression_threads=0, chunk_size=64 * 1024, calculate_chunk_crcs=True,
                                  calculate_data_section_crc=True, calculate_summary_section_crc=True,
                                  calculate_attachment_crcs=True)
_LOCATION_SCHEMA = LocationFix.get_schema()
_TRANSFORM_SCHEMA = FrameTransform.get_schema()
# columns of a state row: the location fix's latitude, longitude, altitude (= up), and the attitude
_LOCATION_COLUMNS = [LOOP_FIELDS.index(name) for name in ("latitude", "longitude", "up")]
_HEADING, _PITCH, _BANK = (LOOP_FIELDS.index(name) for name in ("heading", "pitch", "bank"))
_VehicleChannels = tuple  # (log methods, encoders, [last time ns, its display period, held display]) of one vehicle
DISPLAY_PERIOD = 1.0
"""Time between a vehicle's location fixes and frame transforms, s (the first state of every second,
and the last state): what Foxglove's map and 3D panels draw (the 3D panel interpolates transforms
between them), while every state is in the state messages. Display messages at every tick cost a
5 Hz flight 2-9 us of CPU a tick more (two SDK calls and their encoding; passive_90, 9 interleaved
pairs: 2.3 us between the medians, 9.3 us the median of the pairs' differences)."""
DISPLAY_PERIOD_NS = round(DISPLAY_PERIOD * NS_PER_S)


# --- geometry -----------------------------------------------------------------------------------

def attitude_quaternion(heading: float, pitch: float, bank: float) -> tuple[float, float, float, float]:
    """Body-to-ENU rotation as a unit quaternion ``(x, y, z, w)``.

    Parameters
    ----------
    heading : float
        True heading, rad clockwise from north.
    pitch : float
        Pitch, rad, positive nose up.
    bank : float
        Bank, rad, positive right wing down.

    Returns
    -------
    tuple of float
        The rotation of body axes (x forward, y left, z up) into the ENU world frame.

    Notes
    -----
    Intrinsic z-y-x rotation: yaw ``pi/2 - heading`` about up (heading is clockwise from north,
    ENU yaw anticlockwise from east), then ``-pitch`` about the left wing (a positive rotation
    about y lowers the nose), then ``+bank`` about the nose (raises the left wing).
    """
    half_yaw, half_pitch, half_roll = 0.5 * (0.5 * math.pi - heading), -0.5 * pitch, 0.5 * bank
    cy, sy = math.cos(half_yaw), math.sin(half_yaw)
    cp, sp = math.cos(half_pitch), math.sin(half_pitch)
    cr, sr = math.cos(half_roll), math.sin(half_roll)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def _time_ns(t: float, what: str) -> int:
    if not (math.isfinite(t) and t >= 0.0):
        raise FlightLogError(f"{what}: time must be a finite number of seconds >= 0, got {t!r}")
    return round(t * NS_PER_S)


@functools.cache  # looked up once per process: importlib.metadata reads files (2 ms a flight)
def _package_version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


class _Sink:
    """The file object the MCAP writer writes through: records the first failed write and then
    drops the bytes (the writer must not print a warning per message; the flight stops instead).

    Parameters
    ----------
    stream : BinaryIO
        The open ``.partial`` file.
    """

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream
        self.error: OSError | None = None
        # Where the writer believes it is, bytes: after a failure the file cannot say (the
        # writer checks the positions it is given and would panic on a wrong one).
        self.position = 0

    def write(self, data: bytes) -> int:
        if self.error is None:
            try:
                view = memoryview(data)
                while view:  # a raw (unbuffered) file may write short
                    written = self.stream.write(view)
                    view = view[len(view) if written is None else written:]
            except OSError as exc:
                self.error = exc
        self.position += len(data)
        return len(data)

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        if whence == os.SEEK_CUR and offset == 0:
            return self.position
        if self.error is None:
            try:
                self.position = self.stream.seek(offset, whence)
                return self.position
            except OSError as exc:
                self.error = exc
        self.position = offset if whence == os.SEEK_SET else self.position + offset
        return self.position

    def flush(self) -> None:
        if self.error is None:
            try:
                self.stream.flush()
            except OSError as exc:
                self.error = exc


def _candidate_fields(plan: Plan) -> dict[str, list]:
    """The plan message's candidate fields: every candidate's cost, length, size, vertices and class."""
    candidates = tuple(plan.candidates)
    def sides(c: Plan, side: str) -> str:
        return "" if c.homotopy is None else ",".join(str(i) for i in getattr(c.homotopy, side))
    return {"candidate_costs": [float(c.cost) for c in candidates],
            "candidate_lengths": [float(c.length) for c in candidates],
            "candidate_sizes": [int(c.path.shape[0]) for c in candidates],
            "candidate_east": [float(x) for c in candidates for x in c.path[:, 0]],
            "candidate_north": [float(y) for c in candidates for y in c.path[:, 1]],
            "candidate_left": [sides(c, "left") for c in candidates],
            "candidate_right": [sides(c, "right") for c in candidates]}


class FlightLogWriter:
    """Writes one flight to one MCAP file; a context manager.

    Parameters
    ----------
    path : pathlib.Path
        Final path of the log (parent directories are created). Until :meth:`close` the data go
        to ``<path>.partial``; an existing file at ``path`` is replaced at close.
    scenario_name : str
        Name of the scenario, stored in the metadata.
    scenario_file : pathlib.Path or None
        The scenario file: its name names the attachment (``<scenario_name>.toml`` if None).
    scenario_text : str
        Contents of the scenario file, attached verbatim (UTF-8).
    metadata : Mapping[str, str]
        Further metadata (e.g. ``{"jsbsim_version": ...}``). ``rosefly_version`` and
        ``jsbsim_version`` default to the installed package versions; the keys ``scenario``,
        ``scenario_file``, ``flight_status``, ``error`` and ``status.*`` are the writer's own.
    state_fields : sequence of str
        The fields of every state message: :data:`~.schema.LOOP_FIELDS`, then the columns of the
        flight's meters (default :data:`~.schema.STATE_FIELDS`, the built-in meters').

    Attributes
    ----------
    state_fields : tuple of str
        The fields of every state message, checked (:func:`~.schema.check_state_fields`).

    Notes
    -----
    Leaving a ``with`` block by an exception closes the log with ``flight_status = "failed"`` and
    ``error = "<type>: <message>"`` (the exception propagates); vehicles without a status then
    get ``"failed"``, and without a status after a normal close ``"unknown"``.
    """

    def __init__(self, path: Path, *, scenario_name: str, scenario_file: Path | None,
                 scenario_text: str, metadata: Mapping[str, str],
                 state_fields: Sequence[str] = STATE_FIELDS) -> None:
        self.path = Path(path)
        try:
            self._types = message_types(tuple(state_fields))
        except FlightLogError as exc:
            raise FlightLogError(f"{self.path}: {exc}") from None
        self.state_fields = self._types.state_fields
        self._state_field_set = frozenset(self.state_fields)
        if not isinstance(scenario_name, str) or not scenario_name:
            raise FlightLogError(f"{self.path}: scenario_name must be a non-empty string, got {scenario_name!r}")
        if not isinstance(scenario_text, str):
            raise FlightLogError(f"{self.path}: scenario_text must be a str, got {type(scenario_text).__name__}")
        extra = dict(metadata)
        for key, value in extra.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise FlightLogError(f"{self.path}: metadata must map str to str, got {key!r}: {value!r}")
            if key in RESERVED_KEYS or key.startswith(STATUS_PREFIX):
                raise FlightLogError(f"{self.path}: metadata key {key!r} is reserved for the log writer "
                                     f"(reserved: {', '.join(sorted(RESERVED_KEYS))}, {STATUS_PREFIX}*)")
        attachment_name = Path(scenario_file).name if scenario_file is not None else f"{scenario_name}.toml"
        self._metadata = {SCENARIO_KEY: scenario_name, SCENARIO_FILE_KEY: attachment_name,
                          "rosefly_version": _package_version("rosefly"),
                          "jsbsim_version": _package_version("jsbsim"), **extra}
        self._statuses: dict[str, str] = {}
        # vehicle -> (the log methods of its state, location and transform channels, their encoders, [last time ns])
        self._vehicles: dict[str, _VehicleChannels] = {}
        self._planned: set[str] = set()
        self._threats_logged = False
        self._map_topics: set[str] = set()
        self._closed = False
        self._final_path: Path | None = None
        self._failure: str | None = None

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._partial = partial_path(self.path)
        # foxglove-sdk's MCAP writer (Rust) logs a message in about half the time of the pure-Python
        # mcap writer, the largest cost of a guidance tick. Its own context: channels of this log
        # reach this file only. Single-threaded compression keeps the bytes reproducible.
        self._context = foxglove.Context()
        # The bytes go through a file object of ours: the Rust writer only logs a warning when a
        # write fails (the flight would fly on into a truncated file), the sink records the error
        # and log_state raises it at once. The file is locked while open (sweep_stale spares it).
        # Unbuffered: the MCAP writer hands over whole chunks, which then reach the file at once
        # (a killed flight leaves every complete chunk on disk; a full disk is seen at that chunk).
        self._stream = open_partial(self.path, buffering=0)
        self._sink = _Sink(self._stream)
        self._writer = foxglove.open_mcap(self._sink, context=self._context, writer_options=_WRITE_OPTIONS)
        try:
            self._schemas = {cls.DESCRIPTOR.full_name: foxglove.Schema(
                name=cls.DESCRIPTOR.full_name, encoding="protobuf",
                data=build_file_descriptor_set(cls).SerializeToString())
                for cls in (self._types.state, self._types.plan, self._types.threat_list, replan_type())}
            self._replan_channels: dict[str, foxglove.Channel] = {}  # made at a vehicle's first re-plan
            # the foxglove messages are encoded here (.encoding) and logged under the SDK's own schemas
            self._schemas.update({schema.name: schema for schema in (_LOCATION_SCHEMA, _TRANSFORM_SCHEMA)})
            self._writer.attach(log_time=0, create_time=0, name=attachment_name, media_type=SCENARIO_MEDIA_TYPE,
                                data=scenario_text.encode("utf-8"))
        except BaseException:
            with contextlib.suppress(Exception):
                self._writer.close()
            discard_partial(self._stream, self.path)  # holds nothing worth keeping yet
            raise
        self._check_written()

    # context manager
    def __enter__(self) -> FlightLogWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._closed:
            return
        if exc is not None:
            self.mark_failed(exc)
        self.close()

    @property
    def partial_path(self) -> Path:
        """Where the data are written until :meth:`close`."""
        return self._partial

    def _channel(self, topic: str, message_type: str) -> foxglove.Channel:
        return foxglove.Channel(topic, message_encoding="protobuf", schema=self._schemas[message_type],
                                context=self._context)

    def _check_open(self, what: str) -> None:
        if self._closed:
            raise FlightLogError(f"{self.path}: {what} after the log was closed")

    def _check_vehicle(self, vehicle: str) -> None:
        if not isinstance(vehicle, str) or not _VEHICLE_NAME.fullmatch(vehicle):
            raise FlightLogError(f"{self.path}: vehicle name {vehicle!r} must be non-empty letters, "
                                 "digits, '_', '.' or '-' (it becomes part of topic names)")

    def log_threats(self, threats: Sequence[Threat]) -> None:
        """Write the threats once, at t = 0, on :data:`THREATS_TOPIC`.

        Parameters
        ----------
        threats : Sequence[guidance.Threat]
            Radars and passive sensors; position m, power as in :class:`rosefly.guidance.Threat`.
        """
        self._check_open("log_threats")
        if self._threats_logged:
            raise FlightLogError(f"{self.path}: the threats were already logged")
        message = self._types.threat_list()
        for threat in threats:
            if not isinstance(threat, Threat):
                raise FlightLogError(f"{self.path}: threats must be Radar or PassiveSensor objects, "
                                     f"got {type(threat).__name__}")
            message.threats.add(kind=threat.kind, east=threat.east, north=threat.north, up=threat.up,
                                power=threat.power, exponent=threat.exponent)
        self._channel(THREATS_TOPIC, message.DESCRIPTOR.full_name).log(message.SerializeToString(), log_time=0)
        self._threats_logged = True

    def log_geojson(self, topic: str, document: str) -> None:
        """Write one ``foxglove.GeoJSON`` message at t = 0 on ``topic``: a map layer (``[run] map = true``).

        Parameters
        ----------
        topic : str
            One of :data:`~.schema.MAP_TOPICS`, each written at most once.
        document : str
            The layer as GeoJSON text (a FeatureCollection; the writer stores it as given).
        """
        self._check_open("log_geojson")
        if topic not in MAP_TOPICS:
            raise FlightLogError(f"{self.path}: map layer topic {topic!r} is not one of {', '.join(MAP_TOPICS)}")
        if topic in self._map_topics:
            raise FlightLogError(f"{self.path}: the map layer {topic} was already logged")
        if not isinstance(document, str):
            raise FlightLogError(f"{self.path}: a map layer is GeoJSON text, got {type(document).__name__}")
        schema = GeoJson.get_schema()  # made here: a log without map layers holds no GeoJSON schema
        self._schemas.setdefault(schema.name, schema)
        self._channel(topic, schema.name).log(GeoJson(geojson=document).encode(), log_time=0)
        self._map_topics.add(topic)

    def log_plan(self, vehicle: str, plan: Plan, details: Mapping[str, float | bool] | None = None) -> None:
        """Write the plan of ``vehicle`` once, at t = 0, on ``/vehicles/<vehicle>/plan``.

        Parameters
        ----------
        vehicle : str
            Vehicle name (letters, digits, ``_ . -``).
        plan : guidance.Plan
            Its path, arc length, planned cumulative exposure, cost, length, method, courses and
            diagnostics are stored (not the closed-form geometry), and a global plan's
            ``candidates`` (path, cost, length and homotopy class of each).
        details : mapping, optional
            The diagnostics to store instead of the plan's own (the flight gives its task's:
            the plan's details, then its schedule's, :meth:`rosefly.sim.missions.VehicleTask.details`).
        """
        self._check_open("log_plan")
        self._check_vehicle(vehicle)
        if not isinstance(plan, Plan):
            raise FlightLogError(f"{self.path}: the plan of {vehicle!r} must be a guidance.Plan, "
                                 f"got {type(plan).__name__}")
        if vehicle in self._planned:
            raise FlightLogError(f"{self.path}: the plan of {vehicle!r} was already logged")
        diagnostics = dict(plan.diagnostics) if details is None else {k: float(v) for k, v in details.items()}
        message = self._types.plan(
            vehicle=vehicle, method=plan.method, cost=plan.cost, length=plan.length,
            departure_course=plan.departure_course, arrival_course=plan.arrival_course,
            path_east=plan.path[:, 0].tolist(), path_north=plan.path[:, 1].tolist(),
            arc_length=plan.arc_length.tolist(), cumulative_exposure=plan.cumulative_exposure.tolist(),
            course=plan.course.tolist(), diagnostic_names=list(diagnostics),
            diagnostic_values=[float(v) for v in diagnostics.values()], **_candidate_fields(plan))
        self._channel(plan_topic(vehicle), message.DESCRIPTOR.full_name).log(message.SerializeToString(),
                                                                                   log_time=0)
        self._planned.add(vehicle)

    def log_replan(self, vehicle: str, switch: object) -> None:
        """Write one in-flight event of ``vehicle`` on ``/vehicles/<vehicle>/replans``, at its time.

        Parameters
        ----------
        vehicle : str
            Vehicle name (letters, digits, ``_ . -``).
        switch : sim.missions.task.PlanSwitch
            The event (time s, what happened), the plan switched to (or None: the last plan kept),
            why not, and the status it ends the flight with (or None).
        """
        self._check_open("log_replan")
        self._check_vehicle(vehicle)
        plan = switch.plan
        outcome = str(switch.ends) if switch.ends is not None else ("kept" if plan is None else "switched")
        fields: dict = {"vehicle": vehicle, "time": float(switch.time), "event": switch.event, "outcome": outcome,
                        "reason": switch.reason, "cost": math.nan, "length": math.nan}
        if plan is not None:
            fields.update(method=plan.method, cost=plan.cost, length=plan.length, path_east=plan.path[:, 0].tolist(),
                          path_north=plan.path[:, 1].tolist(), arc_length=plan.arc_length.tolist(),
                          cumulative_exposure=plan.cumulative_exposure.tolist(), course=plan.course.tolist())
        message = replan_type()(**fields)
        when = _time_ns(float(switch.time), "a re-plan's time")
        channel = self._replan_channels.get(vehicle)
        if channel is None:
            channel = self._replan_channels[vehicle] = self._channel(replan_topic(vehicle), message.DESCRIPTOR.full_name)
        channel.log(message.SerializeToString(), log_time=when)

    def log_state(self, vehicle: str, values: Mapping[str, float] | Sequence[float]) -> None:
        """Write one step of ``vehicle``: its state (and its location fix and frame transform, see
        :meth:`log_states`).

        Parameters
        ----------
        vehicle : str
            Vehicle name (letters, digits, ``_ . -``).
        values : Mapping[str, float] or Sequence[float]
            Exactly the fields of :attr:`state_fields` (a mapping), or their values in that order.
            ``time`` (s, finite, >= 0) is the log and publish time of its messages; other
            values may be non-finite (a diverging flight is still logged as it was).
        """
        if self._closed:
            self._check_open("log_state")
        fields = self.state_fields
        if type(values) is not tuple and isinstance(values, Mapping):
            if values.keys() != self._state_field_set:
                self._bad_state_keys(vehicle, values)
            values = [values[name] for name in fields]
        if len(values) != len(fields):
            raise FlightLogError(f"{self.path}: a state of {vehicle!r} needs {len(fields)} values "
                                 f"({', '.join(fields)}), got {len(values)}")
        try:
            row = list(map(float, values))
        except (TypeError, ValueError) as exc:
            raise FlightLogError(f"{self.path}: state values of {vehicle!r} must be numbers: {exc}") from None
        self.log_states(vehicle, np.array([row], dtype=float))

    def log_states(self, vehicle: str, rows: np.ndarray | Sequence[Sequence[float]]) -> None:
        """Write a block of steps of ``vehicle`` at once: per row its state; a location fix and a frame
        transform for the first row of every :data:`DISPLAY_PERIOD` and for the vehicle's last row.

        What the flight loop calls every few guidance ticks: the block's messages are encoded
        together (:mod:`.encoding`), so a tick costs a few microseconds of logging.

        Parameters
        ----------
        vehicle : str
            Vehicle name (letters, digits, ``_ . -``).
        rows : array_like
            ``(n, len(state_fields))`` values, each row in :attr:`state_fields` order; the ``time``
            column (s, finite, >= 0, not decreasing) is the log and publish time of its messages.
        """
        if self._closed:
            self._check_open("log_states")
        if self._sink.error is not None:  # stop the flight at the first failed write
            self._check_written()
        fields = self.state_fields
        try:
            block = np.asarray(rows, dtype=float)
        except (TypeError, ValueError) as exc:
            raise FlightLogError(f"{self.path}: state values of {vehicle!r} must be numbers: {exc}") from None
        if block.ndim != 2 or block.shape[1] != len(fields):
            raise FlightLogError(f"{self.path}: states of {vehicle!r} need {len(fields)} values a row "
                                 f"({', '.join(fields)}), got an array of shape {block.shape}")
        if len(block) == 0:
            return
        times = block[:, 0]
        bad = ~(np.isfinite(times) & (times >= 0.0))
        if bad.any():
            _time_ns(float(times[np.argmax(bad)]), f"{self.path}: state of {vehicle!r}")  # raises, naming it
        ns = np.rint(times * NS_PER_S).astype(np.int64)  # as round(t * 1e9): half to even
        channels = self._vehicles.get(vehicle)
        if channels is None:
            channels = self._register_vehicle(vehicle)
        (state_log, location_log, transform_log), (states, locations, transforms), last = channels
        previous = np.concatenate(([last[0]], ns[:-1]))
        earlier = ns < previous
        if earlier.any():
            i = int(np.argmax(earlier))
            raise FlightLogError(f"{self.path}: state of {vehicle!r} at t = {float(times[i])!r} s is earlier than "
                                 f"its previous state at {int(previous[i]) / NS_PER_S!r} s; times must not decrease")
        last[0] = int(ns[-1])
        times_ns = ns.tolist()
        state_bytes = states.encode(block)
        # the display messages: the first state of every display period, and the last state of the
        # vehicle (held back until a later one is shown, or written at close)
        period = ns // DISPLAY_PERIOD_NS
        shown = period != np.concatenate(([last[1]], period[:-1]))
        last[1] = int(period[-1])
        display = np.flatnonzero(shown)
        encoded = display if shown[-1] else np.append(display, len(block) - 1)
        display_ns = [times_ns[i] for i in encoded]
        stamps = [timestamp_bytes(t) for t in display_ns]
        rows = block[encoded]
        location_bytes = locations.encode(stamps, rows[:, _LOCATION_COLUMNS])
        transform_bytes = transforms.encode(stamps, rows[:, 1:4], attitude_quaternions(
            rows[:, _HEADING], rows[:, _PITCH], rows[:, _BANK]))
        last[2] = None if shown[-1] else (display_ns[-1], location_bytes[-1], transform_bytes[-1])
        shown_at = dict(zip(display.tolist(), zip(location_bytes, transform_bytes)))
        for i, (t, state) in enumerate(zip(times_ns, state_bytes)):
            state_log(state, t, None)
            if i in shown_at:
                location, transform = shown_at[i]
                location_log(location, t, None)
                transform_log(transform, t, None)

    def _log_held_display(self) -> None:
        """Write every vehicle's held-back last location fix and transform (at close)."""
        for (_, location_log, transform_log), _, last in self._vehicles.values():
            if last[2] is not None:
                t, location, transform = last[2]
                location_log(location, t, None)
                transform_log(transform, t, None)
                last[2] = None

    def _bad_state_keys(self, vehicle: str, values: Mapping[str, float]) -> None:
        missing = [name for name in self.state_fields if name not in values]
        unknown = sorted(str(k) for k in values if k not in self._state_field_set)
        raise FlightLogError(f"{self.path}: state of {vehicle!r}: missing fields {missing}, unknown fields "
                             f"{unknown}; allowed: {', '.join(self.state_fields)}")

    def _register_vehicle(self, vehicle: str) -> _VehicleChannels:
        self._check_vehicle(vehicle)
        channels = (self._channel(state_topic(vehicle), self._types.state.DESCRIPTOR.full_name),
                    self._channel(location_topic(vehicle), _LOCATION_SCHEMA.name),
                    self._channel(transform_topic(vehicle), _TRANSFORM_SCHEMA.name))
        encoders = (StateEncoder(len(self.state_fields)), LocationEncoder(vehicle),
                    TransformEncoder(WORLD_FRAME, vehicle))
        # the SDK's BaseChannel.log itself: foxglove.Channel.log only checks the type of what it is given
        entry = (tuple(c.base.log for c in channels), encoders, [0, -1, None])
        self._vehicles[vehicle] = entry
        return entry

    def set_status(self, vehicle: str, status: str) -> None:
        """Record the outcome of ``vehicle``; stored in the metadata (``status.<vehicle>``) at close.

        Parameters
        ----------
        vehicle : str
        status : str
            Non-empty, e.g. ``"arrived"``; a later call replaces an earlier one.
        """
        self._check_open("set_status")
        self._check_vehicle(vehicle)
        if not isinstance(status, str) or not status:
            raise FlightLogError(f"{self.path}: the status of {vehicle!r} must be a non-empty string, "
                                 f"got {status!r}")
        self._statuses[vehicle] = status

    def mark_failed(self, error: BaseException | str) -> None:
        """Record that the flight failed and why; :meth:`close` then writes ``flight_status = failed``.

        Parameters
        ----------
        error : BaseException or str
            Stored as ``error`` metadata, an exception as ``"<type>: <message>"``.
        """
        self._check_open("mark_failed")
        self._failure = error if isinstance(error, str) else f"{type(error).__name__}: {error}"

    def close(self) -> Path:
        """Finish the file, write the metadata, rename it to its final name and return that path.

        Closing twice returns the same path.

        Raises
        ------
        OutputError
            (an ``OSError``) The file could not be finished (e.g. the disk is full): it is not
            renamed, the one-line message names the file, the ``.partial`` file and the cause, and
            a later close raises :class:`FlightLogError`. :meth:`log_state` raises it at once
            when a write has failed, so that a flight stops at its first storage error.
        """
        if self._closed:
            if self._final_path is None:
                raise FlightLogError(f"{self.path}: an earlier close failed; the data are in {self._partial}")
            return self._final_path
        self._closed = True
        failed = self._failure is not None
        metadata = dict(self._metadata)
        metadata[FLIGHT_STATUS_KEY] = "failed" if failed else "complete"
        metadata[ERROR_KEY] = self._failure or ""
        for vehicle in sorted(set(self._vehicles) | self._planned | set(self._statuses)):
            metadata[STATUS_PREFIX + vehicle] = self._statuses.get(vehicle, "failed" if failed else "unknown")
        error: BaseException | None = self._sink.error
        for finish in (self._log_held_display, lambda: self._writer.write_metadata(METADATA_NAME, metadata),
                       self._writer.close,
                       self._stream.flush, lambda: os.fsync(self._stream.fileno())):
            try:
                finish()
            except Exception as exc:  # noqa: BLE001 - the first failure says why; the writer is closed either way
                error = error or exc
            error = error or self._sink.error
        if error is None:
            try:
                os.replace(self._partial, self.path)  # under the partial's lock
            except OSError as exc:
                error = exc
        if error is not None:  # an unfinished file must never get the final name
            with contextlib.suppress(OSError, ValueError):
                self._stream.close()
            raise output_error(self.path, error, f"(flight log) could not be finished; it keeps the name "
                                                 f"{self._partial}") from error
        self._stream.close()
        self._final_path = self.path
        return self.path

    def _check_written(self) -> None:
        """Raise :class:`~.files.OutputError` if a write to the file has failed (e.g. the disk is full)."""
        if self._sink.error is not None:
            raise output_error(self._partial, self._sink.error, "(flight log) cannot be written")
