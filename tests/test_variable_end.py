"""Variable end points (issue 25 item 3, Hebert Sec. 8.3): a goal line or circle, checked independently.

* one radar escaping its circle from inside: the radial path, cost (1/r0^3 - 1/R^3)/3 (the analytic integral);
* one radar to a border line: the end point against a brute-force scan of the closed form along the line,
  the cost against a fine direct optimisation with the end point free (L-BFGS-B on a polyline, exact
  segment exposure), and the transversality condition (the path meets the line orthogonally);
* two radars to a line with the global planner: orthogonal arrival, and no better end point on a grid.
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from rosefly import guidance as g
from rosefly.guidance.goal_curves import GoalCircle, GoalLine

RADAR = g.Radar(0.0, 0.0)


@pytest.mark.parametrize("start", [(3000.0, 1000.0), (-2000.0, -6000.0), (500.0, 0.0)])
def test_one_radar_escaping_its_circle_goes_radially_at_the_analytic_cost(start):
    R = 10e3
    p = g.plan(start, GoalCircle((0.0, 0.0), R), [RADAR])
    r0 = math.hypot(*start)
    assert p.cost == pytest.approx((1 / r0**3 - 1 / R**3) / 3, rel=1e-9)
    assert math.hypot(*p.goal) == pytest.approx(R, rel=1e-12)
    # on the ray from the radar through the start
    assert (start[0] * p.goal[1] - start[1] * p.goal[0]) / (r0 * R) == pytest.approx(0.0, abs=1e-6)
    assert abs(p.details["transversality"]) < 1e-5


def _free_end_direct(start, line_y, threats, segments=32):
    """A fine direct optimisation with a free end on y = line_y: the interior vertices and the end's east are
    free (BFGS on km and the cost x 1e12, with the exact segment-exposure gradient)."""
    start = np.asarray(start, float)
    scale, unit = 1e12, 1e3

    def path_of(z):
        return np.vstack([start, z[:-1].reshape(-1, 2) * unit, [z[-1] * unit, line_y]])

    def cost_and_gradient(z):
        p = path_of(z)
        value, grad = 0.0, np.zeros_like(p)
        for t in threats:
            v, d0, d1 = g.segment_exposure_gradient(p[:-1], p[1:], t)
            value += float(np.sum(v))
            grad[:-1] += d0
            grad[1:] += d1
        return scale * value, scale * unit * np.concatenate([grad[1:-1].ravel(), [grad[-1, 0]]])

    end0 = np.array([start[0], line_y])
    z0 = np.concatenate([(start + np.outer(np.linspace(0, 1, segments + 1)[1:-1], end0 - start)).ravel() / unit,
                         [start[0] / unit]])
    res = minimize(cost_and_gradient, z0, jac=True, method="BFGS", options={"gtol": 1e-12, "maxiter": 20000})
    return res.fun / scale, path_of(res.x)


def _cost_or_inf(start, end):
    try:
        return g.plan(start, end, [RADAR]).cost
    except g.NoOptimalPathError:
        return math.inf


def test_one_radar_to_a_border_line_against_brute_force_and_a_fine_direct_optimisation():
    start, line = (3000.0, 4000.0), GoalLine((0.0, 8000.0), (1.0, 0.0))
    p = g.plan(start, line, [RADAR])
    assert p.method == "closed-form" and p.goal[1] == pytest.approx(8000.0)
    # brute force over the end point (the closed form to each of 601 points of the line, 30 m apart; none beyond 60 deg)
    xs = np.linspace(-4e3, 14e3, 601)
    costs = np.array([_cost_or_inf(start, (x, 8000.0)) for x in xs])
    assert p.cost <= costs.min() * (1 + 1e-12)
    assert p.goal[0] == pytest.approx(xs[np.argmin(costs)], abs=2 * (xs[1] - xs[0]))
    # transversality: the arrival is orthogonal to the line (course 0 or pi: due north)
    assert abs(p.details["transversality"]) < 1e-5
    assert abs(math.sin(p.arrival_course)) < 1e-5
    # a fine direct optimisation with the end free finds the same cost and end point (its polyline is above it)
    direct_cost, direct_path = _free_end_direct(start, 8000.0, [RADAR])
    assert direct_cost == pytest.approx(p.cost, rel=1e-4) and direct_cost >= p.cost * (1 - 1e-9)
    assert direct_path[-1, 0] == pytest.approx(p.goal[0], abs=5.0)


@pytest.mark.accept  # the global planner over a scan of end points, 5 s: make accept
def test_two_radars_to_a_border_with_the_global_planner_meet_it_orthogonally():
    threats = [g.Radar(-3e3, 6e3), g.Radar(4e3, 5e3)]
    start, line = (0.0, 0.0), GoalLine((0.0, 12e3), (1.0, 0.0))
    p = g.plan(start, line, threats, method="global", max_length=20e3)
    assert p.method == "global" and p.goal[1] == pytest.approx(12e3)
    assert abs(p.details["transversality"]) < 2e-2
    t = p.details["end_parameter"]
    grid = [g.plan(start, (t + dx, 12e3), threats, method="global", max_length=20e3).cost
            for dx in (-1500.0, -500.0, 500.0, 1500.0)]
    assert p.cost <= min(grid) * (1 + 1e-6)


def test_refusals_name_the_field():
    with pytest.raises(g.PlanningError, match="on the goal curve"):
        g.plan((0.0, 8000.0), GoalLine((0.0, 8000.0), (1.0, 0.0)), [g.Radar(0.0, 0.0)])
    with pytest.raises(g.PlanningError, match="direction"):
        GoalLine((0.0, 0.0), (0.0, 0.0))
    with pytest.raises(g.PlanningError, match="radius"):
        GoalCircle((0.0, 0.0), -1.0)
    with pytest.raises(g.PlanningError, match="PlanningProblem"):
        g.plan(g.PlanningProblem((1.0, 0.0), (2.0, 0.0), [RADAR]), GoalCircle((0.0, 0.0), 5.0))
