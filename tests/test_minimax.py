"""guidance.planners.minimax: the Sec. 6.4 baseline (Figs. 6.18-6.20) and the shipped trap scenario."""

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.planners.extremal import plan_extremal
from rosefly.guidance.planners.minimax import plan_minimax
from rosefly.sim.flight import fly
from rosefly.sim.scenario import load_scenario

from quadrature import quadrature_exposure

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
TWO = (g.Radar(0.0, 0.0), g.Radar(1.0, 0.0))
A, B = (0.5, -0.5), (0.5, 0.5)   # Figs. 6.18, 6.19: both end points on the bisector x = 1/2


def test_fig_6_18_first_steps_avoid_radar_1_then_radar_2():
    p = plan_minimax(A, B, TWO, max_length=1.5, step=0.2)
    assert p.method == "minimax" and p.details["first_threat"] == 0 and p.details["switches"] >= 1
    first = p.point_at(0.2)
    assert first[0] > 0.5          # the first step turns away from the radar at the origin
    assert p.length <= 1.5 * (1.0 + p.constraint_tolerance)
    assert p.cost == pytest.approx(quadrature_exposure(p.path, TWO), rel=1e-9, abs=0.0)


def test_fig_6_19_converges_to_the_voronoi_edge():
    deviation = {}
    for step in (0.08, 0.02):
        p = plan_minimax(A, B, TWO, max_length=1.5, step=step)
        deviation[step] = float(np.max(np.abs(p.path[:, 0] - 0.5)))
        # it stays within a step of the edge (observed 0.99 and 0.999 of a step)
        assert deviation[step] <= step
    assert deviation[0.02] < 0.3 * deviation[0.08]


def test_one_threat_minimax_is_the_one_threat_optimum():
    # Re-planning from a point of an optimal path gives its rest (the principle of optimality):
    # minimax against one radar flies the constrained (or closed-form) optimum.
    for goal, budget in (((math.cos(2.0), math.sin(2.0)), 4.0), ((1.2 * math.cos(0.6), 1.2 * math.sin(0.6)), 4.0)):
        best = g.plan((1.0, 0.0), goal, g.Radar(0.0, 0.0), max_length=budget)
        p = plan_minimax((1.0, 0.0), goal, [g.Radar(0.0, 0.0)], max_length=budget, step=0.1)
        assert p.cost == pytest.approx(best.cost, rel=2e-7, abs=0.0)   # observed 5e-9, 3e-8


def test_registry_reaches_it_by_name_only():
    problem = g.PlanningProblem(A, B, TWO, max_length=1.5)
    assert g.check_problem(problem) == "global"  # auto: the global planner for several threats
    assert g.check_problem(problem, "minimax") == "minimax"
    assert g.plan(problem, method="minimax").method == "minimax"


@pytest.mark.parametrize("kwargs, match", [({}, "Add a length term"), ({"length": 1.5}, "not an exact length"),
                                           ({"max_range": 3.0}, "does not take max_range")])
def test_problems_it_does_not_take(kwargs, match):
    with pytest.raises(g.PlanningError, match=match) as info:
        g.plan(g.PlanningProblem(A, B, TWO, **kwargs), method="minimax")
    # no budget at all: the problem is not well posed, before any planner (field None)
    assert info.value.field == (None if not kwargs else "method")


@pytest.mark.parametrize("step", [0.0, -1.0, math.nan, math.inf])
def test_bad_step(step):
    with pytest.raises(g.PlanningError, match="step must be a distance > 0 m"):
        plan_minimax(A, B, TWO, max_length=1.5, step=step)


@pytest.mark.slow
def test_the_trap_scenario_in_plan_and_in_flight(tmp_path):
    scenario = load_scenario(SCENARIOS / "minimax_trap.toml")
    (vehicle,) = scenario.vehicles
    assert vehicle.plan.method == "minimax"
    threats = scenario.threats
    # around the outside of the funnel: the extremal from a guess above the upper row, same budget
    around = plan_extremal(vehicle.start, vehicle.goal, threats,
                           guess=np.array([vehicle.start, (5e3, 13e3), (35e3, 13e3), vehicle.goal]),
                           max_length=vehicle.plan.max_length)
    result = fly(scenario, logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.status == "arrived" and v.method == "minimax"
    # trapped: it keeps to the Voronoi edge between the pairs (observed 29 times the around cost)
    assert v.planned_length <= vehicle.plan.max_length * (1 + g.CONSTRAINT_TOLERANCE)
    assert v.planned_cost > 10.0 * around.cost
    # ... and in flight too: the flown path is worse than the around plan by as much (observed 31x).
    # Re-planned every 2.4 km (the file's step) the path is flyable at 477 m turn radius: realised/planned
    # observed 1.0046 (at the default 800 m step it chatters beyond the turn radius: 0.90)
    assert v.realised_planar > 10.0 * around.cost
    assert abs(v.ratio - 1.0) < 0.02


def test_the_step_is_a_planner_option_that_plan_forwards_and_other_planners_refuse():
    problem = g.PlanningProblem(A, B, TWO, max_length=1.5)
    by_option = g.plan(problem, method="minimax", options={"step": 0.1})
    direct_call = plan_minimax(problem, step=0.1)
    assert np.array_equal(by_option.path, direct_call.path) and by_option.details["step"] == 0.1
    assert not np.array_equal(by_option.path, g.plan(problem, method="minimax").path)  # the default step differs
    with pytest.raises(g.PlanningError, match="method 'global' takes no option 'step'; its options: none") as info:
        g.plan(problem, method="global", options={"step": 0.1})
    assert info.value.field == "step"
    with pytest.raises(g.PlanningError, match="method 'minimax' takes no option 'steps'; its options: 'step'"):
        g.plan(problem, method="minimax", options={"steps": 0.1})
