"""Monte Carlo campaigns: a scenario with ``[dispersions]`` flown run after run, one Parquet row per vehicle and run.

A campaign flies runs ``0 .. runs-1`` of a scenario, run ``i`` in the world
:func:`rosefly.sim.dispersions.realise` draws from (master seed, ``i``) alone. The runs are
grouped into chunks (many flights per task, so a scheduler's per-task overhead is a small part of
a task) and the chunks are submitted to any :class:`concurrent.futures.Executor`: the calling
thread (``jobs=1``), a process pool (the default for more jobs, fork-started workers set up like a
batch's) or a Dask cluster's (:func:`rosefly.sim.runs.executors.dask_executor`). A worker is given the
scenario's text, not its path, so that workers on other machines need no shared folder; a run
writes no log (only its record is kept; the report re-flies the best, median and worst runs with
their logs), and JSBSim's own files go to a temporary folder of the task, locked while it flies
(:func:`rosefly.sim.logs.files.sweep_stale_temporary` removes those of killed campaigns).

The campaign's folder holds

* ``campaign.json``: what the campaign is (scenario file, SHA-256 of its text, master seed,
  runs), checked by ``--resume``;
* ``parts/runs-<first>-<last>.parquet``: the records of each finished chunk, written (atomically)
  as soon as it comes back, so that a killed campaign keeps every finished chunk;
* ``campaign.parquet``: every record, sorted by run and vehicle order, written at the end
  (readable by pyarrow, pandas, polars and DuckDB);
* the report (:mod:`rosefly.sim.reports.campaign_report`).

A run that raises (a trim failure, a wind the aircraft cannot fly) is recorded with status
``failed: <cause>`` and the exception in ``error``; a run stopped by SIGINT/SIGTERM is not recorded,
so ``--resume`` flies it again. Records hold no timing: the same (scenario, seed, run) gives the same
row whatever the executor, the number of workers or the chunking (``tests/test_campaign.py``).
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import math
import os
import shutil
import signal
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ..logs.files import TEMPORARY_PREFIXES, atomic_output, lock_folder, sweep_stale_temporary
from ..scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from . import interrupts
from .executors import default_executor, signal_workers
from .lock import logs_lock

__all__ = ["CampaignError", "CampaignResult", "RECORD_FIELDS", "CAMPAIGN_PARQUET", "fly_runs", "run_campaign",
           "read_records", "chunk_size", "campaign_scenario"]

CAMPAIGN_PARQUET = "campaign.parquet"
MANIFEST = "campaign.json"
PARTS = "parts"

RECORD_FIELDS = ("run", "vehicle", "status", "error", "method", "guidance_law", "planned_cost", "planned_length",
                 "realised_planar", "realised_slant", "realised_time", "ratio", "flown_length", "flight_time",
                 "miss_distance", "max_altitude_error", "max_airspeed_error")
"""The columns every campaign record has, in order; the dispersion draws follow (``draw.<quantity>``)."""

_NUMBERS = RECORD_FIELDS[6:]
_POLL = 0.2  # s between looks at the stop flag
MAX_CHUNK = 64
"""Most runs per task: a task of 64 short flights takes 10-20 s, so a killed campaign loses little."""


class CampaignError(ValueError):
    """A campaign that cannot start or resume (no ``[dispersions]``, a folder of another campaign)."""


def campaign_scenario(path: str | Path) -> Scenario:
    """Load a scenario file that has a ``[dispersions]`` section (a ScenarioError otherwise)."""
    scenario = load_scenario(path)
    if scenario.dispersions is None:
        raise ScenarioError(str(path), "dispersions", "a campaign needs a [dispersions] table (runs, seed and what "
                            "is dispersed; scenarios/FORMAT.md); allowed: a scenario file with [dispersions]")
    return scenario


@functools.lru_cache(maxsize=4)
def _parsed(text: str, source: str) -> Scenario:
    """The scenario of ``text``, parsed once per worker process (its checks plan the closed forms)."""
    return parse_scenario(text, source=source)


def _plans(text: str, source: str) -> tuple:
    """The plans of the campaign's nominal scenario, made once per worker process (every run flies
    them: the dispersions move the world, not the plan). A planning failure is every run's outcome."""
    from rosefly.guidance.planners import AUTO, planner, planner_names

    return _plans_with(text, source, tuple(planner(name) for name in planner_names() if name != AUTO))


@functools.lru_cache(maxsize=4)
def _plans_with(text: str, source: str, planners: tuple) -> tuple:
    """:func:`_plans` for the planners registered now (``planners``: their entries, part of the cache's key,
    so that a planner registered again under a name plans again)."""
    from ..missions.plan import plan_scenario

    return plan_scenario(_parsed(text, source))


def _failed_rows(scenario: Scenario, index: int, exc: BaseException, draws: dict[str, float]) -> list[dict[str, Any]]:
    cause = f"{type(exc).__name__}: {exc}"
    return [{"run": index, "vehicle": v.name, "status": f"failed: {cause}"[:500], "error": "".join(
        traceback.format_exception(exc))[-4000:], **{k: None for k in RECORD_FIELDS[4:]},
        **{f"draw.{k}": x for k, x in draws.items()}} for v in scenario.vehicles]


def _fly_one(scenario: Scenario, index: int, seed: int, work: Path, logs_dir: Path | None,
             plans: Callable[[], tuple] | None = None) -> list[dict[str, Any]] | None:
    """The records of run ``index`` (None when it was interrupted); its log kept in ``logs_dir`` if given."""
    from ..dispersions import realise
    from ..flight import fly

    draws: dict[str, float] = {}
    try:
        realisation = realise(scenario, scenario.dispersions, index, seed)
        draws = realisation.draws
        out = logs_dir if logs_dir is not None else work  # JSBSim's files; the log only when kept
        result = fly(scenario, logs_dir=out, log_name=f"{scenario.name}-run{index:07d}.mcap",
                     should_stop=interrupts.stop_requested, realisation=realisation, log=logs_dir is not None,
                     tasks=None if plans is None else plans())
    except Exception as exc:  # noqa: BLE001 - any failure is this run's outcome; the campaign goes on
        return _failed_rows(scenario, index, exc, draws)
    if any(v.status == "interrupted" for v in result.vehicles):
        return None
    rows = []
    for v in result.vehicles:
        row: dict[str, Any] = {"run": index, "vehicle": v.name, "status": v.status, "error": None,
                               "method": v.method, "guidance_law": v.guidance_law}
        for name in _NUMBERS:
            value = getattr(v, name)
            row[name] = float(value) if value is not None and math.isfinite(value) else None
        row.update({f"draw.{k}": x for k, x in draws.items()})
        rows.append(row)
    return rows


def fly_runs(text: str, source: str, indices: Sequence[int], seed: int,
             logs_dir: str | None = None) -> tuple[list[dict[str, Any]], list[int]]:
    """Fly runs ``indices`` of the campaign whose scenario file reads ``text`` (a task of a campaign).

    Parameters
    ----------
    text : str
        The scenario file's text (with ``[dispersions]``).
    source : str
        Its name, for error messages.
    indices : sequence of int
        The runs.
    seed : int
        The master seed.
    logs_dir : str, optional
        Write the runs' logs there (default: none is written; the records come from the flights' reports).

    Returns
    -------
    (rows, interrupted)
        The records of the runs flown, and the runs not flown or stopped by a stop request
        (:mod:`rosefly.sim.runs.interrupts`).
    """
    scenario = _parsed(text, source)
    rows: list[dict[str, Any]] = []
    stopped: list[int] = []
    work = Path(tempfile.mkdtemp(prefix=TEMPORARY_PREFIXES[1]))
    work_lock = lock_folder(work)  # held while the task flies: sweep_stale_temporary leaves it alone
    try:
        with interrupts.flying():
            for index in indices:
                if interrupts.stop_requested():
                    stopped.append(index)
                    continue
                got = _fly_one(scenario, index, seed, work, Path(logs_dir) if logs_dir else None,
                               plans=lambda: _plans(text, source))
                if got is None:
                    stopped.append(index)
                else:
                    rows.extend(got)
    finally:
        shutil.rmtree(work, ignore_errors=True)
        work_lock.close()
    return rows, stopped


def chunk_size(runs: int, workers: int) -> int:
    """Runs per task: about eight tasks per worker (an even load at the end), at most :data:`MAX_CHUNK`."""
    return max(1, min(MAX_CHUNK, math.ceil(runs / (8 * max(1, workers)))))


def _chunks(indices: Sequence[int], size: int) -> list[list[int]]:
    return [list(indices[i:i + size]) for i in range(0, len(indices), size)]


# --- the records on disk ---------------------------------------------------------------------------

def _table(rows: Sequence[dict[str, Any]], draw_columns: Sequence[str]) -> Any:
    """A pyarrow table of ``rows``: the record fields, then the draw columns (float64, null where not drawn)."""
    import pyarrow as pa

    columns: dict[str, Any] = {"run": pa.array([r["run"] for r in rows], pa.int64())}
    for name in ("vehicle", "status", "error", "method", "guidance_law"):
        columns[name] = pa.array([r[name] for r in rows], pa.string())
    for name in (*_NUMBERS, *draw_columns):
        columns[name] = pa.array([r.get(name) for r in rows], pa.float64())
    return pa.table(columns)


def _write_parquet(table: Any, path: Path) -> Path:
    import pyarrow.parquet as pq

    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    with atomic_output(path) as stream:
        stream.write(buffer.getvalue())
    return path


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a campaign's Parquet file (or a folder of parts), as dicts."""
    import pyarrow.parquet as pq

    path = Path(path)
    files = sorted(path.glob("*.parquet")) if path.is_dir() else [path]
    rows: list[dict[str, Any]] = []
    for f in files:
        rows.extend(pq.read_table(f).to_pylist())
    return rows


def _draw_columns(scenario: Scenario) -> list[str]:
    """The draw columns of a campaign of ``scenario`` (those of run 0; every run draws the same ones)."""
    from ..dispersions import realise

    return [f"draw.{k}" for k in realise(scenario, scenario.dispersions, 0).draws]


# --- the campaign ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class CampaignResult:
    """A finished (or interrupted) campaign.

    Attributes
    ----------
    scenario : str
    folder : pathlib.Path
        The campaign's folder.
    table : pathlib.Path or None
        ``campaign.parquet`` (None when interrupted: the parts are kept for ``--resume``).
    runs, seed : int
    flown, resumed, failed : int
        Runs flown now, runs taken from an earlier (killed) campaign, runs that failed.
    wall_time, cpu_time : float
        s: this call's wall time and the CPU time of its runs' flights, summed.
    jobs : int
        Workers.
    chunk : int
        Runs per task.
    interrupted : str or None
        The signal that stopped it.
    report : pathlib.Path or None
        ``report.md`` when written.
    """

    scenario: str
    folder: Path
    table: Path | None
    runs: int
    seed: int
    flown: int
    resumed: int
    failed: int
    wall_time: float
    jobs: int
    chunk: int
    interrupted: str | None = None
    report: Path | None = None


def _manifest(scenario: Scenario, source: str, runs: int, seed: int) -> dict[str, Any]:
    return {"scenario": scenario.name, "file": source, "sha256": hashlib.sha256(scenario.text.encode()).hexdigest(),
            "seed": seed, "runs": runs}


def _check_manifest(folder: Path, wanted: dict[str, Any]) -> None:
    path = folder / MANIFEST
    try:
        found = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return
    except (OSError, ValueError) as exc:
        raise CampaignError(f"{path}: cannot be read ({exc}); remove the folder or pass another --logs") from None
    for key in ("sha256", "seed", "runs"):
        if found.get(key) != wanted[key]:
            what = "the scenario text" if key == "sha256" else key
            raise CampaignError(f"{path}: the campaign in this folder has another {what} ({found.get(key)!r}, now "
                                f"{wanted[key]!r}); allowed: --resume with the same scenario file, --seed and --runs, "
                                "or another --logs folder")


def _progress(stream: TextIO | None, done: int, total: int, failed: int, started: float, flown: int) -> None:
    if stream is None:
        return
    width = 24
    filled = width * done // max(total, 1)
    elapsed = time.monotonic() - started
    rate = flown / elapsed if elapsed > 0 and flown else 0.0
    eta = (total - done) / rate if rate > 0 else math.nan
    eta_text = "--:--" if not math.isfinite(eta) else time.strftime("%H:%M:%S", time.gmtime(eta))
    stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs, {failed} failed, "
                 f"{rate:.1f} runs/s, ETA {eta_text}  ")
    if done == total:
        stream.write("\n")
    stream.flush()


def run_campaign(path: str | Path, *, runs: int | None = None, seed: int | None = None, jobs: int | None = None,
                 executor: Executor | None = None, logs_dir: str | Path | None = None, resume: bool = False,
                 progress: TextIO | None = None, chunk: int | None = None, report: bool = True,
                 replay: bool = True) -> CampaignResult:
    """Fly a campaign of the scenario file ``path`` and write its records (and report).

    Parameters
    ----------
    path : path
        A scenario file with ``[dispersions]``.
    runs, seed : int, optional
        Override the file's number of runs and master seed.
    jobs : int, optional
        Workers (default: the executor's, else one per core). Without ``executor``, 1 flies in this
        process and more in a process pool.
    executor : concurrent.futures.Executor, optional
        Runs the tasks (:func:`fly_runs` calls); the caller keeps it.
    logs_dir : path, optional
        The campaign's folder (default ``logs/campaigns/<scenario name>``); locked while it runs.
    resume : bool
        Keep the records of an earlier, killed campaign in the folder and fly only the other runs;
        without it the folder's earlier records are removed.
    progress : text stream, optional
        Where the progress line (runs done, failures, ETA) goes.
    chunk : int, optional
        Runs per task (default :func:`chunk_size`).
    report : bool
        Write the report (statistics, pictures, the best, median and worst runs re-flown).
    replay : bool
        With the report: the re-flown runs' Rerun recordings too.

    Raises
    ------
    ScenarioError
        A bad file, or one without ``[dispersions]``.
    CampaignError
        ``resume`` into a folder of another campaign.
    ValueError
        ``runs``, ``seed``, ``jobs`` or ``chunk`` out of range.
    """
    from ..dispersions import MAX_RUNS

    scenario = campaign_scenario(path)
    dispersions = scenario.dispersions
    runs = dispersions.runs if runs is None else runs
    seed = dispersions.seed if seed is None else seed
    for name, value, low in (("runs", runs, 1), ("seed", seed, 0), ("jobs", jobs, 1), ("chunk", chunk, 1)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < low):
            raise ValueError(f"{name} must be a whole number >= {low}, got {value!r}")
    if runs > MAX_RUNS:
        raise ValueError(f"runs must be at most {MAX_RUNS}, got {runs}")
    jobs = jobs or getattr(executor, "_max_workers", None) or _dask_workers(executor) or os.cpu_count() or 1
    folder = Path(logs_dir) if logs_dir is not None else Path("logs") / "campaigns" / scenario.name
    folder.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    source = str(path)
    with logs_lock(folder):
        sweep_stale_temporary()  # what killed runs left in the temporary folder (no output of the user's)
        manifest = _manifest(scenario, source, runs, seed)
        parts = folder / PARTS
        if resume:
            _check_manifest(folder, manifest)
            for stale in parts.glob("*.partial"):  # a part being written when the campaign was killed
                stale.unlink(missing_ok=True)
        else:
            shutil.rmtree(parts, ignore_errors=True)
            (folder / CAMPAIGN_PARQUET).unlink(missing_ok=True)
        with atomic_output(folder / MANIFEST) as stream:
            stream.write((json.dumps(manifest, indent=2) + "\n").encode())
        done_rows = read_records(parts) if resume and parts.is_dir() else []
        done = {r["run"] for r in done_rows if r["run"] < runs}
        todo = [i for i in range(runs) if i not in done]
        size = chunk or chunk_size(len(todo), jobs)
        draw_columns = _draw_columns(scenario)
        failed = len({r["run"] for r in done_rows if r["run"] in done and str(r["status"]).startswith("failed")})
        interrupts.clear_stop()
        try:
            with interrupts.catch_stop_signals():
                flown, failed_now = _fly_all(scenario, source, todo, seed, size, jobs, executor, parts,
                                             draw_columns, progress, runs, len(done), failed)
            interrupted = interrupts.stop_signal()
        finally:
            interrupts.clear_stop()
        failed += failed_now
        table = report_path = None
        if interrupted is None:
            rows = [r for r in read_records(parts) if r["run"] < runs] if parts.is_dir() else []
            order = {v.name: k for k, v in enumerate(scenario.vehicles)}
            rows.sort(key=lambda r: (r["run"], order.get(r["vehicle"], len(order))))
            table = _write_parquet(_table(rows, draw_columns), folder / CAMPAIGN_PARQUET)
            if report:
                from ..reports.campaign_report import write_campaign_report

                report_path = write_campaign_report(scenario, rows, folder, seed=seed, replay=replay)
    return CampaignResult(scenario=scenario.name, folder=folder, table=table, runs=runs, seed=seed, flown=flown,
                          resumed=len(done), failed=failed, wall_time=time.monotonic() - started, jobs=jobs,
                          chunk=size, interrupted=interrupted, report=report_path)


def _dask_workers(executor: Executor | None) -> int | None:
    """The threads of a Dask client's executor's cluster (None for other executors)."""
    client = getattr(executor, "_client", None)
    if client is None or not hasattr(client, "nthreads"):
        return None
    return sum(client.nthreads().values()) or None


def _fly_all(scenario: Scenario, source: str, todo: Sequence[int], seed: int, size: int, jobs: int,
             executor: Executor | None, parts: Path, draw_columns: Sequence[str], progress: TextIO | None,
             total: int, done: int, failed: int) -> tuple[int, int]:
    """Submit the chunks of ``todo``, write each chunk's records as it returns; (runs flown, runs failed)."""
    flight = _Flight(scenario, source, seed, jobs, executor, parts, draw_columns, progress, total, done, failed)
    if flight.own:
        flight.executor = default_executor(min(jobs, max(1, math.ceil(len(todo) / size))))
    flight.queue = _chunks(todo, size)[::-1]
    try:
        flight.run()
    finally:
        flight.close()
    return flight.flown, flight.failed_now


class _Flight:
    """The tasks of one campaign in flight: what is queued, what is pending on which executor, the counts.

    A pool of this module's own (``own``) is stopped and replaced here; a caller's executor (a Dask
    cluster) is left to its caller: on a stop request its tasks are abandoned (``--resume`` flies
    their runs again).
    """

    def __init__(self, scenario: Scenario, source: str, seed: int, jobs: int, executor: Executor | None,
                 parts: Path, draw_columns: Sequence[str], progress: TextIO | None, total: int, done: int,
                 failed: int) -> None:
        self.scenario, self.source, self.seed, self.jobs = scenario, source, seed, jobs
        self.own = executor is None
        self.executor: Executor | None = executor
        self.parts, self.draw_columns, self.progress = parts, draw_columns, progress
        self.total, self.done, self.failed = total, done, failed
        self.queue: list[list[int]] = []  # chunks still to submit, the next one last
        self.pending: dict[Future[tuple[list[dict[str, Any]], list[int]]], list[int]] = {}
        self.flown = self.failed_now = 0
        self.started = time.monotonic()
        self.stopping = False

    def run(self) -> None:
        """Until every chunk is written, or a stop request has ended the flight."""
        _progress(self.progress, self.done, self.total, self.failed, self.started, 0)
        while True:
            if interrupts.stop_requested() and not self.stopping:
                self._stop()
            if self.stopping and not self.own:
                break
            while not self.stopping and self.queue and len(self.pending) < 2 * self.jobs:  # two per worker
                indices = self.queue.pop()
                self.pending[self.executor.submit(fly_runs, self.scenario.text, self.source, indices,
                                                  self.seed)] = indices
            if not self.pending:
                break
            finished, _ = wait(self.pending, timeout=_POLL, return_when=FIRST_COMPLETED)
            broken = False
            for future in finished:
                broken |= self._collect(future)
            if broken and not self.stopping:
                self._replace_pool()
        if self.stopping and self.progress is not None:
            self.progress.write("\n")

    def _stop(self) -> None:
        """Cancel what has not started; ask our own workers to stop flying (they return what they flew)."""
        self.stopping = True
        for future in [f for f in self.pending if f.cancel()]:
            del self.pending[future]
        if self.own:
            signal_workers(self.executor, interrupts.STOP_SIGNAL)

    def _collect(self, future: Future[tuple[list[dict[str, Any]], list[int]]]) -> bool:
        """Write a finished task's records; whether it found our own pool broken."""
        indices = self.pending.pop(future)
        broken = False
        try:
            rows, _ = future.result()
        except BrokenExecutor as exc:  # a worker died (a crash in JSBSim, out of memory, kill -9)
            if self.stopping:
                return False
            if self.own and len(indices) > 1:  # which run killed it is not known: each flown again alone
                self.queue.extend([i] for i in reversed(indices))
                return True
            rows = [row for index in indices for row in _failed_rows(self.scenario, index, exc, {})]
            broken = self.own
        except Exception as exc:  # noqa: BLE001 - e.g. an executor that could not send the task
            if self.stopping:
                return False
            rows = [row for index in indices for row in _failed_rows(self.scenario, index, exc, {})]
        if rows:
            first, last = rows[0]["run"], rows[-1]["run"]
            _write_parquet(_table(rows, self.draw_columns), self.parts / f"runs-{first:07d}-{last:07d}.parquet")
        ran = {r["run"] for r in rows}
        self.flown += len(ran)
        self.failed_now += len({r["run"] for r in rows if str(r["status"]).startswith("failed")})
        self.done += len(ran)
        _progress(self.progress, self.done, self.total, self.failed + self.failed_now, self.started, self.flown)
        return broken

    def _replace_pool(self) -> None:
        """Every task still in the broken pool fails: all its runs queued again, alone, on a new pool."""
        for future in wait(self.pending).done:
            self.queue.extend([i] for i in reversed(self.pending.pop(future)))
        self.executor.shutdown(wait=True, cancel_futures=True)
        self.executor = default_executor(self.jobs)

    def close(self) -> None:
        """Our own pool shut down (its workers killed if tasks are still pending: a stop that failed)."""
        if self.own and self.executor is not None:
            if self.pending:
                signal_workers(self.executor, signal.SIGKILL)
            self.executor.shutdown(wait=True, cancel_futures=True)

