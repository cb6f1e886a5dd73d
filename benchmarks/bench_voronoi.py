"""Benchmark: the comparison Sec. 8.3 asks for, the Voronoi-graph baseline against minimax and the global planner.

On seeded fields of 3, 5, 10 and 20 radars (``guidance.analysis.planner_comparison.seeded_field``, seeds
0-2, a fuel limit of 1.5 times the 20 km start-goal distance), every method's plan is scored by the same
exact evaluator and timed (CPU s): ``voronoi`` (Fig. 6.5), ``voronoi+refine`` (the graph path refined in
its class), ``minimax`` (Sec. 6.4) and ``global``. The check: the global planner never loses to the
graph (a row where it does is a bug); printed as ``global/voronoi`` (the cost ratio, < 1 where the global
planner wins).
"""

from __future__ import annotations

import math

__all__ = ["main", "SEEDS", "COUNTS", "BUDGET_RATIO"]

SEEDS = (0, 1, 2)
COUNTS = (3, 5, 10, 20)
BUDGET_RATIO = 1.5


def main() -> None:
    from rosefly.guidance.analysis.planner_comparison import COMPARED, compare_planners, seeded_field

    print("Voronoi-graph baseline vs minimax and global (exact exposure m^-3, CPU s); "
          f"fuel limit {BUDGET_RATIO} x 20 km")
    print(f"{'radars':>6} {'seed':>4} " + " ".join(f"{m:>22}" for m in COMPARED) + "  global/voronoi")
    losses = 0
    for count in COUNTS:
        for seed in SEEDS:
            rows = {r.method: r for r in compare_planners(seeded_field(seed, count, budget_ratio=BUDGET_RATIO))}
            cells = " ".join(f"{r.cost:>12.4e} ({r.cpu_seconds:5.2f} s)" for r in rows.values())
            ratio = rows["global"].cost / rows["voronoi"].cost
            graph_best = min(rows[m].cost for m in ("voronoi", "voronoi+refine") if math.isfinite(rows[m].cost)) \
                if any(math.isfinite(rows[m].cost) for m in ("voronoi", "voronoi+refine")) else math.inf
            losses += int(rows["global"].cost > graph_best * (1 + 1e-6))
            print(f"{count:>6} {seed:>4} {cells}  {ratio:.3f}", flush=True)
    print(f"rows where the global planner loses to the graph: {losses} (target 0)")
