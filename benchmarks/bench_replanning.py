"""Benchmark: the global planner's re-plan in flight, warm-started from the last plan against a cold plan.

The re-plans (:func:`replan_cases`): bench_global's seeded 10-radar field 10 (start (0, 0), goal (1, 0),
a fuel limit), each radar in turn a pop-up. The take-off plan knows the other nine; the radar switches on
when the aircraft, flying that plan, first comes within :data:`POP_UP_RANGE` of it, and the re-plan is
the global plan from there to the goal against all ten, within the fuel left. A radar the take-off plan
never comes that close to makes no re-plan (4 of the 10).

Each re-plan is solved cold (``plan_global(problem)``) and warm (``plan_global(problem, warm=take-off
plan)``: the budget's bisection from the last weight, a class refined from the last plan's path where
that is the better start), interleaved cold, warm, cold, warm ... ``ROSEFLY_BENCH_ROUNDS`` times (3 by
default); the times are CPU time, the per-re-plan time the median of its rounds and the speed-up the
median of the per-round ratios cold / warm. The warm plan's cost is compared with the cold plan's (the
exact segment exposure; tests/test_replanning_warm.py asserts it is not worse). Target: the median warm
re-plan under 0.2 s.
"""

from __future__ import annotations

import os
import statistics

import numpy as np

from benchmarks.timing import cpu_of

__all__ = ["main", "replan_cases", "POP_UP_RANGE", "TARGET"]

POP_UP_RANGE = 0.25
"""A pop-up switches on at this distance from the aircraft (start-goal distances)."""

TARGET = 0.2
"""s of CPU: the median warm re-plan of the 10-radar field."""


def replan_cases(seed: int = 10, count: int = 10, pop_ups=None):
    """``[(pop-up index, take-off plan, re-plan problem), ...]`` of bench_global's field ``seed``; see the module notes.

    ``pop_ups``: only these radars' re-plans (default every radar's).
    """
    from rosefly import guidance
    from rosefly.guidance.planners.global_planner import plan_global

    from .bench_global import random_field

    field = random_field(seed, count=count)
    cases = []
    for j, radar in enumerate(field.threats):
        if pop_ups is not None and j not in pop_ups:
            continue
        known = [t for i, t in enumerate(field.threats) if i != j]
        takeoff = plan_global(guidance.PlanningProblem(field.start, field.goal, known, max_length=field.max_length))
        path, s = np.asarray(takeoff.path), np.asarray(takeoff.arc_length)
        near = np.hypot(*(path - radar.position).T) <= POP_UP_RANGE * field.distance
        if not np.any(near):
            continue
        k = int(np.argmax(near))
        problem = guidance.PlanningProblem(tuple(path[k]), field.goal, field.threats,
                                           max_length=field.max_length - float(s[k]))
        cases.append((j, takeoff, problem))
    return cases


def main() -> None:
    """Print each re-plan's cold and warm times and costs, and the median warm time against the target."""
    from rosefly.guidance.planners.global_planner import plan_global

    rounds = int(os.environ.get("ROSEFLY_BENCH_ROUNDS", "3"))
    print(f"bench_replanning: the global planner's re-plan, warm vs cold (CPU time, medians of {rounds} "
          "interleaved pairs)")
    warm_times, speedups = [], []
    for j, takeoff, problem in replan_cases():
        cold_t, warm_t, ratios = [], [], []
        for _ in range(rounds):
            tc, cold = cpu_of(lambda: plan_global(problem))
            tw, warm = cpu_of(lambda: plan_global(problem, warm=takeoff))
            cold_t.append(tc)
            warm_t.append(tw)
            ratios.append(tc / tw)
        mc, mw, r = statistics.median(cold_t), statistics.median(warm_t), statistics.median(ratios)
        warm_times.append(mw)
        speedups.append(r)
        print(f"  radar {j} pops up {problem.distance:.3f} from the goal: cold {mc:6.3f} s  warm {mw:6.3f} s  "
              f"speed-up {r:4.2f}  eikonal solves {cold.details['eikonal_solves']} -> "
              f"{warm.details['eikonal_solves']}  cost cold {cold.cost:.9g} warm {warm.cost:.9g} "
              f"({warm.cost / cold.cost - 1:+.1e} relative)")
    median = statistics.median(warm_times)
    print(f"  median warm re-plan {median:.3f} s (target < {TARGET:g} s: {median / TARGET:.2f} x target), "
          f"slowest {max(warm_times):.3f} s; median speed-up over cold {statistics.median(speedups):.2f}")


if __name__ == "__main__":
    main()
