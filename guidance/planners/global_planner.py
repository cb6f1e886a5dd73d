"""The global planner: the least-exposure path through a field of threats, never trapped in one homotopy class.

Hebert's direct method (Sec. 5.2) and the minimax heuristic (Sec. 6.4) find a local optimum in
whatever homotopy class (which side of each threat the path passes) they start in; with several
threats the go-between and go-around classes compete (Sec. 6.3) and the best one is not known in
advance. This planner searches them all on a grid, then refines the best path of every class found
with exact segment exposure:

1. Region. A well-posed problem bounds where its optimum can lie: with a length budget ``L``
   (``max_length`` or ``length``) every feasible path lies in the ellipse ``|x - s| + |x - g| <= L``;
   with a weight on length ``w`` the straight line's cost ``J0 + w d`` bounds ``w`` times the length,
   so ``L <= d + J0 / w``; with ``max_range`` the path stays in the intersection of the disks. The
   grid covers the box of that region (in start-goal axes) and masks the rest; the box is reported.
2. Eikonal. The cheapest cost-to-come of ``integral (G + w) ds`` satisfies ``|grad T| = G + w``: the
   fast-marching method (scikit-fmm) with speed ``1 / (G + w)`` gives ``T_s`` from the start and
   ``T_g`` from the goal, and ``T_s + T_g`` is every point's best through-cost.
3. Budget. For a length budget ``w`` is the multiplier of the length constraint (Eq. 5.11's
   ``lambda``): it is found by bisection in ``log w`` until the grid optimum's length meets the budget.
4. Classes. The best path through a point descends ``T_s`` to the start and ``T_g`` to the goal. A
   path through a local minimum of the through-cost along a ray from a threat perpendicular to the
   start-goal line is the best path of a class locally (a valley of the through-cost); every threat's
   two rays are searched, and one path per class is kept (its class from the angle it sweeps about
   each threat).
5. Refinement. With a length budget or an exact length (and no ``max_range`` or ``length_weight``)
   each class's grid path is first refined as the Euler-Lagrange extremal of its class
   (:func:`~rosefly.guidance.planners.extremal.solve_extremal`, Eq. 6.21-6.22: 5-50 ms, within ~1e-8 of a
   fine direct solve), kept if it converges in the class within the budget. Every other class's
   grid path guides the direct method (:func:`~rosefly.guidance.planners.direct.plan_along`: knots moving
   along the guide's normals, exact segment exposure, the length and range constraints, ``N``
   doubled to 1e-6 relative cost), screened at ``N = 16`` first; the extremal is tried once more
   from a screened path. Refined plans are sorted by cost; the cheapest is the plan.

Speed (benchmarks/bench_global.py): the extremal refinement and the batched grid descents took
the two-radar benchmark from 2.0 s to 0.22 s and the 10-radar field from 4.8 s to 0.53 s of CPU;
the direct method's refinement, SLSQP on ~1e3 exact segment-exposure evaluations per class, was
80-95% of the time before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import map_coordinates

from ..errors import PlanningError
from ..exposure import path_exposure, path_length
from ..numerics.blas_threads import single_blas_thread
from ..numerics.ranking import cheapest_first
from ..plan import CONSTRAINT_TOLERANCE, HomotopyClass, Plan, polyline_plan
from ..problem import PlannerEntry, PlanningProblem, require
from ..threats import Threat
from ..signature_exposure import direction_averaged_rcs
from .direct import DEFAULT_SAMPLES, DEFAULT_TOLERANCE, SIGNATURE_SEGMENTS, plan_along
from .extremal import solve_extremal

__all__ = ["METHOD", "ENTRY", "GRID_POINTS", "MAX_CANDIDATES", "CANDIDATE_SAMPLES", "GlobalSolution", "Region", "plan_global",
           "homotopy_class", "through_cost", "accepts", "solve"]

METHOD = "global"

GRID_POINTS = 161
"""Grid nodes along the longer side of the region (the classes only need the grid; the cost is exact)."""

CANDIDATE_SAMPLES = 512
"""Spline samples of the candidates' refinement (their cost is within ~1e-5 of a 2048-sample path's)."""

MAX_CANDIDATES = 8
"""At most this many classes (the cheapest on the grid) are refined."""

# A class whose grid through-cost exceeds the best one's by more than this factor is not refined:
# the grid cost is within a few per cent of the refined one (observed below 3% at GRID_POINTS).
_CANDIDATE_RATIO = 1.5
# Every class is first refined to this N; one whose cost there exceeds the best class's by more than
# _SCREEN_MARGIN (relative) is not refined further: refinement beyond N = 16 lowered costs by less
# than 2e-3 relative in the fields tried, so such a class cannot win.
_SCREEN_SEGMENTS = 16
# ... at this many spline samples (their chord error, ~2e-4 relative, is far below the margin).
_SCREEN_SAMPLES = 128
_SCREEN_MARGIN = 0.05
# The bisection in log w stops when the grid optimum's length is within this fraction below the budget.
_BUDGET_BAND = 0.03
_BISECTIONS = 24
# The region's narrower side has at least this many cells.
_MIN_CELLS_ACROSS = 24
# A length within this fraction of the distance leaves only the straight segment.
_STRAIGHT = 1e-9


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


@dataclass(frozen=True)
class GlobalSolution:
    """What the global planner computed on its grid.

    Attributes
    ----------
    region : Region
    east, north : numpy.ndarray, shape (nu, nv)
        The grid nodes, m.
    through_cost : numpy.ndarray, shape (nu, nv)
        ``T_s + T_g``: the best grid cost of ``integral (G + w) ds`` through each node (NaN outside
        the region).
    weight : float
        The ``w`` of the last eikonal solve, exposure per m (the length weight plus the budget's
        multiplier).
    guides : tuple of numpy.ndarray
        The grid path of every class refined, east/north m (same order as ``classes``).
    classes : tuple of HomotopyClass
        The classes of the guides.
    grid_costs : tuple of float
        Their grid through-costs.
    eikonal_solves : int
        Fast-marching solves made (two per weight tried).
    """

    region: Region
    east: np.ndarray
    north: np.ndarray
    through_cost: np.ndarray
    weight: float
    guides: tuple[np.ndarray, ...]
    classes: tuple[HomotopyClass, ...]
    grid_costs: tuple[float, ...]
    eikonal_solves: int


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


def _reference_cost(problem: PlanningProblem) -> float:
    """Exposure plus ``length_weight`` times length of the cheapest of a few simple paths (an upper bound)."""
    s, f = np.asarray(problem.start), np.asarray(problem.goal)
    normal = np.array([-(f - s)[1], (f - s)[0]])
    paths = [np.array([s, f])] + [np.array([s, 0.5 * (s + f) + k * normal, f]) for k in (-1.0, -0.5, -0.25, 0.25,
                                                                                          0.5, 1.0)]
    w = problem.length_weight or 0.0
    return min(path_exposure(p, problem.threats, problem.signature, problem.altitude) + w * path_length(p)
               for p in paths)


def _region(problem: PlanningProblem) -> Region:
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
        bound = _reference_cost(problem) / problem.length_weight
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
class _Grid:
    region: Region
    u: np.ndarray          # (nu,) along, m
    v: np.ndarray          # (nv,) across, m
    points: np.ndarray     # (nu, nv, 2) east/north
    rate: np.ndarray       # (nu, nv) exposure rate G, clipped near threats
    outside: np.ndarray    # (nu, nv) bool, masked
    spacing: float
    length_scale: float    # the start-goal distance, m
    rate_scale: float      # the median rate over the region (exposure per m)


def _grid(problem: PlanningProblem, region: Region, points_per_side: int) -> _Grid:
    width_u, width_v = np.diff(region.along)[0], np.diff(region.across)[0]
    spacing = max(min(max(width_u, width_v) / (points_per_side - 1), min(width_u, width_v) / _MIN_CELLS_ACROSS),
                  max(width_u, width_v) / (4 * points_per_side))
    # two cells of margin so that the start and goal (on the box of a max_range disk) are inside
    u = np.arange(region.along[0] - 2 * spacing, region.along[1] + 2.5 * spacing, spacing)
    v = np.arange(region.across[0] - 2 * spacing, region.across[1] + 2.5 * spacing, spacing)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    points = region.to_world(uu, vv)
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
    return _Grid(region, u, v, points, rate, outside, spacing, d, rate_scale)


def _travel_time(grid: _Grid, source: np.ndarray, weight: float) -> np.ndarray:
    """Fast-marching cost-to-come of ``integral (G + w) ds`` from ``source`` (east/north m); inf outside."""
    import skfmm  # imported on first use: importing rosefly.guidance does not need it

    r = np.hypot(*(grid.points - source).transpose(2, 0, 1))
    radius = 1.5 * grid.spacing
    # solved in units of the start-goal distance and the straight line's mean rate (physical rates of
    # 1e-16 per m give speeds the solver cannot take), then scaled back
    phi = np.ma.MaskedArray((r - radius) / grid.length_scale, mask=grid.outside & (r > radius))
    speed = grid.rate_scale / (grid.rate + weight)
    t = skfmm.travel_time(phi, speed, dx=float(grid.spacing / grid.length_scale), order=2)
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


class _Descent:
    """Gradient descent of a travel-time field to its source: the best path from a point."""

    def __init__(self, grid: _Grid, time: np.ndarray, source: np.ndarray) -> None:
        finite = np.isfinite(time)
        top = np.max(time[finite]) if np.any(finite) else 1.0
        filled = np.where(finite, time, 2.0 * top)
        self.grid, self.source = grid, source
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
            raise PlanningError("the global planner's path descent did not reach its source (a travel-time field "
                                "without a path to the start or goal)")
        return [np.vstack([np.array(t), source_uv]) for t in traces]


@dataclass(frozen=True)
class _Fields:
    weight: float
    cost_start: np.ndarray
    cost_goal: np.ndarray
    through: np.ndarray
    start_descent: _Descent
    goal_descent: _Descent

    def best_node(self) -> tuple[int, int]:
        return np.unravel_index(np.nanargmin(self.through), self.through.shape)

    def path_through(self, grid: _Grid, uv: np.ndarray) -> np.ndarray:
        """East/north path from start to goal through ``uv`` (along/across m)."""
        first = self.start_descent.path(uv)[::-1]
        second = self.goal_descent.path(uv)
        uvs = np.vstack([first, second[1:]])
        return grid.region.to_world(uvs[:, 0], uvs[:, 1])

    def paths_through(self, grid: _Grid, uvs: np.ndarray) -> list[np.ndarray]:
        """:meth:`path_through` for several points, shape (m, 2) along/across m, descended together."""
        firsts, seconds = self.start_descent.paths(uvs), self.goal_descent.paths(uvs)
        out = []
        for first, second in zip(firsts, seconds):
            both = np.vstack([first[::-1], second[1:]])
            out.append(grid.region.to_world(both[:, 0], both[:, 1]))
        return out


def _fields(grid: _Grid, problem: PlanningProblem, weight: float) -> _Fields:
    s, f = np.asarray(problem.start), np.asarray(problem.goal)
    ts, tg = _travel_time(grid, s, weight), _travel_time(grid, f, weight)
    return _Fields(weight, ts, tg, through_cost(ts, tg), _Descent(grid, ts, s), _Descent(grid, tg, f))


def _budget_weight(grid: _Grid, problem: PlanningProblem) -> tuple[_Fields, int]:
    """The fields at the weight that meets the length budget (bisection in log w); and the solves made."""
    base = problem.length_weight or 0.0
    fields = _fields(grid, problem, base)
    solves = 2
    limit = problem.length_limit
    if limit is None:
        return fields, solves
    budget = limit[1]

    def length_at(f: _Fields) -> float:
        i, j = f.best_node()
        return path_length(f.path_through(grid, np.array([grid.u[i], grid.v[j]])))

    if length_at(fields) <= budget:  # the budget is slack at the given weight (an exact length is stretched
        return fields, solves         # by the refinement)
    # the typical rate sets the scale of the multiplier
    scale = grid.rate_scale
    low, high = base, base + scale
    best = None
    for _ in range(_BISECTIONS):  # grow until short enough
        trial = _fields(grid, problem, high)
        solves += 2
        if length_at(trial) <= budget:
            best = trial
            break
        low, high = high, base + 10.0 * (high - base)
    if best is None:
        return trial, solves  # the refinement enforces the budget
    for _ in range(_BISECTIONS):
        middle = base + math.sqrt(max(low - base, 1e-30 * scale) * (high - base))
        trial = _fields(grid, problem, middle)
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


def _ray_minima(grid: _Grid, fields: _Fields, origin_uv: np.ndarray, direction: float) -> list[np.ndarray]:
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


def _candidate_guides(grid: _Grid, fields: _Fields,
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
            seeds.extend(_ray_minima(grid, fields, uv, direction))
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


# A class whose grid path is shorter than this fraction of a length budget is tried as a free
# extremal first: the budget is most likely slack for it, and the fixed-length solve at the budget
# would look for a longer extremal first (0.1-1 s instead of 5-40 ms, measured on seeded fields).
_SLACK_GUIDE = 0.95
# A grid path longer than this multiple of the budget (a class whose unconstrained best is far
# too long) is not a start for the extremal: the fixed-length solve fails from it after ~0.6 s.
# Such a class is screened by the direct method, and the extremal tried from the screened path.
_LONG_GUIDE = 1.1


def _extremal_candidate(problem: PlanningProblem, guide: np.ndarray, cls: HomotopyClass,
                        samples: int) -> Plan | None:
    """The class's Euler-Lagrange extremal from its grid path, or None where that does not apply.

    :func:`~rosefly.guidance.planners.extremal.solve_extremal` (Eq. 6.21-6.22 along arc length, the length
    multiplier solved for) refines a grid path in 5-50 ms where the direct method's doubling of
    ``N`` takes 0.2-5 s (measured on seeded 3-10 radar fields), and agrees with a fine direct solve
    to ~1e-8. It handles a length budget or an exact length, not ``max_range`` or a
    ``length_weight``; a solve that does not converge, leaves the class, or breaks the budget is
    discarded (None) and the direct method refines the class instead.
    """
    if (problem.max_range is not None or problem.length_weight is not None or problem.length_limit is None
            or problem.signature is not None):  # the extremal assumes an isotropic target
        return None
    name, budget = problem.length_limit
    if path_length(guide) > _LONG_GUIDE * budget:
        return None
    attempts: list[dict[str, float | None]] = []
    if name == "length":
        attempts.append({"length": budget})
    else:
        if path_length(guide) < _SLACK_GUIDE * budget:
            attempts.append({})  # the free extremal: accepted only if it is within the budget
        attempts.append({"max_length": budget})
    for kwargs in attempts:
        try:
            sol = solve_extremal(problem.start, problem.goal, problem.threats, guide, samples=samples, **kwargs)
        except PlanningError:
            continue
        if homotopy_class(sol.path, problem.threats) != cls:
            continue
        if name == "max_length" and sol.length > budget * (1.0 + CONSTRAINT_TOLERANCE):
            continue
        details = {"extremal": True, "nodes": sol.nodes, "residual": sol.residual,
                   "constrained": sol.constrained, "converged": True}
        if sol.constrained and math.isfinite(sol.multiplier):
            details["lambda"] = sol.multiplier
        plan = polyline_plan(sol.path, problem.threats, METHOD, course=sol.course,
                             length=sol.length if sol.constrained else None, details=details, solution=sol)
        if math.isfinite(plan.cost):
            return replace(plan, homotopy=cls)
    return None


def _objective(plan: Plan, problem: PlanningProblem) -> float:
    """Exposure plus the length weight times the length: what the problem minimises."""
    return plan.cost + (problem.length_weight or 0.0) * plan.length


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_global(problem: PlanningProblem, *, grid_points: int = GRID_POINTS,
                tolerance: float = DEFAULT_TOLERANCE, samples: int = DEFAULT_SAMPLES) -> Plan:
    """The cheapest path of every homotopy class found on a grid, refined; the cheapest of them all.

    Parameters
    ----------
    problem : PlanningProblem
        Well posed, with a length term (``max_length``, ``length``, ``length_weight``) or
        ``max_range``.
    grid_points : int
        Grid nodes along the longer side of the region (at least 21).
    tolerance : float
        Relative cost change that ends each refinement (Eq. 5.2).
    samples : int
        Segments of the returned path. Every class is refined at ``min(samples,
        CANDIDATE_SAMPLES)`` until ``N`` settles; the cheapest is then solved once more at
        ``samples`` from its settled knots.

    Returns
    -------
    Plan
        ``method = "global"``; ``cost`` the exact exposure of ``path``; ``candidates`` one refined
        plan per class found, cheapest first (in exposure plus ``length_weight`` times length),
        the plan first; ``homotopy`` its class; ``solution`` a :class:`GlobalSolution`. Details:
        ``classes`` (refined classes), ``eikonal_solves``, ``weight`` (``w``, exposure per m),
        ``grid_points``, the region's box (``box_along_min`` ... ``box_across_max``, m in start-goal
        axes) and those of the refined plan: ``extremal`` (True: refined as the Euler-Lagrange
        extremal, with ``nodes``, ``residual``, ``constrained``; False: by the direct method, with
        ``segments``, ``converged``...), ``lambda`` where a length constraint is active.

    Raises
    ------
    PlanningError
        A problem the planner does not take (see :func:`accepts`), or no class could be refined.
    """
    if not isinstance(grid_points, int) or grid_points < 21:
        raise PlanningError(f"grid_points must be an integer >= 21, got {grid_points!r}")
    require(problem, ENTRY)
    limit = problem.length_limit
    if limit is not None and limit[1] <= problem.distance * (1.0 + _STRAIGHT):
        # a budget equal to the distance admits the straight segment only
        straight = polyline_plan([problem.start, problem.goal], problem.threats, METHOD,
                                 details={"classes": 1, "eikonal_solves": 0}, signature=problem.signature,
                                 altitude=problem.altitude)
        cls = homotopy_class(straight.path, problem.threats)
        straight = replace(straight, homotopy=cls)
        return replace(straight, candidates=(straight,))
    region = _region(problem)
    grid = _grid(problem, region, grid_points)
    fields, solves = _budget_weight(grid, problem)
    guides = _candidate_guides(grid, fields, problem)
    refined: dict[tuple[int, ...], Plan] = {}

    def keep(p: Plan) -> None:
        cls = homotopy_class(p.path, problem.threats)
        p = replace(p, homotopy=cls)
        if cls.left not in refined or _objective(p, problem) < _objective(refined[cls.left], problem):
            refined[cls.left] = p

    pending: list[np.ndarray] = []
    for _, cls, guide in guides:  # the extremal first (tens of ms); the direct method where it fails
        p = _extremal_candidate(problem, guide, cls, samples)
        if p is None:
            pending.append(guide)
        else:
            keep(p)
    coarse: list[tuple[Plan, np.ndarray]] = []
    errors = []
    candidate_samples = min(samples, CANDIDATE_SAMPLES)
    # a signature-weighted problem chatters beyond a few knots (direct.SIGNATURE_SEGMENTS): N is capped there
    capped = {} if problem.signature is None else {"max_segments": SIGNATURE_SEGMENTS}
    for guide in pending:  # every such class at N = 16 first: cheap, and a bound on what it can reach
        try:
            p = plan_along(problem, guide, method=METHOD, tolerance=tolerance,
                           samples=min(samples, _SCREEN_SAMPLES), coarse_samples=None, max_segments=_SCREEN_SEGMENTS)
        except PlanningError as exc:  # no feasible path in this class (e.g. a go-around beyond the budget)
            errors.append(str(exc))
            continue
        coarse.append((p, guide))
    if not coarse and not refined:
        raise PlanningError("the global planner could not refine any of its grid paths: " + "; ".join(errors))
    best_coarse = min([_objective(p, problem) for p, _ in coarse] + [_objective(p, problem) for p in refined.values()])
    for p, guide in coarse:
        if _objective(p, problem) * (1.0 - _SCREEN_MARGIN) <= best_coarse:
            # the extremal again, from the screened path (a grid path that breaks the budget, or
            # doubles back, is a poor start for it; the screened one is feasible and smooth)
            extremal = _extremal_candidate(problem, np.asarray(p.path), homotopy_class(p.path, problem.threats),
                                           samples)
            if extremal is not None and _objective(extremal, problem) <= _objective(p, problem):
                keep(extremal)
                continue
            p = plan_along(problem, guide, method=METHOD, tolerance=tolerance, samples=candidate_samples,
                           coarse_samples=None, **capped)
        else:
            gap = _objective(p, problem) / best_coarse - 1.0
            p = replace(p, converged=False,
                        message=f"not refined beyond N = {_SCREEN_SEGMENTS}: {100 * gap:.3g}% above the best class there",
                        details={**dict(p.details), "converged": False})
        keep(replace(p, details={**dict(p.details), "extremal": False}))
    if not refined:
        raise PlanningError("the global planner could not refine any of its grid paths: " + "; ".join(errors))
    # mirror-image classes (two_radars_around's north and south) tie to the last bits: the class
    # whose tuple of threats on the left sorts first wins, whatever the rounding
    ordered = cheapest_first(refined.values(), lambda p: _objective(p, problem), lambda p: p.homotopy.left)
    if samples > CANDIDATE_SAMPLES and not ordered[0].details["extremal"]:
        # the winner once more, finely sampled, from its own settled path at its settled N
        n = int(ordered[0].details["segments"])
        try:
            polished = plan_along(problem, ordered[0].path, method=METHOD, tolerance=tolerance, samples=samples,
                                  initial_segments=n, max_segments=n, coarse_samples=None)
        except PlanningError:
            polished = None
        if polished is not None and _objective(polished, problem) <= _objective(ordered[0], problem):
            settled = ordered[0].details
            polished = replace(polished, homotopy=homotopy_class(polished.path, problem.threats),
                               converged=ordered[0].converged, message=ordered[0].message,
                               details={**dict(polished.details), "converged": settled["converged"],
                                        "cost_change": settled["cost_change"],
                                        "refinements": settled["refinements"]})
            if polished.homotopy == ordered[0].homotopy:
                ordered[0] = polished
    solution = GlobalSolution(region=region, east=grid.points[..., 0], north=grid.points[..., 1],
                              through_cost=fields.through, weight=fields.weight,
                              guides=tuple(g for _, _, g in guides), classes=tuple(c for _, c, _ in guides),
                              grid_costs=tuple(c for c, _, _ in guides), eikonal_solves=solves)
    box = {"box_along_min": region.along[0], "box_along_max": region.along[1],
           "box_across_min": region.across[0], "box_across_max": region.across[1]}
    common = {"classes": len(ordered), "eikonal_solves": solves, "weight": fields.weight, "grid_points": grid_points,
              **box}
    candidates = tuple(replace(p, details={**dict(p.details), **common}) for p in ordered)
    best = replace(candidates[0], solution=solution)
    return replace(best, candidates=(best, *candidates[1:]))


def accepts(problem: PlanningProblem) -> str | None:
    """None for several threats (or a length weight) with a length term or ``max_range``; else why not."""
    if len(problem.threats) < 2 and problem.length_weight is None:
        return (f"method {METHOD!r} plans among several threats (or with a length_weight); for one threat use "
                "'closed-form', 'constrained' or 'direct' (or 'auto')")
    if not (problem.has_length_term or problem.max_range is not None):
        return (f"method {METHOD!r} needs a bounded problem: a length term (max_length, length or length_weight) "
                "or max_range")
    return None


def solve(problem: PlanningProblem) -> Plan:
    """The global plan of a problem :func:`accepts`, with the default options."""
    return plan_global(problem)


ENTRY = PlannerEntry(METHOD, accepts, solve)
"""The global planner's registry entry."""
