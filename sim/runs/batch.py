"""Batches: many scenario files flown by an executor, summarised as summary.json and summary.csv.

Each scenario is loaded and flown by one call of :func:`fly_and_record` on an executor: by default
one worker process per job (see :mod:`sim.runs.executors`), or any
:class:`concurrent.futures.Executor` given. A scenario that
fails (bad file, trim failure, a worker that died) is recorded with its error and traceback and
does not stop the others. The summary (:mod:`sim.logs.summary`) lists every scenario in file
order; apart from the batch's wall time, the same batch gives the same ``summary.json``.
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..logs.summary import BatchInfo, RunSummary, ScenarioRecord, write_summary
from ..scenario import ScenarioError, find_scenarios, load_scenario
from .executors import default_executor

__all__ = ["BatchResult", "run_batch", "fly_and_record", "log_stems"]


@dataclass(frozen=True)
class BatchResult:
    """A finished batch.

    Attributes
    ----------
    outcomes : tuple of ScenarioRecord
        In scenario-file order.
    logs_dir : pathlib.Path
        Where the logs, summary.json and summary.csv are.
    wall_time : float
        s.
    jobs : int
        Flights run at once.
    """

    outcomes: tuple[ScenarioRecord, ...]
    logs_dir: Path
    wall_time: float
    jobs: int

    @property
    def ok(self) -> bool:
        """True when every scenario flew and every vehicle arrived."""
        return all(o.ok for o in self.outcomes)

    def summary(self) -> RunSummary:
        """The run summary (what summary.json holds)."""
        failed = sum(not o.ok for o in self.outcomes)
        return RunSummary(scenarios=self.outcomes, batch=BatchInfo(scenarios=len(self.outcomes), failed=failed,
                                                                   wall_time=self.wall_time, jobs=self.jobs))


def log_stems(files: Sequence[str]) -> dict[str, str]:
    """A distinct log-file stem per scenario file: its stem, or its path below the files' common
    folder joined with ``__`` where two files share a stem (``a/x.toml``, ``b/x.toml``)."""
    stems = [Path(f).stem for f in files]
    if len(set(stems)) == len(stems):
        return dict(zip(files, stems))
    root = Path(os.path.commonpath([str(Path(f).resolve().parent) for f in files]))
    return {f: "__".join(Path(f).resolve().relative_to(root).with_suffix("").parts) for f in files}


def _failed(file: str, scenario: str | None, exc: BaseException) -> ScenarioRecord:
    """The record of a scenario stopped by ``exc``: its message and its formatted traceback."""
    return ScenarioRecord(file=file, scenario=scenario, error=f"{type(exc).__name__}: {exc}",
                          traceback="".join(traceback.format_exception(exc)))


def fly_and_record(file: str, logs_dir: str, replay: bool = False, pictures: bool = True,
                   log_stem: str | None = None) -> ScenarioRecord:
    """Load and fly one scenario file; write its picture (and Rerun recording). Never raises.

    Runs on the executor of :func:`run_batch`; the log is ``<logs_dir>/<log_stem>.mcap``
    (default: the file's stem).
    """
    from ..flight import fly  # in the worker: the batch's own process need not load JSBSim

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
        return ScenarioRecord(file=file, scenario=scenario_name, vehicles=result.vehicles, log=str(result.log_path),
                              png=png, rrd=rrd)
    except Exception as exc:  # noqa: BLE001 - any failure is this scenario's outcome; the batch goes on
        return _failed(file, scenario_name, exc)


def _outcome(future: Future[ScenarioRecord], file: str) -> ScenarioRecord:
    """A finished call's record; a call that raised (its worker died, say) is the scenario's failure."""
    try:
        return future.result()
    except BrokenExecutor as exc:  # the worker died (a crash in JSBSim, out of memory)
        return ScenarioRecord(file=file, error=f"the worker process flying it died: {exc}",
                              traceback="".join(traceback.format_exception(exc)))
    except Exception as exc:  # noqa: BLE001 - e.g. an executor that could not send the call
        return _failed(file, None, exc)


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
              progress: TextIO | None = None, executor: Executor | None = None) -> BatchResult:
    """Fly every scenario file under ``paths`` and write summary.json and summary.csv.

    Parameters
    ----------
    paths : sequence of path
        Scenario files or folders (searched for ``*.toml``).
    jobs : int, optional
        Flights at once; default one per core (with ``executor``: its ``max_workers``). Without
        ``executor``, 1 flies in this process and more in as many worker processes.
    logs_dir : path
        Folder of the batch's logs and summaries.
    replay : bool
        Also write each flight's Rerun recording (.rrd).
    pictures : bool
        Write each flight's PNG.
    progress : text stream or None
        Where the progress bar goes (the command line passes stderr); None: no progress bar.
    executor : concurrent.futures.Executor, optional
        Runs the flights (:func:`fly_and_record` calls); the caller keeps it (it is not shut
        down). Default :func:`sim.runs.executors.default_executor`, shut down at the end.

    Returns
    -------
    BatchResult
    """
    files = [str(f) for f in find_scenarios(paths)]
    if not files:
        raise ScenarioError(", ".join(map(str, paths)), None, "no scenario files (*.toml) found")
    # The standard library's pools keep their size in _max_workers (they have no public attribute for it).
    jobs = jobs or getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    jobs = max(1, min(jobs, len(files)))
    logs_dir = Path(logs_dir)
    logs_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    outcomes: dict[str, ScenarioRecord] = {}
    _progress(progress, 0, len(files), "")
    stems = log_stems(files)
    own = executor is None
    executor = default_executor(jobs) if own else executor
    try:
        # At most `jobs` calls in flight, collected here as they finish: the progress bar moves with
        # each flight, whether the executor runs calls at once (inline) or in workers.
        queue = iter(files)
        pending: dict[Future[ScenarioRecord], str] = {}
        while True:
            for file in queue:
                pending[executor.submit(fly_and_record, file, str(logs_dir), replay, pictures, stems[file])] = file
                if len(pending) >= jobs:
                    break
            if not pending:
                break
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                file = pending.pop(future)
                outcomes[file] = _outcome(future, file)
                _progress(progress, len(outcomes), len(files), Path(file).name)
    finally:
        if own:
            executor.shutdown()
    result = BatchResult(outcomes=tuple(outcomes[f] for f in files), logs_dir=logs_dir,
                         wall_time=time.perf_counter() - started, jobs=jobs)
    write_summary(result.summary(), logs_dir)
    return result
