"""Reading MCAP flight logs back: plans, threats, states and statuses as values.

The format is :mod:`.schema`'s; files are read with the ``mcap`` reader and decoded with
``mcap_protobuf``. The state columns are those the file's own schema declares (the flight loop's
fields, then its meters' columns), so a log written with an extra meter reads back with that
meter's columns too.

Before anything is decoded, the whole file is checked (:func:`check_integrity`): the MCAP magic at
both ends, the data-section CRC (every byte from the start of the file to ``DataEnd``) and the
summary CRC (every byte from the summary to the footer's CRC), then each chunk's own CRC as it is
read. A damaged or truncated log is a :class:`~.schema.FlightLogError`, one line naming the file
and what is wrong (``rosefly replay`` exits 2). A ``.partial`` log (a flight killed before it
closed its log) is recognised by its name; :func:`recover_partial_log` reads its complete chunks.
"""

from __future__ import annotations

import io
import math
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap.records import Attachment, Message, Schema
from mcap.records import Channel as McapChannel
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from rosefly.guidance import PassiveSensor, Radar, Threat

from .files import PARTIAL_SUFFIX
from .schema import (FLIGHT_STATUS_KEY, METADATA_NAME, SCENARIO_FILE_KEY, SCENARIO_KEY, SCENARIO_MEDIA_TYPE,
                     STATE_FIELDS, STATUS_PREFIX, THREATS_TOPIC, FlightLogError, parse_topic, state_fields_of)


__all__ = ["CandidateRecord", "PlanRecord", "ThreatRecord", "VehicleTrack", "FlightLog", "read_flight_log", "recover_partial_log",
           "check_integrity"]

_MAGIC = b"\x89MCAP0\r\n"
_FOOTER = struct.Struct("<BQQQI")  # opcode, record length, summary start, summary offset start, summary CRC
_FOOTER_OPCODE = 0x02
_DATA_END = struct.Struct("<BQI")  # opcode, record length, data-section CRC
_DATA_END_OPCODE = 0x0F

_THREAT_TYPES: dict[str, type[Threat]] = {cls.kind: cls for cls in (Radar, PassiveSensor)}


@dataclass(frozen=True)
class CandidateRecord:
    """One candidate of a global plan as logged: the best path of one homotopy class.

    Attributes
    ----------
    cost : float
        Its exposure.
    length : float
        m.
    path : numpy.ndarray, shape (N, 2)
        East/north vertices, m (read-only).
    left, right : tuple of int
        Indices of the threats (in the log's threat list) it leaves on its left and right.
    """

    cost: float
    length: float
    path: np.ndarray
    left: tuple[int, ...]
    right: tuple[int, ...]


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
    candidates : tuple of CandidateRecord
        A global plan's candidates, cheapest first (the plan is the first); empty otherwise.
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
    candidates: tuple[CandidateRecord, ...] = ()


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
        """The :class:`rosefly.guidance.Threat` this record describes."""
        try:
            cls = _THREAT_TYPES[self.kind]
        except KeyError:
            raise FlightLogError(f"unknown threat kind {self.kind!r}; known: {', '.join(_THREAT_TYPES)}") from None
        return cls(east=self.east, north=self.north, power=self.power, up=self.up)


@dataclass(frozen=True)
class ReplanRecord:
    """One in-flight event of a re-planning mission as logged (``/vehicles/<name>/replans``).

    Attributes
    ----------
    time : float
        s of flight time.
    event, outcome, reason : str
        What happened; ``"switched"`` (to ``path``), ``"kept"`` (the last plan) or the status that
        ended the flight; why not switched (empty when switched).
    method : str
    cost, length : float
        The plan switched to: planned exposure, m (NaN when none).
    path, arc_length, cumulative_exposure, course : numpy.ndarray
        Its vertices (N, 2) m, arc length m, planned exposure and course rad at each (empty when none).
    """

    time: float
    event: str
    outcome: str
    reason: str
    method: str
    cost: float
    length: float
    path: np.ndarray
    arc_length: np.ndarray
    cumulative_exposure: np.ndarray
    course: np.ndarray


def _replan_record(message: Any) -> ReplanRecord:
    return ReplanRecord(time=message.time, event=message.event, outcome=message.outcome, reason=message.reason,
                        method=message.method, cost=message.cost, length=message.length,
                        path=np.column_stack([np.asarray(message.path_east, float),
                                              np.asarray(message.path_north, float)]).reshape(-1, 2),
                        arc_length=np.asarray(message.arc_length, float),
                        cumulative_exposure=np.asarray(message.cumulative_exposure, float),
                        course=np.asarray(message.course, float))


@dataclass(frozen=True)
class VehicleTrack:
    """One vehicle read back: its plan (None if the flight failed before logging it) and states."""

    name: str
    plan: PlanRecord | None
    states: dict[str, np.ndarray]
    """State field -> array of shape (steps,), SI units, in log order: the fields of the file's
    state schema (:data:`~.schema.STATE_FIELDS` for a flight with the built-in meters)."""
    replans: tuple[ReplanRecord, ...] = ()
    """Its in-flight events, in time order (a re-planning mission's; empty otherwise)."""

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
                      diagnostics=dict(zip(message.diagnostic_names, message.diagnostic_values)),
                      candidates=_candidate_records(message))


def _candidate_records(message: Any) -> tuple[CandidateRecord, ...]:
    """The candidates of a plan message (none in a log written before they were logged)."""
    sizes = list(message.candidate_sizes)
    counts = {len(message.candidate_costs), len(message.candidate_lengths), len(message.candidate_left),
              len(message.candidate_right), len(sizes)}
    if len(counts) != 1 or sum(sizes) != len(message.candidate_east) or sum(sizes) != len(message.candidate_north) \
            or any(n < 2 for n in sizes):
        raise FlightLogError(f"the plan message of {message.vehicle!r} holds inconsistent candidate fields "
                             f"(sizes {sizes}, {len(message.candidate_east)} east and {len(message.candidate_north)} "
                             f"north values, {len(message.candidate_costs)} costs)")
    east, north = np.asarray(message.candidate_east, dtype=float), np.asarray(message.candidate_north, dtype=float)
    out, at = [], 0
    for k, n in enumerate(sizes):
        path = np.column_stack([east[at:at + n], north[at:at + n]])
        path.setflags(write=False)
        at += n
        sides = [tuple(int(i) for i in text.split(",") if i) for text in
                 (message.candidate_left[k], message.candidate_right[k])]
        out.append(CandidateRecord(cost=float(message.candidate_costs[k]), length=float(message.candidate_lengths[k]),
                                   path=path, left=sides[0], right=sides[1]))
    return tuple(out)


def read_flight_log(path: Path) -> FlightLog:
    """Read a flight log written by :class:`FlightLogWriter`, checking every CRC first.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    FlightLog

    Raises
    ------
    FlightLogError
        The file is missing, not MCAP, truncated, damaged (a CRC does not match: the whole file is
        covered, so a single flipped bit is found), an unfinished ``.partial`` log (see
        :func:`recover_partial_log`), or not a rosefly flight log; one line naming the file and
        what is wrong.
    """
    path = Path(path)
    data = _file_bytes(path)
    checked = check_integrity(path, data)
    try:
        log = _read(path, io.BytesIO(data))
    except FlightLogError:
        raise
    except Exception as exc:
        # mcap reports damaged files with many exception types (McapError, struct.error, zstd
        # errors, UnicodeDecodeError, ...): whatever it is, say which file and why.
        raise FlightLogError(f"{path}: not a complete MCAP flight log ({type(exc).__name__}: {exc})") from exc
    if not checked:  # a rosefly log always has its CRCs: one that has none may be damaged unseen
        raise FlightLogError(f"{path}: a flight log without its CRCs (zero): it cannot be checked for damage")
    return log


def _file_bytes(path: Path) -> bytes:
    """The whole file (a log is read at once: every byte is CRC-checked), or one line saying why not."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise FlightLogError(f"{path}: no such flight log") from None
    except IsADirectoryError:
        raise FlightLogError(f"{path}: is a folder, not a flight log") from None
    except OSError as exc:
        raise FlightLogError(f"{path}: cannot be read: {exc.strerror or exc}") from None


def _unfinished(path: Path, what: str) -> FlightLogError:
    """The error for a log without its end: a ``.partial`` name says a flight did not close it."""
    if path.name.endswith(PARTIAL_SUFFIX):
        return FlightLogError(f"{path}: an unfinished flight log (the flight was killed or could not write; "
                              f"{what}); recover its complete chunks with "
                              "rosefly.sim.logs.reader.recover_partial_log")
    return FlightLogError(f"{path}: truncated or not a complete MCAP file ({what})")


def check_integrity(path: Path, data: bytes) -> bool:
    """Check the MCAP framing and both whole-file CRCs of a flight log's bytes.

    The data-section CRC (in ``DataEnd``) covers every byte from the start of the file to the
    ``DataEnd`` record, the summary CRC (in the ``Footer``) every byte from the summary to the
    CRC itself, and the magic is compared at both ends: every byte of the file is checked.

    Parameters
    ----------
    path : pathlib.Path
        Named in the error.
    data : bytes
        The whole file.

    Returns
    -------
    bool
        Whether both CRCs were there to check (a writer may leave them 0, "not computed";
        :class:`FlightLogWriter` never does).

    Raises
    ------
    FlightLogError
        One line saying what is wrong.
    """
    size = len(data)
    if size < len(_MAGIC) or data[:len(_MAGIC)] != _MAGIC:
        raise FlightLogError(f"{path}: not an MCAP file (no MCAP magic at its start)")
    if size < 2 * len(_MAGIC) + _FOOTER.size or data[-len(_MAGIC):] != _MAGIC:
        raise _unfinished(path, f"{size} bytes without the MCAP footer at its end")
    footer_at = size - len(_MAGIC) - _FOOTER.size
    opcode, length, summary_start, _, summary_crc = _FOOTER.unpack_from(data, footer_at)
    if opcode != _FOOTER_OPCODE or length != _FOOTER.size - 9:
        raise FlightLogError(f"{path}: damaged: the MCAP footer record is malformed")
    if summary_start == 0:
        raise FlightLogError(f"{path}: MCAP file without a summary section: not a complete flight log")
    if not (len(_MAGIC) + _DATA_END.size <= summary_start < footer_at):
        raise FlightLogError(f"{path}: damaged: the footer points to a summary at byte {summary_start} of {size}")
    actual = zlib.crc32(memoryview(data)[summary_start:size - len(_MAGIC) - 4])
    if summary_crc != 0 and actual != summary_crc:  # 0: the writer did not compute it (MCAP spec)
        raise FlightLogError(f"{path}: damaged: the summary section fails its CRC "
                             f"(stored {summary_crc:#010x}, computed {actual:#010x})")
    data_end = summary_start - _DATA_END.size
    opcode, length, data_crc = _DATA_END.unpack_from(data, data_end)
    if opcode != _DATA_END_OPCODE or length != 4:
        raise FlightLogError(f"{path}: damaged: no MCAP DataEnd record before the summary")
    actual = zlib.crc32(memoryview(data)[:data_end])
    if data_crc != 0 and actual != data_crc:
        raise FlightLogError(f"{path}: damaged: the data section fails its CRC "
                             f"(stored {data_crc:#010x}, computed {actual:#010x})")
    return data_crc != 0 and summary_crc != 0


def recover_partial_log(path: Path) -> FlightLog:
    """What can be read from an unfinished log (a ``.partial`` left by a killed flight).

    The MCAP writer writes messages in chunks, each with its own CRC: the chunks that were
    complete when the flight stopped are read (and checked), the rest is dropped. The metadata
    are written at close, so a recovered log has ``flight_status = "partial"``, no vehicle
    statuses and the scenario name of its attachment.

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    FlightLog

    Raises
    ------
    FlightLogError
        Not even the scenario attachment and a complete chunk could be read.
    """
    path = Path(path)
    data = _file_bytes(path)
    if data[:len(_MAGIC)] != _MAGIC:
        raise FlightLogError(f"{path}: not an MCAP file (no MCAP magic at its start); nothing can be recovered")
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    attachments: list[Any] = []
    messages: list[Any] = []
    try:
        for record in StreamReader(io.BytesIO(data), validate_crcs=True, record_size_limit=len(data)).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, McapChannel):
                channels[record.id] = record
            elif isinstance(record, Attachment):
                attachments.append(record)
            elif isinstance(record, Message):
                messages.append(record)
    except Exception:  # noqa: BLE001 - where the file stops or turns bad, the recovery stops
        pass
    if not attachments:
        raise FlightLogError(f"{path}: an unfinished flight log too short to hold its scenario; nothing can be "
                             "recovered")
    attachment = attachments[0]
    scenario_name = attachment.name.removesuffix(".toml")
    metadata = {SCENARIO_KEY: scenario_name, SCENARIO_FILE_KEY: attachment.name, FLIGHT_STATUS_KEY: "partial"}
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}

    def decoded() -> Any:
        for message in messages:
            channel = channels.get(message.channel_id)
            if channel is None or channel.schema_id not in schemas:
                continue
            if channel.id not in decoders:
                decoders[channel.id] = factory.decoder_for(channel.message_encoding, schemas[channel.schema_id])
            if decoders[channel.id] is not None:
                yield None, channel, message, decoders[channel.id](message.data)

    try:
        return _assemble(path, metadata, attachment.data.decode("utf-8"), channels, schemas, decoded())
    except Exception as exc:  # noqa: BLE001
        raise FlightLogError(f"{path}: an unfinished flight log that cannot be recovered "
                             f"({type(exc).__name__}: {exc})") from None


def _read(path: Path, stream: Any) -> FlightLog:
    reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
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
    topics = [c.topic for c in summary.channels.values() if parse_topic(c.topic) is not None]
    # File order is write order, and the writer keeps each vehicle's times nondecreasing. The
    # foxglove messages duplicate the states and are skipped.
    messages = reader.iter_decoded_messages(topics=[*topics, THREATS_TOPIC], log_time_order=False)
    return _assemble(path, metadata, scenario_text, summary.channels, summary.schemas, messages)


def _assemble(path: Path, metadata: dict[str, str], scenario_text: str, channels: dict[int, Any],
              schemas: dict[int, Any], messages: Any) -> FlightLog:
    """A :class:`FlightLog` from the file's metadata, channels, schemas and decoded messages."""
    statuses = {k[len(STATUS_PREFIX):]: v for k, v in metadata.items() if k.startswith(STATUS_PREFIX)}
    topics: dict[str, tuple[str, str]] = {}
    fields = STATE_FIELDS  # of a flight that failed before logging a state
    for channel in channels.values():
        parsed = parse_topic(channel.topic)
        if parsed is not None:
            topics[channel.topic] = parsed
            if parsed[1] == "state":  # every vehicle of a flight has the same layout
                fields = state_fields_of(schemas[channel.schema_id].data)
    names = sorted({vehicle for vehicle, _ in topics.values()} | set(statuses))
    plans: dict[str, PlanRecord] = {}
    rows: dict[str, list[tuple[float, ...]]] = {name: [] for name in names}
    replans: dict[str, list[ReplanRecord]] = {name: [] for name in names}
    threats: tuple[ThreatRecord, ...] = ()
    for _, channel, _, message in messages:
        if channel.topic == THREATS_TOPIC:
            threats = tuple(ThreatRecord(kind=t.kind, east=t.east, north=t.north, up=t.up, power=t.power,
                                         exponent=t.exponent) for t in message.threats)
            continue
        if channel.topic not in topics:
            continue
        vehicle, kind = topics[channel.topic]
        if kind == "plan":
            try:
                plans[vehicle] = _plan_record(message)
            except FlightLogError as exc:
                raise FlightLogError(f"{path}: {exc}") from None
        elif kind == "replans":
            replans[vehicle].append(_replan_record(message))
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
        vehicles[name] = VehicleTrack(name=name, plan=plans.get(name), states=states, replans=tuple(replans[name]))
    return FlightLog(path=path, scenario_name=metadata[SCENARIO_KEY], scenario_text=scenario_text,
                     metadata=metadata, statuses=statuses, threats=threats, vehicles=vehicles)
