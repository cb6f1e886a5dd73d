"""Regression of campaigns: a campaign's percentiles against its entry in the baseline file.

A baseline (:mod:`rosefly.sim.reports.baseline`) may hold, under ``campaigns``, an entry per campaign
file: the runs and master seed it was flown with, P5/P50/P95/P99 of each metric
(:data:`~rosefly.sim.reports.baseline.CAMPAIGN_METRICS`) and a tolerance per metric. Runs are
deterministic functions of (seed, index), so the same campaign on the same machine gives the same
percentiles; the default tolerances (:data:`~rosefly.sim.reports.baseline.CAMPAIGN_TOLERANCES`)
leave the margin of the scenario baselines for other CPUs and libm versions.
``rosefly campaign FILE --baseline B.json`` compares (exit 1 when a percentile moved beyond its
tolerance), ``--update-baseline`` writes the entry (keeping its tolerances and note).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from ..logs.summary import scenario_key
from .baseline import (CAMPAIGN_METRICS, CAMPAIGN_PERCENTILES, CAMPAIGN_TOLERANCES, Baseline, CampaignEntry,
                       RegressError, Tolerance, load_baseline, write_baseline)
from .tables import Column, format_table

__all__ = ["PercentileChange", "campaign_entry", "compare_campaign", "update_campaign_baseline",
           "format_campaign_changes"]


@dataclass(frozen=True)
class PercentileChange:
    """One recorded percentile against the campaign's.

    Attributes
    ----------
    metric, percentile : str
        E.g. ``"ratio"``, ``"P95"``.
    old, new : float or None
    allowed : float
        The tolerance's allowance at ``old``.
    within : bool
    """

    metric: str
    percentile: str
    old: float | None
    new: float | None
    allowed: float
    within: bool


def _tolerance(entry: CampaignEntry, metric: str) -> Tolerance:
    t = getattr(entry.tolerances, metric)
    abs_ = 0.0 if isinstance(t.abs, msgspec.UnsetType) else t.abs
    rel = 0.0 if isinstance(t.rel, msgspec.UnsetType) else t.rel
    return Tolerance(abs=abs_, rel=rel)


def _percentiles(statistics: Mapping[str, Any], metric: str) -> dict[str, float | None]:
    return dict(statistics["metrics"][metric]["percentiles"])


def campaign_entry(statistics: Mapping[str, Any], scenario: str, runs: int, seed: int,
                   previous: CampaignEntry | None = None) -> CampaignEntry:
    """The baseline entry of a campaign's ``statistics`` (statistics.json), keeping ``previous``'s
    tolerances and note."""
    from .baseline import CampaignMetrics, CampaignTolerancesTable, Percentiles, ToleranceTable

    metrics = CampaignMetrics(**{m: Percentiles(**{p: _percentiles(statistics, m)[p] for p in CAMPAIGN_PERCENTILES})
                                 for m in CAMPAIGN_METRICS})
    if previous is not None:
        tolerances, note = previous.tolerances, previous.note
    else:
        tolerances = CampaignTolerancesTable(**{m: ToleranceTable(**CAMPAIGN_TOLERANCES[m].to_dict())
                                                for m in CAMPAIGN_METRICS})
        note = None
    return CampaignEntry(scenario=scenario, note=note, runs=runs, seed=seed, tolerances=tolerances, metrics=metrics)


def compare_campaign(baseline: Baseline, key: str, statistics: Mapping[str, Any], runs: int, seed: int,
                     source: str = "the baseline") -> list[PercentileChange]:
    """Every recorded percentile of campaign ``key`` against ``statistics``.

    Raises
    ------
    RegressError
        No entry for ``key``, or one recorded with other runs or another seed (not the same campaign).
    """
    entry = baseline.campaigns.get(scenario_key(key))
    if entry is None:
        raise RegressError(source, f"campaigns.{scenario_key(key)}", "no entry for this campaign; write it with "
                           "rosefly campaign FILE --baseline BASELINE --update-baseline")
    if (entry.runs, entry.seed) != (runs, seed):
        raise RegressError(source, f"campaigns.{scenario_key(key)}", f"recorded with runs = {entry.runs}, seed = "
                           f"{entry.seed}, this campaign has runs = {runs}, seed = {seed}; allowed: the same runs and "
                           "seed (--runs, --seed), or --update-baseline")
    changes = []
    for metric in CAMPAIGN_METRICS:
        tolerance = _tolerance(entry, metric)
        new = _percentiles(statistics, metric)
        for p in CAMPAIGN_PERCENTILES:
            old = getattr(getattr(entry.metrics, metric), p)
            changes.append(PercentileChange(metric, p, old, new[p], tolerance.allowed(old) if old is not None else 0.0,
                                            tolerance.within(old, new[p])))
    return changes


def update_campaign_baseline(path: str | Path, key: str, statistics: Mapping[str, Any], scenario: str, runs: int,
                             seed: int) -> Path:
    """Write (or replace) campaign ``key``'s entry in the baseline at ``path`` (created if missing)."""
    path = Path(path)
    if path.exists():
        baseline = load_baseline(path)
    else:
        from .baseline import DEFAULT_TOLERANCES

        baseline = Baseline(tolerances=dict(DEFAULT_TOLERANCES), scenarios={})
    k = scenario_key(key)
    entry = campaign_entry(statistics, scenario, runs, seed, baseline.campaigns.get(k))
    updated = Baseline(tolerances=baseline.tolerances, scenarios=baseline.scenarios, note=baseline.note,
                       campaigns={**baseline.campaigns, k: entry})
    return write_baseline(path, updated)


_COLUMNS = (Column("metric", "metric"), Column("percentile", "percentile"), Column("baseline", "old", ".6g"),
            Column("now", "new", ".6g"), Column("allowed", "allowed", ".3g"), Column("ok", "ok"))


def format_campaign_changes(changes: list[PercentileChange]) -> str:
    """The comparison as a table, with a last line saying whether anything moved."""
    rows = [{"metric": c.metric, "percentile": c.percentile, "old": c.old, "new": c.new, "allowed": c.allowed,
             "ok": "ok" if c.within else "MOVED"} for c in changes]
    moved = sum(not c.within for c in changes)
    return format_table(rows, _COLUMNS) + ("\nnothing moved beyond its tolerance" if not moved else
                                           f"\n{moved} percentile{'s' if moved != 1 else ''} moved beyond tolerance")
