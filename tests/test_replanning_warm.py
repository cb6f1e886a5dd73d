"""The global planner's warm-started re-plan (issue 26): never worse than the cold plan, by the exact evaluator.

The re-plans are benchmarks/bench_replanning.py's: bench_global's seeded 10-radar field, a radar popping up
when the aircraft flying the take-off plan (which did not know it) comes within a quarter of the start-goal
distance. Radars 1 and 8 are the two whose re-plan bisects the budget's weight (16 and 8 eikonal solves
cold), where the warm start changes what is solved.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.bench_replanning import replan_cases
from rosefly import guidance
from rosefly.guidance.planners.global_planner import plan_global


@pytest.fixture(scope="module")
def cases():
    return replan_cases(pop_ups=(1, 8))


def test_the_warm_replan_is_not_worse_than_the_cold_one(cases):
    assert [j for j, _, _ in cases] == [1, 8]
    for j, takeoff, problem in cases:
        cold = plan_global(problem)
        warm = plan_global(problem, warm=takeoff)
        # both costs are the exact segment exposure of their paths (recomputed here); the warm plan may
        # land on the same extremal to the solver's last bits, never above it by more than that (1e-9)
        exact = guidance.path_exposure(warm.path, problem.threats)
        assert abs(exact - warm.cost) <= 1e-12 * exact
        assert warm.cost <= cold.cost * (1.0 + 1e-9), (j, warm.cost, cold.cost)
        assert warm.length <= problem.max_length * (1.0 + 1e-6)
        assert np.allclose(warm.path[0], problem.start) and np.allclose(warm.path[-1], problem.goal)
        # the bisection starts at the last weight: fewer fast-marching solves
        assert warm.details["eikonal_solves"] < cold.details["eikonal_solves"]


def test_a_warm_start_that_is_not_a_plan_is_refused(cases):
    _, _, problem = cases[1]
    with pytest.raises(guidance.PlanningError, match="warm must be the last Plan") as info:
        plan_global(problem, warm="last")
    assert info.value.field == "warm"
