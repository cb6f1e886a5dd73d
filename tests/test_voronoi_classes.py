"""The Voronoi planner's k shortest graph paths (Yen) and its classes option (issue 25 item 4)."""

import itertools
import math

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.analysis.planner_comparison import seeded_field
from rosefly.guidance.planners.global_field import homotopy_class
from rosefly.guidance.planners.voronoi import apollonius_graph, voronoi_graph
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


# --- the Apollonius (weighted) diagram of unequal powers -------------------------------------------

def _mirrored(graph, problem):
    """The threats' positions and their mirror images in the box sides (the clipping of both graphs)."""
    e0, e1, n0, n1 = graph.box
    sites = np.array([t.position for t in problem.threats])
    return np.vstack([sites, np.column_stack([2 * e0 - sites[:, 0], sites[:, 1]]),
                      np.column_stack([2 * e1 - sites[:, 0], sites[:, 1]]),
                      np.column_stack([sites[:, 0], 2 * n0 - sites[:, 1]]),
                      np.column_stack([sites[:, 0], 2 * n1 - sites[:, 1]])])


def _rates(points, sites, powers):
    """Each point's exposure rate P / r**4 from each site (radars)."""
    r = np.hypot(points[:, None, 0] - sites[None, :, 0], points[:, None, 1] - sites[None, :, 1])
    return powers[None, :] / r**4


def test_with_equal_powers_the_weighted_graph_is_the_voronoi_graph():
    problem = PlanningProblem((0.0, 0.0), (20000.0, 0.0), _small_graph_threats(), length_weight=WEIGHT)
    weighted, plain = apollonius_graph(problem), voronoi_graph(problem)
    sites = _mirrored(plain, problem)
    powers = np.ones(len(sites))

    def triple_points(graph):
        rates = _rates(graph.nodes[:-2], sites, powers)
        top = rates.max(axis=1, keepdims=True)
        return graph.nodes[:-2][np.sum(rates >= top * (1.0 - 1e-7), axis=1) >= 3]

    a, b = triple_points(weighted), triple_points(plain)
    assert len(a) == len(b) == 8  # 5 Voronoi vertices in the box and 3 more on its sides
    # scipy's Qhull vertices against the bisected arc ends: observed 8e-12 m
    assert max(np.min(np.hypot(*(a - p).T)) for p in b) < 1e-6
    assert max(np.min(np.hypot(*(b - p).T)) for p in a) < 1e-6
    costs = [g.plan(problem, method="voronoi", options={"weighted": w}).cost for w in (True, False)]
    assert costs[0] == pytest.approx(costs[1], rel=1e-12)


@pytest.mark.parametrize("powers", [(4.0, 0.5, 1.0), (1.0, 0.001, 1.0)], ids=["unequal", "enclosed"])
def test_the_weighted_graph_follows_the_equal_rate_loci(powers):
    """Every node but the start and goal has two threats (or a threat and its mirror) of equal, largest rate:
    it lies on an Apollonius circle of Sec. 6.3 where no third threat is stronger. The second case puts a weak
    radar near a strong one, so that its whole cell is a disk inside the other's (a closed arc)."""
    positions = [(6000.0, 2000.0), (8000.0, 1500.0) if powers[1] < 0.01 else (11000.0, -3000.0), (15000.0, 2500.0)]
    threats = [g.Radar(e, n, power=p) for (e, n), p in zip(positions, powers)]
    problem = PlanningProblem((0.0, 0.0), (20000.0, 0.0), threats, max_length=30000.0)
    graph = apollonius_graph(problem)
    sites = _mirrored(graph, problem)
    rates = _rates(graph.nodes[:-2], sites, np.tile(np.asarray(powers), 5))
    ordered = np.sort(rates, axis=1)
    # the two largest rates agree to rounding (the arcs' points are on the circles to ~1e-15 relative,
    # their ends bisected to 2**-60 of a sample step)
    np.testing.assert_allclose(ordered[:, -2], ordered[:, -1], rtol=1e-9)
    if powers[1] < 0.01:  # the weak radar's disk: nodes where it ties with the strong one, all around it
        weak = np.hypot(*(graph.nodes[:-2] - positions[1]).T)
        ring = graph.nodes[:-2][np.isclose(rates[:, 1], ordered[:, -1], rtol=1e-9)]
        bearings = np.sort(np.arctan2(ring[:, 1] - positions[1][1], ring[:, 0] - positions[1][0]))
        assert len(ring) >= 8 and np.max(np.diff(bearings)) < math.pi / 2 and weak.min() > 0.0
    p = g.plan(problem, method="voronoi", options={"weighted": True})
    assert p.details["weighted"] and p.length <= 30000.0 * (1.0 + 1e-9) and math.isfinite(p.cost)


def test_weighted_refuses_threats_of_two_kinds():
    threats = [g.Radar(6000.0, 2000.0), g.PassiveSensor(11000.0, -3000.0)]
    problem = PlanningProblem((0.0, 0.0), (20000.0, 0.0), threats, max_length=30000.0)
    with pytest.raises(g.PlanningError, match="weighted=True needs threats of one kind") as error:
        g.plan(problem, method="voronoi", options={"weighted": True})
    assert error.value.field == "weighted"
    with pytest.raises(g.PlanningError, match="weighted must be True or False"):
        g.plan(problem, method="voronoi", options={"weighted": 1})
