"""The minimax baseline for many threats (Hebert Sec. 6.4): avoid the worst single threat, a step at a time.

Hebert's suboptimal, scalable technique treats the many-threat problem as a sequence of one-threat
problems, ``min over paths of max_i J_i`` with a length budget:

1. for every threat ``i``, the best path from the current position to the goal against threat
   ``i`` alone, within the length budget left (the closed form of ch. III or the constrained
   extremal of ch. V), and its cost ``J_i``, the threat's *individual cost*;
2. take the path of the threat with the highest individual cost (the one a minimax path must
   first keep down: ``max_i min J_i`` bounds ``min max_i J_i`` from below);
3. fly ``step`` metres along it;
4. repeat until the rest of the chosen path is shorter than a step, then fly it to the goal.

Between two equal radars it converges to the Voronoi edge (Figs. 6.18, 6.19): each step turns
away from the nearer radar. It is easily trapped (Fig. 6.20): between pairs of radars that close
in, it follows their edges into the funnel, where a global planner goes around
(``scenarios/minimax_trap.toml``). ``plan.cost`` is the exact exposure of the flown polyline to
*all* the threats.

The step defaults to :data:`DEFAULT_STEP_FRACTION` of the start-goal distance; the budget must
be a fuel limit (``max_length``): beyond 60 deg a one-radar sub-problem has no optimum without
one (Theorem 3.3.1), and an exact length cannot be kept by paths re-planned against different
threats.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike

from ..errors import PlanningError
from ..exposure import arc_length
from ..numerics.blas_threads import single_blas_thread
from ..numerics.ranking import cheapest
from ..plan import Plan, polyline_plan
from ..problem import (STRAIGHT_ONLY, PlannerEntry, PlanningProblem, as_problem, require, signature_refusal,
                        unsupported_option_refusal)
from ..threats import Threat
from . import constrained

__all__ = ["plan_minimax", "METHOD", "ENTRY", "accepts", "solve", "DEFAULT_STEP_FRACTION", "MAX_STEPS"]

METHOD = "minimax"

DEFAULT_STEP_FRACTION = 0.02
"""Default step, as a fraction of the start-goal distance (Fig. 6.19 uses 1/141 of it, Fig. 6.18 1/7)."""

MAX_STEPS = 5000
"""Most re-planning steps before the planner gives up (a step far too small for the budget)."""

# A remaining budget within this relative margin above the distance left is flown straight (the
# margin within which a problem's limit leaves only the straight segment).
_STRAIGHT = STRAIGHT_ONLY


def accepts(problem: PlanningProblem) -> str | None:
    """None when minimax can plan ``problem``: a fuel limit and no keep-in range; else why not."""
    signature = signature_refusal(problem, METHOD)
    if signature is not None:
        return signature
    refusal = unsupported_option_refusal(problem, METHOD, auto=False)  # "auto" never picks minimax
    if refusal is not None:
        return refusal
    if problem.length is not None:
        return (f"method {METHOD!r} plans with a fuel limit (max_length), not an exact length: its re-planned "
                "one-threat paths cannot keep an exact total")
    if problem.max_length is None:
        return (f"method {METHOD!r} needs a length budget: add max_length (m) (one-radar sub-problems beyond "
                "60 deg have no optimum without one, Theorem 3.3.1)")
    return None


def _worst_threat_plan(position: np.ndarray, goal: tuple[float, float], threats: tuple[Threat, ...],
                       budget: float) -> tuple[int, Plan]:
    """The one-threat plan of highest cost from ``position`` to ``goal`` within ``budget`` (m).

    Costs within a relative :data:`~rosefly.guidance.numerics.ranking.TIE_TOLERANCE` tie, and the lower
    index wins: on a symmetric problem (Fig. 6.18's end points on the bisector) the two costs
    differ only in their last bits, which change with the BLAS kernel.
    """
    plans = [(i, constrained.solve(PlanningProblem(tuple(position), goal, (threat,), max_length=budget)))
             for i, threat in enumerate(threats)]
    return cheapest(plans, lambda entry: -entry[1].cost)


def _head(p: Plan, step: float) -> np.ndarray:
    """The first ``step`` metres of a plan's polyline (its vertices, then the point at ``step``)."""
    s = p.arc_length
    inside = p.path[s < step]
    return np.vstack([inside, p.point_at(step)[None, :]])


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_minimax(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                 threats: Threat | Iterable[Threat] | None = None, *, max_length: float | None = None,
                 step: float | None = None) -> Plan:
    """The minimax path of Sec. 6.4: re-plan against the worst single threat every ``step`` metres.

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem with ``max_length``, or the east/north start, m.
    goal, threats : optional
        The rest of the problem when ``start`` is a point.
    max_length : float, optional
        The fuel limit, m (required).
    step : float, optional
        Distance flown between re-plans, m; default :data:`DEFAULT_STEP_FRACTION` of the
        start-goal distance.

    Returns
    -------
    Plan
        ``method = "minimax"``; ``plan.cost`` the exact exposure of the flown polyline to all the
        threats; ``details``: ``steps``, ``step`` (m), ``switches`` (how often the worst threat
        changed) and ``first_threat``.

    Raises
    ------
    PlanningError
        No ``max_length``, a ``length`` or ``max_range``, a step that is not > 0, or more than
        :data:`MAX_STEPS` steps (``field`` names it).
    """
    problem = as_problem(start, goal, threats, max_length=max_length)
    return solve(problem, step=step)


def solve(problem: PlanningProblem, *, step: float | None = None) -> Plan:
    """The minimax plan of a problem :func:`accepts` (see :func:`plan_minimax`)."""
    require(problem, ENTRY)
    if step is None:
        step = DEFAULT_STEP_FRACTION * problem.distance
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0.0):
        raise PlanningError(f"step must be a distance > 0 m, got {step!r}", field="method")
    threats = problem.threats
    goal = np.array(problem.goal)
    pieces = [np.array([problem.start])]
    position = np.array(problem.start)
    budget = float(problem.max_length)
    chosen: list[int] = []
    for _ in range(MAX_STEPS):
        left = float(np.hypot(*(goal - position)))
        if left <= 1e-12 * problem.distance:
            break
        budget = max(budget, left)          # round-off of the flown pieces: never below the distance left
        if budget <= left * (1.0 + _STRAIGHT):
            pieces.append(goal[None, :])
            break
        index, p = _worst_threat_plan(position, problem.goal, threats, budget)
        if not chosen and p.length > MAX_STEPS * step:
            # refused up front: the first plan is what the steps follow, and flying 5000 steps of it
            # before refusing took minutes (a 1e7 m budget beyond 60 deg, found by fuzzing, issue 30)
            raise PlanningError(f"the first minimax plan is {p.length:.6g} m long: more than MAX_STEPS = {MAX_STEPS} "
                                f"steps of {step:.6g} m; use a step of at least {p.length / MAX_STEPS:.6g} m (or a "
                                "smaller max_length)", field="method")
        chosen.append(index)
        if p.length <= step * (1.0 + 1e-9):
            pieces.append(p.path[1:])
            break
        head = _head(p, step)
        pieces.append(head[1:])
        budget -= float(arc_length(head)[-1])
        position = head[-1]
    else:
        raise PlanningError(f"the minimax planner did not reach the goal in {MAX_STEPS} steps of {step:.6g} m: "
                            "use a longer step", field="method")
    path = np.vstack(pieces)
    keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 1e-12 * problem.distance])
    path = path[keep]
    path[-1] = goal
    switches = int(np.count_nonzero(np.diff(chosen))) if chosen else 0
    details = {"steps": len(chosen), "step": float(step), "switches": switches,
               "first_threat": chosen[0] if chosen else -1}
    return polyline_plan(path, threats, METHOD, details=details)


ENTRY = PlannerEntry(METHOD, accepts, solve, options=("step",))
"""The minimax planner's registry entry (reached by name: ``method="minimax"``; option ``step``, m)."""
