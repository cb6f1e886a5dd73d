"""The global planner's grid: the region every admissible path lies in, the eikonal through-cost field on
it, the length budget's multiplier, and the grid paths of the homotopy classes it finds.

Steps 1-4 of :mod:`rosefly.guidance.planners.global_planner` (its module docstring explains them):
the region's box (:func:`region_of`), the grid and its exposure rate (:func:`grid_of`), the
fast-marching cost-to-come from the start and the goal (:func:`travel_time`, scikit-fmm) and their
sum (:func:`through_cost`), the bisection in the length weight that meets a budget
(:func:`budget_weight`), and the valleys of the through-cost along rays from each threat with the
grid path of each class found (:func:`candidate_guides`). The refinement of those guides is the
planner's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import map_coordinates

from ..checks import MAX_LENGTH
from ..errors import PlanningError
from ..exposure import path_exposure, path_length
from ..plan import HomotopyClass
from ..numerics.ranking import cheapest_first
from ..problem import PlanningProblem
from ..threats import Threat
from ..signature_exposure import direction_averaged_rcs

__all__ = ["MAX_CANDIDATES", "homotopy_class", "Region", "Grid", "Fields", "Descent", "reference_cost", "region_of", "grid_of", "travel_time",
           "through_cost", "fields_of", "budget_weight", "ray_minima", "candidate_guides"]

METHOD = "global"  # the planner's name, in this module's messages

MAX_CANDIDATES = 8
"""At most this many classes (the cheapest on the grid) are refined."""
# A class whose grid through-cost exceeds the best one's by more than this factor is not refined:
# the grid cost is within a few per cent of the refined one (observed below 3% at GRID_POINTS).
_CANDIDATE_RATIO = 1.5

# The bisection in log w stops when the grid optimum's length is within this fraction below the budget.
_BUDGET_BAND = 0.03
_BISECTIONS = 24
# The region's narrower side has at least this many cells.
_MIN_CELLS_ACROSS = 24
# Fewest grid cells between start and goal: a coarser grid cannot tell the homotopy classes apart.
_MIN_CELLS_BETWEEN = 4


@dataclass(frozen=True)
class Region:
    """The box the planner searched, in start-goal axes, and the shape inside it that bounds the path.

    Attributes
    ----------
    origin : numpy.ndarray, shape (2,)
        The start, m.
    axis : numpy.ndarray, shape (2,)
        Unit vector from start to goal (east, north).
    along, across : tuple of float
        ``(min, max)`` of the box along ``axis`` and to its left, m.
    ellipse : float or None
        Major axis of the ellipse with foci start and goal that bounds every admissible path, m.
    max_range : float or None
        The keep-in range of every threat, m.
    """

    origin: np.ndarray
    axis: np.ndarray
    along: tuple[float, float]
    across: tuple[float, float]
    ellipse: float | None
    max_range: float | None

    def to_world(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """East/north points, shape (..., 2), of along/across coordinates ``u``, ``v`` (m)."""
        left = np.array([-self.axis[1], self.axis[0]])
        return self.origin + np.asarray(u)[..., None] * self.axis + np.asarray(v)[..., None] * left

    def corners(self) -> np.ndarray:
        """East/north corners of the box, shape (4, 2), m."""
        u = np.array([self.along[0], self.along[1], self.along[1], self.along[0]])
        v = np.array([self.across[0], self.across[0], self.across[1], self.across[1]])
        return self.to_world(u, v)


def homotopy_class(path: np.ndarray, threats: tuple[Threat, ...]) -> HomotopyClass:
    """The side of each threat a path passes: left when it turns counter-clockwise about it.

    The angle the path sweeps as seen from a threat (the sum of the wrapped bearing changes
    between vertices) is positive when the threat is on the path's left.
    """
    p = np.asarray(path, dtype=float)
    left, right = [], []
    for i, t in enumerate(threats):
        bearing = np.arctan2(p[:, 1] - t.north, p[:, 0] - t.east)
        swept = float(np.sum(np.angle(np.exp(1j * np.diff(bearing)))))
        (left if swept > 0.0 else right).append(i)
    return HomotopyClass(tuple(left), tuple(right))


def reference_cost(problem: PlanningProblem) -> float:
    """Exposure plus ``length_weight`` times length of the cheapest of a few simple paths (an upper bound)."""
    s, f = np.asarray(problem.start), np.asarray(problem.goal)
    normal = np.array([-(f - s)[1], (f - s)[0]])
    paths = [np.array([s, f])] + [np.array([s, 0.5 * (s + f) + k * normal, f]) for k in (-1.0, -0.5, -0.25, 0.25,
                                                                                          0.5, 1.0)]
    w = problem.length_weight or 0.0
    # over terrain the open-ground exposure at the planar range bounds the masked one at the 3D range
    altitude = None if problem.signature is None else problem.altitude
    return min(path_exposure(p, problem.threats, problem.signature, altitude) + w * path_length(p)
               for p in paths)


def region_of(problem: PlanningProblem) -> Region:
    """The box (start-goal axes) of the region every admissible path lies in; see the module notes."""
    s, f = np.asarray(problem.start), np.asarray(problem.goal)
    d = problem.distance
    axis = (f - s) / d
    major = None
    limit = problem.length_limit
    if limit is not None:
        major = limit[1]
    if problem.length_weight is not None:
        # w * length(optimum) <= cost(optimum) <= cost(any path): the straight line, or a detour when
        # the straight line runs through a threat
        bound = reference_cost(problem) / problem.length_weight
        if major is None and not bound <= MAX_LENGTH:  # (also an infinite or NaN bound)
            # a weight this weak lets the optimum wander beyond any grid (a region of 1e300 m
            # overflowed; found by fuzzing, issue 30)
            raise PlanningError(f"length_weight = {problem.length_weight:.6g} is too weak a length term against "
                                f"these threats: it bounds the optimum's length only by {bound:.6g} m, beyond the "
                                f"{MAX_LENGTH:.0e} m the planners take; use a larger weight, or add max_length or "
                                "max_range", field="length_weight")
        major = bound if major is None else min(major, bound)
    boxes = []
    if major is not None:
        a, b = major / 2.0, math.sqrt(max(major**2 - d**2, 0.0)) / 2.0
        boxes.append((d / 2.0 - a, d / 2.0 + a, -b, b))
    if problem.max_range is not None:
        left = np.array([-axis[1], axis[0]])
        r = problem.max_range
        lo_u, hi_u, lo_v, hi_v = -math.inf, math.inf, -math.inf, math.inf
        for t in problem.threats:  # the intersection of the disks lies in every disk's box
            u, v = float((t.position - s) @ axis), float((t.position - s) @ left)
            lo_u, hi_u, lo_v, hi_v = max(lo_u, u - r), min(hi_u, u + r), max(lo_v, v - r), min(hi_v, v + r)
        boxes.append((lo_u, hi_u, lo_v, hi_v))
    if not boxes:
        raise PlanningError(f"method {METHOD!r} needs a bounded region: give max_length, length, length_weight or "
                            "max_range", field="method")
    lo_u, hi_u = max(b[0] for b in boxes), min(b[1] for b in boxes)
    lo_v, hi_v = max(b[2] for b in boxes), min(b[3] for b in boxes)
    return Region(origin=s, axis=axis, along=(lo_u, hi_u), across=(lo_v, hi_v), ellipse=major,
                  max_range=problem.max_range)


@dataclass(frozen=True)
class Grid:
    region: Region
    u: np.ndarray          # (nu,) along, m
    v: np.ndarray          # (nv,) across, m
    points: np.ndarray     # (nu, nv, 2) east/north
    rate: np.ndarray       # (nu, nv) exposure rate G, clipped near threats
    outside: np.ndarray    # (nu, nv) bool, masked
    spacing: float
    length_scale: float    # the start-goal distance, m
    rate_scale: float      # the median rate over the region (exposure per m)
    order: int = 2         # of the fast-marching scheme (1 over terrain: see _terrain_grid)


def grid_of(problem: PlanningProblem, region: Region, points_per_side: int) -> Grid:
    width_u, width_v = np.diff(region.along)[0], np.diff(region.across)[0]
    spacing = max(min(max(width_u, width_v) / (points_per_side - 1), min(width_u, width_v) / _MIN_CELLS_ACROSS),
                  max(width_u, width_v) / (4 * points_per_side))
    if spacing > problem.distance / _MIN_CELLS_BETWEEN:
        # start and goal a cell or two apart: the descent from one to the other finds nothing (a
        # max_length of 1e8 m for a 20 km leg, found by fuzzing, issue 30)
        raise PlanningError(f"the region the constraints allow ({max(width_u, width_v):.6g} m across) is too large "
                            f"for a grid of {points_per_side} points to resolve the start-goal distance "
                            f"{problem.distance:.6g} m (cells of {spacing:.6g} m); tighten max_length, length, "
                            "length_weight or max_range, or raise grid_points", field="method")
    # two cells of margin so that the start and goal (on the box of a max_range disk) are inside
    u = np.arange(region.along[0] - 2 * spacing, region.along[1] + 2.5 * spacing, spacing)
    v = np.arange(region.across[0] - 2 * spacing, region.across[1] + 2.5 * spacing, spacing)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    points = region.to_world(uu, vv)
    if problem.terrain is not None:
        return _terrain_grid(problem, region, u, v, points, spacing)
    rate = np.zeros(uu.shape)
    for t in problem.threats:
        # the rate at a node within half a cell of a threat is that at half a cell: the grid cannot
        # resolve it, and an infinite rate would stop the front
        r2 = np.maximum(np.sum((points - t.position) ** 2, axis=-1), (0.5 * spacing) ** 2)
        if problem.signature is None:
            rate += t.power / r2 ** (t.exponent // 2)
        else:  # the eikonal cost is isotropic: sigma averaged over headings, at slant range (the guide only)
            sigma = direction_averaged_rcs(problem.signature, problem.altitude - t.up, np.sqrt(r2)) \
                if t.exponent == 4 else 1.0
            rate += sigma * t.power / (r2 + (problem.altitude - t.up) ** 2) ** (t.exponent // 2)
    outside = np.zeros(uu.shape, dtype=bool)
    d = problem.distance
    if region.ellipse is not None:
        foci = np.hypot(uu, vv) + np.hypot(uu - d, vv)
        outside |= foci > region.ellipse + spacing
    if region.max_range is not None:
        for t in problem.threats:
            outside |= np.hypot(*(points - t.position).transpose(2, 0, 1)) > region.max_range + spacing
    rate_scale = float(np.median(rate[~outside]))  # the straight line may pass through a threat
    return Grid(region, u, v, points, rate, outside, spacing, d, rate_scale)


# Over terrain a node the terrain hides from every threat has no exposure rate; the fast-marching speed
# 1 / (G + w) needs G + w > 0, so a hidden node's rate is this fraction of the region's median unmasked
# rate (a tie-break towards the shorter of two hidden paths, far below any seen rate's effect).
_HIDDEN_RATE = 0.05


def _region_mask(problem: PlanningProblem, region: Region, uu: np.ndarray, vv: np.ndarray, points: np.ndarray,
                 spacing: float) -> np.ndarray:
    """Nodes outside the region that bounds every admissible path (the ellipse, the keep-in disks)."""
    outside = np.zeros(uu.shape, dtype=bool)
    if region.ellipse is not None:
        outside |= np.hypot(uu, vv) + np.hypot(uu - problem.distance, vv) > region.ellipse + spacing
    if region.max_range is not None:
        for t in problem.threats:
            outside |= np.hypot(*(points - t.position).transpose(2, 0, 1)) > region.max_range + spacing
    return outside


def _terrain_grid(problem: PlanningProblem, region: Region, u: np.ndarray, v: np.ndarray, points: np.ndarray,
                  spacing: float) -> Grid:
    """The grid of a problem over terrain: the rate of threat j is zero where the terrain hides the
    aircraft at its planned height from threat j (the masking rasters, one lookup per node), at the 3D
    range; a node where the terrain rises above a flight at a fixed altitude is outside."""
    masking = problem.masking
    uu, vv = np.meshgrid(u, v, indexing="ij")
    east, north = points[..., 0], points[..., 1]
    # the rate at a node within half a cell of a threat is that at half a cell (as over open ground)
    near = [np.hypot(east - t.east, north - t.north) < 0.5 * spacing for t in problem.threats]
    seen = masking.rate(east, north)
    full = masking.rate(east, north, masked=False)
    for t, close in zip(problem.threats, near):
        if np.any(close):
            cap = t.power / (0.25 * spacing**2) ** (t.exponent // 2)
            seen, full = np.where(close, np.minimum(seen, cap), seen), np.where(close, np.minimum(full, cap), full)
    outside = _region_mask(problem, region, uu, vv, points, spacing)
    if masking.altitude is not None:  # a flight at a fixed altitude cannot cross terrain above it
        ground = problem.terrain.elevation(east, north)
        outside |= np.nan_to_num(ground, nan=-np.inf) > masking.altitude
    inside = ~outside
    rate_scale = float(np.median(full[inside])) if np.any(inside) else float(np.median(full))
    rate = np.maximum(seen, _HIDDEN_RATE * rate_scale)
    # first order: the rate jumps by orders of magnitude at every shadow's edge, where the second-order
    # scheme's overshoots left pits in the travel time that the descent to the start circled in
    return Grid(region, u, v, points, rate, outside, spacing, problem.distance, rate_scale, order=1)


def travel_time(grid: Grid, source: np.ndarray, weight: float) -> np.ndarray:
    """Fast-marching cost-to-come of ``integral (G + w) ds`` from ``source`` (east/north m); inf outside."""
    import skfmm  # imported on first use: importing rosefly.guidance does not need it

    r = np.hypot(*(grid.points - source).transpose(2, 0, 1))
    radius = 1.5 * grid.spacing
    # solved in units of the start-goal distance and the straight line's mean rate (physical rates of
    # 1e-16 per m give speeds the solver cannot take), then scaled back
    phi = np.ma.MaskedArray((r - radius) / grid.length_scale, mask=grid.outside & (r > radius))
    speed = grid.rate_scale / (grid.rate + weight)
    t = skfmm.travel_time(phi, speed, dx=float(grid.spacing / grid.length_scale), order=grid.order)
    out = np.ma.filled(t, np.inf).astype(float) * grid.rate_scale * grid.length_scale
    # inside the source circle: the cost of the straight run from the source (the rate barely varies there)
    inside = r <= radius
    out[inside] = np.minimum(out[inside], r[inside] * (grid.rate[inside] + weight))
    out[~np.isfinite(out)] = np.inf
    return out


def through_cost(cost_start: np.ndarray, cost_goal: np.ndarray) -> np.ndarray:
    """``T_s + T_g``: the best cost of a path through each node (NaN where either is infinite)."""
    total = cost_start + cost_goal
    return np.where(np.isfinite(total), total, np.nan)


def _inside_gradient(time: np.ndarray, spacing: float, axis: int) -> np.ndarray:
    """The travel time's derivative along ``axis`` from finite nodes only: central differences where both
    neighbours are finite, one-sided where one is, zero where neither.

    Over terrain a hidden valley's travel time rises a thousandth as fast as over open ground, so a
    cliff to a filled value beyond the region's edge (what :func:`numpy.gradient` differences against
    there) outweighed the slope along the valley and held the descent at the edge.
    """
    t = np.where(np.isfinite(time), time, np.nan)
    t = np.moveaxis(t, axis, 0)
    out = np.zeros_like(t)
    ahead, behind = np.full_like(t, np.nan), np.full_like(t, np.nan)
    ahead[:-1] = behind[1:] = t[1:] - t[:-1]
    ok = np.isfinite(t)
    ahead[~(ok & np.isfinite(ahead))] = np.nan
    behind[~(ok & np.isfinite(behind))] = np.nan
    both = np.isfinite(ahead) & np.isfinite(behind)
    out[both] = 0.5 * (ahead[both] + behind[both])
    only_ahead, only_behind = np.isfinite(ahead) & ~both, np.isfinite(behind) & ~both
    out[only_ahead], out[only_behind] = ahead[only_ahead], behind[only_behind]
    return np.moveaxis(out / spacing, 0, axis)


class Descent:
    """Gradient descent of a travel-time field to its source: the best path from a point."""

    def __init__(self, grid: Grid, time: np.ndarray, source: np.ndarray) -> None:
        finite = np.isfinite(time)
        top = np.max(time[finite]) if np.any(finite) else 1.0
        filled = np.where(finite, time, 2.0 * top)
        self.grid, self.source = grid, source
        if grid.order == 1:  # over terrain: see _inside_gradient
            self.gu, self.gv = _inside_gradient(time, grid.spacing, 0), _inside_gradient(time, grid.spacing, 1)
        else:
            self.gu, self.gv = np.gradient(filled, grid.spacing)
        self.time = filled

    def path(self, start_uv: np.ndarray) -> np.ndarray:
        """Points (along/across, m) from ``start_uv`` down to the source."""
        return self.paths(np.asarray(start_uv, dtype=float)[None, :])[0]

    def paths(self, starts_uv: np.ndarray) -> list[np.ndarray]:
        """The descents from several points at once, shape (m, 2) along/across m: one per point.

        All points step together (one interpolation call per step for all of them: a loop per
        point spent 0.7 s of a 10-radar plan's 1.7 s in NumPy's per-call overhead); each stops
        within two cells of the source.
        """
        g = self.grid
        step = 0.5 * g.spacing
        source_uv = np.array([(self.source - g.region.origin) @ g.region.axis,
                              (self.source - g.region.origin) @ np.array([-g.region.axis[1], g.region.axis[0]])])
        current = np.array(starts_uv, dtype=float).reshape(-1, 2)
        traces = [[p.copy()] for p in current]
        active = np.arange(current.shape[0])
        limit = 8 * (g.u.size + g.v.size) * 2
        for _ in range(limit):
            if active.size == 0:
                break
            p = current[active]
            near = np.hypot(*(p - source_uv).T) <= 2.0 * g.spacing
            idx = np.stack([(p[:, 0] - g.u[0]) / g.spacing, (p[:, 1] - g.v[0]) / g.spacing])
            grad = np.stack([map_coordinates(self.gu, idx, order=1, mode="nearest"),
                             map_coordinates(self.gv, idx, order=1, mode="nearest")], axis=1)
            norm = np.hypot(grad[:, 0], grad[:, 1])
            moving = ~near & (norm > 0.0)
            nxt = p[moving] - step * grad[moving] / norm[moving, None]
            for k, q in zip(active[moving], nxt):
                traces[k].append(q)
            current[active[moving]] = nxt
            active = active[moving]
        else:
            if g.order != 1:
                raise PlanningError("the global planner's path descent did not reach its source (a travel-time "
                                    "field without a path to the start or goal)")
            for k in active:  # over terrain: down the nodes instead (see _node_descent)
                traces[k] = list(self._node_descent(np.asarray(starts_uv, dtype=float).reshape(-1, 2)[k],
                                                    source_uv))
        return [np.vstack([np.array(t), source_uv]) for t in traces]

    def _node_descent(self, start_uv: np.ndarray, source_uv: np.ndarray) -> np.ndarray:
        """From the node nearest ``start_uv`` to the cheapest of its 8 neighbours until within two cells of
        the source (along/across points, m).

        The first-order scheme computes every node from cheaper neighbours, so a cheaper neighbour
        exists all the way down; the gradient's descent can still circle where a shadow's edge leaves
        the interpolated gradient pointing across a hidden valley, and this is the way out.
        """
        g = self.grid
        i = int(np.clip(round((start_uv[0] - g.u[0]) / g.spacing), 0, g.u.size - 1))
        j = int(np.clip(round((start_uv[1] - g.v[0]) / g.spacing), 0, g.v.size - 1))
        time = self.time
        out = [np.array([g.u[i], g.v[j]])]
        for _ in range(time.size):
            if math.hypot(g.u[i] - source_uv[0], g.v[j] - source_uv[1]) <= 2.0 * g.spacing:
                return np.array(out)
            lo_i, hi_i, lo_j, hi_j = max(i - 1, 0), min(i + 2, g.u.size), max(j - 1, 0), min(j + 2, g.v.size)
            block = time[lo_i:hi_i, lo_j:hi_j]
            a, b = np.unravel_index(np.argmin(block), block.shape)
            if not block[a, b] < time[i, j]:
                break
            i, j = lo_i + int(a), lo_j + int(b)
            out.append(np.array([g.u[i], g.v[j]]))
        raise PlanningError("the global planner's path descent did not reach its source (a travel-time field "
                            "without a path to the start or goal)")


@dataclass(frozen=True)
class Fields:
    weight: float
    cost_start: np.ndarray
    cost_goal: np.ndarray
    through: np.ndarray
    start_descent: Descent
    goal_descent: Descent

    def best_node(self) -> tuple[int, int]:
        return np.unravel_index(np.nanargmin(self.through), self.through.shape)

    def path_through(self, grid: Grid, uv: np.ndarray) -> np.ndarray:
        """East/north path from start to goal through ``uv`` (along/across m)."""
        first = self.start_descent.path(uv)[::-1]
        second = self.goal_descent.path(uv)
        uvs = np.vstack([first, second[1:]])
        return grid.region.to_world(uvs[:, 0], uvs[:, 1])

    def paths_through(self, grid: Grid, uvs: np.ndarray) -> list[np.ndarray]:
        """:meth:`path_through` for several points, shape (m, 2) along/across m, descended together."""
        firsts, seconds = self.start_descent.paths(uvs), self.goal_descent.paths(uvs)
        out = []
        for first, second in zip(firsts, seconds):
            both = np.vstack([first[::-1], second[1:]])
            out.append(grid.region.to_world(both[:, 0], both[:, 1]))
        return out


def fields_of(grid: Grid, problem: PlanningProblem, weight: float) -> Fields:
    s, f = np.asarray(problem.start), np.asarray(problem.goal)
    ts, tg = travel_time(grid, s, weight), travel_time(grid, f, weight)
    return Fields(weight, ts, tg, through_cost(ts, tg), Descent(grid, ts, s), Descent(grid, tg, f))


def budget_weight(grid: Grid, problem: PlanningProblem, warm_weight: float | None = None) -> tuple[Fields, int]:
    """The fields at the weight that meets the length budget (bisection in log w); and the solves made.

    ``warm_weight`` (exposure per m), a re-plan's last weight: the bracket grows from it (by factors
    of :data:`_WARM_FACTOR`) instead of from the field's typical rate, and the bracket's ends are
    tried from there. A re-plan's multiplier moves little, so the bisection starts a few solves from
    its answer; the band it stops in is the same.
    """
    base = problem.length_weight or 0.0
    fields = fields_of(grid, problem, base)
    solves = 2
    limit = problem.length_limit
    if limit is None:
        return fields, solves
    budget = limit[1]

    def length_at(f: Fields) -> float:
        i, j = f.best_node()
        return path_length(f.path_through(grid, np.array([grid.u[i], grid.v[j]])))

    if length_at(fields) <= budget:  # the budget is slack at the given weight (an exact length is stretched
        return fields, solves         # by the refinement)
    # the typical rate sets the scale of the multiplier
    scale = grid.rate_scale
    low, high = base, base + scale
    if warm_weight is not None and math.isfinite(warm_weight) and warm_weight > base:
        low, high, short, tried = _warm_bracket(grid, problem, base, warm_weight - base, budget, length_at)
        solves += 2 * tried
        if short is not None:
            if length_at(short) >= budget * (1.0 - _BUDGET_BAND):  # the last weight still meets the budget
                return short, solves
            return _bisect(grid, problem, base, low, high, short, budget, length_at, solves, scale)
    best = None
    for _ in range(_BISECTIONS):  # grow until short enough
        trial = fields_of(grid, problem, high)
        solves += 2
        if length_at(trial) <= budget:
            best = trial
            break
        low, high = high, base + 10.0 * (high - base)
    if best is None:
        return trial, solves  # the refinement enforces the budget
    return _bisect(grid, problem, base, low, high, best, budget, length_at, solves, scale)


# A warm bracket: the last weight times and divided by this factor (a re-plan's multiplier moved by less
# than a factor 3 in the seeded re-plans of benchmarks/bench_replanning.py).
_WARM_FACTOR = 3.0


def _warm_bracket(grid: Grid, problem: PlanningProblem, base: float, warm: float, budget: float,
                  length_at: Callable[[Fields], float]) -> tuple[float, float, Fields | None, int]:
    """``(low, high, fields at high, weights tried)``: a bracket of the budget's weight about ``base + warm``.

    ``high``'s grid optimum meets the budget and ``low``'s does not (``low = base`` when the warm
    weight divided by :data:`_WARM_FACTOR` also meets it). The fields are None when no weight up to
    ``_WARM_FACTOR ** _BISECTIONS`` times the warm one meets it (the caller's cold growth goes on from
    ``high``).
    """
    high = base + warm
    trial = fields_of(grid, problem, high)
    tried = 1
    if length_at(trial) <= budget:  # short at the warm weight: is it long a factor below?
        down = base + warm / _WARM_FACTOR
        probe = fields_of(grid, problem, down)
        if length_at(probe) > budget:
            return down, high, trial, 2
        return base, down, probe, 2
    low = high
    for _ in range(_BISECTIONS):  # long at the warm weight: up by factors until short
        low, high = high, base + _WARM_FACTOR * (high - base)
        trial = fields_of(grid, problem, high)
        tried += 1
        if length_at(trial) <= budget:
            return low, high, trial, tried
    return low, high, None, tried


def _bisect(grid: Grid, problem: PlanningProblem, base: float, low: float, high: float, best: Fields,
            budget: float, length_at: Callable[[Fields], float], solves: int, scale: float) -> tuple[Fields, int]:
    """Bisection in ``log(w - base)`` between a long ``low`` and a short ``high`` (whose fields are ``best``)."""
    for _ in range(_BISECTIONS):
        middle = base + math.sqrt(max(low - base, 1e-30 * scale) * (high - base))
        trial = fields_of(grid, problem, middle)
        solves += 2
        length = length_at(trial)
        if length <= budget:
            high, best = middle, trial
            if length >= budget * (1.0 - _BUDGET_BAND):
                break
        else:
            low = middle
        if high / max(low - base, 1e-300) < 1.0 + 1e-3:
            break
    return best, solves


def ray_minima(grid: Grid, fields: Fields, origin_uv: np.ndarray, direction: float) -> list[np.ndarray]:
    """Local minima of the through-cost along the ray from ``origin_uv`` across the start-goal line."""
    v_values = grid.v[(grid.v - origin_uv[1]) * direction > grid.spacing]
    if v_values.size < 3:
        return []
    if direction < 0:
        v_values = v_values[::-1]
    i = (origin_uv[0] - grid.u[0]) / grid.spacing
    j = (v_values - grid.v[0]) / grid.spacing
    coords = np.stack([np.full_like(j, i), j])
    values = map_coordinates(np.nan_to_num(fields.through, nan=np.inf), coords, order=1, mode="nearest")
    out = []
    for k in range(1, values.size - 1):
        if np.isfinite(values[k]) and values[k] <= values[k - 1] and values[k] < values[k + 1]:
            out.append(np.array([origin_uv[0], v_values[k]]))
    return out


def candidate_guides(grid: Grid, fields: Fields,
                      problem: PlanningProblem) -> list[tuple[float, HomotopyClass, np.ndarray]]:
    """One grid path per class found (the cheapest through-cost of each), cheapest first."""
    region = grid.region
    left = np.array([-region.axis[1], region.axis[0]])
    i, j = fields.best_node()
    seeds = [np.array([grid.u[i], grid.v[j]])]
    for t in problem.threats:
        uv = np.array([(t.position - region.origin) @ region.axis, (t.position - region.origin) @ left])
        if not (grid.u[0] < uv[0] < grid.u[-1]):
            continue
        for direction in (1.0, -1.0):
            seeds.extend(ray_minima(grid, fields, uv, direction))
    found: dict[tuple[int, ...], tuple[float, HomotopyClass, np.ndarray]] = {}
    points = np.array(seeds)
    costs = map_coordinates(np.nan_to_num(fields.through, nan=np.inf),
                            [(points[:, 0] - grid.u[0]) / grid.spacing, (points[:, 1] - grid.v[0]) / grid.spacing],
                            order=1)
    finite = np.isfinite(costs)
    for cost, path in zip(costs[finite], fields.paths_through(grid, points[finite])):
        cost = float(cost)
        cls = homotopy_class(path, problem.threats)
        if cls.left not in found or cost < found[cls.left][0]:
            found[cls.left] = (cost, cls, path)
    ordered = cheapest_first(found.values(), lambda item: item[0], lambda item: item[1].left)
    best = ordered[0][0]
    return [item for item in ordered if item[0] <= _CANDIDATE_RATIO * best][:MAX_CANDIDATES]
