"""The one scheduler of batches and campaigns: submit tasks to an executor, collect them, stop on a signal.

A batch (:mod:`rosefly.sim.runs.batch`: a task per scenario file) and a campaign
(:mod:`rosefly.sim.runs.campaign`: a task per chunk of runs) hand :func:`run_tasks` the tasks still
to do (resume is theirs: they leave out what their folder already holds and say how much that was,
which the progress display starts from) and two callbacks, one for a task's result and one for a
task that failed to return one. :func:`run_tasks` does the rest:

* **Submit and collect**: at most ``per_worker`` tasks per worker are in the executor at once; the
  first to finish is collected first (``FIRST_COMPLETED``), its result handed to ``on_result``.
  A call the executor cannot make (its ``submit`` raises, or its future holds an exception) is
  handed to ``on_failure`` (:attr:`Why.ERROR`); the others go on.
* **A worker process dies** (``kill -9``, a crash in JSBSim) in a pool of the scheduler's own: every
  task still in the broken pool is a *suspect*; what did come back is kept, the pool is rebuilt, and
  each suspect is flown again: split in its parts when it has several (``split``: a campaign's chunk
  in its runs), else *alone*, nothing else in the pool beside it. A suspect whose worker dies when it
  flies alone is failed (:attr:`Why.WORKER_DIED`). A caller's executor cannot be rebuilt here: its
  tasks that died are failed (:attr:`Why.NOT_OURS`).
* **SIGINT or SIGTERM** (:mod:`rosefly.sim.runs.interrupts`): no task is submitted any more, those
  not started are cancelled, the workers of our own pool are told to stop their flights
  (:data:`~rosefly.sim.runs.interrupts.STOP_SIGNAL`; a flight stops at its next guidance tick and
  its task returns what it flew). A second signal, or :data:`STOP_GRACE` s without the tasks
  returning, kills our own workers (their tasks are failed as :attr:`Why.STOPPED`); the tasks still
  in a caller's executor, which cannot be stopped from here, are left to it after ``foreign_grace``
  s (:attr:`Why.ABANDONED`). :func:`run_tasks` returns the signal's name.

The progress display (:class:`Progress`) is tqdm's: units done of the total, rate and ETA, on a
stream that is a terminal only (nothing at all is written to a pipe, a file or a test's buffer).
"""

from __future__ import annotations

import enum
import os
import signal
import time
from collections import deque
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass
from typing import Any, TextIO

from tqdm import tqdm

from . import interrupts
from .executors import default_executor, signal_workers

__all__ = ["STOP_GRACE", "Task", "Why", "Tally", "Progress", "run_tasks"]

STOP_GRACE = 30.0
"""s the scheduler waits, after SIGINT/SIGTERM, for its running tasks to stop before killing their workers
(a flight stops at its next guidance tick, a few ms; planning and trim are not interrupted)."""

_POLL = 0.2  # s between looks at the stop flag while tasks run


@dataclass(frozen=True)
class Task:
    """One call of the scheduled function: ``fn(*args)``.

    Attributes
    ----------
    key : hashable
        What the caller knows the task by (a scenario file, a chunk's first run).
    args : tuple
        The call's arguments.
    units : int
        What it counts for in the progress display (a chunk's runs).
    label : str
        Shown beside the count when the task is done (a file's name).
    order : tuple of int
        Its place in the caller's order (suspects are flown again in it); set by :func:`run_tasks`.
    """

    key: Hashable
    args: tuple
    units: int = 1
    label: str = ""
    order: tuple[int, ...] = ()


class Why(enum.Enum):
    """Why a task returned no result (the ``why`` of ``on_failure``)."""

    ERROR = "error"
    """The executor could not make the call, or the call raised."""
    WORKER_DIED = "worker died"
    """Its worker process died when it flew alone in a pool of our own."""
    NOT_OURS = "not ours"
    """A worker of a caller's executor died: not retried (the executor cannot be rebuilt here)."""
    STOPPED = "stopped"
    """It failed after the stop request (its worker killed by the second signal, or after the grace time)."""
    ABANDONED = "abandoned"
    """Still running in a caller's executor when the scheduler stopped waiting for it (no exception)."""


@dataclass(frozen=True)
class Tally:
    """What a collected task adds to the progress display: units done, and how many of them failed."""

    done: int
    failed: int = 0


OnResult = Callable[[Task, Any], "Tally | None"]
OnFailure = Callable[[Task, "BaseException | None", Why], "Tally | None"]


class _Bar(tqdm):
    """tqdm without its monitor thread: no thread runs while a process pool forks its workers."""

    monitor_interval = 0


class Progress:
    """The progress display of a batch or a campaign: count, rate, ETA and failures, on a terminal only.

    Parameters
    ----------
    stream : text stream or None
        Where it goes (the command line passes stderr); None, or a stream that is not a terminal
        (a pipe, a file, a test's buffer): nothing is written.
    total : int
        Units in all.
    initial : int
        Units already done (resumed).
    failed : int
        Failures among those.
    unit : str
        What is counted (``"scenario"``, ``"run"``).

    Attributes
    ----------
    done, failed : int
        Units done so far (resumed ones included), and failures among them.
    shown : bool
        Whether anything is written (the stream is a terminal).
    """

    def __init__(self, stream: TextIO | None, total: int, *, initial: int = 0, failed: int = 0,
                 unit: str = "task") -> None:
        self.done, self.failed = initial, failed
        isatty = getattr(stream, "isatty", None)
        self.shown = stream is not None and callable(isatty) and bool(isatty())
        sized = self.shown and _columns(stream) > 0  # a terminal of no size (a bare pty): 80 by 24
        self._bar = _Bar(total=total, initial=initial, unit=unit, file=stream, disable=not self.shown,
                         dynamic_ncols=sized, ncols=None if sized else 80, nrows=None if sized else 24,
                         leave=True, smoothing=0.1, mininterval=0.2)
        self._show()

    def advance(self, tally: Tally, label: str = "") -> None:
        """Count ``tally`` in; ``label``: what was just done."""
        self.done += tally.done
        self.failed += tally.failed
        self._bar.update(tally.done)
        self._show(label)

    def tick(self) -> None:
        """Redraw (the elapsed time and ETA move while nothing finishes)."""
        self._bar.refresh()

    def _show(self, label: str = "") -> None:
        postfix = {"failed": self.failed}
        if label:
            postfix["last"] = label[:40]
        self._bar.set_postfix(postfix, refresh=True)

    def close(self) -> None:
        """End the display's line (short of its total when interrupted)."""
        self._bar.close()


def _columns(stream: TextIO) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


class _Signals:
    """The stop signals received (counted in the handler: nothing more is safe there)."""

    def __init__(self) -> None:
        self.count = 0

    def __call__(self, signum: int) -> None:
        self.count += 1


def run_tasks(tasks: Sequence[Task], fn: Callable[..., Any], *, on_result: OnResult, on_failure: OnFailure,
              jobs: int, executor: Executor | None = None, progress: Progress | None = None, per_worker: int = 1,
              split: Callable[[Task], Sequence[Task]] | None = None, foreign_grace: float = STOP_GRACE) -> str | None:
    """Run ``fn(*task.args)`` for every task until all came back or a signal stopped them (module docstring).

    Parameters
    ----------
    tasks : sequence of Task
        In the caller's order.
    fn : callable
        What runs a task; must be picklable for a process pool or a cluster.
    on_result : callable
        ``on_result(task, result)``, for each task that returned; gives the :class:`Tally` to count
        (None: nothing).
    on_failure : callable
        ``on_failure(task, exception or None, why)``, for each task that did not (:class:`Why`).
    jobs : int
        Workers (>= 1).
    executor : concurrent.futures.Executor, optional
        The caller's (kept open); default :func:`~rosefly.sim.runs.executors.default_executor` of
        ``min(jobs, tasks)`` workers, rebuilt when a worker dies and shut down at the end.
    progress : Progress, optional
        Advanced by each tally.
    per_worker : int
        Tasks in the executor at once per worker (two keep a worker busy while a result comes back).
    split : callable, optional
        The parts of a suspect task (a task that returns itself alone is flown alone).
    foreign_grace : float
        s after a stop request before the tasks still in a caller's executor are abandoned.

    Returns
    -------
    str or None
        The signal that stopped the tasks (``"SIGINT"``, ``"SIGTERM"``), or None.
    """
    signals = _Signals()
    interrupts.clear_stop()
    try:
        with interrupts.catch_stop_signals(signals):
            _Run(tasks, fn, on_result, on_failure, jobs, executor, progress, per_worker, split, foreign_grace,
                 signals).run()
        return interrupts.stop_signal()
    finally:
        interrupts.clear_stop()
        if progress is not None:
            progress.close()


class _Run:
    """The state of one :func:`run_tasks`: what is queued, suspected, pending on which executor."""

    def __init__(self, tasks: Sequence[Task], fn: Callable[..., Any], on_result: OnResult, on_failure: OnFailure,
                 jobs: int, executor: Executor | None, progress: Progress | None, per_worker: int,
                 split: Callable[[Task], Sequence[Task]] | None, foreign_grace: float, signals: _Signals) -> None:
        self.fn, self.on_result, self.on_failure, self.progress = fn, on_result, on_failure, progress
        self.split, self.foreign_grace, self.signals = split, foreign_grace, signals
        self.jobs, self.limit = jobs, max(1, jobs * per_worker)
        self.queue = deque(Task(t.key, t.args, t.units, t.label, (i,)) for i, t in enumerate(tasks))
        self.suspects: deque[Task] = deque()  # flown again alone, one at a time
        self.pending: dict[Future[Any], tuple[Task, bool]] = {}  # future -> (task, flown alone)
        self.own = executor is None
        self.executor = self._new_pool() if self.own else executor
        self.stopping_since: float | None = None

    def _new_pool(self) -> Executor:
        return default_executor(max(1, min(self.jobs, len(self.queue) + len(self.suspects))))

    def run(self) -> None:
        try:
            while self._step():
                done, _ = wait(self.pending, timeout=_POLL, return_when=FIRST_COMPLETED)
                broken = False
                for future in done:
                    broken |= self._collect(future)
                if broken and self.stopping_since is None:
                    self._rebuild()
                if self.progress is not None:
                    self.progress.tick()
        finally:
            if self.own:
                if self.pending:  # left by an exception or a failed stop: nothing outlives the run
                    signal_workers(self.executor, signal.SIGKILL)
                self.executor.shutdown(wait=True, cancel_futures=True)

    def _step(self) -> bool:
        """Look at the stop flag, submit what may be; whether anything is pending."""
        if interrupts.stop_requested():
            self._stop()
            if self.pending and (self.signals.count > 1 or
                                 time.monotonic() - self.stopping_since >= (self.foreign_grace if not self.own
                                                                             else STOP_GRACE)):
                if not self.own:  # a caller's executor's tasks cannot be stopped from here: left to it
                    for future, (task, _) in list(self.pending.items()):
                        del self.pending[future]
                        self._count(task, self.on_failure(task, None, Why.ABANDONED))
                    return False
                signal_workers(self.executor, signal.SIGKILL)
        elif self.suspects or any(alone for _, alone in self.pending.values()):
            if not self.pending:
                self._submit(self.suspects.popleft(), alone=True)
        else:
            while self.queue and len(self.pending) < self.limit:
                self._submit(self.queue.popleft(), alone=False)
        return bool(self.pending)

    def _stop(self) -> None:
        """At the first look after the signal: cancel what has not started, tell our workers to stop."""
        if self.stopping_since is not None:
            return
        self.stopping_since = time.monotonic()
        for future in [f for f in self.pending if f.cancel()]:
            del self.pending[future]
        if self.own:  # a caller's pool's workers do not handle the signal: it would kill them
            signal_workers(self.executor, interrupts.STOP_SIGNAL)

    def _submit(self, task: Task, alone: bool) -> None:
        try:
            future = self.executor.submit(self.fn, *task.args)
        except Exception as exc:  # noqa: BLE001 - handled as the call's failure, as a future would hold it
            future = Future()
            future.set_exception(exc)
        self.pending[future] = (task, alone)

    def _collect(self, future: Future[Any]) -> bool:
        """Hand a finished task to its callback; whether it found our own pool broken."""
        task, alone = self.pending.pop(future)
        try:
            result = future.result()
        except BrokenExecutor as exc:  # a worker died (a crash in JSBSim, out of memory, kill -9)
            if self.stopping_since is not None:
                self._count(task, self.on_failure(task, exc, Why.STOPPED))
            elif self.own and not alone:
                self.suspects.append(task)
                return True
            else:
                self._count(task, self.on_failure(task, exc, Why.WORKER_DIED if self.own else Why.NOT_OURS))
            return self.own
        except Exception as exc:  # noqa: BLE001 - e.g. an executor that could not send the call
            why = Why.ERROR if self.stopping_since is None else Why.STOPPED
            self._count(task, self.on_failure(task, exc, why))
            return False
        self._count(task, self.on_result(task, result))
        return False

    def _rebuild(self) -> None:
        """Every task still in the broken pool fails: collected, the pool replaced, the suspects sorted."""
        for future in wait(self.pending).done:
            task, _ = self.pending.pop(future)
            try:
                result = future.result()
            except Exception:  # noqa: BLE001 - it went down with the pool
                self.suspects.append(task)
            else:
                self._count(task, self.on_result(task, result))
        alone: list[Task] = []
        parts: list[Task] = []
        for task in sorted(self.suspects, key=lambda t: t.order):
            pieces = list(self.split(task)) if self.split is not None else [task]
            if len(pieces) > 1:
                parts.extend(Task(p.key, p.args, p.units, p.label, task.order + (j,)) for j, p in enumerate(pieces))
            else:
                alone.append(task)
        self.suspects = deque(alone)
        self.queue.extendleft(reversed(parts))
        self.executor.shutdown(wait=True, cancel_futures=True)
        self.executor = self._new_pool()

    def _count(self, task: Task, tally: Tally | None) -> None:
        if tally is not None and self.progress is not None:
            self.progress.advance(tally, task.label)
