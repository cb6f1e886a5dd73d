"""The meter types: what the flight loop gives a meter (samples, blocks, context) and what a meter is.

A meter is a plug-in of the flight loop (:mod:`rosefly.sim.meters`): made per vehicle by a factory,
``factory(context) -> Meter``, from a :class:`MeterContext`, it takes the vehicle's ticks a
:class:`SampleBlock` at a time and gives its log columns and report fields.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from rosefly.aircraft.state import AircraftState, StateBlock
from rosefly.guidance import CourseCommand, Plan, Threat, TurnRateCommand
from rosefly.guidance.detection import Detector
from rosefly.guidance.line_of_sight import STANDARD_REFRACTION
from rosefly.guidance.signature import Signature
from rosefly.guidance.terrain import Terrain

from ..missions.arrival_control import Schedule

__all__ = ["Sample", "SampleBlock", "Gate", "MeterContext", "Meter", "MeterFactory", "NullMeter"]


class Sample(NamedTuple):
    """A vehicle at one guidance tick: one tick of a :class:`SampleBlock` (:meth:`SampleBlock.samples`,
    for a meter that steps through its ticks), and what the time-of-arrival control is given.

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


_STATE_COLUMNS = tuple(name for name in AircraftState._fields if name not in ("failed", "ecef"))


@dataclass(frozen=True)
class SampleBlock:
    """What a meter sees of a vehicle over a block of guidance ticks: :class:`Sample`'s fields as arrays.

    Attributes
    ----------
    time, east, north, up : ndarray
        The loop's time (s) and the position (m) at each tick, in time order.
    state : StateBlock or None
        The aircraft states (SI); None for samples made by hand, outside a flight.
    course_command, curvature_command : ndarray or None
        The guidance law's course (rad true) and curvature (rad/m).
    turn_rate_command : ndarray or None
        The limited turn-rate command (rad/s) held until the next tick.
    saturated : ndarray of bool or None
        Whether that command was at the aircraft's limit.
    """

    time: np.ndarray
    east: np.ndarray
    north: np.ndarray
    up: np.ndarray
    state: StateBlock | None = None
    course_command: np.ndarray | None = None
    curvature_command: np.ndarray | None = None
    turn_rate_command: np.ndarray | None = None
    saturated: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.time)
        arrays = {"east": self.east, "north": self.north, "up": self.up, "course_command": self.course_command,
                  "curvature_command": self.curvature_command, "turn_rate_command": self.turn_rate_command,
                  "saturated": self.saturated}
        wrong = [f"{name} ({len(a)})" for name, a in arrays.items() if a is not None and len(a) != n]
        if self.state is not None and len(self.state) != n:
            wrong.append(f"state ({len(self.state)})")
        if wrong:
            raise ValueError(f"a sample block's arrays have one value per tick ({n} times); not {', '.join(wrong)}")
        given = [a is not None for a in (self.course_command, self.curvature_command)]
        turns = [a is not None for a in (self.turn_rate_command, self.saturated)]
        if len(set(given)) > 1 or len(set(turns)) > 1:
            raise ValueError("a sample block has both course and curvature commands or neither, and both turn-rate "
                             "commands and saturation flags or neither")

    def __len__(self) -> int:
        return len(self.time)

    def samples(self) -> Iterator[Sample]:
        """The block's ticks one by one, as :class:`Sample` s (for a meter that must step through them)."""
        has_command = self.course_command is not None
        has_turn = self.turn_rate_command is not None
        for i in range(len(self.time)):
            yield Sample(float(self.time[i]), float(self.east[i]), float(self.north[i]), float(self.up[i]),
                         None if self.state is None else self.state.row(i),
                         CourseCommand(float(self.course_command[i]), float(self.curvature_command[i]))
                         if has_command else None,
                         TurnRateCommand(float(self.turn_rate_command[i]), bool(self.saturated[i]))
                         if has_turn else None)

    @classmethod
    def from_samples(cls, samples: Sequence[Sample]) -> SampleBlock:
        """A block of samples made one by one (by hand, or a test's); states and commands are kept
        when every sample has them."""
        def column(values) -> np.ndarray:
            return np.array(list(values), dtype=float)

        state = None
        if all(s.state is not None for s in samples):  # an empty block has empty states and commands
            fields = {name: column(getattr(s.state, name) for s in samples) for name in _STATE_COLUMNS}
            state = StateBlock(**fields, ecef=np.array([s.state.ecef for s in samples], dtype=float).reshape(-1, 3))
        commands = all(s.command is not None for s in samples)
        turns = all(s.turn is not None for s in samples)
        return cls(time=column(s.time for s in samples), east=column(s.east for s in samples),
                   north=column(s.north for s in samples), up=column(s.up for s in samples), state=state,
                   course_command=column(s.command.course for s in samples) if commands else None,
                   curvature_command=column(s.command.curvature for s in samples) if commands else None,
                   turn_rate_command=column(s.turn.turn_rate for s in samples) if turns else None,
                   saturated=np.array([s.turn.saturated for s in samples], dtype=bool) if turns else None)


class Gate(Protocol):
    """Which threats see a vehicle at each tick (:class:`rosefly.sim.meters.visibility.Visibility`).

    Attributes
    ----------
    threats : tuple of Threat
        The threats it gates, in scenario order.
    terrain : Terrain or None
        The ground that hides the vehicle (None: only switching on and off gates it).
    """

    threats: tuple[Threat, ...]
    terrain: Terrain | None

    def seen(self, block: SampleBlock) -> np.ndarray:
        """Whether each threat sees the vehicle at each tick of the block, shape (threats, ticks), bool."""
        ...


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
        Commanded altitude (m above sea level; NaN for a terrain-following vehicle) and true airspeed (m/s).
    tick : float
        Time between guidance ticks, s (each command is held this long).
    origin : tuple of float or None
        Geodetic latitude and longitude of the world origin, degrees: the planning plane is the
        azimuthal equidistant projection about it (None for samples made by hand on a flat world).
    schedule : Schedule or None
        The vehicle's arrival schedule, when its mission gives one
        (:class:`rosefly.sim.missions.arrival_control.Schedule`).
    signature : Signature or None
        The vehicle's radar cross-section by aspect (:mod:`rosefly.guidance.signature`): its own, or
        1 m^2 from every aspect when the scenario declares signatures or detectors but not this
        vehicle's; None when the scenario declares neither.
    detectors : tuple of Detector or None
        Each threat's detector (None for a threat without one), in the order of ``threats``; empty
        when no threat has one.
    terrain : Terrain or None
        The ground under the scenario (its ``[terrain]``), on the planning plane; None: no terrain.
    refraction : float
        The effective-Earth factor of the threats' line of sight over ``terrain`` (4/3).
    visibility : Gate or None
        The vehicle's one gate of which threats see it at each tick (a
        :class:`rosefly.sim.meters.visibility.Visibility`: switched on and in line of sight), shared by
        its exposure, detection and visibility meters; None when the scenario has neither terrain nor a
        pop-up threat (every threat sees the vehicle everywhere).
    """

    vehicle: str
    threats: tuple[Threat, ...]
    plan: Plan
    goal: tuple[float, float]
    altitude: float
    airspeed: float
    tick: float
    origin: tuple[float, float] | None = None
    schedule: Schedule | None = None
    signature: Signature | None = None
    detectors: tuple[Detector | None, ...] = ()
    terrain: Terrain | None = None
    refraction: float = STANDARD_REFRACTION
    visibility: Gate | None = None


@runtime_checkable
class Meter(Protocol):
    """A plug-in of the flight loop that measures one vehicle's flight.

    Attributes
    ----------
    columns : tuple of str
        Its log columns (lower-case names; none may repeat another meter's or the loop's).
    """

    columns: tuple[str, ...]

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Take a block of ticks (the blocks come in time order, each after the last); returns each of
        :attr:`columns` for the block's ticks (arrays of its length, or a constant for all)."""
        ...

    def report(self) -> dict[str, float]:
        """Its fields of the vehicle's report, over every sample so far."""
        ...


MeterFactory = Callable[[MeterContext], Meter]
"""Makes a vehicle's meter: ``factory(context) -> Meter``."""


class NullMeter:
    """A meter that records nothing: what a meter factory returns for a vehicle it does not apply to,
    so that such a flight's log and report are unchanged."""

    columns: tuple[str, ...] = ()

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Nothing to meter: no columns."""
        return {}

    def report(self) -> dict[str, float]:
        """No fields."""
        return {}
