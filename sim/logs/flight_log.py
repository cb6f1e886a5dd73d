"""MCAP flight logs: one file per flight, written during the flight and read back afterwards.

Every message is protobuf-encoded (Rerun's MCAP importer decodes protobuf into queryable columns;
Foxglove reads it too). Per vehicle ``<name>``:

``/vehicles/<name>/state``
    ``rosefly.VehicleState``, one per step: the fields of :data:`STATE_FIELDS`, float64, SI.
``/vehicles/<name>/location``
    ``foxglove.LocationFix``: latitude, longitude (deg) and altitude (m, = ``up``).
``/vehicles/<name>/transform``
    ``foxglove.FrameTransform``: parent frame ``"enu"``, child frame ``<name>``, the ENU position
    and the attitude quaternion (body x forward, y left, z up).
``/vehicles/<name>/plan``
    ``rosefly.Plan``, once at t = 0: path, arc length, planned cumulative exposure, cost, ...

and once per flight ``/threats`` (``rosefly.ThreatList`` at t = 0), the scenario file as an
attachment (media type ``application/toml``) and, at close, the metadata record ``"rosefly"``
(scenario name, versions, flight status and the status of every vehicle).

Files are written with foxglove-sdk's MCAP writer and read with the ``mcap`` reader. Message log
and publish times are simulation time in ns, never the wall clock, so the same inputs give
byte-identical files. A log is written to ``<final>.partial`` and only renamed to its
final name once it is complete; a flight that raises still gets a complete log saying it failed.
"""

from __future__ import annotations

import importlib.metadata
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import foxglove
from foxglove.channels import FrameTransformChannel, LocationFixChannel
from foxglove.mcap import MCAPWriteOptions
from foxglove.messages import FrameTransform, LocationFix, Quaternion, Timestamp, Vector3
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from mcap_protobuf.schema import build_file_descriptor_set

from rosefly.guidance import PassiveSensor, Plan, Radar, Threat

__all__ = [
    "STATE_FIELDS", "WORLD_FRAME", "METADATA_NAME", "SCENARIO_MEDIA_TYPE",
    "FlightLogError", "FlightLogWriter",
    "PlanRecord", "ThreatRecord", "VehicleTrack", "FlightLog", "read_flight_log",
    "attitude_quaternion", "partial_path", "state_topic", "location_topic", "transform_topic",
    "plan_topic", "THREATS_TOPIC",
]

STATE_FIELDS: tuple[str, ...] = (
    "time", "east", "north", "up", "latitude", "longitude", "course", "course_command",
    "course_rate_command", "heading", "bank", "pitch", "airspeed", "ground_speed",
    "vertical_speed", "exposure_rate", "exposure_planar", "exposure_slant", "arc_length",
)
"""Fields of the per-step vehicle message, all float64, in this order: time s; east/north/up m;
latitude/longitude deg; course, commands, heading, bank, pitch rad; course_rate_command rad/s;
speeds m/s; exposure_rate per m of path (planar); exposure_planar/slant cumulative; arc_length m
flown so far."""

WORLD_FRAME = "enu"
"""Parent frame of every vehicle's ``FrameTransform``: the local east-north-up frame."""

METADATA_NAME = "rosefly"
"""Name of the metadata record with the scenario, versions and statuses."""

SCENARIO_MEDIA_TYPE = "application/toml"

THREATS_TOPIC = "/threats"

_FLIGHT_STATUS_KEY = "flight_status"
_ERROR_KEY = "error"
_SCENARIO_KEY = "scenario"
_SCENARIO_FILE_KEY = "scenario_file"
_STATUS_PREFIX = "status."
_RESERVED_KEYS = frozenset({_FLIGHT_STATUS_KEY, _ERROR_KEY, _SCENARIO_KEY, _SCENARIO_FILE_KEY})
_VEHICLE_NAME = re.compile(r"[A-Za-z0-9_.\-]+")
_PARTIAL_SUFFIX = ".partial"
_NS_PER_S = 1_000_000_000


class FlightLogError(ValueError):
    """A file that is not a complete rosefly flight log, or a log used wrongly."""


def state_topic(vehicle: str) -> str:
    """Topic of the per-step ``rosefly.VehicleState`` messages of ``vehicle``."""
    return f"/vehicles/{vehicle}/state"


def location_topic(vehicle: str) -> str:
    """Topic of the ``foxglove.LocationFix`` messages of ``vehicle``."""
    return f"/vehicles/{vehicle}/location"


def transform_topic(vehicle: str) -> str:
    """Topic of the ``foxglove.FrameTransform`` messages of ``vehicle``."""
    return f"/vehicles/{vehicle}/transform"


def plan_topic(vehicle: str) -> str:
    """Topic of the single ``rosefly.Plan`` message of ``vehicle``."""
    return f"/vehicles/{vehicle}/plan"


_TOPIC = re.compile(r"/vehicles/(?P<vehicle>[^/]+)/(?P<kind>state|plan)")


def partial_path(path: Path) -> Path:
    """Where the log for ``path`` is written until it is complete: ``<path>.partial``."""
    return path.with_name(path.name + _PARTIAL_SUFFIX)


# --- message types, built at import time (no protoc step) --------------------------------------

_D = descriptor_pb2.FieldDescriptorProto


def _add_field(message: descriptor_pb2.DescriptorProto, name: str, number: int, kind: int,
               repeated: bool = False, type_name: str = "") -> None:
    f = message.field.add(name=name, number=number, type=kind,
                          label=_D.LABEL_REPEATED if repeated else _D.LABEL_OPTIONAL)
    if type_name:
        f.type_name = type_name


def _build_message_classes() -> dict[str, Any]:
    proto = descriptor_pb2.FileDescriptorProto(name="rosefly/flight_log.proto", package="rosefly",
                                               syntax="proto3")
    state = proto.message_type.add(name="VehicleState")
    for number, name in enumerate(STATE_FIELDS, start=1):
        _add_field(state, name, number, _D.TYPE_DOUBLE)
    plan = proto.message_type.add(name="Plan")
    for number, (name, kind, repeated) in enumerate((
            ("vehicle", _D.TYPE_STRING, False), ("method", _D.TYPE_STRING, False),
            ("cost", _D.TYPE_DOUBLE, False), ("length", _D.TYPE_DOUBLE, False),
            ("departure_course", _D.TYPE_DOUBLE, False), ("arrival_course", _D.TYPE_DOUBLE, False),
            ("path_east", _D.TYPE_DOUBLE, True), ("path_north", _D.TYPE_DOUBLE, True),
            ("arc_length", _D.TYPE_DOUBLE, True), ("cumulative_exposure", _D.TYPE_DOUBLE, True),
            ("course", _D.TYPE_DOUBLE, True), ("diagnostic_names", _D.TYPE_STRING, True),
            ("diagnostic_values", _D.TYPE_DOUBLE, True)), start=1):
        _add_field(plan, name, number, kind, repeated)
    threat = proto.message_type.add(name="Threat")
    for number, (name, kind) in enumerate((
            ("kind", _D.TYPE_STRING), ("east", _D.TYPE_DOUBLE), ("north", _D.TYPE_DOUBLE),
            ("up", _D.TYPE_DOUBLE), ("power", _D.TYPE_DOUBLE), ("exponent", _D.TYPE_INT32)), start=1):
        _add_field(threat, name, number, kind)
    threat_list = proto.message_type.add(name="ThreatList")
    _add_field(threat_list, "threats", 1, _D.TYPE_MESSAGE, repeated=True, type_name=".rosefly.Threat")
    # A private pool: never clashes with other descriptors in the default pool.
    pool = descriptor_pool.DescriptorPool()
    pool.Add(proto)
    return {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"rosefly.{name}"))
            for name in ("VehicleState", "Plan", "Threat", "ThreatList")}


_CLASSES = _build_message_classes()
_VehicleState = _CLASSES["VehicleState"]
_PlanMessage = _CLASSES["Plan"]
_ThreatMessage = _CLASSES["Threat"]
_ThreatList = _CLASSES["ThreatList"]
_STATE_FIELD_SET = frozenset(STATE_FIELDS)
_THREAT_TYPES: dict[str, type[Threat]] = {cls.kind: cls for cls in (Radar, PassiveSensor)}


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
    return round(t * _NS_PER_S)


def _package_version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


# --- writer -------------------------------------------------------------------------------------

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

    Notes
    -----
    Leaving a ``with`` block by an exception closes the log with ``flight_status = "failed"`` and
    ``error = "<type>: <message>"`` (the exception propagates); vehicles without a status then
    get ``"failed"``, and without a status after a normal close ``"unknown"``.
    """

    def __init__(self, path: Path, *, scenario_name: str, scenario_file: Path | None,
                 scenario_text: str, metadata: Mapping[str, str]) -> None:
        self.path = Path(path)
        if not isinstance(scenario_name, str) or not scenario_name:
            raise FlightLogError(f"{self.path}: scenario_name must be a non-empty string, got {scenario_name!r}")
        if not isinstance(scenario_text, str):
            raise FlightLogError(f"{self.path}: scenario_text must be a str, got {type(scenario_text).__name__}")
        extra = dict(metadata)
        for key, value in extra.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise FlightLogError(f"{self.path}: metadata must map str to str, got {key!r}: {value!r}")
            if key in _RESERVED_KEYS or key.startswith(_STATUS_PREFIX):
                raise FlightLogError(f"{self.path}: metadata key {key!r} is reserved for the log writer "
                                     f"(reserved: {', '.join(sorted(_RESERVED_KEYS))}, {_STATUS_PREFIX}*)")
        attachment_name = Path(scenario_file).name if scenario_file is not None else f"{scenario_name}.toml"
        self._metadata = {_SCENARIO_KEY: scenario_name, _SCENARIO_FILE_KEY: attachment_name,
                          "rosefly_version": _package_version("rosefly"),
                          "jsbsim_version": _package_version("jsbsim"), **extra}
        self._statuses: dict[str, str] = {}
        # vehicle -> (state, location, transform channel, [last time ns])
        self._vehicles: dict[str, tuple[foxglove.Channel, LocationFixChannel, FrameTransformChannel, list[int]]] = {}
        self._planned: set[str] = set()
        self._threats_logged = False
        self._closed = False
        self._final_path: Path | None = None
        self._failure: str | None = None

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._partial = partial_path(self.path)
        # foxglove-sdk's MCAP writer (Rust) logs a message in about half the time of the pure-Python
        # mcap writer, the largest cost of a guidance tick. Its own context: channels of this log
        # reach this file only. Single-threaded compression keeps the bytes reproducible.
        self._context = foxglove.Context()
        self._writer = foxglove.open_mcap(self._partial, allow_overwrite=True, context=self._context,
                                          writer_options=MCAPWriteOptions(compression_threads=0))
        try:
            self._schemas = {cls.DESCRIPTOR.full_name: foxglove.Schema(
                name=cls.DESCRIPTOR.full_name, encoding="protobuf",
                data=build_file_descriptor_set(cls).SerializeToString())
                for cls in (_VehicleState, _PlanMessage, _ThreatList)}
            self._writer.attach(log_time=0, create_time=0, name=attachment_name, media_type=SCENARIO_MEDIA_TYPE,
                                data=scenario_text.encode("utf-8"))
        except BaseException:
            self._writer.close()
            self._partial.unlink(missing_ok=True)  # holds nothing worth keeping yet
            raise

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
            Radars and passive sensors; position m, power as in :class:`guidance.Threat`.
        """
        self._check_open("log_threats")
        if self._threats_logged:
            raise FlightLogError(f"{self.path}: the threats were already logged")
        message = _ThreatList()
        for threat in threats:
            if not isinstance(threat, Threat):
                raise FlightLogError(f"{self.path}: threats must be Radar or PassiveSensor objects, "
                                     f"got {type(threat).__name__}")
            message.threats.add(kind=threat.kind, east=threat.east, north=threat.north, up=threat.up,
                                power=threat.power, exponent=threat.exponent)
        self._channel(THREATS_TOPIC, _ThreatList.DESCRIPTOR.full_name).log(message.SerializeToString(), log_time=0)
        self._threats_logged = True

    def log_plan(self, vehicle: str, plan: Plan) -> None:
        """Write the plan of ``vehicle`` once, at t = 0, on ``/vehicles/<vehicle>/plan``.

        Parameters
        ----------
        vehicle : str
            Vehicle name (letters, digits, ``_ . -``).
        plan : guidance.Plan
            Its path, arc length, planned cumulative exposure, cost, length, method, courses and
            diagnostics are stored (not the closed-form geometry).
        """
        self._check_open("log_plan")
        self._check_vehicle(vehicle)
        if not isinstance(plan, Plan):
            raise FlightLogError(f"{self.path}: the plan of {vehicle!r} must be a guidance.Plan, "
                                 f"got {type(plan).__name__}")
        if vehicle in self._planned:
            raise FlightLogError(f"{self.path}: the plan of {vehicle!r} was already logged")
        diagnostics = dict(plan.diagnostics)
        message = _PlanMessage(
            vehicle=vehicle, method=plan.method, cost=plan.cost, length=plan.length,
            departure_course=plan.departure_course, arrival_course=plan.arrival_course,
            path_east=plan.path[:, 0].tolist(), path_north=plan.path[:, 1].tolist(),
            arc_length=plan.arc_length.tolist(), cumulative_exposure=plan.cumulative_exposure.tolist(),
            course=plan.course.tolist(), diagnostic_names=list(diagnostics),
            diagnostic_values=[float(v) for v in diagnostics.values()])
        self._channel(plan_topic(vehicle), _PlanMessage.DESCRIPTOR.full_name).log(message.SerializeToString(),
                                                                                   log_time=0)
        self._planned.add(vehicle)

    def log_state(self, vehicle: str, values: Mapping[str, float] | Sequence[float]) -> None:
        """Write one step of ``vehicle``: its state, location fix and frame transform.

        Parameters
        ----------
        vehicle : str
            Vehicle name (letters, digits, ``_ . -``).
        values : Mapping[str, float] or Sequence[float]
            Exactly the fields of :data:`STATE_FIELDS` (a mapping), or their values in that order.
            ``time`` (s, finite, >= 0) is the log and publish time of all three messages; other
            values may be non-finite (a diverging flight is still logged as it was).
        """
        if self._closed:
            self._check_open("log_state")
        if type(values) is not tuple and isinstance(values, Mapping):  # tuples: the flight loop's fast path
            if values.keys() != _STATE_FIELD_SET:
                self._bad_state_keys(vehicle, values)
            values = [values[name] for name in STATE_FIELDS]
        if len(values) != len(STATE_FIELDS):
            raise FlightLogError(f"{self.path}: a state of {vehicle!r} needs {len(STATE_FIELDS)} values "
                                 f"({', '.join(STATE_FIELDS)}), got {len(values)}")
        try:
            row = list(map(float, values))
        except (TypeError, ValueError) as exc:
            raise FlightLogError(f"{self.path}: state values of {vehicle!r} must be numbers: {exc}") from None
        t = row[0]
        ns = _time_ns(t, f"{self.path}: state of {vehicle!r}")
        channels = self._vehicles.get(vehicle)
        if channels is None:
            channels = self._register_vehicle(vehicle)
        state_channel, location_channel, transform_channel, last = channels
        if ns < last[0]:
            raise FlightLogError(f"{self.path}: state of {vehicle!r} at t = {t!r} s is earlier than its "
                                 f"previous state at {last[0] / _NS_PER_S!r} s; times must not decrease")
        last[0] = ns

        state_channel.log(_VehicleState(**dict(zip(STATE_FIELDS, row))).SerializeToString(), log_time=ns)
        seconds, nanos = divmod(ns, _NS_PER_S)
        stamp = Timestamp(sec=seconds, nsec=nanos)
        east, north, up = row[1], row[2], row[3]
        location_channel.log(LocationFix(timestamp=stamp, frame_id=vehicle, latitude=row[4], longitude=row[5],
                                         altitude=up), log_time=ns)
        x, y, z, w = attitude_quaternion(row[9], row[11], row[10])
        transform_channel.log(FrameTransform(timestamp=stamp, parent_frame_id=WORLD_FRAME, child_frame_id=vehicle,
                                             translation=Vector3(x=east, y=north, z=up),
                                             rotation=Quaternion(x=x, y=y, z=z, w=w)), log_time=ns)

    def _bad_state_keys(self, vehicle: str, values: Mapping[str, float]) -> None:
        missing = [name for name in STATE_FIELDS if name not in values]
        unknown = sorted(str(k) for k in values if k not in _STATE_FIELD_SET)
        raise FlightLogError(f"{self.path}: state of {vehicle!r}: missing fields {missing}, unknown fields "
                             f"{unknown}; allowed: {', '.join(STATE_FIELDS)}")

    def _register_vehicle(self, vehicle: str) -> tuple[foxglove.Channel, LocationFixChannel, FrameTransformChannel,
                                                       list[int]]:
        self._check_vehicle(vehicle)
        channels = (self._channel(state_topic(vehicle), _VehicleState.DESCRIPTOR.full_name),
                    LocationFixChannel(location_topic(vehicle), context=self._context),
                    FrameTransformChannel(transform_topic(vehicle), context=self._context), [0])
        self._vehicles[vehicle] = channels
        return channels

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
        OSError
            The file could not be finished (e.g. the disk is full): it is not renamed, the
            message names the ``.partial`` file, and a later close raises :class:`FlightLogError`.
        """
        if self._closed:
            if self._final_path is None:
                raise FlightLogError(f"{self.path}: an earlier close failed; the data are in {self._partial}")
            return self._final_path
        self._closed = True
        failed = self._failure is not None
        metadata = dict(self._metadata)
        metadata[_FLIGHT_STATUS_KEY] = "failed" if failed else "complete"
        metadata[_ERROR_KEY] = self._failure or ""
        for vehicle in sorted(set(self._vehicles) | self._planned | set(self._statuses)):
            metadata[_STATUS_PREFIX + vehicle] = self._statuses.get(vehicle, "failed" if failed else "unknown")
        error: Exception | None = None
        for finish in (lambda: self._writer.write_metadata(METADATA_NAME, metadata), self._writer.close):
            try:
                finish()
            except Exception as exc:  # noqa: BLE001 - the first failure says why; the writer is closed either way
                error = error or exc
        if error is not None:  # an unfinished file must never get the final name
            raise OSError(f"{self.path}: the flight log could not be finished ({error}); it keeps the name "
                          f"{self._partial}") from error
        os.replace(self._partial, self.path)
        self._final_path = self.path
        return self.path


# --- reader -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PlanRecord:
    """A vehicle's plan as logged.

    Attributes
    ----------
    method : str
    cost : float
        Planned exposure (power-weighted).
    length : float
        Path length, m.
    departure_course, arrival_course : float
        rad clockwise from north.
    path : numpy.ndarray, shape (N, 2)
        East/north vertices, m.
    arc_length, cumulative_exposure, course : numpy.ndarray, shape (N,)
        m; planned exposure to each vertex; rad.
    diagnostics : dict[str, float]
    """

    method: str
    cost: float
    length: float
    departure_course: float
    arrival_course: float
    path: np.ndarray
    arc_length: np.ndarray
    cumulative_exposure: np.ndarray
    course: np.ndarray
    diagnostics: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ThreatRecord:
    """A threat as logged: ``kind`` is ``"radar"`` or ``"passive"``; east/north/up m."""

    kind: str
    east: float
    north: float
    up: float
    power: float
    exponent: int

    def to_threat(self) -> Threat:
        """The :class:`guidance.Threat` this record describes."""
        try:
            cls = _THREAT_TYPES[self.kind]
        except KeyError:
            raise FlightLogError(f"unknown threat kind {self.kind!r}; known: {', '.join(_THREAT_TYPES)}") from None
        return cls(east=self.east, north=self.north, power=self.power, up=self.up)


@dataclass(frozen=True)
class VehicleTrack:
    """One vehicle read back: its plan (None if the flight failed before logging it) and states."""

    name: str
    plan: PlanRecord | None
    states: dict[str, np.ndarray]
    """:data:`STATE_FIELDS` -> arrays of shape (steps,), SI units, in log order."""

    @property
    def realised_ratio(self) -> float:
        """Realised (planar) over planned exposure; NaN without a plan, states or a positive cost."""
        if self.plan is None or len(self.states["time"]) == 0 or not self.plan.cost > 0.0:
            return math.nan
        return float(self.states["exposure_planar"][-1]) / self.plan.cost


@dataclass(frozen=True)
class FlightLog:
    """A flight log read back by :func:`read_flight_log`.

    Attributes
    ----------
    path : pathlib.Path
    scenario_name, scenario_text : str
        The scenario name and the attached scenario file.
    metadata : dict[str, str]
        The whole ``"rosefly"`` metadata record (versions, ``flight_status``, ``error``, ...).
    statuses : dict[str, str]
        Vehicle name -> status.
    threats : tuple of ThreatRecord
    vehicles : dict[str, VehicleTrack]
    """

    path: Path
    scenario_name: str
    scenario_text: str
    metadata: dict[str, str]
    statuses: dict[str, str]
    threats: tuple[ThreatRecord, ...]
    vehicles: dict[str, VehicleTrack]

    @property
    def failed(self) -> bool:
        """Whether the flight raised before it finished."""
        return self.metadata.get(_FLIGHT_STATUS_KEY) != "complete"


def _plan_record(message: Any) -> PlanRecord:
    def array(values: Any) -> np.ndarray:
        a = np.array(values, dtype=float)
        a.setflags(write=False)
        return a

    path = np.column_stack([np.asarray(message.path_east, dtype=float),
                            np.asarray(message.path_north, dtype=float)])
    path.setflags(write=False)
    return PlanRecord(method=message.method, cost=message.cost, length=message.length,
                      departure_course=message.departure_course, arrival_course=message.arrival_course,
                      path=path, arc_length=array(message.arc_length),
                      cumulative_exposure=array(message.cumulative_exposure), course=array(message.course),
                      diagnostics=dict(zip(message.diagnostic_names, message.diagnostic_values)))


def read_flight_log(path: Path) -> FlightLog:
    """Read a flight log written by :class:`FlightLogWriter`.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    FlightLog

    Raises
    ------
    FlightLogError
        The file is missing, not MCAP, truncated (e.g. a ``.partial`` left by a crash), or not a
        rosefly flight log; the message names the file.
    """
    path = Path(path)
    try:
        with open(path, "rb") as stream:
            return _read(path, stream)
    except FlightLogError:
        raise
    except FileNotFoundError:
        raise FlightLogError(f"{path}: no such flight log") from None
    except Exception as exc:
        # mcap reports damaged files with many exception types (McapError, struct.error, zstd
        # errors, UnicodeDecodeError, ...): whatever it is, say which file and why.
        raise FlightLogError(f"{path}: not a complete MCAP flight log ({type(exc).__name__}: {exc})") from exc


def _read(path: Path, stream: Any) -> FlightLog:
    reader = make_reader(stream, decoder_factories=[DecoderFactory()])
    summary = reader.get_summary()
    if summary is None:
        raise FlightLogError(f"{path}: MCAP file without a summary section: not a complete flight log")
    records = [m for m in reader.iter_metadata() if m.name == METADATA_NAME]
    if not records:
        raise FlightLogError(f"{path}: MCAP file without {METADATA_NAME!r} metadata: not a rosefly flight log")
    metadata = dict(records[-1].metadata)
    for key in (_SCENARIO_KEY, _SCENARIO_FILE_KEY, _FLIGHT_STATUS_KEY):
        if key not in metadata:
            raise FlightLogError(f"{path}: {METADATA_NAME!r} metadata lacks {key!r}: not a rosefly flight log")
    scenario_text = ""
    for attachment in reader.iter_attachments():
        if attachment.name == metadata[_SCENARIO_FILE_KEY] and attachment.media_type == SCENARIO_MEDIA_TYPE:
            scenario_text = attachment.data.decode("utf-8")
            break
    else:
        raise FlightLogError(f"{path}: the scenario attachment {metadata[_SCENARIO_FILE_KEY]!r} is missing")
    statuses = {k[len(_STATUS_PREFIX):]: v for k, v in metadata.items() if k.startswith(_STATUS_PREFIX)}

    topics: dict[str, tuple[str, str]] = {}
    for channel in summary.channels.values():
        match = _TOPIC.fullmatch(channel.topic)
        if match:
            topics[channel.topic] = (match["vehicle"], match["kind"])
    names = sorted({vehicle for vehicle, _ in topics.values()} | set(statuses))
    plans: dict[str, PlanRecord] = {}
    rows: dict[str, list[tuple[float, ...]]] = {name: [] for name in names}
    threats: tuple[ThreatRecord, ...] = ()
    # File order is write order, and the writer keeps each vehicle's times nondecreasing. The
    # foxglove messages duplicate the states and are skipped.
    for _, channel, _, message in reader.iter_decoded_messages(topics=[*topics, THREATS_TOPIC],
                                                               log_time_order=False):
        if channel.topic == THREATS_TOPIC:
            threats = tuple(ThreatRecord(kind=t.kind, east=t.east, north=t.north, up=t.up, power=t.power,
                                         exponent=t.exponent) for t in message.threats)
            continue
        vehicle, kind = topics[channel.topic]
        if kind == "plan":
            plans[vehicle] = _plan_record(message)
        else:
            rows[vehicle].append(_state_row(message))
    vehicles = {}
    for name in names:
        table = np.array(rows[name], dtype=float).reshape(-1, len(STATE_FIELDS))
        states = {}
        for i, field_name in enumerate(STATE_FIELDS):
            column = np.ascontiguousarray(table[:, i])
            column.setflags(write=False)
            states[field_name] = column
        vehicles[name] = VehicleTrack(name=name, plan=plans.get(name), states=states)
    return FlightLog(path=path, scenario_name=metadata[_SCENARIO_KEY], scenario_text=scenario_text,
                     metadata=metadata, statuses=statuses, threats=threats, vehicles=vehicles)


def _state_row(message: Any) -> tuple[float, ...]:
    return tuple(getattr(message, name) for name in STATE_FIELDS)
