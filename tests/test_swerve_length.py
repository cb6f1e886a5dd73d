"""Eq. 7.15, the Type 2 (swerve) path length to a target circle (issue 25 item 6), against the geometric
construction of guidance.kinematics.min_time and an independent integration of the arcs.

Hebert's frame (Figs. 7.20-7.21): the left turn circle about the origin, the vehicle at (R, 0) heading north,
the original right turn circle about (2R, 0); Pf = d (cos phi, sin phi) inside the critical circle of radius
nu' = sqrt(nu^2 + R^2) about (2R, 0). The solution triangle has sides d, 2R and nu'; beta is its angle between
d and 2R, alpha its angle between 2R and nu'. As transcribed, Eq. 7.15's first line reads
``l/R = beta + phi + 2 pi [alpha + Arctan(nu/R)]``, garbled: the turns are ``phi + beta`` (left) and
``2 pi - alpha - Arctan(nu/R)`` (right), so ``l/R = beta + phi + 2 pi - alpha - Arctan(nu/R)``; and the second
formula headed "beta" in Sec. 7.5.2 is alpha. Eq. 7.15's second line is right as printed.
"""

import math

import numpy as np
import pytest

from rosefly.guidance.kinematics.min_time.targets import critical_circle_type, point_lengths
from rosefly.guidance.geometry import Point, Pose

R = 300.0


def _eq_7_15(d, phi, nu):
    """Eq. 7.15's second line, in units of R, as printed."""
    dr, nr = d / R, nu / R
    beta = math.acos(0.25 * (3.0 / dr + dr - nr**2 / dr))
    alpha = math.acos(0.25 * (5.0 - dr**2 + nr**2) / math.sqrt(1.0 + nr**2))
    return 2 * math.pi + phi - math.atan(nr) + beta - alpha, alpha, beta


def _fly(word, segments, start=(R, 0.0), heading=math.pi / 2, steps=20000):
    """Integrate x' = cos(h), y' = sin(h), h' = +-1/R along the arcs (h from east, counter-clockwise)."""
    x, y, h = start[0], start[1], heading
    for kind, length in zip(word, segments):
        sign = 1.0 if kind == "L" else -1.0
        ds = length / steps
        for _ in range(steps):  # midpoint rule on the heading: exact arcs to O(ds^2)
            hm = h + 0.5 * sign * ds / R
            x, y, h = x + ds * math.cos(hm), y + ds * math.sin(hm), h + sign * ds / R
    return x, y, h


# (nu, Pf east, Pf north): nu below and above sqrt(3) R = 520 m, Pf inside the critical circle, the start outside
# the target circle
POINTS = [(100.0, 700.0, 100.0), (100.0, 650.0, -150.0), (400.0, 900.0, 300.0), (400.0, 1000.0, -200.0),
          (550.0, 1000.0, 400.0)]
CASES = [(nu, math.hypot(e, n), math.atan2(n, e)) for nu, e, n in POINTS]


@pytest.mark.parametrize("nu, d, phi", CASES)
def test_eq_7_15_is_the_length_of_the_constructed_swerve(nu, d, phi):
    target = (d * math.cos(phi), d * math.sin(phi))
    assert d**2 - 4 * R * d * math.cos(phi) + 3 * R**2 - nu**2 < 0  # inside the critical circle (Type 2)
    assert math.dist(target, (R, 0.0)) > nu
    assert critical_circle_type(Pose(R, 0.0, 0.0), Point(*target), R, nu) == 2
    lengths, segments = point_lengths((R, 0.0), 0.0, target, R, nu)
    eq, alpha, beta = _eq_7_15(d, phi, nu)
    # the left-then-right candidate whose first turn is phi + beta (Fig. 7.20's new circle, at angle phi + beta)
    lr = [k for k in (2, 3) if math.isclose(segments[k, 0], R * ((phi + beta) % (2 * math.pi)), rel_tol=1e-9)]
    assert len(lr) == 1
    k = lr[0]
    assert lengths[k] == pytest.approx(eq * R, rel=1e-12)
    assert segments[k, 1] == pytest.approx(R * (2 * math.pi - alpha - math.atan(nu / R)), rel=1e-12)
    # the printed first line is not the length (it adds 2 pi (alpha + Arctan(nu/R)))
    garbled = beta + phi + 2 * math.pi * (alpha + math.atan(nu / R))
    assert not math.isclose(garbled, eq, rel_tol=1e-3)
    # the triangle: alpha by the law of cosines is the second formula headed "beta"
    nu1 = math.hypot(nu, R)
    assert math.cos(alpha) == pytest.approx((4 * R**2 + nu1**2 - d**2) / (4 * R * nu1), rel=1e-12)
    assert math.cos(beta) == pytest.approx((d**2 + 4 * R**2 - nu1**2) / (4 * R * d), rel=1e-12)
    # an independent integration of the two arcs ends at range nu from Pf, heading at it (Remark 7.5.1)
    x, y, h = _fly("LR", segments[k, :2])
    assert math.dist((x, y), target) == pytest.approx(nu, abs=1e-3)
    bearing = math.atan2(target[1] - y, target[0] - x)
    assert math.remainder(bearing - h, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
