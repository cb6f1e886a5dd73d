"""One BLAS thread while planning: plans that do not depend on the threads their caller runs.

The planners' iterates depend on the order in which BLAS sums: with two OpenBLAS threads, the
direct planner of two radars 10 km apart converged where with one it stopped at a relative cost
change of 5.5e-5 (cost 4.1210654e-13 against 4.1210659e-13), and the global planner's candidates of
an eight-radar field differed in their last bits. So the same problem was planned one way on a
laptop (OpenBLAS takes every core), another in a Dask worker (``distributed`` starts its workers
with ``OPENBLAS_NUM_THREADS=1``), and as its caller's in a process pool, whose forked workers
inherit the caller's threads. The public planners (:func:`rosefly.guidance.plan`, and
``plan_direct``, ``solve_direct``, ``plan_along``, ``plan_global``, ``plan_constrained``,
``plan_extremal``, ``solve_extremal``, ``plan_minimax`` called directly) run inside
:func:`single_blas_thread`, as do a scenario's plans (:func:`rosefly.sim.scenario.plan_vehicle`,
the rendezvous of :mod:`rosefly.sim.rendezvous_mission`). The matrices are small: threads gain
nothing (make sets ``OPENBLAS_NUM_THREADS=1`` for speed: collocation ran 10-40x slower threaded on
a busy machine).

BLAS thread limits are the process's, not a thread's: nested and concurrent holders share one
limit, set when the first enters (about 0.5 ms; a nested plan only counts); the caller's limits
come back when the last leaves. OpenBLAS 0.3.31 ignores a limit set from another thread once the
main thread has set one (measured: a thread's one-thread limit left the direct planner converging
as with two), so the limit is sure in a main thread: the command line's, a process pool worker's.
A Dask worker plans in a thread, with the one BLAS thread ``distributed`` gives its workers.
Two limitations follow from the same fact (measured): when a worker thread is the last holder to
leave, its restore is ignored and the process stays at one BLAS thread; when a worker thread
entered first, a main thread planning at the same time runs with the caller's threads. Plans made
concurrently from threads are therefore only sure when the process runs one BLAS thread anyway
(``OPENBLAS_NUM_THREADS=1``, as ``make`` and Dask workers set it). A BLAS
library loaded while a limit is held keeps its own threads; :mod:`rosefly.guidance` imports SciPy's
optimisers at import, so a plan loads none.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

from threadpoolctl import threadpool_limits

__all__ = ["single_blas_thread"]

_LOCK = threading.Lock()
_holders = 0  # threads inside single_blas_thread
_limits: threadpool_limits | None = None  # the limit they hold, and the caller's limits to restore


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """Hold every loaded BLAS library at one thread while inside (nesting and threads share one hold).

    The first to enter sets the limit (threadpoolctl finds the loaded libraries: about 0.5 ms); the
    last to leave gives the limits back that were in force when the first entered.
    """
    global _holders, _limits
    with _LOCK:
        if _holders == 0:
            _limits = threadpool_limits(limits=1, user_api="blas")
        _holders += 1
    try:
        yield
    finally:
        with _LOCK:
            _holders -= 1
            if _holders == 0:
                _limits.restore_original_limits()
                _limits = None
