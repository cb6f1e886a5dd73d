"""Geometry as values: points, poses and winds of the local east-north plane, and the one wind triangle.

Conventions (SI): east and north in m, courses and headings in rad clockwise from true north
(0 north, pi/2 east), wind as the velocity of the air (the direction it blows *towards*) in m/s,
with :meth:`Wind.from_direction` for the meteorological "from" direction that files use. A value is
checked when it is made, so that a NaN or a string is refused where it enters, naming the field,
not deep inside a planner. Vectorised kernels keep taking arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import checks
from .errors import KinematicsError, PlanningTypeError
from .frame import wrap_angle

__all__ = ["Point", "Pose", "Wind", "CALM", "crosswind", "air_heading", "WindTriangleError", "chord_approach"]


class WindTriangleError(KinematicsError):
    """No air heading holds a course in this wind at this airspeed (a :class:`KinematicsError`, so a ``ValueError``)."""


_finite = checks.finite  # the name the types below were written with


@dataclass(frozen=True)
class Point:
    """A point of the local east-north plane, m."""

    east: float
    north: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "east", _finite(self.east, "east", "m"))
        object.__setattr__(self, "north", _finite(self.north, "north", "m"))

    def __iter__(self):
        """``east, north = point`` and ``numpy.asarray(point)`` (shape (2,))."""
        return iter((self.east, self.north))

    def distance_to(self, other: "Point") -> float:
        """Distance to ``other``, m."""
        return math.hypot(other.east - self.east, other.north - self.north)


@dataclass(frozen=True)
class Pose:
    """A point and a course over ground: where a vehicle is and where it is going."""

    east: float
    north: float
    course: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "east", _finite(self.east, "east", "m"))
        object.__setattr__(self, "north", _finite(self.north, "north", "m"))
        course = _finite(self.course, "course", "rad clockwise from north")
        # A course already in (-pi, pi] is kept bit for bit (wrap_angle's arithmetic would round it).
        object.__setattr__(self, "course", course if -math.pi < course <= math.pi else wrap_angle(course))

    @property
    def point(self) -> Point:
        """The pose's position."""
        return Point(self.east, self.north)


@dataclass(frozen=True)
class Wind:
    """A steady, uniform wind: the velocity of the air, m/s east and north (where it blows to)."""

    east: float = 0.0
    north: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "east", _finite(self.east, "wind east", "m/s"))
        object.__setattr__(self, "north", _finite(self.north, "wind north", "m/s"))

    @classmethod
    def from_direction(cls, from_direction: float, speed: float) -> "Wind":
        """The wind blowing *from* ``from_direction`` (rad clockwise from true north) at ``speed`` (m/s >= 0)."""
        direction = _finite(from_direction, "wind from_direction", "rad clockwise from north")
        speed = _finite(speed, "wind speed", "m/s")
        if speed < 0.0:
            raise PlanningTypeError(f"wind speed must be >= 0 m/s, got {speed!r}", field="wind speed")
        return cls(-speed * math.sin(direction), -speed * math.cos(direction))

    @property
    def speed(self) -> float:
        """m/s."""
        return math.hypot(self.east, self.north)


CALM = Wind()
"""No wind."""


def crosswind(course: float, wind: Wind) -> float:
    """The wind's component to the right of ``course`` (rad clockwise from north), m/s."""
    return wind.east * math.cos(course) - wind.north * math.sin(course)


def air_heading(course: float, airspeed: float, wind: Wind) -> float:
    """The air heading whose air velocity plus ``wind`` lies along ``course`` over ground (the wind triangle).

    Parameters
    ----------
    course : float
        Wanted course over ground, rad clockwise from true north.
    airspeed : float
        True airspeed, m/s (> 0).
    wind : Wind

    Returns
    -------
    float
        Heading, rad clockwise from true north, in (-pi, pi].

    Raises
    ------
    WindTriangleError
        A crosswind of the airspeed or more (no heading holds the course: at exactly the airspeed
        the aircraft would crab at 90 deg and make no way along it), or a headwind that leaves no
        ground speed along the course.
    """
    cross = crosswind(course, wind)
    if abs(cross) >= airspeed:
        raise WindTriangleError(f"a crosswind of {cross:.1f} m/s cannot be flown at {airspeed:.1f} m/s airspeed")
    heading = course - math.asin(cross / airspeed)
    along = airspeed * math.cos(heading - course) + wind.east * math.sin(course) + wind.north * math.cos(course)
    if along <= 1e-9 * airspeed:  # no way made along the course (a zero ground speed within rounding)
        raise WindTriangleError(f"a wind of {wind.speed:.3g} m/s leaves no ground speed along course "
                                f"{math.degrees(course):.1f} deg at {airspeed:.3g} m/s")
    return wrap_angle(heading)


def chord_approach(a: tuple[float, float], b: tuple[float, float],
                   goal: tuple[float, float]) -> tuple[float, float, bool]:
    """The closest approach to ``goal`` on the chord from ``a`` to ``b`` (east/north, m): its
    distance (m), where it lies on the chord (0 at ``a``, 1 at ``b``), and whether the range to the
    goal grows at ``b`` (past the closest approach).

    Receding is decided by the sign of the range rate at ``b``, never by comparing the range at
    ``b`` with the nearest distance: where the nearest point is ``b`` itself, ``a + (b - a)``
    rounds away from ``b`` when a coordinate crosses zero (a goal on an axis), and that ulp ended
    flights 7 m short of their goal on some BLAS kernels and not on others.
    """
    (ae, an), (be, bn), (ge, gn) = a, b, goal
    de, dn = be - ae, bn - an
    d2 = de * de + dn * dn
    f = 0.0 if d2 == 0.0 else min(max(((ge - ae) * de + (gn - an) * dn) / d2, 0.0), 1.0)
    return math.hypot(ae + f * de - ge, an + f * dn - gn), f, (be - ge) * de + (bn - gn) * dn > 0.0
