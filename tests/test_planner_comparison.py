"""The comparison of Sec. 8.3 (issue 25 item 2): on seeded random fields the global planner never loses to the
Voronoi graph, refined or not, nor to minimax; every cost is the exact exposure of the plan's path.

The full table (3-20 radars, seeds 0-2) is ``make bench`` (benchmarks/bench_voronoi.py) and is quoted in
README.md; here a few small fields keep the test short.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rosefly import guidance as g
from rosefly.guidance.analysis.planner_comparison import COMPARED, compare_planners, seeded_field

# An acceptance test (make accept), not part of make test: make test stays under 4 minutes on 2 cores.
pytestmark = pytest.mark.accept


@pytest.mark.parametrize("seed, count, methods", [(0, 3, COMPARED), (2, 5, ("voronoi", "voronoi+refine", "global")),
                                                  (0, 10, ("voronoi", "global"))])
def test_the_global_planner_never_loses_to_the_graph_or_minimax(seed, count, methods):
    rows = {r.method: r for r in compare_planners(seeded_field(seed, count, budget_ratio=1.5), methods)}
    assert list(rows) == list(methods)
    best = rows["global"].cost
    assert math.isfinite(best) and rows["global"].error == ""
    for method, row in rows.items():
        assert row.cpu_seconds >= 0.0
        if method != "global":
            assert math.isfinite(row.cost), row.error
            assert best <= row.cost * (1 + 1e-6), method
    if "voronoi+refine" in rows:
        assert rows["voronoi+refine"].cost <= rows["voronoi"].cost * (1 + 1e-12)


def test_a_field_is_seeded_and_a_refusal_is_a_row_not_an_exception():
    a, b = seeded_field(4, 6), seeded_field(4, 6)
    assert a == b and len(a.threats) == 6 and a.max_length == pytest.approx(26e3)
    assert all(2e3 - 1e-9 <= t.east <= 18e3 + 1e-9 and abs(t.north) <= 6e3 for t in a.threats)
    # seed 1 with 5 radars: no graph path within 1.3 x the distance
    (row,) = compare_planners(seeded_field(1, 5), ("voronoi",))
    assert math.isnan(row.cost) and "no path on the Voronoi graph" in row.error
    with pytest.raises(ValueError):
        seeded_field(0, 0)


def test_a_compared_cost_is_the_exposure_of_the_path_by_quadrature():
    problem = seeded_field(0, 3, budget_ratio=1.5)
    p = g.plan(problem, method="voronoi")
    (row,) = compare_planners(problem, ("voronoi",))
    total = 0.0
    for a, b in zip(p.path[:-1], p.path[1:]):
        for t in problem.threats:
            f = lambda s: float(np.hypot(*(b - a))) / float(np.sum((a + s * (b - a) - t.position) ** 2)) ** 2  # noqa: E731
            total += quad(f, 0.0, 1.0, epsabs=0.0, epsrel=1e-12, limit=400)[0]
    assert row.cost == pytest.approx(total, rel=1e-8)
    assert row.length == pytest.approx(p.length, rel=1e-15)
