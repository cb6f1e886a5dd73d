"""Several-threat cost curves J*(L) (guidance/missions/class_curves) and the three-vehicle two-radar rendezvous.

The curves come from the global planner's classes and exact-length extremals continued in length;
they are checked against planners that share nothing with the continuation: the global planner run
afresh at other lengths (an eikonal solve and the direct method's refinement), central differences of
the curves' own costs for ``lambda = -dJ/dL``, a fine grid of the summed costs for ``T*`` and a
bracket of the own optimum.
"""

from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.missions.class_curves import ClassCurve
from rosefly.sim.missions.rendezvous import plan_rendezvous
from rosefly.sim.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "rendezvous_three_two_radars.toml"




@pytest.fixture(scope="module")
def solved():
    """The shipped scenario's rendezvous (solved once per process: the flight test reuses it)."""
    return plan_rendezvous(load_scenario(SCENARIO))


def test_curves_match_the_global_planner_run_afresh(solved):
    """J*(L) of every vehicle at lengths inside the interval: the global planner at that exact length
    (its own grid, classes and refinement) finds the same class and the same cost."""
    lo, hi = solved.interval
    for curve, fraction in zip(solved.vehicles, (0.2, 0.6, 0.95)):
        length = 52.0 * (lo + fraction * (hi - lo))
        problem = g.PlanningProblem(curve.problem.start, curve.problem.goal, curve.problem.threats, length=length)
        fresh = g.plan(problem, method="global")
        cost, _ = curve.exact(length)
        # the global planner refines to 1e-6 relative cost change; observed 2.5e-8 to 7.9e-8 above the curve
        # when it refined by the direct method
        assert fresh.cost == pytest.approx(cost, rel=1e-6, abs=0.0)
        # the curve is the least; the global planner now refines a class as its extremal too, and its
        # 2048-chord polyline of that extremal may fall below the curve's finer one by the chord
        # error (observed 9.4e-8; 3-6e-7 for 2048 chords, guidance.planners.extremal.DEFAULT_SAMPLES)
        assert fresh.cost >= cost * (1.0 - 6e-7)
        assert curve.plan(length).homotopy == fresh.homotopy


def test_multipliers_are_minus_the_slope_of_the_costs(solved):
    """lambda_i = -dJ_i/dL by central differences of the curves' costs (h = 1e-4 L)."""
    for curve, lam, length in zip(solved.vehicles, solved.multipliers, solved.lengths):
        h = 1e-4 * length
        slope = (curve.exact(length + h)[0] - curve.exact(length - h)[0]) / (2.0 * h)
        # observed 1.3e-7 to 1.2e-6 relative (truncation O(h^2) and the costs' ~1e-9 solver noise)
        assert -slope == pytest.approx(lam, rel=5e-6, abs=0.0)


def test_the_composite_optimum_against_a_fine_grid_and_the_baseline(solved):
    """T* is interior: the multipliers add to zero, the summed exact costs on a fine grid about T* are never
    below the total, and the composite total is below the baseline's."""
    times = solved.arrival_time * (1.0 + np.linspace(-0.02, 0.02, 16))  # T* is not a node
    grid = np.array([sum(c.exact(52.0 * t)[0] for c in solved.vehicles) for t in times])
    assert np.all(grid > solved.total_cost)
    assert np.all(solved.curves.total >= solved.total_cost * (1.0 - 1e-12))
    # sum of lambda_i: zero at T*, to Brent's tolerance (observed 4e-12 of the largest)
    assert abs(sum(solved.multipliers)) <= 1e-9 * max(map(abs, solved.multipliers))
    # an independent stationarity check: the central difference of the summed costs
    h = 1e-4 * solved.arrival_time
    total = [sum(c.exact(52.0 * t)[0] for c in solved.vehicles) for t in (solved.arrival_time - h,
                                                                          solved.arrival_time + h)]
    slope = (total[1] - total[0]) / (2.0 * h)
    assert abs(slope) <= 1e-5 * 52.0 * max(map(abs, solved.multipliers))  # observed 1.4e-6
    assert solved.at_bound is None and solved.interval[0] < solved.arrival_time < solved.interval[1]
    assert solved.baseline is not None and solved.total_cost < solved.baseline.total_cost
    assert [p.method for p in solved.plans] == ["extremal"] * 3
    for p, length in zip(solved.plans, solved.lengths):
        assert p.length == pytest.approx(length, rel=1e-9, abs=0.0)


def test_own_optima_against_a_bracket_of_the_curve(solved):
    """Ship 1's and ship 2's own optima are free extremals inside their budgets (J below its neighbours'),
    ship 3's is its budget (its cost still falls there)."""
    for curve, own in zip(solved.vehicles[:2], solved.individual[:2]):
        assert curve.problem.distance < own.length < curve.max_length
        for step in (-1e-2, -1e-3, 1e-3, 1e-2):  # observed 5e-6 (1e-3) and 4e-4 (1e-2) above it
            assert curve.exact(own.length * (1.0 + step))[0] > own.cost
    ship3 = solved.individual[2]
    assert ship3.length == solved.vehicles[2].max_length
    assert solved.vehicles[2].exact(ship3.length)[1] > 0.0


def test_a_class_curve_refuses_a_keep_in_range():
    radars = (g.Radar(0.0, 0.0), g.Radar(20e3, 0.0))
    with pytest.raises(g.PlanningError, match="max_range") as info:
        ClassCurve(g.PlanningProblem((10e3, 0.0), (7e3, 7e3), radars, max_length=15e3, max_range=30e3), "v")
    assert info.value.field == "max_range"


def test_a_several_threat_vehicle_needs_a_budget():
    from rosefly.guidance.missions.rendezvous import rendezvous

    radars = (g.Radar(0.0, 0.0), g.Radar(20e3, 0.0))
    bounded = g.PlanningProblem((10e3, 0.0), (7e3, 7e3), radars, max_length=15e3)
    free = g.PlanningProblem((-2e3, 14e3), (7e3, 7e3), radars)
    with pytest.raises(g.PlanningError, match="vehicle 1 has several threats and no budget") as info:
        rendezvous([bounded, free])
    assert info.value.field == "max_length"
