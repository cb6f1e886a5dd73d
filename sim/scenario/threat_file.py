"""Threats from a map file: ``threats = { file = "threats.geojson" }``, a GeoJSON FeatureCollection of Points.

Each feature is one threat. Its geometry is a ``Point`` at ``[longitude, latitude]`` (deg, RFC 7946's
order), converted to the planning plane's east and north through the scenario's origin
(:class:`rosefly.aircraft.geodesy.MapProjection`, the projection every other geodetic position of
rosefly goes through); its ``properties`` are the keys of a ``[[threats]]`` table but ``east`` and
``north`` (``kind``, ``power``, ``up``, ``detection``, ...), decoded by the same declaration
(:class:`~rosefly.sim.scenario.file_format.ThreatTable`), so a file threat and an inline threat
obey one set of rules. A third coordinate (a height) is refused: RFC 7946's heights are above the
ellipsoid and a threat's height is its ``up`` property, and two places for one number would
disagree.

Errors name the GeoJSON file (and the scenario that reads it) and the feature, e.g.
``radar_field.geojson (threats.file of radar_field_geojson.toml): features[3].properties.power: 0 is
out of range; allowed: a number > 0``. The checks run after loading (the threats' extent, detection,
appearances) name ``threats[j]``, which is feature ``j``.
"""

from __future__ import annotations

import json
import math
import reprlib
from pathlib import Path
from typing import Any

from rosefly.aircraft.geodesy import MapProjection

from ..file_schema import FieldError, decode
from .file_format import ThreatFileTable, ThreatTable
from .limits import MAX_COORDINATE
from .model import ScenarioError

__all__ = ["threat_tables", "threat_file_path"]

_FIELD = "threats.file"


def threat_file_path(table: ThreatFileTable, folder: Path | None) -> Path:
    """Where a threat file is: its name, relative to the scenario file's folder (None: the working
    directory) unless absolute."""
    path = Path(table.file)
    return path if path.is_absolute() or folder is None else folder / path


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def _read(path: Path, source: str) -> Any:
    if not path.is_file():
        raise ScenarioError(source, _FIELD, f"no such threat file {str(path)!r} (a file is found relative to the "
                            "scenario file's folder)")
    try:
        return json.loads(path.read_text(encoding="utf-8"), parse_constant=_reject_constant)
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, _FIELD, f"cannot read the threat file {str(path)!r}: {exc}") from None
    except ValueError as exc:  # json.JSONDecodeError names the line and column
        raise ScenarioError(source, _FIELD, f"the threat file {str(path)!r} is not JSON: {exc}") from None
    except RecursionError:  # json parses nested arrays and objects recursively
        raise ScenarioError(source, _FIELD, f"the threat file {str(path)!r} nests arrays or objects too deeply; a "
                            "threat file nests a few levels at most") from None


def _number(value: object) -> bool:
    """A finite JSON number (an integer too large for a float, e.g. 300 digits, is not one)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _position(where: str, feature: dict[str, Any], label: str) -> tuple[float, float]:
    """The ``[longitude, latitude]`` of a Point feature, checked; returns (lat, lon) in deg."""
    geometry = feature.get("geometry")
    if not isinstance(geometry, dict) or geometry.get("type") != "Point":
        got = geometry.get("type") if isinstance(geometry, dict) else geometry
        raise ScenarioError(label, f"{where}.geometry", f"a threat is a Point, got {got!r}; allowed: "
                            '{"type": "Point", "coordinates": [longitude, latitude]}')
    coords = geometry.get("coordinates")
    if isinstance(coords, list) and len(coords) == 3 and all(_number(c) for c in coords):
        raise ScenarioError(label, f"{where}.geometry.coordinates", f"{coords!r} has a height; allowed: "
                            "[longitude, latitude] in deg, the threat's height in properties.up (m above sea level)")
    if not (isinstance(coords, list) and len(coords) == 2 and all(_number(c) for c in coords)):
        raise ScenarioError(label, f"{where}.geometry.coordinates", f"expected [longitude, latitude], two finite "
                            f"numbers in deg, got {reprlib.repr(coords)}")
    lon, lat = float(coords[0]), float(coords[1])
    if not (-180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0):
        raise ScenarioError(label, f"{where}.geometry.coordinates", f"[{lon!r}, {lat!r}] is out of range; allowed: "
                            "[longitude in [-180, 180], latitude in [-90, 90]] deg (longitude first, as RFC 7946 "
                            "orders them)")
    return lat, lon


def threat_tables(table: ThreatFileTable, source: str, folder: Path | None,
                  origin: tuple[float, float]) -> list[ThreatTable]:
    """The ``[[threats]]`` tables of a GeoJSON threat file, in feature order.

    Parameters
    ----------
    table : ThreatFileTable
        The scenario's ``threats = { file = ... }``.
    source : str
        The scenario (file), for errors.
    folder : Path or None
        The scenario file's folder, where the threat file is found (None: the working directory).
    origin : (float, float)
        ``world.origin`` latitude and longitude, deg: the planning plane's origin.

    Returns
    -------
    list of ThreatTable
        One per feature, ``east`` and ``north`` (m) projected from the feature's position.

    Raises
    ------
    ScenarioError
        A missing or unreadable file, a document that is not a FeatureCollection of at least one
        Point feature, a position with a height or out of range, or properties a ``[[threats]]``
        table refuses (the source names the GeoJSON file and the scenario, the field the feature:
        ``features[3].properties.power``).
    """
    path = threat_file_path(table, folder)
    document = _read(path, source)
    label = f"{path} ({_FIELD} of {source})"
    if not isinstance(document, dict) or document.get("type") != "FeatureCollection":
        got = document.get("type") if isinstance(document, dict) else type(document).__name__
        raise ScenarioError(label, "type", f"expected a GeoJSON FeatureCollection, got {got!r}; allowed: "
                            '{"type": "FeatureCollection", "features": [Point features, one per threat]}')
    features = document.get("features")
    if not isinstance(features, list) or not features:
        raise ScenarioError(label, "features", f"expected a list of at least one Point feature (one per threat), "
                            f"got {features!r}")
    projection = MapProjection(*origin)
    out = []
    for i, feature in enumerate(features):
        where = f"features[{i}]"
        if not isinstance(feature, dict) or feature.get("type") != "Feature":
            raise ScenarioError(label, where, 'expected a GeoJSON Feature {"type": "Feature", "geometry": '
                                '{"type": "Point", ...}, "properties": {...}}, got ' + repr(feature)[:200])
        lat, lon = _position(where, feature, label)
        properties = feature.get("properties")
        properties = {} if properties is None else properties  # RFC 7946 allows null
        if not isinstance(properties, dict):
            raise ScenarioError(label, f"{where}.properties", f"expected an object of the threat's keys, got "
                                f"{properties!r}")
        for key in ("east", "north"):
            if key in properties:
                raise ScenarioError(label, f"{where}.properties.{key}", "a file threat's position is its "
                                    "geometry; allowed: the [[threats]] keys but east and north")
        east, north, _, _ = projection.forward(lat, lon)
        if max(abs(east), abs(north)) > MAX_COORDINATE:
            raise ScenarioError(label, f"{where}.geometry.coordinates", f"lies {math.hypot(east, north) / 1e3:.0f} "
                                f"km from world.origin {origin}; allowed: within {MAX_COORDINATE / 1e3:.0f} km "
                                "east and north of it (and the planning plane's extent, checked next), at [longitude, "
                                "latitude]: longitude first, as RFC 7946 orders them")
        try:
            out.append(decode({**properties, "east": east, "north": north}, ThreatTable,
                              prefix=("features", i, "properties")))
        except FieldError as exc:
            raise ScenarioError(label, exc.field, exc.reason) from None
    return out
