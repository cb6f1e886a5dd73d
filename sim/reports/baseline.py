"""The regression baseline file: declared once as typed structs, read with clear errors, written back.

For every vehicle of every scenario the baseline records its status and the realised quantities
of :data:`QUANTITIES` (planar and slant exposure, miss distance, flight time), with the
tolerances a run may move them by; :mod:`rosefly.sim.reports.regress` compares a run with it. The file is
JSON, declared below as :class:`BaselineFile` (``scenarios/baseline.schema.json`` is exported from
it by :mod:`rosefly.sim.export_schemas`)::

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

Scenarios are keyed by their file (:func:`rosefly.sim.logs.summary.scenario_key`: a POSIX path relative
to the working directory, the repository root, when it lies below it). A tolerance allows
``max(abs, rel * |baseline value|)`` (units of the quantity: m**-3 for the exposure of radars of
power 1, m, s); a scenario's own ``tolerances`` replace the defaults of the quantities they name.
Flights are deterministic to the last bit on one machine; the default tolerances leave a margin
for other CPUs and libm versions. A malformed file raises :class:`RegressError` naming the file,
the field (``scenarios.<key>.vehicles.<name>.status``) and what is allowed.
"""

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import msgspec

from rosefly.aircraft.errors import PicklableError

from ..file_schema import FieldError, FileStruct, decode, number, part, text
from ..logs.summary import ScenarioRecord, VehicleRecord, atomic_write_text, scenario_key

# No `from __future__ import annotations` here: the file format's annotations are evaluated when
# its classes are made, so that a field's metadata can use the names of this module.

__all__ = ["QUANTITIES", "QUANTITY_UNITS", "SENSED_QUANTITIES", "SENSED_UNITS", "COMPARED", "DEFAULT_TOLERANCES", "BASELINE_VERSION", "RegressError", "Tolerance",
           "BaselineEntry", "Baseline", "BaselineFile", "parse_baseline", "load_baseline", "baseline_from_records",
           "write_baseline", "CampaignEntry", "CAMPAIGN_METRICS", "CAMPAIGN_PERCENTILES", "CAMPAIGN_TOLERANCES"]

QUANTITY_UNITS = {"realised_planar": "m**-3 for radars of power 1", "realised_slant": "m**-3 for radars of power 1",
                  "miss_distance": "m", "flight_time": "s"}
"""The compared quantities (fields of :class:`rosefly.sim.logs.summary.VehicleRecord`) and their units, in table order."""

QUANTITIES = tuple(QUANTITY_UNITS)
"""The compared quantities every vehicle has, in table order."""

SENSED_UNITS = {"detection_probability": "probability that some scan of some radar detected the vehicle",
                "signature_exposure": "m**-1 for radars of power 1 (RCS in m**2 times m**-3)"}
"""The quantities of the detection meter (:mod:`rosefly.sim.meters.detection`), in table order: recorded
for a vehicle whose flight reported them (a scenario with a signature or a detector), compared when the
baseline has them."""
SENSED_QUANTITIES = tuple(SENSED_UNITS)
COMPARED = QUANTITIES + SENSED_QUANTITIES
"""Every quantity a baseline may record, in table order."""
_UNITS = {**QUANTITY_UNITS, **SENSED_UNITS}

BASELINE_VERSION = 1
"""The version this module reads and writes (``Literal[1]`` in :class:`BaselineFile`)."""


class RegressError(PicklableError, ValueError):
    """A baseline (or another file of the regression) that cannot be used as written.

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


# --- the file format, declared once ---------------------------------------------------------------

class ToleranceTable(FileStruct, kw_only=True):
    """How far a quantity may move: max(abs, rel * |baseline value|); give abs, rel or both."""

    abs: Annotated[float, number("", "Absolute allowance in the quantity's unit (m**-3, m or s)",
                                 ge=0.0)] | msgspec.UnsetType = msgspec.UNSET
    rel: Annotated[float, number("", "Allowance relative to the baseline value (dimensionless)",
                                 ge=0.0)] | msgspec.UnsetType = msgspec.UNSET


def _tolerance_part(quantity: str) -> Any:
    return Annotated[ToleranceTable, part('a tolerance such as {"rel": 1e-6} or {"abs": 0.5} (or both)',
                                          f"Tolerance of {quantity} ({_UNITS[quantity]})")]


# The quantities are fields of these tables, made from QUANTITIES so that each is named once.
DefaultTolerances = msgspec.defstruct(
    "DefaultTolerances", [(q, _tolerance_part(q)) for q in QUANTITIES]
    + [(q, _tolerance_part(q) | msgspec.UnsetType, msgspec.UNSET) for q in SENSED_QUANTITIES],
    bases=(FileStruct,), module=__name__, omit_defaults=True)
DefaultTolerances.__doc__ = "The default tolerance of every compared quantity."
ToleranceOverrides = msgspec.defstruct(
    "ToleranceOverrides", [(q, _tolerance_part(q) | msgspec.UnsetType, msgspec.UNSET) for q in COMPARED],
    bases=(FileStruct,), module=__name__)
ToleranceOverrides.__doc__ = "A scenario's own tolerances, replacing the defaults of the quantities named."
VehicleResults = msgspec.defstruct(
    "VehicleResults",
    [("status", Annotated[str, text("a status such as 'arrived'", "arrived, missed, timeout or 'failed: <why>'")])]
    + [(q, Annotated[float | None, part("a number or null", f"Realised {q} ({QUANTITY_UNITS[q]}); null when not "
                                        "measured")]) for q in QUANTITIES]
    + [(q, Annotated[float | None, part("a number or null", f"Realised {q} ({SENSED_UNITS[q]}); absent when the "
                                        "flight did not report it")] | msgspec.UnsetType, msgspec.UNSET)
       for q in SENSED_QUANTITIES],
    bases=(FileStruct,), module=__name__, omit_defaults=True)
VehicleResults.__doc__ = "A vehicle's status and realised quantities."


class ScenarioEntry(FileStruct, kw_only=True, omit_defaults=True):
    """The recorded vehicles of one scenario file."""

    scenario: Annotated[str | None, part("a scenario name", "The scenario's name")] = None
    note: Annotated[str | None, part("a string", "Free text kept with the entry, e.g. why the override")] = None
    tolerances: Annotated[ToleranceOverrides, part("the scenario's tolerance overrides", "Per-scenario tolerances "
                                                   "replacing the defaults")] | msgspec.UnsetType = msgspec.UNSET
    vehicles: Annotated[dict[str, VehicleResults], part("vehicle name to results", "Results by vehicle name")]


# A campaign's entry (rosefly campaign --baseline; sim.reports.campaign_regress): the percentiles of its
# metrics over (seed, runs), each metric with a tolerance.
CAMPAIGN_METRICS = {"ratio": "dimensionless", "miss_distance": "m", "flight_time": "s"}
"""The campaign metrics a baseline records, and their units."""
CAMPAIGN_PERCENTILES = ("P5", "P50", "P95", "P99")
"""The percentiles a baseline records per campaign metric."""
Percentiles = msgspec.defstruct(
    "Percentiles", [(p, Annotated[float | None, part("a number or null", f"The {p} over the runs")])
                    for p in CAMPAIGN_PERCENTILES], bases=(FileStruct,), module=__name__)
Percentiles.__doc__ = "A metric's percentiles over a campaign's runs (type-7 interpolation)."
CampaignMetrics = msgspec.defstruct(
    "CampaignMetrics", [(m, Annotated[Percentiles, part("the metric's percentiles", f"{m} ({u})")])
                        for m, u in CAMPAIGN_METRICS.items()], bases=(FileStruct,), module=__name__)
CampaignMetrics.__doc__ = "Each campaign metric's percentiles."
CampaignTolerancesTable = msgspec.defstruct(
    "CampaignTolerancesTable", [(m, Annotated[ToleranceTable, part('a tolerance such as {"rel": 1e-6}',
                                                                   f"Tolerance of every percentile of {m} ({u})")])
                                for m, u in CAMPAIGN_METRICS.items()], bases=(FileStruct,), module=__name__)
CampaignTolerancesTable.__doc__ = "How far each campaign metric's percentiles may move."


class CampaignEntry(FileStruct, kw_only=True, omit_defaults=True):
    """A campaign's recorded percentiles."""

    scenario: Annotated[str | None, part("a scenario name", "The campaign scenario's name")] = None
    note: Annotated[str | None, part("a string", "Free text kept with the entry")] = None
    runs: Annotated[int, number("runs", "Runs of the recorded campaign", ge=1)]
    seed: Annotated[int, number("", "Master seed of the recorded campaign", ge=0)]
    tolerances: Annotated[CampaignTolerancesTable, part("the metrics' tolerances", "Tolerance per metric")]
    metrics: Annotated[CampaignMetrics, part("the metrics' percentiles", "Percentiles per metric")]


class BaselineFile(FileStruct, kw_only=True, omit_defaults=True):
    """A rosefly regression baseline (written by rosefly regress --update)."""

    version: Annotated[Literal[1], part("the baseline format version", "Format version")]
    note: Annotated[str | None, part("a string", "Free text kept at the top of the file")] = None
    tolerances: Annotated[DefaultTolerances, part("the default tolerances", "Default tolerance of every quantity")]
    scenarios: Annotated[dict[str, ScenarioEntry], part("scenario file to entry", "Entries by scenario file "
                                                        "(POSIX path)")]
    campaigns: Annotated[dict[str, CampaignEntry], part("campaign file to entry", "Campaign entries by scenario "
                                                        "file (POSIX path); rosefly campaign --baseline")] = {}


# --- the baseline in memory -----------------------------------------------------------------------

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


CAMPAIGN_TOLERANCES: Mapping[str, Tolerance] = {"ratio": Tolerance(rel=1e-6), "miss_distance": Tolerance(abs=0.5),
                                                "flight_time": Tolerance(abs=0.05)}
"""Default tolerances of a new campaign entry's metrics (campaigns are deterministic like flights)."""

DEFAULT_TOLERANCES: Mapping[str, Tolerance] = {
    "realised_planar": Tolerance(rel=1e-6), "realised_slant": Tolerance(rel=1e-6),
    "miss_distance": Tolerance(abs=0.5), "flight_time": Tolerance(abs=0.05),
    # smooth functions of the track, like the exposures: the same margin for other CPUs
    "detection_probability": Tolerance(rel=1e-6), "signature_exposure": Tolerance(rel=1e-6)}


@dataclass(frozen=True)
class BaselineEntry:
    """One scenario of the baseline.

    Attributes
    ----------
    scenario : str or None
        Scenario name.
    vehicles : mapping of str to VehicleRecord
        By vehicle name, in file order; each holds ``name``, ``status`` and the
        :data:`QUANTITIES` (None where the file has null), its other fields None.
    tolerances : mapping of str to Tolerance
        Per-scenario overrides, by quantity.
    note : str or None
        Free text kept with the entry.
    """

    scenario: str | None
    vehicles: Mapping[str, VehicleRecord]
    tolerances: Mapping[str, Tolerance] = field(default_factory=dict)
    note: str | None = None


@dataclass(frozen=True)
class Baseline:
    """A baseline file's content.

    Attributes
    ----------
    tolerances : mapping of str to Tolerance
        Default tolerance of every quantity of :data:`QUANTITIES`.
    scenarios : mapping of str to BaselineEntry
        By scenario key (see :func:`rosefly.sim.logs.summary.scenario_key`).
    note : str or None
        Free text kept at the top of the file.
    """

    tolerances: Mapping[str, Tolerance]
    scenarios: Mapping[str, BaselineEntry]
    note: str | None = None
    campaigns: Mapping[str, Any] = field(default_factory=dict)
    """Campaign entries by scenario key, as decoded :class:`CampaignEntry` values."""

    def tolerance(self, key: str, quantity: str) -> Tolerance:
        """The tolerance of ``quantity`` in scenario ``key``: its override, else the default."""
        entry = self.scenarios.get(key)
        if entry is not None and quantity in entry.tolerances:
            return entry.tolerances[quantity]
        return self.tolerances[quantity]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the file (what :func:`write_baseline` writes)."""
        file = BaselineFile(version=BASELINE_VERSION, note=self.note,
                            tolerances=DefaultTolerances(**_tolerance_tables(self.tolerances)),
                            scenarios={key: _entry_table(entry) for key, entry in self.scenarios.items()},
                            campaigns=dict(sorted(self.campaigns.items())))
        return msgspec.to_builtins(file)


def _tolerance_tables(tolerances: Mapping[str, Tolerance]) -> dict[str, ToleranceTable]:
    return {q: ToleranceTable(**tolerances[q].to_dict()) for q in COMPARED if q in tolerances}


def _sensed(record: VehicleRecord) -> dict[str, float | None]:
    """The sensed quantities a vehicle's record holds (none for a flight without a detection meter)."""
    return {q: record.extra[q] for q in SENSED_QUANTITIES if q in record.extra}


def _entry_table(entry: BaselineEntry) -> ScenarioEntry:
    vehicles = {name: VehicleResults(status=v.status, **{q: v.value(q) for q in QUANTITIES}, **_sensed(v))
                for name, v in entry.vehicles.items()}
    overrides = ToleranceOverrides(**_tolerance_tables(entry.tolerances)) if entry.tolerances else msgspec.UNSET
    return ScenarioEntry(scenario=entry.scenario, note=entry.note, tolerances=overrides, vehicles=vehicles)


# --- reading --------------------------------------------------------------------------------------

def _tolerances(source: str, where: str, table: Any) -> dict[str, Tolerance]:
    """The tolerances given in a decoded tolerance table (none if absent); each must give abs, rel or both."""
    out = {}
    for q in COMPARED:
        t = getattr(table, q, msgspec.UNSET)
        if isinstance(t, msgspec.UnsetType):
            continue
        if isinstance(t.abs, msgspec.UnsetType) and isinstance(t.rel, msgspec.UnsetType):
            raise RegressError(source, f"{where}.{q}", 'expected a table such as {"rel": 1e-6} or {"abs": 0.5} '
                               "(or both), got an empty table")
        out[q] = Tolerance(abs=_given(t.abs), rel=_given(t.rel))
    return out


def _given(value: float | msgspec.UnsetType) -> float:
    """An allowance as given, 0 where the file leaves it out."""
    return 0.0 if isinstance(value, msgspec.UnsetType) else value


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
        or malformed tolerance, status or value, two keys for the same scenario file.
    """
    if not isinstance(data, dict):
        raise RegressError(source, None, "not a JSON object; expected a baseline written by rosefly regress --update")
    try:
        file = decode(data, BaselineFile)
    except FieldError as exc:
        raise RegressError(source, exc.field, exc.reason) from None
    scenarios: dict[str, BaselineEntry] = {}
    for key, entry in file.scenarios.items():
        where = f"scenarios.{key}"
        vehicles = {name: VehicleRecord(name=name, status=v.status, **{q: getattr(v, q) for q in QUANTITIES},
                                        extra={q: getattr(v, q) for q in SENSED_QUANTITIES
                                               if not isinstance(getattr(v, q), msgspec.UnsetType)})
                    for name, v in entry.vehicles.items()}
        key_norm = scenario_key(key)
        if key_norm in scenarios:
            raise RegressError(source, where, f"the same scenario as another entry ({key_norm}); allowed: each "
                               "scenario file once")
        scenarios[key_norm] = BaselineEntry(scenario=entry.scenario, vehicles=vehicles, note=entry.note,
                                            tolerances=_tolerances(source, f"{where}.tolerances", entry.tolerances))
    campaigns = {}
    for key, entry in file.campaigns.items():
        for metric in CAMPAIGN_METRICS:
            t = getattr(entry.tolerances, metric)
            if isinstance(t.abs, msgspec.UnsetType) and isinstance(t.rel, msgspec.UnsetType):
                raise RegressError(source, f"campaigns.{key}.tolerances.{metric}", 'expected a table such as '
                                   '{"rel": 1e-6} or {"abs": 0.5} (or both), got an empty table')
        campaigns[scenario_key(key)] = entry
    defaults = {**DEFAULT_TOLERANCES, **_tolerances(source, "tolerances", file.tolerances)}
    return Baseline(tolerances=defaults, scenarios=scenarios,
                    note=file.note, campaigns=campaigns)


def load_baseline(path: str | Path) -> Baseline:
    """Read and validate a baseline file (see :func:`parse_baseline`).

    Raises
    ------
    RegressError
        A missing, unreadable or malformed file, naming the file and the field.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RegressError(str(path), None, "no such baseline file; write it with: rosefly regress --update "
                           f"{path} [PATH ...]") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RegressError(str(path), None, f"cannot read the baseline: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise RegressError(str(path), None, f"not valid JSON ({exc})") from exc
    except RecursionError:  # json parses nested arrays and objects recursively
        raise RegressError(str(path), None, "JSON nested too deeply (arrays or objects within one another); a "
                           "baseline nests four levels") from None
    return parse_baseline(data, str(path))


# --- writing --------------------------------------------------------------------------------------

def baseline_from_records(records: Mapping[str, ScenarioRecord], previous: Baseline | None = None) -> Baseline:
    """A baseline of a run, keeping the previous baseline's tolerances and notes.

    Parameters
    ----------
    records : mapping of str to sim.logs.summary.ScenarioRecord
        The run, by scenario key (see :func:`rosefly.sim.logs.summary.scenario_key`); none may hold an error.
    previous : Baseline, optional
        The baseline being replaced: its default tolerances, and the per-scenario overrides and
        notes of the scenarios still present, are kept.

    Returns
    -------
    Baseline
        With the scenarios sorted by key, each vehicle's status and :data:`QUANTITIES`.

    Raises
    ------
    ValueError
        A scenario that could not be flown (a baseline records flights, not errors).
    """
    failed = [f"{k}: {r.error}" for k, r in records.items() if r.error is not None]
    if failed:
        raise ValueError("cannot record scenarios that could not be flown: " + "; ".join(failed))
    old = previous.scenarios if previous is not None else {}
    scenarios = {}
    for key, rec in sorted(records.items()):
        vehicles = {v.name: VehicleRecord(name=v.name, status=v.status, **{q: v.value(q) for q in QUANTITIES},
                                          extra=_sensed(v)) for v in rec.vehicles}
        kept = old.get(key)
        scenarios[key] = BaselineEntry(scenario=rec.scenario, vehicles=vehicles,
                                       tolerances=dict(kept.tolerances) if kept else {},
                                       note=kept.note if kept else None)
    return Baseline(tolerances=dict(previous.tolerances if previous is not None else DEFAULT_TOLERANCES),
                    scenarios=scenarios, note=previous.note if previous is not None else None,
                    campaigns=dict(previous.campaigns) if previous is not None else {})


def write_baseline(path: str | Path, baseline: Baseline) -> Path:
    """Write a baseline file atomically (a reader never sees half a file).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    return atomic_write_text(path, json.dumps(baseline.to_dict(), indent=2) + "\n")  # creates the folder
