"""Regression on realised exposure: a batch's vehicles compared with a baseline file.

For every vehicle of every scenario the baseline records its status and four realised
quantities: planar and slant exposure, miss distance and flight time. A run (scenario files
flown by :func:`sim.batch.run_batch`, or a batch's ``summary.json``) is compared with it: a
quantity that moved by more than its tolerance, a changed status, a scenario that could not be
flown, or a scenario or vehicle present on one side only is a regression.

The baseline is JSON::

    {
      "version": 1,
      "tolerances": {"realised_planar": {"rel": 1e-6}, "realised_slant": {"rel": 1e-6},
                     "miss_distance": {"abs": 0.5}, "flight_time": {"abs": 0.05}},
      "scenarios": {
        "scenarios/radar_symmetric.toml": {
          "scenario": "radar_symmetric",
          "tolerances": {"miss_distance": {"abs": 2.0}},
          "note": "optional: why the override",
          "vehicles": {"c172": {"status": "arrived", "realised_planar": 6.16e-13, ...}}
        }
      }
    }

Scenarios are keyed by their file as written in the summary's ``file``, normalised to a POSIX
path relative to the working directory (the repository root) when it lies below it. A
tolerance allows ``max(abs, rel * |baseline value|)`` (units of the quantity: m**-3 for the
exposure of radars of power 1, m, s); a scenario's own ``tolerances`` replace the defaults of
the quantities they name. Flights are deterministic to the last bit on one machine; the
default tolerances leave a margin for other CPUs and libm versions.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from .tables import Column, format_table

__all__ = ["QUANTITIES", "DEFAULT_TOLERANCES", "BASELINE_VERSION", "RegressError", "Tolerance",
           "VehicleRecord", "ScenarioRecord", "Baseline", "Change", "Comparison", "scenario_key",
           "records_from_summary", "read_summary", "collect_records", "load_baseline", "parse_baseline",
           "baseline_from_records", "write_baseline", "compare", "format_comparison", "regress_command"]

# The compared quantities, in table order (keys of sim.flight.VehicleReport).
QUANTITIES = ("realised_planar", "realised_slant", "miss_distance", "flight_time")
BASELINE_VERSION = 1
_LOWER_IS_BETTER = {"realised_planar": True, "realised_slant": True, "miss_distance": True, "flight_time": None}


class RegressError(ValueError):
    """A baseline or summary file that cannot be used as written.

    Parameters
    ----------
    source : str
        The file.
    field : str or None
        Path of the offending field (e.g. ``"scenarios.a.toml.vehicles.c172.status"``), or None
        for errors of the whole file.
    reason : str
        What is wrong and what is allowed.
    """

    def __init__(self, source: str, field: str | None, reason: str) -> None:
        self.source, self.field, self.reason = source, field, reason
        super().__init__(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")


@dataclass(frozen=True)
class Tolerance:
    """How far a quantity may move: ``max(abs, rel * |baseline value|)``.

    Attributes
    ----------
    abs : float
        Absolute allowance in the quantity's unit (m**-3, m or s); 0 for none.
    rel : float
        Allowance relative to the baseline value (dimensionless); 0 for none.
    """

    abs: float = 0.0
    rel: float = 0.0

    def allowed(self, old: float) -> float:
        """The largest allowed ``|new - old|`` for a baseline value ``old``."""
        return max(self.abs, self.rel * abs(old))

    def within(self, old: float | None, new: float | None) -> bool:
        """True when ``new`` is within tolerance of ``old`` (equal non-finite values included)."""
        if old is None or new is None:
            return old is None and new is None
        if math.isnan(old) or math.isnan(new):
            return math.isnan(old) and math.isnan(new)
        if math.isinf(old) or math.isinf(new):
            return old == new
        return abs(new - old) <= self.allowed(old)

    def to_dict(self) -> dict[str, float]:
        """The JSON form: only the non-zero allowances (``abs`` when both are zero)."""
        out = {k: v for k, v in (("abs", self.abs), ("rel", self.rel)) if v}
        return out or {"abs": 0.0}

    def describe(self) -> str:
        """Short text, e.g. ``rel 1e-06`` or ``abs 0.5``."""
        return " | ".join(f"{k} {v:g}" for k, v in self.to_dict().items())


DEFAULT_TOLERANCES: Mapping[str, Tolerance] = {
    "realised_planar": Tolerance(rel=1e-6), "realised_slant": Tolerance(rel=1e-6),
    "miss_distance": Tolerance(abs=0.5), "flight_time": Tolerance(abs=0.05)}


@dataclass(frozen=True)
class VehicleRecord:
    """One vehicle's compared results.

    Attributes
    ----------
    status : str
        ``arrived``, ``missed``, ``timeout`` or ``failed: <why>``.
    values : mapping of str to float or None
        The :data:`QUANTITIES`: exposures (m**-3 for radars of power 1), miss distance (m),
        flight time (s).
    """

    status: str
    values: Mapping[str, float | None]


@dataclass(frozen=True)
class ScenarioRecord:
    """One scenario's vehicles (from a run or from the baseline).

    Attributes
    ----------
    scenario : str or None
        Scenario name (None when the file could not be loaded).
    vehicles : mapping of str to VehicleRecord
        By vehicle name, in scenario order.
    error : str or None
        Why the scenario could not be flown (runs only; a baseline never holds one).
    tolerances : mapping of str to Tolerance
        Per-scenario overrides (baseline only).
    note : str or None
        Free text kept with the baseline entry.
    """

    scenario: str | None
    vehicles: Mapping[str, VehicleRecord]
    error: str | None = None
    tolerances: Mapping[str, Tolerance] = field(default_factory=dict)
    note: str | None = None


@dataclass(frozen=True)
class Baseline:
    """A baseline file's content.

    Attributes
    ----------
    tolerances : mapping of str to Tolerance
        Default tolerance of every quantity of :data:`QUANTITIES`.
    scenarios : mapping of str to ScenarioRecord
        By scenario key (see :func:`scenario_key`).
    note : str or None
        Free text kept at the top of the file.
    """

    tolerances: Mapping[str, Tolerance]
    scenarios: Mapping[str, ScenarioRecord]
    note: str | None = None

    def tolerance(self, key: str, quantity: str) -> Tolerance:
        """The tolerance of ``quantity`` in scenario ``key``: its override, else the default."""
        entry = self.scenarios.get(key)
        if entry is not None and quantity in entry.tolerances:
            return entry.tolerances[quantity]
        return self.tolerances[quantity]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the file."""
        out: dict[str, Any] = {"version": BASELINE_VERSION}
        if self.note is not None:
            out["note"] = self.note
        out["tolerances"] = {q: self.tolerances[q].to_dict() for q in QUANTITIES}
        scenarios: dict[str, Any] = {}
        for key, rec in self.scenarios.items():
            entry: dict[str, Any] = {"scenario": rec.scenario}
            if rec.note is not None:
                entry["note"] = rec.note
            if rec.tolerances:
                entry["tolerances"] = {q: t.to_dict() for q, t in rec.tolerances.items()}
            entry["vehicles"] = {name: {"status": v.status, **{q: v.values[q] for q in QUANTITIES}}
                                 for name, v in rec.vehicles.items()}
            scenarios[key] = entry
        out["scenarios"] = scenarios
        return out


@dataclass(frozen=True)
class Change:
    """One compared item that differs from the baseline.

    Attributes
    ----------
    scenario : str
        Scenario key.
    vehicle : str
    quantity : str
        One of :data:`QUANTITIES`, or ``"status"``.
    old, new : float or str or None
        Baseline and run values (floats in the quantity's unit; strings for the status).
    delta : float or None
        ``new - old`` (None for a status).
    relative : float or None
        ``delta / |old|`` (None for a status or a zero baseline value).
    direction : str
        ``better``/``worse`` (exposure, miss distance), ``longer``/``shorter`` (flight time),
        ``changed`` (status, non-finite values).
    allowed : float or None
        Largest allowed ``|delta|`` (None for a status, which must not change).
    within : bool
        True when the change is within tolerance.
    """

    scenario: str
    vehicle: str
    quantity: str
    old: float | str | None
    new: float | str | None
    delta: float | None
    relative: float | None
    direction: str
    allowed: float | None
    within: bool


@dataclass(frozen=True)
class Comparison:
    """The result of :func:`compare`.

    Attributes
    ----------
    changes : tuple of Change
        Every item that differs at all, within tolerance or not, in baseline order.
    missing_from_baseline : tuple of str
        Scenarios (``key``) and vehicles (``key: vehicle``) of the run that the baseline lacks.
    missing_from_run : tuple of str
        Scenarios and vehicles of the baseline that the run lacks.
    errors : tuple of str
        ``key: error`` of each scenario that could not be flown.
    scenarios, vehicles : int
        How many scenarios and vehicles were compared.
    """

    changes: tuple[Change, ...]
    missing_from_baseline: tuple[str, ...]
    missing_from_run: tuple[str, ...]
    errors: tuple[str, ...]
    scenarios: int
    vehicles: int

    @property
    def regressions(self) -> tuple[Change, ...]:
        """The changes outside tolerance."""
        return tuple(c for c in self.changes if not c.within)

    @property
    def ok(self) -> bool:
        """True when nothing is outside tolerance, missing on either side or failed."""
        return not (self.regressions or self.missing_from_baseline or self.missing_from_run or self.errors)


def scenario_key(file: str | Path, root: str | Path | None = None) -> str:
    """The baseline key of a scenario file: a POSIX path, relative to ``root`` when below it.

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


def _fail(source: str, path: str | None, reason: str) -> RegressError:
    return RegressError(source, path, reason)


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _quantity_value(source: str, where: str, entry: Mapping[str, Any], quantity: str) -> float | None:
    if quantity not in entry:
        raise _fail(source, f"{where}.{quantity}", "missing; every vehicle needs " + ", ".join(QUANTITIES))
    value = entry[quantity]
    if value is not None and not _is_number(value):
        raise _fail(source, f"{where}.{quantity}", f"{value!r} is not a number")
    return None if value is None else float(value)


def records_from_summary(summary: Mapping[str, Any], source: str = "summary",
                         root: str | Path | None = None) -> dict[str, ScenarioRecord]:
    """The compared results of a batch summary (the content of ``summary.json``).

    Parameters
    ----------
    summary : mapping
        :meth:`sim.batch.BatchResult.summary`, or ``summary.json`` parsed.
    source : str
        Label used in error messages (the file).
    root : path, optional
        See :func:`scenario_key`.

    Returns
    -------
    dict of str to ScenarioRecord
        By scenario key, in summary order.

    Raises
    ------
    RegressError
        A summary without the fields a batch writes, or a scenario or vehicle listed twice.
    """
    if not isinstance(summary, Mapping) or not isinstance(summary.get("scenarios"), list):
        raise _fail(source, "scenarios", "missing or not a list; expected a batch's summary.json")
    records: dict[str, ScenarioRecord] = {}
    for i, entry in enumerate(summary["scenarios"]):
        where = f"scenarios[{i}]"
        if not isinstance(entry, Mapping) or not isinstance(entry.get("file"), str):
            raise _fail(source, f"{where}.file", "missing or not a string")
        key = scenario_key(entry["file"], root)
        if key in records:
            raise _fail(source, f"{where}.file", f"{key} is listed twice")
        vehicles_in = entry.get("vehicles", [])
        if not isinstance(vehicles_in, list):
            raise _fail(source, f"{where}.vehicles", "not a list")
        vehicles: dict[str, VehicleRecord] = {}
        for j, v in enumerate(vehicles_in):
            vwhere = f"{where}.vehicles[{j}]"
            if not isinstance(v, Mapping) or not isinstance(v.get("name"), str):
                raise _fail(source, f"{vwhere}.name", "missing or not a string")
            if not isinstance(v.get("status"), str):
                raise _fail(source, f"{vwhere}.status", "missing or not a string")
            if v["name"] in vehicles:
                raise _fail(source, f"{vwhere}.name", f"vehicle {v['name']!r} is listed twice")
            vehicles[v["name"]] = VehicleRecord(v["status"], {q: _quantity_value(source, vwhere, v, q)
                                                              for q in QUANTITIES})
        error = entry.get("error")
        records[key] = ScenarioRecord(scenario=entry.get("scenario"), vehicles=vehicles,
                                      error=None if error is None else str(error))
    return records


def _read_json(path: Path, what: str) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(str(path), None, f"cannot read the {what}: {exc}") from exc
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise _fail(str(path), None, f"not valid JSON ({exc})") from exc


def read_summary(path: str | Path, root: str | Path | None = None) -> dict[str, ScenarioRecord]:
    """The compared results of a batch's ``summary.json`` file (see :func:`records_from_summary`)."""
    path = Path(path)
    try:
        return records_from_summary(_read_json(path, "summary"), str(path), root)
    except FileNotFoundError as exc:
        raise _fail(str(path), None, "no such summary file") from exc


def collect_records(paths: Sequence[str | Path], *, jobs: int | None = None, logs_dir: str | Path = "logs/regress",
                    progress: Any = sys.stderr) -> dict[str, ScenarioRecord]:
    """Results of the scenario files and folders in ``paths`` (flown) and of the ``.json`` summaries (read).

    Parameters
    ----------
    paths : sequence of path
        Scenario files or folders, and batch ``summary.json`` files; empty means ``scenarios/``.
    jobs : int, optional
        Worker processes of the batch (default one per core).
    logs_dir : path
        Folder of the flights' logs and the batch's summaries.
    progress : text stream or None
        Where the batch's progress bar goes.

    Returns
    -------
    dict of str to ScenarioRecord
        By scenario key: the summaries' scenarios in the order given, then the flown ones.

    Raises
    ------
    RegressError
        A bad summary, or a scenario present in two summaries (or in a summary and flown).
    sim.scenario.ScenarioError
        A scenario path that does not exist, or no scenario files found.
    """
    paths = [Path(p) for p in (paths or ["scenarios"])]
    summaries = [p for p in paths if p.suffix.lower() == ".json"]
    scenario_paths = [p for p in paths if p.suffix.lower() != ".json"]
    records: dict[str, ScenarioRecord] = {}
    origin: dict[str, str] = {}

    def add(found: Mapping[str, ScenarioRecord], label: str) -> None:
        for key, rec in found.items():
            if key in records:
                raise _fail(label, None, f"scenario {key} is also in {origin[key]}; give each scenario once")
            records[key], origin[key] = rec, label

    for p in summaries:
        add(read_summary(p), str(p))
    if scenario_paths:
        from ..runs.batch import run_batch  # flies JSBSim; a comparison of summaries never needs it

        result = run_batch(scenario_paths, jobs=jobs, logs_dir=logs_dir, pictures=False, progress=progress)
        add(records_from_summary(result.summary(), str(result.logs_dir / "summary.json")),
            "the flown scenarios " + ", ".join(map(str, scenario_paths)))
    return records


def _parse_tolerance(source: str, where: str, spec: Any) -> Tolerance:
    if not isinstance(spec, Mapping) or not spec:
        raise _fail(source, where, 'expected a table such as {"rel": 1e-6} or {"abs": 0.5} (or both)')
    unknown = sorted(set(spec) - {"abs", "rel"})
    if unknown:
        raise _fail(source, f"{where}.{unknown[0]}", "unknown; allowed: abs, rel")
    for k, v in spec.items():
        if not _is_number(v) or not math.isfinite(v) or v < 0:
            raise _fail(source, f"{where}.{k}", f"{v!r} is not a finite number >= 0")
    return Tolerance(abs=float(spec.get("abs", 0.0)), rel=float(spec.get("rel", 0.0)))


def _parse_tolerances(source: str, where: str, table: Any, *, complete: bool) -> dict[str, Tolerance]:
    if not isinstance(table, Mapping):
        raise _fail(source, where, "not a table of quantity to tolerance")
    unknown = [q for q in table if q not in QUANTITIES]
    if unknown:
        raise _fail(source, f"{where}.{unknown[0]}", "unknown quantity; allowed: " + ", ".join(QUANTITIES))
    if complete:
        missing = [q for q in QUANTITIES if q not in table]
        if missing:
            raise _fail(source, f"{where}.{missing[0]}", "missing; the defaults need every quantity: "
                        + ", ".join(QUANTITIES))
    return {q: _parse_tolerance(source, f"{where}.{q}", table[q]) for q in QUANTITIES if q in table}


def _check_keys(source: str, where: str | None, table: Mapping[str, Any], allowed: Sequence[str]) -> None:
    unknown = [k for k in table if k not in allowed]
    if unknown:
        path = f"{where}.{unknown[0]}" if where else unknown[0]
        raise _fail(source, path, "unknown field; allowed: " + ", ".join(allowed))


def _parse_note(source: str, where: str, value: Any) -> str | None:
    if value is not None and not isinstance(value, str):
        raise _fail(source, where, "not a string")
    return value


def parse_baseline(data: Any, source: str = "baseline") -> Baseline:
    """Validate a parsed baseline file.

    Parameters
    ----------
    data : object
        The file's JSON.
    source : str
        Label used in error messages (the file).

    Returns
    -------
    Baseline

    Raises
    ------
    RegressError
        Naming the file and the field: a wrong version, an unknown field or quantity, a missing
        or malformed tolerance, status or value.
    """
    if not isinstance(data, Mapping):
        raise _fail(source, None, "not a JSON object; expected a baseline written by rosefly regress --update")
    _check_keys(source, None, data, ("version", "note", "tolerances", "scenarios"))
    if data.get("version") != BASELINE_VERSION:
        raise _fail(source, "version", f"{data.get('version')!r}; allowed: {BASELINE_VERSION}")
    for name in ("tolerances", "scenarios"):
        if name not in data:
            raise _fail(source, name, "missing")
    tolerances = _parse_tolerances(source, "tolerances", data["tolerances"], complete=True)
    if not isinstance(data["scenarios"], Mapping):
        raise _fail(source, "scenarios", "not a table of scenario file to entry")
    scenarios: dict[str, ScenarioRecord] = {}
    for key, entry in data["scenarios"].items():
        where = f"scenarios.{key}"
        if not isinstance(entry, Mapping):
            raise _fail(source, where, "not a table")
        _check_keys(source, where, entry, ("scenario", "note", "tolerances", "vehicles"))
        name = entry.get("scenario")
        if name is not None and not isinstance(name, str):
            raise _fail(source, f"{where}.scenario", "not a string")
        overrides = _parse_tolerances(source, f"{where}.tolerances", entry.get("tolerances", {}), complete=False)
        vehicles_in = entry.get("vehicles")
        if not isinstance(vehicles_in, Mapping):
            raise _fail(source, f"{where}.vehicles", "missing or not a table of vehicle name to results")
        vehicles: dict[str, VehicleRecord] = {}
        for vname, v in vehicles_in.items():
            vwhere = f"{where}.vehicles.{vname}"
            if not isinstance(v, Mapping):
                raise _fail(source, vwhere, "not a table")
            _check_keys(source, vwhere, v, ("status",) + QUANTITIES)
            if not isinstance(v.get("status"), str):
                raise _fail(source, f"{vwhere}.status", "missing or not a string")
            vehicles[vname] = VehicleRecord(v["status"], {q: _quantity_value(source, vwhere, v, q)
                                                          for q in QUANTITIES})
        key_norm = scenario_key(key)
        if key_norm in scenarios:
            raise _fail(source, where, f"the same scenario as another entry ({key_norm})")
        scenarios[key_norm] = ScenarioRecord(scenario=name, vehicles=vehicles, tolerances=overrides,
                                             note=_parse_note(source, f"{where}.note", entry.get("note")))
    return Baseline(tolerances=tolerances, scenarios=scenarios,
                    note=_parse_note(source, "note", data.get("note")))


def load_baseline(path: str | Path) -> Baseline:
    """Read and validate a baseline file (see :func:`parse_baseline`).

    Raises
    ------
    RegressError
        A missing, unreadable or malformed file, naming the file and the field.
    """
    path = Path(path)
    try:
        data = _read_json(path, "baseline")
    except FileNotFoundError as exc:
        raise _fail(str(path), None, "no such baseline file; write it with: rosefly regress --update "
                    f"{path} [PATH ...]") from exc
    return parse_baseline(data, str(path))


def baseline_from_records(records: Mapping[str, ScenarioRecord], previous: Baseline | None = None) -> Baseline:
    """A baseline of a run, keeping the previous baseline's tolerances and notes.

    Parameters
    ----------
    records : mapping of str to ScenarioRecord
        The run (see :func:`collect_records`); none may hold an error.
    previous : Baseline, optional
        The baseline being replaced: its default tolerances, and the per-scenario overrides and
        notes of the scenarios still present, are kept.

    Returns
    -------
    Baseline
        With the scenarios sorted by key.

    Raises
    ------
    ValueError
        A scenario that could not be flown (a baseline records flights, not errors).
    """
    failed = [f"{k}: {r.error}" for k, r in records.items() if r.error is not None]
    if failed:
        raise ValueError("cannot record scenarios that could not be flown: " + "; ".join(failed))
    old = previous.scenarios if previous is not None else {}
    scenarios = {key: ScenarioRecord(scenario=rec.scenario, vehicles=dict(rec.vehicles),
                                     tolerances=dict(old[key].tolerances) if key in old else {},
                                     note=old[key].note if key in old else None)
                 for key, rec in sorted(records.items())}
    return Baseline(tolerances=dict(previous.tolerances if previous is not None else DEFAULT_TOLERANCES),
                    scenarios=scenarios, note=previous.note if previous is not None else None)


def write_baseline(path: str | Path, baseline: Baseline) -> Path:
    """Write a baseline file atomically (a reader never sees half a file).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(baseline.to_dict(), indent=2) + "\n", encoding="utf-8")
    os.replace(partial, path)
    return path


def _direction(quantity: str, old: float | None, new: float | None) -> str:
    if old is None or new is None or not (math.isfinite(old) and math.isfinite(new)):
        return "changed"
    lower_better = _LOWER_IS_BETTER[quantity]
    if lower_better is None:
        return "longer" if new > old else "shorter"
    return "better" if (new < old) == lower_better else "worse"


def _same(old: float | None, new: float | None) -> bool:
    if old is None or new is None:
        return old is new
    return old == new or (math.isnan(old) and math.isnan(new))


def compare(baseline: Baseline, records: Mapping[str, ScenarioRecord]) -> Comparison:
    """Compare a run with a baseline.

    Parameters
    ----------
    baseline : Baseline
    records : mapping of str to ScenarioRecord
        The run, by scenario key.

    Returns
    -------
    Comparison
        Every quantity that differs (with its tolerance verdict), every changed status (always a
        regression), the scenarios and vehicles on one side only, and the scenarios that failed.
    """
    changes: list[Change] = []
    missing_base: list[str] = []
    missing_run: list[str] = []
    errors = [f"{k}: {r.error}" for k, r in records.items() if r.error is not None]
    n_scenarios = n_vehicles = 0
    for key, base in baseline.scenarios.items():
        run = records.get(key)
        if run is None:
            missing_run.append(key)
            continue
        if run.error is not None:
            continue  # reported in errors; its vehicles are unknown, not missing
        n_scenarios += 1
        for vname, old in base.vehicles.items():
            new = run.vehicles.get(vname)
            if new is None:
                missing_run.append(f"{key}: {vname}")
                continue
            n_vehicles += 1
            if new.status != old.status:
                changes.append(Change(key, vname, "status", old.status, new.status, None, None, "changed",
                                      None, False))
            for q in QUANTITIES:
                a, b = old.values[q], new.values[q]
                if _same(a, b):
                    continue
                tol = baseline.tolerance(key, q)
                finite = a is not None and b is not None and math.isfinite(a) and math.isfinite(b)
                delta = b - a if finite else None
                relative = delta / abs(a) if finite and a != 0.0 else None
                changes.append(Change(key, vname, q, a, b, delta, relative, _direction(q, a, b),
                                      tol.allowed(a) if a is not None and math.isfinite(a) else None,
                                      tol.within(a, b)))
        missing_base.extend(f"{key}: {v}" for v in run.vehicles if v not in base.vehicles)
    missing_base[:0] = [k for k, r in records.items() if k not in baseline.scenarios and r.error is None]
    return Comparison(tuple(changes), tuple(missing_base), tuple(missing_run), tuple(errors), n_scenarios,
                      n_vehicles)


_CHANGE_COLUMNS = (Column("scenario", "scenario"), Column("vehicle", "vehicle"), Column("quantity", "quantity"),
                   Column("baseline", "old", ".10g"), Column("run", "new", ".10g"), Column("change", "delta", ".3g"),
                   Column("relative", "relative", ".3g"), Column("direction", "direction"),
                   Column("allowed", "allowed", ".3g"), Column("verdict", "verdict"))


def _changes_table(changes: Sequence[Change]) -> str:
    rows = [{"scenario": c.scenario, "vehicle": c.vehicle, "quantity": c.quantity, "old": c.old, "new": c.new,
             "delta": c.delta, "relative": c.relative, "direction": c.direction, "allowed": c.allowed,
             "verdict": "ok" if c.within else "REGRESSION"} for c in changes]
    return format_table(rows, _CHANGE_COLUMNS)


def format_comparison(comparison: Comparison, baseline_path: str | Path = "the baseline") -> str:
    """The printed report of :func:`compare`: a table of what moved, then what is missing or failed.

    Parameters
    ----------
    comparison : Comparison
    baseline_path : path
        Named in the summary line and in the ``--update`` hint.

    Returns
    -------
    str
        Lines without a trailing newline; the last says ``no change``, ``within tolerance`` or
        how many regressions there are.
    """
    lines: list[str] = [_changes_table(comparison.changes)] if comparison.changes else []
    hint = f"(run: rosefly regress --update {baseline_path} [PATH ...] if this is intended)"
    for item in comparison.missing_from_baseline:
        lines.append(f"NOT IN BASELINE {item} {hint}")
    for item in comparison.missing_from_run:
        lines.append(f"NOT IN RUN {item} {hint}")
    for item in comparison.errors:
        lines.append(f"FAILED {item}")
    counted = f"{comparison.scenarios} scenarios, {comparison.vehicles} vehicles against {baseline_path}"
    if comparison.ok and not comparison.changes:
        lines.append(f"no change: {counted}")
    elif comparison.ok:
        lines.append(f"within tolerance: {len(comparison.changes)} values moved, none beyond tolerance; {counted}")
    else:
        problems = (len(comparison.regressions) + len(comparison.missing_from_baseline)
                    + len(comparison.missing_from_run) + len(comparison.errors))
        lines.append(f"REGRESSION: {problems} problems ({len(comparison.regressions)} values beyond tolerance, "
                     f"{len(comparison.missing_from_baseline) + len(comparison.missing_from_run)} missing, "
                     f"{len(comparison.errors)} failed scenarios); {counted}")
    return "\n".join(lines)


def regress_command(baseline: Path, paths: list[Path], *, update: bool, jobs: int | None, logs_dir: Path) -> int:
    """``rosefly regress [--update] BASELINE [PATH ...]``: compare with, or write, a baseline.

    Parameters
    ----------
    baseline : Path
        The baseline file.
    paths : list of Path
        Scenario files or folders to fly, and batch ``summary.json`` files to read; empty means
        ``scenarios/``.
    update : bool
        Write the baseline from this run instead of comparing (keeping the existing file's
        tolerances, per-scenario overrides and notes); what moved is printed first.
    jobs : int or None
        Worker processes of the batch (default one per core).
    logs_dir : Path
        Folder of the flights' logs and the batch's summaries.

    Returns
    -------
    int
        0 when the run matches the baseline within tolerance (or the baseline was written); 1 on
        a regression (or, with ``update``, when a scenario could not be flown and nothing was
        written); 2 for a malformed baseline or summary file (printed to stderr).
    """
    try:
        # Read the baseline before flying: a malformed one stops the run and is never overwritten.
        previous = load_baseline(baseline) if (baseline.exists() or not update) else None
        records = collect_records(paths, jobs=jobs, logs_dir=logs_dir)
    except RegressError as exc:
        print(f"rosefly: error: {exc}", file=sys.stderr)
        return 2
    if previous is not None and not update:
        comparison = compare(previous, records)
        print(format_comparison(comparison, baseline))
        return 0 if comparison.ok else 1
    return _update(baseline, previous, records)


def _update(path: Path, previous: Baseline | None, records: Mapping[str, ScenarioRecord]) -> int:
    failed = [f"{k}: {r.error}" for k, r in records.items() if r.error is not None]
    if failed:
        for item in failed:
            print(f"FAILED {item}")
        print(f"not writing {path}: {len(failed)} scenarios could not be flown; fix them or leave them out")
        return 1
    if previous is not None:
        comparison = compare(previous, records)
        if comparison.changes:
            print(_changes_table(comparison.changes))
        for item in comparison.missing_from_baseline:
            print(f"added to baseline: {item}")
        for item in comparison.missing_from_run:
            overrides = item in previous.scenarios and previous.scenarios[item].tolerances
            print(f"removed from baseline: {item}" + (" (with its tolerance overrides)" if overrides else ""))
    written = write_baseline(path, baseline_from_records(records, previous))
    n_vehicles = sum(len(r.vehicles) for r in records.values())
    print(f"wrote {written}: {len(records)} scenarios, {n_vehicles} vehicles")
    return 0
