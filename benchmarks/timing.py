"""Timing shared by the benchmarks: the best of a few repeats, measured in this run."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TypeVar

__all__ = ["best_of", "best_time"]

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
