"""The direct method's search over families and initial guesses at the coarsest number of knots.

One threat has its own family; several get the lateral family and the polar family about each
threat that sees start and goal at least 10 deg apart (at most :data:`MAX_POLAR_FAMILIES`, the
most exposing). Each is solved from its initial guesses (a spiral about a single threat; both
sides of the threats near the start-goal line) and the cheapest family wins
(:func:`_best_family`); a finer ``N`` is warm-started from the last (:func:`_refined_guess`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from itertools import product

import numpy as np
from scipy.interpolate import CubicSpline

from ...errors import PlanningError
from ...exposure import segment_exposure
from ...numerics.ranking import cheapest
from .slsqp import DirectSolution, _best_start
from .transcription import _MIN_POLAR_ANGLE, _Family, _make_family, _polar_problem, _Problem

__all__ = ["MAX_POLAR_FAMILIES"]

# At most 2**_MAX_SIDE_THREATS initial guesses pass the threats nearest the line on either side.
_MAX_SIDE_THREATS = 4
# Initial guesses pass those threats at this lateral distance, in start-goal distances.
_CLEARANCE = 0.3
# With several threats, polar families are tried about at most this many threats: those that
# expose the straight start-goal line most (a polar family helps where one threat dominates, and the
# dominant one is among the most exposing). With the side guesses capped too, the first, coarsest
# round makes at most 1 + 2**_MAX_SIDE_THREATS + MAX_POLAR_FAMILIES solves whatever the number of
# threats, each costing time linear in it. Up to 8 qualifying threats nothing changes; a cap of 3
# was tried and lost 17% of cost on an 8-threat field (the winning polar threat was not among the
# 3 most exposing ones), so beyond 8 a better polar family may be missed.
MAX_POLAR_FAMILIES = 8


def _initial_guesses(problem: _Problem, family: _Family) -> list[np.ndarray]:
    """Starting knot values: a spiral about a single threat; both sides of threats near the line otherwise."""
    tau = family.tau_knots[1:-1]
    if problem.family == "polar":
        limit = problem.max_range if problem.max_range is not None else math.inf
        r = np.minimum(problem.r0 ** (1.0 - tau) * problem.rf**tau, limit)  # log-linear range: a spiral
        return [r**family.k]
    normal = np.array([-problem.goal[1], problem.goal[0]])
    along = [float(t.position @ problem.goal) for t in problem.threats]
    lateral = [float(t.position @ normal) for t in problem.threats]
    # the threats a path must pass on one side or the other: the nearest to the start-goal line
    candidates = sorted((i for i in range(len(along)) if -0.5 < along[i] < 1.5),
                        key=lambda i: abs(lateral[i]))[:_MAX_SIDE_THREATS]
    guesses = [np.zeros_like(tau)]
    for sides in product((-1.0, 1.0), repeat=len(candidates)):
        s = [0.0] + [float(np.clip(along[i], 0.05, 0.95)) for i in candidates] + [1.0]
        o = [0.0] + [lateral[i] + side * _CLEARANCE for i, side in zip(candidates, sides)] + [0.0]
        order = np.argsort(s, kind="stable")
        guesses.append(np.interp(tau, np.asarray(s)[order], np.asarray(o)[order]))
    return guesses


def _candidate_problems(problem: _Problem) -> list[_Problem]:
    """The families to try: one threat -> its own; several -> lateral, then polar about each threat.

    A polar family needs ``theta_f >= 10 deg`` about its threat; without any constraint also
    ``k theta_f < pi`` (beyond it that family only runs away to infinite range, Theorem 3.3.1).
    Of the threats that qualify, only the :data:`MAX_POLAR_FAMILIES` whose exposure of the straight
    start-goal line is largest get one (in the order of the threats given).
    """
    if len(problem.threats) == 1:
        return [problem]
    unbounded = problem.unbounded
    polar = []
    for i, threat in enumerate(problem.threats):
        candidate = _polar_problem(problem, i)
        if candidate.theta_f >= _MIN_POLAR_ANGLE and not (
                unbounded and (threat.exponent - 1) * candidate.theta_f >= math.pi):
            polar.append(candidate)
    if len(polar) > MAX_POLAR_FAMILIES:
        line = [float(segment_exposure(np.zeros(2), problem.goal, problem.threats[c.polar_threat])) for c in polar]
        kept = sorted(sorted(range(len(polar)), key=lambda j: -line[j])[:MAX_POLAR_FAMILIES])
        polar = [polar[j] for j in kept]
    return [problem, *polar]


def _best_family(candidates: list[_Problem], segments: Callable[[_Problem], int], smooth: bool,
                 samples: int) -> tuple[_Problem, _Family, DirectSolution, np.ndarray, int]:
    """Solve every candidate family with ``segments(problem)`` pieces; the one of least cost.

    Returns the problem, family, solution and knot values of the winner, and the SLSQP
    iterations of all candidates.
    """
    solved: list[tuple[_Problem, _Family, DirectSolution, np.ndarray]] = []
    error: PlanningError | None = None
    iterations = 0
    for problem in candidates:
        family = _make_family(problem, segments(problem), smooth, samples)
        try:
            solution, x = _best_start(problem, family, _initial_guesses(problem, family))
        except PlanningError as exc:  # no feasible path in this family: another may have one
            error = error or exc
            continue
        iterations += solution.iterations
        solved.append((problem, family, solution, x))
    if not solved:
        raise error
    # families that tie (polar about either of two mirror-image threats): the first tried wins
    return (*cheapest(solved, lambda entry: entry[2].cost), iterations)


def _refined_guess(family: _Family, x: np.ndarray, new_family: _Family) -> np.ndarray:
    """Warm start for more knots: the cubic interpolant of the knot values at the new knots."""
    values = family.knot_values(x)
    spline = CubicSpline(family.tau_knots, values, bc_type="not-a-knot") if values.size > 2 else None
    return spline(new_family.tau_knots[1:-1]) if spline is not None else np.interp(
        new_family.tau_knots[1:-1], family.tau_knots, values)
