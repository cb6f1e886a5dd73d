"""Benchmark: the off-edge go-between / go-around map (guidance.analysis.decision_map, Sec. 8.3).

The map continues each class's extremal over the goal grid from solved neighbours (two sweeps);
the reference variant solves every goal cold, from the class's template path
(:func:`~rosefly.guidance.analysis.decision_map.best_in_class`, which continues in length from the
template when a direct solve fails). Both are timed in CPU time on the same goals, interleaved, the
median of two pairs; the ratio cold/continued is measured in this run. Accuracy: the largest relative
difference between the two variants' costs where both found the class (a different branch shows as
a large one), and how many (goal, class) pairs each left unresolved.
The pairs use a 9 x 5 grid (the cold variant is slow); the figure's 15 x 8 map (finer steps between
neighbours, fewer solves per goal) is timed once. Target: the figure's map in under 10 s of CPU.
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from benchmarks.timing import cpu_of

__all__ = ["main", "measure"]

_PAIRS = 2
_TARGET = 10.0   # s of CPU: the figure's 15 x 8 map


def _cold(start, threats, budget, east, north) -> tuple[np.ndarray, int]:
    """Every goal and class from its template: costs (3, ny, nx) and the unresolved count."""
    from rosefly import guidance as g
    from rosefly.guidance.analysis.decision_map import shortest_length

    costs = np.full((3, len(north), len(east)), np.inf)
    unresolved = 0
    for i, y in enumerate(north):
        for j, x in enumerate(east):
            for which in range(3):
                if budget <= shortest_length(start, (x, y), threats, which):
                    continue
                try:
                    costs[which, i, j] = g.best_in_class(start, (x, y), threats, budget, which).cost
                except g.PlanningError:
                    costs[which, i, j] = math.nan
                    unresolved += 1
    return costs, unresolved


def measure() -> dict[str, float]:
    """CPU times of the continued and cold maps (median of pairs, s), their agreement and failures."""
    from rosefly import guidance as g

    threats = (g.Radar(0.0, 0.0), g.Radar(1.0, 0.0))
    start = (0.5, -0.5 * math.tan(g.critical_angle(1.0) / 2.0))
    east, north, budget = np.linspace(-0.75, 1.75, 9), np.linspace(0.1, 1.0, 5), 4.0
    warm_times, cold_times = [], []
    for _ in range(_PAIRS):   # interleaved pairs
        t, warm = cpu_of(lambda: g.decision_map(start, threats, budget, east, north))
        warm_times.append(t)
        t, (cold, cold_unresolved) = cpu_of(lambda: _cold(start, threats, budget, east, north))
        cold_times.append(t)
    both = np.isfinite(warm.costs) & np.isfinite(cold)
    tw, tc = statistics.median(warm_times), statistics.median(cold_times)
    goals = east.size * north.size
    figure_s, figure = cpu_of(lambda: g.decision_map(start, threats, budget, np.linspace(-0.75, 1.75, 15),
                                                   np.linspace(0.1, 1.0, 8)))
    return {"goals": goals, "figure_s": figure_s, "figure_unresolved": figure.unresolved, "continued_s": tw, "cold_s": tc, "ratio": tc / tw,
            "per_goal_s": tw / goals, "largest_difference": float(np.max(np.abs(warm.costs[both] / cold[both] - 1.0))),
            "cold_cheaper": int(np.sum(cold[both] < warm.costs[both] * (1 - 1e-5))),
            "continued_unresolved": warm.unresolved, "cold_unresolved": cold_unresolved}


def main() -> None:
    """Print the measurements and the verdict."""
    print(f"bench_decision_map: continued vs cold extremals over a goal grid, CPU time, median of {_PAIRS} "
          "interleaved pairs")
    r = measure()
    ok = r["figure_s"] <= _TARGET and r["figure_unresolved"] == 0 and r["continued_unresolved"] == 0
    print(f"  {r['goals']} goals x 3 classes: continued {r['continued_s']:.2f} s ({r['per_goal_s'] * 1e3:.0f} ms per goal, "
          f"{r['continued_unresolved']} unresolved), cold {r['cold_s']:.2f} s ({r['cold_unresolved']} unresolved), "
          f"cold/continued {r['ratio']:.1f}; largest cost difference {r['largest_difference']:.1e}, cold cheaper "
          f"at {r['cold_cheaper']}")
    print(f"  the figure's 15 x 8 map: {r['figure_s']:.2f} s, {r['figure_unresolved']} unresolved; target "
          f"{_TARGET:.0f} s: {'ok' if ok else 'OVER'}")


if __name__ == "__main__":
    main()
