"""Benchmark: two radars to 1e-6 relative cost with the Euler-Lagrange extremal (guidance.planners.extremal).

For each problem, the extremal from a crude three- or four-point guess in the right homotopy class
and the direct method (its own multi-start) are timed in CPU time, interleaved, the median of three
pairs; the ratio direct/extremal is measured in this run. Accuracy is against a reference in the
same run: the extremal at ``tol = 1e-10`` sampled with 32768 segments (its chord error ~1e-9).
Target: the extremal under 0.5 s and within 1e-6 of the reference.
"""

from __future__ import annotations

import statistics
import time
import warnings
from collections.abc import Callable

import numpy as np

__all__ = ["main", "measure"]

_PAIRS = 3
_TARGET = 0.5        # s of CPU, one two-radar plan
_ACCURACY = 1e-6     # relative cost


def _cpu(function: Callable[[], object]) -> tuple[float, object]:
    start = time.process_time()
    value = function()
    return time.process_time() - start, value


def _problems() -> dict[str, tuple]:
    from rosefly import guidance as g

    two = (g.Radar(0.0, 0.0), g.Radar(1.0, 0.0))
    a, b = (-0.5, -0.5), (0.5, 0.5)
    around = np.array([a, (-0.7, 0.0), (-0.3, 0.6), b])
    fig611 = ((-0.5, 0.0), (0.5, 0.5))
    unequal = (g.Radar(0.0, 0.0, power=3.0), g.Radar(1.2, 0.3))
    scale = 10e3   # the same problems in metres
    km_two = tuple(g.Radar(t.east * scale, t.north * scale) for t in two)
    return {  # name: (start, goal, threats, guess, constraints)
        "Fig. 6.7 problem, max_length 2": (a, b, two, around, {"max_length": 2.0}),
        "Fig. 6.11 around, length 3": (*fig611, two, np.array([fig611[0], (-0.45, 0.4), fig611[1]]), {"length": 3.0}),
        "Fig. 6.11 between, length 3": (*fig611, two, np.array([fig611[0], (-0.3, -0.4), (0.3, -0.4), (0.5, 0.0),
                                                                   fig611[1]]), {"length": 3.0}),
        "unequal powers 3:1, max_length 2.1": ((-0.6, -0.4), (0.9, 0.9), unequal,
                                               np.array([(-0.6, -0.4), (-0.7, 0.5), (0.9, 0.9)]), {"max_length": 2.1}),
        "Fig. 6.7 in metres (10 km), max_length 20 km": (tuple(np.multiply(a, scale)), tuple(np.multiply(b, scale)),
                                                         km_two, around * scale, {"max_length": 2.0 * scale}),
    }


def measure() -> list[dict[str, float | str]]:
    """Per problem: extremal and direct CPU times (median of pairs, s), their costs' errors, the ratio."""
    from rosefly import guidance as g
    from rosefly.guidance.planners.extremal import plan_extremal

    rows = []
    for name, (start, goal, threats, guess, constraints) in _problems().items():
        reference = plan_extremal(start, goal, threats, guess=guess, tol=1e-10, samples=32768, **constraints).cost
        ext_times, dir_times = [], []
        ext = direct = None
        for _ in range(_PAIRS):   # interleaved pairs
            t, ext = _cpu(lambda: plan_extremal(start, goal, threats, guess=guess, **constraints))
            ext_times.append(t)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", g.PlanningWarning)
                t, direct = _cpu(lambda: g.plan_direct(start, goal, threats, **constraints))
            dir_times.append(t)
        te, td = statistics.median(ext_times), statistics.median(dir_times)
        rows.append({"problem": name, "extremal_s": te, "direct_s": td, "ratio": td / te,
                     "extremal_error": ext.cost / reference - 1.0, "direct_error": direct.cost / reference - 1.0})
    return rows


def main() -> None:
    """Print the measurements and the verdicts."""
    print(f"bench_two_radar: extremal vs direct method, CPU time, median of {_PAIRS} interleaved pairs")
    for r in measure():
        ok = r["extremal_s"] <= _TARGET and abs(r["extremal_error"]) <= _ACCURACY
        print(f"  {r['problem']:<46s} extremal {r['extremal_s'] * 1e3:7.1f} ms (err {r['extremal_error']:+.1e})  "
              f"direct {r['direct_s'] * 1e3:8.1f} ms (err {r['direct_error']:+.1e})  direct/extremal "
              f"{r['ratio']:6.1f}  target {_TARGET * 1e3:.0f} ms, {_ACCURACY:.0e}: {'ok' if ok else 'OVER'}")


if __name__ == "__main__":
    main()
