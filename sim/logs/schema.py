"""The MCAP flight-log format: topics, metadata keys and the protobuf message types.

What the writer (:mod:`.writer`) and the reader (:mod:`.reader`) agree on, and nothing else: no
file is opened here. Every message is protobuf-encoded (Rerun's MCAP importer decodes protobuf
into queryable columns; Foxglove reads it too). Per vehicle ``<name>``:

``/vehicles/<name>/state``
    ``rosefly.VehicleState``, one per guidance tick: float64 fields, SI. The flight loop's own
    :data:`LOOP_FIELDS` come first, then the columns of each meter of the flight, by default the
    exposure meter's :data:`EXPOSURE_FIELDS` (together :data:`STATE_FIELDS`).
``/vehicles/<name>/location``
    ``foxglove.LocationFix``: latitude, longitude (deg) and altitude (m, = ``up``), for the map
    views: at the first state of every second of flight (``writer.DISPLAY_PERIOD``) and the last.
``/vehicles/<name>/transform``
    ``foxglove.FrameTransform``: parent frame ``"enu"``, child frame ``<name>``, the ENU position
    and the attitude quaternion (body x forward, y left, z up), for the 3D views: at the same
    states as the location fixes.
``/vehicles/<name>/plan``
    ``rosefly.Plan``, once at t = 0: path, arc length, planned cumulative exposure, cost, ...,
    and a global plan's candidate paths (one per homotopy class) with their costs and classes

``/vehicles/<name>/replans``
    ``rosefly.Replan``, one per in-flight event of a re-planning mission
    (:mod:`rosefly.sim.missions.replanning`), at the event's time: the event, the outcome
    (``switched``, ``kept`` the last plan, or the status that ended the flight), why, and the
    plan switched to (path, cost, length, method); none in other flights.

and once per flight ``/threats`` (``rosefly.ThreatList`` at t = 0), with ``[run] map = true`` the map layers
``/map/plans``, ``/map/threats`` and ``/map/rings`` (:data:`MAP_TOPICS`: ``foxglove.GeoJSON``, its one field
``geojson`` a FeatureCollection as text, at t = 0, :mod:`rosefly.sim.exports.map_layers`), the scenario file as an
attachment (media type ``application/toml``) and, at close, the metadata record ``"rosefly"``
(scenario name, versions, flight status and the status of every vehicle).
"""

from __future__ import annotations

import functools
import keyword
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from .files import partial_of

__all__ = [
    "LOOP_FIELDS", "EXPOSURE_FIELDS", "STATE_FIELDS", "WORLD_FRAME", "METADATA_NAME", "SCENARIO_MEDIA_TYPE",
    "THREATS_TOPIC", "MAP_TOPICS", "FlightLogError", "MessageTypes", "message_types", "check_state_fields", "state_fields_of",
    "partial_path", "state_topic", "location_topic", "transform_topic", "plan_topic", "parse_topic",
    "replan_topic", "replan_type", "REPLAN_FIELDS",
]

LOOP_FIELDS: tuple[str, ...] = (
    "time", "east", "north", "up", "latitude", "longitude", "course", "course_command",
    "course_rate_command", "heading", "bank", "pitch", "airspeed", "ground_speed", "vertical_speed",
)
"""The fields every state message starts with, written by the flight loop: time s; east/north/up m;
latitude/longitude deg; course, course_command, heading, bank, pitch rad; course_rate_command
rad/s; speeds m/s."""

EXPOSURE_FIELDS: tuple[str, ...] = ("exposure_rate", "exposure_planar", "exposure_slant", "arc_length")
"""The exposure meter's fields: exposure_rate per m of path (planar); exposure_planar/slant
cumulative; arc_length m flown so far."""

STATE_FIELDS: tuple[str, ...] = LOOP_FIELDS + EXPOSURE_FIELDS
"""Fields of the per-step vehicle message of a flight with the built-in meters, all float64, in
this order."""

WORLD_FRAME = "enu"
"""Parent frame of every vehicle's ``FrameTransform``: the local east-north-up frame."""

METADATA_NAME = "rosefly"
"""Name of the metadata record with the scenario, versions and statuses."""

SCENARIO_MEDIA_TYPE = "application/toml"

THREATS_TOPIC = "/threats"

MAP_TOPICS = ("/map/plans", "/map/threats", "/map/rings")
"""Topics of the map layers (``foxglove.GeoJSON`` at t = 0), written when ``[run] map = true``."""

FLIGHT_STATUS_KEY = "flight_status"
ERROR_KEY = "error"
SCENARIO_KEY = "scenario"
SCENARIO_FILE_KEY = "scenario_file"
STATUS_PREFIX = "status."
RESERVED_KEYS = frozenset({FLIGHT_STATUS_KEY, ERROR_KEY, SCENARIO_KEY, SCENARIO_FILE_KEY})
NS_PER_S = 1_000_000_000

_TOPIC = re.compile(r"/vehicles/(?P<vehicle>[^/]+)/(?P<kind>state|plan|replans)")
_FIELD_NAME = re.compile(r"[a-z][a-z0-9_]*")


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


def replan_topic(vehicle: str) -> str:
    """Topic of the ``rosefly.Replan`` messages of ``vehicle`` (one per in-flight event)."""
    return f"/vehicles/{vehicle}/replans"


def parse_topic(topic: str) -> tuple[str, str] | None:
    """``(vehicle, "state" | "plan" | "replans")`` of a state, plan or re-plan topic; None for any other topic."""
    match = _TOPIC.fullmatch(topic)
    return (match["vehicle"], match["kind"]) if match else None


def partial_path(path: Path) -> Path:
    """Where the log for ``path`` is written until it is complete: ``<path>.partial`` (:func:`partial_of`)."""
    return partial_of(path)


def check_state_fields(fields: Sequence[str]) -> tuple[str, ...]:
    """The state fields of a log, checked: :data:`LOOP_FIELDS` first, then distinct lower-case names.

    Raises
    ------
    FlightLogError
        Naming the offending field and what is allowed.
    """
    fields = tuple(fields)
    if fields[:len(LOOP_FIELDS)] != LOOP_FIELDS:
        raise FlightLogError(f"the state fields must start with the flight loop's fields {', '.join(LOOP_FIELDS)}; "
                             f"got {', '.join(map(str, fields[:len(LOOP_FIELDS)]))}")
    seen: set[str] = set()
    for name in fields:
        if not (isinstance(name, str) and _FIELD_NAME.fullmatch(name)) or keyword.iskeyword(name):
            raise FlightLogError(f"state field {name!r}: a field name is lower-case letters, digits and '_', "
                                 "starting with a letter (it becomes a protobuf field)")
        if name in seen:
            raise FlightLogError(f"state field {name!r} is given twice")
        seen.add(name)
    return fields


# --- message types, built at run time (no protoc step) -----------------------------------------

_D = descriptor_pb2.FieldDescriptorProto

_PLAN_FIELDS = (
    ("vehicle", _D.TYPE_STRING, False), ("method", _D.TYPE_STRING, False),
    ("cost", _D.TYPE_DOUBLE, False), ("length", _D.TYPE_DOUBLE, False),
    ("departure_course", _D.TYPE_DOUBLE, False), ("arrival_course", _D.TYPE_DOUBLE, False),
    ("path_east", _D.TYPE_DOUBLE, True), ("path_north", _D.TYPE_DOUBLE, True),
    ("arc_length", _D.TYPE_DOUBLE, True), ("cumulative_exposure", _D.TYPE_DOUBLE, True),
    ("course", _D.TYPE_DOUBLE, True), ("diagnostic_names", _D.TYPE_STRING, True),
    ("diagnostic_values", _D.TYPE_DOUBLE, True),
    # A global plan's candidates, one per homotopy class, cheapest first (empty for other planners):
    # cost, length (m), vertex count, the vertices of all concatenated (m), and the threats each
    # leaves on its left and right (comma-separated indices in the threat list).
    ("candidate_costs", _D.TYPE_DOUBLE, True), ("candidate_lengths", _D.TYPE_DOUBLE, True),
    ("candidate_sizes", _D.TYPE_INT32, True), ("candidate_east", _D.TYPE_DOUBLE, True),
    ("candidate_north", _D.TYPE_DOUBLE, True), ("candidate_left", _D.TYPE_STRING, True),
    ("candidate_right", _D.TYPE_STRING, True))
_THREAT_FIELDS = (("kind", _D.TYPE_STRING), ("east", _D.TYPE_DOUBLE), ("north", _D.TYPE_DOUBLE),
                  ("up", _D.TYPE_DOUBLE), ("power", _D.TYPE_DOUBLE), ("exponent", _D.TYPE_INT32))


@dataclass(frozen=True)
class MessageTypes:
    """The protobuf message classes of one log layout (they differ only in the state fields).

    Attributes
    ----------
    state, plan, threat, threat_list : type
        ``rosefly.VehicleState``, ``rosefly.Plan``, ``rosefly.Threat``, ``rosefly.ThreatList``.
    state_fields : tuple of str
        The fields of ``state``, in field-number order.
    """

    state: Any
    plan: Any
    threat: Any
    threat_list: Any
    state_fields: tuple[str, ...]


def _add_field(message: descriptor_pb2.DescriptorProto, name: str, number: int, kind: int,
               repeated: bool = False, type_name: str = "") -> None:
    f = message.field.add(name=name, number=number, type=kind,
                          label=_D.LABEL_REPEATED if repeated else _D.LABEL_OPTIONAL)
    if type_name:
        f.type_name = type_name


@functools.cache
def message_types(state_fields: tuple[str, ...] = STATE_FIELDS) -> MessageTypes:
    """The message classes of a log whose state messages hold ``state_fields`` (checked), cached.

    Each layout lives in a private descriptor pool: it never clashes with other descriptors in
    the default pool, nor with another layout's ``rosefly.VehicleState``.
    """
    state_fields = check_state_fields(state_fields)
    proto = descriptor_pb2.FileDescriptorProto(name="rosefly/flight_log.proto", package="rosefly",
                                               syntax="proto3")
    state = proto.message_type.add(name="VehicleState")
    for number, name in enumerate(state_fields, start=1):
        _add_field(state, name, number, _D.TYPE_DOUBLE)
    plan = proto.message_type.add(name="Plan")
    for number, (name, kind, repeated) in enumerate(_PLAN_FIELDS, start=1):
        _add_field(plan, name, number, kind, repeated)
    threat = proto.message_type.add(name="Threat")
    for number, (name, kind) in enumerate(_THREAT_FIELDS, start=1):
        _add_field(threat, name, number, kind)
    threat_list = proto.message_type.add(name="ThreatList")
    _add_field(threat_list, "threats", 1, _D.TYPE_MESSAGE, repeated=True, type_name=".rosefly.Threat")
    pool = descriptor_pool.DescriptorPool()
    pool.Add(proto)
    classes = {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"rosefly.{name}"))
               for name in ("VehicleState", "Plan", "Threat", "ThreatList")}
    return MessageTypes(state=classes["VehicleState"], plan=classes["Plan"], threat=classes["Threat"],
                        threat_list=classes["ThreatList"], state_fields=state_fields)


def state_fields_of(schema_data: bytes) -> tuple[str, ...]:
    """The state fields, in field-number order, of a ``rosefly.VehicleState`` schema in a log.

    Parameters
    ----------
    schema_data : bytes
        The schema record's data: a serialised ``FileDescriptorSet``.
    """
    for file_proto in descriptor_pb2.FileDescriptorSet.FromString(schema_data).file:
        for message in file_proto.message_type:
            if file_proto.package == "rosefly" and message.name == "VehicleState":
                return tuple(f.name for f in sorted(message.field, key=lambda f: f.number))
    raise FlightLogError("the state schema holds no rosefly.VehicleState message")


REPLAN_FIELDS = (
    ("vehicle", _D.TYPE_STRING, False), ("time", _D.TYPE_DOUBLE, False), ("event", _D.TYPE_STRING, False),
    ("outcome", _D.TYPE_STRING, False), ("reason", _D.TYPE_STRING, False), ("method", _D.TYPE_STRING, False),
    ("cost", _D.TYPE_DOUBLE, False), ("length", _D.TYPE_DOUBLE, False),
    ("path_east", _D.TYPE_DOUBLE, True), ("path_north", _D.TYPE_DOUBLE, True),
    ("arc_length", _D.TYPE_DOUBLE, True), ("cumulative_exposure", _D.TYPE_DOUBLE, True),
    ("course", _D.TYPE_DOUBLE, True))
"""Fields of ``rosefly.Replan``: time s; outcome ``switched``, ``kept`` or an ending status; the plan
switched to (empty path and NaN cost and length when none): m, planned exposure, rad."""


@functools.cache
def replan_type() -> Any:
    """The ``rosefly.Replan`` message class, in a file and pool of its own (so that the other message types,
    and every log without re-plans, are as before)."""
    proto = descriptor_pb2.FileDescriptorProto(name="rosefly/replan.proto", package="rosefly", syntax="proto3")
    message = proto.message_type.add(name="Replan")
    for number, (name, kind, repeated) in enumerate(REPLAN_FIELDS, start=1):
        _add_field(message, name, number, kind, repeated)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(proto)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName("rosefly.Replan"))
