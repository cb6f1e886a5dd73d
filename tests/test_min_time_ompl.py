"""guidance.kinematics.min_time against OMPL's Dubins and trochoid state spaces (optional: skipped without ``ompl``).

OMPL's TrochoidStateSpace takes the yaw as the air heading and the wind as a ratio to the airspeed
and a direction counter-clockwise from east; its distance is the time at unit airspeed and radius.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rosefly.guidance.kinematics import min_time as mt

ob = pytest.importorskip("ompl.base")


def _queries(n, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-5, 5, (n, 2)), rng.uniform(-3, 3, n), rng.uniform(-5, 5, (n, 2)), rng.uniform(-3, 3, n))


def _ompl(space, s, th0, g, th1):
    a, b = space.allocState(), space.allocState()
    out = []
    for i in range(len(s)):
        a.setX(s[i, 0]), a.setY(s[i, 1]), a.setYaw(th0[i])
        b.setX(g[i, 0]), b.setY(g[i, 1]), b.setYaw(th1[i])
        out.append(space.distance(a, b))
    return np.array(out)


def test_calm_lengths_equal_ompls_dubins():
    s, th0, g, th1 = _queries(5000, 1)
    ompl = _ompl(ob.DubinsStateSpace(1.0, False), s, th0, g, th1)
    ours, _ = mt.shortest_word(mt.dubins_lengths(s, np.pi / 2 - th0, g, np.pi / 2 - th1, 1.0)[0])
    assert np.max(np.abs(ours - ompl) / ompl) < 1e-12  # observed 1.9e-15


def test_wind_times_never_exceed_ompls_trochoids():
    w, wd = 0.2, 0.7
    s, th0, g, th1 = _queries(200, 2)  # OMPL takes ~1.5 ms a query
    ompl = _ompl(ob.TrochoidStateSpace(1.0, w, wd), s, th0, g, th1)
    wind = (w * math.cos(wd), w * math.sin(wd))

    def course(th):  # OMPL's air heading -> our course over ground
        return np.pi / 2 - np.arctan2(np.sin(th) + wind[1], np.cos(th) + wind[0])
    ours, res = mt.wind_times(s, course(th0), g, course(th1), 1.0, 1.0, wind)
    rel = (ompl - ours) / ours
    # Agree on most queries (median 2e-16); where they differ OMPL's is longer (by up to 1.2 %): it
    # misses a shorter word, whose path tests/test_min_time.py flies to the goal by ODE.
    assert np.median(np.abs(rel)) < 1e-12
    assert np.min(rel) > -1e-9
