"""Benchmark: the direct planner (guidance.planners.direct).

Timed (best of three): a direct solve of the single-radar problem to the default relative
tolerance 1e-6 (target < 2 s), with its error against the closed form; the same with an exact
length and with Hebert's theta_f = 130 deg range limit (Sec. 5.2.2); two radars with a fuel
limit (multi-start, both sides); and Hebert's piecewise-linear method with 64 segments.
"""

from __future__ import annotations

import math
from benchmarks.timing import best_of

__all__ = ["main", "measure"]

_REPEATS = 3
_TARGET = 2.0  # s, a direct solve to 1e-6


def _goal(theta_f_deg: float) -> tuple[float, float]:
    t = math.radians(theta_f_deg)
    return (10e3 * math.cos(t), 10e3 * math.sin(t))


def measure() -> dict[str, tuple[float, str]]:
    """Best-of-three times, s, with a note on each result."""
    from rosefly import guidance
    from rosefly.guidance.planners.direct import plan_direct, solve_direct

    radar = guidance.Radar(0.0, 0.0)
    start = (10e3, 0.0)
    exact = guidance.single_threat(10e3, 10e3, math.pi / 4)
    out: dict[str, tuple[float, str]] = {}

    seconds, p = best_of(lambda: plan_direct(start, _goal(45.0), [radar]))
    out["radar 45 deg, free, tol 1e-6"] = (seconds, f"N={p.solution.segments} rel. error {p.cost / exact.cost - 1:.1e}")
    seconds, p = best_of(lambda: plan_direct(start, _goal(45.0), [radar], length=1.3 * exact.length))
    out["radar 45 deg, length 1.3 l*"] = (seconds, f"N={p.solution.segments} lambda {p.diagnostics['lambda']:.3g}")
    seconds, p = best_of(lambda: plan_direct(start, _goal(130.0), [radar], max_range=40e3))
    out["radar 130 deg, max range 4 r0 (Sec. 5.2.2)"] = (
        seconds, f"N={p.solution.segments} cost*r0^3 {p.cost * 1e12:.6f} converged {p.converged}")
    two = [guidance.Radar(0.0, 6e3), guidance.Radar(5e3, -9e3, power=2.0)]
    seconds, p = best_of(lambda: plan_direct((-30e3, 0.0), (30e3, 0.0), two, max_length=84e3))
    out["two radars, fuel limit 1.4 d (multi-start)"] = (
        seconds, f"N={p.solution.segments} converged {p.converged}")
    seconds, s = best_of(lambda: solve_direct(start, _goal(45.0), radar, 64))
    out["Hebert polyline, 64 segments"] = (seconds, f"rel. error {s.cost / exact.cost - 1:.1e}")
    return out


def main() -> None:
    """Print the measured times and their ratio to the 2 s target."""
    print("bench_direct: guidance.planners.direct (best of 3)")
    for name, (seconds, note) in measure().items():
        verdict = "ok" if seconds <= _TARGET else "OVER"
        print(f"  {name:<46s} {seconds * 1e3:9.1f} ms  target {_TARGET * 1e3:6.0f} ms  "
              f"ratio {seconds / _TARGET:5.2f}  {verdict}  ({note})")


if __name__ == "__main__":
    main()
