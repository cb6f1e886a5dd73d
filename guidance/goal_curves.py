"""Goal curves: a border line or a circle to reach, for the variable end point problems of Hebert Sec. 8.3.

"The end point is not specified, rather it must lie on a curve": escaping across a border (Fig. 8.1),
leaving a lethality circle, or reaching a Voronoi edge (Fig. 8.2). A curve is given by a
parameterisation ``c(t)``; :mod:`rosefly.guidance.planners.variable_end` minimises the fixed-end optimum
over ``t``. For the isotropic costs here (``integral (G + w) ds``, ``G`` a rate of position alone) the
transversality condition of a free end point on ``c`` (Hebert Sec. 8.3; e.g. Gelfand and Fomin Sec. 12,
``(F - y' F_y') + F_y' c' = 0``, with ``F = (G + w) sqrt(1 + y'^2)``) reduces to ``x'(s_f) . c'(t) = 0``:
the path meets the curve orthogonally.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .errors import PlanningError

__all__ = ["GoalCurve", "GoalLine", "GoalCircle"]


def _pair(value: ArrayLike, name: str) -> tuple[float, float]:
    a = np.asarray(value, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"{name} must be a finite (east, north) pair in m, got {value!r}", field=name)
    return float(a[0]), float(a[1])


class GoalCurve:
    """A curve the path must end on: ``point_at(t)``, ``tangent_at(t)`` and the interval searched."""

    periodic: bool = False

    def point_at(self, t: float) -> np.ndarray:  # pragma: no cover - abstract
        """East/north point of parameter ``t``, m."""
        raise NotImplementedError

    def tangent_at(self, t: float) -> np.ndarray:  # pragma: no cover - abstract
        """Unit tangent at parameter ``t``."""
        raise NotImplementedError

    def distance_to(self, point: ArrayLike) -> float:  # pragma: no cover - abstract
        """Distance of ``point`` from the curve, m."""
        raise NotImplementedError

    def interval(self, start: ArrayLike, scale: float) -> tuple[float, float]:  # pragma: no cover - abstract
        """The parameter interval to search from ``start`` in a field of size ``scale`` (m)."""
        raise NotImplementedError

    def side(self, point: ArrayLike) -> float:  # pragma: no cover - abstract
        """A signed distance whose sign changes when ``point`` crosses the curve, m."""
        raise NotImplementedError


@dataclass(frozen=True)
class GoalLine(GoalCurve):
    """A border: the straight line through ``point`` along ``direction`` (parameter ``t`` in m from ``point``).

    Parameters
    ----------
    point : array_like, shape (2,)
        A point of the line, east/north m.
    direction : array_like, shape (2,)
        Its direction (normalised here).
    """

    point: tuple[float, float]
    direction: tuple[float, float]

    def __post_init__(self) -> None:
        point, direction = _pair(self.point, "point"), _pair(self.direction, "direction")
        norm = math.hypot(*direction)
        if norm == 0.0:
            raise PlanningError("a goal line's direction must not be zero", field="direction")
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "direction", (direction[0] / norm, direction[1] / norm))

    def point_at(self, t: float) -> np.ndarray:
        return np.asarray(self.point) + float(t) * np.asarray(self.direction)

    def tangent_at(self, t: float) -> np.ndarray:
        return np.asarray(self.direction)

    def foot(self, point: ArrayLike) -> float:
        """The parameter of the foot of the perpendicular from ``point``, m."""
        return float(np.dot(np.asarray(point, dtype=float) - self.point, self.direction))

    def side(self, point: ArrayLike) -> float:
        d = np.asarray(point, dtype=float) - self.point
        return float(self.direction[0] * d[1] - self.direction[1] * d[0])

    def distance_to(self, point: ArrayLike) -> float:
        return abs(self.side(point))

    def interval(self, start: ArrayLike, scale: float) -> tuple[float, float]:
        t0 = self.foot(start)
        span = 3.0 * (self.distance_to(start) + scale)
        return t0 - span, t0 + span


@dataclass(frozen=True)
class GoalCircle(GoalCurve):
    """A circle of ``radius`` m about ``center`` (parameter ``t`` the angle in rad from east, counter-clockwise).

    Leaving a radar's lethality circle from inside is the circle about the radar (Sec. 8.3).
    """

    center: tuple[float, float]
    radius: float
    periodic = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pair(self.center, "center"))
        radius = float(self.radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise PlanningError(f"a goal circle's radius must be a finite length > 0 m, got {self.radius!r}",
                                field="radius")
        object.__setattr__(self, "radius", radius)

    def point_at(self, t: float) -> np.ndarray:
        return np.asarray(self.center) + self.radius * np.array([math.cos(t), math.sin(t)])

    def tangent_at(self, t: float) -> np.ndarray:
        return np.array([-math.sin(t), math.cos(t)])

    def side(self, point: ArrayLike) -> float:
        return float(math.hypot(*(np.asarray(point, dtype=float) - self.center)) - self.radius)

    def distance_to(self, point: ArrayLike) -> float:
        return abs(self.side(point))

    def interval(self, start: ArrayLike, scale: float) -> tuple[float, float]:
        """One turn, centred on the start's own angle about the centre (its nearest point of the circle)."""
        d = np.asarray(start, dtype=float) - self.center
        a = math.atan2(d[1], d[0]) if np.any(d != 0.0) else 0.0
        return a - math.pi, a + math.pi
