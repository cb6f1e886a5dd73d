"""The scenario model: what a loaded scenario is, as frozen dataclasses in SI units.

Files hold degrees and tables (:mod:`rosefly.sim.scenario.file_format`); a loaded :class:`Scenario` holds
radians, metres, m/s, s and Hz. The model knows no file format, no checks and no mission: a mission is a
:class:`MissionSpec` (the missions themselves live in :mod:`rosefly.sim.missions`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from rosefly import guidance
from rosefly.aircraft.errors import PicklableError
from rosefly.guidance.detection import Detector
from rosefly.guidance.geometry import Wind as GeometryWind
from rosefly.guidance.signature import Signature
from rosefly.guidance.terrain import Terrain

from ..dispersions import Dispersions

__all__ = ["ScenarioError", "TerrainSpec", "PlanOptions", "VehicleSpec", "Wind", "RunOptions", "Scenario", "MissionSpec",
           "DEFAULT_AIRCRAFT", "DEFAULT_MAX_BANK_DEG", "DEFAULT_TIMEOUT", "DEFAULT_CAPTURE_RADIUS", "DEFAULT_DT",
           "DEFAULT_GUIDANCE_RATE", "Appearance", "MAX_REFINEMENTS"]

DEFAULT_AIRCRAFT = "c172x"
DEFAULT_MAX_BANK_DEG = 30.0
DEFAULT_TIMEOUT = 1800.0  # s
DEFAULT_CAPTURE_RADIUS = 150.0  # m
DEFAULT_DT = 1.0 / 120.0  # s
DEFAULT_GUIDANCE_RATE = 5.0  # Hz: flights as accurate as at 10 Hz, at half the guidance and logging cost


class ScenarioError(PicklableError, ValueError):
    """A scenario file that cannot be flown as written.

    Parameters
    ----------
    source : str
        The file, or the label of a scenario parsed from a string.
    field : str or None
        Path of the offending field, or None for errors of the whole file.
    reason : str
        What is wrong and what is allowed.

    Attributes
    ----------
    source : str
        The file (or the ``source`` label given to :func:`parse_scenario`).
    field : str or None
        Path of the offending field, e.g. ``"vehicles[1].plan.max_length"``; None for errors of the
        whole file (missing file, TOML syntax).
    reason : str
        What is wrong and what is allowed, without the file and field prefix.
    """

    def __init__(self, source: str, field: str | None, reason: str) -> None:
        self.source = source
        self.field = field
        self.reason = reason
        super().__init__(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")


@dataclass(frozen=True)
class PlanOptions:
    """How a vehicle's path is planned (the keyword arguments of :func:`rosefly.guidance.plan`).

    Attributes
    ----------
    method : str
        One of :data:`rosefly.guidance.METHODS`: ``"auto"``, ``"closed-form"``, ``"constrained"``, ``"direct"``, ``"minimax"``.
    max_length : float or None
        Fuel limit: the path is no longer than this, m.
    length : float or None
        Exact path length, m.
    max_range : float or None
        Keep-in: the path stays within this distance of every threat, m.
    length_weight : float or None
        Exposure per metre of path added to the cost (``min integral (G + w) ds``).
    step : float or None
        The minimax planner's re-planning step, m (its option ``step``; default 1/50 of the
        start-goal distance).
    replan_period : float or None
        A re-planning flight's period, s: it re-plans every this many seconds as well as at its
        events (:mod:`rosefly.sim.missions.replanning`); None: at events only.
    """

    method: str = "auto"
    max_length: float | None = None
    length: float | None = None
    max_range: float | None = None
    length_weight: float | None = None
    step: float | None = None
    replan_period: float | None = None

    def options(self) -> dict[str, Any]:
        """The planner options given (``options`` of :func:`rosefly.guidance.plan`)."""
        return {} if self.step is None else {"step": self.step}

    def kwargs(self) -> dict[str, Any]:
        """Keyword arguments for :func:`rosefly.guidance.plan`."""
        return {"method": self.method, "max_length": self.max_length, "length": self.length,
                "max_range": self.max_range, "length_weight": self.length_weight, "options": self.options()}


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of a scenario.

    Attributes
    ----------
    name : str
        Unique within the scenario; letters, digits, ``_`` and ``-`` only (used in file and topic names).
    aircraft : str
        JSBSim model name, e.g. ``"c172x"`` (checked by the aircraft package when flown).
    start, goal : tuple of float
        East/north positions in the scenario's local frame, m. With a goal curve, ``goal`` is the
        curve's nearest point to the start: what the load's checks (clearance, extent, terrain) look
        at; the plan ends at the curve's best point instead.
    altitude : float
        Altitude above sea level, m: held for the whole flight, or, with ``above_ground``, the start's
        (the terrain under the start plus ``above_ground``).
    speed : float
        True airspeed, m/s.
    max_bank : float
        Bank-angle limit, rad, in (0, 60 deg].
    heading : float or None
        Initial true heading, rad clockwise from north in (-pi, pi]; None means the planned
        departure course.
    plan : PlanOptions
    signature : Signature or None
        Its radar cross-section by aspect (:mod:`rosefly.guidance.signature`), when the file gives
        one: the detection meter evaluates it in flight.
    goal_curve : guidance.GoalCurve or None
        A goal line (a border) or circle (``vehicles[i].goal_line`` / ``goal_circle``): the plan ends at
        its best point (Hebert Sec. 8.3, :func:`rosefly.guidance.plan` with the curve) and the flight
        when the vehicle crosses it. None: the goal is the point ``goal``.
    above_ground : float or None
        Terrain following: the height held above the terrain ahead, m (the scenario's ``[terrain]``); None:
        ``altitude`` above sea level is held.
    """

    name: str
    aircraft: str
    start: tuple[float, float]
    goal: tuple[float, float]
    altitude: float
    speed: float
    max_bank: float
    heading: float | None
    plan: PlanOptions
    signature: Signature | None = None
    goal_curve: guidance.GoalCurve | None = None
    above_ground: float | None = None

    @property
    def goal_field(self) -> str:
        """The file's name for the goal: ``"goal"``, ``"goal_line"`` or ``"goal_circle"``."""
        if self.goal_curve is None:
            return "goal"
        return "goal_line" if isinstance(self.goal_curve, guidance.GoalLine) else "goal_circle"


@dataclass(frozen=True)
class TerrainSpec:
    """The ground under a scenario (its ``[terrain]`` table).

    Attributes
    ----------
    terrain : Terrain
        The elevation grid on the planning plane about the world origin, m above sea level.
    refraction : float
        Effective-Earth factor ``k`` of the threats' line of sight (4/3: standard radar refraction).
    min_clearance : float
        Least height above the terrain of every start and goal and of an ``altitude`` vehicle's planned
        path, and least ``above_ground``, m.
    source : str
        The file's ``terrain.source`` (a sample name or a path as written).
    planning : str
        ``"blind"``: vehicles are planned over open ground; ``"aware"``: knowing what the terrain hides
        at each vehicle's altitude (``terrain.planning``).
    """

    terrain: Terrain
    refraction: float
    min_clearance: float
    source: str
    planning: str = "blind"

    @property
    def aware(self) -> bool:
        """Whether the vehicles are planned knowing what the terrain hides."""
        return self.planning == "aware"


@dataclass(frozen=True)
class Wind:
    """A steady, uniform wind.

    Attributes
    ----------
    from_direction : float
        True direction the wind blows from, rad clockwise from north in (-pi, pi].
    speed : float
        Wind speed, m/s (0 for calm air).
    """

    from_direction: float = 0.0
    speed: float = 0.0

    @property
    def east(self) -> float:
        """East component of the velocity of the air (the direction it blows towards), m/s."""
        return -self.speed * math.sin(self.from_direction)

    @property
    def north(self) -> float:
        """North component of the velocity of the air (the direction it blows towards), m/s."""
        return -self.speed * math.cos(self.from_direction)

    @property
    def velocity(self) -> GeometryWind:
        """The velocity of the air as :class:`rosefly.guidance.geometry.Wind` (what kinematics take), m/s."""
        return GeometryWind(self.east, self.north)


@dataclass(frozen=True)
class RunOptions:
    """How a scenario is flown.

    Attributes
    ----------
    timeout : float
        Simulated time after which a flight is stopped, s.
    capture_radius : float
        A vehicle has arrived when it is within this horizontal distance of its goal, m.
    guidance_law : str
        ``"feedback"`` (the optimal feedback law) or ``"open-loop"`` (fly the planned course profile).
    dt : float
        JSBSim integration step, s.
    guidance_rate : float
        Rate at which the guidance law runs and flights are logged, Hz.
    check_feasibility : bool
        Whether the load checked that every start lies in the measured envelope and every plan can
        be flown within the timeout (False: a scenario written to see a flight fail or time out).
    map : bool
        Whether the flight log also holds the map layers (the plans, threats and exposure-rate rings as
        ``foxglove.GeoJSON`` messages, :func:`rosefly.sim.exports.map_layers.map_layers`).
    """

    timeout: float = DEFAULT_TIMEOUT
    capture_radius: float = DEFAULT_CAPTURE_RADIUS
    guidance_law: str = "feedback"
    dt: float = DEFAULT_DT
    guidance_rate: float = DEFAULT_GUIDANCE_RATE
    check_feasibility: bool = True
    map: bool = False

    @property
    def fdm_rate(self) -> float:
        """JSBSim step rate, Hz."""
        return 1.0 / self.dt

    @property
    def steps_per_guidance(self) -> int:
        """Whole number of JSBSim steps between two guidance updates (validated at load)."""
        return max(1, round(1.0 / (self.dt * self.guidance_rate)))


MAX_REFINEMENTS = 6
"""Most halvings of a threat's position error (``refines_within``): 1/64 of the take-off error, a few
metres for the errors of a few hundred metres tried; a close pass re-plans no more after that."""


@dataclass(frozen=True)
class Appearance:
    """When the planner learns of a threat, and where it is told the threat is.

    Attributes
    ----------
    at : float or None
        It switches on at this flight time, s (``appears_at``); None: not by time.
    within : float or None
        It switches on when a vehicle comes within this horizontal distance of its true position, m
        (``appears_within``); None: not by range.
    known : tuple of float or None
        East/north position the planner is told, m (``known_position``); None: the true position.
    refines_within : float or None
        With ``known``: the estimate's error halves when a vehicle comes within this distance of the
        true position, m, and again at every halving of that distance (:meth:`refinements`); None:
        the known position stays as told.
    """

    at: float | None = None
    within: float | None = None
    known: tuple[float, float] | None = None
    refines_within: float | None = None

    def refinements(self, distance: float) -> int:
        """How many times the estimate's error has halved at ``distance`` (m) from the true position.

        0 beyond ``refines_within``, then ``1 + floor(log2(refines_within / distance))``: the
        error is ``2**-k`` of the take-off one, where ``k`` is this count (at most :data:`MAX_REFINEMENTS`).
        """
        if self.refines_within is None or distance > self.refines_within:
            return 0
        if distance <= self.refines_within * 2.0 ** -MAX_REFINEMENTS:
            return MAX_REFINEMENTS
        return min(MAX_REFINEMENTS, 1 + math.floor(math.log2(self.refines_within / distance)))

    def estimate(self, threat: guidance.Threat, refinements: int) -> guidance.Threat:
        """The threat as the planner is told it after ``refinements`` halvings of the error of ``known``.

        ``threat`` is the true one; its position moves from ``known`` toward it, the error ``2**-k``
        of the take-off one (the same object when there is no known position).
        """
        if self.known is None:
            return threat
        f = 2.0 ** -refinements
        return dataclasses.replace(threat, east=threat.east + f * (self.known[0] - threat.east),
                                   north=threat.north + f * (self.known[1] - threat.north))

    @property
    def pops_up(self) -> bool:
        """Whether the threat is unknown at take-off (it carries ``appears_at`` or ``appears_within``)."""
        return self.at is not None or self.within is not None

    def planned(self, threat: guidance.Threat) -> guidance.Threat:
        """The threat as the planner is told it: at its known position (the same object without one)."""
        if self.known is None:
            return threat
        return dataclasses.replace(threat, east=self.known[0], north=self.known[1])

    def appeared(self, time: float, east: float, north: float, threat: guidance.Threat) -> bool:
        """Whether the threat (its true position) has switched on for a vehicle at ``east``, ``north`` (m) at
        ``time`` (s): from then on the planner knows it."""
        if self.at is not None and time >= self.at:
            return True
        return self.within is not None and math.hypot(east - threat.east, north - threat.north) <= self.within


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    path : Path or None
        The file it was loaded from; None for :func:`parse_scenario` of a string.
    text : str
        The TOML text as written (logged with every flight).
    name : str
        Scenario name (letters, digits, ``_`` and ``-``).
    description : str
        Free text; empty when not given.
    origin_lat, origin_lon : float
        Geodetic position of the local east-north-up origin, deg.
    threats : tuple of guidance.Threat
        :class:`rosefly.guidance.Radar` / :class:`rosefly.guidance.PassiveSensor`, positions in m, with ``up`` (m above
        sea level) and ``power`` set.
    vehicles : tuple of VehicleSpec
    wind : Wind
    run : RunOptions
    source : str
        The label used in error messages: the file path, or the ``source`` given to :func:`parse_scenario`.
    mission : MissionSpec or None
        The scenario's mission, from its mission table (``[rendezvous]``, ``[classification]`` or a
        registered one; :mod:`rosefly.sim.missions`); None: every vehicle flies its own problem
        (:class:`rosefly.sim.missions.transit.Transit`).
    dispersions : Dispersions or None
        The ``[dispersions]`` of a campaign (:mod:`rosefly.sim.dispersions`); None for a single flight.
    detectors : tuple of Detector or None
        Each threat's detector (its ``detection`` table; None for a threat without one), in the order
        of ``threats``; empty when no threat has one.
    appearances : tuple of Appearance
        Each threat's appearance (``appears_at``, ``appears_within``, ``known_position``), in the order
        of ``threats``; empty when no threat has one (every threat known, where it is, from take-off).
    terrain : TerrainSpec or None
        The ground under the scenario (its ``[terrain]`` table); None: no terrain (nothing hides a vehicle).
    """

    path: Path | None
    text: str
    name: str
    description: str
    origin_lat: float
    origin_lon: float
    threats: tuple[guidance.Threat, ...]
    vehicles: tuple[VehicleSpec, ...]
    wind: Wind
    run: RunOptions
    source: str = "<string>"
    mission: MissionSpec | None = None
    dispersions: Dispersions | None = None
    detectors: tuple[Detector | None, ...] = ()
    appearances: tuple[Appearance, ...] = ()
    terrain: TerrainSpec | None = None


# --- the file format, declared once ---------------------------------------------------------------
# Each table of the file is a struct; unknown keys are errors. scenarios/FORMAT.md documents these


@runtime_checkable
class MissionSpec(Protocol):
    """A scenario's mission, as its mission table made it (:mod:`rosefly.sim.missions`).

    Attributes
    ----------
    name : str
        The mission's name: the table that declares it in a scenario file (``"rendezvous"``).
    plans_own_paths : bool
        True when the mission plans paths other than each vehicle's start-goal problem (then the
        load does not bound the start-goal plan's flight time: the mission checks its own).
    """

    name: str
    plans_own_paths: bool

    def plan(self, scenario: "Scenario") -> "Sequence[Any]":
        """One :class:`rosefly.sim.missions.VehicleTask` per vehicle of ``scenario``, in order."""
