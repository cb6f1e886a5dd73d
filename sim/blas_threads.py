"""One BLAS thread while planning: plans that do not depend on the machine they are made on.

The planners' iterates depend on the order in which BLAS sums: with two OpenBLAS threads, the
direct planner of two radars 10 km apart (tests/test_cli.py's ``TWO_RADARS``) converges, with one it
stops at a relative cost change of 5.5e-5 (cost 4.1210654e-13 against 4.1210659e-13). So the same
scenario was planned one way on a laptop (OpenBLAS takes every core), another in a Dask worker
(``distributed`` starts its workers with ``OPENBLAS_NUM_THREADS=1``), and as its caller's in a
process pool, whose forked workers inherit the caller's threads: a campaign's runs then differed
between backends. Everything :mod:`rosefly.sim` plans runs inside :func:`single_blas_thread`, and
the command line runs every command in it. The matrices are small: threads gain nothing (make sets
``OPENBLAS_NUM_THREADS=1`` for speed: collocation ran 10-40x slower threaded on a busy machine).
A caller of :mod:`rosefly.guidance`'s planners directly gets machine-independent plans the same way.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits

__all__ = ["single_blas_thread"]


def single_blas_thread() -> threadpool_limits:
    """A context manager limiting every loaded BLAS library to one thread; the caller's limits come
    back at its exit. Entering costs about 0.5 ms (threadpoolctl finds the loaded libraries)."""
    return threadpool_limits(limits=1, user_api="blas")
