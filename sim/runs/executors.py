"""Executors that fly a batch's scenarios: a process pool by default, or the calling thread.

:func:`rosefly.sim.runs.batch.run_batch` takes any :class:`concurrent.futures.Executor` (a thread pool, a
cluster's executor); this module holds the default choice. Flights in threads share one
interpreter and gain little (two flights in two threads took 0.85 of their time one after the
other), so the default is one worker process per job, and the calling thread itself for one job
(no process to start, and a failure's traceback points into this process).

The pool's workers are set up by :func:`rosefly.sim.runs.interrupts.worker_init`: they ignore SIGINT,
stop their flight on :data:`rosefly.sim.runs.interrupts.STOP_SIGNAL`, and die with the batch's process.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any, TypeVar

__all__ = ["InlineExecutor", "default_executor", "worker_pids"]

T = TypeVar("T")


class InlineExecutor(Executor):
    """Runs each submitted call at once, in the calling thread; its future is already done."""

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> Future[T]:
        """Call ``fn(*args, **kwargs)`` now; its result or exception is the returned future's."""
        future: Future[T] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - the future carries it, as a pool's would
            future.set_exception(exc)
        return future


def default_executor(jobs: int) -> Executor:
    """The executor of a batch of ``jobs`` flights at once (>= 1): inline for 1, else a process pool."""
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs!r}")
    if jobs == 1:
        return InlineExecutor()
    from .interrupts import worker_init

    return ProcessPoolExecutor(max_workers=jobs, initializer=worker_init, initargs=(os.getpid(),))


def worker_pids(executor: Executor) -> list[int]:
    """The process ids of a process pool's live workers (none for other executors)."""
    # The standard library's pool keeps its processes in _processes (no public attribute for them).
    processes = getattr(executor, "_processes", None) or {}
    return [p.pid for p in list(processes.values()) if p.pid is not None and p.is_alive()]
