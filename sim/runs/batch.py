"""Batches: many scenario files flown by an executor, summarised as summary.json and summary.csv.

Each scenario is loaded and flown by one call of :func:`fly_and_record` on an executor: by default
one worker process per job (see :mod:`rosefly.sim.runs.executors`), or any
:class:`concurrent.futures.Executor` given. A scenario that
fails (bad file, trim failure, a worker that died) is recorded with its error and traceback and
does not stop the others. The summary (:mod:`rosefly.sim.logs.summary`) lists every scenario in file
order; apart from the batch's wall time, the same batch gives the same ``summary.json``.

What happens when:

* **SIGINT or SIGTERM** (Ctrl-C, ``kill``): no new flight starts; the flights running stop at their
  next guidance tick and close their logs with vehicles ``interrupted``; the summary (and the
  report) of the batch is written, every scenario in it: finished ones with their results, the
  interrupted ones (``error`` ``"interrupted: ..."``) and those never started (``"not started: ..."``);
  ``batch.interrupted`` names the signal, and ``rosefly batch`` exits with status 130. The
  workers end with the batch (a second signal kills them at once; a flight that has not stopped
  :data:`STOP_GRACE` s after the first is killed too); they also die with the batch's process.
* **A worker process dies** (``kill -9``, a crash in JSBSim): the scenarios it and the other
  workers were flying are flown again, one at a time, in a new pool; a scenario whose worker dies
  when it flies alone is failed (``"the worker process flying it died ..."``). Finished
  scenarios keep their results. (With an executor given by the caller, the scenarios whose calls
  failed are failed: the caller's executor cannot be rebuilt here.)
* **Resume** (``resume=True``, ``rosefly batch --resume``): a scenario is skipped, its record taken
  from the folder's ``summary.json``, when that record is *complete*: no error, every vehicle with
  a final status (not ``interrupted``), its log a final ``.mcap`` (not ``.partial``) that reads
  back as a complete flight of the same scenario text as the file now, and its picture (and
  recording, with ``replay``) present. Anything else is flown again.
* **Two scenarios, one log name**: log names are unique by construction (:func:`log_stems`), and
  a file given twice (relative and absolute, through a link) is flown once.
* **Two batches, one logs folder**: the folder is locked for the batch (:mod:`rosefly.sim.runs.lock`); a
  second batch into it is refused with :class:`rosefly.sim.runs.lock.LogsFolderBusy` (exit status 2).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import time
import traceback
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import BrokenExecutor, Executor
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..logs.summary import SUMMARY_JSON, BatchInfo, RunSummary, ScenarioRecord, SummaryError, read_summary
from ..logs.status import Status
from ..logs.summary import write_summary
from ..scenario import ScenarioError, find_scenarios, load_scenario
from . import interrupts
from .lock import logs_lock
from .scheduler import STOP_GRACE, Progress, Tally, Task, Why, run_tasks

__all__ = ["BatchResult", "run_batch", "fly_and_record", "log_stems", "unique_files", "STOP_GRACE",
           "INTERRUPTED", "NOT_STARTED", "WORKER_DIED"]

INTERRUPTED = Status.INTERRUPTED
"""How the ``error`` of a scenario stopped in flight begins (its vehicles' status is ``interrupted``)."""
NOT_STARTED = "not started"
"""How the ``error`` of a scenario that an interrupted batch never started begins."""
WORKER_DIED = "the worker process flying it died"
"""How the ``error`` of a scenario whose worker died when it flew alone begins."""



@dataclass(frozen=True)
class BatchResult:
    """A finished (or interrupted) batch.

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
    interrupted : str or None
        The signal that stopped the batch (``"SIGINT"``, ``"SIGTERM"``), or None.
    resumed : int
        Scenarios taken from the folder's summary without flying (``resume=True``).
    swept : tuple of str
        What the sweep of stale files at the start cleaned or reported (one line each).
    """

    outcomes: tuple[ScenarioRecord, ...]
    logs_dir: Path
    wall_time: float
    jobs: int
    interrupted: str | None = None
    resumed: int = 0
    swept: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when every scenario flew and every vehicle arrived."""
        return all(o.ok for o in self.outcomes)

    def summary(self) -> RunSummary:
        """The run summary (what summary.json holds)."""
        failed = sum(not o.ok for o in self.outcomes)
        return RunSummary(scenarios=self.outcomes, batch=BatchInfo(scenarios=len(self.outcomes), failed=failed,
                                                                   wall_time=self.wall_time, jobs=self.jobs,
                                                                   interrupted=self.interrupted))


def unique_files(files: Sequence[str | Path]) -> list[str]:
    """``files`` without repeats of one file (spelled relative and absolute, or reached through a
    link): the first spelling of each file is kept, in order."""
    seen: set[tuple[int, int]] = set()
    out = []
    for f in files:
        st = os.stat(f)
        if (st.st_dev, st.st_ino) not in seen:
            seen.add((st.st_dev, st.st_ino))
            out.append(str(f))
    return out


def log_stems(files: Sequence[str]) -> dict[str, str]:
    """A distinct log-file stem per scenario file (``files`` being distinct files, see :func:`unique_files`).

    The file's stem where no other file has it; else its path below the files' common folder
    joined with ``__`` (``a/x.toml``, ``b/x.toml``: ``a__x``, ``b__x``); and where even those
    meet (``a/b__c.toml`` and ``a__b/c.toml``: both ``a__b__c``), that followed by ``-`` and the
    first hex digits of the SHA-256 of the file's resolved path, as many as make them distinct.
    """
    stems = [Path(f).stem for f in files]
    if len(set(stems)) == len(stems):
        return dict(zip(files, stems))
    resolved = {f: Path(f).resolve() for f in files}
    root = Path(os.path.commonpath([str(r.parent) for r in resolved.values()]))
    names = {f: "__".join(resolved[f].relative_to(root).with_suffix("").parts) for f in files}
    digests = {f: hashlib.sha256(str(resolved[f]).encode()).hexdigest() for f in files}
    for width in range(8, 65, 8):  # distinct paths have distinct digests: this ends
        counts = Counter(names.values())
        clashing = {f for f in files if counts[names[f]] > 1}
        if not clashing:
            return names
        base = {f: "__".join(resolved[f].relative_to(root).with_suffix("").parts) for f in clashing}
        names.update({f: f"{base[f]}-{digests[f][:width]}" for f in clashing})
    raise ValueError(f"no distinct log names for {sorted(files)}")  # pragma: no cover - identical paths


def _failed(file: str, scenario: str | None, exc: BaseException) -> ScenarioRecord:
    """The record of a scenario stopped by ``exc``: its message and its formatted traceback."""
    return ScenarioRecord(file=file, scenario=scenario, error=f"{type(exc).__name__}: {exc}",
                          traceback="".join(traceback.format_exception(exc)))


def fly_and_record(file: str, logs_dir: str, replay: bool = False, pictures: bool = True,
                   log_stem: str | None = None) -> ScenarioRecord:
    """Load and fly one scenario file; write its picture (and Rerun recording). Never raises.

    Runs on the executor of :func:`run_batch`; the log is ``<logs_dir>/<log_stem>.mcap``
    (default: the file's stem). Once a stop was requested (:mod:`rosefly.sim.runs.interrupts`), a call
    returns a ``not started`` record at once, and a flight stops at its next guidance tick and
    returns an ``interrupted`` one (its log closed, no picture drawn).
    """
    from ..flight import fly  # in the worker: the batch's own process need not load JSBSim

    if interrupts.stop_requested():
        return ScenarioRecord(file=file, error=f"{NOT_STARTED}: the batch was interrupted")
    scenario_name = None
    try:
        with interrupts.flying():
            scenario = load_scenario(file)
            scenario_name = scenario.name
            result = fly(scenario, logs_dir=logs_dir, log_name=f"{log_stem or Path(file).stem}.mcap",
                         should_stop=interrupts.stop_requested)
        if any(v.status == INTERRUPTED for v in result.vehicles):
            return ScenarioRecord(file=file, scenario=scenario_name, vehicles=result.vehicles,
                                  log=str(result.log_path), error=f"{INTERRUPTED}: the batch was stopped in flight")
        png = rrd = None
        try:  # the log is complete: a picture or recording that fails keeps the flight's results
            if pictures:
                from ..reports.pictures import flight_png

                png = str(flight_png(result.log_path, result.log_path.with_suffix(".png")))
            if replay:
                from ..reports.replay import replay as replay_log

                rrd = str(replay_log(result.log_path))
        except OSError as exc:  # full disk, I/O error (sim.logs.files.OutputError): reported on its own
            return ScenarioRecord(file=file, scenario=scenario_name, vehicles=result.vehicles,
                                  log=str(result.log_path), png=png, rrd=rrd, error=f"output: {exc}")
        return ScenarioRecord(file=file, scenario=scenario_name, vehicles=result.vehicles, log=str(result.log_path),
                              png=png, rrd=rrd)
    except Exception as exc:  # noqa: BLE001 - any failure is this scenario's outcome; the batch goes on
        return _failed(file, scenario_name, exc)


def _same_file(a: str | Path, b: str | Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _complete(record: ScenarioRecord, file: str, pictures: bool, replay: bool) -> bool:
    """Whether ``record`` (from the folder's summary) is a complete flight of ``file`` as it is now."""
    if record.error is not None or not record.vehicles or not record.log or not record.log.endswith(".mcap"):
        return False
    if any(v.status in (None, INTERRUPTED) for v in record.vehicles):
        return False
    if (pictures and not (record.png and Path(record.png).is_file())) or \
            (replay and not (record.rrd and Path(record.rrd).is_file())):
        return False
    from ..logs.reader import read_flight_log

    try:
        log = read_flight_log(Path(record.log))
        text = Path(file).read_text(encoding="utf-8")
    except Exception:  # noqa: BLE001 - a log that does not read back (damaged, missing) is flown again
        return False
    return (not log.failed and log.scenario_text == text
            and log.statuses == {v.name: v.status for v in record.vehicles})


def _resumable(logs_dir: Path, files: Sequence[str], pictures: bool, replay: bool) -> dict[str, ScenarioRecord]:
    """The complete records of ``files`` in ``logs_dir``'s summary (see :func:`_complete`), by file."""
    try:
        previous = read_summary(logs_dir / SUMMARY_JSON)
    except SummaryError:  # none, or not readable: everything is flown
        return {}
    found = {}
    for file in files:
        for record in previous.scenarios:
            if _same_file(record.file, file) and _complete(record, file, pictures, replay):
                found[file] = dataclasses.replace(record, file=file)
                break
    return found


def _sweep(logs_dir: Path) -> tuple[str, ...]:
    """What the sweep of stale ``.partial`` logs and JSBSim work folders did in ``logs_dir``."""
    from ..logs.files import sweep_stale, sweep_stale_temporary

    # Run after the folder's lock is taken: no other batch is writing there, and sweep_stale itself
    # leaves alone whatever a live process (a lone `rosefly fly`) still holds; and, without a word
    # (they are no output of the user's), the temporary folders that killed runs left
    sweep_stale_temporary()
    return tuple(f"removed {path}, left by a run that was killed" for path in sweep_stale(logs_dir))


def run_batch(paths: Sequence[str | Path] = ("scenarios",), *, jobs: int | None = None,
              logs_dir: str | Path = "logs/batch", replay: bool = False, pictures: bool = True,
              progress: TextIO | None = None, executor: Executor | None = None,
              resume: bool = False) -> BatchResult:
    """Fly every scenario file under ``paths`` and write summary.json and summary.csv.

    Parameters
    ----------
    paths : sequence of path
        Scenario files or folders (searched for ``*.toml``); a file given twice is flown once.
    jobs : int, optional
        Flights at once (>= 1); default one per core (with ``executor``: its ``max_workers``). Without
        ``executor``, 1 flies in this process and more in as many worker processes.
    logs_dir : path
        Folder of the batch's logs and summaries; locked for the batch.
    replay : bool
        Also write each flight's Rerun recording (.rrd).
    pictures : bool
        Write each flight's PNG.
    progress : text stream or None
        Where the progress bar goes (the command line passes stderr); None: no progress bar.
    executor : concurrent.futures.Executor, optional
        Runs the flights (:func:`fly_and_record` calls); the caller keeps it (it is not shut
        down). Default :func:`rosefly.sim.runs.executors.default_executor`, shut down at the end.
    resume : bool
        Skip the scenarios whose complete records are in the folder's summary (module docstring).

    Returns
    -------
    BatchResult
        ``interrupted`` set when SIGINT or SIGTERM stopped it (then the summary is written too).

    Raises
    ------
    ValueError
        ``jobs`` not a whole number >= 1.
    sim.runs.lock.LogsFolderBusy
        Another batch is using ``logs_dir``.
    """
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be a whole number >= 1, got {jobs!r}")
    files = unique_files(find_scenarios(paths))
    if not files:
        raise ScenarioError(", ".join(map(str, paths)), None, "no scenario files (*.toml) found")
    # The standard library's pools keep their size in _max_workers (they have no public attribute for it).
    jobs = jobs or getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    jobs = max(1, min(jobs, len(files)))
    logs_dir = Path(logs_dir)
    logs_dir.mkdir(parents=True, exist_ok=True)
    with logs_lock(logs_dir):
        started = time.perf_counter()
        swept = _sweep(logs_dir)
        outcomes = _resumable(logs_dir, files, pictures, replay) if resume else {}
        resumed = len(outcomes)
        interrupted = _fly_all(files, outcomes, executor, jobs, logs_dir, replay, pictures, progress)
        if interrupted is not None:
            outcomes = {f: _interrupted(outcomes.get(f), f, interrupted) for f in files}
        result = BatchResult(outcomes=tuple(outcomes[f] for f in files), logs_dir=logs_dir,
                             wall_time=time.perf_counter() - started, jobs=jobs, interrupted=interrupted,
                             resumed=resumed, swept=swept)
        write_summary(result.summary(), logs_dir)
    return result


def _interrupted(record: ScenarioRecord | None, file: str, signame: str) -> ScenarioRecord:
    """The record of ``file`` in a batch stopped by ``signame``: its own if it finished."""
    if record is None:
        return ScenarioRecord(file=file, error=f"{NOT_STARTED}: the batch was interrupted by {signame}")
    if record.error and record.error.startswith(INTERRUPTED):
        return dataclasses.replace(record, error=f"{INTERRUPTED}: the batch was stopped by {signame} in flight")
    if record.error and record.error.startswith(NOT_STARTED):
        return dataclasses.replace(record, error=f"{NOT_STARTED}: the batch was interrupted by {signame}")
    return record


def _fly_all(files: Sequence[str], outcomes: dict[str, ScenarioRecord], executor: Executor | None, jobs: int,
             logs_dir: Path, replay: bool, pictures: bool, progress: TextIO | None) -> str | None:
    """Fly the ``files`` not in ``outcomes`` into it, until done or stopped (see the module docstring);
    the signal that stopped them, or None."""
    stems = log_stems(files)
    tasks = [Task(file, (file, str(logs_dir), replay, pictures, stems[file]), label=Path(file).name)
             for file in files if file not in outcomes]

    def on_result(task: Task, record: ScenarioRecord) -> Tally:
        outcomes[task.key] = record
        return Tally(1, int(not record.ok))

    def on_failure(task: Task, exc: BaseException | None, why: Why) -> Tally:
        file = task.key
        if why is Why.ABANDONED:  # still in a caller's executor, which cannot be stopped from here
            record = ScenarioRecord(file=file, error=f"{INTERRUPTED}: left running")
        elif why is Why.STOPPED and isinstance(exc, BrokenExecutor):
            record = ScenarioRecord(file=file, error=f"{INTERRUPTED}: its worker was stopped")
        elif why in (Why.WORKER_DIED, Why.NOT_OURS):
            how = "when it flew alone" if why is Why.WORKER_DIED else "(not retried: the executor is the caller's)"
            record = ScenarioRecord(file=file, error=f"{WORKER_DIED} {how}: {exc}",
                                    traceback="".join(traceback.format_exception(exc)))
        else:
            record = _failed(file, None, exc)
        outcomes[file] = record
        return Tally(1, 1)

    failed = sum(not o.ok for o in outcomes.values())
    return run_tasks(tasks, fly_and_record, on_result=on_result, on_failure=on_failure, jobs=jobs, executor=executor,
                     progress=Progress(progress, len(files), initial=len(outcomes), failed=failed, unit="scenario"))

