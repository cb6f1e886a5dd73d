"""Batches: many scenario files flown in a process pool, summarised as JSON and CSV.

Each scenario is loaded and flown in its own worker process (JSBSim does not run in parallel in
threads). A scenario that fails (bad file, trim failure, ...) is reported with its error and does
not stop the others. The summary lists every scenario in file order; apart from the batch's wall
time, the same batch gives the same ``summary.json`` (flights are deterministic).
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, TextIO

from ..flight import VehicleReport, fly
from ..scenario import ScenarioError, find_scenarios, load_scenario

__all__ = ["ScenarioOutcome", "BatchResult", "run_batch", "fly_and_record", "log_stems", "strict_json",
           "SUMMARY_JSON", "SUMMARY_CSV"]

SUMMARY_JSON = "summary.json"
SUMMARY_CSV = "summary.csv"


@dataclass(frozen=True)
class ScenarioOutcome:
    """One scenario of a batch: its vehicles' reports, or the error that stopped it.

    Attributes
    ----------
    file : str
        The scenario file.
    scenario : str or None
        Its name (None when it could not be loaded).
    vehicles : tuple of dict
        :meth:`sim.flight.VehicleReport.to_dict` of each vehicle.
    log, png, rrd : str or None
        Paths of the flight's MCAP log, picture and Rerun recording.
    error : str or None
        Why the scenario failed, if it did.
    """

    file: str
    scenario: str | None
    vehicles: tuple[dict[str, Any], ...] = ()
    log: str | None = None
    png: str | None = None
    rrd: str | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the scenario flew and every vehicle arrived."""
        return self.error is None and all(v["status"] == "arrived" for v in self.vehicles)

    def to_dict(self) -> dict[str, Any]:
        """The summary.json entry."""
        return {"scenario": self.scenario, "file": self.file, "log": self.log, "png": self.png,
                "rrd": self.rrd, "error": self.error, "vehicles": list(self.vehicles)}


@dataclass(frozen=True)
class BatchResult:
    """A finished batch.

    Attributes
    ----------
    outcomes : tuple of ScenarioOutcome
        In scenario-file order.
    logs_dir : pathlib.Path
        Where the logs, summary.json and summary.csv are.
    wall_time : float
        s.
    jobs : int
        Worker processes used.
    """

    outcomes: tuple[ScenarioOutcome, ...]
    logs_dir: Path
    wall_time: float
    jobs: int

    @property
    def ok(self) -> bool:
        """True when every scenario flew and every vehicle arrived."""
        return all(o.ok for o in self.outcomes)

    def summary(self) -> dict[str, Any]:
        """The content of summary.json."""
        failed = sum(not o.ok for o in self.outcomes)
        return {"batch": {"scenarios": len(self.outcomes), "failed": failed, "wall_time": self.wall_time,
                          "jobs": self.jobs},
                "scenarios": [o.to_dict() for o in self.outcomes]}


def log_stems(files: Sequence[str]) -> dict[str, str]:
    """A distinct log-file stem per scenario file: its stem, or its path below the files' common
    folder joined with ``__`` where two files share a stem (``a/x.toml``, ``b/x.toml``)."""
    stems = [Path(f).stem for f in files]
    if len(set(stems)) == len(stems):
        return dict(zip(files, stems))
    root = Path(os.path.commonpath([str(Path(f).resolve().parent) for f in files]))
    return {f: "__".join(Path(f).resolve().relative_to(root).with_suffix("").parts) for f in files}


def fly_and_record(file: str, logs_dir: str, replay: bool = False, pictures: bool = True,
                   log_stem: str | None = None) -> ScenarioOutcome:
    """Load and fly one scenario file; write its picture (and Rerun recording). Never raises.

    Runs in a worker process of :func:`run_batch`; the log is ``<logs_dir>/<log_stem>.mcap``
    (default: the file's stem).
    """
    scenario_name = None
    try:
        scenario = load_scenario(file)
        scenario_name = scenario.name
        result = fly(scenario, logs_dir=logs_dir, log_name=f"{log_stem or Path(file).stem}.mcap")
        png = rrd = None
        if pictures:
            from ..reports.pictures import flight_png

            png = str(flight_png(result.log_path, result.log_path.with_suffix(".png")))
        if replay:
            from ..reports.replay import replay as replay_log

            rrd = str(replay_log(result.log_path))
        return ScenarioOutcome(file=file, scenario=scenario_name,
                               vehicles=tuple(v.to_dict() for v in result.vehicles),
                               log=str(result.log_path), png=png, rrd=rrd)
    except Exception as exc:  # noqa: BLE001 - any failure is this scenario's outcome; the batch goes on
        return ScenarioOutcome(file=file, scenario=scenario_name, error=f"{type(exc).__name__}: {exc}")


def _progress(stream: TextIO | None, done: int, total: int, label: str) -> None:
    if stream is None:
        return
    width = 24
    filled = width * done // max(total, 1)
    stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label[:40]:<40}")
    if done == total:
        stream.write("\n")
    stream.flush()


def run_batch(paths: Sequence[str | Path] = ("scenarios",), *, jobs: int | None = None,
              logs_dir: str | Path = "logs/batch", replay: bool = False, pictures: bool = True,
              progress: TextIO | None = None) -> BatchResult:
    """Fly every scenario file under ``paths`` and write summary.json and summary.csv.

    Parameters
    ----------
    paths : sequence of path
        Scenario files or folders (searched for ``*.toml``).
    jobs : int, optional
        Worker processes; default one per core. 1 runs in this process.
    logs_dir : path
        Folder of the batch's logs and summaries.
    replay : bool
        Also write each flight's Rerun recording (.rrd).
    pictures : bool
        Write each flight's PNG.
    progress : text stream or None
        Where the progress bar goes (the command line passes stderr); None: no progress bar.

    Returns
    -------
    BatchResult
    """
    files = [str(f) for f in find_scenarios(paths)]
    if not files:
        raise ScenarioError(", ".join(map(str, paths)), None, "no scenario files (*.toml) found")
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(files)))
    logs_dir = Path(logs_dir)
    logs_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    outcomes: dict[str, ScenarioOutcome] = {}
    _progress(progress, 0, len(files), "")
    stems = log_stems(files)
    if jobs == 1:
        for f in files:
            outcomes[f] = fly_and_record(f, str(logs_dir), replay, pictures, stems[f])
            _progress(progress, len(outcomes), len(files), Path(f).name)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(fly_and_record, f, str(logs_dir), replay, pictures, stems[f]): f for f in files}
            for future in as_completed(futures):
                file = futures[future]
                try:
                    outcomes[file] = future.result()
                except BrokenProcessPool as exc:  # the worker died (a crash in JSBSim, out of memory)
                    outcomes[file] = ScenarioOutcome(file=file, scenario=None,
                                                     error=f"the worker process flying it died: {exc}")
                _progress(progress, len(outcomes), len(files), Path(file).name)
    result = BatchResult(outcomes=tuple(outcomes[f] for f in files), logs_dir=logs_dir,
                         wall_time=time.perf_counter() - started, jobs=jobs)
    _write_summaries(result)
    return result


CSV_FIELDS = ("file", "scenario", "error") + tuple(f.name for f in fields(VehicleReport))
"""Columns of summary.csv: the scenario, then every field of a vehicle's report."""


def strict_json(value: Any) -> Any:
    """``value`` with non-finite floats (a miss distance that was never measured) as null: strict JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


def _write_summaries(result: BatchResult) -> None:
    json_path = result.logs_dir / SUMMARY_JSON
    json_path.write_text(json.dumps(strict_json(result.summary()), indent=2, allow_nan=False) + "\n")
    csv_path = result.logs_dir / SUMMARY_CSV
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for o in result.outcomes:
            base = {"file": o.file, "scenario": o.scenario, "error": o.error}
            for v in o.vehicles or ({},):
                writer.writerow({**base, **{k: v.get(k) for k in CSV_FIELDS if k in v}})
