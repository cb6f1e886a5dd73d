"""Benchmark: the path-length-constrained single-threat planner (guidance.planners.constrained).

Timed (best of three): one constrained plan for a few typical problems (target < 50 ms each),
the Sec. 5.2.2 case beyond 60 deg, and a 50-point cost-length curve including its bounds
(target < 1 s).
"""

from __future__ import annotations

import math

import numpy as np
from benchmarks.timing import best_time

__all__ = ["main", "measure"]

_REPEATS = 3
_SOLVE_TARGET = 0.050  # s, one constrained plan
_CURVE_TARGET = 1.0    # s, a 50-point cost-length curve
_CURVE_POINTS = 50


def _problem(r0: float, rf: float, theta_f_deg: float) -> tuple[tuple[float, float], tuple[float, float]]:
    theta_f = math.radians(theta_f_deg)
    return (r0, 0.0), (rf * math.cos(theta_f), rf * math.sin(theta_f))


def measure() -> dict[str, float]:
    """Best-of-three times, s, of the constrained solves and the cost-length curve."""
    from rosefly import guidance
    from rosefly.guidance.planners.constrained import cost_length_curve, length_bounds, plan_constrained

    radar, passive = guidance.Radar(0.0, 0.0), guidance.PassiveSensor(0.0, 0.0)
    solves = {  # name: (start, goal, threat, length)
        "radar 45 deg, fuel limit (lambda > 0)": (*_problem(10e3, 10e3, 45.0), radar, 10e3),
        "radar 45 deg, loiter (lambda < 0)": (*_problem(10e3, 10e3, 45.0), radar, 16e3),
        "radar 35 deg, rf/r0 = 1.5": (*_problem(10e3, 15e3, 35.0), radar, 11e3),
        "passive 120 deg": (*_problem(10e3, 15e3, 120.0), passive, 30e3),
        "radar 130 deg, Sec. 5.2.2 (L = 12.67 r0)": (*_problem(10e3, 10e3, 130.0), radar, 126678.41),
    }
    times = {}
    for name, (start, goal, threat, length) in solves.items():
        times[f"solve: {name}"] = best_time(lambda: plan_constrained(start, goal, threat, length=length))
    start, goal = _problem(10e3, 10e3, 45.0)

    def curve() -> None:
        low, high = length_bounds(start, goal, radar)
        cost_length_curve(start, goal, radar, np.linspace(low * 1.001, high * 0.999, _CURVE_POINTS))

    times[f"curve: {_CURVE_POINTS} lengths, radar 45 deg, with bounds"] = best_time(curve)
    start, goal = _problem(10e3, 10e3, 100.0)
    times[f"curve: {_CURVE_POINTS} lengths, radar 100 deg, d..5 d"] = best_time(
        lambda: cost_length_curve(start, goal, radar,
                                  np.linspace(1.01, 5.0, _CURVE_POINTS) * math.dist(start, goal)))
    return times


def main() -> None:
    """Print the measured times and their ratio to the targets."""
    print("bench_constrained: guidance.planners.constrained (best of 3)")
    for name, seconds in measure().items():
        target = _CURVE_TARGET if name.startswith("curve") else _SOLVE_TARGET
        verdict = "ok" if seconds <= target else "OVER"
        print(f"  {name:<58s} {seconds * 1e3:9.1f} ms  target {target * 1e3:6.0f} ms  "
              f"ratio {seconds / target:5.2f}  {verdict}")


if __name__ == "__main__":
    main()
