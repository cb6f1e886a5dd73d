"""The direct planner's entries: ``plan_direct`` (refined in ``N``), ``solve_direct`` (fixed ``N``), ``plan_along``.

:func:`plan_direct` screens the families at the coarsest ``N`` (:mod:`.screening`), then doubles
``N``, each solve warm-started from the last, until the cost changes by less than a relative
tolerance (Eq. 5.2), and polishes the last solve (:mod:`.polish`). :func:`plan_along` does the
same in the family of offsets normal to a guide path (a global planner's homotopy class). The
method itself is described in :mod:`rosefly.guidance.planners.direct`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from ... import checks
from ...errors import PlanningError, PlanningWarning
from ...numerics.blas_threads import single_blas_thread
from ...plan import Plan, polyline_plan
from ...problem import PlannerEntry, PlanningProblem, as_problem, check_well_posed, require
from ...threats import Threat
from .polish import _polished
from .screening import _best_family, _candidate_problems, _refined_guess
from .slsqp import DirectSolution, _best_start
from .transcription import GUIDE_POINTS, _SEARCH_RADIUS, _guide_curve, _guide_family, _make_family, _normalised, _Problem

__all__ = ["DirectSolution", "solve_direct", "plan_direct", "plan_along", "GUIDE_POINTS", "SIGNATURE_SEGMENTS", "DEFAULT_TOLERANCE", "DEFAULT_SAMPLES", "METHOD",
           "ENTRY", "accepts", "solve", "MAX_SEGMENTS", "MAX_SAMPLES"]

METHOD = "direct"

DEFAULT_TOLERANCE = 1e-6
"""Relative change of the cost between two refinements that ends them (Eq. 5.2)."""

DEFAULT_SAMPLES = 2048
"""Number of straight segments of a smooth path (its chord error is ~1e-7 relative)."""

MAX_SEGMENTS = 4096
"""Largest ``N`` the direct planner takes (Hebert's polyline needs ``N`` near 1000 for 1e-6; 1e9 ran for
minutes before failing, found by fuzzing, issue 30)."""

MAX_SAMPLES = 1 << 17
"""Most segments of a smooth path (131 072; the default is 2048, and 1e9 asked for 37 GiB)."""

# Samples of the spline on which plan_direct compares its families at the first N.
_SCREEN_SAMPLES = 512


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def solve_direct(start: ArrayLike, goal: ArrayLike, threats: Threat | Iterable[Threat], segments: int, *,
                 max_length: float | None = None, length: float | None = None,
                 max_range: float | None = None, smooth: bool = False,
                 samples: int = DEFAULT_SAMPLES, length_weight: float | None = None) -> DirectSolution:
    """Direct solve with a fixed number of pieces ``N`` (Sec. 5.2).

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m.
    threats : Threat or iterable of Threat
        Exposure is summed over them.
    segments : int
        ``N >= 2``: the path has ``N - 1`` optimised waypoints.
    max_length, length : float, optional
        Fuel limit or exact path length, m (at most one).
    max_range : float, optional
        Keep-in distance from every threat, m.
    smooth : bool
        False: the ``N``-segment polyline (Hebert's method, Table 5.1). True: the cubic spline
        through the knots, sampled as ``samples`` segments.
    samples : int
        Segments of a smooth path (at least ``4 N`` are used).
    length_weight : float, optional
        Exposure per metre added to the integrand (``integral (G + w) ds``).

    Returns
    -------
    DirectSolution
        The best of the initial guesses tried (both sides of the threats near the start-goal
        line for the lateral family) and, with several threats, of the families tried (lateral,
        and polar about each threat seeing start and goal at least 10 deg apart).

    Raises
    ------
    NoOptimalPathError
        One threat, ``theta_f`` at or beyond the existence limit and no constraint.
    InfeasiblePlanError
        A length below the start-goal distance, or an end point beyond ``max_range``.
    PlanningError
        Bad input, or no feasible path found.
    """
    segments = checks.integer(segments, "segments", minimum=2, maximum=MAX_SEGMENTS)
    samples = checks.integer(samples, "samples", minimum=2, maximum=MAX_SAMPLES)
    posed = PlanningProblem(start, goal, threats, max_length=max_length, length=length, max_range=max_range,
                            length_weight=length_weight)
    require(posed, ENTRY)
    _, _, solution, _, iterations = _best_family(_candidate_problems(_normalised(posed)), lambda _: int(segments),
                                                 smooth, int(samples))
    return replace(solution, iterations=iterations)


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def _checked_options(tolerance: object, samples: object, max_segments: object) -> tuple[int, int]:
    """The options :func:`plan_direct` and :func:`plan_along` share, checked: ``samples`` and ``max_segments``."""
    checks.relative_tolerance(tolerance)
    return (checks.integer(samples, "samples", minimum=2, maximum=MAX_SAMPLES),
            checks.integer(max_segments, "max_segments", minimum=2, maximum=MAX_SEGMENTS))


def plan_direct(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                threats: Threat | Iterable[Threat] | None = None, *,
                max_length: float | None = None, length: float | None = None,
                max_range: float | None = None, tolerance: float = DEFAULT_TOLERANCE,
                smooth: bool = True, samples: int = DEFAULT_SAMPLES, initial_segments: int | None = None,
                max_segments: int = 128, length_weight: float | None = None) -> Plan:
    """Minimum-exposure plan by the direct method, refined until the cost settles (Eq. 5.2).

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem (then none of ``goal``, ``threats``, ``max_length``, ``length``,
        ``max_range``), or the start (east, north), m.
    goal : array_like, shape (2,), optional
        East/north goal, m.
    threats : Threat or iterable of Threat, optional
        Exposure is summed over them.
    max_length : float, optional
        Fuel limit, m.
    length : float, optional
        Exact path length, m.
    max_range : float, optional
        Keep-in: every point of the path stays within this distance of every threat, m
        (Sec. 5.2.2).
    tolerance : float
        Relative change of the cost between ``N`` and ``2 N`` that ends the refinement.
    smooth : bool
        True (default): the path is the spline through the knots, sampled as ``samples``
        segments (smooth for a path follower). False: Hebert's ``N``-segment polyline (needs
        ``N`` near 1000 for 1e-6).
    samples : int
        Segments of a smooth path.
    initial_segments : int, optional
        First ``N`` (4 for the polar family, 8 for the lateral one); with several threats
        every family is solved at it and only the cheapest is refined.
    max_segments : int
        Largest ``N`` tried; the plan reports ``converged = False`` if the tolerance was not met.
    length_weight : float, optional
        Exposure per metre added to the integrand: minimises ``integral (G + w) ds``; the plan's
        ``cost`` is the exposure alone.

    Returns
    -------
    Plan
        ``method = "direct"``; ``cost`` is the exact exposure of ``path``; ``solution`` the
        :class:`DirectSolution` of the last refinement; ``converged`` False (and ``message``
        why) when the tolerance was not met within ``max_segments``. Diagnostics:
        ``segments`` (N), ``samples``, ``iterations`` (SLSQP, all solves), ``refinements``,
        ``converged``, ``cost_change`` (last relative change), ``polar`` (1 for the polar
        family), ``polar_threat`` (its threat's index in ``threats``, polar family only),
        ``families`` (how many families were compared at the first ``N``), and ``lambda``
        (``-d cost / d length``, exposure per m) when a length constraint is active.

    Raises
    ------
    NoOptimalPathError
        One threat with ``theta_f >= 60 deg`` (radar) or ``180 deg`` (passive) and none of
        ``max_length``, ``length``, ``max_range``.
    InfeasiblePlanError
        Constraints that no path meets.
    PlanningError
        Bad input; or, with several threats and no constraint, a best path that runs away
        towards infinite range or does not converge (no optimum exists: add ``max_length`` or
        ``max_range``). When the cheapest family is the polar one about a threat with
        ``k theta_f < pi`` and it converges (one threat dominates), the plan is returned.
    """
    samples, max_segments = _checked_options(tolerance, samples, max_segments)
    if initial_segments is not None:
        initial_segments = checks.integer(initial_segments, "initial_segments", minimum=2, maximum=max_segments)
    posed = as_problem(start, goal, threats, max_length=max_length, length=length, max_range=max_range,
                       length_weight=length_weight)
    require(posed, ENTRY)
    problem = _normalised(posed)
    candidates = _candidate_problems(problem)

    def first_segments(candidate: _Problem) -> int:
        return initial_segments or (4 if candidate.family == "polar" else 8)

    for n in {first_segments(c) for c in candidates}:
        if n < 2 or n > max_segments:
            raise PlanningError(f"initial_segments must lie in [2, max_segments = {max_segments}], got {n}")
    # Several threats: every family at its coarsest N (cheap), then only the cheapest is refined.
    # The families are compared on a spline sampled at _SCREEN_SAMPLES points (the knots, the
    # unknowns, do not depend on the sampling): the cheapest is then solved again, sampled in full,
    # from its knots (radar_field_direct's 9 families: 7.7 s of its 14 s, at 2048 samples).
    screen = min(samples, _SCREEN_SAMPLES) if smooth and len(candidates) > 1 else samples
    problem, family, solution, x, iterations = _best_family(candidates, first_segments, smooth, screen)
    if screen < samples:
        try:
            full = _make_family(problem, family.segments, smooth, samples)
            solution, x = _best_start(problem, full, [x])
            family = full
            iterations += solution.iterations
        except PlanningError:  # the screened knots fail in full: compare the families in full
            problem, family, solution, x, more = _best_family(candidates, first_segments, smooth, samples)
            iterations += more  # (every family's iterations, the winner's among them)
    refinements, converged, change = 0, False, math.inf
    while 2 * family.segments <= max_segments:
        finer = _make_family(problem, 2 * family.segments, smooth, samples)
        guesses = [_refined_guess(family, x, finer)]
        try:
            refined, x_refined = _best_start(problem, finer, guesses)
        except PlanningError:  # SLSQP failed to finish a finer solve: keep the last (converged = False)
            break
        iterations += refined.iterations
        refinements += 1
        change = abs(refined.cost - solution.cost) / abs(refined.cost)
        family, x, solution = finer, x_refined, refined
        if change < tolerance:
            converged = True
            break
    solution, x = _polished(problem, family, x, solution)
    unbounded = problem.unbounded
    if solution.at_search_bound and unbounded:
        raise PlanningError(
            f"the direct planner's path runs out to the edge of its search region "
            f"({_SEARCH_RADIUS:g} times the problem size): no minimum-exposure path exists, only an "
            "infimum approached by ever longer paths (cf. Theorem 3.3.1). Add max_length or max_range.")
    if unbounded and not converged:
        raise PlanningError(
            f"the direct planner did not converge (relative cost change {change:.2g} > tolerance {tolerance:.2g} "
            f"with {solution.segments} segments): the problem may have no optimum (paths that run out "
            "towards infinite range keep lowering the cost). Add max_length or max_range, or raise "
            "max_segments.")
    message = ""
    if not converged:
        message = (f"the direct planner stopped before converging (relative cost change {change:.2g} > "
                   f"tolerance {tolerance:.2g} with {solution.segments} segments): the plan may be "
                   "sub-optimal; diagnostics['converged'] is False")
        warnings.warn(message, PlanningWarning, stacklevel=3)  # 3: past single_blas_thread's frame
    details = {"segments": solution.segments, "samples": solution.path.shape[0] - 1,
               "iterations": iterations, "refinements": refinements, "converged": converged,
               "cost_change": change, "tolerance": tolerance,
               "polar": problem.family == "polar", "families": len(candidates)}
    if problem.polar_threat is not None:
        details["polar_threat"] = problem.polar_threat
    if math.isfinite(solution.length_multiplier):
        details["lambda"] = solution.length_multiplier
    if posed.signature is not None:
        details["signature_weighted"] = True
    return polyline_plan(solution.path, posed.threats, METHOD, course=solution.course, details=details,
                         solution=solution, converged=converged, message=message, signature=posed.signature,
                         altitude=posed.altitude)


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_along(problem: PlanningProblem, guide: ArrayLike, *, method: str = METHOD,
               tolerance: float = DEFAULT_TOLERANCE, samples: int = DEFAULT_SAMPLES, initial_segments: int = 8,
               max_segments: int = 128, coarse_samples: int | None = 512) -> Plan:
    """The direct method started from a guide path, in the family of offsets normal to it.

    A global planner finds paths in several homotopy classes on a grid; this refines one of them
    with exact segment exposure (Sec. 5.2): the guide is smoothed into a spline, the knots move
    along its normals, ``N`` doubles from ``initial_segments`` until the cost (exposure plus
    ``length_weight`` times length) changes by less than ``tolerance`` (Eq. 5.2), under the
    problem's length and range constraints.

    Parameters
    ----------
    problem : PlanningProblem
        Well posed (:func:`~rosefly.guidance.problem.check_well_posed`).
    guide : array_like, shape (M, 2)
        East/north polyline from start to goal, m (its end points are replaced by the problem's).
    method : str
        The name the plan reports.
    tolerance, samples, max_segments
        As for :func:`plan_direct`.
    initial_segments : int
        First ``N``.
    coarse_samples : int or None
        Spline samples while ``N`` is being settled (None: ``samples`` throughout). At 512 the
        settled cost is within ~1e-5 of the finely sampled one, whose one final solve from the
        settled knots then takes few iterations.

    Returns
    -------
    Plan
        ``cost`` the exact exposure of ``path``; ``converged`` False when the tolerance was not met
        (no warning: the caller compares candidates). Details as :func:`plan_direct`'s, with
        ``objective`` (exposure plus weight times length).

    Raises
    ------
    PlanningError
        No feasible path found from the guide.
    """
    checks.instance(problem, PlanningProblem, "problem")
    check_well_posed(problem)
    samples, max_segments = _checked_options(tolerance, samples, max_segments)
    initial_segments = checks.integer(initial_segments, "initial_segments", minimum=2, maximum=max_segments)
    if coarse_samples is not None:
        coarse_samples = checks.integer(coarse_samples, "coarse_samples", minimum=2, maximum=MAX_SAMPLES)
    try:
        g = np.array(guide, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError(f"a guide path must be a finite (M >= 2, 2) array of east/north points, got {guide!r}") from None
    if g.ndim != 2 or g.shape[0] < 2 or g.shape[1] != 2 or not np.all(np.isfinite(g)):
        raise PlanningError(f"a guide path must be a finite (M >= 2, 2) array of east/north points, got shape "
                            f"{g.shape}")
    base = replace(_normalised(problem), family="along", polar_threat=None, frame=None, theta_f=0.0, r0=0.0, rf=0.0)
    g = (g - base.origin) / base.scale
    g[0], g[-1] = 0.0, base.goal
    curve = _guide_curve(g)
    objective = (lambda sol: sol.cost + base.length_weight * sol.length / base.scale)
    # the rounds that settle N sample the spline at min(samples, coarse_samples) points; the last
    # N is then solved once more at `samples` (warm: the knots have converged, only the chord error
    # of the sampling changes)
    coarse = min(samples, coarse_samples or samples)
    family = _guide_family(base, curve, initial_segments, coarse)
    solution, x = _best_start(base, family, [np.zeros(initial_segments - 1)])
    iterations, refinements, converged, change = solution.iterations, 0, False, math.inf
    while 2 * family.segments <= max_segments:
        finer = _guide_family(base, curve, 2 * family.segments, coarse)
        try:
            refined, x_refined = _best_start(base, finer, [_refined_guess(family, x, finer)])
        except PlanningError:  # a finer solve failed: keep the last (converged = False)
            break
        iterations += refined.iterations
        refinements += 1
        change = abs(objective(refined) - objective(solution)) / abs(objective(refined))
        family, x, solution = finer, x_refined, refined
        if change < tolerance:
            converged = True
            break
    if coarse < samples:
        final = _guide_family(base, curve, family.segments, samples)
        try:
            solution, x = _best_start(base, final, [x])
            iterations += solution.iterations
            family = final
        except PlanningError:
            pass  # keep the coarsely sampled path: its cost is still exact
    solution, x = _polished(base, family, x, solution)
    message = "" if converged else (f"stopped before converging (relative cost change {change:.2g} > tolerance "
                                    f"{tolerance:.2g} with {solution.segments} segments)")
    details = {"segments": solution.segments, "samples": solution.path.shape[0] - 1, "iterations": iterations,
               "refinements": refinements, "converged": converged, "cost_change": change, "tolerance": tolerance,
               "objective": objective(solution)}
    if math.isfinite(solution.length_multiplier):
        details["lambda"] = solution.length_multiplier
    if problem.signature is not None:
        details["signature_weighted"] = True
    if problem.terrain is not None:
        details["terrain_masked"] = True
    return polyline_plan(solution.path, problem.threats, method, course=solution.course, details=details,
                         solution=solution, converged=converged, message=message, signature=problem.signature,
                         altitude=problem.altitude, masking=problem.masking)


def accepts(problem: PlanningProblem) -> str | None:
    """The direct planner takes every well-posed problem: any threats, any constraints (always None)."""
    return None


SIGNATURE_SEGMENTS = 16
"""Largest ``N`` of a signature-weighted plan (issue 23).

The weighted problem assumes level flight with the heading along the path and no limit on the turn
rate, so a corner turns for free; with a strongly anisotropic target (a long thin ellipsoid, ~40 dB from
nose to beam) a zigzag that keeps the radar off the beam on every leg is cheaper than any smooth path,
and ever finer zigzags cheaper still (the infimum is a chattering relaxation, not a path): at
``R0 = Rf = 10 km``, ``theta_f = 45 deg``, 1500 m, ``EllipsoidRCS((6, 0.5, 0.5))`` and a 20 km budget,
``N = 128`` reached 1.3e-14 with 38 heading reversals against 8.3e-13 at ``N = 8`` and 16. Until the
plan models turns (bank and turn rate), :func:`solve` caps ``N`` here: the plan is the optimum among
splines through 17 knots, and reports ``converged`` False when ``N = 8 -> 16`` moved the cost by more
than the tolerance.
"""


def solve(problem: PlanningProblem) -> Plan:
    """The direct plan of a well-posed problem, with the default options of :func:`plan_direct`
    (``max_segments`` :data:`SIGNATURE_SEGMENTS` for a signature-weighted problem)."""
    if problem.signature is not None:
        return plan_direct(problem, max_segments=SIGNATURE_SEGMENTS)
    return plan_direct(problem)


ENTRY = PlannerEntry(METHOD, accepts, solve)
"""The direct planner's registry entry."""
