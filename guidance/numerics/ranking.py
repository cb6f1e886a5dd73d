"""Choosing among candidates by cost, with ties broken by a rule rather than by rounding.

Planners pick the cheapest of several candidates: initial guesses on both sides of a threat, the
direct method's families, the global planner's homotopy classes, minimax's worst threat. On a
symmetric problem two candidates are mirror images whose costs differ only in their last bits,
and those bits change with the BLAS kernel and the thread count: comparing them exactly made the
plan (which side, which threat first) depend on the machine. Here costs within a relative
:data:`TIE_TOLERANCE` of each other are a tie, decided by a key each caller documents (by default
the candidate given first).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

__all__ = ["TIE_TOLERANCE", "cheapest", "cheapest_first"]

T = TypeVar("T")

TIE_TOLERANCE = 1e-9
"""Relative cost difference below which two candidates tie (far above a BLAS sum's rounding,
about 1e-15 relative, and below every solver tolerance that separates distinct optima)."""


def _ties(best: float, other: float) -> bool:
    """True when ``other`` is within :data:`TIE_TOLERANCE` (relative) above ``best`` (an infinite
    ``best`` ties only with itself)."""
    if math.isinf(best):
        return other == best
    return other <= best + TIE_TOLERANCE * abs(best)


def cheapest_first(items: Iterable[T], cost: Callable[[T], float],
                   tiebreak: Callable[[T], Any] | None = None) -> list[T]:
    """``items`` ordered by ``cost``, ties broken by ``tiebreak``.

    Parameters
    ----------
    items : iterable
        The candidates.
    cost : callable
        A candidate's cost (any unit; lower is better; infinite allowed, NaN refused with a
        ValueError).
    tiebreak : callable, optional
        A sortable key; among the candidates whose costs are within :data:`TIE_TOLERANCE` of the
        cheapest remaining one, the least key comes first. Default: the order given (the
        lower index wins).

    Returns
    -------
    list
        Cheapest first. Each position holds the least key among the candidates that tie with
        the cheapest of those not yet placed, so the order does not change when rounding moves
        a tied cost by a few ulps.
    """
    remaining = [(float(cost(item)), index, item) for index, item in enumerate(items)]
    for value, index, _ in remaining:
        if math.isnan(value):
            raise ValueError(f"candidate {index} has a NaN cost: it cannot be ranked")
    key = (lambda entry: entry[1]) if tiebreak is None else (lambda entry: (tiebreak(entry[2]), entry[1]))
    ordered: list[T] = []
    while remaining:
        best = min(c for c, _, _ in remaining)
        winner = min((entry for entry in remaining if _ties(best, entry[0])), key=key)
        remaining = [entry for entry in remaining if entry[1] != winner[1]]
        ordered.append(winner[2])
    return ordered


def cheapest(items: Iterable[T], cost: Callable[[T], float], tiebreak: Callable[[T], Any] | None = None) -> T:
    """The first of :func:`cheapest_first` (``items`` must not be empty)."""
    ordered = cheapest_first(items, cost, tiebreak)
    if not ordered:
        raise ValueError("cheapest() of no candidates")
    return ordered[0]
