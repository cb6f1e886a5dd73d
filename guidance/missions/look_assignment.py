"""Which vehicle takes which look, and which offsets: branch and bound for cooperative classification (Sec. 7.6).

The cooperative mission (:func:`rosefly.guidance.missions.classification.plan_cooperative`) chooses a
common approach course ``psi``, a sequence of offsets (look ``k`` at ``psi + o_k``, ``o_0 = 0``,
each step one of the four changes of Fig. 7.23) and an assignment of the ``n`` vehicles to the
looks, to minimise the time of the last look. Enumerating them all is ``4**(n-1) * n!`` candidates,
each with a grid over ``psi`` and a polish: 4 vehicles took over a minute, 7 did not return.

This module finds, without enumerating them, every candidate (offset sequence and assignment) whose
polished last-look time could be the least, so that the caller polishes only those:

* each vehicle's look times are tabulated once per distinct offset (``o = M delta + E pi``: at most
  ``2 (2n - 1)`` of them) on the ``psi`` grid;
* a depth-first search assigns looks in order, choosing for look ``k`` its change and its vehicle
  together; a partial candidate's bound, at each ``psi`` of the grid, is the larger of the latest
  look assigned so far and, for every vehicle still free, its earliest look at any offset still
  reachable; the ``psi`` where the bound exceeds the best candidate's time so far (plus a slack,
  below) are dropped, and the candidate with them;
* the children are tried best bound first, so that a good candidate, and so a tight bound, is
  found early.

The slack covers what the grid does not see: the caller's golden-section polish searches
``+-2 pi / grid`` about a candidate's grid minimum and can lower it by at most the look time's
slope times that width. The slope is measured on the tables (the steepest grid step of any
vehicle, doubled); a candidate whose grid minimum, less that slack, exceeds the best grid minimum
found is one the polish cannot make the best. With ``every_tie`` the candidates returned include
every one that the exhaustive search would rank first (exponentially many as ``n`` grows: when one
vehicle's look is the last, the others' choices all tie); without it, the search keeps only the
least grid minimum, cutting a branch as soon as its bound reaches the best so far, and the polished
result is within the slack of the exhaustive optimum (equal to 1e-12 in the tests).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_VEHICLES", "GridCandidate", "search_looks"]

MAX_VEHICLES = 10
"""The most vehicles the search takes (the tree has ``4**(n-1) n!`` leaves; benchmarks/bench_cooperative.py)."""


@dataclass(frozen=True)
class GridCandidate:
    """A candidate that could be the best once polished.

    Attributes
    ----------
    changes : tuple of int
        Index into the four changes of Fig. 7.23 of each step between consecutive looks, length n - 1.
    assignment : tuple of int
        The vehicle taking each look, in look order (a permutation of ``range(n)``).
    grid_time : float
        Least over the ``psi`` grid of the last look's time, s.
    lower : float
        What the polish about that minimum (``+-2`` grid steps) can lower it to at most, s: on each
        grid step the mean of its ends less the steepest step of any look there.
    """

    changes: tuple[int, ...]
    assignment: tuple[int, ...]
    grid_time: float
    lower: float


# Each change of Fig. 7.23 (delta, -delta, pi + delta, pi - delta) as (step in M, step in E) of o = M delta + E pi.
_STEPS = ((1, 0), (-1, 0), (1, 1), (-1, 1))


def search_looks(n: int, times: Callable[[int, np.ndarray], np.ndarray], changes: Sequence[float],
                 psi: np.ndarray, *, every_tie: bool = True) -> tuple[list[GridCandidate], float]:
    """Every offset sequence and assignment that could minimise the last look's time after the polish.

    Parameters
    ----------
    n : int
        Number of vehicles (= looks), 1 <= n <= :data:`MAX_VEHICLES`.
    times : callable
        ``times(vehicle, courses)``: that vehicle's look times (s) along an array of approach courses (rad).
    changes : sequence of float
        The four changes of course between consecutive looks, ``approach_offsets(delta)``, rad.
    psi : numpy.ndarray, shape (grid,)
        The common approach courses sampled, rad, evenly spaced over one turn.
    every_tie : bool
        True: every candidate the polish could make the best (within ``slack`` of the least grid
        minimum), as the exhaustive search would rank them; their number grows exponentially with
        ``n`` (a vehicle whose look is the last leaves the others free). False: only the least grid
        minimum (a branch is cut as soon as its bound reaches the best so far), whose polish is
        within ``slack`` of the exhaustive search's optimum.

    Returns
    -------
    candidates : list of GridCandidate
        Every candidate whose grid minimum is within ``slack`` of the least; the caller polishes them.
    slack : float
        The most the polish can lower a grid minimum, s (what was allowed).
    """
    if not 1 <= n <= MAX_VEHICLES:
        raise ValueError(f"the cooperative search takes 1 to {MAX_VEHICLES} vehicles, got {n}")
    delta = float(changes[0])
    grid = len(psi)
    tables: dict[tuple[int, int, int], np.ndarray] = {}

    def table(vehicle: int, m: int, e: int) -> np.ndarray:
        key = (vehicle, m, e)
        if key not in tables:
            tables[key] = np.asarray(times(vehicle, psi + (m * delta + e * math.pi)), float)
        return tables[key]

    # reachable offsets: M in [-(n-1), n-1] (parity aside), E in {0, 1}
    span = range(-(n - 1), n)
    every = {(i, m, e): table(i, m, e) for i in range(n) for m in span for e in (0, 1)}
    finite = [t[np.isfinite(t)] for t in every.values()]
    top = max((float(f.max()) for f in finite if f.size), default=0.0)
    slope = 0.0
    for t in every.values():
        d = np.abs(np.diff(np.append(t, t[0])))
        d = d[np.isfinite(d)]
        if d.size:
            slope = max(slope, float(d.max()))
    # the polish's interval is +-2 grid steps; the steepest step (doubled) bounds the slope
    slack = 2.0 * 2.0 * slope + 1e-9 * (1.0 + top)

    # earliest[(i, m, r)]: vehicle i's earliest look at any offset with M in [m - r, m + r], per psi
    earliest: dict[tuple[int, int, int], np.ndarray] = {}

    def soonest(vehicle: int, m: int, r: int) -> np.ndarray:
        key = (vehicle, m, r)
        if key not in earliest:
            rows = [tables[(vehicle, mm, e)] for mm in range(max(m - r, -(n - 1)), min(m + r, n - 1) + 1)
                    for e in (0, 1)]
            earliest[key] = np.min(rows, axis=0)
        return earliest[key]

    best = [math.inf]
    found: list[GridCandidate] = []
    everything = np.arange(grid)

    def polish_bound(offsets: list[tuple[int, int]], assignment: tuple[int, ...], at: int) -> float:
        """The least the polish about grid index ``at`` can reach."""
        cells = (at + np.arange(-2, 3)) % grid
        rows = np.array([tables[(i, mm, ee)][cells] for i, (mm, ee) in zip(assignment, offsets)])
        f = rows.max(axis=0)
        steep = np.abs(np.diff(rows, axis=1)).max(axis=0)
        return float(np.min(0.5 * (f[1:] + f[:-1]) - steep))

    def descend(k: int, m: int, e: int, steps: tuple[int, ...], assigned: tuple[int, ...], alive: np.ndarray,
                latest: np.ndarray, offsets: list[tuple[int, int]]) -> None:
        """Look ``k`` at offset (m, e) is to be assigned; ``latest`` is the last assigned look's time on ``alive``."""
        free = [i for i in range(n) if i not in assigned]
        options = []
        for i in free:
            t = np.maximum(latest, tables[(i, m, e)][alive])
            rest = [j for j in free if j != i]
            if rest and k + 1 < n:
                bound = np.max([soonest(j, m, n - 1 - k)[alive] for j in rest], axis=0)
                lb = np.maximum(t, bound)
            else:
                lb = t
            keep = lb <= best[0] + slack if every_tie else lb < best[0]
            if not keep.any():
                continue
            options.append((float(lb[keep].min()), i, alive[keep], t[keep]))
        options.sort(key=lambda o: o[0])
        for lb_min, i, live, t in options:
            if lb_min > best[0] + slack or not every_tie and lb_min >= best[0]:
                break
            if k + 1 == n:
                at = int(np.argmin(t))
                value = float(t[at])
                order = assigned + (i,)
                found.append(GridCandidate(steps, order, value, polish_bound(offsets + [(m, e)], order, int(live[at]))))
                best[0] = min(best[0], value)
                continue
            keep = t <= best[0] + slack if every_tie else t < best[0]
            if not keep.any():
                continue
            children = []
            for s, (dm, de) in enumerate(_STEPS):
                children.append((s, m + dm, (e + de) % 2))
            for s, mm, ee in children:
                descend(k + 1, mm, ee, steps + (s,), assigned + (i,), live[keep], t[keep], offsets + [(m, e)])

    descend(0, 0, 0, (), (), everything, np.full(grid, -math.inf), [])
    if not every_tie:
        return [min(found, key=lambda c: c.grid_time)], slack
    return sorted((c for c in found if c.lower <= best[0]), key=lambda c: c.lower), slack
