"""Scenario files: load and validate a TOML scenario into frozen dataclasses in SI units.

A scenario names the threats, the vehicles (each with a start, a goal, flight conditions and
planner options), the wind and the run options. Every value is checked before any flight:
unknown keys, missing keys, wrong types, out-of-range values and impossible planning problems
raise :class:`ScenarioError`, whose message names the file, the field (a path such as
``vehicles[1].plan.max_length``) and what is allowed. The file format is documented for users in
``scenarios/FORMAT.md``.

Files hold degrees (latitude, longitude, bank, heading, wind direction); the dataclasses hold
radians. Distances are metres, speeds m/s, times s, rates Hz.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosefly import aircraft
from rosefly import guidance
from rosefly.guidance.frame import wrap_angle

__all__ = [
    "ScenarioError",
    "PlanOptions",
    "VehicleSpec",
    "Wind",
    "RunOptions",
    "Scenario",
    "GUIDANCE_LAWS",
    "THREAT_KINDS",
    "load_scenario",
    "parse_scenario",
    "find_scenarios",
    "plan_vehicle",
]

GUIDANCE_LAWS = ("feedback", "open-loop")
"""Values accepted for ``run.guidance_law``."""

THREAT_KINDS: dict[str, type[guidance.Threat]] = {"radar": guidance.Radar, "passive": guidance.PassiveSensor}
"""Values accepted for ``threats[i].kind`` and the threat class each one builds."""

# Limits on values. They are documented in scenarios/FORMAT.md; keep the two in step.
_MAX_COORDINATE = 1.0e6  # m: the flat east-north-up frame is only sensible within ~1000 km
_ALTITUDE_RANGE = (100.0, 20_000.0)  # m above sea level
_THREAT_UP_RANGE = (-500.0, 20_000.0)  # m above sea level
_MAX_SPEED = 1000.0  # m/s true airspeed
_MAX_WIND = 100.0  # m/s
_MAX_BANK_DEG = 60.0
_CLEARANCE = 1.0  # m: start and goal must be farther than this from every threat
_NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
_NAME_RULE = "1 to 64 letters, digits, '_' or '-', starting with a letter or digit"
# theta_f this close to an existence limit (60 deg radar, 180 deg passive) counts as at the limit:
# coordinates written to a millimetre at 10 km carry ~1e-7 rad of rounding.
_LIMIT_TOLERANCE = 1.0e-6  # rad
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
    """How a vehicle's path is planned (the keyword arguments of :func:`guidance.plan`).

    Attributes
    ----------
    method : str
        One of :data:`guidance.METHODS`: ``"auto"``, ``"closed-form"``, ``"constrained"``, ``"direct"``.
    max_length : float or None
        Fuel limit: the path is no longer than this, m.
    length : float or None
        Exact path length, m.
    max_range : float or None
        Keep-in: the path stays within this distance of every threat, m.
    """

    method: str = "auto"
    max_length: float | None = None
    length: float | None = None
    max_range: float | None = None

    def kwargs(self) -> dict[str, Any]:
        """Keyword arguments for :func:`guidance.plan`."""
        return {"method": self.method, "max_length": self.max_length, "length": self.length,
                "max_range": self.max_range}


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
    """

    timeout: float = _DEFAULT_TIMEOUT
    capture_radius: float = _DEFAULT_CAPTURE_RADIUS
    guidance_law: str = "feedback"
    dt: float = _DEFAULT_DT
    guidance_rate: float = _DEFAULT_GUIDANCE_RATE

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
        :class:`guidance.Radar` / :class:`guidance.PassiveSensor`, positions in m, with ``up`` (m above
        sea level) and ``power`` set.
    vehicles : tuple of VehicleSpec
    wind : Wind
    run : RunOptions
    source : str
        The label used in error messages: the file path, or the ``source`` given to :func:`parse_scenario`.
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


# --- reading typed values out of the TOML tree ----------------------------------------------------

_REQUIRED = object()


def _toml_type(value: object) -> str:
    """The TOML name of a parsed value's type, for messages."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, dict):
        return "table"
    if isinstance(value, list):
        return "array"
    return "date/time"


@dataclass(frozen=True)
class _Interval:
    """Allowed range of a number, for checking and for messages."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def contains(self, x: float) -> bool:
        if self.low is not None and (x < self.low or (self.low_open and x == self.low)):
            return False
        return not (self.high is not None and (x > self.high or (self.high_open and x == self.high)))

    def describe(self) -> str:
        def text(x: float) -> str:
            return f"{x:.0f}" if abs(x) >= 1e5 and x == int(x) else f"{x:g}"

        if self.low is not None and self.high is not None:
            return (f"in {'(' if self.low_open else '['}{text(self.low)}, {text(self.high)}"
                    f"{')' if self.high_open else ']'}")
        if self.low is not None:
            return f"{'>' if self.low_open else '>='} {text(self.low)}"
        if self.high is not None:
            return f"{'<' if self.high_open else '<='} {text(self.high)}"
        return "finite"


_POSITIVE = _Interval(0.0, None, low_open=True)
_COORDINATE = _Interval(-_MAX_COORDINATE, _MAX_COORDINATE)
_DIRECTION = _Interval(0.0, 360.0)


class _Table:
    """A TOML table being read: knows its field path and rejects keys it does not allow."""

    def __init__(self, data: object, field: str, source: str, allowed: Sequence[str], what: str) -> None:
        self.field = field
        self.source = source
        if not isinstance(data, dict):
            raise ScenarioError(source, field or None, f"expected a table ({what}), got {_toml_type(data)} {data!r}")
        self.data: dict[str, object] = data
        for key in data:
            if key not in allowed:
                raise ScenarioError(source, self.path(key),
                                    f"unknown key {key!r}; allowed keys here: {', '.join(allowed)}")

    def path(self, key: str) -> str:
        return f"{self.field}.{key}" if self.field else key

    def error(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.source, self.path(key), reason)

    def get(self, key: str, default: object, expected: str) -> object:
        if key in self.data:
            return self.data[key]
        if default is _REQUIRED:
            raise self.error(key, f"missing required key; expected {expected}")
        return default

    def number(self, key: str, unit: str, interval: _Interval, default: object = _REQUIRED) -> Any:
        """A finite float (TOML integer or float, not boolean) within ``interval``; None if absent with no default."""
        expected = f"a number {interval.describe()} {unit}".rstrip()
        value = self.get(key, default, expected)
        if value is None:
            return value  # optional with no default
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"expected {expected}, got {_toml_type(value)} {value!r}")
        x = float(value)
        if not math.isfinite(x) or not interval.contains(x):
            raise self.error(key, f"{value!r} is out of range; allowed: {expected}")
        return x

    def string(self, key: str, expected: str, default: object = _REQUIRED,
               choices: Sequence[str] | None = None, pattern: re.Pattern[str] | None = None) -> str:
        """A string, optionally one of ``choices`` or matching ``pattern``."""
        if choices is not None:
            expected = f"{expected}, one of {', '.join(repr(c) for c in choices)}"
        value = self.get(key, default, expected)
        if not isinstance(value, str):
            raise self.error(key, f"expected {expected}, got {_toml_type(value)} {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"{value!r} is not allowed; expected {expected}")
        if pattern is not None and not pattern.fullmatch(value):
            raise self.error(key, f"{value!r} is not allowed; expected {expected}")
        if not value.strip():
            raise self.error(key, f"must not be empty; expected {expected}")
        return value

    def table(self, key: str, allowed: Sequence[str], what: str, required: bool) -> _Table | None:
        if key not in self.data:
            if required:
                raise self.error(key, f"missing required table; expected {what} with keys {', '.join(allowed)}")
            return None
        return _Table(self.data[key], self.path(key), self.source, allowed, what)

    def tables(self, key: str, allowed: Sequence[str], what: str) -> list[_Table]:
        """A required, non-empty array of tables (``[[key]]``)."""
        expected = f"at least one [[{key}]] table ({what})"
        value = self.get(key, _REQUIRED, expected)
        if not isinstance(value, list) or not value:
            raise self.error(key, f"expected {expected}, got {_toml_type(value)} {value!r}")
        return [_Table(item, f"{self.path(key)}[{i}]", self.source, allowed, what) for i, item in enumerate(value)]

    def point(self, key: str, what: str) -> tuple[float, float]:
        """A required ``{ east, north }`` table, m."""
        t = self.table(key, ("east", "north"), what, required=True)
        assert t is not None
        return t.number("east", "m", _COORDINATE), t.number("north", "m", _COORDINATE)


# --- the sections of a scenario -------------------------------------------------------------------

_TOP_KEYS = ("name", "description", "world", "threats", "vehicles", "environment", "run")
_THREAT_KEYS = ("kind", "east", "north", "up", "power")
_VEHICLE_KEYS = ("name", "aircraft", "start", "goal", "altitude", "speed", "max_bank", "heading", "plan")
_PLAN_KEYS = ("method", "max_length", "length", "max_range")
_RUN_KEYS = ("timeout", "capture_radius", "guidance_law", "dt", "guidance_rate")


def _read_threat(t: _Table) -> guidance.Threat:
    kind = t.string("kind", "the threat kind", choices=tuple(THREAT_KINDS))
    east = t.number("east", "m", _COORDINATE)
    north = t.number("north", "m", _COORDINATE)
    up = t.number("up", "m above sea level", _Interval(*_THREAT_UP_RANGE), default=0.0)
    power = t.number("power", "(exposure-rate scale)", _POSITIVE, default=1.0)
    return THREAT_KINDS[kind](east=east, north=north, power=power, up=up)


def _read_plan_options(t: _Table | None) -> PlanOptions:
    if t is None:
        return PlanOptions()
    length_range = _Interval(0.0, 1.0e7, low_open=True)
    return PlanOptions(
        method=t.string("method", "the planner", default="auto", choices=guidance.METHODS),
        max_length=t.number("max_length", "m", length_range, default=None),
        length=t.number("length", "m", length_range, default=None),
        max_range=t.number("max_range", "m", length_range, default=None),
    )


def _read_vehicle(t: _Table) -> VehicleSpec:
    name = t.string("name", f"a vehicle name of {_NAME_RULE}", pattern=_NAME_PATTERN)
    aircraft = t.string("aircraft", "a JSBSim aircraft model name such as 'c172x'", default=_DEFAULT_AIRCRAFT)
    start = t.point("start", "the start position { east, north } in m")
    goal = t.point("goal", "the goal position { east, north } in m")
    altitude = t.number("altitude", "m above sea level", _Interval(*_ALTITUDE_RANGE))
    speed = t.number("speed", "m/s true airspeed", _Interval(0.0, _MAX_SPEED, low_open=True))
    max_bank = t.number("max_bank", "deg", _Interval(0.0, _MAX_BANK_DEG, low_open=True),
                        default=_DEFAULT_MAX_BANK_DEG)
    heading: float | None
    raw_heading = t.data.get("heading", "plan")
    heading_rule = "a true heading in [0, 360] deg, or \"plan\" for the planned departure course"
    if isinstance(raw_heading, str):
        if raw_heading != "plan":
            raise t.error("heading", f"{raw_heading!r} is not allowed; expected {heading_rule}")
        heading = None
    elif isinstance(raw_heading, bool) or not isinstance(raw_heading, (int, float)):
        raise t.error("heading", f"expected {heading_rule}, got {_toml_type(raw_heading)} {raw_heading!r}")
    else:
        heading = wrap_angle(math.radians(t.number("heading", "deg", _DIRECTION)))
    plan_options = _read_plan_options(t.table("plan", _PLAN_KEYS, "the planner options", required=False))
    return VehicleSpec(name=name, aircraft=aircraft, start=start, goal=goal, altitude=altitude, speed=speed,
                       max_bank=math.radians(max_bank), heading=heading, plan=plan_options)


def _read_wind(environment: _Table | None) -> Wind:
    if environment is None:
        return Wind()
    w = environment.table("wind", ("from", "speed"), "the wind { from, speed }", required=False)
    if w is None:
        return Wind()
    from_deg = w.number("from", "deg true (the direction it blows from)", _DIRECTION)
    speed = w.number("speed", "m/s", _Interval(0.0, _MAX_WIND))
    return Wind(from_direction=wrap_angle(math.radians(from_deg)), speed=speed)


def _read_run(t: _Table | None) -> RunOptions:
    if t is None:
        return RunOptions()
    run = RunOptions(
        timeout=t.number("timeout", "s", _POSITIVE, default=_DEFAULT_TIMEOUT),
        capture_radius=t.number("capture_radius", "m", _POSITIVE, default=_DEFAULT_CAPTURE_RADIUS),
        guidance_law=t.string("guidance_law", "the guidance law", default="feedback", choices=GUIDANCE_LAWS),
        dt=t.number("dt", "s", _Interval(aircraft.MIN_DT, aircraft.MAX_DT), default=_DEFAULT_DT),
        guidance_rate=t.number("guidance_rate", "Hz", _POSITIVE, default=_DEFAULT_GUIDANCE_RATE),
    )
    steps = 1.0 / (run.dt * run.guidance_rate)  # FDM steps per guidance update
    whole = round(steps)
    if whole < 1 or abs(steps - whole) > _STEP_TOLERANCE * whole:
        raise t.error("guidance_rate", f"{run.guidance_rate:g} Hz does not divide the JSBSim rate 1/dt = "
                      f"{run.fdm_rate:.6g} Hz into a whole number of steps ({steps:.6g}); allowed: a rate "
                      f"1/(dt * n) for a whole n >= 1, e.g. {run.fdm_rate / max(1, whole):.6g} Hz")
    return run


# --- problems that no planner or flight can solve -------------------------------------------------

def _check_problem(source: str, i: int, v: VehicleSpec, threats: tuple[guidance.Threat, ...],
                   wind: Wind, run: RunOptions) -> None:
    """Reject vehicle problems that cannot be planned or flown, before any flight."""
    field = f"vehicles[{i}]"

    def fail(key: str, reason: str) -> ScenarioError:
        return ScenarioError(source, f"{field}.{key}", reason)

    for key, point in (("start", v.start), ("goal", v.goal)):
        for j, threat in enumerate(threats):
            d = math.hypot(point[0] - threat.east, point[1] - threat.north)
            if d <= _CLEARANCE:
                raise fail(key, f"({point[0]:g}, {point[1]:g}) m is {d:.3g} m from the {threat.label} threats[{j}] "
                           f"at ({threat.east:g}, {threat.north:g}) m, where the exposure is infinite; allowed: "
                           f"more than {_CLEARANCE:g} m (horizontally) from every threat")
    distance = math.dist(v.start, v.goal)
    if distance < _CLEARANCE:
        raise fail("goal", f"the goal ({v.goal[0]:g}, {v.goal[1]:g}) m equals the start: nothing to plan; allowed: "
                   f"a goal more than {_CLEARANCE:g} m from the start")
    if distance <= run.capture_radius:
        raise fail("goal", f"the goal is {distance:.6g} m from the start, within run.capture_radius = "
                   f"{run.capture_radius:g} m, so the flight would end at once; allowed: a goal farther than "
                   "the capture radius from the start")

    p = v.plan
    if p.max_length is not None and p.length is not None:
        raise fail("plan", "both max_length and length are given; allowed: at most one of them "
                   "(max_length is a fuel limit, length an exact length)")
    for key, value in (("max_length", p.max_length), ("length", p.length)):
        if value is not None and value < distance:
            raise fail(f"plan.{key}", f"{value:g} m is shorter than the straight line of {distance:.6g} m from start "
                       f"to goal; allowed: >= {distance:.6g} m")
    if p.max_range is not None:
        for key, point in (("start", v.start), ("goal", v.goal)):
            for j, threat in enumerate(threats):
                r = math.hypot(point[0] - threat.east, point[1] - threat.north)
                if r > p.max_range:
                    raise fail("plan.max_range", f"{p.max_range:g} m, but the {key} is {r:.6g} m from threats[{j}]; "
                               f"allowed: a range >= the distance of start and goal from every threat")
    if p.method in ("closed-form", "constrained") and len(threats) != 1:
        raise fail("plan.method", f"{p.method!r} handles exactly one threat, the scenario has {len(threats)}; "
                   "allowed: 'direct' or 'auto'")
    if p.method in ("closed-form", "constrained") and p.max_range is not None:
        raise fail("plan.method", f"{p.method!r} does not take max_range; allowed: 'direct' or 'auto'")
    if p.method == "closed-form" and p.length is not None:
        raise fail("plan.method", "the closed form has no exact-length variant; allowed with length: "
                   "'constrained' or 'auto'")

    if len(threats) == 1:
        threat = threats[0]
        _, _, _, theta_f = guidance.ThreatFrame.from_points(threat.position, v.start, v.goal)
        limit = math.pi / (threat.exponent - 1)  # 60 deg radar (Theorem 3.3.1), 180 deg passive (Theorem 4.2.1)
        unbounded = p.max_length is None and p.length is None and p.max_range is None
        if theta_f >= limit - _LIMIT_TOLERANCE and (unbounded or p.method == "closed-form"):
            options = ("plan.method 'auto' or 'constrained' with plan.max_length or plan.length (m)"
                       if p.method == "closed-form" else "plan.max_length, plan.length or plan.max_range (m)")
            raise fail("plan", f"no optimal path exists: the goal is theta_f = {math.degrees(theta_f):.4f} deg round "
                       f"the {threat.label} from the start, at or beyond the {math.degrees(limit):.0f} deg existence "
                       f"limit, and nothing bounds the path; allowed: theta_f < {math.degrees(limit):.0f} deg, "
                       f"or {options}")


_ENVELOPE_FIELDS = {"model": "{v}.aircraft", "altitude": "{v}.altitude", "airspeed": "{v}.speed",
                    "max_bank": "{v}.max_bank", "wind": "environment.wind.speed", "dt": "run.dt",
                    "origin_latitude": "world.origin.lat"}


def _check_aircraft(source: str, i: int, v: VehicleSpec, wind: Wind, run: RunOptions, origin_lat: float) -> None:
    """Reject starts the aircraft cannot fly (the aircraft package's own envelope), naming the field."""
    problems = aircraft.setup_problems(v.aircraft, run.dt, origin_lat)
    if not problems:
        problems = aircraft.envelope_problems(v.aircraft, altitude=v.altitude, airspeed=v.speed,
                                              max_bank=v.max_bank, wind_speed=wind.speed)
    if problems:
        first = problems[0]
        raise ScenarioError(source, _ENVELOPE_FIELDS[first.quantity].format(v=f"vehicles[{i}]"),
                            f"{first.message} (vehicle {v.name!r})")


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
    top = _Table(data, "", source, _TOP_KEYS, "a scenario")
    name = top.string("name", f"a scenario name of {_NAME_RULE}", pattern=_NAME_PATTERN)
    description = top.get("description", "", "a string")
    if not isinstance(description, str):
        raise top.error("description", f"expected a string, got {_toml_type(description)} {description!r}")
    world = top.table("world", ("origin",), "the [world] table", required=True)
    assert world is not None
    origin = world.table("origin", ("lat", "lon"), "the frame origin { lat, lon } in deg", required=True)
    assert origin is not None
    origin_lat = origin.number("lat", "deg", _Interval(-90.0, 90.0))
    origin_lon = origin.number("lon", "deg", _Interval(-180.0, 180.0))
    threats = tuple(_read_threat(t) for t in top.tables("threats", _THREAT_KEYS, "a threat"))
    vehicle_tables = top.tables("vehicles", _VEHICLE_KEYS, "a vehicle")
    vehicles = tuple(_read_vehicle(t) for t in vehicle_tables)
    seen: dict[str, int] = {}
    for i, v in enumerate(vehicles):
        if v.name in seen:
            raise ScenarioError(source, f"vehicles[{i}].name", f"{v.name!r} is already the name of "
                                f"vehicles[{seen[v.name]}]; allowed: a name unique within the scenario")
        seen[v.name] = i
    wind = _read_wind(top.table("environment", ("wind",), "the [environment] table", required=False))
    run = _read_run(top.table("run", _RUN_KEYS, "the [run] table", required=False))
    for i, v in enumerate(vehicles):
        _check_problem(source, i, v, threats, wind, run)
        _check_aircraft(source, i, v, wind, run, origin_lat)
    return Scenario(path=path, text=text, name=name, description=description, origin_lat=origin_lat,
                    origin_lon=origin_lon, threats=threats, vehicles=vehicles, wind=wind, run=run, source=source)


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
        The plan of :func:`guidance.plan` for the vehicle's start, goal and options against all the
        scenario's threats.

    Raises
    ------
    IndexError
        For an index outside the scenario's vehicles.
    ScenarioError
        When the planner cannot solve the problem (a :class:`guidance.PlanningError`), naming the
        file and ``vehicles[index].plan``.
    """
    if not 0 <= index < len(scenario.vehicles):
        raise IndexError(f"scenario {scenario.name!r} has {len(scenario.vehicles)} vehicle(s); "
                         f"index {index} is out of range")
    v = scenario.vehicles[index]
    try:
        return guidance.plan(v.start, v.goal, scenario.threats, **v.plan.kwargs())
    except guidance.PlanningError as exc:
        raise ScenarioError(scenario.source, f"vehicles[{index}].plan", f"cannot plan vehicle {v.name!r}: {exc}") from exc
