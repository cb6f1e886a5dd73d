"""Decimation of a dense plan into a few flyable waypoints with a bound on their exposure.

A plan's path has thousands of vertices (``radar_exact_length``: 6,942); an autopilot holds a few
hundred mission items at most (PX4's RAM backend 500). :func:`decimate` keeps a subset of the plan's
vertices, always its start and goal, such that

* the exact exposure of the decimated polyline (:func:`rosefly.guidance.exposure.path_exposure`) is
  at most ``bound`` times the exact exposure of the full plan's polyline (default 1.005);
* every corner can be flown at the aircraft's minimum turn radius ``R``
  (:func:`rosefly.aircraft.turn_limits`): the aircraft turns through a corner of turn angle ``a``
  on a circle of radius ``R`` tangent to both legs, which starts ``R tan(a / 2)`` before the corner
  and ends as far after it, so every leg must be at least as long as the sum of its two ends' turn
  lead distances (the start and the goal do not turn);
* there are as few waypoints as that takes, and never more than ``max_waypoints`` (default 100,
  hard cap :data:`HARD_CAP` = 500).

The selection is a greedy top-down refinement (Douglas-Peucker with exposure as the error): it
starts from the straight leg start-goal and repeatedly splits the leg whose best split (the plan
vertex between its ends that makes the two new legs' exposure least, among those that keep all
affected legs flyable) lowers the total exposure most, until the bound holds, the budget is spent or
no flyable split is left. Each split is evaluated for every candidate vertex at once (NumPy). When
the budget (or the turn radius) cannot meet the bound, the result says so and by how much
(:attr:`Decimation.within_bound`, :meth:`Decimation.shortfall`).

Keeping every intermediate polyline flyable can leave the refinement stuck short of the bound, every
split left making some corner too sharp (the min-time classification plans: 0.84 and 0.91 x with 100
waypoints). Then the refinement is run again without the turn limit and its result made flyable by
splitting the legs next to each too-sharp corner (:func:`_made_flyable`); it is taken when it is within
the bound.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rosefly.guidance.exposure import path_exposure, segment_exposure
from rosefly.guidance.threats import Threat

__all__ = ["Decimation", "decimate", "lead_distances", "flyable_radius", "DEFAULT_MAX_WAYPOINTS", "HARD_CAP",
           "DEFAULT_BOUND"]

DEFAULT_MAX_WAYPOINTS = 100
"""Waypoints (start and goal included) an export holds at most unless asked otherwise."""

HARD_CAP = 500
"""Waypoints an export never exceeds (PX4's RAM mission backend holds 500 items)."""

DEFAULT_BOUND = 1.005
"""Decimated exposure over the full plan's exposure that :func:`decimate` keeps within."""


@dataclass(frozen=True)
class Decimation:
    """A plan decimated to waypoints.

    Attributes
    ----------
    waypoints : numpy.ndarray, shape (M, 2)
        East/north of the kept vertices, m, start first and goal last.
    indices : numpy.ndarray of int, shape (M,)
        Their indices in the plan's path.
    exposure : float
        Exact exposure of the decimated polyline (m**-3 for radars of power 1).
    full_exposure : float
        Exact exposure of the full plan's polyline.
    bound : float
        The factor asked for.
    max_waypoints : int
        The budget.
    turn_radius : float
        The turn radius every corner was kept flyable at, m (0: no turn limit).
    plan_vertices : int
        Vertices of the full plan.
    """

    waypoints: np.ndarray
    indices: np.ndarray
    exposure: float
    full_exposure: float
    bound: float
    max_waypoints: int
    turn_radius: float
    plan_vertices: int

    @property
    def factor(self) -> float:
        """Achieved factor: decimated over full exposure (1.0 for a plan of zero exposure)."""
        if self.full_exposure == 0.0:
            return 1.0 if self.exposure == 0.0 else math.inf
        return self.exposure / self.full_exposure

    @property
    def within_bound(self) -> bool:
        """Whether the achieved factor lies within ``[2 - bound, bound]`` (the exposure kept within
        ``(bound - 1)`` of the plan's, either way)."""
        return abs(self.factor - 1.0) <= self.bound - 1.0 + 1e-12

    @property
    def count(self) -> int:
        """Number of waypoints, start and goal included."""
        return len(self.waypoints)

    def shortfall(self) -> str | None:
        """None within the bound; else one sentence: what was asked, what was achieved, by how much it misses."""
        if self.within_bound:
            return None
        return (f"{self.count} waypoints (budget {self.max_waypoints}, turn radius {self.turn_radius:.0f} m) keep the "
                f"exposure at {self.factor:.6g} x the plan's, not within the {self.bound:g} x asked: "
                f"{(abs(self.factor - 1.0) - (self.bound - 1.0)) * 100.0:.3g}% of the plan's exposure beyond the bound")

    def summary(self) -> dict[str, float | int | bool]:
        """The numbers an export's metadata records."""
        return {"waypoints": self.count, "plan_vertices": self.plan_vertices, "max_waypoints": self.max_waypoints,
                "exposure": self.exposure, "full_exposure": self.full_exposure, "factor": self.factor,
                "bound": self.bound, "within_bound": self.within_bound, "turn_radius_m": self.turn_radius,
                "flyable_radius_m": flyable_radius(self.waypoints)}


def _turn_tangents(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """``tan(a / 2)`` of the turn angle ``a`` between legs ``before`` and ``after`` (shape (..., 2)).

    ``inf`` for a reversal or a leg of zero length (no turn circle fits).
    """
    cross = before[..., 0] * after[..., 1] - before[..., 1] * after[..., 0]
    dot = np.sum(before * after, axis=-1)
    norms = np.hypot(before[..., 0], before[..., 1]) * np.hypot(after[..., 0], after[..., 1])
    angle = np.abs(np.arctan2(cross, dot))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.tan(angle / 2.0)
    return np.where((norms > 0.0) & (angle < math.pi * (1.0 - 1e-12)), t, np.inf)


def lead_distances(waypoints: ArrayLike, turn_radius: float) -> np.ndarray:
    """Distance before and after each waypoint where a turn of radius ``turn_radius`` starts and ends, m.

    Parameters
    ----------
    waypoints : array_like, shape (M, 2)
        East/north, m.
    turn_radius : float
        m.

    Returns
    -------
    numpy.ndarray, shape (M,)
        ``turn_radius * tan(a / 2)`` for the turn angle ``a`` at each inner waypoint; 0 at the start
        and the goal.
    """
    p = np.asarray(waypoints, dtype=float)
    out = np.zeros(len(p))
    if len(p) > 2:
        legs = np.diff(p, axis=0)
        out[1:-1] = turn_radius * _turn_tangents(legs[:-1], legs[1:])
    return out


def flyable_radius(waypoints: ArrayLike) -> float:
    """The largest turn radius at which every corner of the polyline can be flown, m.

    A leg of length ``s`` between corners with ``tan(a/2)`` values ``t0, t1`` fits turns of radius up
    to ``s / (t0 + t1)``; the minimum over the legs (``inf`` for a straight line).
    """
    p = np.asarray(waypoints, dtype=float)
    tangents = lead_distances(p, 1.0)
    legs = np.hypot(*np.diff(p, axis=0).T)
    demand = tangents[:-1] + tangents[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        radii = np.where(demand > 0.0, legs / demand, np.inf)
    return float(np.min(radii)) if len(radii) else math.inf


class _Refinement:
    """The greedy top-down refinement of :func:`decimate` over one plan's path."""

    def __init__(self, path: np.ndarray, threats: Sequence[Threat], turn_radius: float) -> None:
        self.path = path
        self.threats = threats
        self.radius = turn_radius
        self.next = {0: len(path) - 1}
        self.prev = {len(path) - 1: 0}
        self.lead = {0: 0.0, len(path) - 1: 0.0}  # turn lead distance at each kept vertex, m
        self.version: dict[int, int] = {}  # leg (by its first vertex) -> evaluation stamp
        self.heap: list[tuple[float, int, int, int, float]] = []
        legs = self.cost(path[:-1], path[1:]) if threats else np.zeros(len(path) - 1)
        self.cumulative = np.concatenate(([0.0], np.cumsum(legs)))  # the plan's exposure to each vertex

    def cost(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Exact exposure of legs from ``a`` to ``b`` (shape (..., 2)), summed over the threats."""
        total = np.zeros(a.shape[:-1])
        for threat in self.threats:
            total = total + segment_exposure(a, b, threat)
        return total

    def leg_cost(self, i: int, j: int) -> float:
        return float(self.cost(self.path[i][None], self.path[j][None])[0])

    def error(self, i: np.ndarray | int, j: np.ndarray | int, cost: np.ndarray | float) -> np.ndarray | float:
        """A leg's exposure ``cost`` less the plan's exposure between its ends (vertices ``i`` and ``j``)."""
        return cost - (self.cumulative[j] - self.cumulative[i])

    def evaluate(self, i: int) -> None:
        """Push the best flyable split of the leg starting at kept vertex ``i`` (if any).

        The best split makes the two new legs' absolute errors (:meth:`error`) least; its gain is
        how much it lowers the sum of absolute errors.
        """
        j = self.next.get(i)
        stamp = self.version.get(i, 0) + 1
        self.version[i] = stamp
        if j is None or j - i < 2:
            return
        p = self.path
        k = np.arange(i + 1, j)
        pk = p[k]
        pi, pj = p[i], p[j]
        split = (np.abs(self.error(i, k, self.cost(np.broadcast_to(pi, pk.shape), pk)))
                 + np.abs(self.error(k, j, self.cost(pk, np.broadcast_to(pj, pk.shape)))))
        if self.radius > 0.0:
            split = np.where(self._flyable(i, j, pk), split, np.inf)
        best = int(np.argmin(split))
        if not math.isfinite(split[best]):
            return
        gain = abs(self.error(i, j, self.leg_cost(i, j))) - float(split[best])
        heapq.heappush(self.heap, (-gain, i, stamp, int(k[best]), gain))

    def _flyable(self, i: int, j: int, pk: np.ndarray) -> np.ndarray:
        """Which candidate vertices ``pk`` between kept ``i`` and ``j`` keep the four affected legs flyable."""
        p, r = self.path, self.radius
        h, l = self.prev.get(i), self.next.get(j)
        to_k = pk - p[i]
        from_k = p[j] - pk
        lead_k = r * _turn_tangents(to_k, from_k)
        lead_i = r * _turn_tangents(np.broadcast_to(p[i] - p[h], to_k.shape), to_k) if h is not None else 0.0
        lead_j = r * _turn_tangents(from_k, np.broadcast_to(p[l] - p[j], from_k.shape)) if l is not None else 0.0
        ok = (np.hypot(*to_k.T) >= lead_i + lead_k) & (np.hypot(*from_k.T) >= lead_k + lead_j)
        if h is not None:
            ok &= float(np.hypot(*(p[i] - p[h]))) >= self.lead[h] + lead_i
        if l is not None:
            ok &= float(np.hypot(*(p[l] - p[j]))) >= lead_j + self.lead[l]
        return ok

    def split(self, i: int, k: int) -> None:
        """Keep vertex ``k`` on the leg from ``i``; re-evaluate the legs whose splits it changes."""
        j = self.next[i]
        self.next[i], self.next[k] = k, j
        self.prev[k], self.prev[j] = i, k
        for v in (i, k, j):
            h, l = self.prev.get(v), self.next.get(v)
            self.lead[v] = 0.0 if h is None or l is None else \
                self.radius * float(_turn_tangents(self.path[v] - self.path[h], self.path[l] - self.path[v]))
        # legs whose split checks read a lead distance or a neighbour that changed
        h = self.prev.get(i)
        for v in (self.prev.get(h) if h is not None else None, h, i, k, j, self.next.get(j)):
            if v is not None and v in self.next:
                self.evaluate(v)

    def pop(self) -> tuple[int, int, float] | None:
        """The best current split ``(i, k, gain)``, or None when no flyable split is left."""
        while self.heap:
            _, i, stamp, k, gain = heapq.heappop(self.heap)
            if self.version.get(i) == stamp:
                return i, k, gain
        return None

    def kept(self) -> np.ndarray:
        out, v = [0], 0
        while v in self.next:
            v = self.next[v]
            out.append(v)
        return np.asarray(out, dtype=int)


def _distinct(path: np.ndarray) -> np.ndarray:
    """Indices of the vertices that differ from the last one kept by more than 1 mm (start and goal always)."""
    keep = [0]
    for n in range(1, len(path) - 1):
        if math.hypot(*(path[n] - path[keep[-1]])) > 1e-3:
            keep.append(n)
    keep.append(len(path) - 1)
    return np.asarray(keep, dtype=int)


def decimate(path: ArrayLike, threats: Threat | Iterable[Threat], *, max_waypoints: int = DEFAULT_MAX_WAYPOINTS,
             bound: float = DEFAULT_BOUND, turn_radius: float = 0.0) -> Decimation:
    """The fewest of a plan's vertices whose polyline keeps its exposure within ``bound`` and its corners flyable.

    Parameters
    ----------
    path : array_like, shape (N, 2)
        The plan's path (``Plan.path``), east/north m, N >= 2.
    threats : Threat or iterable of Threat
        The threats the exposure is taken over (the plan's).
    max_waypoints : int
        Budget, start and goal included: 2 <= max_waypoints <= :data:`HARD_CAP`.
    bound : float
        Decimated over full exposure to keep within, >= 1.
    turn_radius : float
        Minimum turn radius of the aircraft, m (0: corners are not checked).

    Returns
    -------
    Decimation
        Within the bound when the budget and the turn radius allow it; otherwise the best the
        greedy refinement reached, with :meth:`Decimation.shortfall` saying by how much it misses.

    Raises
    ------
    ValueError
        A budget outside [2, HARD_CAP], a bound below 1, a negative or non-finite turn radius, or a
        path of fewer than two vertices.
    """
    if not (isinstance(max_waypoints, int) and 2 <= max_waypoints <= HARD_CAP):
        raise ValueError(f"max_waypoints must be a whole number within [2, {HARD_CAP}], got {max_waypoints!r}")
    if not (math.isfinite(bound) and bound >= 1.0):
        raise ValueError(f"bound must be a finite factor >= 1, got {bound!r}")
    if not (math.isfinite(turn_radius) and turn_radius >= 0.0):
        raise ValueError(f"turn_radius must be finite and >= 0 m, got {turn_radius!r}")
    full = np.asarray(path, dtype=float)
    if full.ndim != 2 or full.shape[1] != 2 or len(full) < 2:
        raise ValueError(f"path must have shape (N >= 2, 2), got {full.shape}")
    threat_list = [threats] if isinstance(threats, Threat) else list(threats)
    full_exposure = path_exposure(full, threat_list) if threat_list else 0.0
    candidates = _distinct(full)
    kept = candidates[_refine(full[candidates], threat_list, turn_radius, max_waypoints, bound, full_exposure)]
    result = _decimation(full, kept, threat_list, full_exposure, bound, max_waypoints, turn_radius)
    if result.within_bound or turn_radius == 0.0:
        return result
    # The refinement kept every intermediate polyline flyable and got stuck; refined without the turn limit,
    # then made flyable by splitting the legs next to each corner too sharp (classify_two_looks*: 14 and 59
    # waypoints within the bound, where the first reached 0.84 and 0.91 x with 100)
    free = _refine(full[candidates], threat_list, 0.0, max_waypoints, bound, full_exposure)
    repaired = _made_flyable(full[candidates], free, turn_radius, max_waypoints)
    if repaired is not None:
        alternative = _decimation(full, candidates[repaired], threat_list, full_exposure, bound, max_waypoints,
                                  turn_radius)
        if alternative.within_bound:
            return alternative
    return result


def _decimation(full: np.ndarray, kept: np.ndarray, threats: Sequence[Threat], full_exposure: float, bound: float,
                max_waypoints: int, turn_radius: float) -> Decimation:
    waypoints = full[kept]
    exact = path_exposure(waypoints, threats) if threats else 0.0  # summed afresh, not by increments
    return Decimation(waypoints=waypoints, indices=kept, exposure=exact, full_exposure=full_exposure, bound=bound,
                      max_waypoints=max_waypoints, turn_radius=turn_radius, plan_vertices=len(full))


def _made_flyable(path: np.ndarray, kept: np.ndarray, turn_radius: float, max_waypoints: int) -> np.ndarray | None:
    """``kept`` (indices into ``path``) with vertices added until every leg fits its two turns, or None.

    While a leg is shorter than the lead distances of its two corners, the legs before and after it are
    split at their middle vertex (by index): a chord of a shorter stretch of the plan turns less at the
    short leg's ends. None when a leg cannot be split or the budget is spent first.
    """
    kept_list = [int(k) for k in kept]
    while True:
        w = path[kept_list]
        lead = lead_distances(w, turn_radius)
        legs = np.hypot(*np.diff(w, axis=0).T)
        slack = legs - (lead[:-1] + lead[1:])
        bad = np.flatnonzero(slack < -1e-9 * legs)
        if len(bad) == 0:
            return np.asarray(kept_list, dtype=int)
        q = int(bad[np.argmin(slack[bad] / legs[bad])])  # the leg shortest for its turns, relatively
        splits = [(kept_list[a] + kept_list[b]) // 2 for a, b in ((q - 1, q), (q + 1, q + 2))
                  if a >= 0 and b < len(kept_list) and kept_list[b] - kept_list[a] >= 2]
        if not splits and kept_list[q + 1] - kept_list[q] >= 2:
            splits = [(kept_list[q] + kept_list[q + 1]) // 2]
        if not splits or len(kept_list) + len(splits) > max_waypoints:
            return None
        kept_list = sorted(set(kept_list) | set(splits))


def _refine(path: np.ndarray, threats: Sequence[Threat], turn_radius: float, max_waypoints: int, bound: float,
            full_exposure: float) -> np.ndarray:
    """The greedy refinement's kept vertices (indices into ``path``, the distinct vertices of the plan)."""
    refinement = _Refinement(path, threats, turn_radius)
    last = len(path) - 1
    errors = {0: abs(refinement.error(0, last, refinement.leg_cost(0, last))) if threats else 0.0}
    tolerance = (bound - 1.0) * full_exposure
    refinement.evaluate(0)
    count = 2
    while count < max_waypoints and sum(errors.values()) > tolerance:  # summed afresh: an infinite leg stays exact
        best = refinement.pop()
        if best is None:
            break
        i, k, _ = best
        j = refinement.next[i]
        refinement.split(i, k)
        errors[i] = abs(refinement.error(i, k, refinement.leg_cost(i, k)))
        errors[k] = abs(refinement.error(k, j, refinement.leg_cost(k, j)))
        count += 1
    return refinement.kept()
