"""Benchmark: cooperative classification, plan_cooperative for 2 to 8 vehicles (issue 30 target: 8 in under 2 s).

Random seeded cases (vehicles 1.5 to 5 km from the target, turn radii 250-400 m, airspeeds
40-70 m/s, calm air, the default grid of 360 common courses): CPU time of the whole call (search,
polish and the missions' paths), the median over five cases per size. The exhaustive search it
replaced took 0.21 s for 2 vehicles, 4.3 s for 3, more than 60 s for 4 and did not return for 7.

In wind (``WIND``, 10.8 m/s, a fifth of the slowest airspeed) the same cases, median of three: each
look time is then a root search over Dubins words in the moving frame (``wind_times``), vectorised
over the grid's courses for the tables but called with one course at a time by the golden-section
polish. In a profile of 2 vehicles the polish is 12 of 12.6 s (8 tied candidates polished); of 8
vehicles the 240 tables (8 vehicles x 30 offsets x 360 courses) are ~70 % and the one polish ~30 %.
The line states the calm target for comparison; wind has no target of its own yet.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from rosefly.guidance.geometry import Point, Pose, Wind
from rosefly.guidance.missions import classification as cl

__all__ = ["main"]

TARGET_S = 2.0  # s of CPU for 8 vehicles
CASES = 5
WIND = Wind(9.0, -6.0)  # m/s, as tests/test_cooperative_search.py
WIND_CASES = 3


def _case(seed: int, n: int):
    rng = np.random.default_rng(seed)
    ang, rad = rng.uniform(-np.pi, np.pi, n), rng.uniform(1500.0, 5000.0, n)
    starts = [Pose(400.0 + r * math.sin(a), -200.0 + r * math.cos(a), float(c))
              for a, r, c in zip(ang, rad, rng.uniform(-np.pi, np.pi, n))]
    goals = [Point(float(x), float(y)) for x, y in rng.uniform(-4000.0, 4000.0, (n, 2))]
    return starts, goals, list(rng.uniform(250.0, 400.0, n)), list(rng.uniform(40.0, 70.0, n))


def main() -> None:
    """Print the median CPU time per size against the target."""
    target, sensor = cl.Target(400.0, -200.0, 5.0, 10.0, 0.3), cl.Sensor(300.0, 150.0)
    print(f"plan_cooperative (CPU time, median of {CASES} seeded cases):")
    for n in range(2, 9):
        times = []
        for seed in range(CASES):
            starts, goals, radii, speeds = _case(seed, n)
            started = time.process_time()
            cl.plan_cooperative(starts, goals, target, sensor, radii, speeds)
            times.append(time.process_time() - started)
        med = statistics.median(times)
        line = f"  {n} vehicles  {med:7.3f} s  (max {max(times):.3f} s)"
        if n == 8:
            line += f"  target {TARGET_S:.0f} s  ratio {med / TARGET_S:.3f}"
        print(line)
    print(f"plan_cooperative in a {math.hypot(WIND.east, WIND.north):.1f} m/s wind (CPU time, median of {WIND_CASES}):")
    for n in (2, 4, 8):
        times = []
        for seed in range(WIND_CASES):
            starts, goals, radii, speeds = _case(seed, n)
            started = time.process_time()
            cl.plan_cooperative(starts, goals, target, sensor, radii, speeds, wind=WIND)
            times.append(time.process_time() - started)
        med = statistics.median(times)
        print(f"  {n} vehicles  {med:7.3f} s  (max {max(times):.3f} s)  calm target {TARGET_S:.0f} s  ratio "
              f"{med / TARGET_S:.3f}")


if __name__ == "__main__":
    main()
