"""LengthFamily (guidance/planners/constrained): one threat's J*(L) at many lengths, the fold found once.

Checked against the planner's own entry points restarted at every call (cost_length_curve from the
closed form, length_bounds' fold search, the constrained plan of an exact-length problem) and against
Gauss-Legendre quadrature of the plan's path (tests/quadrature.py).
"""

import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.planners.constrained import LengthFamily, cost_length_curve, length_bounds

from quadrature import quadrature_exposure

RADAR = g.Radar(0.0, 0.0)
START, GOAL = (10e3, 0.0), (7071.068, 7071.068)   # Ro = Rf = 10 km, theta_f = 45 deg


def family_of(start, goal):
    _, r0, rf, theta_f = g.PlanningProblem(start, goal, RADAR).polar()
    return LengthFamily(r0, rf, theta_f, 4)


@pytest.fixture(scope="module")
def family():
    return family_of(START, GOAL)


def test_the_fold_is_length_bounds(family):
    assert family.longest == pytest.approx(length_bounds(START, GOAL, RADAR)[1], rel=1e-12, abs=0.0)
    assert family.distance == pytest.approx(math.dist(START, GOAL), rel=1e-12, abs=0.0)


def test_samples_agree_with_cost_length_curve(family):
    lengths = np.linspace(1.01, 0.999 * family.longest / family.distance, 30) * family.distance
    costs, lambdas = family.sample(lengths)
    curve = cost_length_curve(START, GOAL, RADAR, lengths)
    # the same equations along another continuation path: observed 4.4e-16 (costs), 1.6e-14 (multipliers)
    assert costs == pytest.approx(curve.costs, rel=1e-13, abs=0.0)
    assert lambdas == pytest.approx(curve.lambdas, rel=1e-12, abs=0.0)
    # and any length afterwards, from its nearest member
    assert family.at(13e3)[0] == pytest.approx(cost_length_curve(START, GOAL, RADAR, [13e3]).costs[0], rel=1e-13,
                                               abs=0.0)


def test_plan_is_the_constrained_plan_and_its_quadrature(family):
    problem = g.PlanningProblem(START, GOAL, RADAR, length=15e3)
    mine, theirs = family.plan(problem, 15e3), g.plan(problem, method="constrained")
    # the polyline's chords: within ~1e-8 below the constraint, as the planner documents (observed 1.04e-8)
    assert mine.method == "constrained" and 15e3 * (1.0 - 2e-8) <= mine.length <= 15e3
    assert mine.length == pytest.approx(theirs.length, rel=1e-12, abs=0.0)
    assert np.allclose(mine.path, theirs.path, rtol=0.0, atol=1e-9)  # m; observed 9e-12
    assert mine.cost == pytest.approx(quadrature_exposure(mine.path, [RADAR]), rel=1e-12, abs=0.0)  # observed 5e-15
    assert mine.diagnostics["lambda"] == pytest.approx(family.at(15e3)[1], rel=1e-12, abs=0.0)


def test_lengths_outside_the_family_are_refused(family):
    for length in (0.999 * family.distance, 1.001 * family.longest):
        with pytest.raises(g.LengthBoundError, match="strictly between the straight-line distance"):
            family.at(length)
    with pytest.raises(g.LengthBoundError):
        family.sample([1.1 * family.distance, 1.001 * family.longest])


def test_beyond_60_degrees_the_family_has_no_fold():
    family = family_of((10e3, 0.0), (-6427.876, 7660.444))
    assert math.isinf(family.longest)
    cost, lam = family.at(40e3)
    assert lam > 0.0 and cost == pytest.approx(cost_length_curve((10e3, 0.0), (-6427.876, 7660.444), RADAR,
                                                                 [40e3]).costs[0], rel=1e-13, abs=0.0)
