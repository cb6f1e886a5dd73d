"""Issue 30 item 3: plan_cooperative's branch and bound against the exhaustive search it replaced.

The reference is tests/cooperative_exhaustive.py (the shipped search: every offset sequence, every
assignment). Random seeded cases of 1 to 3 vehicles: for n <= 2 the best candidate is the same bit
for bit; for 3 the last look's time agrees to 1e-12 relative (the polish of equal candidates
differs in the last bits). Four vehicles (a minute of exhaustive search) were compared by hand
(report of issue 30).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cooperative_exhaustive import exhaustive_ranked
from rosefly.guidance.geometry import Point, Pose
from rosefly.guidance.missions import classification as cl

TARGET = cl.Target(400.0, -200.0, 5.0, 10.0, 0.3)
SENSOR = cl.Sensor(300.0, 150.0)


def _case(seed: int, n: int):
    rng = np.random.default_rng(seed)
    ang, rad = rng.uniform(-np.pi, np.pi, n), rng.uniform(1500.0, 5000.0, n)
    starts = [Pose(400.0 + r * math.sin(a), -200.0 + r * math.cos(a), float(c))
              for a, r, c in zip(ang, rad, rng.uniform(-np.pi, np.pi, n))]
    goals = [Point(float(x), float(y)) for x, y in rng.uniform(-4000.0, 4000.0, (n, 2))]
    return starts, goals, list(rng.uniform(250.0, 400.0, n)), list(rng.uniform(40.0, 70.0, n))


@pytest.mark.parametrize("n,seed", [(1, 0), (2, 0), (2, 1), (2, 2), (2, 3), (3, 0)])
def test_the_same_optimum_as_the_exhaustive_search(n, seed):
    starts, goals, radii, speeds = _case(seed, n)
    grid = 360 if n < 3 else 90
    missions, ranked = cl.plan_cooperative(starts, goals, TARGET, SENSOR, radii, speeds, grid=grid)
    reference = exhaustive_ranked(starts, TARGET, SENSOR, radii, speeds, grid=grid)[0]
    if n <= cl.EVERY_TIE:
        assert ranked[0] == reference
    else:
        assert ranked[0].last_look_time == pytest.approx(reference.last_look_time, rel=1e-12)
    assert max(lk.time for m in missions for lk in m.looks) == pytest.approx(ranked[0].last_look_time, rel=1e-12)


def test_eight_vehicles_return():
    starts, goals, radii, speeds = _case(0, 8)
    missions, ranked = cl.plan_cooperative(starts, goals, TARGET, SENSOR, radii, speeds)
    assert len(missions) == 8 and math.isfinite(ranked[0].last_look_time)
    courses = sorted(ranked[0].courses)
    assert len({round(math.remainder(c, 2 * math.pi), 9) for c in courses}) == 8
