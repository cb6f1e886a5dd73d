"""Go between or around two radars for goals off the Voronoi edge (guidance.analysis.decision_map, Sec. 8.3).

Checks: on the edge the map's between cost is the closed form of Eq. 6.27 and the around cost is
bounded below by Eq. 6.28's (the edge through infinity), which it approaches as the budget grows, so
the map's boundary on the edge tends to the on-edge decision D = 1 (critical_angle); mirror
symmetry; a few goals against the direct method (an independent optimiser), which cannot improve them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rosefly import guidance
from rosefly.guidance import PlanningProblem
from rosefly.guidance.analysis.decision_map import CLASSES, class_of, shortest_length
from rosefly.guidance.planners.direct import plan_along
from rosefly.guidance.errors import PlanningError

RADARS = (guidance.Radar(0.0, 0.0), guidance.Radar(1.0, 0.0))
HALF = 0.5                                                   # a: half the separation
THETA_O = guidance.critical_angle(1.0) / 2.0                 # the symmetric break-even start (Lemma 6.3.1)
START = (0.5, -HALF * math.tan(THETA_O))


def _edge_costs(y: float) -> tuple[float, float]:
    """Eq. 6.27 and 6.28 for the start and a goal (0.5, y) on the edge (a = 0.5)."""
    return guidance.bisector_costs(THETA_O, math.atan(y / HALF), HALF)


def test_on_the_edge_between_is_the_closed_form_and_around_is_bounded_below_by_the_edge_through_infinity():
    north = np.array([0.08, 0.16, 0.2208054, 0.3, 0.45, 0.7])
    m = guidance.decision_map(START, RADARS, 4.0, [0.5], north)
    assert m.unresolved == 0
    for i, y in enumerate(north):
        between, around = _edge_costs(y)
        # the edge segment is the between optimum (App. C): observed agreement 1e-8 relative
        assert m.between[i, 0] == pytest.approx(between, rel=1e-6, abs=0.0)
        # a finite budget cannot beat the infinite around path along the edge
        assert m.around[i, 0] > around
        if between < around:                                  # D < 1: between on the edge, whatever the budget
            assert m.go_between[i, 0]


def test_the_around_cost_tends_to_the_edge_through_infinity_and_the_boundary_to_d_equals_one():
    goal = (0.5, -START[1])                                   # D = 1 exactly (critical_angle)
    _, around_inf = _edge_costs(goal[1])
    lengths = np.geomspace(4.0, 32.0, 13)
    costs, path = [], None
    for length in lengths:                                    # continuation in budget
        best = guidance.best_in_class(START, goal, RADARS, float(length), 1, guess=path)
        costs.append(best.cost)
        path = best.path
    excess = np.array(costs) - around_inf
    assert np.all(excess > 0.0) and np.all(np.diff(excess) < 0.0)
    # The excess falls as L**-3 (observed exponent 2.9-3.0 over the last steps): extrapolating the last
    # two to L = inf gives Eq. 6.28 (observed 4e-6 relative; margin 5x)
    l1, l2 = lengths[-2] ** 3, lengths[-1] ** 3
    limit = (costs[-2] * l1 - costs[-1] * l2) / (l1 - l2)
    assert limit == pytest.approx(around_inf, rel=2e-5, abs=0.0)
    # At L = 32 the boundary on the edge lies within dy = excess / d(J_b - J_a)/dy (2.2e-4) of D = 1:
    # between just below, around 5e-4 above (the bracket's margin over 2.2e-4)
    for dy, between_wins in ((-5e-4, True), (5e-4, False)):
        y = goal[1] + dy
        around = guidance.best_in_class(START, (0.5, y), RADARS, 32.0, 1, guess=path).cost
        assert (_edge_costs(y)[0] < around) is between_wins


def test_mirror_symmetry_about_the_edge():
    east = 0.5 + np.array([-0.9, -0.45, 0.0, 0.45, 0.9])
    m = guidance.decision_map(START, RADARS, 3.0, east, [0.2, 1.0])
    assert m.unresolved == 0 and np.all(np.isfinite(m.costs))
    # observed 1e-8 (between) and 2.3e-6 (around, the BVP's tolerance 1e-4); margin 4x over the latter
    np.testing.assert_allclose(m.between, m.between[:, ::-1], rtol=1e-5, atol=0.0)
    np.testing.assert_allclose(m.costs[1], m.costs[2][:, ::-1], rtol=1e-5, atol=0.0)
    assert np.array_equal(m.go_between, m.go_between[:, ::-1])
    assert m.go_between[0, 2] and not m.go_between[1, 0]    # near the gap between; far out around


# one goal and class in make test; the other two (4 s each) in make accept
@pytest.mark.parametrize("goal, which", [((-0.3, 0.6), 0), pytest.param((-0.3, 0.6), 1, marks=pytest.mark.accept),
                                         pytest.param((1.2, 0.9), 0, marks=pytest.mark.accept)])
def test_the_direct_method_cannot_improve_the_best_path_of_a_class(goal, which):
    budget = 3.0
    best = guidance.best_in_class(START, goal, RADARS, budget, which)
    problem = PlanningProblem(START, goal, RADARS, max_length=budget)
    direct = plan_along(problem, best.path[::16], tolerance=1e-7)   # an independent optimiser, from our path
    assert class_of(direct.path, RADARS) == which == class_of(best.path, RADARS)
    assert direct.length <= budget * (1 + 1e-6) and best.length <= budget * (1 + guidance.CONSTRAINT_TOLERANCE)
    # observed improvements 5e-8 (between) to 3e-6 (around; the BVP's tolerance 1e-4); margin 7x
    assert direct.cost >= best.cost * (1.0 - 2e-5)


def test_shortest_lengths_of_the_classes():
    a, b = np.array(START), np.array([-0.3, 0.6])
    assert shortest_length(a, b, RADARS, 1) == pytest.approx(math.dist(a, (0, 0)) + math.dist(b, (0, 0)))
    assert shortest_length(a, b, RADARS, 0) == pytest.approx(math.dist(a, b))   # the segment crosses the gap
    with pytest.raises(PlanningError, match="budget of 1 m does not exceed the shortest around 1 path"):
        guidance.best_in_class(START, (0.5, 0.3), RADARS, 1.0, 1)


@pytest.mark.parametrize("kwargs, message", [
    (dict(threats=RADARS[:1]), "exactly two threats, got 1"),
    (dict(start=(2.0, 0.0)), "must not lie on the line through the two radars"),
    (dict(north=[-0.2, 0.3]), "is not on the far side of the line through the radars"),
    (dict(budget=-1.0), "budget must be a length > 0 m"),
    (dict(east=[1.0, 0.0]), "east must be increasing finite goal coordinates"),
])
def test_bad_input_is_named(kwargs, message):
    args = dict(start=START, threats=RADARS, budget=3.0, east=[0.5], north=[0.3]) | kwargs
    with pytest.raises(PlanningError, match=message):
        guidance.decision_map(**args)


def test_classes_are_named():
    assert CLASSES == ("between", "around 1", "around 2")
