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

import contextlib
import logging
import os
import re
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any, TypeVar

__all__ = ["InlineExecutor", "default_executor", "worker_pids", "signal_workers", "dask_executor", "LOCAL_SCHEDULER",
           "SchedulerError"]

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



def signal_workers(executor: Executor, signum: int) -> None:
    """Send ``signum`` to a process pool's live workers (to none for other executors).

    A worker that exits between the listing and the signal is skipped.
    """
    for pid in worker_pids(executor):
        try:
            os.kill(pid, signum)
        except ProcessLookupError:
            pass

LOCAL_SCHEDULER = "local"
"""The ``--scheduler`` value that starts a Dask ``LocalCluster`` on this machine."""


class SchedulerError(ValueError):
    """A Dask scheduler that cannot be used: a malformed address, or one that does not answer."""


@contextlib.contextmanager
def dask_executor(scheduler: str, workers: int | None = None, timeout: float = 30.0) -> Iterator[Executor]:
    """A :class:`concurrent.futures.Executor` on a Dask ``distributed`` cluster, closed when the block ends.

    Parameters
    ----------
    scheduler : str
        ``"local"``: a ``LocalCluster`` of ``workers`` worker processes (default one per core), one
        thread each (JSBSim holds the GIL: threads would not fly in parallel), its HTTP server on a free port; or the
        address of a running scheduler, ``tcp://HOST:PORT`` (``dask scheduler``, with workers started
        by ``dask worker tcp://HOST:PORT --nthreads 1``).
    workers : int, optional
        Worker processes of a local cluster (ignored for an address).
    timeout : float
        s to wait for the scheduler to answer.

    Yields
    ------
    concurrent.futures.Executor
        ``Client.get_executor(pure=False)``: every submission runs (the same arguments twice are two
        tasks). Its ``_client`` is the ``distributed.Client``.

    Raises
    ------
    SchedulerError
        An address that is not ``tcp://HOST:PORT`` (or ``local``), or a scheduler that does not answer.
    """
    from distributed import Client, LocalCluster

    cluster = None
    if scheduler == LOCAL_SCHEDULER:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
        address: Any = cluster
    else:
        if not re.fullmatch(r"(tcp|tls|ws|wss|inproc)://[^\s/]+(:\d+)?", scheduler):
            cluster_note = "'local' (a LocalCluster on this machine) or a scheduler address such as tcp://10.0.0.5:8786"
            raise SchedulerError(f"--scheduler {scheduler!r}: not a scheduler address; allowed: {cluster_note}")
        address = scheduler
    try:
        try:
            client = Client(address, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise SchedulerError(f"--scheduler {scheduler!r}: the scheduler does not answer ({exc}); start one with "
                                 "`dask scheduler` and workers with `dask worker ADDRESS --nthreads 1`") from None
        try:
            yield client.get_executor(pure=False)  # its _client is the Client (distributed's ClientExecutor)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()
