"""guidance.missions.rendezvous: one arrival time for several vehicles, least composite exposure (Sec. 6.2).

Every optimum is checked against an independent computation: the summed cost curve of the
constrained planner minimised on fine grids (no multipliers, no interpolation), multipliers by
finite differences of the constrained planner's costs, the direct method for ship 2's geometry.
"""

import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.planners.constrained import constrained_extremal, cost_length_curve
from rosefly.guidance.planners.direct import plan_direct
from rosefly.guidance.missions.rendezvous import RendezvousError, rendezvous

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

RADAR = g.Radar(0.0, 0.0)


def polar(r, deg):
    """East/north of polar (r, deg) about the origin."""
    return (r * math.cos(math.radians(deg)), r * math.sin(math.radians(deg)))


def ships(ship2_start=polar(1.5, 10.0)):
    """The two-ship example of Fig. 6.1: ship 1 from (1, 0 deg), ship 2 from (1.5, 10 deg), both to (1, 45 deg)."""
    return [g.PlanningProblem(polar(1.0, 0.0), polar(1.0, 45.0), RADAR),
            g.PlanningProblem(ship2_start, polar(1.0, 45.0), RADAR)]


def grid_minimum(problems, speeds, lo, hi):
    """T minimising sum_i J_i(V_i T) from the constrained planner's costs on nested grids.

    A 401-point grid over (lo, hi), then a grid 100 times finer over the two steps around its least
    point, and a quartic fitted to the 41 points around the least point of the fine grid (its
    vertex; over that span the total changes by ~1e-8, far above the costs' round-off). No
    multiplier and no interpolation of the rendezvous module are used.
    """
    def total(times):
        return sum(cost_length_curve(p.start, p.goal, p.threats[0], v * times).costs
                   for p, v in zip(problems, speeds))

    times = np.linspace(lo, hi, 403)[1:-1]
    k = int(np.argmin(total(times)))
    step = times[1] - times[0]
    times = np.linspace(times[k] - step, times[k] + step, 201)
    values = total(times)
    k = int(np.clip(np.argmin(values), 20, 180))
    window = slice(k - 20, k + 21)
    x0 = times[k]
    poly = np.polynomial.Polynomial.fit(times[window] - x0, values[window], 4)
    roots = poly.deriv().roots()
    roots = roots[np.isreal(roots)].real
    vertex = roots[np.argmin(np.abs(roots))]
    return x0 + vertex, float(poly(vertex))


def finite_difference_multiplier(problem, length, h=1e-5):
    """-dJ/dL by a central difference of the constrained planner's exact costs."""
    _, r0, rf, theta_f = problem.polar()
    cost = [constrained_extremal(r0, rf, theta_f, 4, length=length + s * h).cost for s in (1.0, -1.0)]
    return -(cost[0] - cost[1]) / (2.0 * h)


def test_two_ship_example_against_a_fine_grid_and_finite_differences():
    problems = ships()
    plan = rendezvous(problems)
    t_grid, total_grid = grid_minimum(problems, (1.0, 1.0), *plan.interval)
    # observed |T* - grid| 4e-12 (the quartic vertex of the fine grid), total 2e-16; 1e-6 is the bound
    assert abs(plan.arrival_time - t_grid) <= 1e-6
    assert abs(plan.total_cost - total_grid) <= 1e-6
    for problem, lam, length in zip(problems, plan.multipliers, plan.lengths):
        # observed 2.4e-11 against the central difference (h = 1e-5: truncation ~1e-11, round-off ~1e-11)
        assert abs(lam - finite_difference_multiplier(problem, length)) <= 1e-6
    # equal speeds, interior optimum: the multipliers add to zero (observed 5e-15; lambda ~ 0.013)
    assert abs(sum(plan.multipliers)) <= 1e-10
    assert plan.at_bound is None
    # the common length (Fig. 6.3): the dissertation prints 1.2556 for its (mis-transformed) ship 2;
    # the true geometry gives 1.25438
    assert plan.arrival_time == pytest.approx(1.2543773, abs=1e-6)
    # every vehicle's plan has the common length: its polyline's chords are 1.0e-8 shorter and cost
    # 1.1e-8 more than the smooth extremal (observed); 1e-7
    for p in plan.plans:
        assert p.length == pytest.approx(plan.arrival_time, rel=1e-7, abs=0.0)
        assert p.cost == pytest.approx(plan.costs[plan.plans.index(p)], rel=1e-7, abs=0.0)


def test_ship_two_true_geometry_and_the_transcript_transform():
    """Remark 6.2.1's transform (Rf = 1.5 cos 10 deg) does not survive a check: a rotation keeps ranges."""
    problems = ships()
    plan = rendezvous(problems)
    ship1, ship2 = plan.individual
    # ship 1's optimal length is the dissertation's 1.3229
    assert ship1.length == pytest.approx(1.3229, abs=5e-5)
    # ship 2 from its true geometry, by the direct method (an independent planner): 1.18764
    direct = plan_direct(problems[1])
    assert direct.length == pytest.approx(ship2.length, rel=1e-6, abs=0.0)  # observed 1.1e-7 (the direct method's 1e-6 cost tolerance)
    assert direct.cost == pytest.approx(ship2.cost, rel=1e-6, abs=0.0)      # observed 6e-8
    assert ship2.length == pytest.approx(1.18764, abs=1e-5)
    # the printed 1.1646 is the optimum of the transformed problem Ro = 1, Rf = 1.477, 35 deg
    wrong = g.PlanningProblem(polar(1.0, 0.0), polar(1.5 * math.cos(math.radians(10.0)), 35.0), RADAR)
    assert g.plan(wrong).length == pytest.approx(1.1646, abs=5e-5)
    assert abs(ship2.length - 1.1646) > 0.02
    # the equivalent problem that holds: ranges 1 and 1.5, 35 deg apart (ship 2 flown backwards)
    equivalent = g.PlanningProblem(polar(1.0, 0.0), polar(1.5, 35.0), RADAR)
    assert g.plan(equivalent).length == pytest.approx(ship2.length, rel=1e-9, abs=0.0)
    # the composite optimum with the transcript's geometry moves to 1.24364, from 1.25438
    mis = rendezvous([problems[0], wrong])
    t_grid, _ = grid_minimum([problems[0], wrong], (1.0, 1.0), *mis.interval)
    assert abs(mis.arrival_time - t_grid) <= 1e-6
    assert abs(mis.arrival_time - plan.arrival_time) > 0.01


def test_baseline_stretches_the_early_vehicle_and_costs_more():
    plan = rendezvous(ships())
    base = plan.baseline
    # ship 1 arrives last on its own (1.3229); ship 2 stretches to it
    assert base.arrival_time == pytest.approx(plan.individual[0].arrival_time, rel=1e-15, abs=0.0)
    assert base.lengths[1] == pytest.approx(base.arrival_time, rel=1e-15, abs=0.0)
    ship2 = ships()[1]
    _, r0, rf, theta_f = ship2.polar()
    assert base.costs[1] == pytest.approx(constrained_extremal(r0, rf, theta_f, 4, length=base.lengths[1]).cost,
                                          rel=1e-12, abs=0.0)
    assert plan.savings > 0.0
    assert plan.savings == pytest.approx(base.total_cost - plan.total_cost, rel=1e-12, abs=0.0)


def test_speeds_scale_lengths_and_the_optimum_matches_a_grid():
    problems = ships()
    speeds = (1.3, 0.8)
    plan = rendezvous(problems, speeds=speeds)
    assert plan.lengths == pytest.approx(tuple(v * plan.arrival_time for v in speeds), rel=1e-15, abs=0.0)
    t_grid, total_grid = grid_minimum(problems, speeds, *plan.interval)
    assert abs(plan.arrival_time - t_grid) <= 1e-6
    assert abs(plan.total_cost - total_grid) <= 1e-6
    # d(sum J)/dT = -sum V_i lambda_i = 0
    assert abs(np.dot(speeds, plan.multipliers)) <= 1e-10
    for ind, p, v in zip(plan.individual, problems, speeds):
        assert ind.arrival_time == pytest.approx(g.plan(p).length / v, rel=1e-12, abs=0.0)


def test_max_objective_against_a_dense_grid():
    # ship 1 alone first to a near goal, ship 2 from farther: the worst cost switches vehicles
    problems = [g.PlanningProblem(polar(1.0, 0.0), polar(1.0, 40.0), RADAR),
                g.PlanningProblem(polar(0.8, -10.0), polar(1.0, 40.0), RADAR)]
    plan = rendezvous(problems, objective="max")
    lo, hi = plan.interval
    times = np.linspace(lo, hi, 803)[1:-1]
    worst = np.max([cost_length_curve(p.start, p.goal, RADAR, times).costs for p in problems], axis=0)
    k = int(np.argmin(worst))
    # the dense grid's least worst cost is never below the optimum's (observed margin)
    assert plan.worst_cost <= worst.min() * (1.0 + 1e-12)
    assert abs(plan.arrival_time - times[k]) <= 2.0 * (times[1] - times[0])
    # at a crossing the two costs are equal
    if plan.at_bound is None and abs(plan.multipliers[0]) > 1e-6 and abs(plan.multipliers[1]) > 1e-6:
        assert plan.costs[0] == pytest.approx(plan.costs[1], rel=1e-8, abs=0.0)


# 2 to 4 vehicles in make test; 5 to 8 (2 s each) in make accept (make test stays under 4 minutes on 2 cores)
@pytest.mark.parametrize("count", [2, 3, 4, *(pytest.param(n, marks=pytest.mark.accept) for n in range(5, 9))])
def test_random_vehicles_never_above_baseline_nor_grid(count):
    rng = np.random.default_rng(100 + count)
    goal = polar(1.0, 0.0)
    while True:  # draw until the vehicles' intervals of arrival times overlap (Proposition 6.2.1)
        problems = []
        for _ in range(count):
            r, deg = rng.uniform(0.85, 1.25), rng.choice([-1.0, 1.0]) * rng.uniform(25.0, 55.0)
            problems.append(g.PlanningProblem(polar(r, deg), goal, RADAR))
        speeds = rng.uniform(0.8, 1.2, count)
        bounds = [g.length_bounds(p) for p in problems]
        if max(b[0] / v for b, v in zip(bounds, speeds)) < min(b[1] / v for b, v in zip(bounds, speeds)):
            break
    plan = rendezvous(problems, speeds=speeds)
    lo, hi = plan.interval
    times = np.linspace(lo, hi, 82)[1:-1]
    summed = sum(cost_length_curve(p.start, p.goal, RADAR, v * times).costs for p, v in zip(problems, speeds))
    assert plan.total_cost <= summed.min() * (1.0 + 1e-12)
    if plan.baseline is not None:
        assert plan.total_cost <= plan.baseline.total_cost * (1.0 + 1e-12)
    for p, length in zip(plan.plans, plan.lengths):
        assert p.length == pytest.approx(length, rel=1e-7, abs=0.0)


def test_no_common_time_names_the_vehicles_and_intervals():
    near = g.PlanningProblem(polar(1.0, 0.0), polar(1.0, 20.0), RADAR, max_length=0.5)
    far = g.PlanningProblem(polar(5.0, 10.0), polar(1.0, 20.0), RADAR)
    with pytest.raises(RendezvousError) as info:
        rendezvous([near, far], names=["alpha", "bravo"])
    message = str(info.value)
    assert "Proposition 6.2.1" in message and "alpha" in message and "bravo" in message
    assert set(info.value.vehicles) == {0, 1}
    (a_lo, a_hi), (b_lo, b_hi) = info.value.intervals
    assert a_hi == pytest.approx(0.5, rel=1e-15, abs=0.0)
    assert b_lo == pytest.approx(math.dist(far.start, far.goal), rel=1e-15, abs=0.0)
    assert f"{b_lo:.6g}" in message and f"{a_hi:.6g}" in message


def test_speeds_that_separate_the_intervals_are_rejected():
    # the same geometry at speeds 10 and 0.1 cannot share a time
    with pytest.raises(RendezvousError, match="ship1.*ship0|ship0.*ship1"):
        rendezvous(ships(), speeds=(10.0, 0.1), names=["ship0", "ship1"])


@pytest.mark.parametrize("speeds, match", [((1.0,), "2 vehicles"), ((1.0, -1.0), r"speeds\[1\]"),
                                           ((1.0, float("nan")), r"speeds\[1\]")])
def test_bad_speeds(speeds, match):
    with pytest.raises(g.PlanningError, match=match):
        rendezvous(ships(), speeds=speeds)


def test_bad_input():
    with pytest.raises(g.PlanningError, match="objective"):
        rendezvous(ships(), objective="mean")
    with pytest.raises(g.PlanningError, match="at least two"):
        rendezvous(ships()[:1])
    exact = g.PlanningProblem(polar(1.0, 0.0), polar(1.0, 45.0), RADAR, length=1.5)
    with pytest.raises(g.PlanningError, match="vehicle 1 has an exact length"):
        rendezvous([ships()[0], exact])
    # 90 deg about a radar without a budget: no optimum of its own (Theorem 3.3.1)
    around = g.PlanningProblem(polar(1.0, 0.0), polar(1.0, 90.0), RADAR)
    with pytest.raises(g.PlanningError, match="vehicle 1 has no optimum of its own"):
        rendezvous([ships()[0], around])
    with pytest.raises(RendezvousError, match="no vehicle's length is bounded"):
        rendezvous([around, around])


def test_a_budget_bounds_the_arrival_time():
    """A vehicle beyond 60 deg with a budget: its cost falls all the way, so T* is its budget when
    the others cannot pull it back; the interval's upper end is that budget."""
    around = g.PlanningProblem(polar(1.0, 0.0), polar(1.0, 90.0), RADAR, max_length=2.0)
    other = g.PlanningProblem(polar(1.2, 10.0), polar(1.0, 90.0), RADAR, max_length=2.0)
    plan = rendezvous([around, other])
    assert plan.interval[1] == pytest.approx(2.0, rel=1e-15, abs=0.0)
    assert plan.individual[0].length == pytest.approx(2.0, rel=1e-15, abs=0.0)
    if plan.at_bound is not None:
        assert plan.arrival_time == plan.interval[1]
        # at the bound the total still falls: sum lambda_i > 0
        assert sum(plan.multipliers) > 0.0
    else:
        assert abs(sum(plan.multipliers)) <= 1e-10


def test_direct_method_vehicles_agree_with_the_constrained_planner():
    """A keep-in range (inactive: 5 start ranges) sends both ships to the direct method; its T*, costs and
    multipliers must match the constrained planner's exact curves to the direct method's accuracy."""
    exact = ships()
    keep = [g.PlanningProblem(p.start, p.goal, RADAR, max_range=5.0, max_length=1.8) for p in exact]
    a, b = rendezvous(exact), rendezvous(keep, curve_points=5)
    assert [p.method for p in b.plans] == ["direct", "direct"]
    assert b.interval[1] == 1.8  # the direct method knows no fold: the budget bounds the interval
    # observed: T* 1.6e-6 apart (the curves' 16-knot solves), total cost 8e-8, multipliers 1.2e-4 relative
    assert b.arrival_time == pytest.approx(a.arrival_time, rel=2e-5, abs=0.0)
    assert b.total_cost == pytest.approx(a.total_cost, rel=1e-6, abs=0.0)
    assert b.multipliers == pytest.approx(a.multipliers, rel=1e-3, abs=0.0)
    assert b.total_cost <= b.baseline.total_cost
