"""Benchmark: the global planner (guidance.planners.global_planner) against scikit-fmm alone and direct multi-starts.

On the same problems, side by side (CPU time, cost):

* **fmm-281**: scikit-fmm alone on a 281 x 281 grid over the planner's region, the grid optimum's
  path (gradient descent of the travel times) costed exactly; no length constraint is enforced
  beyond the weight that meets it on the grid;
* **direct x20**: the best of 20 seeded multi-starts of the direct method (random smooth starting
  shapes refined by ``guidance.planners.direct.plan_along`` with its defaults, N doubled to 1e-6);
* **global**: ``plan_global`` with its defaults.

Targets: two radars in under 0.5 s; a 10-radar field with a budget in under 2 s and at least 10 times
faster than the 20 multi-starts it must match. The three run interleaved (fmm, global, direct x20,
then again) ``ROSEFLY_BENCH_ROUNDS`` times (3 by default; the multi-starts of the 10-radar field take
about two minutes of CPU a round); the times are the medians of the rounds and the speed-up the
median of the per-round ratios. The acceptance sweep over 50 seeded fields is a test:
``make accept`` (tests/test_global_acceptance.py).
"""

from __future__ import annotations

import math
import os
import statistics

import numpy as np

from benchmarks.timing import cpu_of

__all__ = ["main", "random_field", "multi_start", "fmm_alone"]

_TWO_RADAR_TARGET = 0.5   # s
_FIELD_TARGET = 2.0       # s
_SPEEDUP_TARGET = 10.0
_STARTS = 20


def random_field(seed: int, count: int | None = None):
    """Seeded radars between start (0, 0) and goal (1, 0) and a budget of 1.1-2 times the distance."""
    from rosefly import guidance

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 11)) if count is None else count
    threats = [guidance.Radar(float(x), float(y), power=float(p)) for x, y, p in
               zip(rng.uniform(0.1, 0.9, n), rng.uniform(-0.35, 0.35, n), rng.uniform(0.5, 2.0, n) * 1e-3)]
    return guidance.PlanningProblem((0.0, 0.0), (1.0, 0.0), threats, max_length=float(rng.uniform(1.1, 2.0)))


def multi_start(problem, starts: int = _STARTS, seed: int = 0):
    """The cheapest of ``starts`` direct solves from seeded random shapes (straight line plus sine modes)."""
    from rosefly import guidance
    from rosefly.guidance.planners.direct import plan_along

    rng = np.random.default_rng(seed)
    tau = np.linspace(0.0, 1.0, 41)
    half_width = 0.5 * math.sqrt(problem.max_length**2 - problem.distance**2)
    axis = (np.asarray(problem.goal) - problem.start) / problem.distance
    normal = np.array([-axis[1], axis[0]])
    best = None
    for _ in range(starts):
        offset = sum(rng.uniform(-1.0, 1.0) * half_width / k * np.sin(k * math.pi * tau) for k in (1, 2, 3))
        guide = np.asarray(problem.start) + np.outer(tau * problem.distance, axis) + np.outer(offset, normal)
        try:
            p = plan_along(problem, guide)
        except guidance.PlanningError:
            continue
        if best is None or p.cost < best.cost:
            best = p
    return best


def fmm_alone(problem, points: int = 281) -> tuple[float, float]:
    """scikit-fmm alone at ``points`` per side: the exact exposure and length of its grid optimum's path."""
    from rosefly import guidance
    from rosefly.guidance.planners import global_field as gf

    region = gf.region_of(problem)
    grid = gf.grid_of(problem, region, points)
    fields, _ = gf.budget_weight(grid, problem)
    i, j = fields.best_node()
    path = fields.path_through(grid, np.array([grid.u[i], grid.v[j]]))
    return guidance.path_exposure(path, problem.threats), guidance.path_length(path)


def main() -> None:
    """Print the side-by-side table and the ratios to the targets."""
    from rosefly import guidance
    from rosefly.guidance.planners.global_planner import plan_global

    rounds = int(os.environ.get("ROSEFLY_BENCH_ROUNDS", "3"))
    print(f"bench_global: guidance.planners.global_planner (CPU time, medians of {rounds} interleaved rounds)")
    two = guidance.PlanningProblem((-10e3, 0.0), (10e3, 0.0), [guidance.Radar(0.0, 4e3), guidance.Radar(0.0, -4e3)],
                                   max_length=30e3)
    field = random_field(10, count=10)
    for name, problem, target in (("two radars, budget 1.5 d", two, _TWO_RADAR_TARGET),
                                  ("10 radars, seeded field 10", field, _FIELD_TARGET)):
        times: dict[str, list[float]] = {"fmm": [], "global": [], "multi": []}
        ratios = []
        for _ in range(rounds):
            t_fmm, (c_fmm, l_fmm) = cpu_of(lambda: fmm_alone(problem))
            t_global, p = cpu_of(lambda: plan_global(problem))
            t_multi, m = cpu_of(lambda: multi_start(problem))
            for key, value in (("fmm", t_fmm), ("global", t_global), ("multi", t_multi)):
                times[key].append(value)
            ratios.append(t_multi / t_global)
        med = {key: statistics.median(values) for key, values in times.items()}
        speedup = statistics.median(ratios)
        print(f"  {name} (budget {problem.max_length:.6g}):")
        print(f"    fmm-281     cost {c_fmm:.9g}  length {l_fmm:.6g}  {med['fmm']:7.2f} s  "
              f"(cost {c_fmm / p.cost - 1:+.2e} relative to global)")
        print(f"    direct x20  cost {m.cost:.9g}  {med['multi']:7.2f} s")
        print(f"    global      cost {p.cost:.9g}  {med['global']:7.2f} s  classes {len(p.candidates)} "
              f"({sum(bool(c.details['extremal']) for c in p.candidates)} refined as extremals); "
              f"target < {target:g} s: {med['global'] / target:.2f} x target; speed-up over direct x20 "
              f"{speedup:.1f} (target >= {_SPEEDUP_TARGET:g}); over fmm-281 {med['fmm'] / med['global']:.2f}; "
              f"global - best multi-start {p.cost / m.cost - 1:+.2e} relative")


if __name__ == "__main__":
    main()
