"""Regression on realised exposure: a batch's vehicles compared with a baseline file.

For every vehicle of every scenario the baseline records its status and four realised
quantities: planar and slant exposure, miss distance and flight time. A run (scenario files
flown by :func:`rosefly.sim.runs.collect.collect_records`, or a batch's ``summary.json``, read as the
:class:`rosefly.sim.logs.summary.ScenarioRecord` of each scenario) is compared with it: a
quantity that moved by more than its tolerance, a changed status, a scenario that could not be
flown, or a scenario or vehicle present on one side only is a regression.

The baseline file (its format, tolerances and scenario keys) is :mod:`rosefly.sim.reports.baseline`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..logs.summary import RunSummary, ScenarioRecord, VehicleRecord, read_summary, scenario_key
from .baseline import (BASELINE_VERSION, COMPARED, DEFAULT_TOLERANCES, QUANTITIES, SENSED_QUANTITIES, Baseline,
                       BaselineEntry, RegressError, Tolerance, baseline_from_records, load_baseline, parse_baseline,
                       write_baseline)
from .tables import Column, format_table

__all__ = ["QUANTITIES", "DEFAULT_TOLERANCES", "BASELINE_VERSION", "RegressError", "Tolerance",
           "BaselineEntry", "Baseline", "Change", "Comparison", "scenario_key",
           "records_from_summary", "read_records", "load_baseline", "parse_baseline",
           "baseline_from_records", "write_baseline", "compare", "format_comparison", "BaselineUpdate",
           "update_baseline", "format_update"]

_LOWER_IS_BETTER = {"realised_planar": True, "realised_slant": True, "miss_distance": True, "flight_time": None,
                    "detection_probability": True, "signature_exposure": True}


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
        ``better``/``worse`` (exposure, miss distance, detection), ``longer``/``shorter`` (flight time),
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


def _fail(source: str, path: str | None, reason: str) -> RegressError:
    return RegressError(source, path, reason)


def records_from_summary(summary: RunSummary, source: str = "summary",
                         root: str | Path | None = None) -> dict[str, ScenarioRecord]:
    """A run's scenarios by scenario key (see :func:`scenario_key`), in summary order.

    Parameters
    ----------
    summary : RunSummary
        A batch's summary, or ``summary.json`` read back.
    source : str
        Label used in error messages (the file).
    root : path, optional
        See :func:`scenario_key`.

    Raises
    ------
    RegressError
        A scenario listed twice.
    """
    records: dict[str, ScenarioRecord] = {}
    for i, entry in enumerate(summary.scenarios):
        key = scenario_key(entry.file, root)
        if key in records:
            raise _fail(source, f"scenarios[{i}].file", f"{key} is listed twice")
        records[key] = entry
    return records


def read_records(path: str | Path, root: str | Path | None = None) -> dict[str, ScenarioRecord]:
    """A batch's ``summary.json`` file by scenario key (see :func:`records_from_summary`).

    Raises
    ------
    SummaryError
        A missing, unreadable or malformed summary.
    RegressError
        A scenario listed twice.
    """
    return records_from_summary(read_summary(path), str(path), root)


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


def _vehicle_changes(baseline: Baseline, key: str, vehicle: str, old: VehicleRecord,
                     new: VehicleRecord) -> list[Change]:
    """What differs between a vehicle's baseline and its run: its status, then each of :data:`QUANTITIES` and
    the sensed quantities the baseline records."""
    changes = []
    if new.status != old.status:
        changes.append(Change(key, vehicle, "status", old.status, new.status, None, None, "changed", None, False))
    for q in COMPARED:
        if q in SENSED_QUANTITIES and q not in old.extra:  # not recorded (regress --update records it)
            continue
        a, b = old.value(q), new.value(q)
        if _same(a, b):
            continue
        tol = baseline.tolerance(key, q)
        finite = a is not None and b is not None and math.isfinite(a) and math.isfinite(b)
        delta = b - a if finite else None
        relative = delta / abs(a) if finite and a != 0.0 else None
        changes.append(Change(key, vehicle, q, a, b, delta, relative, _direction(q, a, b),
                              tol.allowed(a) if a is not None and math.isfinite(a) else None, tol.within(a, b)))
    return changes


def compare(baseline: Baseline, records: Mapping[str, ScenarioRecord]) -> Comparison:
    """Compare a run with a baseline.

    Parameters
    ----------
    baseline : Baseline
    records : mapping of str to ScenarioRecord
        The run, by scenario key (see :func:`collect_records`).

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
        flown = run.vehicle_map()
        for vname, old in base.vehicles.items():
            new = flown.get(vname)
            if new is None:
                missing_run.append(f"{key}: {vname}")
                continue
            n_vehicles += 1
            changes += _vehicle_changes(baseline, key, vname, old, new)
        missing_base.extend(f"{key}: {v}" for v in flown if v not in base.vehicles)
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


@dataclass(frozen=True)
class BaselineUpdate:
    """What :func:`update_baseline` did.

    Attributes
    ----------
    path : pathlib.Path
        The baseline file.
    written : bool
        False when a scenario could not be flown (nothing is written then).
    failed : tuple of str
        ``key: error`` of each scenario that could not be flown.
    comparison : Comparison or None
        The run against the baseline it replaces (None without one, or when nothing was written).
    replaced : Baseline or None
        The baseline it replaces.
    scenarios, vehicles : int
        How many the run holds.
    """

    path: Path
    written: bool
    failed: tuple[str, ...]
    comparison: Comparison | None
    replaced: Baseline | None
    scenarios: int
    vehicles: int


def update_baseline(path: str | Path, previous: Baseline | None,
                    records: Mapping[str, ScenarioRecord]) -> BaselineUpdate:
    """Write the baseline of a run (``rosefly regress --update``), unless a scenario could not be flown.

    Parameters
    ----------
    path : path
        The baseline file.
    previous : Baseline or None
        The baseline it replaces: its tolerances, per-scenario overrides and notes are kept.
    records : mapping of str to ScenarioRecord
        The run (see :func:`collect_records`).

    Returns
    -------
    BaselineUpdate
    """
    path = Path(path)
    failed = tuple(f"{k}: {r.error}" for k, r in records.items() if r.error is not None)
    n_vehicles = sum(len(r.vehicles) for r in records.values())
    if failed:
        return BaselineUpdate(path, False, failed, None, previous, len(records), n_vehicles)
    comparison = compare(previous, records) if previous is not None else None
    write_baseline(path, baseline_from_records(records, previous))
    return BaselineUpdate(path, True, (), comparison, previous, len(records), n_vehicles)


def format_update(update: BaselineUpdate) -> str:
    """The printed report of :func:`update_baseline`: what moved, was added or removed, and what was written.

    Returns
    -------
    str
        Lines without a trailing newline.
    """
    if not update.written:
        return "\n".join([f"FAILED {item}" for item in update.failed]
                         + [f"not writing {update.path}: {len(update.failed)} scenarios could not be flown; "
                            "fix them or leave them out"])
    lines = []
    if update.comparison is not None:
        if update.comparison.changes:
            lines.append(_changes_table(update.comparison.changes))
        lines += [f"added to baseline: {item}" for item in update.comparison.missing_from_baseline]
        for item in update.comparison.missing_from_run:
            overrides = item in update.replaced.scenarios and update.replaced.scenarios[item].tolerances
            lines.append(f"removed from baseline: {item}" + (" (with its tolerance overrides)" if overrides else ""))
    lines.append(f"wrote {update.path}: {update.scenarios} scenarios, {update.vehicles} vehicles")
    return "\n".join(lines)
