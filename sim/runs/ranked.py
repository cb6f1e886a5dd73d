"""The best, median and worst runs of a campaign flown again, with their logs, pictures and recordings.

A campaign's runs write no log (only their records are kept). For its report
(:mod:`rosefly.sim.reports.campaign_report`, which only reads) the ranked runs
(:func:`rosefly.sim.reports.campaign_report.ranked_runs`) are flown again here from (seed, index),
their logs kept in ``<campaign>/runs/``, drawn and recorded for Rerun; flying a run again gives its
record again, bit for bit (``same_record``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..logs.summary import RunRecord
from ..scenario import Scenario
from .campaign_runs import fly_runs

__all__ = ["fly_ranked_runs", "RUNS_FOLDER"]

RUNS_FOLDER = "runs"
"""The campaign's sub-folder of the re-flown runs' logs."""


def fly_ranked_runs(scenario: Scenario, records: Sequence[RunRecord], ranked: Mapping[str, int], seed: int,
                    folder: Path, replay: bool) -> dict[str, dict[str, Any]]:
    """Fly the ``ranked`` runs again with their logs kept, draw them and record them for Rerun.

    Parameters
    ----------
    scenario : Scenario
        The campaign's scenario (with ``[dispersions]``).
    records : sequence of RunRecord
        The campaign's records, to compare the re-flown runs with.
    ranked : mapping of str to int
        Label (``"best"``, ``"median"``, ``"worst"``) to run index.
    seed : int
        The master seed.
    folder : pathlib.Path
        The campaign's folder; the logs go to its :data:`RUNS_FOLDER`.
    replay : bool
        Also write each re-flown run's Rerun recording.

    Returns
    -------
    dict of str to dict
        By label: ``run``, ``log``, ``same_record`` and, when the log was written, ``png`` (and ``rrd``).
    """
    from ..reports.pictures import flight_png

    runs_dir = Path(folder) / RUNS_FOLDER
    out: dict[str, dict[str, Any]] = {}
    for label, index in ranked.items():
        same_run = next((e for e in out.values() if e["run"] == index), None)
        if same_run is not None:  # few runs: best, median and worst may be one run, flown once
            out[label] = same_run
            continue
        again, _ = fly_runs(scenario.text, scenario.source, [index], seed, logs_dir=str(runs_dir),
                            path=None if scenario.path is None else str(scenario.path))
        log = runs_dir / f"{scenario.name}-run{index:07d}.mcap"
        recorded = [r.to_row() for r in records if r.run == index]
        flown = [r.to_row() for r in again]
        same = len(flown) == len(recorded) and all(a[k] == b.get(k) for a, b in zip(flown, recorded) for k in a)
        entry: dict[str, Any] = {"run": index, "log": str(log), "same_record": same}
        if log.exists():
            entry["png"] = str(flight_png(log, log.with_suffix(".png")))
            if replay:
                from ..reports.replay import replay as replay_log

                entry["rrd"] = str(replay_log(log))
        out[label] = entry
    return out
