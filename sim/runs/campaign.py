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

The chunks are scheduled as a batch's scenarios are (:mod:`rosefly.sim.runs.scheduler`): when a worker of
the campaign's own pool dies, every chunk in the broken pool is flown again run by run, and a run whose
worker dies when it flies alone is failed. A record is a :class:`rosefly.sim.logs.summary.RunRecord` (the
summary's :class:`~rosefly.sim.logs.summary.VehicleRecord` with the run's index, error and draws), a row
of the Parquet files its :meth:`~rosefly.sim.logs.summary.RunRecord.to_row`.

A run that raises (a trim failure, a wind the aircraft cannot fly) is recorded with status
``failed: <cause>`` and the exception in ``error``; a run stopped by SIGINT/SIGTERM is not recorded,
so ``--resume`` flies it again. Records hold no timing: the same (scenario, seed, run) gives the same
row whatever the executor, the number of workers or the chunking (``tests/test_campaign.py``).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import shutil
import time
from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ..logs.files import atomic_output, sweep_stale_temporary
from ..logs.status import Status
from ..logs.summary import RUN_EXTRAS, RUN_FIELDS, RUN_NUMBERS, RunRecord
from ..scenario import Scenario, ScenarioError, load_scenario
from .lock import logs_lock
from .campaign_runs import failed_records, fly_runs, nominal_tasks
from .scheduler import Progress, Tally, Task, Why, run_tasks

__all__ = ["CampaignError", "CampaignResult", "RECORD_FIELDS", "CAMPAIGN_PARQUET", "fly_runs", "run_campaign",
           "read_records", "read_run_records", "chunk_size", "campaign_scenario"]

CAMPAIGN_PARQUET = "campaign.parquet"
MANIFEST = "campaign.json"
PARTS = "parts"

RECORD_FIELDS = RUN_FIELDS
"""The columns every campaign record has, in order; the dispersion draws follow (``draw.<quantity>``)."""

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


def chunk_size(runs: int, workers: int) -> int:
    """Runs per task: about eight tasks per worker (an even load at the end), at most :data:`MAX_CHUNK`."""
    return max(1, min(MAX_CHUNK, math.ceil(runs / (8 * max(1, workers)))))


def _chunks(indices: Sequence[int], size: int) -> list[list[int]]:
    return [list(indices[i:i + size]) for i in range(0, len(indices), size)]


# --- the records on disk ---------------------------------------------------------------------------

def _table(records: Sequence[RunRecord], draw_columns: Sequence[str]) -> Any:
    """A pyarrow table of ``records``: the record fields, the detection meter's numbers when the flights
    reported them (:data:`~rosefly.sim.logs.summary.RUN_SENSED`) and a re-planning campaign's numbers
    (:data:`~rosefly.sim.logs.summary.RUN_REPLANNING`), then the draw columns (float64, null
    where not drawn)."""
    import pyarrow as pa

    rows = [r.to_row() for r in records]
    columns: dict[str, Any] = {"run": pa.array([r["run"] for r in rows], pa.int64())}
    for name in ("vehicle", "status", "error", "method", "guidance_law"):
        columns[name] = pa.array([r[name] for r in rows], pa.string())
    sensed = [name for name in RUN_EXTRAS if any(name in r.vehicle.extra for r in records)]
    for name in (*RUN_NUMBERS, *sensed, *draw_columns):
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
    """The rows of a campaign's Parquet file (or a folder of parts), as dicts (see :func:`read_run_records`)."""
    import pyarrow.parquet as pq

    path = Path(path)
    files = sorted(path.glob("*.parquet")) if path.is_dir() else [path]
    rows: list[dict[str, Any]] = []
    for f in files:
        rows.extend(pq.read_table(f).to_pylist())
    return rows


def read_run_records(path: str | Path) -> list[RunRecord]:
    """The records of a campaign's Parquet file (or a folder of parts)."""
    return [RunRecord.from_row(row) for row in read_records(path)]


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
        done_records = read_run_records(parts) if resume and parts.is_dir() else []
        done = {r.run for r in done_records if r.run < runs}
        todo = [i for i in range(runs) if i not in done]
        size = chunk or chunk_size(len(todo), jobs)
        draw_columns = _draw_columns(scenario)
        failed = len({r.run for r in done_records if r.run in done and _is_failure(r)})
        flight = _Flight(scenario, source, seed, parts, draw_columns)
        interrupted = run_tasks(flight.tasks(todo, size), fly_runs, on_result=flight.on_result,
                                on_failure=flight.on_failure, jobs=jobs, executor=executor, per_worker=2,
                                split=flight.split, foreign_grace=0.0,
                                progress=Progress(progress, runs, initial=len(done), failed=failed, unit="run"))
        flown, failed = flight.flown, failed + flight.failed
        table = report_path = None
        if interrupted is None:
            records = [r for r in read_run_records(parts) if r.run < runs] if parts.is_dir() else []
            order = {v.name: k for k, v in enumerate(scenario.vehicles)}
            records.sort(key=lambda r: (r.run, order.get(r.vehicle.name, len(order))))
            table = _write_parquet(_table(records, draw_columns), folder / CAMPAIGN_PARQUET)
            if report:
                from ..reports.campaign_report import ranked_runs, write_campaign_report
                from .ranked import fly_ranked_runs

                flown_again = fly_ranked_runs(scenario, records, ranked_runs(records), seed, folder, replay)
                report_path = write_campaign_report(scenario, records, folder, seed=seed, ranked=flown_again)
    return CampaignResult(scenario=scenario.name, folder=folder, table=table, runs=runs, seed=seed, flown=flown,
                          resumed=len(done), failed=failed, wall_time=time.monotonic() - started, jobs=jobs,
                          chunk=size, interrupted=interrupted, report=report_path)


def _dask_workers(executor: Executor | None) -> int | None:
    """The threads of a Dask client's executor's cluster (None for other executors)."""
    client = getattr(executor, "_client", None)
    if client is None or not hasattr(client, "nthreads"):
        return None
    return sum(client.nthreads().values()) or None


def _is_failure(record: RunRecord) -> bool:
    return Status.of(record.vehicle.status) is Status.FAILED


class _Flight:
    """The tasks of one campaign (chunks of runs, :func:`fly_runs` calls) and what came back of them.

    Each chunk's records are written to ``parts/`` as soon as it returns; a chunk that did not come
    back is failed (its worker died flying it alone, or the executor could not run it), unless the
    campaign was stopped: then its runs are not recorded and ``--resume`` flies them again.
    """

    def __init__(self, scenario: Scenario, source: str, seed: int, parts: Path, draw_columns: Sequence[str]) -> None:
        self.scenario, self.source, self.seed, self.parts, self.draw_columns = scenario, source, seed, parts, draw_columns
        self.flown = self.failed = 0
        self.tasks_flown = nominal_tasks(scenario)

    def _task(self, indices: Sequence[int]) -> Task:
        path = None if self.scenario.path is None else str(Path(self.scenario.path).resolve())
        return Task(indices[0], (self.scenario.text, self.source, list(indices), self.seed, None, self.tasks_flown,
                                 path),
                    units=len(indices))

    def tasks(self, todo: Sequence[int], size: int) -> list[Task]:
        """The chunks of ``todo``, ``size`` runs each."""
        return [self._task(chunk) for chunk in _chunks(todo, size)]

    def split(self, task: Task) -> list[Task]:
        """A chunk that was in a broken pool, in its runs (which run killed the worker is not known)."""
        return [self._task([index]) for index in task.args[2]]

    def on_result(self, task: Task, result: tuple[list[RunRecord], list[int]]) -> Tally:
        return self._write(result[0])

    def on_failure(self, task: Task, exc: BaseException | None, why: Why) -> Tally | None:
        if why in (Why.STOPPED, Why.ABANDONED):
            return None
        return self._write([r for index in task.args[2] for r in failed_records(self.scenario, index, exc, {})])

    def _write(self, records: Sequence[RunRecord]) -> Tally:
        if records:
            first, last = records[0].run, records[-1].run
            _write_parquet(_table(records, self.draw_columns), self.parts / f"runs-{first:07d}-{last:07d}.parquet")
        ran = {r.run for r in records}
        failed = len({r.run for r in records if _is_failure(r)})
        self.flown += len(ran)
        self.failed += failed
        return Tally(len(ran), failed)
