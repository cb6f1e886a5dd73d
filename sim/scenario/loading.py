"""Loading a scenario: a TOML file decoded (:mod:`~rosefly.sim.scenario.file_format`), converted to SI
(:mod:`~rosefly.sim.scenario.model`), checked (:mod:`~rosefly.sim.scenario.checks`) and given its
mission (:mod:`rosefly.sim.missions.registry`).

Every error is a :class:`~rosefly.sim.scenario.model.ScenarioError` whose message names the file,
the field (a path such as ``vehicles[1].plan.max_length``) and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import msgspec

from rosefly.aircraft.envelope import measured_speed_ranges
from rosefly.aircraft.geodesy import MapProjection
from rosefly.guidance.detection import Detector
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.goal_curves import GoalCircle, GoalCurve, GoalLine
from rosefly.guidance.planners.registry import CURVE_REFUSALS
from rosefly.guidance.signature import Signature

from ..dispersions import DispersionError, dispersions_of
from ..file_schema import FieldError, decode
from ..missions.registry import BUILT_IN_MISSIONS, registered_missions
from ..missions.replanning import REPLANNING
from . import checks
from .file_format import (MAX_SPEED, MAX_WIND, THREAT_KINDS, Position, RunTable, ScenarioFile, ThreatFileTable,
                          ThreatTable, VehicleTable)
from .limits import MAX_COORDINATE
from .sensing import detector_of, signature_of
from .terrain_table import check_clearance, ground_height, terrain_of, vehicle_height
from .threat_file import threat_tables
from .model import Appearance, MissionSpec, PlanOptions, RunOptions, Scenario, ScenarioError, TerrainSpec, VehicleSpec, Wind

__all__ = ["parse_scenario", "load_scenario", "find_scenarios"]


def _optional(value: float | msgspec.UnsetType) -> float | None:
    return None if isinstance(value, msgspec.UnsetType) else value


def _position(source: str, field: str, p: Position, projection: MapProjection) -> tuple[float, float]:
    """A start or goal in the local frame, m: its east and north, or its lat and lon projected through
    the planning plane (exactly one of the two pairs)."""
    given = {k for k in ("east", "north", "lat", "lon") if not isinstance(getattr(p, k), msgspec.UnsetType)}
    local, geodetic = given & {"east", "north"}, given & {"lat", "lon"}
    if local and geodetic:
        raise ScenarioError(source, f"{field}.{min(geodetic)}", f"given with {' and '.join(sorted(local))}; allowed: "
                            "one of { east, north } (m, the local frame) and { lat, lon } (deg)")
    if geodetic:
        if geodetic != {"lat", "lon"}:
            missing = ({"lat", "lon"} - geodetic).pop()
            raise ScenarioError(source, f"{field}.{missing}", f"missing required key; expected a number in "
                                f"{'[-90, 90]' if missing == 'lat' else '[-180, 180]'} deg (with "
                                f"{geodetic.pop()}), or east and north in m instead")
        east, north, _, _ = projection.forward(p.lat, p.lon)
        if max(abs(east), abs(north)) > MAX_COORDINATE:
            raise ScenarioError(source, field, f"({p.lat:g}, {p.lon:g}) deg lies {math.hypot(east, north) / 1e3:.0f} km "
                                f"from world.origin; allowed: within {MAX_COORDINATE / 1e3:.0f} km east and north "
                                "of it (and the planning plane's extent)")
        return east, north
    for key in ("east", "north"):
        if key not in local:
            raise ScenarioError(source, f"{field}.{key}", "missing required key; expected a number in [-1000000, "
                                "1000000] m (or lat and lon in deg instead of east and north)")
    return p.east, p.north


def _goal(source: str, i: int, v: VehicleTable, start: tuple[float, float],
          projection: MapProjection) -> tuple[tuple[float, float], GoalCurve | None]:
    """The goal point and curve of a vehicle's file table: exactly one of goal, goal_line, goal_circle.

    A curve's point is its nearest point to the start (:attr:`VehicleSpec.goal`).
    """
    given = [name for name in ("goal", "goal_line", "goal_circle")
             if not isinstance(getattr(v, name), msgspec.UnsetType)]
    if len(given) != 1:
        what = "none of them" if not given else " and ".join(given)
        raise ScenarioError(source, f"vehicles[{i}].{given[-1] if given else 'goal'}",
                            f"a vehicle has one goal, but {what} is given; allowed: exactly one of goal "
                            "{ east, north }, goal_line { east, north, bearing } and goal_circle "
                            "{ east, north, radius }")
    if given[0] == "goal":
        return _position(source, f"vehicles[{i}].goal", v.goal, projection), None
    if given[0] == "goal_line":
        line = v.goal_line
        bearing = math.radians(line.bearing)
        curve: GoalCurve = GoalLine((line.east, line.north), (math.sin(bearing), math.cos(bearing)))
        nearest = curve.point_at(curve.foot(start))
    else:
        circle = v.goal_circle
        curve = GoalCircle((circle.east, circle.north), circle.radius)
        d = (start[0] - circle.east, start[1] - circle.north)
        nearest = curve.point_at(math.atan2(d[1], d[0]) if d != (0.0, 0.0) else 0.0)
    return (float(nearest[0]), float(nearest[1])), curve


def _heights(source: str, i: int, v: VehicleTable, terrain: TerrainSpec | None,
             projection: MapProjection) -> tuple[tuple[float, float], float, float | None]:
    """A vehicle's start (east, north, m), its altitude above sea level (m) and its height above the
    terrain (m, or None): :func:`_vehicle`'s last three arguments."""
    start = _position(source, f"vehicles[{i}].start", v.start, projection)
    return (start, *vehicle_height(source, i, v, terrain, start))


def _vehicle(source: str, i: int, v: VehicleTable, signature: Signature | None, projection: MapProjection,
             start: tuple[float, float], altitude: float, above_ground: float | None) -> VehicleSpec:
    p = v.plan
    heading = None if v.heading == "plan" else wrap_angle(math.radians(v.heading))
    goal, curve = _goal(source, i, v, start, projection)
    return VehicleSpec(signature=signature, name=v.name, aircraft=v.aircraft, start=start,
                       goal=goal, goal_curve=curve, altitude=altitude, above_ground=above_ground, speed=v.speed,
                       max_bank=math.radians(v.max_bank), heading=heading,
                       plan=PlanOptions(method=p.method, max_length=_optional(p.max_length),
                                        length=_optional(p.length), max_range=_optional(p.max_range),
                                        length_weight=_optional(p.length_weight), step=_optional(p.step),
                                        replan_period=_optional(p.replan_period)))


def _run(r: RunTable) -> RunOptions:
    return RunOptions(timeout=r.timeout, capture_radius=r.capture_radius, guidance_law=r.guidance_law, dt=r.dt,
                      guidance_rate=r.guidance_rate, check_feasibility=r.check_feasibility, map=r.map)


# --- checks that span several fields --------------------------------------------------------------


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
    extra = {kind.table: data.pop(kind.table) for kind in registered_missions() if kind.table in data}
    try:
        file = decode(data, ScenarioFile)
    except FieldError as exc:
        raise ScenarioError(source, exc.field, exc.reason) from None
    origin = file.world.origin
    folder = None if path is None else path.parent
    projection = MapProjection(origin.lat, origin.lon)
    if isinstance(file.threats, ThreatFileTable):  # from here on a file's threats are [[threats]] tables
        file = msgspec.structs.replace(file, threats=threat_tables(file.threats, source, folder,
                                                                   (origin.lat, origin.lon)))
    terrain = None
    if not isinstance(file.terrain, msgspec.UnsetType):
        terrain = terrain_of(file.terrain, source, folder, (origin.lat, origin.lon))
    threats = tuple(THREAT_KINDS[t.kind](east=t.east, north=t.north, power=t.power, up=_threat_up(source, j, t, terrain))
                    for j, t in enumerate(file.threats))
    vehicles = tuple(_vehicle(source, i, v, None if isinstance(v.signature, msgspec.UnsetType) else
                              signature_of(v.signature, source, f"vehicles[{i}].signature", folder), projection,
                              *_heights(source, i, v, terrain, projection))
                     for i, v in enumerate(file.vehicles))
    detectors = _detectors(source, file.threats)
    appearances = _appearances(source, file.threats, file.vehicles)
    wind_table = file.environment.wind
    wind = Wind(from_direction=wrap_angle(math.radians(wind_table.from_)), speed=wind_table.speed)
    run = _run(file.run)
    checks.check_names(source, vehicles)
    checks.check_rates(source, run)
    checks.check_extent(source, threats, vehicles)
    if terrain is not None:
        check_clearance(source, terrain, vehicles)
    for i, v in enumerate(vehicles):  # before the load's checks, which look at the curve's nearest point only
        for field, why in CURVE_REFUSALS.items():
            if v.goal_curve is not None and getattr(v.plan, field) is not None:
                raise ScenarioError(source, f"vehicles[{i}].plan.{field}", f"not with a {v.goal_field}: {why}; "
                                    "allowed: max_length (a fuel limit) or length_weight")
    planners = []
    for i, v in enumerate(vehicles):
        checks.check_end_points(source, i, v, threats, run)
        planners.append(checks.check_problem(source, i, v, threats, terrain))
        checks.check_aircraft(source, i, v, wind, run, origin.lat)
    checks.check_guidance_rate(source, run, vehicles)
    checks.check_law(source, run, vehicles, planners)
    dispersions = None
    if not isinstance(file.dispersions, msgspec.UnsetType):
        try:
            dispersions = dispersions_of(file.dispersions, [v.speed for v in vehicles], MAX_WIND,
                                         _airspeed_ranges(vehicles, run))
        except DispersionError as exc:
            raise ScenarioError(source, exc.field, exc.reason) from None
        popups = [i for i, v in enumerate(file.dispersions.vary) if v.quantity.startswith("popups.")]
        if popups and not any(a.pops_up for a in appearances):
            raise ScenarioError(source, f"dispersions.vary[{popups[0]}].quantity", "disperses the pop-up threats' "
                                "positions, and no threat pops up; allowed: with a threat that carries appears_at or "
                                "appears_within, or threats.east / threats.north")
    scenario = Scenario(path=path, text=text, name=file.name, description=file.description, origin_lat=origin.lat,
                        origin_lon=origin.lon, threats=threats, vehicles=vehicles, wind=wind, run=run, source=source,
                        dispersions=dispersions, detectors=detectors, appearances=appearances,
                        terrain=terrain)
    checks.check_scan_periods(source, run, detectors)
    mission = _mission(scenario, file, extra)
    if terrain is not None and terrain.aware and mission is not None:
        # the missions plan their own problems (a rendezvous, looks, re-planning) over open ground
        raise ScenarioError(source, "terrain.planning", f"'aware' plans transit vehicles over the terrain, but this "
                            f"scenario flies the {getattr(mission, 'name', type(mission).__name__)!r} mission, which "
                            "plans over open ground; allowed: 'blind' with a mission, 'aware' without one")
    curved = next((i for i, v in enumerate(vehicles) if v.goal_curve is not None), None)
    if terrain is not None and terrain.aware and curved is not None:
        # a goal curve's end point is chosen over open ground (guidance.plan with the curve)
        raise ScenarioError(source, "terrain.planning", f"'aware' plans over the terrain to a goal point, but "
                            f"vehicles[{curved}] has a {vehicles[curved].goal_field}; allowed: 'blind' with a goal "
                            "line or circle, 'aware' with goal points")
    if run.check_feasibility and not (mission is not None and mission.plans_own_paths):
        for v, planner in zip(vehicles, planners):  # a mission that plans its own paths checks their time
            checks.check_flight_time(source, v, threats, planner, wind, run)
    return scenario if mission is None else dataclasses.replace(scenario, mission=mission)


def _airspeed_ranges(vehicles: Sequence[VehicleSpec], run: RunOptions) -> list[tuple[float, float]]:
    """Each vehicle's flyable true airspeeds: the interval of its aircraft's measured envelope at its
    altitude and bank limit that holds its speed (with ``run.check_feasibility`` false, the file format's
    sanity range, (0, MAX_SPEED])."""
    out = []
    for v in vehicles:
        interval = (math.nextafter(0.0, 1.0), MAX_SPEED)
        if run.check_feasibility:
            for lo, hi in measured_speed_ranges(v.aircraft, v.altitude, v.max_bank):
                if lo - 1e-9 <= v.speed <= hi + 1e-9:
                    interval = (lo, hi)
        out.append(interval)
    return out


def _threat_up(source: str, j: int, t: ThreatTable, terrain: TerrainSpec | None) -> float:
    """A threat's height above sea level: ``up``, or the terrain under it plus ``above_ground``."""
    if isinstance(t.above_ground, msgspec.UnsetType):
        return t.up
    field = f"threats[{j}].above_ground"
    if terrain is None:
        raise ScenarioError(source, field, "a height above the terrain needs a [terrain] table; allowed: up (m above "
                            "sea level) without one")
    if t.up != 0.0:
        raise ScenarioError(source, field, f"given with up = {t.up:g}; allowed: one of up (m above sea level) and "
                            "above_ground (m above the terrain)")
    return ground_height(source, f"threats[{j}]", terrain, t.east, t.north) + t.above_ground


def _detectors(source: str, threats: Sequence[ThreatTable]) -> tuple[Detector | None, ...]:
    """Each threat's detector (None without a ``detection`` table); empty when no threat has one."""
    out = []
    for j, t in enumerate(threats):
        if isinstance(t.detection, msgspec.UnsetType):
            out.append(None)
            continue
        if t.kind != "radar":
            raise ScenarioError(source, f"threats[{j}].detection", f"a {t.kind!r} threat has no detector: detection "
                                "models a radar's echo (SNR falling as r^-4); allowed: detection on kind 'radar' only")
        out.append(detector_of(t.detection))
    return tuple(out) if any(d is not None for d in out) else ()


def _appearances(source: str, threats: Sequence[ThreatTable], vehicles: Sequence[VehicleTable]) -> tuple[Appearance, ...]:
    """Each threat's :class:`Appearance`; empty when no threat carries ``appears_at``, ``appears_within`` or
    ``known_position``."""
    out = []
    for j, t in enumerate(threats):
        at, within = _optional(t.appears_at), _optional(t.appears_within)
        if at is not None and within is not None:
            raise ScenarioError(source, f"threats[{j}].appears_within", "a threat switches on at appears_at or "
                                "within appears_within, not both; allowed: one of them")
        known = None if isinstance(t.known_position, msgspec.UnsetType) else (t.known_position.east,
                                                                              t.known_position.north)
        refines = _optional(t.refines_within)
        if refines is not None and known is None:
            raise ScenarioError(source, f"threats[{j}].refines_within", "refines a known position: the estimate "
                                "moves from known_position toward the true east, north; allowed: with known_position")
        out.append(Appearance(at=at, within=within, known=known, refines_within=refines))
    if not any(a.pops_up or a.known is not None for a in out):
        for i, v in enumerate(vehicles):
            if not isinstance(v.plan.replan_period, msgspec.UnsetType):
                raise ScenarioError(source, f"vehicles[{i}].plan.replan_period", "re-plans a re-planning flight; "
                                    "allowed: with a threat that carries appears_at, appears_within or "
                                    "known_position")
        return ()
    if all(a.pops_up for a in out):
        raise ScenarioError(source, "threats", "every threat pops up: the take-off plan needs one known from "
                            "take-off; allowed: at least one threat without appears_at and appears_within")
    for i, v in enumerate(vehicles):
        if not isinstance(v.plan.length, msgspec.UnsetType):
            raise ScenarioError(source, f"vehicles[{i}].plan.length", "a re-planning flight (threats with "
                                "appears_at, appears_within or known_position) cannot keep an exact length; "
                                "allowed: plan.max_length")
    return tuple(out)


def _refuse_goal_curves(scenario: Scenario, mission: str) -> None:
    """A mission plans to goal points: a goal line or circle is the transit's only."""
    for i, v in enumerate(scenario.vehicles):
        if v.goal_curve is not None:
            raise ScenarioError(scenario.source, f"vehicles[{i}].{v.goal_field}", f"{mission} plans to goal points; "
                                "a goal curve is planned and flown by the transit only (a scenario without a "
                                "mission table or pop-up threats); allowed: goal { east, north }")


def _mission(scenario: Scenario, file: ScenarioFile, extra: dict[str, Any]) -> MissionSpec | None:
    """The mission of the file's mission table (at most one: a built-in one or a registered one)."""
    tables = {kind.table: (kind, getattr(file, kind.table)) for kind in BUILT_IN_MISSIONS
              if not isinstance(getattr(file, kind.table), msgspec.UnsetType)}
    kinds = {kind.table: kind for kind in registered_missions()}
    for name, value in extra.items():
        try:
            tables[name] = (kinds[name], decode(value, kinds[name].struct, prefix=(name,)))
        except FieldError as exc:
            raise ScenarioError(scenario.source, exc.field, exc.reason) from None
    if scenario.appearances:
        if tables:
            j = next(j for j, a in enumerate(scenario.appearances) if a.pops_up or a.known is not None)
            raise ScenarioError(scenario.source, f"threats[{j}]", f"appears_at, appears_within and known_position "
                                f"are flown by the re-planning mission, not with [{next(iter(tables))}]; allowed: "
                                "a scenario without a mission table")
        _refuse_goal_curves(scenario, "the re-planning mission (pop-up threats or known positions)")
        return REPLANNING
    if not tables:
        return None
    _refuse_goal_curves(scenario, " and ".join(f"[{name}]" for name in tables))
    if len(tables) > 1:
        names = " and ".join(f"[{name}]" for name in tables)
        raise ScenarioError(scenario.source, next(iter(tables)), f"the file declares two missions, {names}; allowed: "
                            "at most one mission table (each mission plans the vehicles' paths its own way)")
    kind, table = next(iter(tables.values()))
    mission = kind.build(table, scenario)
    if not isinstance(mission, MissionSpec):
        raise TypeError(f"the [{kind.table}] mission's build made {mission!r}, which lacks name, plans_own_paths "
                        "or plan (rosefly.sim.scenario.model.MissionSpec)")
    return mission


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

    Examples
    --------
    >>> from pathlib import Path
    >>> import rosefly.sim
    >>> shipped = Path(rosefly.sim.__file__).resolve().parents[1] / "scenarios"
    >>> s = load_scenario(shipped / "radar_symmetric.toml")
    >>> s.name, len(s.threats), [v.name for v in s.vehicles]
    ('radar_symmetric', 1, ['c172'])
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
