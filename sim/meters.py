"""Meters: plug-ins of the flight loop that measure each vehicle's flight, tick by tick.

At every guidance tick the loop hands each meter of a vehicle a :class:`Sample` (the loop's time,
the position, the aircraft state and the commands). Every few ticks it drains the meters: each
returns its log columns for the samples since the last drain, and the loop writes them into the
vehicle's state messages after its own fields. When the vehicle is done, each meter's
:meth:`Meter.report` gives its fields of the vehicle's report.

A meter is made per vehicle by a factory, ``factory(context) -> Meter``, from a
:class:`MeterContext`. The built-in meters, in this order:

* the exposure meter (:class:`rosefly.sim.exposure_meter.ExposureMeter`): the log columns
  ``exposure_rate``, ``exposure_planar``, ``exposure_slant``, ``arc_length`` and the report fields
  ``realised_planar``, ``realised_slant``, ``realised_time``, ``flown_length``;
* :class:`HoldsMeter`: ``max_altitude_error``, ``max_airspeed_error`` (no log columns);
* :class:`SaturationMeter`: ``max_saturation_time`` (no log columns).

:func:`register_meter` adds a factory after them: its meter's columns and report fields then
appear in every flight's log and report (``VehicleRecord.extra``) until
:func:`unregister_meter` removes it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol, runtime_checkable

import numpy as np

from .exposure_meter import ExposureMeter

if TYPE_CHECKING:  # annotations only: a meter needs neither JSBSim nor a planner to be imported
    from rosefly.aircraft import AircraftState
    from rosefly.guidance import CourseCommand, Plan, Threat, TurnRateCommand

__all__ = ["Sample", "MeterContext", "Meter", "MeterFactory", "NullMeter", "HoldsMeter", "SaturationMeter", "BUILT_IN_METERS",
           "register_meter", "unregister_meter", "meter_factories", "build_meters"]


class Sample(NamedTuple):
    """What a meter sees of a vehicle at one guidance tick.

    Attributes
    ----------
    time : float
        The loop's time: FDM steps flown times ``dt``, s.
    east, north, up : float
        Position in the local ENU frame, m.
    state : AircraftState or None
        The aircraft state read at this tick (SI); None for samples made by hand, outside a flight.
    command : CourseCommand or None
        The guidance law's course (rad true) and curvature (rad/m).
    turn : TurnRateCommand or None
        The limited turn-rate command (rad/s) held until the next tick, and whether it saturated.
    """

    time: float
    east: float
    north: float
    up: float
    state: AircraftState | None = None
    command: CourseCommand | None = None
    turn: TurnRateCommand | None = None


@dataclass(frozen=True)
class MeterContext:
    """What a meter factory knows of the vehicle it meters.

    Attributes
    ----------
    vehicle : str
        Vehicle name.
    threats : tuple of Threat
        Every threat of the scenario.
    plan : Plan
        The vehicle's plan.
    goal : tuple of float
        East, north, m.
    altitude, airspeed : float
        Commanded altitude (m above sea level) and true airspeed (m/s).
    tick : float
        Time between guidance ticks, s (each command is held this long).
    origin : tuple of float or None
        Geodetic latitude and longitude of the world origin, degrees: the planning plane is the
        azimuthal equidistant projection about it (None for samples made by hand on a flat world).
    """

    vehicle: str
    threats: tuple[Threat, ...]
    plan: Plan
    goal: tuple[float, float]
    altitude: float
    airspeed: float
    tick: float
    origin: tuple[float, float] | None = None


@runtime_checkable
class Meter(Protocol):
    """A plug-in of the flight loop that measures one vehicle's flight.

    Attributes
    ----------
    columns : tuple of str
        Its log columns (lower-case names; none may repeat another meter's or the loop's).
    """

    columns: tuple[str, ...]

    def add(self, sample: Sample) -> None:
        """Take one tick's sample (called at every guidance tick, in time order)."""
        ...

    def drain(self) -> dict[str, np.ndarray]:
        """Each of :attr:`columns` for the samples added since the last drain (arrays of that length)."""
        ...

    def report(self) -> dict[str, float]:
        """Its fields of the vehicle's report, over every sample so far."""
        ...


MeterFactory = Callable[[MeterContext], Meter]
"""Makes a vehicle's meter: ``factory(context) -> Meter``."""


class NullMeter:
    """A meter that records nothing: what a meter factory returns for a vehicle it does not apply to
    (no rendezvous, no classification mission), so that such a flight's log and report are unchanged."""

    columns: tuple[str, ...] = ()

    def add(self, sample: Sample) -> None:
        """Nothing to meter."""

    def drain(self) -> dict[str, np.ndarray]:
        """No columns."""
        return {}

    def report(self) -> dict[str, float]:
        """No fields."""
        return {}


class HoldsMeter:
    """Largest deviations from the commanded altitude and airspeed (report only, no log columns).

    Parameters
    ----------
    altitude : float
        Commanded altitude above sea level, m.
    airspeed : float
        Commanded true airspeed, m/s.
    """

    columns: tuple[str, ...] = ()

    def __init__(self, altitude: float, airspeed: float) -> None:
        self._altitude, self._airspeed = altitude, airspeed
        self.max_altitude_error = 0.0
        self.max_airspeed_error = 0.0

    def add(self, sample: Sample) -> None:
        """Update the largest deviations with the sample's aircraft state."""
        s = sample.state
        self.max_altitude_error = max(self.max_altitude_error, abs(s.altitude - self._altitude))
        self.max_airspeed_error = max(self.max_airspeed_error, abs(s.airspeed - self._airspeed))

    def drain(self) -> dict[str, np.ndarray]:
        """No columns."""
        return {}

    def report(self) -> dict[str, float]:
        """``max_altitude_error`` (m) and ``max_airspeed_error`` (m/s)."""
        return {"max_altitude_error": self.max_altitude_error, "max_airspeed_error": self.max_airspeed_error}


class SaturationMeter:
    """Longest run of consecutive ticks whose turn-rate command is at the aircraft's limit.

    Parameters
    ----------
    tick : float
        Time between guidance ticks, s: a saturated command is held this long.
    """

    columns: tuple[str, ...] = ()

    def __init__(self, tick: float) -> None:
        self._tick = tick
        self._run = 0  # consecutive saturated ticks up to the last sample
        self.max_run = 0

    def add(self, sample: Sample) -> None:
        """Count the sample's tick into the current run if its command saturated, else end the run."""
        self._run = self._run + 1 if sample.turn.saturated else 0
        self.max_run = max(self.max_run, self._run)

    def drain(self) -> dict[str, np.ndarray]:
        """No columns."""
        return {}

    def report(self) -> dict[str, float]:
        """``max_saturation_time``, s: the longest run times the tick."""
        return {"max_saturation_time": self.max_run * self._tick}


BUILT_IN_METERS: tuple[MeterFactory, ...] = (
    lambda c: ExposureMeter(c.threats, origin=c.origin),
    lambda c: HoldsMeter(c.altitude, c.airspeed),
    lambda c: SaturationMeter(c.tick),
)
"""The factories of the meters every flight has, in column and report order."""

_registered: list[MeterFactory] = []


def register_meter(factory: MeterFactory) -> MeterFactory:
    """Add a meter to every vehicle of every later flight, after the built-in ones.

    Parameters
    ----------
    factory : callable
        ``factory(context: MeterContext) -> Meter``.

    Returns
    -------
    callable
        ``factory`` (so that this works as a decorator).
    """
    if not callable(factory):
        raise TypeError(f"a meter factory is a callable factory(context) -> Meter, got {factory!r}")
    _registered.append(factory)
    return factory


def unregister_meter(factory: MeterFactory) -> None:
    """Remove a factory added by :func:`register_meter` (ValueError if it was not registered)."""
    _registered.remove(factory)


def meter_factories() -> tuple[MeterFactory, ...]:
    """The built-in factories, then the registered ones, in order."""
    return BUILT_IN_METERS + tuple(_registered)


def build_meters(context: MeterContext) -> tuple[Meter, ...]:
    """A vehicle's meters, one per factory of :func:`meter_factories`.

    Raises
    ------
    TypeError
        A factory that made something that is not a :class:`Meter`.
    """
    meters = tuple(factory(context) for factory in meter_factories())
    for m in meters:
        if not isinstance(m, Meter):
            raise TypeError(f"a meter factory made {m!r}, which lacks columns, add, drain or report")
    return meters
