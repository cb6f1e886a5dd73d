"""Benchmark: minimum-time paths with a turn radius (issue 12 targets).

Dubins to a pose, vectorised over 1e5 queries (< 1 us per query) and scalar (< 10 us); the
wind-aware time (< 50 us per query, vectorised over 2e4 queries). CPU time, the median of five
rounds in which the variants run interleaved; a reference (NumPy ``sin`` of 1e5 numbers, about 20
flops each in libm) is timed in the same rounds so that the numbers of two runs can be compared as
ratios to it.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from benchmarks.timing import cpu_time
from rosefly.guidance.geometry import Pose
from rosefly.guidance.kinematics import min_time as mt

__all__ = ["main"]

VECTOR_TARGET = 1e-6  # s per query, 1e5 queries at once
SCALAR_TARGET = 10e-6  # s per query
WIND_TARGET = 50e-6  # s per query

N_VECTOR, N_SCALAR, N_WIND = 100_000, 5_000, 20_000


def main() -> None:
    """Print the measurements against the targets."""
    rng = np.random.default_rng(0)
    s = rng.uniform(-5000, 5000, (N_VECTOR, 2))
    g = rng.uniform(-5000, 5000, (N_VECTOR, 2))
    c0, c1 = rng.uniform(-np.pi, np.pi, N_VECTOR), rng.uniform(-np.pi, np.pi, N_VECTOR)
    scalar_queries = [(Pose(float(s[i, 0]), float(s[i, 1]), float(c0[i])), Pose(float(g[i, 0]), float(g[i, 1]), float(c1[i])))
                      for i in range(N_SCALAR)]
    ref_x = rng.uniform(0, 1, 100_000)

    def vector():
        lengths, _ = mt.dubins_lengths(s, c0, g, c1, 300.0, segments=False)
        return mt.shortest_word(lengths)

    def scalar():
        for q in scalar_queries:
            mt.dubins_length_scalar(q[0], q[1], 300.0)

    def wind():
        return mt.wind_times(s[:N_WIND], c0[:N_WIND], g[:N_WIND], c1[:N_WIND], 300.0, 50.0, (7.0, -7.0))

    rounds: dict[str, list[float]] = {"reference": [], "vector": [], "scalar": [], "wind": []}
    for _ in range(5):
        rounds["reference"].append(cpu_time(lambda: np.sin(ref_x)))
        rounds["vector"].append(cpu_time(vector) / N_VECTOR)
        rounds["scalar"].append(cpu_time(scalar) / N_SCALAR)
        rounds["wind"].append(cpu_time(wind) / N_WIND)
    med = {k: statistics.median(v) for k, v in rounds.items()}
    ref = med["reference"]
    print("min_time (CPU time, median of 5 interleaved rounds):")
    print(f"  reference: np.sin of 1e5      {ref * 1e3:8.3f} ms")
    for key, label, target in (("vector", "Dubins to a pose, vectorised", VECTOR_TARGET),
                               ("scalar", "Dubins to a pose, scalar", SCALAR_TARGET),
                               ("wind", "wind-aware time, vectorised", WIND_TARGET)):
        t = med[key]
        print(f"  {label:30s}{t * 1e6:8.3f} us/query  target {target * 1e6:.0f} us  ratio {t / target:.3f}  "
              f"(x reference/1e5: {t / (ref / 1e5):.1f})")
    _ompl(rng)


def _ompl(rng: np.random.Generator) -> None:
    """The same kind of queries through OMPL's Dubins and trochoid spaces, when ompl is installed (optional)."""
    try:
        from ompl import base as ob
    except ImportError:
        print("  OMPL: not installed (pip install 'rosefly[ompl]' to compare)")
        return
    n_calm, n_wind, w, wd = 5000, 100, 0.2, 0.7
    s, g = rng.uniform(-5, 5, (n_calm, 2)), rng.uniform(-5, 5, (n_calm, 2))
    th0, th1 = rng.uniform(-3, 3, n_calm), rng.uniform(-3, 3, n_calm)

    def run(space, n):
        a, b = space.allocState(), space.allocState()
        out = np.empty(n)
        for i in range(n):
            a.setX(s[i, 0]), a.setY(s[i, 1]), a.setYaw(th0[i])
            b.setX(g[i, 0]), b.setY(g[i, 1]), b.setYaw(th1[i])
            out[i] = space.distance(a, b)
        return out
    start = time.process_time()
    calm = run(ob.DubinsStateSpace(1.0, False), n_calm)
    t_calm = (time.process_time() - start) / n_calm
    start = time.process_time()
    troch = run(ob.TrochoidStateSpace(1.0, w, wd), n_wind)
    t_wind = (time.process_time() - start) / n_wind
    ours_calm = mt.shortest_word(mt.dubins_lengths(s, np.pi / 2 - th0, g, np.pi / 2 - th1, 1.0, segments=False)[0])[0]
    wind = (w * np.cos(wd), w * np.sin(wd))

    def course(th):
        return np.pi / 2 - np.arctan2(np.sin(th) + wind[1], np.cos(th) + wind[0])
    ours_wind, _ = mt.wind_times(s[:n_wind], course(th0[:n_wind]), g[:n_wind], course(th1[:n_wind]), 1.0, 1.0, wind)
    rel = (troch - ours_wind) / ours_wind
    print(f"  OMPL Dubins (Python loop)     {t_calm * 1e6:8.3f} us/query  length max rel. difference "
          f"{np.max(np.abs(calm - ours_calm) / ours_calm):.1e}")
    print(f"  OMPL trochoid (Python loop)   {t_wind * 1e6:8.1f} us/query  longer than ours on {np.mean(rel > 1e-9):.1%} "
          f"of queries (by up to {np.max(rel):.2%}), never shorter ({np.min(rel):.1e})")
