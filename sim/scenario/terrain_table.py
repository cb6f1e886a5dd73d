"""The ground under a scenario, as its file declares it: the ``[terrain]`` table and heights above it.

``[terrain] source = "jacksboro"`` (matplotlib's sample elevation model, :meth:`rosefly.guidance.Terrain.sample`)
or a file (``.npz`` in matplotlib's layout, ``.tif`` / ``.tiff`` through the optional extra
``rosefly[terrain]``), relative to the scenario file; the grid is projected onto the planning plane
about ``[world] origin``. ``refraction`` is the effective-Earth factor of the radars' line of sight
(4/3) and ``min_clearance`` the least height above the terrain a vehicle's start and goal may have.
A threat may give its height as ``above_ground`` (m above the terrain under it) instead of ``up``, and a
vehicle ``above_ground`` (terrain following: m above the terrain ahead) instead of ``altitude``. A vehicle's
start and goal lie at least ``min_clearance`` above the terrain (at load, :func:`check_clearance`), and so
does an ``altitude`` vehicle's planned path (when a flight plans it, :func:`check_path`).
``planning = "aware"`` plans every vehicle knowing what the terrain hides at its height (the global
planner over the masking rasters, :mod:`rosefly.guidance.masking`), ``"blind"`` (the default) over
open ground. In flight a threat counts only while it sees the vehicle (:mod:`rosefly.sim.meters.visibility`).
A scenario without ``[terrain]`` is flown over no terrain, as before.
"""

# No `from __future__ import annotations`: the file format's annotations are evaluated when its classes are
# made (as in sim/scenario/file_format.py), so that a field's metadata can use the names of this module.

import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import msgspec
import numpy as np

from rosefly.guidance.line_of_sight import STANDARD_REFRACTION
from rosefly.guidance.terrain import SAMPLES, Terrain, TerrainError

from ..file_schema import FileStruct, number, text
from .model import ScenarioError, TerrainSpec

__all__ = ["TerrainTable", "PLANNING", "TERRAIN_FILES", "terrain_of", "ground_height", "vehicle_height",
           "check_clearance", "check_path", "check_paths", "PATH_STEP"]

PLANNING = ("blind", "aware")
"""The values of ``terrain.planning``: plan over open ground (the default), or knowing what the terrain hides."""

TERRAIN_FILES = (".npz", ".tif", ".tiff")
"""File suffixes ``terrain.source`` accepts (besides the names of :data:`rosefly.guidance.terrain.SAMPLES`)."""


class TerrainTable(FileStruct, kw_only=True):
    """The terrain under the scenario: an elevation model and the radars' refraction."""

    source: Annotated[str, text("a sample name or an elevation file", "'jacksboro' (matplotlib's sample DEM) or "
                                "an .npz / GeoTIFF file relative to the scenario file", pattern=r"\S",
                                examples=tuple(SAMPLES))]
    refraction: Annotated[float, number("(effective-Earth factor k)", "Radar refraction: rays are straight over an "
                                        "Earth of radius k R (4/3: standard atmosphere; 1: geometric)",
                                        gt=0.0, le=100.0)] = STANDARD_REFRACTION
    min_clearance: Annotated[float, number("m", "Least height above the terrain of every vehicle's start, goal "
                                           "and planned path (altitude vehicles), and least above_ground",
                                           ge=0.0, le=10_000.0)] = 0.0
    planning: Annotated[str, text("'blind' or 'aware'", "How the vehicles' paths are planned: 'blind' over open "
                                  "ground (the terrain only hides in flight), 'aware' knowing what the terrain "
                                  "hides at each vehicle's altitude (the global planner)",
                                  choices=lambda: PLANNING)] = "blind"


@functools.lru_cache(maxsize=8)
def _load(source: str, path: str | None, mtime: float, origin: tuple[float, float]) -> Terrain:
    """One resampling per source and origin in a process (a batch plans and flies each file more than once)."""
    if path is None:
        return Terrain.sample(source, origin=origin)
    if path.lower().endswith(".npz"):
        return Terrain.from_npz(path, origin=origin)
    return Terrain.from_geotiff(path, origin=origin)


def terrain_of(table: TerrainTable, source: str, folder: Path | None, origin: tuple[float, float]) -> TerrainSpec:
    """The :class:`TerrainSpec` of a decoded ``[terrain]`` table.

    Parameters
    ----------
    table : TerrainTable
    source : str
        The scenario (file), for errors.
    folder : Path or None
        The scenario file's folder, where a file is found (None: the working directory).
    origin : tuple of float
        The world origin (lat, lon), deg: the terrain is projected about it.

    Raises
    ------
    ScenarioError
        On ``terrain.source``: an unknown sample, a missing file, a suffix not allowed, an unreadable grid,
        or a grid that does not cover the origin's surroundings.
    """
    name = table.source
    path = None
    if name not in SAMPLES:
        p = Path(name)
        if p.suffix.lower() not in TERRAIN_FILES:
            raise ScenarioError(source, "terrain.source", f"{name!r} is neither a sample nor an elevation file; "
                                f"allowed: {', '.join(map(repr, SAMPLES))} or a file ending "
                                f"{', '.join(TERRAIN_FILES)}")
        if not p.is_absolute() and folder is not None:
            p = folder / p
        if not p.is_file():
            raise ScenarioError(source, "terrain.source", f"no such elevation file {str(p)!r} (a file is found "
                                "relative to the scenario file's folder)")
        path = str(p)
    try:
        terrain = _load(name, path, 0.0 if path is None else Path(path).stat().st_mtime, tuple(origin))
    except TerrainError as exc:
        raise ScenarioError(source, "terrain.source", str(exc)) from None
    return TerrainSpec(terrain=terrain, refraction=table.refraction, min_clearance=table.min_clearance,
                       source=name, planning=table.planning)


def _bounds_text(terrain: Terrain) -> str:
    west, east, south, north = terrain.bounds
    return f"east [{west:.0f}, {east:.0f}] m and north [{south:.0f}, {north:.0f}] m about the world origin"


def ground_height(source: str, field: str, spec: TerrainSpec, east: float, north: float) -> float:
    """The terrain's height under a point, m above sea level.

    Raises
    ------
    ScenarioError
        On ``field``: the point lies beyond the terrain's grid (or where it is unknown).
    """
    z = float(spec.terrain.elevation(east, north))
    if math.isnan(z):
        raise ScenarioError(source, field, f"({east:g}, {north:g}) m lies beyond the terrain {spec.source!r}, which "
                            f"covers {_bounds_text(spec.terrain)}; allowed: a position over the terrain")
    return z


def vehicle_height(source: str, i: int, v, terrain: TerrainSpec | None,
                   start: tuple[float, float]) -> tuple[float, float | None]:
    """A vehicle table's altitude above sea level (m; the start's, for terrain following) and its
    height above the terrain (m; None for an ``altitude`` vehicle); ``start`` is its start's east and
    north, m.

    Raises
    ------
    ScenarioError
        On ``vehicles[i].altitude`` when neither it nor ``above_ground`` is given, or on
        ``vehicles[i].above_ground`` when both are, or without a ``[terrain]`` table.
    """
    has_altitude, has_height = (not isinstance(x, msgspec.UnsetType) for x in (v.altitude, v.above_ground))
    if has_altitude and has_height:
        raise ScenarioError(source, f"vehicles[{i}].above_ground", "a vehicle holds an altitude or a height above the "
                            "terrain, not both; allowed: one of altitude (m above sea level) or above_ground (m above "
                            "the terrain)")
    if not has_height:
        if not has_altitude:
            raise ScenarioError(source, f"vehicles[{i}].altitude", "missing; allowed: altitude (m above sea level) "
                                "or, with a [terrain] table, above_ground (m above the terrain)")
        return v.altitude, None
    if terrain is None:
        raise ScenarioError(source, f"vehicles[{i}].above_ground", "terrain following needs a [terrain] table; "
                            "allowed: altitude (m above sea level), or a [terrain] table")
    if v.above_ground < terrain.min_clearance:
        raise ScenarioError(source, f"vehicles[{i}].above_ground", f"{v.above_ground:g} m is below "
                            f"terrain.min_clearance; allowed: at least {terrain.min_clearance:g} m")
    z = ground_height(source, f"vehicles[{i}].start", terrain, *start)
    return z + v.above_ground, v.above_ground


def check_clearance(source: str, spec: TerrainSpec, vehicles: Sequence) -> None:
    """Every vehicle's start and goal lie over the terrain, at least ``min_clearance`` above it.

    Raises
    ------
    ScenarioError
        On ``vehicles[i].start`` / ``.goal`` beyond the grid, or ``vehicles[i].altitude`` too low.
    """
    for i, v in enumerate(vehicles):
        for end, (east, north) in (("start", v.start), ("goal", v.goal)):
            _check_end(source, spec, i, v, end, end, east, north)


def _check_end(source: str, spec: TerrainSpec, i: int, v, field: str, where: str, east: float,
               north: float) -> None:
    """One end of vehicle ``i``'s path (m) lies over the terrain (else an error on ``vehicles[i].<field>``)
    and, for an ``altitude`` vehicle, ``min_clearance`` above it (else on ``vehicles[i].altitude``, saying
    ``where``: "start", "goal", the plan's end on a goal curve)."""
    z = ground_height(source, f"vehicles[{i}].{field}", spec, east, north)
    if v.above_ground is None and v.altitude - z < spec.min_clearance:
        raise ScenarioError(source, f"vehicles[{i}].altitude", f"{v.altitude:g} m is {v.altitude - z:.1f} m "
                            f"above the terrain at the {where} ({z:.1f} m); allowed: at least "
                            f"{z + spec.min_clearance:.1f} m (terrain + terrain.min_clearance "
                            f"{spec.min_clearance:g} m)")


PATH_STEP = 0.5
"""A planned path is checked every this many terrain spacings (half a cell) along it."""


def check_path(source: str, spec: TerrainSpec, index: int, vehicle, path) -> None:
    """An ``altitude`` vehicle's planned path lies at least ``min_clearance`` above the terrain everywhere
    (sampled every :data:`PATH_STEP` terrain spacings); a terrain-following vehicle's always does.

    Parameters
    ----------
    source : str
        The scenario, for errors.
    spec : TerrainSpec
    index : int
        The vehicle's position in the scenario.
    vehicle : VehicleSpec
    path : array_like, shape (N, 2)
        The planned path, east and north, m.

    Raises
    ------
    ScenarioError
        On ``vehicles[index].altitude``, naming the vehicle, where the path passes lowest and by how much;
        on the goal line or circle when the plan ends beyond the terrain's grid.
    """
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    if vehicle.goal_curve is not None:
        # a goal line's or circle's end is the plan's (the load checked the curve's nearest point): it lies
        # over the terrain and, at a fixed altitude, min_clearance above it, as a goal point must
        _check_end(source, spec, index, vehicle, vehicle.goal_field, f"plan's end on the {vehicle.goal_field}",
                   float(p[-1, 0]), float(p[-1, 1]))
    if vehicle.above_ground is not None:
        return
    step = PATH_STEP * spec.terrain.spacing
    chords = np.hypot(*np.diff(p, axis=0).T)
    pieces = np.maximum(1, np.ceil(chords / step)).astype(int)
    points = [p[:1]] + [a + np.arange(1, k + 1)[:, None] / k * (b - a) for a, b, k in zip(p[:-1], p[1:], pieces)]
    points = np.vstack(points)
    z = spec.terrain.elevation(points[:, 0], points[:, 1])
    clearance = vehicle.altitude - z
    if np.all(np.isnan(clearance)) or np.nanmin(clearance) >= spec.min_clearance:
        return
    k = int(np.nanargmin(clearance))
    raise ScenarioError(source, f"vehicles[{index}].altitude", f"vehicle {vehicle.name!r}'s planned path passes "
                        f"{clearance[k]:.1f} m above the terrain at east {points[k, 0]:.0f} m, north "
                        f"{points[k, 1]:.0f} m (terrain {z[k]:.1f} m); allowed: an altitude of at least "
                        f"{np.nanmax(z) + spec.min_clearance:.1f} m along it (terrain + terrain.min_clearance "
                        f"{spec.min_clearance:g} m), or above_ground (terrain following)")


def check_paths(scenario, tasks: Sequence) -> None:
    """:func:`check_path` of every vehicle's planned task (a scenario without terrain has nothing to check):
    what a flight, a campaign's nominal plan and ``rosefly plan`` check of the tasks they plan."""
    if scenario.terrain is None:
        return
    for i, (spec, task) in enumerate(zip(scenario.vehicles, tasks)):
        check_path(scenario.source, scenario.terrain, i, spec, task.plan.path)
