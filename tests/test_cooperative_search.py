"""Issue 30 item 3: plan_cooperative's branch and bound against the exhaustive search it replaced.

The reference is tests/cooperative_exhaustive.py (the shipped search: every offset sequence, every
assignment). Random seeded cases of 1 to 3 vehicles, in calm air and in wind: for n <= 2 the best
candidate is the same bit for bit; for 3 the last look's time agrees to 1e-12 relative (the polish of
equal candidates differs in the last bits). Four vehicles take the exhaustive search ~50 s of CPU
whatever the grid (1536 candidates, each polished; in wind over an hour): ``test_accept_four_vehicles_*``
compares them in calm air in ``make accept``; in ``make test`` the branch and bound's grid minimum (``search_looks``, before the
polish) is compared with an exhaustive enumeration on the same grid for 3 to 5 vehicles (each
vehicle's table at an offset computed once, so 4**(n-1) n! candidates cost a max of n rows each).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from cooperative_exhaustive import exhaustive_ranked
from rosefly.guidance.geometry import CALM, Point, Pose, Wind
from rosefly.guidance.missions import atr
from rosefly.guidance.missions import classification as cl
from rosefly.guidance.missions.look_assignment import search_looks

TARGET = cl.Target(400.0, -200.0, 5.0, 10.0, 0.3)
SENSOR = cl.Sensor(300.0, 150.0)


def _case(seed: int, n: int):
    rng = np.random.default_rng(seed)
    ang, rad = rng.uniform(-np.pi, np.pi, n), rng.uniform(1500.0, 5000.0, n)
    starts = [Pose(400.0 + r * math.sin(a), -200.0 + r * math.cos(a), float(c))
              for a, r, c in zip(ang, rad, rng.uniform(-np.pi, np.pi, n))]
    goals = [Point(float(x), float(y)) for x, y in rng.uniform(-4000.0, 4000.0, (n, 2))]
    return starts, goals, list(rng.uniform(250.0, 400.0, n)), list(rng.uniform(40.0, 70.0, n))


WIND = Wind(9.0, -6.0)  # m/s: 10.8 m/s from the north-west, a fifth of the slowest airspeed of the cases


@pytest.mark.parametrize("n,seed,wind", [(1, 0, CALM), (2, 0, CALM), (2, 1, CALM), (2, 2, CALM), (2, 3, CALM),
                                         (3, 0, CALM), (1, 0, WIND),
                                         # in wind a polish costs ~0.7 s (43 scalar wind_times, each a root
                                         # search): the exhaustive search polishes 8 candidates for 2 vehicles
                                         pytest.param(2, 0, WIND, marks=pytest.mark.accept),
                                         pytest.param(2, 1, WIND, marks=pytest.mark.accept)])
def test_the_same_optimum_as_the_exhaustive_search(n, seed, wind):
    starts, goals, radii, speeds = _case(seed, n)
    grid = 360 if n < 3 else 90
    missions, ranked = cl.plan_cooperative(starts, goals, TARGET, SENSOR, radii, speeds, grid=grid, wind=wind)
    reference = exhaustive_ranked(starts, TARGET, SENSOR, radii, speeds, grid=grid, wind=wind)[0]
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


def _tables(seed: int, n: int, wind: Wind, grid: int):
    """What plan_cooperative gives search_looks: each vehicle's look times along courses, the changes, psi."""
    starts, _, radii, speeds = _case(seed, n)
    s = np.array([(p.east, p.north) for p in starts])
    w = np.array([wind.east, wind.north])

    def times(vehicle, courses):
        return cl.look_times(s[vehicle], starts[vehicle].course, TARGET, SENSOR, courses, radii[vehicle],
                             speeds[vehicle], w)

    changes = cl.approach_offsets(atr.second_look_angle(TARGET.a, TARGET.b, model="transcript"))
    return times, changes, np.linspace(-math.pi, math.pi, grid, endpoint=False)


# The four changes (delta, -delta, pi + delta, pi - delta) as steps of (M, E) in an offset M delta + E pi:
# a vehicle's table at an offset is computed once, whichever sequence reaches it (a wind table is ~50 ms).
STEP = ((1, 0), (-1, 0), (1, 1), (-1, 1))


def _exhaustive_grid_minimum(n, times, changes, psi):
    """The least over the psi grid of the last look, over every offset sequence and assignment (4**(n-1) n!)."""
    memo = {}

    def table(vehicle, key, offset):
        if (vehicle, key) not in memo:
            memo[vehicle, key] = np.asarray(times(vehicle, psi + offset), float)
        return memo[vehicle, key]

    best, best_at = math.inf, None
    for combo in itertools.product(range(4), repeat=n - 1):
        offsets = np.cumsum((0.0,) + tuple(changes[c] for c in combo))
        keys = [(0, 0)]
        for c in combo:
            keys.append((keys[-1][0] + STEP[c][0], (keys[-1][1] + STEP[c][1]) % 2))
        for perm in itertools.permutations(range(n)):
            value = float(np.max([table(perm[k], keys[k], float(offsets[k])) for k in range(n)], axis=0).min())
            if value < best:
                best, best_at = value, (combo, perm)
    return best, best_at


@pytest.mark.parametrize("n,seed,wind", [(3, 1, CALM), (4, 0, CALM), (4, 1, CALM), (4, 2, CALM), (5, 0, CALM),
                                         (4, 0, WIND)])
def test_the_branch_and_bound_finds_the_exhaustive_grid_minimum(n, seed, wind):
    """search_looks (every_tie False, as plan_cooperative runs it for n > 2) against all 4**(n-1) n! candidates
    on a grid of 90 courses: the same least grid minimum (to 1e-12: the exhaustive offsets are sums of the
    changes, the search's ``M delta + E pi``, equal to the last bits), and the candidate it names attains it."""
    times, changes, psi = _tables(seed, n, wind, 90)
    (found,), slack = search_looks(n, times, changes, psi, every_tie=False)
    best, _ = _exhaustive_grid_minimum(n, times, changes, psi)
    assert found.grid_time == pytest.approx(best, rel=1e-12)
    offsets = np.cumsum((0.0,) + tuple(changes[c] for c in found.changes))
    rows = [times(found.assignment[k], psi + offsets[k]) for k in range(n)]
    assert float(np.max(rows, axis=0).min()) == pytest.approx(found.grid_time, rel=1e-12)
    assert found.lower <= found.grid_time and slack >= 0.0


@pytest.mark.accept  # reason: the exhaustive search of 4 vehicles takes ~50 s of CPU per case in calm air
# (in wind each of its 1536 polishes costs ~3 s, over an hour: wind is compared on the grid above)
@pytest.mark.parametrize("seed,wind", [(0, CALM), (1, CALM), (2, CALM)])
def test_accept_four_vehicles_the_same_optimum_as_the_exhaustive_search(seed, wind):
    starts, goals, radii, speeds = _case(seed, 4)
    _, ranked = cl.plan_cooperative(starts, goals, TARGET, SENSOR, radii, speeds, grid=90, wind=wind)
    reference = exhaustive_ranked(starts, TARGET, SENSOR, radii, speeds, grid=90, wind=wind)[0]
    assert ranked[0].last_look_time == pytest.approx(reference.last_look_time, rel=1e-12)
