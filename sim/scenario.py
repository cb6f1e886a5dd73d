"""Scenario files: a TOML scenario decoded into typed structs, checked, and given as frozen dataclasses in SI units.

A scenario names the threats, the vehicles (each with a start, a goal, flight conditions and
planner options), the wind and the run options. The file format is declared once, below, as
msgspec structs (:class:`ScenarioFile` and the tables under it) carrying every field's type,
range, default, unit and description; ``scenarios/scenario.schema.json`` is exported from them
(:mod:`rosefly.sim.export_schemas`) and ``scenarios/FORMAT.md`` documents them for users (a test keeps the
three in step). Decoding rejects unknown keys, missing keys, wrong types and out-of-range values;
the checks that span several fields (a goal beyond the capture radius, a guidance rate that divides
the JSBSim rate and is fast enough for the aircraft's turns, a guidance law that flies the plan, a
plan that can arrive before the timeout), the aircraft's envelope (as measured by flying it,
``aircraft/envelope_table.py``) and the well-posedness of each planning problem run after decoding. Every error is a :class:`ScenarioError` whose message names the file, the field
(a path such as ``vehicles[1].plan.max_length``) and what is allowed.

Files hold degrees (latitude, longitude, bank, heading, wind direction); the dataclasses hold
radians. Distances are metres, speeds m/s, times s, rates Hz.
"""

import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import msgspec

from rosefly import aircraft
from rosefly import guidance
from rosefly.aircraft.envelope import measured_problems
from rosefly.guidance.planners.closed_form_plan import accepts as closed_form_accepts
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.planners import check_options, planner as planner_entry
from rosefly.guidance.laws import FOLLOWER
from rosefly.guidance.registry import LiveNames

from rosefly.guidance.numerics.blas_threads import single_blas_thread
from .dispersions import DispersionError, Dispersions, DispersionsTable, dispersions_of
from .file_schema import FieldError, FileStruct, decode, number, part, text
from .rendezvous_spec import RendezvousSpec, RendezvousTable, check_rendezvous, rendezvous_spec

# No `from __future__ import annotations` here: the file format's annotations are evaluated when
# its classes are made, so that a field's metadata can use the names of this module.

__all__ = [
    "ScenarioError",
    "PlanOptions",
    "VehicleSpec",
    "Wind",
    "ClassificationSpec",
    "RunOptions",
    "Scenario",
    "ScenarioFile",
    "GUIDANCE_LAWS",
    "THREAT_KINDS",
    "load_scenario",
    "parse_scenario",
    "find_scenarios",
    "plan_vehicle",
    "plan_scenario",
]

GUIDANCE_LAWS: Sequence[str] = LiveNames(lambda: (*guidance.LAW_NAMES, FOLLOWER))
"""Values accepted for ``run.guidance_law`` (read when a file is loaded: registered laws count), the
path follower last."""

OPEN_LOOP_LAWS = ("open-loop",)
"""The built-in laws that fly closed-form plans only and have no stand-in for a polyline: a file that
names one for a polyline plan is an error. ("feedback" asks for closed-loop guidance: the optimal
feedback heading law for a closed-form plan, the path follower, a feedback law on the path, for a
polyline.)"""
POLYLINE_PLANNERS = ("constrained", "direct")
"""The built-in planners whose plans are polylines (flown by the path follower only)."""

MIN_GUIDANCE_TICKS_PER_QUARTER_TURN = 4
"""Guidance updates at least this many times in the time a vehicle takes to turn 90 deg at its
bank limit: between two updates the inner loops hold the last turn-rate command, so the heading
may move by up to 90 / 4 = 22.5 deg unobserved (the course error the feedback laws and the path
follower correct is then at most of that order, not a whole turn)."""

THREAT_KINDS: dict[str, type[guidance.Threat]] = {"radar": guidance.Radar, "passive": guidance.PassiveSensor}
"""Values accepted for ``threats[i].kind`` and the threat class each one builds."""

# Limits on values, used by the file format below (FORMAT.md documents them; tests keep it in step).
_MAX_COORDINATE = 1.0e6  # m: a sanity bound of the file format; the real limit is _check_extent's
_ALTITUDE_RANGE = (100.0, 20_000.0)  # m above sea level
_THREAT_UP_RANGE = (-500.0, 20_000.0)  # m above sea level
_MAX_SPEED = 1000.0  # m/s true airspeed
_MAX_WIND = 100.0  # m/s
_MAX_BANK_DEG = 60.0
_MAX_LENGTH = 1.0e7  # m: bound of the planner's length options
_CLEARANCE = 1.0  # m: start and goal must be farther than this from every threat
# The whole value: `$` also matches before a final newline (in Python and in editors' regexes), hence (?!\n).
_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$(?!\n)"
_NAME_RULE = "1 to 64 letters, digits, '_' or '-', starting with a letter or digit"
# 1 / (dt * guidance_rate) must be a whole number of FDM steps to this relative tolerance.
_STEP_TOLERANCE = 1.0e-3

_DEFAULT_AIRCRAFT = "c172x"
_DEFAULT_MAX_BANK_DEG = 30.0
_DEFAULT_TIMEOUT = 1800.0
_DEFAULT_CAPTURE_RADIUS = 150.0
_DEFAULT_DT = 1.0 / 120.0
_DEFAULT_GUIDANCE_RATE = 5.0  # Hz: flights as accurate as at 10 Hz, at half the guidance and logging cost


class ScenarioError(ValueError):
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
    """

    method: str = "auto"
    max_length: float | None = None
    length: float | None = None
    max_range: float | None = None
    length_weight: float | None = None
    step: float | None = None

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
        East/north positions in the scenario's local frame, m.
    altitude : float
        Altitude above sea level, m.
    speed : float
        True airspeed, m/s.
    max_bank : float
        Bank-angle limit, rad, in (0, 60 deg].
    heading : float or None
        Initial true heading, rad clockwise from north in (-pi, pi]; None means the planned
        departure course.
    plan : PlanOptions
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


@dataclass(frozen=True)
class ClassificationSpec:
    """A classification mission (Hebert ch. VII): every vehicle looks at the target, then flies to its goal.

    Attributes
    ----------
    target : tuple of float
        East/north of the target, m.
    a, b : float
        Target sides, m: ``a`` seen face-on looking along its axis, ``b`` broadside.
    heading : float
        Direction of the target's axis, rad clockwise from north.
    look_range : float
        Distance from the vehicle to the centre of its sensor footprint, m.
    footprint_radius : float
        Radius of the footprint, m.
    run_in : float
        Straight flown before the look circle, m.
    looks : int
        Looks of a vehicle flying alone (several vehicles look once each).
    model : str
        The two-look model that sets the change of aspect: ``"transcript"`` or ``"piecewise"``.
    turn_radius_margin : float
        Planning turn radius over the aircraft's minimum turn radius at its speed and bank limit.
    """

    target: tuple[float, float]
    a: float
    b: float
    heading: float
    look_range: float
    footprint_radius: float
    run_in: float = 0.0
    looks: int = 2
    model: str = "transcript"
    turn_radius_margin: float = 1.25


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
    """

    timeout: float = _DEFAULT_TIMEOUT
    capture_radius: float = _DEFAULT_CAPTURE_RADIUS
    guidance_law: str = "feedback"
    dt: float = _DEFAULT_DT
    guidance_rate: float = _DEFAULT_GUIDANCE_RATE
    check_feasibility: bool = True

    @property
    def fdm_rate(self) -> float:
        """JSBSim step rate, Hz."""
        return 1.0 / self.dt

    @property
    def steps_per_guidance(self) -> int:
        """Whole number of JSBSim steps between two guidance updates (validated at load)."""
        return max(1, round(1.0 / (self.dt * self.guidance_rate)))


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
    classification : ClassificationSpec or None
        The classification mission, when the file has a ``[classification]`` table: then every vehicle
        flies the minimum-time looks of :mod:`rosefly.sim.classification` instead of its planner.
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
    rendezvous: RendezvousSpec | None = None  # an isochronous rendezvous (sim.rendezvous_spec); None without
    classification: ClassificationSpec | None = None
    dispersions: Dispersions | None = None
    """The ``[dispersions]`` of a campaign (:mod:`rosefly.sim.dispersions`); None for a single flight."""


# --- the file format, declared once ---------------------------------------------------------------
# Each table of the file is a struct; unknown keys are errors. scenarios/FORMAT.md documents these
# fields (tests/test_schema.py checks every path, default and range against it) and
# scenarios/scenario.schema.json is exported from them.

_COORDINATE = {"ge": -_MAX_COORDINATE, "le": _MAX_COORDINATE}
_DIRECTION = {"ge": 0.0, "le": 360.0}
_PLAN_LENGTH = {"gt": 0.0, "le": _MAX_LENGTH}


class Origin(FileStruct, kw_only=True):
    """The geodetic position of the local frame's origin."""

    lat: Annotated[float, number("deg", "Geodetic latitude", ge=-90.0, le=90.0)]
    lon: Annotated[float, number("deg", "Longitude, east positive", ge=-180.0, le=180.0)]


class World(FileStruct, kw_only=True):
    """Where the local east-north-up frame lies on the Earth."""

    origin: Annotated[Origin, part("the frame origin { lat, lon } in deg",
                                   "Origin of the azimuthal equidistant projection; threats, starts and goals must lie within "
                                   "250 km of it with a radar, 440 km with passive sensors only")]


class ThreatTable(FileStruct, kw_only=True):
    """A radar or passive sensor; planning uses its horizontal position only."""

    kind: Annotated[str, text("the threat kind", "'radar' (exposure rate power / r^4) or 'passive' (rate power / r^2)",
                              choices=lambda: tuple(THREAT_KINDS))]
    east: Annotated[float, number("m", "East position of the threat", **_COORDINATE)]
    north: Annotated[float, number("m", "North position of the threat", **_COORDINATE)]
    up: Annotated[float, number("m above sea level", "Height of the threat, for the slant range metered in flight",
                                ge=_THREAT_UP_RANGE[0], le=_THREAT_UP_RANGE[1])] = 0.0
    power: Annotated[float, number("(exposure-rate scale)", "Exposure rate at unit range", gt=0.0)] = 1.0


class Point(FileStruct, kw_only=True):
    """A horizontal position in the local frame."""

    east: Annotated[float, number("m", "East coordinate", **_COORDINATE)]
    north: Annotated[float, number("m", "North coordinate", **_COORDINATE)]


class PlanTable(FileStruct, kw_only=True):
    """How a vehicle's path is planned: the options of guidance.plan."""

    method: Annotated[str, text("the planner", "The planner; 'auto' picks one for the problem",
                                choices=lambda: guidance.METHODS)] = "auto"
    max_length: Annotated[float, number("m", "Fuel limit: the path is no longer than this; at least the start-goal "
                                        "distance", **_PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    length: Annotated[float, number("m", "Exact path length (arrival time x speed); not together with max_length",
                                    **_PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    max_range: Annotated[float, number("m", "Keep-in: the path stays within this distance of every threat",
                                       **_PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    length_weight: Annotated[float, number("exposure per m", "Weight on length: minimise exposure + length_weight "
                                           "x length (time-weighted exposure at constant speed)",
                                           gt=0.0)] | msgspec.UnsetType = msgspec.UNSET
    step: Annotated[float, number("m", "method 'minimax' only: its re-planning step (default 1/50 of the start-goal "
                                  "distance)", **_PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET


_MODELS = sorted(aircraft.SUPPORTED_MODELS)  # named before VehicleTable, whose field `aircraft` hides the package
_HEADING_RULE = 'a true heading in [0, 360] deg, or "plan" for the planned departure course'
_Heading = Annotated[float, number("deg", "Initial true heading, clockwise from north", **_DIRECTION)]


class VehicleTable(FileStruct, kw_only=True):
    """One vehicle: all vehicles of a scenario fly at the same time against the same threats."""

    name: Annotated[str, text(f"a vehicle name of {_NAME_RULE}",
                              f"Vehicle name, unique within the file (used in log file and topic names): {_NAME_RULE}",
                              pattern=_NAME_PATTERN)]
    aircraft: Annotated[str, text("a JSBSim aircraft model name such as 'c172x'",
                                  "A supported JSBSim model (with tuned inner loops)", pattern=r"\S",
                                  examples=_MODELS)] = _DEFAULT_AIRCRAFT
    start: Annotated[Point, part("the start position { east, north } in m", "Start position in the local frame, m")]
    goal: Annotated[Point, part("the goal position { east, north } in m", "Goal position in the local frame, m")]
    altitude: Annotated[float, number("m above sea level", "Altitude, held for the whole flight; within the model's "
                                      "envelope", ge=_ALTITUDE_RANGE[0], le=_ALTITUDE_RANGE[1])]
    speed: Annotated[float, number("m/s true airspeed", "True airspeed, held for the whole flight; within the "
                                   "model's envelope", gt=0.0, le=_MAX_SPEED)]
    max_bank: Annotated[float, number("deg", "Bank-angle limit of the inner loop", gt=0.0,
                                      le=_MAX_BANK_DEG)] = _DEFAULT_MAX_BANK_DEG
    heading: Annotated[_Heading | Literal["plan"], part(_HEADING_RULE, "Initial true heading in deg, or 'plan' for "
                                                        "the planned departure course")] = "plan"
    plan: Annotated[PlanTable, part("the planner options", "How the path is planned")] = msgspec.field(
        default_factory=PlanTable)


class WindTable(FileStruct, kw_only=True):
    """A steady, uniform wind."""

    from_: Annotated[float, number("deg true (the direction it blows from)", "Direction the wind blows from, "
                                   "clockwise from north (270 is a westerly)", **_DIRECTION)] = msgspec.field(
        name="from")
    speed: Annotated[float, number("m/s", "Wind speed; below 0.8 x every vehicle's airspeed", ge=0.0, le=_MAX_WIND)]


class Environment(FileStruct, kw_only=True):
    """The air the vehicles fly in."""

    wind: Annotated[WindTable, part("the wind { from, speed }", "Steady wind; calm when absent")] = msgspec.field(
        default_factory=lambda: WindTable(from_=0.0, speed=0.0))


class RunTable(FileStruct, kw_only=True):
    """How the scenario is flown."""

    timeout: Annotated[float, number("s", "Simulated time after which a vehicle that has not arrived is stopped",
                                     gt=0.0)] = _DEFAULT_TIMEOUT
    capture_radius: Annotated[float, number("m", "A vehicle has arrived at its closest approach to the goal within "
                                            "this horizontal distance", gt=0.0)] = _DEFAULT_CAPTURE_RADIUS
    guidance_law: Annotated[str, text("the guidance law", "'feedback' (closed loop: the optimal feedback law for a "
                                      "closed-form plan, the path follower for a polyline), 'open-loop' (fly the "
                                      "planned course profile; closed-form plans only) or 'path-follower'",
                                      choices=lambda: GUIDANCE_LAWS)] = "feedback"
    dt: Annotated[float, number("s", "JSBSim integration step", ge=aircraft.MIN_DT, le=aircraft.MAX_DT)] = _DEFAULT_DT
    guidance_rate: Annotated[float, number("Hz", "How often the guidance law runs and the flight is logged; "
                                           "1 / (dt x rate) must be a whole number of steps, at least "
                                           f"{MIN_GUIDANCE_TICKS_PER_QUARTER_TURN} updates in the time each vehicle "
                                           "turns 90 deg at its bank limit, and at least one per timeout",
                                           gt=0.0)] = _DEFAULT_GUIDANCE_RATE
    check_feasibility: Annotated[bool, part("true or false", "false: fly even a start outside the measured "
                                            "envelope or a plan longer than the timeout allows (to see a flight "
                                            "fail or time out)")] = True


class TargetTable(FileStruct, kw_only=True):
    """The rectangular target of a classification mission."""

    east: Annotated[float, number("m", "East coordinate of the target", **_COORDINATE)]
    north: Annotated[float, number("m", "North coordinate of the target", **_COORDINATE)]
    a: Annotated[float, number("m", "Side seen face-on when looking along the target's axis", gt=0.0, le=10000.0)]
    b: Annotated[float, number("m", "Side seen broadside (along the axis)", gt=0.0, le=10000.0)]
    heading: Annotated[float, number("deg", "Direction of the target's axis, clockwise from north",
                                     **_DIRECTION)] = 0.0


class ClassificationTable(FileStruct, kw_only=True):
    """A classification mission: every vehicle looks at the target in least time, then flies to its goal."""

    target: Annotated[TargetTable, part("the target table", "The target { east, north, a, b, heading }")]
    look_range: Annotated[float, number("m", "Distance from the vehicle to the centre of its sensor footprint",
                                        gt=0.0, le=100000.0)]
    footprint_radius: Annotated[float, number("m", "Radius of the circular sensor footprint", gt=0.0,
                                              le=100000.0)]
    run_in: Annotated[float, number("m", "Straight flown on the approach line before the look circle (the "
                                    "entry is planned at look_range + footprint_radius + run_in), so that the "
                                    "path follower has settled before the look", ge=0.0, le=100000.0)] = 0.0
    looks: Annotated[int, part("a whole number in [1, 6]", "Looks of a vehicle flying alone, each Delta* in aspect "
                               "from the last; several vehicles look once each", ge=1, le=6)] = 2
    model: Annotated[str, text("the two-look model", "The model of Sec. 7.3 that sets Delta*: 'transcript' "
                               "(Eq. 7.8) or 'piecewise' (Eq. 7.1 in every quadrant)",
                               choices=lambda: ("transcript", "piecewise"))] = "transcript"
    turn_radius_margin: Annotated[float, number("(factor)", "Planning turn radius over the aircraft's minimum "
                                                "turn radius at its speed and bank limit (bank left for the wind "
                                                "and the path follower)", ge=1.0, le=5.0)] = 1.25


class ScenarioFile(FileStruct, kw_only=True):
    """A rosefly scenario: threats, vehicles, wind and run options."""

    name: Annotated[str, text(f"a scenario name of {_NAME_RULE}", f"Scenario name (used in file names): {_NAME_RULE}",
                              pattern=_NAME_PATTERN)]
    description: Annotated[str, part("a string", "Free text")] = ""
    world: Annotated[World, part("the [world] table", "Where the local frame lies on the Earth")]
    threats: Annotated[list[ThreatTable], part("a threat", "The threats, one [[threats]] table each", min_length=1)]
    vehicles: Annotated[list[VehicleTable], part("a vehicle", "The vehicles, one [[vehicles]] table each",
                                                 min_length=1)]
    environment: Annotated[Environment, part("the [environment] table", "The air; calm when absent")] = (
        msgspec.field(default_factory=Environment))
    run: Annotated[RunTable, part("the [run] table", "How the scenario is flown; all defaults when absent")] = (
        msgspec.field(default_factory=RunTable))
    rendezvous: Annotated[RendezvousTable, part("the [rendezvous] table", "An isochronous rendezvous of some of the "
                                                "vehicles; none when absent")] | msgspec.UnsetType = msgspec.UNSET
    classification: Annotated[ClassificationTable, part("the [classification] table",
                                                        "A target classification mission; none when absent")] | (
        msgspec.UnsetType) = msgspec.UNSET
    dispersions: Annotated[DispersionsTable, part("the [dispersions] table", "A Monte Carlo campaign of the "
                                                  "scenario (rosefly campaign); ignored by fly and batch")] | \
        msgspec.UnsetType = msgspec.UNSET


# --- from the file's tables to SI -----------------------------------------------------------------

def _optional(value: float | msgspec.UnsetType) -> float | None:
    return None if isinstance(value, msgspec.UnsetType) else value


def _vehicle(v: VehicleTable) -> VehicleSpec:
    p = v.plan
    heading = None if v.heading == "plan" else wrap_angle(math.radians(v.heading))
    return VehicleSpec(name=v.name, aircraft=v.aircraft, start=(v.start.east, v.start.north),
                       goal=(v.goal.east, v.goal.north), altitude=v.altitude, speed=v.speed,
                       max_bank=math.radians(v.max_bank), heading=heading,
                       plan=PlanOptions(method=p.method, max_length=_optional(p.max_length),
                                        length=_optional(p.length), max_range=_optional(p.max_range),
                                        length_weight=_optional(p.length_weight), step=_optional(p.step)))


def _run(r: RunTable) -> RunOptions:
    return RunOptions(timeout=r.timeout, capture_radius=r.capture_radius, guidance_law=r.guidance_law, dt=r.dt,
                      guidance_rate=r.guidance_rate, check_feasibility=r.check_feasibility)


# --- checks that span several fields --------------------------------------------------------------

def _check_names(source: str, vehicles: Sequence[VehicleSpec]) -> None:
    """Vehicle names are unique (they name log files and topics)."""
    seen: dict[str, int] = {}
    for i, v in enumerate(vehicles):
        if v.name in seen:
            raise ScenarioError(source, f"vehicles[{i}].name", f"{v.name!r} is already the name of "
                                f"vehicles[{seen[v.name]}]; allowed: a name unique within the scenario")
        seen[v.name] = i


def _check_rates(source: str, run: RunOptions) -> None:
    """The guidance law runs every whole number of JSBSim steps."""
    steps = 1.0 / (run.dt * run.guidance_rate)  # FDM steps per guidance update
    whole = round(steps)
    if whole < 1 or abs(steps - whole) > _STEP_TOLERANCE * whole:
        raise ScenarioError(source, "run.guidance_rate", f"{run.guidance_rate:g} Hz does not divide the JSBSim rate "
                            f"1/dt = {run.fdm_rate:.6g} Hz into a whole number of steps ({steps:.6g}); allowed: a "
                            f"rate 1/(dt * n) for a whole n >= 1, e.g. {run.fdm_rate / max(1, whole):.6g} Hz")


def _quarter_turn_time(v: VehicleSpec) -> float:
    """Time vehicle ``v`` takes to turn 90 deg at its bank limit (level coordinated turn), s."""
    return 0.5 * math.pi / aircraft.turn_limits(v.speed, v.max_bank).max_turn_rate


def _check_guidance_rate(source: str, run: RunOptions, vehicles: Sequence[VehicleSpec]) -> None:
    """Guidance often enough for the aircraft's turns, and its second update before the timeout.

    The first update is at t = 0, before the aircraft moves; the inner loops then hold its command
    until the next one, so the period bounds how far a vehicle turns unobserved.
    """
    period = 1.0 / run.guidance_rate
    quickest = min(range(len(vehicles)), key=lambda i: _quarter_turn_time(vehicles[i]))
    v = vehicles[quickest]
    quarter = _quarter_turn_time(v)
    lowest = max(MIN_GUIDANCE_TICKS_PER_QUARTER_TURN / quarter, 1.0 / run.timeout)  # Hz
    if run.guidance_rate >= lowest * (1.0 - 1e-9):
        return
    steps = max(1, math.floor(run.fdm_rate / lowest))  # the lowest valid rate at or above `lowest`
    if period > run.timeout:
        why = f"its period {period:.6g} s is longer than run.timeout = {run.timeout:g} s"
    else:
        why = (f"vehicle {v.name!r} ({v.aircraft} at {v.speed:g} m/s, {math.degrees(v.max_bank):g} deg bank) turns "
               f"90 deg in {quarter:.3g} s, and {period:.6g} s between updates leaves fewer than "
               f"{MIN_GUIDANCE_TICKS_PER_QUARTER_TURN} updates in such a turn")
    raise ScenarioError(source, "run.guidance_rate", f"{run.guidance_rate:g} Hz is too low: {why}; allowed: at "
                        f"least {lowest:.4g} Hz, e.g. {run.fdm_rate / steps:.6g} Hz")


def _check_end_points(source: str, i: int, v: VehicleSpec, threats: Sequence[guidance.Threat],
                      run: RunOptions) -> None:
    """Start and goal clear of every threat, and a goal the flight does not capture at once."""
    for key, point in (("start", v.start), ("goal", v.goal)):
        for j, threat in enumerate(threats):
            d = math.hypot(point[0] - threat.east, point[1] - threat.north)
            if d <= _CLEARANCE:
                raise ScenarioError(source, f"vehicles[{i}].{key}", f"({point[0]:g}, {point[1]:g}) m is {d:.3g} m "
                                    f"from the {threat.label} threats[{j}] at ({threat.east:g}, {threat.north:g}) m, "
                                    f"where the exposure is infinite; allowed: more than {_CLEARANCE:g} m "
                                    "(horizontally) from every threat")
    distance = math.dist(v.start, v.goal)
    if distance < _CLEARANCE:
        raise ScenarioError(source, f"vehicles[{i}].goal", f"the goal ({v.goal[0]:g}, {v.goal[1]:g}) m equals the "
                            f"start: nothing to plan; allowed: a goal more than {_CLEARANCE:g} m from the start")
    if distance <= run.capture_radius:
        raise ScenarioError(source, f"vehicles[{i}].goal", f"the goal is {distance:.6g} m from the start, within "
                            f"run.capture_radius = {run.capture_radius:g} m, so the flight would end at once; "
                            "allowed: a goal farther than the capture radius from the start")


# --- problems that no planner or flight can solve -------------------------------------------------

def _problem(v: VehicleSpec, threats: Sequence[guidance.Threat]) -> guidance.PlanningProblem:
    """The vehicle's planning problem (raises guidance.PlanningError naming a field of the problem)."""
    p = v.plan
    return guidance.PlanningProblem(v.start, v.goal, threats, max_length=p.max_length, length=p.length,
                                    max_range=p.max_range, length_weight=p.length_weight)


def _problem_field(i: int, field: str | None) -> str:
    """The scenario field of a field of vehicle ``i``'s planning problem (``PlanningError.field``)."""
    if field in ("start", "goal"):
        return f"vehicles[{i}].{field}"
    if field == "threats":
        return "threats"
    return f"vehicles[{i}].plan" + (f".{field}" if field else "")


def _reason(exc: guidance.PlanningError) -> str:
    """Guidance's message, with what the file may say instead where the remedy is a bound or an option."""
    message = str(exc).rstrip(".")
    if isinstance(exc, guidance.LengthBoundError):
        return f"{message}; allowed: {'>=' if exc.which == 'distance' else '<='} {exc.bound:.6g} m"
    if isinstance(exc, guidance.NoOptimalPathError):
        limit = 180.0 / (exc.exponent - 1)  # the existence limit the error was raised at, deg
        return (f"{message}; allowed: theta_f < {limit:.0f} deg, or plan.max_length, plan.length or plan.max_range (m), "
                "or plan.length_weight")
    return message


def _check_problem(source: str, i: int, v: VehicleSpec, threats: Sequence[guidance.Threat]) -> str:
    """Reject vehicle problems that no registered planner can solve as posed, before any flight.

    Whether a problem is well posed (existence theorems, length bounds, a keep-in range that excludes
    an end point, a planner that does not take it) is guidance's to say: it is asked, without a solve.
    """
    p = v.plan
    if p.max_length is not None and p.length is not None:
        raise ScenarioError(source, f"vehicles[{i}].plan", "both max_length and length are given; allowed: at most "
                            "one of them (max_length is a fuel limit, length an exact length)")
    try:
        name = guidance.check_problem(_problem(v, threats), p.method)
        check_options(planner_entry(name), p.options())
        return name
    except guidance.PlanningError as exc:
        raise ScenarioError(source, _problem_field(i, exc.field), _reason(exc)) from exc


def _check_law(source: str, run: RunOptions, vehicles: Sequence[VehicleSpec], planners: Sequence[str]) -> None:
    """An open-loop law is not asked to fly a polyline plan (the path follower would fly it instead).

    Only built-in planners and laws are judged (what a registered one flies is known after planning).
    """
    if run.guidance_law not in OPEN_LOOP_LAWS:
        return
    for v, name in zip(vehicles, planners):
        if name in POLYLINE_PLANNERS:
            raise ScenarioError(source, "run.guidance_law", f"{run.guidance_law!r} flies closed-form plans only, but "
                                f"vehicle {v.name!r} gets a {name!r} plan (a polyline); allowed: "
                                f"'feedback' or '{FOLLOWER}' (closed-loop; the open-loop law flies closed-form plans only)")


def _plan_length_bound(v: VehicleSpec, threats: Sequence[guidance.Threat], planner: str) -> tuple[float, str]:
    """A lower bound on the length of vehicle ``v``'s plan (m), and what it is.

    The closed form's length is :func:`rosefly.guidance.single_threat`'s (microseconds; the path
    itself is planned once, for the flight); an exact length is the length; otherwise the straight line from start
    to goal, which no plan is shorter than.
    """
    if planner == "closed-form":
        problem = _problem(v, threats)
        if closed_form_accepts(problem) is None:
            _, r0, rf, theta_f = problem.polar()
            return guidance.single_threat(r0, rf, theta_f, problem.threats[0].exponent).length, "the closed-form plan"
        # (not reached from load_scenario, whose problem check refuses such a vehicle first)
        return math.dist(v.start, v.goal), "the straight line from start to goal"
    if v.plan.length is not None:
        return v.plan.length, "plan.length"
    return math.dist(v.start, v.goal), "the straight line from start to goal"


def _check_flight_time(source: str, v: VehicleSpec, threats: Sequence[guidance.Threat], planner: str, wind: Wind,
                       run: RunOptions) -> None:
    """Reject a plan that cannot be flown within the timeout, even at the airspeed plus the whole wind.

    The flight ends within the capture radius of the goal, so that much of the plan may be left.
    """
    length, what = _plan_length_bound(v, threats, planner)
    shortest = max(0.0, length - run.capture_radius) / (v.speed + wind.speed)  # s
    if shortest > run.timeout:
        raise ScenarioError(source, "run.timeout", f"{run.timeout:g} s is too short for vehicle {v.name!r}: "
                            f"{what} is {length / 1000.0:.6g} km long, at least {shortest:.6g} s at "
                            f"{v.speed:g} m/s (+ {wind.speed:g} m/s wind); allowed: a timeout >= {shortest:.6g} s, "
                            f"or a shorter plan (plan.max_length, m), or check_feasibility = false")


_ENVELOPE_FIELDS = {"model": "{v}.aircraft", "altitude": "{v}.altitude", "airspeed": "{v}.speed",
                    "max_bank": "{v}.max_bank", "wind": "environment.wind.speed", "dt": "run.dt",
                    "origin_latitude": "world.origin.lat"}


def _check_aircraft(source: str, i: int, v: VehicleSpec, wind: Wind, run: RunOptions, origin_lat: float) -> None:
    """Reject starts the aircraft cannot fly, naming the field: the aircraft package's sanity envelope,
    then (unless ``run.check_feasibility`` is false) the envelope measured by flying the model."""
    problems = aircraft.setup_problems(v.aircraft, run.dt, origin_lat)
    if not problems:
        problems = aircraft.envelope_problems(v.aircraft, altitude=v.altitude, airspeed=v.speed,
                                              max_bank=v.max_bank, wind_speed=wind.speed)
    if not problems and run.check_feasibility:
        problems = measured_problems(v.aircraft, altitude=v.altitude, airspeed=v.speed, max_bank=v.max_bank)
    if problems:
        first = problems[0]
        raise ScenarioError(source, _ENVELOPE_FIELDS[first.quantity].format(v=f"vehicles[{i}]"),
                            f"{first.message} (vehicle {v.name!r})")


def _check_extent(source: str, threats: Sequence[guidance.Threat], vehicles: Sequence[VehicleSpec]) -> None:
    """Every threat, start and goal near enough to the origin for the planar exposure to hold to 0.1%
    (:func:`rosefly.aircraft.geodesy.planar_extent` of the largest range exponent among the threats)."""
    from rosefly.aircraft.geodesy import PLANAR_EXPOSURE_TOLERANCE, planar_extent

    exponent = max(t.exponent for t in threats)
    limit = planar_extent(exponent)
    points = [(f"threats[{j}]", (t.east, t.north)) for j, t in enumerate(threats)]
    points += [(f"vehicles[{i}].{key}", getattr(v, key)) for i, v in enumerate(vehicles) for key in ("start", "goal")]
    for field, (east, north) in points:
        distance = math.hypot(east, north)
        if distance > limit:
            raise ScenarioError(source, field, f"({east:g}, {north:g}) m is {distance / 1e3:.4g} km from world.origin; "
                                f"the planning plane (the azimuthal equidistant projection about it) keeps the planar "
                                f"exposure of a range exponent {exponent} correct to {PLANAR_EXPOSURE_TOLERANCE:.1%} "
                                f"only within {limit / 1e3:g} km; allowed: every threat, start and goal within "
                                f"{limit / 1e3:g} km of world.origin (move the origin into the scenario)")


def _classification(source: str, table: ClassificationTable | msgspec.UnsetType,
                    vehicles: Sequence[VehicleSpec]) -> ClassificationSpec | None:
    """The mission of a ``[classification]`` table; every start must lie outside the look circle."""
    if isinstance(table, msgspec.UnsetType):
        return None
    t = table.target
    spec = ClassificationSpec(target=(t.east, t.north), a=t.a, b=t.b, heading=wrap_angle(math.radians(t.heading)),
                              look_range=table.look_range, footprint_radius=table.footprint_radius, run_in=table.run_in,
                              looks=table.looks, model=table.model, turn_radius_margin=table.turn_radius_margin)
    circle = spec.look_range + spec.footprint_radius + spec.run_in
    for i, v in enumerate(vehicles):
        distance = math.dist(v.start, spec.target)
        if distance <= circle:
            raise ScenarioError(source, f"vehicles[{i}].start", f"is {distance:g} m from classification.target, "
                                f"inside the look circle of look_range + footprint_radius + run_in = {circle:g} m; allowed: "
                                "a start farther out (the target is approached from outside the circle)")
    return spec


# --- entry points ---------------------------------------------------------------------------------

def parse_scenario(text: str, source: str = "<string>", path: Path | None = None) -> Scenario:
    """Validate scenario TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    source : str
        Name of the text in error messages (a file name).
    path : Path, optional
        The file the text came from, stored in :attr:`Scenario.path`.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        TOML syntax errors (with the line), unknown or missing keys, wrong types, out-of-range values
        and impossible planning problems, naming ``source``, the field and what is allowed.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, None, f"TOML syntax error: {exc}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ScenarioError(source, None, "TOML nested too deeply (arrays or inline tables within one another); "
                            "a scenario nests a few levels at most") from None
    try:
        file = decode(data, ScenarioFile)
    except FieldError as exc:
        raise ScenarioError(source, exc.field, exc.reason) from None
    origin = file.world.origin
    threats = tuple(THREAT_KINDS[t.kind](east=t.east, north=t.north, power=t.power, up=t.up) for t in file.threats)
    vehicles = tuple(_vehicle(v) for v in file.vehicles)
    wind_table = file.environment.wind
    wind = Wind(from_direction=wrap_angle(math.radians(wind_table.from_)), speed=wind_table.speed)
    run = _run(file.run)
    _check_names(source, vehicles)
    _check_rates(source, run)
    _check_extent(source, threats, vehicles)
    planners = []
    for i, v in enumerate(vehicles):
        _check_end_points(source, i, v, threats, run)
        planners.append(_check_problem(source, i, v, threats))
        _check_aircraft(source, i, v, wind, run, origin.lat)
    _check_guidance_rate(source, run, vehicles)
    _check_law(source, run, vehicles, planners)
    if run.check_feasibility and isinstance(file.classification, msgspec.UnsetType):  # a mission's plan is not
        for v, planner in zip(vehicles, planners):                                   # the start-goal one
            _check_flight_time(source, v, threats, planner, wind, run)
    meeting = rendezvous_spec(file.rendezvous, vehicles, lambda field, reason: ScenarioError(source, field, reason))
    if meeting is not None:
        if not isinstance(file.classification, msgspec.UnsetType):
            raise ScenarioError(source, "rendezvous", "a file has either a [rendezvous] or a [classification] "
                                "mission, not both (a classification mission plans its own paths)")
        check_rendezvous(meeting, vehicles, threats, run, lambda field, reason: ScenarioError(source, field, reason))
    classification = _classification(source, file.classification, vehicles)
    dispersions = None
    if not isinstance(file.dispersions, msgspec.UnsetType):
        try:
            dispersions = dispersions_of(file.dispersions, [v.speed for v in vehicles], _MAX_WIND)
        except DispersionError as exc:
            raise ScenarioError(source, exc.field, exc.reason) from None
    return Scenario(path=path, text=text, name=file.name, description=file.description, origin_lat=origin.lat,
                    origin_lon=origin.lon, threats=threats, vehicles=vehicles, wind=wind, run=run, source=source,
                    rendezvous=meeting, classification=classification, dispersions=dispersions)


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        A ``.toml`` scenario file (UTF-8).

    Raises
    ------
    ScenarioError
        A missing or unreadable file, or any error of :func:`parse_scenario`.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(str(p), None, "no such scenario file") from None
    except IsADirectoryError:
        raise ScenarioError(str(p), None, "is a folder, not a scenario file; use find_scenarios for folders") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(str(p), None, f"cannot read the scenario file: {exc}") from None
    return parse_scenario(text, source=str(p), path=p)


def find_scenarios(paths: Sequence[str | Path]) -> list[Path]:
    """Every scenario file under the given files and folders.

    Parameters
    ----------
    paths : sequence of str or Path
        Scenario files (taken as given) and folders (searched recursively for ``*.toml``).

    Returns
    -------
    list of Path
        Sorted and without duplicates; empty when the folders hold no ``.toml`` files.

    Raises
    ------
    ScenarioError
        A path that does not exist, or a file that is not ``.toml``.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]  # a single path is a common slip; accept it rather than iterate its characters
    found: set[Path] = set()
    for entry in paths:
        p = Path(entry)
        if p.is_dir():
            found.update(q for q in p.rglob("*.toml") if q.is_file())
        elif p.is_file():
            if p.suffix != ".toml":
                raise ScenarioError(str(p), None, "not a scenario file; allowed: a .toml file or a folder")
            found.add(p)
        else:
            raise ScenarioError(str(p), None, "no such scenario file or folder")
    return sorted(found)


def plan_vehicle(scenario: Scenario, index: int) -> guidance.Plan:
    """Plan the path of ``scenario.vehicles[index]`` with its planner options.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario.
    index : int
        Position of the vehicle in ``scenario.vehicles``, from 0.

    Returns
    -------
    guidance.Plan
        The plan of :func:`rosefly.guidance.plan` for the vehicle's start, goal and options against all the
        scenario's threats; for a classification mission its minimum-time ``"min-time"`` plan (looks, then
        the goal) from :func:`rosefly.sim.classification.classification_plan`.

    Raises
    ------
    IndexError
        For an index outside the scenario's vehicles.
    ScenarioError
        When the planner cannot solve the problem (a :class:`rosefly.guidance.PlanningError`), naming the
        file and ``vehicles[index].plan``.
    """
    if not 0 <= index < len(scenario.vehicles):
        raise IndexError(f"scenario {scenario.name!r} has {len(scenario.vehicles)} vehicle(s); "
                         f"index {index} is out of range")
    v = scenario.vehicles[index]
    with single_blas_thread():  # the same plan on every machine and in every worker (guidance.blas_threads)
        if scenario.classification is not None:
            from .classification import classification_plan  # the mission planner, imported when a mission is flown

            return classification_plan(scenario, index)
        try:
            return guidance.plan(_problem(v, scenario.threats), method=v.plan.method, options=v.plan.options())
        except guidance.PlanningError as exc:
            raise ScenarioError(scenario.source, _problem_field(index, exc.field),
                                f"cannot plan vehicle {v.name!r}: {_reason(exc)}") from exc


def plan_scenario(scenario: Scenario) -> list[guidance.Plan]:
    """Plans of all vehicles, in order, as ``fly``, ``batch``, ``campaign`` and ``rosefly plan`` make
    them: a rendezvous's coordinated lengths and schedules (:mod:`rosefly.sim.rendezvous_mission`),
    else each vehicle's own (:func:`plan_vehicle`). Raises ScenarioError before any flight."""
    if scenario.rendezvous is not None:
        from .rendezvous_mission import rendezvous_plans

        return rendezvous_plans(scenario)
    return [plan_vehicle(scenario, i) for i in range(len(scenario.vehicles))]
