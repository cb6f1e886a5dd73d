"""The cooperative classification search as shipped before issue 30: every offset sequence, every assignment.

Kept as the reference that :func:`rosefly.guidance.missions.classification.plan_cooperative`'s
branch and bound (:mod:`rosefly.guidance.missions.look_assignment`) must agree with: ``4**(n-1) n!``
candidates, each at its best common course on the grid and polished; for n <= 3 only (4 takes a minute).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from rosefly.guidance.missions import atr
from rosefly.guidance.missions import classification as cl

__all__ = ["exhaustive_ranked"]


def exhaustive_ranked(starts, target, sensor, turn_radii, airspeeds, *, wind=cl.CALM, model="transcript",
                      grid=360) -> list[cl.CooperativeCandidate]:
    """Every candidate of the exhaustive search, ranked and deduplicated, as the old plan_cooperative returned."""
    s = np.array([(p.east, p.north) for p in starts], float)
    n = len(s)
    c0 = np.array([p.course for p in starts], float)
    rs, vs = np.asarray(turn_radii, float), np.asarray(airspeeds, float)
    w = np.array([wind.east, wind.north])
    delta = atr.second_look_angle(target.a, target.b, model=model)
    changes = cl.approach_offsets(delta)
    offset_sets = {tuple(np.cumsum((0.0,) + combo)) for combo in itertools.product(changes, repeat=n - 1)}
    psi = np.linspace(-math.pi, math.pi, grid, endpoint=False)

    def times(vehicle, crs):
        return cl.look_times(s[vehicle], c0[vehicle], target, sensor, crs, rs[vehicle], vs[vehicle], w)

    ranked = []
    for offs in sorted(offset_sets):
        for perm in itertools.permutations(range(n)):
            def last(ps):
                return np.max([times(perm[k], ps + offs[k]) for k in range(n)], axis=0)
            table = last(psi)
            k = int(np.argmin(table))
            best_psi = cl._polish(last, psi[k] - 2 * math.pi / grid, psi[k] + 2 * math.pi / grid, psi[k], table[k])
            crs = [0.0] * n
            for j in range(n):
                crs[perm[j]] = math.remainder(float(best_psi + offs[j]), 2 * math.pi)
            tt = tuple(float(times(i, np.array([crs[i]]))[0]) for i in range(n))
            ranked.append(cl.CooperativeCandidate(tuple(crs), tt, max(tt)))
    ranked.sort(key=lambda c: c.last_look_time)
    unique = []
    for c in ranked:
        if not any(max(abs(math.remainder(x - y, 2 * math.pi)) for x, y in zip(c.courses, u.courses)) < 1e-6
                   for u in unique):
            unique.append(c)
    return unique
