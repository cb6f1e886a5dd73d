"""Benchmark: closed-form solve, heading-law calls and path_exposure throughput (issue 2 targets)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from rosefly import guidance as g

__all__ = ["main"]

SOLVE_TARGET = 20e-6  # s per closed-form solve
LAW_TARGET = 5e-6  # s per scalar feedback-law call


def _per_call(fn: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Best time per call over a few repeats, s."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def main() -> None:
    """Print the measurements against the targets."""
    solve = _per_call(lambda: g.single_threat(1.0, 2.0, 0.5), 20000)
    solve_passive = _per_call(lambda: g.single_threat(1.0, 2.0, 1.5, exponent=2), 20000)
    p = g.plan((10000.0, 0.0), (7071.068, 7071.068), [g.Radar(0.0, 0.0)])
    feedback, open_loop = g.FeedbackHeadingLaw(p), g.OpenLoopHeadingLaw(p)
    fb_call = _per_call(lambda: feedback(9000.0, 3000.0), 50000)
    ol_call = _per_call(lambda: open_loop(9000.0, 3000.0), 50000)
    xs = np.linspace(5000.0, 12000.0, 100000)
    ys = np.linspace(1000.0, 9000.0, 100000)
    fb_vec = _per_call(lambda: feedback.commands(xs, ys), 3) / len(xs)
    path = np.stack([np.linspace(-20000, 20000, 1_000_001), 3000 + np.sin(np.linspace(0, 9, 1_000_001))], axis=1)
    threats = [g.Radar(0.0, 0.0)]
    exposure = _per_call(lambda: g.path_exposure(path, threats), 1, repeats=3)
    plan_time = _per_call(lambda: g.plan((10000.0, 0.0), (7071.068, 7071.068), threats), 50)
    print("guidance (scalar calls, best of 5):")
    print(f"  closed-form solve (radar)     {solve * 1e6:8.2f} us   target {SOLVE_TARGET * 1e6:.0f} us  "
          f"ratio {solve / SOLVE_TARGET:.2f}")
    print(f"  closed-form solve (passive)   {solve_passive * 1e6:8.2f} us   target {SOLVE_TARGET * 1e6:.0f} us  "
          f"ratio {solve_passive / SOLVE_TARGET:.2f}")
    print(f"  feedback law call             {fb_call * 1e6:8.2f} us   target {LAW_TARGET * 1e6:.0f} us  "
          f"ratio {fb_call / LAW_TARGET:.2f}")
    print(f"  open-loop law call            {ol_call * 1e6:8.2f} us")
    print(f"  feedback law, vectorised      {fb_vec * 1e9:8.1f} ns per point (100k points)")
    print(f"  path_exposure                 {(len(path) - 1) / exposure / 1e6:8.2f} M segments/s")
    print(f"  plan() closed form, {len(p.path)} vertices {plan_time * 1e3:6.2f} ms")


if __name__ == "__main__":
    main()
