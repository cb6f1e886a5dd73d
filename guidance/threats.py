"""Threats: point sensors whose exposure rate falls off as a power of range.

A threat at planar position ``(east, north)`` (metres, local east-north-up frame) with power
``P`` exposes a vehicle at planar range ``r`` at the rate ``P / r**exponent`` per metre of
path. The monostatic radar has exponent 4 (two-way propagation, Hebert Eq. 3.1), the passive
sensor exponent 2 (one-way, Eq. 4.1).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from . import checks
from .checks import MAX_COORDINATE

__all__ = ["Threat", "Radar", "PassiveSensor"]


@dataclass(frozen=True)
class Threat:
    """A point sensor in the plane.

    Parameters
    ----------
    east, north : float
        Position in the local frame, m.
    power : float
        Exposure-rate scale: the rate at unit range (m**(exponent-1) per m of path), within
        :data:`~rosefly.guidance.checks.POWER_RANGE` (1e-100 to 1e100).
    up : float
        Height of the sensor above sea level, m. Planning is planar and ignores it; the flight
        testbed uses it for the slant-range exposure.
    """

    east: float
    north: float
    power: float = 1.0
    up: float = 0.0
    exponent: ClassVar[int] = 0
    kind: ClassVar[str] = ""
    label: ClassVar[str] = ""
    """What the threat is called in messages and legends ("radar", "passive sensor")."""

    def __post_init__(self) -> None:
        for name in ("east", "north", "power", "up"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise ValueError(f"{type(self).__name__}.{name} must be finite, got {value!r}")
        checks.power(self.power, f"{type(self).__name__}.power")  # > 0, and no overflow (checks.POWER_RANGE)
        for name in ("east", "north", "up"):  # squared distances of 1e300 m overflow (found by fuzzing)
            if abs(getattr(self, name)) > MAX_COORDINATE:
                raise ValueError(f"{type(self).__name__}.{name} must lie within +-{MAX_COORDINATE:g} m, "
                                 f"got {getattr(self, name)!r}")
        if type(self) is Threat:
            raise TypeError("Threat is abstract: use Radar or PassiveSensor")

    @property
    def position(self) -> np.ndarray:
        """Planar position ``[east, north]``, m."""
        return np.array([self.east, self.north])

    def rate(self, points: ArrayLike) -> np.ndarray:
        """Exposure rate at planar points.

        Parameters
        ----------
        points : array_like, shape (..., 2)
            East/north positions, m.

        Returns
        -------
        numpy.ndarray, shape (...)
            ``power / r**exponent``, per m of path (infinite on the threat).
        """
        p = np.asarray(points, dtype=float)
        r2 = (p[..., 0] - self.east) ** 2 + (p[..., 1] - self.north) ** 2
        with np.errstate(divide="ignore"):
            return self.power / r2 ** (self.exponent // 2)


@dataclass(frozen=True)
class Radar(Threat):
    """Monostatic radar: exposure rate ``power / r**4`` (Hebert Eq. 3.1)."""

    exponent: ClassVar[int] = 4
    kind: ClassVar[str] = "radar"
    label: ClassVar[str] = "radar"


@dataclass(frozen=True)
class PassiveSensor(Threat):
    """Passive RF sensor: exposure rate ``power / r**2`` (Hebert Eq. 4.1)."""

    exponent: ClassVar[int] = 2
    kind: ClassVar[str] = "passive"
    label: ClassVar[str] = "passive sensor"


def as_path(path: ArrayLike) -> np.ndarray:
    """A path as a finite (N >= 2, 2) float array of east/north points, m, or a ValueError saying why not."""
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"a path is an (N, 2) array of east/north points with N >= 2, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("a path must contain only finite coordinates")
    return p


def threat_list(threats: Threat | Iterable[Threat]) -> Sequence[Threat]:
    """One threat or an iterable of them as a non-empty list, or a ValueError / TypeError saying why not."""
    items = [threats] if isinstance(threats, Threat) else list(threats)
    if not items:
        raise ValueError("at least one threat is needed to evaluate exposure")
    for item in items:
        if not isinstance(item, Threat):
            raise TypeError(f"threats must be Radar or PassiveSensor objects, got {type(item).__name__}")
    return items
