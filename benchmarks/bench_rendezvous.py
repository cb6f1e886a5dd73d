"""Benchmark: an isochronous rendezvous of 8 vehicles around one radar (guidance.missions.rendezvous).

Timed in CPU time (other tenants of a shared machine inflate wall time), median of 3 runs: the whole
:func:`rosefly.guidance.missions.rendezvous.rendezvous` for N = 8 vehicles with 50-point cost curves (the curves,
the composite optimum, the exact refinement, the 8 plans at T* and the baseline; target < 1 s), and
for reference in the same run one 50-point cost-length curve alone. The composite's and the
baseline's total exposure are printed side by side. The one-threat curves come from
:class:`rosefly.guidance.planners.constrained.LengthFamily` (the fold found once per vehicle, every length
warm-started from its neighbour, no path computed): 1.07-1.19 s before it, about 0.5-0.65 s with it.

Then, once (it takes seconds), the three-vehicle two-radar rendezvous of
``scenarios/rendezvous_three_two_radars.toml``: the global planner once per vehicle and exact-length
extremals continued along the length (:mod:`rosefly.guidance.missions.class_curves`).
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from benchmarks.timing import cpu_of

__all__ = ["main", "measure"]

_TARGET = 1.0  # s CPU: N = 8 vehicles with 50-point cost curves
_RUNS = 3
_VEHICLES = 8
_POINTS = 50


def _problems():
    """8 vehicles 9.5-11 km from a radar, 42-45 deg either side of a common goal 10 km out."""
    from rosefly import guidance

    radar = guidance.Radar(0.0, 0.0)
    goal = (10e3, 0.0)
    problems = []
    for side in (1.0, -1.0):
        for r, deg in ((9.5e3, 42.0), (10e3, 43.0), (10.5e3, 44.0), (11e3, 45.0)):
            a = math.radians(side * deg)
            problems.append(guidance.PlanningProblem((r * math.cos(a), r * math.sin(a)), goal, radar))
    return problems, radar


def measure() -> dict[str, float]:
    """Median CPU times (s) and the exposures of the composite optimum and of the baseline."""
    from rosefly.guidance.planners.constrained import cost_length_curve
    from rosefly.guidance.missions.rendezvous import rendezvous

    problems, radar = _problems()
    speeds = [52.0] * _VEHICLES
    plans, references = [], []
    for _ in range(_RUNS):  # interleaved: the reference and the measured call alternate
        p = problems[0]
        lengths = np.linspace(1.01, 1.3, _POINTS) * p.distance
        references.append(cpu_of(lambda: cost_length_curve(p.start, p.goal, radar, lengths))[0])
        plans.append(cpu_of(lambda: rendezvous(problems, speeds=speeds, curve_points=_POINTS)))
    plan = plans[-1][1]
    return {"rendezvous": statistics.median(t for t, _ in plans), "reference": statistics.median(references),
            "arrival_time": plan.arrival_time, "composite": plan.total_cost,
            "baseline": plan.baseline.total_cost if plan.baseline else math.nan,
            "baseline_time": plan.baseline.arrival_time if plan.baseline else math.nan}


def measure_two_radars() -> dict[str, float]:
    """CPU time (s, one run) of the three-vehicle two-radar rendezvous, and its exposures."""
    from rosefly import guidance
    from rosefly.guidance.missions.rendezvous import rendezvous

    radars = (guidance.Radar(0.0, 0.0), guidance.Radar(20e3, 0.0))
    goal = (7071.068, 7071.068)
    problems = [guidance.PlanningProblem(s, goal, radars, max_length=15e3)
                for s in ((10e3, 0.0), (14772.116, 2604.723), (-2e3, 14e3))]
    seconds, plan = cpu_of(lambda: rendezvous(problems, speeds=52.0))
    return {"rendezvous": seconds, "arrival_time": plan.arrival_time, "composite": plan.total_cost,
            "baseline": plan.baseline.total_cost, "global_solves": sum(c.classes.global_solves
                                                                      for c in plan.vehicles)}


def main() -> None:
    """Print the measured times, their ratio to the target and the exposures side by side."""
    print(f"bench_rendezvous: guidance.missions.rendezvous, N = {_VEHICLES}, {_POINTS}-point curves (CPU, median of {_RUNS})")
    m = measure()
    print(f"  rendezvous (curves, T*, plans, baseline) {m['rendezvous'] * 1e3:8.1f} ms   "
          f"ratio to the {_TARGET:g} s target {m['rendezvous'] / _TARGET:.3f}")
    print(f"  reference: one {_POINTS}-point cost curve     {m['reference'] * 1e3:8.1f} ms   "
          f"rendezvous / reference {m['rendezvous'] / m['reference']:.1f}")
    print(f"  composite: T* = {m['arrival_time']:.2f} s, total exposure {m['composite']:.6g}")
    print(f"  baseline:  T  = {m['baseline_time']:.2f} s, total exposure {m['baseline']:.6g}   "
          f"(composite saves {(m['baseline'] - m['composite']) / m['baseline']:.3%})")
    t = measure_two_radars()
    print(f"  three vehicles, two radars (one run): {t['rendezvous']:.2f} s CPU, "
          f"{t['global_solves']:.0f} global solves")
    print(f"  composite: T* = {t['arrival_time']:.2f} s, total exposure {t['composite']:.6g}; baseline total "
          f"{t['baseline']:.6g} (composite saves {(t['baseline'] - t['composite']) / t['baseline']:.3%})")


if __name__ == "__main__":
    main()
