"""The Voronoi planner's k shortest graph paths (Yen) and its classes option (issue 25 item 4)."""

import itertools
import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.analysis.planner_comparison import seeded_field
from rosefly.guidance.planners.global_field import homotopy_class
from rosefly.guidance.planners.voronoi import voronoi_graph
from rosefly.guidance.problem import PlanningProblem

WEIGHT = 1e-15  # exposure per m


def _small_graph_threats():
    return [g.Radar(6000.0, 2000.0), g.Radar(11000.0, -3000.0), g.Radar(15000.0, 2500.0)]


def _small_graph():
    return voronoi_graph(PlanningProblem((0.0, 0.0), (20000.0, 0.0), _small_graph_threats(), length_weight=WEIGHT))


def _all_simple_path_costs(graph, weight):
    """Every loopless start-goal path's ``exposure + weight * length``, by depth-first enumeration."""
    w = graph.exposure + weight * graph.length
    adjacent: dict[int, list[tuple[int, float]]] = {}
    for k, (a, b) in enumerate(graph.edges):
        adjacent.setdefault(int(a), []).append((int(b), float(w[k])))
        adjacent.setdefault(int(b), []).append((int(a), float(w[k])))
    costs = []

    def walk(node, visited, cost):
        if node == graph.goal:
            costs.append(cost)
            return
        for other, step in adjacent[node]:
            if other not in visited:
                visited.add(other)
                walk(other, visited, cost + step)
                visited.remove(other)

    walk(graph.start, {graph.start}, 0.0)
    return sorted(costs)


def test_yen_gives_the_k_cheapest_loopless_paths_of_the_brute_force():
    graph = _small_graph()
    brute = _all_simple_path_costs(graph, WEIGHT)
    assert len(brute) > 100  # 443 loopless paths on this graph
    routes = list(itertools.islice(graph.shortest_paths(WEIGHT), 20))
    costs = [graph.route_cost(r)[0] + WEIGHT * graph.route_cost(r)[1] for r in routes]
    # the same sums in another order: rounding of a few ulps (1e-12 relative is 1e4 of them)
    np.testing.assert_allclose(costs, brute[:20], rtol=1e-12)
    assert all(len(set(r.tolist())) == len(r) for r in routes)  # loopless
    assert len({tuple(r.tolist()) for r in routes}) == len(routes)  # distinct
    assert all(r[0] == graph.start and r[-1] == graph.goal for r in routes)
    np.testing.assert_array_equal(routes[0], graph.shortest_path(WEIGHT))


def test_class_routes_are_one_per_class_in_increasing_cost():
    graph = _small_graph()
    threats = tuple(_small_graph_threats())
    routes = graph.class_routes(WEIGHT, threats, 4)
    classes = [homotopy_class(graph.nodes[r], threats) for r in routes]
    assert len(routes) == 4 and len(set(classes)) == 4
    costs = [graph.route_cost(r)[0] + WEIGHT * graph.route_cost(r)[1] for r in routes]
    assert costs == sorted(costs)
    with pytest.raises(g.PlanningError, match="classes must be an integer >= 1, got 0"):
        graph.class_routes(WEIGHT, threats, 0)


def test_refining_several_classes_recovers_the_class_the_graph_missed():
    """seeded_field(2, 5): the graph's class costs 7.2x the global optimum even refined (the docs' table);
    refining the cheapest graph path of each of 4 classes finds the global planner's class and cost."""
    problem = seeded_field(2, 5, budget_ratio=1.5)
    one = g.plan(problem, method="voronoi", options={"refine": True})
    four = g.plan(problem, method="voronoi", options={"refine": True, "classes": 4})
    best = g.plan(problem, method="global")
    assert one.details["classes"] == 1 and four.details["classes"] == 4
    assert one.cost > 5.0 * best.cost
    # observed 3.10931418e-11 against the global planner's 3.10931650e-11 (both refined solutions of one
    # class's extremal, to their solvers' tolerances)
    assert four.cost == pytest.approx(best.cost, rel=1e-5)
    assert four.length <= problem.max_length * (1.0 + 1e-8)
    assert homotopy_class(four.path, problem.threats) == homotopy_class(best.path, problem.threats)
    with pytest.raises(g.PlanningError, match="classes must be an integer >= 1"):
        g.plan(problem, method="voronoi", options={"classes": True})
