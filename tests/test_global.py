"""guidance.planners.global_planner: the global planner through a field of threats (issue 10, part B)."""

import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.planners.direct import plan_along
from rosefly.guidance.planners.global_planner import homotopy_class, plan_global

from multi_start import multi_start, random_field
from quadrature import quadrature_exposure

# The tests refine at 256 spline samples (no 2048-sample polish): the same numerics, a quarter of
# the time; benchmarks/bench_global.py runs the defaults.
SAMPLES = 256


def _problem(start, goal, threats, **kw):
    return g.PlanningProblem(start, goal, threats, **kw)


# --- well-posedness ---------------------------------------------------------------------------

def test_the_dissertations_two_radars_without_a_length_term_are_an_error_that_says_what_to_add():
    problem = _problem((-0.5, -0.5), (0.5, 0.5), [g.Radar(0.0, 0.0), g.Radar(1.0, 0.0)])
    for method in ("auto", "global", "direct"):
        with pytest.raises(g.PlanningError, match=r"Add a length term \(max_length, length or length_weight\) "
                                                  r"or a bound \(max_range\)") as info:
            g.check_problem(problem, method)
        assert info.value.field is None
    for fix in ({"max_length": 2.0}, {"length": 2.0}, {"length_weight": 0.1}, {"max_range": 3.0}):
        assert g.check_problem(_problem((-0.5, -0.5), (0.5, 0.5), [g.Radar(0.0, 0.0), g.Radar(1.0, 0.0)],
                                        **fix)) == "global"


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "x"])
def test_a_bad_length_weight_names_the_field(value):
    with pytest.raises(g.PlanningError, match="length_weight must be a finite exposure per metre > 0") as info:
        _problem((0.0, 0.0), (1.0, 0.0), [g.Radar(0.5, 0.3)], length_weight=value)
    assert info.value.field == "length_weight"


def test_the_single_threat_planners_refuse_a_length_weight():
    problem = _problem((1.0, 0.0), (0.0, 1.0), [g.Radar(0.0, 0.0)], length_weight=0.1)
    for method in ("closed-form", "constrained"):
        with pytest.raises(g.PlanningError, match="does not take length_weight") as info:
            g.check_problem(problem, method)
        assert info.value.field == "method"
    assert g.check_problem(problem) == "global"


# --- classes ----------------------------------------------------------------------------------

def test_homotopy_class_by_hand():
    threats = (g.Radar(0.0, 1.0), g.Radar(0.0, -1.0))
    between = np.array([(-3.0, 0.0), (3.0, 0.0)])
    above = np.array([(-3.0, 0.0), (0.0, 2.0), (3.0, 0.0)])
    below = np.array([(-3.0, 0.0), (0.0, -2.0), (3.0, 0.0)])
    # walking east, a radar to the north is on the left
    assert homotopy_class(between, threats) == g.HomotopyClass(left=(0,), right=(1,))
    assert homotopy_class(above, threats) == g.HomotopyClass(left=(), right=(0, 1))
    assert homotopy_class(below, threats) == g.HomotopyClass(left=(0, 1), right=())


# --- hand-checkable cases -----------------------------------------------------------------------

EQUAL = [g.Radar(0.0, 1.0), g.Radar(0.0, -1.0)]


def test_a_budget_equal_to_the_distance_on_the_bisector_leaves_only_the_straight_segment():
    p = g.plan((-2.0, 0.0), (2.0, 0.0), EQUAL, max_length=4.0)
    assert p.method == "global"
    assert p.path.shape == (2, 2) and p.length == pytest.approx(4.0, rel=1e-15, abs=0.0)
    # by hand: 2 * integral_{-2}^{2} dx / (x**2 + 1)**2 = 2 * [x / (2 (x**2 + 1)) + atan(x) / 2] = 0.8 + 2 atan 2
    assert p.cost == pytest.approx(0.8 + 2.0 * math.atan(2.0), rel=1e-14, abs=0.0)
    assert [c.homotopy for c in p.candidates] == [g.HomotopyClass(left=(0,), right=(1,))]


def test_mirror_symmetry():
    # a field and its mirror image in the start-goal line: the same cost, the mirrored path, the
    # classes with left and right exchanged
    field = [g.Radar(0.3, 0.25, power=1.0), g.Radar(0.6, -0.15, power=2.0), g.Radar(0.8, 0.2, power=0.5)]
    mirror = [g.Radar(t.east, -t.north, power=t.power) for t in field]
    p = plan_global(_problem((0.0, 0.0), (1.0, 0.0), field, max_length=1.15), samples=SAMPLES)
    q = plan_global(_problem((0.0, 0.0), (1.0, 0.0), mirror, max_length=1.15), samples=SAMPLES)
    # observed 1e-9; 1e-6 is the refinement's tolerance
    assert q.cost == pytest.approx(p.cost, rel=1e-6, abs=0.0)
    assert q.homotopy == g.HomotopyClass(left=p.homotopy.right, right=p.homotopy.left)
    mirrored = np.interp(np.linspace(0, 1, 50), q.arc_length / q.length, -q.path[:, 1])
    assert np.max(np.abs(mirrored - np.interp(np.linspace(0, 1, 50), p.arc_length / p.length, p.path[:, 1]))) < 1e-3


def test_a_vanishing_second_radar_gives_the_single_radar_optimum():
    exact = g.single_threat(1.0, 1.0, math.pi / 4)
    threats = [g.Radar(0.0, 0.0), g.Radar(0.2, 0.9, power=1e-12)]
    goal = (math.cos(math.pi / 4), math.sin(math.pi / 4))
    p = plan_global(_problem((1.0, 0.0), goal, threats, max_length=2.0 * exact.length))  # 2048 samples
    # the budget is slack: the closed form (Theorem 3.3.1)
    assert p.cost == pytest.approx(exact.cost, rel=1e-6, abs=0.0)
    assert p.length == pytest.approx(exact.length, rel=1e-4, abs=0.0)


def test_a_far_radar_changes_nothing():
    near = [g.Radar(0.4, 0.1), g.Radar(0.7, -0.1, power=0.5)]
    far = g.Radar(50.0, 80.0, power=1.0)
    p = plan_global(_problem((0.0, 0.0), (1.0, 0.0), near, max_length=1.2), samples=SAMPLES)
    q = plan_global(_problem((0.0, 0.0), (1.0, 0.0), [*near, far], max_length=1.2), samples=SAMPLES)
    assert q.homotopy == g.HomotopyClass(left=tuple(i for i in p.homotopy.left), right=(*p.homotopy.right, 2)) or \
        q.homotopy == g.HomotopyClass(left=(*p.homotopy.left, 2), right=p.homotopy.right)
    # the far radar adds at most its exposure along the path (<= 1.2 / 94**4 ~ 2e-8 here)
    extra = quadrature_exposure(q.path, [far])
    assert abs(q.cost - (p.cost + extra)) <= 1e-6 * p.cost + extra


def test_cost_is_the_exact_exposure_and_candidates_are_distinct_classes_cheapest_first():
    p = plan_global(_problem((-3.0, 0.0), (3.0, 0.0), [g.Radar(0.0, 0.6), g.Radar(0.5, -0.9, power=2.0)],
                             max_length=8.4), samples=SAMPLES)
    assert p.cost == pytest.approx(quadrature_exposure(p.path, p.threats), rel=1e-12, abs=0.0)
    assert p.length <= 8.4 * (1 + 1e-8)
    assert p.candidates[0] is p or p.candidates[0].cost == p.cost
    costs = [c.cost for c in p.candidates]
    assert costs == sorted(costs) and len(p.candidates) >= 2
    assert len({c.homotopy for c in p.candidates}) == len(p.candidates)
    for c in p.candidates:
        assert homotopy_class(c.path, p.threats) == c.homotopy
        assert c.cost == pytest.approx(quadrature_exposure(c.path, p.threats), rel=1e-12, abs=0.0)
    # going above both radars beats passing between them (and below both)
    assert p.homotopy == g.HomotopyClass(left=(), right=(0, 1))


def test_length_weight_is_the_multiplier_of_the_length_constraint():
    # min J + w L has length L*; the constrained planner (Chebyshev collocation, a different solver)
    # at exactly L* must have lambda = -dJ/dL = w and the same J
    w = 0.05
    goal = (math.cos(math.radians(50)), math.sin(math.radians(50)))
    p = plan_global(_problem((1.0, 0.0), goal, [g.Radar(0.0, 0.0)], length_weight=w), samples=SAMPLES)
    c = g.plan_constrained((1.0, 0.0), goal, g.Radar(0.0, 0.0), length=p.length)
    assert p.cost == pytest.approx(c.cost, rel=2e-5, abs=0.0)  # observed 1e-6 (512 samples)
    assert c.diagnostics["lambda"] == pytest.approx(w, rel=2e-3, abs=0.0)


# --- never trapped: global against multi-starts of the direct method ----------------------------

# One field of 3 radars, the multi-starts refined to N = 32 (a class missed costs per cent, a
# coarser refinement 1e-5): 20 full multi-starts took 93 s here. The full 50 fields, with
# full multi-starts, run in tests/test_global_acceptance.py (make accept).
FIELDS_IN_MAKE_TEST = (23,)


@pytest.mark.parametrize("seed", FIELDS_IN_MAKE_TEST)
def test_global_is_never_above_the_best_of_twenty_direct_multi_starts(seed):
    problem = random_field(seed)
    threats, budget = problem.threats, problem.max_length
    p = plan_global(problem, samples=SAMPLES)
    best = multi_start(problem, 20, seed, samples=SAMPLES, coarse_samples=None, max_segments=32)
    assert p.cost <= best.cost * (1.0 + 1e-4)
    print(f"seed {seed}: {len(threats)} radars, budget {budget:.3f}: global {p.cost:.9g}, best of 20 {best.cost:.9g}, "
          f"strictly better: {p.cost < best.cost * (1 - 1e-6)}")


# --- the refinements ----------------------------------------------------------------------------

def test_each_class_refined_as_an_extremal_matches_the_direct_method_in_that_class():
    # the extremal (a boundary-value problem) and the direct method (SLSQP on knots, N doubled to
    # 1e-6) are independent solvers of the same class optimum, both at 2048 samples
    problem = _problem((-3.0, 0.0), (3.0, 0.0), [g.Radar(0.0, 0.6), g.Radar(0.5, -0.9, power=2.0)], max_length=8.4)
    p = plan_global(problem)
    assert p.details["extremal"] is True
    # the other class, around both radars the other way, needs 9.3 > 8.4 on the grid: its grid
    # path is no start for the extremal, and the direct method's screen leaves it 137% above
    assert [c.details["extremal"] for c in p.candidates] == [True, False] and not p.candidates[1].converged
    for c in p.candidates[:1]:
        direct = plan_along(problem, c.path)
        assert homotopy_class(direct.path, problem.threats) == c.homotopy
        assert direct.length <= 8.4 * (1 + 1e-8) and c.length <= 8.4 * (1 + 1e-8)
        # observed |difference| <= 3e-7 (the chord error of 2048 samples); 1e-6 is the refinement's tolerance
        assert c.cost == pytest.approx(direct.cost, rel=1e-6, abs=0.0)


def test_a_range_limit_is_refined_by_the_direct_method():
    # the extremal does not take max_range: every class goes to the direct method, which keeps it
    problem = _problem((-3.0, 0.0), (3.0, 0.0), [g.Radar(0.0, 0.6), g.Radar(0.5, -0.9, power=2.0)], max_range=5.0)
    p = plan_global(problem, samples=SAMPLES)
    assert all(not c.details["extremal"] for c in p.candidates)
    for c in p.candidates:
        assert max(np.max(np.hypot(*(c.path - t.position).T)) for t in problem.threats) <= 5.0 * (1 + 1e-8)
    assert p.cost == pytest.approx(quadrature_exposure(p.path, p.threats), rel=1e-12, abs=0.0)


def test_the_batched_grid_descents_are_the_single_ones():
    from rosefly.guidance.planners import global_field as gf, global_planner as gp

    problem = random_field(3)
    grid = gf.grid_of(problem, gf.region_of(problem), gp.GRID_POINTS)
    fields, _ = gf.budget_weight(grid, problem)
    # nodes in the valleys of the through-cost (a node on the masked rim may descend along it)
    i, j = np.nonzero(fields.through <= 1.2 * np.nanmin(fields.through))
    pick = np.random.default_rng(0).choice(i.size, 7, replace=False)
    seeds = np.stack([grid.u[i[pick]], grid.v[j[pick]]], axis=1)
    batched = fields.paths_through(grid, seeds)
    for seed, path in zip(seeds, batched):
        np.testing.assert_array_equal(path, fields.path_through(grid, seed))
