"""The Voronoi-graph planner (issue 25 item 1, Hebert Fig. 6.5), checked by independent computations.

* the graph: every ridge's points are equidistant from their two nearest threats (brute force over the
  threats) or on the clipping box; start and goal are joined only to vertices of the cell they lie in;
* the weights: every edge's exposure against adaptive quadrature (scipy.integrate.quad) of ``P / r**n``;
* the search: Dijkstra's route against a brute-force enumeration of every simple path of the graph;
* the comparison (item 2 on the shipped fields): the global planner never loses to the graph, with or
  without the refinement; the table of costs is printed (``pytest -s``) and asserted.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rosefly import guidance as g
from rosefly.guidance.planners import voronoi as vz
from rosefly.sim import load_scenario

SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios"
TWO = (g.Radar(0.0, 5e3), g.Radar(0.0, -5e3))
THREE = (g.Radar(-4e3, 3e3), g.Radar(1e3, -2e3), g.Radar(5e3, 2.5e3, power=2.0))


def _quad_exposure(a, b, threats):
    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.hypot(*(b - a)))
    if length == 0.0:
        return 0.0
    total = 0.0
    for t in threats:
        # the closest point splits the integral (a sharp peak there)
        u = float(np.clip(np.dot(t.position - a, b - a) / length**2, 0.0, 1.0))
        f = lambda s: t.power / float(np.sum((a + s * (b - a) - t.position) ** 2)) ** (t.exponent // 2) * length  # noqa: E731
        total += sum(quad(f, lo, hi, epsabs=0.0, epsrel=1e-12, limit=200)[0] for lo, hi in ((0.0, u), (u, 1.0))
                     if hi > lo)
    return total


def test_every_ridge_is_equidistant_from_its_two_nearest_threats_or_on_the_box():
    problem = g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), THREE, max_length=30e3)
    graph = vz.voronoi_graph(problem)
    e0, e1, n0, n1 = graph.box
    sites = np.array([t.position for t in THREE])
    ridge = (graph.edges[:, 0] < graph.start) & (graph.edges[:, 1] < graph.start)
    assert ridge.sum() >= 9
    for a, b in graph.edges[ridge]:
        for s in (0.1, 0.5, 0.9):
            x = (1 - s) * graph.nodes[a] + s * graph.nodes[b]
            d = np.sort(np.hypot(*(sites - x).T))
            on_box = min(abs(x[0] - e0), abs(x[0] - e1), abs(x[1] - n0), abs(x[1] - n1)) < 1e-6
            assert on_box or d[1] - d[0] < 1e-6 * d[0]
    # start and goal: joined only to vertices of their own cell (no nearer threat than their own on the segment)
    for end, point in ((graph.start, problem.start), (graph.goal, problem.goal)):
        own = int(np.argmin(np.hypot(*(sites - np.asarray(point)).T)))
        joined = [b if a == end else a for a, b in graph.edges if end in (a, b)]
        assert len(joined) >= 3
        for k in joined:
            for s in np.linspace(0.0, 1.0, 11):
                x = (1 - s) * np.asarray(point) + s * graph.nodes[k]
                d = np.hypot(*(sites - x).T)
                assert d[own] <= d.min() * (1 + 1e-9)


def test_edge_weights_are_the_exact_exposure_by_quadrature():
    problem = g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), THREE, max_length=30e3)
    graph = vz.voronoi_graph(problem)
    for (a, b), e, length in zip(graph.edges, graph.exposure, graph.length):
        ref = _quad_exposure(graph.nodes[a], graph.nodes[b], THREE)
        assert e == pytest.approx(ref, rel=1e-9, abs=1e-30)
        assert length == pytest.approx(math.dist(graph.nodes[a], graph.nodes[b]), rel=1e-15)


def _simple_paths(graph):
    """Every simple path from start to goal (depth-first; the test graphs have ~20 nodes)."""
    adjacency = {}
    for k, (a, b) in enumerate(graph.edges):
        adjacency.setdefault(int(a), []).append((int(b), k))
        adjacency.setdefault(int(b), []).append((int(a), k))
    out, stack = [], [(graph.start, [graph.start], [])]
    while stack:
        node, route, ks = stack.pop()
        if node == graph.goal:
            out.append((np.array(route), ks))
            continue
        for nxt, k in adjacency.get(node, []):
            if nxt not in route:
                stack.append((nxt, route + [nxt], ks + [k]))
    return out


@pytest.mark.parametrize("threats, budget", [(TWO, 22e3), (TWO, 40e3), (THREE, 21e3), (THREE, 26e3)])
def test_the_route_is_the_brute_force_optimum_of_its_lagrangian_and_meets_the_budget(threats, budget):
    problem = g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), threats, max_length=budget)
    p = vz.solve(problem)
    graph, mu = p.solution.graph, p.solution.multiplier
    paths = _simple_paths(graph)
    costs = [(float(np.sum(graph.exposure[ks])), float(np.sum(graph.length[ks]))) for _, ks in paths]
    assert p.length <= budget * (1 + 1e-12)
    best_lagrangian = min(e + mu * length for e, length in costs)
    assert p.solution.graph_cost + mu * p.length == pytest.approx(best_lagrangian, rel=1e-9)
    # the cost is the exact exposure of the path (quadrature), and never above any feasible path's on the
    # Lagrangian's lower hull; the true budget-constrained graph optimum can be lower (reported, asserted >=)
    assert p.cost == pytest.approx(sum(_quad_exposure(a, b, threats) for a, b in zip(p.path[:-1], p.path[1:])),
                                   rel=1e-9)
    assert p.cost == pytest.approx(p.solution.graph_cost, rel=1e-12)
    feasible = min(e for e, length in costs if length <= budget * (1 + 1e-12))
    assert p.cost >= feasible * (1 - 1e-12)
    if mu == 0.0:
        assert p.cost == pytest.approx(feasible, rel=1e-12)


def test_a_length_weight_is_fig_6_5s_cost_and_dijkstra_agrees_with_brute_force():
    problem = g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), THREE, length_weight=1e-16)
    p = g.plan(problem, method="voronoi")
    graph = p.solution.graph
    best = min(float(np.sum(graph.exposure[ks] + 1e-16 * graph.length[ks])) for _, ks in _simple_paths(graph))
    assert p.cost + 1e-16 * p.length == pytest.approx(best, rel=1e-12)
    assert p.solution.multiplier == 0.0


def test_registry_voronoi_is_reached_by_name_only_and_refuses_what_it_cannot_plan():
    problem = g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), TWO, max_length=30e3)
    assert g.check_problem(problem) == "global"
    assert g.check_problem(problem, "voronoi") == "voronoi"
    assert g.plan(problem, method="voronoi").method == "voronoi"
    for kwargs, field in (({"length": 25e3}, "exact length"), ({"max_range": 20e3, "max_length": 30e3}, "max_range")):
        with pytest.raises(g.PlanningError, match=field):
            g.plan(g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), TWO, **kwargs), method="voronoi")
    with pytest.raises(g.PlanningError, match="margin"):
        g.plan(problem, method="voronoi", options={"margin": 0.0})
    with pytest.raises(g.PlanningError, match="refine"):
        g.plan(problem, method="voronoi", options={"refine": "yes"})
    # a budget below every graph path (the graph path from a cell's vertex is longer than the line)
    with pytest.raises(g.PlanningError, match="no path on the Voronoi graph"):
        g.plan(g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), TWO, max_length=18.03e3), method="voronoi")


def test_the_same_problem_gives_the_same_plan_bit_for_bit():
    problem = g.PlanningProblem((-9e3, 0.0), (9e3, 1e3), THREE, max_length=26e3)
    a, b = vz.solve(problem), vz.solve(problem)
    assert np.array_equal(a.path, b.path) and a.cost == b.cost


FIELDS = ("radar_field_global", "minimax_trap", "two_radars_around", "two_radars_between", "two_radars_unequal")


@pytest.fixture(scope="module")
def field_table():
    rows = {}
    for name in FIELDS:
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        v = scenario.vehicles[0]
        problem = g.PlanningProblem(v.start, v.goal, scenario.threats, max_length=v.plan.max_length)
        rows[name] = {"voronoi": vz.solve(problem), "voronoi+refine": vz.solve(problem, refine=True),
                      "global": g.plan_global(problem)}
    return rows


@pytest.mark.accept  # plans the shipped fields with both planners, 6 s: make accept
def test_the_global_planner_never_loses_to_the_graph_on_the_shipped_fields(field_table):
    print("\nfield                 voronoi      voronoi+refine  global       (exact exposure, m^-3)")
    for name, row in field_table.items():
        print(f"{name:20s} {row['voronoi'].cost:.6e} {row['voronoi+refine'].cost:.6e}  {row['global'].cost:.6e}")
        for label in ("voronoi", "voronoi+refine"):
            p = row[label]
            assert p.cost == pytest.approx(g.path_exposure(p.path, p.threats), rel=1e-12)
            assert row["global"].cost <= p.cost * (1 + 1e-6), (name, label)
        assert row["voronoi+refine"].cost <= row["voronoi"].cost * (1 + 1e-12)
    # what the table shows (exact exposure, 4 digits): the field and the trap cost the graph 47x and 25x
    expected = {"radar_field_global": (7.771e-9, 1.401e-10), "minimax_trap": (4.554e-10, 1.807e-11),
                "two_radars_around": (4.797e-11, 1.478e-11), "two_radars_between": (4.797e-11, 4.797e-11),
                "two_radars_unequal": (9.594e-11, 8.563e-11)}
    for name, (graph, best) in expected.items():
        assert field_table[name]["voronoi"].cost == pytest.approx(graph, rel=2e-4)
        assert field_table[name]["global"].cost == pytest.approx(best, rel=2e-3)


@pytest.mark.accept  # shares the shipped fields' plans (6 s) with the test above: make accept
def test_between_two_equal_radars_the_graph_path_is_the_voronoi_edge_the_extremal_of_app_c(field_table):
    # two_radars_between: start and goal on the bisector; the graph path is the bisector itself, which is
    # the Euler-Lagrange extremal (Lemma C.2.1) and the global optimum there (Sec. 6.3)
    p = field_table["two_radars_between"]["voronoi"]
    t = p.threats
    mid = 0.5 * (t[0].position + t[1].position)
    normal = (t[1].position - t[0].position) / np.linalg.norm(t[1].position - t[0].position)
    assert np.max(np.abs((p.path - mid) @ normal)) < 1e-6
