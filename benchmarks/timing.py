"""Timing shared by the benchmarks: the best of a few repeats, measured in this run, and how far the
median of a few noisy pairs can be trusted."""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Sequence
from typing import TypeVar

from scipy.stats import binom

__all__ = ["best_of", "best_time", "cpu_of", "cpu_time", "median_interval"]

T = TypeVar("T")


def best_of(function: Callable[[], T], repeats: int = 3) -> tuple[float, T]:
    """Shortest wall time of ``repeats`` calls (s) and the last call's result."""
    best, value = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - start)
    return best, value  # type: ignore[return-value]


def best_time(function: Callable[[], object], repeats: int = 3) -> float:
    """Shortest wall time of ``repeats`` calls, s."""
    return best_of(function, repeats)[0]


def cpu_of(function: Callable[[], T]) -> tuple[float, T]:
    """CPU time of one call (s, ``time.process_time``: this process's, whatever else the machine runs) and its result."""
    start = time.process_time()
    value = function()
    return time.process_time() - start, value


def cpu_time(function: Callable[[], object]) -> float:
    """CPU time of one call, s."""
    return cpu_of(function)[0]


def median_interval(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float] | None:
    """Distribution-free confidence interval of the median of independent samples.

    The interval between the ``k``-th smallest and the ``k``-th largest sample covers the true
    median with probability ``1 - 2 P(B < k)``, ``B`` binomial ``(n, 1/2)``, whatever the
    distribution (continuous); ``k`` is the largest rank that keeps that coverage at least
    ``confidence``. What a benchmark's median of interleaved pairs is worth on a noisy machine.

    Parameters
    ----------
    values : sequence of float
        The samples (e.g. one ratio per interleaved pair).
    confidence : float
        Least coverage wanted, in (0, 1).

    Returns
    -------
    (low, high, coverage) or None
        The interval and its coverage (exact for a continuous distribution, a lower bound with
        ties); None when too few samples give that confidence (at 0.95, fewer than 6).

    Raises
    ------
    ValueError
        A NaN among the values (it has no rank), or a confidence outside (0, 1).
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    ordered = sorted(values)
    if any(math.isnan(v) for v in ordered):
        raise ValueError(f"the values to take a median of include NaN: {ordered}")
    rank = _median_rank(len(ordered), confidence)
    if rank is None:
        return None
    k, coverage = rank
    return ordered[k - 1], ordered[len(ordered) - k], coverage


@functools.lru_cache(maxsize=64)
def _median_rank(n: int, confidence: float) -> tuple[int, float] | None:
    """The rank ``k`` of :func:`median_interval` for ``n`` samples, and its coverage (None: none)."""
    best = None
    for k in range(1, n // 2 + 1):
        coverage = 1.0 - 2.0 * float(binom.cdf(k - 1, n, 0.5))
        if coverage < confidence:
            break
        best = (k, coverage)
    return best
