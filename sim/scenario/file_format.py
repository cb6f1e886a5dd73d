"""The scenario file format, declared once: msgspec structs carrying every field's type, range, default,
unit and description.

Each table of a TOML scenario is a struct; decoding (:func:`rosefly.sim.file_schema.decode`) rejects
unknown keys, missing keys, wrong types and out-of-range values, naming the field.
``scenarios/scenario.schema.json`` is exported from :class:`ScenarioFile`
(:mod:`rosefly.sim.export_schemas`) and ``scenarios/FORMAT.md`` documents it for users
(``tests/test_schema.py`` keeps the three in step). The missions' tables are their modules'
(:mod:`rosefly.sim.missions.rendezvous`, :mod:`rosefly.sim.missions.classification`).

Files hold degrees (latitude, longitude, bank, heading, wind direction); the model
(:mod:`rosefly.sim.scenario.model`) holds radians.
"""

# No `from __future__ import annotations` here: the file format's annotations are evaluated when
# its classes are made, so that a field's metadata can use the names of this module.

from collections.abc import Sequence
from typing import Annotated, Literal

import msgspec

from rosefly import aircraft
from rosefly import guidance
from rosefly.guidance.laws import FOLLOWER
from rosefly.guidance.laws.waypoint_law import WAYPOINTS
from rosefly.guidance.registry import LiveNames

from ..dispersions import DispersionsTable
from ..file_schema import FileStruct, number, part, text
from ..missions.classification import ClassificationTable
from ..missions.rendezvous import RendezvousTable
from .checks import MIN_GUIDANCE_TICKS_PER_QUARTER_TURN
from .limits import (ALTITUDE_RANGE, COORDINATE, DIRECTION, MAX_BANK_DEG, MAX_COORDINATE, MAX_SPEED,
                     MAX_WIND, NAME_PATTERN, NAME_RULE, PLAN_LENGTH, THREAT_UP_RANGE)
from .sensing import DetectionTable, SignatureTable
from .terrain_table import TerrainTable
from .model import (DEFAULT_AIRCRAFT, DEFAULT_CAPTURE_RADIUS, DEFAULT_DT, DEFAULT_GUIDANCE_RATE, DEFAULT_MAX_BANK_DEG,
                    DEFAULT_TIMEOUT)

__all__ = ["ScenarioFile", "GUIDANCE_LAWS", "THREAT_KINDS", "MAX_WIND", "COORDINATE", "DIRECTION", "NAME_PATTERN",
           "NAME_RULE", "MAX_SPEED", "Origin", "World", "ThreatTable", "ThreatFileTable", "Point", "Position",
           "GoalLineTable", "GoalCircleTable", "PlanTable", "VehicleTable", "WindTable", "Environment",
           "RunTable"]

GUIDANCE_LAWS: Sequence[str] = LiveNames(lambda: (*guidance.LAW_NAMES, FOLLOWER, WAYPOINTS))
"""Values accepted for ``run.guidance_law`` (read when a file is loaded: registered laws count), the
path follower, then the L1 law on the exported waypoints."""

THREAT_KINDS: dict[str, type[guidance.Threat]] = {"radar": guidance.Radar, "passive": guidance.PassiveSensor}
"""Values accepted for ``threats[i].kind`` and the threat class each one builds."""



class Origin(FileStruct, kw_only=True):
    """The geodetic position of the local frame's origin."""

    lat: Annotated[float, number("deg", "Geodetic latitude", ge=-90.0, le=90.0)]
    lon: Annotated[float, number("deg", "Longitude, east positive", ge=-180.0, le=180.0)]


class World(FileStruct, kw_only=True):
    """Where the local east-north-up frame lies on the Earth."""

    origin: Annotated[Origin, part("the frame origin { lat, lon } in deg",
                                   "Origin of the azimuthal equidistant projection; threats, starts and goals must lie within "
                                   "250 km of it with a radar, 440 km with passive sensors only")]


class Point(FileStruct, kw_only=True):
    """A horizontal position in the local frame."""

    east: Annotated[float, number("m", "East coordinate", **COORDINATE)]
    north: Annotated[float, number("m", "North coordinate", **COORDINATE)]


class GoalLineTable(FileStruct, kw_only=True):
    """A border to cross: the straight line through a point along a bearing (Hebert Sec. 8.3, Fig. 8.1)."""

    east: Annotated[float, number("m", "East coordinate of a point of the line", **COORDINATE)]
    north: Annotated[float, number("m", "North coordinate of a point of the line", **COORDINATE)]
    bearing: Annotated[float, number("deg true", "Direction of the line, clockwise from north (a line has two: "
                                     "either)", **DIRECTION)]


class GoalCircleTable(FileStruct, kw_only=True):
    """A circle to cross: e.g. a radar's lethality circle, left from inside (Hebert Sec. 8.3)."""

    east: Annotated[float, number("m", "East coordinate of the centre", **COORDINATE)]
    north: Annotated[float, number("m", "North coordinate of the centre", **COORDINATE)]
    radius: Annotated[float, number("m", "Radius of the circle", gt=0.0, le=MAX_COORDINATE)]


class Position(FileStruct, kw_only=True):
    """A start or goal: east and north in the local frame, or latitude and longitude (converted through
    the planning plane about ``world.origin``, :class:`rosefly.aircraft.geodesy.MapProjection`).

    Every key is optional here; :func:`rosefly.sim.scenario.loading.parse_scenario` asks for exactly
    one of the pairs (east, north) and (lat, lon).
    """

    east: Annotated[float, number("m", "East coordinate in the local frame; with north, instead of lat and lon",
                                  **COORDINATE)] | msgspec.UnsetType = msgspec.UNSET
    north: Annotated[float, number("m", "North coordinate in the local frame; with east, instead of lat and lon",
                                   **COORDINATE)] | msgspec.UnsetType = msgspec.UNSET
    lat: Annotated[float, number("deg", "Geodetic latitude; with lon, instead of east and north",
                                 ge=-90.0, le=90.0)] | msgspec.UnsetType = msgspec.UNSET
    lon: Annotated[float, number("deg", "Longitude, east positive; with lat, instead of east and north",
                                 ge=-180.0, le=180.0)] | msgspec.UnsetType = msgspec.UNSET


# A JSON Schema for editors: one of the two pairs, and nothing else
_POSITION_SCHEMA = {"oneOf": [{"required": ["east", "north"], "not": {"anyOf": [{"required": ["lat"]},
                                                                                 {"required": ["lon"]}]}},
                              {"required": ["lat", "lon"], "not": {"anyOf": [{"required": ["east"]},
                                                                             {"required": ["north"]}]}}]}


class ThreatTable(FileStruct, kw_only=True):
    """A radar or passive sensor; planning uses its horizontal position only."""

    kind: Annotated[str, text("the threat kind", "'radar' (exposure rate power / r^4) or 'passive' (rate power / r^2)",
                              choices=lambda: tuple(THREAT_KINDS))]
    east: Annotated[float, number("m", "East position of the threat", **COORDINATE)]
    north: Annotated[float, number("m", "North position of the threat", **COORDINATE)]
    up: Annotated[float, number("m above sea level", "Height of the threat, for the slant range metered in flight",
                                ge=THREAT_UP_RANGE[0], le=THREAT_UP_RANGE[1])] = 0.0
    above_ground: Annotated[float, number("m above the terrain", "With [terrain]: the threat's height above the "
                                          "terrain under it, instead of up", ge=0.0,
                                          le=THREAT_UP_RANGE[1])] | msgspec.UnsetType = msgspec.UNSET
    power: Annotated[float, number("(exposure-rate scale)", "Exposure rate at unit range", gt=0.0)] = 1.0
    detection: Annotated[DetectionTable, part("the detection table { snr_db, range_ref, pfa, model, scan_period }",
                                              "kind 'radar' only: what the radar detects, scan by scan, metered in "
                                              "flight; none when absent")] | msgspec.UnsetType = msgspec.UNSET
    appears_at: Annotated[float, number("s of flight time", "A pop-up threat: it switches on at this time and the "
                                        "planner learns of it then (the re-planning mission); not together with "
                                        "appears_within; known from take-off when both are absent",
                                        gt=0.0, le=1.0e6)] | msgspec.UnsetType = msgspec.UNSET
    appears_within: Annotated[float, number("m", "A pop-up threat: it switches on when a vehicle comes within this "
                                            "horizontal distance of its true position (the re-planning mission)",
                                            gt=0.0, le=MAX_COORDINATE)] | msgspec.UnsetType = msgspec.UNSET
    known_position: Annotated[Point, part("the known position { east, north } in m", "Where the planner is told the "
                                          "threat is (the true east, north fly and are metered); the true position "
                                          "when absent")] | msgspec.UnsetType = msgspec.UNSET
    refines_within: Annotated[float, number("m", "With known_position: the position estimate's error halves when a "
                                            "vehicle comes within this distance of the true position, and again at "
                                            "each halving of that distance; each update re-plans",
                                            gt=0.0, le=MAX_COORDINATE)] | msgspec.UnsetType = msgspec.UNSET


class ThreatFileTable(FileStruct, kw_only=True):
    """Threats read from a GeoJSON file (:mod:`rosefly.sim.scenario.threat_file`)."""

    file: Annotated[str, text("a GeoJSON file name", "A GeoJSON FeatureCollection of Point features, one threat "
                              "each (the properties are the [[threats]] keys but east and north); found relative "
                              "to the scenario file's folder", pattern=r"\S")]


class PlanTable(FileStruct, kw_only=True):
    """How a vehicle's path is planned: the options of guidance.plan."""

    method: Annotated[str, text("the planner", "The planner; 'auto' picks one for the problem",
                                choices=lambda: guidance.METHODS)] = "auto"
    max_length: Annotated[float, number("m", "Fuel limit: the path is no longer than this; at least the start-goal "
                                        "distance", **PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    length: Annotated[float, number("m", "Exact path length (arrival time x speed); not together with max_length",
                                    **PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    max_range: Annotated[float, number("m", "Keep-in: the path stays within this distance of every threat",
                                       **PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    length_weight: Annotated[float, number("exposure per m", "Weight on length: minimise exposure + length_weight "
                                           "x length (time-weighted exposure at constant speed)",
                                           gt=0.0)] | msgspec.UnsetType = msgspec.UNSET
    step: Annotated[float, number("m", "method 'minimax' only: its re-planning step (default 1/50 of the start-goal "
                                  "distance)", **PLAN_LENGTH)] | msgspec.UnsetType = msgspec.UNSET
    replan_period: Annotated[float, number("s", "A re-planning flight (threats with appears_at, appears_within or "
                                           "known_position) also re-plans every this many seconds of flight time, "
                                           "besides its events; none when absent", gt=0.0,
                                           le=1.0e6)] | msgspec.UnsetType = msgspec.UNSET


_MODELS = sorted(aircraft.SUPPORTED_MODELS)  # named before VehicleTable, whose field `aircraft` hides the package
_HEADING_RULE = 'a true heading in [0, 360] deg, or "plan" for the planned departure course'
_Heading = Annotated[float, number("deg", "Initial true heading, clockwise from north", **DIRECTION)]


class VehicleTable(FileStruct, kw_only=True):
    """One vehicle: all vehicles of a scenario fly at the same time against the same threats."""

    name: Annotated[str, text(f"a vehicle name of {NAME_RULE}",
                              f"Vehicle name, unique within the file (used in log file and topic names): {NAME_RULE}",
                              pattern=NAME_PATTERN)]
    aircraft: Annotated[str, text("a JSBSim aircraft model name such as 'c172x'",
                                  "A supported JSBSim model (with tuned inner loops)", pattern=r"\S",
                                  examples=_MODELS)] = DEFAULT_AIRCRAFT
    start: Annotated[Position, part("the start position { east, north } in m or { lat, lon } in deg",
                                    "Start position: in the local frame, m, or geodetic, deg", schema=_POSITION_SCHEMA)]
    goal: Annotated[Position, part("the goal position { east, north } in m or { lat, lon } in deg",
                                   "Goal position: in the local frame, m, or geodetic, deg; exactly one of goal, "
                                   "goal_line and goal_circle",
                                   schema=_POSITION_SCHEMA)] | msgspec.UnsetType = msgspec.UNSET
    goal_line: Annotated[GoalLineTable, part("the goal line { east, north, bearing }", "A border as the goal: the "
                                             "path ends at its best point of the line and the flight when the "
                                             "vehicle crosses it; instead of goal")] | msgspec.UnsetType = msgspec.UNSET
    goal_circle: Annotated[GoalCircleTable, part("the goal circle { east, north, radius }", "A circle as the goal "
                                                 "(leave a lethality circle): the path ends at its best point of "
                                                 "the circle and the flight when the vehicle crosses it; instead of "
                                                 "goal")] | msgspec.UnsetType = msgspec.UNSET
    altitude: Annotated[float, number("m above sea level", "Altitude, held for the whole flight; within the model's "
                                      "envelope; required unless above_ground is given",
                                      ge=ALTITUDE_RANGE[0], le=ALTITUDE_RANGE[1])] | msgspec.UnsetType = msgspec.UNSET
    above_ground: Annotated[float, number("m above the terrain", "With [terrain], instead of altitude: terrain "
                                          "following at this height above the terrain ahead (the altitude hold's "
                                          "reference is the terrain along the course)", gt=0.0,
                                          le=ALTITUDE_RANGE[1])] | msgspec.UnsetType = msgspec.UNSET
    speed: Annotated[float, number("m/s true airspeed", "True airspeed, held for the whole flight; within the "
                                   "model's envelope", gt=0.0, le=MAX_SPEED)]
    max_bank: Annotated[float, number("deg", "Bank-angle limit of the inner loop", gt=0.0,
                                      le=MAX_BANK_DEG)] = DEFAULT_MAX_BANK_DEG
    heading: Annotated[_Heading | Literal["plan"], part(_HEADING_RULE, "Initial true heading in deg, or 'plan' for "
                                                        "the planned departure course")] = "plan"
    plan: Annotated[PlanTable, part("the planner options", "How the path is planned")] = msgspec.field(
        default_factory=PlanTable)
    signature: Annotated[SignatureTable, part("the signature table { kind, area | semi_axes | file }",
                                              "Radar cross-section by aspect in body axes, metered in flight; "
                                              "none when absent")] | msgspec.UnsetType = msgspec.UNSET


class WindTable(FileStruct, kw_only=True):
    """A steady, uniform wind."""

    from_: Annotated[float, number("deg true (the direction it blows from)", "Direction the wind blows from, "
                                   "clockwise from north (270 is a westerly)", **DIRECTION)] = msgspec.field(
        name="from")
    speed: Annotated[float, number("m/s", "Wind speed; below 0.8 x every vehicle's airspeed", ge=0.0, le=MAX_WIND)]


class Environment(FileStruct, kw_only=True):
    """The air the vehicles fly in."""

    wind: Annotated[WindTable, part("the wind { from, speed }", "Steady wind; calm when absent")] = msgspec.field(
        default_factory=lambda: WindTable(from_=0.0, speed=0.0))


class RunTable(FileStruct, kw_only=True):
    """How the scenario is flown."""

    timeout: Annotated[float, number("s", "Simulated time after which a vehicle that has not arrived is stopped",
                                     gt=0.0)] = DEFAULT_TIMEOUT
    capture_radius: Annotated[float, number("m", "A vehicle has arrived at its closest approach to the goal within "
                                            "this horizontal distance", gt=0.0)] = DEFAULT_CAPTURE_RADIUS
    guidance_law: Annotated[str, text("the guidance law", "'feedback' (closed loop: the optimal feedback law for a "
                                      "closed-form plan, the path follower for a polyline), 'open-loop' (fly the "
                                      "planned course profile; closed-form plans only), 'path-follower' or 'waypoints' "
                                      "(the plan's exported waypoints, flown by an autopilot's L1 law)",
                                      choices=lambda: GUIDANCE_LAWS)] = "feedback"
    dt: Annotated[float, number("s", "JSBSim integration step", ge=aircraft.MIN_DT, le=aircraft.MAX_DT)] = DEFAULT_DT
    guidance_rate: Annotated[float, number("Hz", "How often the guidance law runs and the flight is logged; "
                                           "1 / (dt x rate) must be a whole number of steps, at least "
                                           f"{MIN_GUIDANCE_TICKS_PER_QUARTER_TURN} updates in the time each vehicle "
                                           "turns 90 deg at its bank limit, and at least one per timeout",
                                           gt=0.0)] = DEFAULT_GUIDANCE_RATE
    check_feasibility: Annotated[bool, part("true or false", "false: fly even a start outside the measured "
                                            "envelope or a plan longer than the timeout allows (to see a flight "
                                            "fail or time out)")] = True
    map: Annotated[bool, part("true or false", "true: the flight log also holds the plans, the threats and rings "
                              "of equal exposure rate as foxglove.GeoJSON messages at t = 0 (topics /map/plans, "
                              "/map/threats, /map/rings), drawn by Foxglove's Map panel over the vehicles' "
                              "tracks")] = False


class ScenarioFile(FileStruct, kw_only=True):
    """A rosefly scenario: threats, vehicles, wind and run options."""

    name: Annotated[str, text(f"a scenario name of {NAME_RULE}", f"Scenario name (used in file names): {NAME_RULE}",
                              pattern=NAME_PATTERN)]
    description: Annotated[str, part("a string", "Free text")] = ""
    world: Annotated[World, part("the [world] table", "Where the local frame lies on the Earth")]
    threats: Annotated[Annotated[list[ThreatTable], msgspec.Meta(min_length=1)] | ThreatFileTable,
                       part("[[threats]] tables (at least one) or a threat file { file = \"threats.geojson\" }",
                            "The threats: one [[threats]] table each, or a GeoJSON file of them")]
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
    terrain: Annotated[TerrainTable, part("the [terrain] table", "The ground under the scenario: what hides the "
                                          "vehicles from the threats; none when absent")] | msgspec.UnsetType = \
        msgspec.UNSET
    dispersions: Annotated[DispersionsTable, part("the [dispersions] table", "A Monte Carlo campaign of the "
                                                  "scenario (rosefly campaign); ignored by fly and batch")] | \
        msgspec.UnsetType = msgspec.UNSET


# --- from the file's tables to SI -----------------------------------------------------------------
