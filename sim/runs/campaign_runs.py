"""Flying the runs of a campaign: one chunk of run indices, in the process (or Dask worker) given it.

A campaign (:mod:`rosefly.sim.runs.campaign`) plans its nominal scenario once, in its own process
(:func:`nominal_tasks`: every run flies those tasks, the dispersions move the world, not the plan),
and sends each worker the scenario's text, a chunk of run indices, the seed and the tasks. The
worker parses the text (the scenario's checks run again there, in milliseconds) and flies each run
of the chunk in its realised world (:func:`rosefly.sim.dispersions.realise`); a run that fails is a
failed record, the others go on. Nothing is cached between calls.
"""

from __future__ import annotations

import shutil
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

from ..logs.files import TEMPORARY_PREFIXES, lock_folder
from ..logs.status import Status
from ..logs.summary import RunRecord
from ..missions.task import VehicleTask
from ..scenario.loading import parse_scenario
from ..scenario.model import Scenario
from . import interrupts
from .replanning_value import is_replanning, replanning_value, variant_log_name

__all__ = ["fly_runs", "nominal_tasks", "failed_records"]


def nominal_tasks(scenario: Scenario) -> tuple[VehicleTask, ...] | None:
    """The tasks every run of ``scenario`` flies (:func:`rosefly.sim.missions.plan_scenario`), or None
    when they cannot be planned: then each run plans again and fails with the planner's error, which
    is every run's outcome."""
    from ..missions.plan import plan_scenario
    from ..scenario.terrain_table import check_paths

    try:
        tasks = plan_scenario(scenario)
        check_paths(scenario, tasks)  # a path below the terrain: every run refuses it, saying so
        return tasks
    except Exception:  # noqa: BLE001 - reported per run, by the run that plans again
        return None


def failed_records(scenario: Scenario, index: int, exc: BaseException | None,
                   draws: dict[str, float]) -> list[RunRecord]:
    """Run ``index`` failed with ``exc``: one failed record per vehicle."""
    return [RunRecord.failed(index, v.name, exc, draws) for v in scenario.vehicles]


def _fly_one(scenario: Scenario, index: int, seed: int, work: Path, logs_dir: Path | None,
             tasks: Sequence[VehicleTask] | None) -> list[RunRecord] | None:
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
                     tasks=tasks)
    except Exception as exc:  # noqa: BLE001 - any failure is this run's outcome; the campaign goes on
        return failed_records(scenario, index, exc, draws)
    if any(v.status == Status.INTERRUPTED for v in result.vehicles):
        return None
    extras: list[dict[str, float | None]] = [{} for _ in result.vehicles]
    if is_replanning(scenario) and tasks is not None:  # (a) and (c) in the same world: the value of re-planning
        def fly_variant(name: str, variant_tasks: tuple[VehicleTask, ...]):
            flown = fly(scenario, logs_dir=out, log_name=variant_log_name(scenario, index, name),
                        should_stop=interrupts.stop_requested, realisation=realisation, log=logs_dir is not None,
                        tasks=variant_tasks)
            if any(v.status == Status.INTERRUPTED for v in flown.vehicles):
                raise _Interrupted
            return flown.vehicles

        try:
            extras = replanning_value(scenario, tasks, result.vehicles, fly_variant, realisation.threats)
        except _Interrupted:
            return None
        except Exception as exc:  # noqa: BLE001 - a variant that fails leaves the fraction undefined, with why
            extras = [{"replanning_fraction": None} for _ in result.vehicles]
            warnings.warn(f"run {index}: the value of re-planning could not be flown: {type(exc).__name__}: {exc}",
                          RuntimeWarning, stacklevel=1)
    return [RunRecord.of_flight(index, v, draws, extra) for v, extra in zip(result.vehicles, extras)]


class _Interrupted(Exception):
    """A variant flight of a run stopped by a stop request: the run is not recorded (``--resume`` flies it)."""


def fly_runs(text: str, source: str, indices: Sequence[int], seed: int, logs_dir: str | None = None,
             tasks: Sequence[VehicleTask] | None = None,
             path: str | None = None) -> tuple[list[RunRecord], list[int]]:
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
    tasks : sequence of VehicleTask, optional
        What every run flies (:func:`nominal_tasks`); default: planned here, once for the chunk.
    path : str, optional
        The scenario file the text was read from: the files it names (``threats.file``, ``terrain.source``,
        a signature's table) are found relative to its folder, as when it was loaded, whatever the worker's
        working directory. Default: relative to the working directory.

    Returns
    -------
    (records, interrupted)
        The records (:class:`~rosefly.sim.logs.summary.RunRecord`) of the runs flown, and the runs not
        flown or stopped by a stop request (:mod:`rosefly.sim.runs.interrupts`).
    """
    scenario = parse_scenario(text, source=source, path=None if path is None else Path(path))
    if tasks is None:
        tasks = nominal_tasks(scenario)  # None again when it cannot be planned: each run fails with why
    records: list[RunRecord] = []
    stopped: list[int] = []
    work = Path(tempfile.mkdtemp(prefix=TEMPORARY_PREFIXES[1]))
    work_lock = lock_folder(work)  # held while the task flies: sweep_stale_temporary leaves it alone
    try:
        with interrupts.flying():
            for index in indices:
                if interrupts.stop_requested():
                    stopped.append(index)
                    continue
                got = _fly_one(scenario, index, seed, work, Path(logs_dir) if logs_dir else None, tasks)
                if got is None:
                    stopped.append(index)
                else:
                    records.extend(got)
    finally:
        shutil.rmtree(work, ignore_errors=True)
        work_lock.close()
    return records, stopped
