"""Reading MCAP flight logs back: plans, threats, states and statuses as values.

The format is :mod:`.schema`'s; files are read with the ``mcap`` reader and decoded with
``mcap_protobuf``. The state columns are those the file's own schema declares (the flight loop's
fields, then its meters' columns), so a log written with an extra meter reads back with that
meter's columns too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from rosefly.guidance import PassiveSensor, Radar, Threat

from .schema import (FLIGHT_STATUS_KEY, METADATA_NAME, SCENARIO_FILE_KEY, SCENARIO_KEY, SCENARIO_MEDIA_TYPE,
                     STATE_FIELDS, STATUS_PREFIX, THREATS_TOPIC, FlightLogError, parse_topic, state_fields_of)

__all__ = ["PlanRecord", "ThreatRecord", "VehicleTrack", "FlightLog", "read_flight_log"]

_THREAT_TYPES: dict[str, type[Threat]] = {cls.kind: cls for cls in (Radar, PassiveSensor)}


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
    """State field -> array of shape (steps,), SI units, in log order: the fields of the file's
    state schema (:data:`~.schema.STATE_FIELDS` for a flight with the built-in meters)."""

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
        return self.metadata.get(FLIGHT_STATUS_KEY) != "complete"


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
    for key in (SCENARIO_KEY, SCENARIO_FILE_KEY, FLIGHT_STATUS_KEY):
        if key not in metadata:
            raise FlightLogError(f"{path}: {METADATA_NAME!r} metadata lacks {key!r}: not a rosefly flight log")
    scenario_text = ""
    for attachment in reader.iter_attachments():
        if attachment.name == metadata[SCENARIO_FILE_KEY] and attachment.media_type == SCENARIO_MEDIA_TYPE:
            scenario_text = attachment.data.decode("utf-8")
            break
    else:
        raise FlightLogError(f"{path}: the scenario attachment {metadata[SCENARIO_FILE_KEY]!r} is missing")
    statuses = {k[len(STATUS_PREFIX):]: v for k, v in metadata.items() if k.startswith(STATUS_PREFIX)}

    topics: dict[str, tuple[str, str]] = {}
    fields = STATE_FIELDS  # of a flight that failed before logging a state
    for channel in summary.channels.values():
        parsed = parse_topic(channel.topic)
        if parsed is not None:
            topics[channel.topic] = parsed
            if parsed[1] == "state":  # every vehicle of a flight has the same layout
                fields = state_fields_of(summary.schemas[channel.schema_id].data)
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
            rows[vehicle].append(tuple(getattr(message, name) for name in fields))
    vehicles = {}
    for name in names:
        table = np.array(rows[name], dtype=float).reshape(-1, len(fields))
        states = {}
        for i, field_name in enumerate(fields):
            column = np.ascontiguousarray(table[:, i])
            column.setflags(write=False)
            states[field_name] = column
        vehicles[name] = VehicleTrack(name=name, plan=plans.get(name), states=states)
    return FlightLog(path=path, scenario_name=metadata[SCENARIO_KEY], scenario_text=scenario_text,
                     metadata=metadata, statuses=statuses, threats=threats, vehicles=vehicles)
