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

from .. import checks
from ..errors import PlanningError
from ..exposure import path_exposure, path_length
from ..numerics.blas_threads import single_blas_thread
from ..numerics.ranking import cheapest_first
from ..plan import CONSTRAINT_TOLERANCE, HomotopyClass, Plan, polyline_plan
from ..problem import PlannerEntry, PlanningProblem, require
from .direct import DEFAULT_SAMPLES, DEFAULT_TOLERANCE, MAX_SAMPLES, SIGNATURE_SEGMENTS, plan_along
from .extremal import solve_extremal
from .global_field import (MAX_CANDIDATES, Region, budget_weight, candidate_guides, grid_of, homotopy_class,
                           region_of, through_cost)

__all__ = ["METHOD", "ENTRY", "GRID_POINTS", "MAX_GRID_POINTS", "TERRAIN_TOLERANCE", "MAX_CANDIDATES",
           "CANDIDATE_SAMPLES", "GlobalSolution", "Region", "plan_global",
           "homotopy_class", "through_cost", "accepts", "solve"]

METHOD = "global"

GRID_POINTS = 161
"""Grid nodes along the longer side of the region (the classes only need the grid; the cost is exact)."""

MAX_GRID_POINTS = 1601
"""Most grid nodes along the region's longer side (2.6 million nodes; the eikonal solves grow with
their square, and a grid without a limit is a hang)."""

CANDIDATE_SAMPLES = 512
"""Spline samples of the candidates' refinement (their cost is within ~1e-5 of a 2048-sample path's)."""


TERRAIN_TOLERANCE = 1e-3
"""The least relative cost change that ends a refinement over terrain.

The masked cost is defined to the masking rasters' resolution (a sample within a cell of a shadow's
edge may be seen or hidden; the ray-test evaluator and the plan's cost differ by 1e-3 relative on the
shipped example), and the refinement's smooth surrogate still changed by 3e-4 between ``N = 64`` and
128 as its knots resolve the raster's cells: refining beyond that chases the raster, not the terrain.
"""

# Every class is first refined to this N; one whose cost there exceeds the best class's by more than
# _SCREEN_MARGIN (relative) is not refined further: refinement beyond N = 16 lowered costs by less
# than 2e-3 relative in the fields tried, so such a class cannot win.
_SCREEN_SEGMENTS = 16
# ... at this many spline samples (their chord error, ~2e-4 relative, is far below the margin).
_SCREEN_SAMPLES = 128
_SCREEN_MARGIN = 0.05
# A length within this fraction of the distance leaves only the straight segment.
_STRAIGHT = 1e-9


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
            or problem.signature is not None  # the extremal assumes an isotropic target
            or problem.terrain is not None):  # ... and a rate that every threat adds everywhere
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


# A warm start's candidate is a seed of the re-plan when the new start lies within this fraction of the
# start-goal distance of its path (the aircraft flies the last plan within its tracking error).
_ON_PATH = 0.02


def _remainders(warm: Plan, problem: PlanningProblem) -> dict[tuple[int, ...], np.ndarray]:
    """The rest of each of ``warm``'s candidates from ``problem.start`` to the goal, by its class.

    The class is among ``problem``'s threats (a re-plan's: the new ones included).

    Only candidates that pass within :data:`_ON_PATH` of the start and end at the goal are kept: the
    start is prepended to the path beyond its nearest point.
    """
    out: dict[tuple[int, ...], np.ndarray] = {}
    start, goal = np.asarray(problem.start), np.asarray(problem.goal)
    for c in warm.candidates or (warm,):
        path = np.asarray(c.path, dtype=float)
        if len(path) < 2 or np.hypot(*(path[-1] - goal)) > 1e-9 * max(1.0, problem.distance):
            continue
        a, d = path[:-1], np.diff(path, axis=0)
        t = np.clip(np.einsum("ij,ij->i", start - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
        gap = np.hypot(*(a + t[:, None] * d - start).T)
        k = int(np.argmin(gap))
        if gap[k] > _ON_PATH * problem.distance:
            continue
        rest = np.vstack([start, path[k + 1:]])
        if len(rest) < 2 or not math.isfinite(path_length(rest)):
            continue
        cls = homotopy_class(rest, problem.threats)
        out.setdefault(cls.left, rest)
    return out


def _path_objective(path: np.ndarray, problem: PlanningProblem) -> float:
    """Exposure plus the length weight times the length of a polyline (east/north m)."""
    return path_exposure(path, problem.threats, problem.signature, problem.altitude) + \
        (problem.length_weight or 0.0) * path_length(path)


def _objective(plan: Plan, problem: PlanningProblem) -> float:
    """Exposure plus the length weight times the length: what the problem minimises."""
    return plan.cost + (problem.length_weight or 0.0) * plan.length


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_global(problem: PlanningProblem, *, grid_points: int = GRID_POINTS,
                tolerance: float = DEFAULT_TOLERANCE, samples: int = DEFAULT_SAMPLES, warm: Plan | None = None) -> Plan:
    """The cheapest path of every homotopy class found on a grid, refined; the cheapest of them all.

    Parameters
    ----------
    problem : PlanningProblem
        Well posed, with a length term (``max_length``, ``length``, ``length_weight``) or
        ``max_range``.
    grid_points : int
        Grid nodes along the longer side of the region (21 to :data:`MAX_GRID_POINTS`).
    tolerance : float
        Relative cost change that ends each refinement (Eq. 5.2); over terrain at least
        :data:`TERRAIN_TOLERANCE`.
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
    checks.instance(problem, PlanningProblem, "problem")
    grid_points = checks.integer(grid_points, "grid_points", minimum=21, maximum=MAX_GRID_POINTS)
    samples = checks.integer(samples, "samples", minimum=8, maximum=MAX_SAMPLES)
    checks.relative_tolerance(tolerance)
    if warm is not None and not isinstance(warm, Plan):
        raise PlanningError(f"warm must be the last Plan of a re-plan (or None), got {type(warm).__name__}",
                            field="warm")
    require(problem, ENTRY)
    if problem.terrain is not None:
        tolerance = max(tolerance, TERRAIN_TOLERANCE)
    limit = problem.length_limit
    if limit is not None and limit[1] <= problem.distance * (1.0 + _STRAIGHT):
        # a budget equal to the distance admits the straight segment only
        straight = polyline_plan([problem.start, problem.goal], problem.threats, METHOD,
                                 details={"classes": 1, "eikonal_solves": 0}, signature=problem.signature,
                                 altitude=problem.altitude, masking=problem.masking)
        cls = homotopy_class(straight.path, problem.threats)
        straight = replace(straight, homotopy=cls)
        return replace(straight, candidates=(straight,))
    region = region_of(problem)
    grid = grid_of(problem, region, grid_points)
    warm_weight = warm.solution.weight if warm is not None and isinstance(warm.solution, GlobalSolution) else None
    fields, solves = budget_weight(grid, problem, warm_weight)
    guides = candidate_guides(grid, fields, problem)
    seeds = {} if warm is None else _remainders(warm, problem)
    refined: dict[tuple[int, ...], Plan] = {}

    def keep(p: Plan) -> None:
        cls = homotopy_class(p.path, problem.threats)
        p = replace(p, homotopy=cls)
        if cls.left not in refined or _objective(p, problem) < _objective(refined[cls.left], problem):
            refined[cls.left] = p

    pending: list[np.ndarray] = []
    for _, cls, guide in guides:  # the extremal first (tens of ms); the direct method where it fails
        seed = seeds.get(cls.left)
        # the last plan's path first where it is the better start (it exposes less than the grid path:
        # one that runs by the new threat is a slow start, the extremal then fails from it in ~0.5 s)
        p = None if seed is None or _path_objective(seed, problem) > _path_objective(guide, problem) else \
            _extremal_candidate(problem, seed, cls, samples)
        if p is None:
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
    """None for several threats (or a length weight, or terrain) with a length term or ``max_range``; else why not."""
    if len(problem.threats) < 2 and problem.length_weight is None and problem.terrain is None:
        return (f"method {METHOD!r} plans among several threats (or with a length_weight); for one threat use "
                "'closed-form', 'constrained' or 'direct' (or 'auto')")
    if not (problem.has_length_term or problem.max_range is not None):
        return (f"method {METHOD!r} needs a bounded problem: a length term (max_length, length or length_weight) "
                "or max_range")
    return None


def solve(problem: PlanningProblem) -> Plan:
    """The global plan of a problem :func:`accepts`, with the default options."""
    return plan_global(problem)


ENTRY = PlannerEntry(METHOD, accepts, solve, terrain=True)
"""The global planner's registry entry."""
