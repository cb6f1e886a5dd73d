"""The polar frame of a threat, oriented from the start towards the goal.

Hebert's problems put the threat at the origin, the start on the positive x axis and the goal
at a positive polar angle. ``ThreatFrame`` maps any geometry in the local east/north plane to
that picture: ``theta`` is measured from the start's bearing in the sense (counter-clockwise or
clockwise) that reaches the goal the short way.

Courses are true courses over ground: rad, clockwise from north (0 = north, pi/2 = east).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["ThreatFrame", "wrap_angle", "course_of_direction"]


def wrap_angle(angle: float) -> float:
    """Angle wrapped to (-pi, pi], rad."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def course_of_direction(d_east: ArrayLike, d_north: ArrayLike) -> np.ndarray:
    """True course of a direction vector, rad clockwise from north, in (-pi, pi]."""
    return np.arctan2(d_east, d_north)


@dataclass(frozen=True)
class ThreatFrame:
    """Polar frame about a threat.

    Attributes
    ----------
    east, north : float
        Threat position, m.
    bearing0 : float
        Mathematical angle (counter-clockwise from east) of the start as seen from the threat, rad.
    sense : int
        +1 when theta increases counter-clockwise, -1 when clockwise.
    """

    east: float
    north: float
    bearing0: float
    sense: int

    @classmethod
    def from_points(cls, threat_en: ArrayLike, start: ArrayLike, goal: ArrayLike) -> tuple["ThreatFrame", float, float, float]:
        """Frame for a start and goal, with the start range, goal range and goal angle.

        Returns
        -------
        frame : ThreatFrame
        r0, rf : float
            Ranges of start and goal from the threat, m.
        theta_f : float
            Polar angle of the goal, the short way, rad in [0, pi].
        """
        te, tn = (float(v) for v in threat_en)
        se, sn = float(start[0]) - te, float(start[1]) - tn
        ge, gn = float(goal[0]) - te, float(goal[1]) - tn
        bearing0 = math.atan2(sn, se)
        cross = se * gn - sn * ge
        dot = se * ge + sn * gn
        if abs(cross) <= 1e-13 * math.hypot(se, sn) * math.hypot(ge, gn):
            cross = 0.0  # on one line through the threat up to round-off: exactly 0 (or pi)
        theta_f = math.atan2(abs(cross), dot)
        sense = 1 if cross >= 0.0 else -1
        return cls(te, tn, bearing0, sense), math.hypot(se, sn), math.hypot(ge, gn), theta_f

    def to_polar(self, east: float, north: float) -> tuple[float, float]:
        """Range (m) and polar angle (rad, in (-pi, pi]) of a point. Scalar and fast."""
        de, dn = east - self.east, north - self.north
        return math.hypot(de, dn), wrap_angle(self.sense * (math.atan2(dn, de) - self.bearing0))

    def to_polar_array(self, east: ArrayLike, north: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`to_polar`: range (m) and polar angle (rad, in (-pi, pi]) arrays."""
        de, dn = np.asarray(east, float) - self.east, np.asarray(north, float) - self.north
        return np.hypot(de, dn), np.angle(np.exp(1j * self.sense * (np.arctan2(dn, de) - self.bearing0)))

    def to_local(self, r: ArrayLike, theta: ArrayLike) -> np.ndarray:
        """East/north points, shape (..., 2), of polar coordinates (m, rad)."""
        a = self.bearing0 + self.sense * np.asarray(theta, dtype=float)
        r = np.asarray(r, dtype=float)
        return np.stack([self.east + r * np.cos(a), self.north + r * np.sin(a)], axis=-1)

    def course(self, theta: ArrayLike, from_radial: ArrayLike) -> np.ndarray:
        """True course of a velocity at polar angle ``theta`` making ``from_radial`` with the outward radial.

        Both angles are in the frame's sense, rad. Returns rad clockwise from north.
        """
        a = self.bearing0 + self.sense * (np.asarray(theta) + np.asarray(from_radial))
        return np.pi / 2 - a

    def course_scalar(self, theta: float, from_radial: float) -> float:
        """Scalar :meth:`course`, wrapped to (-pi, pi]; allocation-free for the heading laws."""
        return wrap_angle(math.pi / 2 - self.bearing0 - self.sense * (theta + from_radial))
