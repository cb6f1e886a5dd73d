"""The comparison Hebert Sec. 8.3 asks for: the optimal planners against the Voronoi-graph baseline.

"In the end, a comparison could be made between these ad-hoc methods [McLain's and Novy's paths on
the Voronoi edges] and the optimal method presented in this dissertation" (Sec. 8.3). On seeded
random fields of radars (:func:`seeded_field`) or any problem, :func:`compare_planners` plans with
each method and scores every plan by the same exact evaluator
(:func:`~rosefly.guidance.exposure.path_exposure`, Eq. 3.1 along straight segments), with its CPU
time. The methods compared by default (:data:`COMPARED`):

* ``"voronoi"``: the graph path (:mod:`rosefly.guidance.planners.voronoi`, Fig. 6.5);
* ``"voronoi+refine"``: the same path refined in its homotopy class;
* ``"minimax"``: Sec. 6.4's re-planning against the worst threat;
* ``"global"``: the eikonal search over classes, refined (the optimal planner).

The global planner should never lose to the graph: a row where it does is a bug to report.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError
from ..exposure import path_exposure
from ..planners.registry import plan
from ..problem import PlanningProblem
from ..threats import Radar

__all__ = ["COMPARED", "ComparisonRow", "seeded_field", "compare_planners"]

COMPARED = ("voronoi", "voronoi+refine", "minimax", "global")
"""The methods :func:`compare_planners` runs by default (``"voronoi+refine"`` is ``"voronoi"`` with
``refine=True``)."""

FIELD_DISTANCE = 20e3
"""Start-goal distance of a seeded field, m."""


@dataclass(frozen=True)
class ComparisonRow:
    """One method's plan of one problem.

    Attributes
    ----------
    method : str
    cost : float
        Exact exposure of the plan's path (m**-3 for radars of power 1); NaN when it failed.
    length : float
        Path length, m (NaN when it failed).
    cpu_seconds : float
        CPU time of the plan, s.
    error : str
        Why the planner refused or failed ("" when it planned).
    """

    method: str
    cost: float
    length: float
    cpu_seconds: float
    error: str = ""


def seeded_field(seed: int, count: int, *, budget_ratio: float = 1.3) -> PlanningProblem:
    """``count`` seeded radars of unit power between start (0, 0) and goal (20 km, 0) m, a fuel limit.

    The radars are uniform in the box 2-18 km along and +-6 km across the start-goal line, at least
    1 km from the start and goal.

    Parameters
    ----------
    seed : int
        NumPy ``default_rng`` seed.
    count : int
        Number of radars (the issue's range: 3-20).
    budget_ratio : float
        ``max_length`` over the start-goal distance.
    """
    if count < 1:
        raise ValueError(f"a field needs at least one radar, got {count}")
    rng = np.random.default_rng(seed)
    east = rng.uniform(0.1, 0.9, count) * FIELD_DISTANCE
    north = rng.uniform(-0.3, 0.3, count) * FIELD_DISTANCE
    threats = [Radar(float(e), float(n)) for e, n in zip(east, north)]
    return PlanningProblem((0.0, 0.0), (FIELD_DISTANCE, 0.0), threats, max_length=budget_ratio * FIELD_DISTANCE)


def compare_planners(problem: PlanningProblem, methods: Sequence[str] = COMPARED) -> tuple[ComparisonRow, ...]:
    """Plan ``problem`` with every method and score each path by the exact evaluator.

    Parameters
    ----------
    problem : PlanningProblem
    methods : sequence of str
        Registered method names, or ``"voronoi+refine"``.

    Returns
    -------
    tuple of ComparisonRow
        In the order of ``methods``; a method that refuses or fails has a NaN cost and its error.
    """
    rows = []
    for method in methods:
        name, options = ("voronoi", {"refine": True}) if method == "voronoi+refine" else (method, {})
        started = time.process_time()
        try:
            p = plan(problem, method=name, options=options)
        except PlanningError as error:
            rows.append(ComparisonRow(method, float("nan"), float("nan"), time.process_time() - started, str(error)))
            continue
        elapsed = time.process_time() - started
        rows.append(ComparisonRow(method, path_exposure(p.path, problem.threats), p.length, elapsed))
    return tuple(rows)
