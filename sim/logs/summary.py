"""Run summaries: a batch's ``summary.json`` and ``summary.csv``, written and read here only.

A run summary (:class:`RunSummary`) lists every scenario of a batch in file order
(:class:`ScenarioRecord`): its file, name, log, picture and recording, and either its vehicles
(a :class:`VehicleRecord` per flown vehicle, the flight's own report) or the error that stopped
it, with its traceback. A campaign's per-run records (:class:`RunRecord`) hold the same
:class:`VehicleRecord`, with the run's index, error and dispersion draws. The batch writes it (:func:`write_summary`); ``report.md`` and the
regression read it back (:func:`read_summary`) into the same types. Apart from the batch's wall
time, the same batch gives the same ``summary.json`` (flights are deterministic).

``summary.json``::

    {"batch": {"scenarios": 2, "failed": 0, "wall_time": 3.1, "jobs": 2},
     "scenarios": [{"scenario": "radar_symmetric", "file": "scenarios/radar_symmetric.toml",
                    "log": "...mcap", "png": "...png", "rrd": null, "error": null, "traceback": null,
                    "vehicles": [{"name": "c172", "aircraft": "c172x", "status": "arrived", ...}]}]}

An interrupted batch (SIGINT, SIGTERM) adds ``"interrupted": "SIGINT"`` to ``batch``; its
scenarios that were flying have vehicles of status ``interrupted`` and an ``error`` starting
``interrupted:``, those never started no vehicles and an ``error`` starting ``not started:``. Both
files are written to a temporary name and renamed, so a reader never sees half a summary.

Numbers that are not finite (a miss distance never measured) are written as ``null``, so the file
is strict JSON, and read back as None. ``summary.csv`` has a row per vehicle (one per scenario
without vehicles): ``file``, ``scenario``, ``error``, then the vehicle's fields.

Only the standard library is imported: reading a summary never loads the flight's dependencies.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path, PurePosixPath
from typing import Any

from rosefly.aircraft.errors import PicklableError

from .files import atomic_output
from .status import Status

__all__ = ["SUMMARY_JSON", "SUMMARY_CSV", "REPORT_FIELDS", "SummaryError", "VehicleRecord", "ScenarioRecord",
           "BatchInfo", "RunSummary", "RunRecord", "RUN_FIELDS", "RUN_NUMBERS", "RUN_SENSED",
           "RUN_REPLANNING", "RUN_EXTRAS", "DRAW_PREFIX", "strict_json", "write_summary", "parse_summary", "read_summary",
           "scenario_key", "atomic_write_text"]

SUMMARY_JSON = "summary.json"
SUMMARY_CSV = "summary.csv"


class SummaryError(PicklableError, ValueError):
    """A summary file that cannot be used as written.

    Parameters
    ----------
    source : str
        The file.
    field : str or None
        Path of the offending field (e.g. ``"scenarios[0].vehicles[1].status"``), or None for
        errors of the whole file.
    reason : str
        What is wrong and what is allowed.
    """

    def __init__(self, source: str, field: str | None, reason: str) -> None:
        self.source, self.field, self.reason = source, field, reason
        super().__init__(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")


@dataclass(frozen=True, kw_only=True)
class VehicleRecord:
    """What one vehicle planned and what it realised: a flight's report, and a summary's entry.

    A flight (:func:`rosefly.sim.flight.fly`) fills every field. A record read from a summary holds what
    the file holds: None for a number that was not finite; a baseline records only ``status``
    and the compared quantities, the rest None.

    Attributes
    ----------
    name : str
        Vehicle name.
    aircraft : str
        JSBSim model.
    status : str
        ``arrived``, ``missed``, ``timeout`` or ``failed: <why>`` (see :mod:`rosefly.sim.flight`).
    method : str
        Planner of its plan.
    guidance_law : str
        ``law.name`` of the law that flew it: ``feedback``, ``open-loop`` (heading laws),
        ``path-follower``, or a registered law.
    planned_cost : float
        Exposure of the plan (m**-3 for radars of power 1).
    planned_length : float
        m.
    realised_planar, realised_slant : float
        Exposure received in flight with ground range and with 3D range.
    realised_time : float
        Planar exposure rate integrated over time (m**-4 s for a radar of power 1).
    ratio : float
        ``realised_planar / planned_cost``.
    flown_length : float
        Ground-track length flown, m.
    flight_time : float
        Simulated time of the last guidance tick, s: the FDM steps flown times ``dt``.
    miss_distance : float
        Closest ground distance to the goal, m.
    max_saturation_time : float
        Longest run of consecutive guidance ticks whose turn-rate command is at the aircraft's
        limit, times the tick (each command is held for one tick), s.
    max_altitude_error, max_airspeed_error : float
        Largest deviation from the commanded altitude (m) and true airspeed (m/s).
    log_path : str or None
        The flight's MCAP log (None for a flight flown without one, as a campaign's runs are).
    plan_converged : bool
        False when the planner stopped before converging (``Plan.converged``; the plan may be
        sub-optimal), so a batch records what an interactive run shows as a PlanningWarning.
    plan_message : str
        The planner's note when it stopped early (``Plan.message``), else empty.
    extra : mapping of str to float
        Report fields of meters beyond the built-in ones (see :mod:`rosefly.sim.meters`), in meter order.
    """

    name: str
    aircraft: str | None = None
    status: str | None = None
    method: str | None = None
    guidance_law: str | None = None
    planned_cost: float | None = None
    planned_length: float | None = None
    realised_planar: float | None = None
    realised_slant: float | None = None
    realised_time: float | None = None
    ratio: float | None = None
    flown_length: float | None = None
    flight_time: float | None = None
    miss_distance: float | None = None
    max_saturation_time: float | None = None
    max_altitude_error: float | None = None
    max_airspeed_error: float | None = None
    log_path: str | None = None
    plan_converged: bool | None = None
    plan_message: str | None = None
    extra: Mapping[str, float | None] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        """Field names to values, for JSON and CSV: :data:`REPORT_FIELDS`, then ``extra``'s fields."""
        return {**{name: getattr(self, name) for name in REPORT_FIELDS}, **self.extra}

    def value(self, name: str) -> Any:
        """The field ``name``: one of :data:`REPORT_FIELDS` or of ``extra`` (None if absent)."""
        return getattr(self, name) if name in _REPORT_FIELD_SET else self.extra.get(name)


REPORT_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(VehicleRecord) if f.name != "extra")
"""The fields a summary holds for every vehicle, in order (``summary.csv``'s vehicle columns)."""

_REPORT_FIELD_SET = frozenset(REPORT_FIELDS)
_TEXT_FIELDS = frozenset({"name", "aircraft", "status", "method", "guidance_law", "log_path", "plan_message"})
_FLAG_FIELDS = frozenset({"plan_converged"})


RUN_NUMBERS: tuple[str, ...] = ("planned_cost", "planned_length", "realised_planar", "realised_slant",
                                 "realised_time", "ratio", "flown_length", "flight_time", "miss_distance",
                                 "max_altitude_error", "max_airspeed_error")
"""The :class:`VehicleRecord` numbers a campaign keeps for every vehicle and run."""
RUN_SENSED: tuple[str, ...] = ("detection_probability", "signature_exposure")
"""The detection meter's numbers (:mod:`rosefly.sim.meters.detection`) a campaign keeps when its flights
report them (a scenario with a signature or a detector): columns after :data:`RUN_NUMBERS`, in the vehicle's
``extra``. Over terrain the ``realised_*`` numbers are already what the threats saw
(:mod:`rosefly.sim.meters.visibility`)."""
RUN_REPLANNING: tuple[str, ...] = ("replans", "realised_ignoring", "realised_clairvoyant", "replanning_fraction")
"""A re-planning campaign's numbers (:mod:`rosefly.sim.runs.replanning_value`), kept when its runs report them:
the re-plans switched to, the realised planar exposure of the same run flown on the take-off plan that ignores
what is learnt in flight (a) and on the clairvoyant plan of the run's true threats (c), and the fraction
(a - b) / (a - c) of the saving re-planning (b, the run's own flight) achieves; columns after
:data:`RUN_SENSED`."""
RUN_EXTRAS: tuple[str, ...] = RUN_SENSED + RUN_REPLANNING
"""The optional columns of a campaign record, in order (from the vehicle's ``extra``)."""
RUN_FIELDS: tuple[str, ...] = ("run", "vehicle", "status", "error", "method", "guidance_law") + RUN_NUMBERS
"""The columns of every campaign record (``campaign.parquet``), in order; the draws follow as ``draw.<quantity>``."""
DRAW_PREFIX = "draw."


@dataclass(frozen=True, kw_only=True)
class RunRecord:
    """One vehicle in one run of a campaign: its :class:`VehicleRecord`, the run's error and draws.

    The vehicle holds what a campaign keeps of a flight's report (its name, status, method, law and
    :data:`RUN_NUMBERS`, a number that is not finite as None); its other fields are None. A row of
    ``campaign.parquet`` is :meth:`to_row`, read back by :meth:`from_row`.

    Attributes
    ----------
    run : int
        The run's index.
    vehicle : VehicleRecord
    error : str or None
        The traceback of a run that failed (its vehicle's status ``failed: <cause>``).
    draws : mapping of str to float
        The run's dispersion draws (:attr:`rosefly.sim.dispersions.Realisation.draws`), in draw order.
    """

    run: int
    vehicle: VehicleRecord
    error: str | None = None
    draws: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def of_flight(cls, run: int, flown: VehicleRecord, draws: Mapping[str, float],
                  extra: Mapping[str, float | None] | None = None) -> RunRecord:
        """The record of a vehicle of run ``run`` that flew (``flown``: the flight's report); ``extra``: numbers
        of :data:`RUN_EXTRAS` measured beyond the flight (a re-planning campaign's, None where undefined)."""
        numbers = {name: _finite(getattr(flown, name)) for name in RUN_NUMBERS}
        given = {**dict(flown.extra), **dict(extra or {})}
        sensed = {name: _finite(given[name]) for name in RUN_EXTRAS if name in given}
        vehicle = VehicleRecord(name=flown.name, status=flown.status, method=flown.method,
                                guidance_law=flown.guidance_law, **numbers, extra=sensed)
        return cls(run=run, vehicle=vehicle, draws=dict(draws))

    @classmethod
    def failed(cls, run: int, name: str, exc: BaseException, draws: Mapping[str, float]) -> RunRecord:
        """The record of vehicle ``name`` in run ``run`` stopped by ``exc`` (status and traceback kept short)."""
        status = Status.failure(f"{type(exc).__name__}: {exc}")[:500]
        return cls(run=run, vehicle=VehicleRecord(name=name, status=status), draws=dict(draws),
                   error="".join(traceback.format_exception(exc))[-4000:])

    def to_row(self) -> dict[str, Any]:
        """The Parquet row: :data:`RUN_FIELDS`, the :data:`RUN_EXTRAS` numbers the vehicle has, then the
        draws (``draw.<quantity>``)."""
        v = self.vehicle
        return {"run": self.run, "vehicle": v.name, "status": v.status, "error": self.error, "method": v.method,
                "guidance_law": v.guidance_law, **{name: getattr(v, name) for name in RUN_NUMBERS},
                **{name: v.extra[name] for name in RUN_EXTRAS if name in v.extra},
                **{f"{DRAW_PREFIX}{k}": x for k, x in self.draws.items()}}

    @classmethod
    def from_row(cls, row: Mapping[str, Any]) -> RunRecord:
        """The record of a Parquet row (:meth:`to_row`; a draw that is null was not drawn)."""
        vehicle = VehicleRecord(name=row["vehicle"], status=row["status"], method=row["method"],
                                guidance_law=row["guidance_law"], **{name: row[name] for name in RUN_NUMBERS},
                                extra={name: row[name] for name in RUN_EXTRAS if name in row})
        draws = {k[len(DRAW_PREFIX):]: x for k, x in row.items() if k.startswith(DRAW_PREFIX) and x is not None}
        return cls(run=row["run"], vehicle=vehicle, error=row["error"], draws=draws)


def _finite(value: float | None) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


@dataclass(frozen=True)
class ScenarioRecord:
    """One scenario of a run: its vehicles, or the error that stopped it.

    Attributes
    ----------
    file : str
        The scenario file, as the batch was given it.
    scenario : str or None
        Its name (None when it could not be loaded).
    vehicles : tuple of VehicleRecord
        In scenario order; empty when it failed.
    log, png, rrd : str or None
        Paths of the flight's MCAP log, picture and Rerun recording.
    error : str or None
        Why the scenario failed (``"<type>: <message>"``), if it did.
    traceback : str or None
        The formatted traceback of that error.
    """

    file: str
    scenario: str | None = None
    vehicles: tuple[VehicleRecord, ...] = ()
    log: str | None = None
    png: str | None = None
    rrd: str | None = None
    error: str | None = None
    traceback: str | None = None

    @property
    def ok(self) -> bool:
        """True when the scenario flew and every vehicle arrived."""
        return self.error is None and all(v.status == Status.ARRIVED for v in self.vehicles)

    def vehicle_map(self) -> dict[str, VehicleRecord]:
        """The vehicles by name, in scenario order."""
        return {v.name: v for v in self.vehicles}

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` entry."""
        return {"scenario": self.scenario, "file": self.file, "log": self.log, "png": self.png, "rrd": self.rrd,
                "error": self.error, "traceback": self.traceback, "vehicles": [v.to_dict() for v in self.vehicles]}


@dataclass(frozen=True)
class BatchInfo:
    """The batch a summary comes from.

    Attributes
    ----------
    scenarios, failed : int
        Scenarios flown, and those not ok (an error, or a vehicle that did not arrive).
    wall_time : float
        s.
    jobs : int
        Flights run at once.
    interrupted : str or None
        The signal that stopped the batch (``"SIGINT"``, ``"SIGTERM"``), or None when it ran to its end.
    """

    scenarios: int
    failed: int
    wall_time: float
    jobs: int
    interrupted: str | None = None


@dataclass(frozen=True)
class RunSummary:
    """A run's scenarios in file order, and the batch (None when it is not known).

    Attributes
    ----------
    scenarios : tuple of ScenarioRecord
    batch : BatchInfo or None
    """

    scenarios: tuple[ScenarioRecord, ...]
    batch: BatchInfo | None = None

    @property
    def ok(self) -> bool:
        """True when every scenario flew and every vehicle arrived."""
        return all(s.ok for s in self.scenarios)

    def to_dict(self) -> dict[str, Any]:
        """The content of ``summary.json`` (strict JSON: non-finite numbers as None)."""
        out: dict[str, Any] = {}
        if self.batch is not None:
            b = self.batch
            out["batch"] = {"scenarios": b.scenarios, "failed": b.failed, "wall_time": b.wall_time, "jobs": b.jobs}
            if b.interrupted is not None:  # only then: a batch that ran to its end reads as before
                out["batch"]["interrupted"] = b.interrupted
        out["scenarios"] = [s.to_dict() for s in self.scenarios]
        return strict_json(out)


def strict_json(value: Any) -> Any:
    """``value`` with non-finite floats (a miss distance that was never measured) as None: strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


# --- writing ------------------------------------------------------------------------------------

def _csv_fields(summary: RunSummary) -> tuple[str, ...]:
    extra = dict.fromkeys(k for s in summary.scenarios for v in s.vehicles for k in v.extra)
    return ("file", "scenario", "error") + REPORT_FIELDS + tuple(extra)


def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`~rosefly.sim.logs.files.atomic_output`:
    ``path`` holds the old content or the new one, never a part."""
    path = Path(path)
    with atomic_output(path) as f:
        f.write(text.encode("utf-8"))
    return path


def write_summary(summary: RunSummary, folder: Path) -> tuple[Path, Path]:
    """Write ``summary.json`` and ``summary.csv`` into ``folder`` (which must exist), each to a
    temporary name renamed when complete.

    Returns
    -------
    tuple of pathlib.Path
        The JSON and the CSV file.
    """
    folder = Path(folder)
    json_path = folder / SUMMARY_JSON
    atomic_write_text(json_path, json.dumps(summary.to_dict(), indent=2, allow_nan=False) + "\n")
    csv_path = folder / SUMMARY_CSV
    f = io.StringIO(newline="")
    writer = csv.DictWriter(f, fieldnames=_csv_fields(summary))
    writer.writeheader()
    for s in summary.scenarios:
        base = {"file": s.file, "scenario": s.scenario, "error": s.error}
        if not s.vehicles:
            writer.writerow(base)
        for v in s.vehicles:
            writer.writerow({**base, **v.to_dict()})
    atomic_write_text(csv_path, f.getvalue())
    return json_path, csv_path


# --- reading ------------------------------------------------------------------------------------

def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _optional(source: str, where: str, value: Any, kind: str) -> Any:
    """``value`` if it is None or of ``kind`` ("text" or "number"), else a SummaryError."""
    if (value is None or (kind == "text" and isinstance(value, str)) or (kind == "number" and _is_number(value))
            or (kind == "flag" and isinstance(value, bool))):
        return float(value) if kind == "number" and value is not None else value
    what = {"text": "a string", "number": "a number", "flag": "true or false"}[kind]
    raise SummaryError(source, where, f"{value!r} is not {what} (or null)")


def _kind(name: str) -> str:
    """How a report field is stored: "text", "flag" or "number"."""
    return "text" if name in _TEXT_FIELDS else "flag" if name in _FLAG_FIELDS else "number"


def _vehicle(source: str, where: str, entry: Any) -> VehicleRecord:
    if not isinstance(entry, Mapping) or not isinstance(entry.get("name"), str):
        raise SummaryError(source, f"{where}.name", "missing or not a string")
    if not isinstance(entry.get("status"), str):
        raise SummaryError(source, f"{where}.status", "missing or not a string")
    values: dict[str, Any] = {}
    for name in REPORT_FIELDS:
        if name not in entry:
            raise SummaryError(source, f"{where}.{name}", "missing; a summary holds every field of a flight's report: "
                               + ", ".join(REPORT_FIELDS))
        values[name] = _optional(source, f"{where}.{name}", entry[name], _kind(name))
    extra = {k: _optional(source, f"{where}.{k}", v, "number") for k, v in entry.items() if k not in _REPORT_FIELD_SET}
    return VehicleRecord(**values, extra=extra)


def _scenario(source: str, where: str, entry: Any) -> ScenarioRecord:
    if not isinstance(entry, Mapping) or not isinstance(entry.get("file"), str):
        raise SummaryError(source, f"{where}.file", "missing or not a string")
    vehicles = entry.get("vehicles", [])
    if not isinstance(vehicles, list):
        raise SummaryError(source, f"{where}.vehicles", "not a list")
    records = tuple(_vehicle(source, f"{where}.vehicles[{j}]", v) for j, v in enumerate(vehicles))
    names = [v.name for v in records]
    for j, name in enumerate(names):
        if name in names[:j]:
            raise SummaryError(source, f"{where}.vehicles[{j}].name", f"vehicle {name!r} is listed twice")
    text = {k: _optional(source, f"{where}.{k}", entry.get(k), "text")
            for k in ("scenario", "log", "png", "rrd", "error", "traceback")}
    return ScenarioRecord(file=entry["file"], vehicles=records, **text)


def _batch(source: str, data: Any) -> BatchInfo | None:
    if data is None:
        return None
    if not isinstance(data, Mapping):
        raise SummaryError(source, "batch", "not a table")
    values = {}
    for name in ("scenarios", "failed", "wall_time", "jobs"):
        value = data.get(name)
        whole = name != "wall_time"
        if not _is_number(value) or (whole and not float(value).is_integer()):
            raise SummaryError(source, f"batch.{name}", f"{value!r} is not a {'whole ' if whole else ''}number")
        values[name] = float(value) if name == "wall_time" else int(value)
    interrupted = data.get("interrupted")
    if interrupted is not None and not isinstance(interrupted, str):
        raise SummaryError(source, "batch.interrupted", f"{interrupted!r} is not a signal name (or null)")
    return BatchInfo(**values, interrupted=interrupted)


def parse_summary(data: Any, source: str = "summary") -> RunSummary:
    """Validate a parsed ``summary.json``.

    Parameters
    ----------
    data : object
        The file's JSON (or :meth:`RunSummary.to_dict`).
    source : str
        Label used in error messages (the file).

    Returns
    -------
    RunSummary

    Raises
    ------
    SummaryError
        Naming the file and the field: a summary without the fields a batch writes, a value of
        the wrong type, or a vehicle listed twice in one scenario.
    """
    if not isinstance(data, Mapping) or not isinstance(data.get("scenarios"), list):
        raise SummaryError(source, "scenarios", "missing or not a list; expected a batch's summary.json")
    scenarios = tuple(_scenario(source, f"scenarios[{i}]", entry) for i, entry in enumerate(data["scenarios"]))
    return RunSummary(scenarios=scenarios, batch=_batch(source, data.get("batch")))


def read_summary(path: str | Path) -> RunSummary:
    """Read and validate a ``summary.json`` file (see :func:`parse_summary`).

    Raises
    ------
    SummaryError
        A missing, unreadable or malformed file, naming the file (and the field).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SummaryError(str(path), None, "no such summary file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SummaryError(str(path), None, f"cannot read the summary: {exc}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SummaryError(str(path), None, f"not valid JSON ({exc})") from exc
    return parse_summary(data, str(path))


def scenario_key(file: str | Path, root: str | Path | None = None) -> str:
    """The key of a scenario file in a baseline and a run's records: a POSIX path, relative to ``root``
    when below it.

    Parameters
    ----------
    file : str or Path
        The scenario file as written in a summary's ``file`` (relative to ``root`` or absolute).
    root : path, optional
        The directory keys are relative to; default the working directory (the repository).

    Returns
    -------
    str
        E.g. ``"scenarios/radar_symmetric.toml"``; an absolute POSIX path for files outside ``root``.
    """
    text = str(file).replace("\\", "/")  # a summary written on Windows
    base = Path(root) if root is not None else Path.cwd()
    absolute = Path(os.path.normpath(base / text))
    for top in (Path(os.path.abspath(base)), base.resolve()):
        try:
            return absolute.relative_to(top).as_posix()
        except ValueError:
            continue
    return PurePosixPath(absolute.as_posix()).as_posix()
