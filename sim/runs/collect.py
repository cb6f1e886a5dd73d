"""The records a regression compares: scenario files flown in a batch, and batches' summaries read.

``rosefly regress BASELINE PATH...`` compares a baseline (:mod:`rosefly.sim.reports.regress`, which only
reads) with the records :func:`collect_records` gathers: the ``.json`` paths are read as summaries, the
others flown by :func:`rosefly.sim.runs.batch.run_batch` into the logs folder.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..logs.summary import SUMMARY_JSON, ScenarioRecord
from ..reports.regress import RegressError, read_records, records_from_summary
from .batch import run_batch

__all__ = ["collect_records"]


def collect_records(paths: Sequence[str | Path], *, jobs: int | None = None, logs_dir: str | Path = "logs/regress",
                    progress: Any = "stderr") -> dict[str, ScenarioRecord]:
    """Results of the scenario files and folders in ``paths`` (flown) and of the ``.json`` summaries (read).

    Parameters
    ----------
    paths : sequence of path
        Scenario files or folders, and batch ``summary.json`` files; empty means ``scenarios/``.
    jobs : int, optional
        Flights at once in the batch (default one per core).
    logs_dir : path
        Folder of the flights' logs and the batch's summaries.
    progress : text stream or None
        Where the batch's progress bar goes; ``"stderr"`` (the default) is ``sys.stderr`` as it is
        when the function is called (not when the module was imported: a test runner swaps it).

    Returns
    -------
    dict of str to ScenarioRecord
        By scenario key: the summaries' scenarios in the order given, then the flown ones.

    Raises
    ------
    SummaryError
        A bad summary.
    RegressError
        A scenario present in two summaries (or in a summary and flown).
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
                raise RegressError(label, None, f"scenario {key} is also in {origin[key]}; give each scenario once")
            records[key], origin[key] = rec, label

    for p in summaries:
        add(read_records(p), str(p))
    if scenario_paths:
        stream = sys.stderr if progress == "stderr" else progress
        result = run_batch(scenario_paths, jobs=jobs, logs_dir=logs_dir, pictures=False, progress=stream)
        if result.interrupted:  # its summary is written; a part of the run is no comparison (exit status 130)
            raise KeyboardInterrupt(result.interrupted)
        add(records_from_summary(result.summary(), str(result.logs_dir / SUMMARY_JSON)),
            "the flown scenarios " + ", ".join(map(str, scenario_paths)))
    return records
