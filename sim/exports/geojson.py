"""GeoJSON (RFC 7946): routes and plans as LineStrings, threats as Points, exposure-rate rings as Polygons.

Positions are ``[longitude, latitude, height]`` in degrees and metres; RFC 7946's height is above
the WGS84 ellipsoid, which is rosefly's sea level, so altitudes and threat heights are written as
they are. Each feature has a ``kind`` property: ``"route"`` (the decimated waypoints, with the
decimation's numbers), ``"plan"`` (the full plan), ``"threat"`` (``threat_kind``, ``power``, ``up``
m, ``exponent``, ``index``) and ``"ring"`` (a MultiPolygon where the summed exposure rate is at
least ``level`` per metre, :mod:`.rings`; exterior rings counterclockwise, holes clockwise).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from rosefly.aircraft.geodesy import MapProjection
from rosefly.guidance.threats import Threat

from .rings import Ring
from .routes import Route, geodetic, threat_kind

__all__ = ["feature_collection", "geojson_text", "plan_feature", "threat_features", "ring_features"]


def _positions(lat: np.ndarray, lon: np.ndarray, height: float | None = None) -> list[list[float]]:
    if height is None:
        return [[float(b), float(a)] for a, b in zip(lat, lon)]
    return [[float(b), float(a), float(height)] for a, b in zip(lat, lon)]


def _signed_area(lonlat: list[list[float]]) -> float:
    x, y = np.array(lonlat)[:, 0], np.array(lonlat)[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def _ring_geometry(projection: MapProjection, ring: Ring) -> dict[str, Any]:
    polygons = []
    for parts in ring.polygons:
        rings = []
        for n, part in enumerate(parts):
            lat, lon = geodetic(projection, part)
            coords = _positions(lat, lon)
            coords[-1] = coords[0]  # closed exactly
            if (_signed_area(coords) > 0.0) != (n == 0):  # exterior counterclockwise, holes clockwise
                coords.reverse()
            rings.append(coords)
        polygons.append(rings)
    return {"type": "MultiPolygon", "coordinates": polygons}


def plan_feature(vehicle: str, latitude: np.ndarray, longitude: np.ndarray, altitude: float) -> dict[str, Any]:
    """A vehicle's full plan as a LineString feature (``kind`` ``"plan"``), at its altitude (m)."""
    return {"type": "Feature", "geometry": {"type": "LineString", "coordinates": _positions(
        latitude, longitude, altitude)}, "properties": {"kind": "plan", "vehicle": vehicle}}


def threat_features(projection: MapProjection, threats: Sequence[Threat]) -> list[dict[str, Any]]:
    """Each threat as a Point feature (``kind`` ``"threat"``) at its height ``up`` (m)."""
    features = []
    for n, t in enumerate(threats):
        lat, lon, _, _ = projection.inverse(t.east, t.north)
        features.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat, t.up]},
                         "properties": {"kind": "threat", "index": n, "threat_kind": threat_kind(t),
                                        "power": t.power, "up": t.up, "exponent": t.exponent}})
    return features


def ring_features(projection: MapProjection, rings: Sequence[Ring]) -> list[dict[str, Any]]:
    """Each ring that has a region as a MultiPolygon feature (``kind`` ``"ring"``, its ``level``)."""
    return [{"type": "Feature", "geometry": _ring_geometry(projection, ring),
             "properties": {"kind": "ring", "level": ring.level, "unit": "exposure rate per m"}}
            for ring in rings if ring.polygons]


def feature_collection(scenario_name: str, projection: MapProjection, routes: Sequence[Route],
                       threats: Sequence[Threat], rings: Sequence[Ring]) -> dict[str, Any]:
    """The FeatureCollection of a scenario's routes, plans, threats and rings."""
    features: list[dict[str, Any]] = []
    for r in routes:
        features.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": _positions(
            r.latitude, r.longitude, r.altitude)}, "properties": {"kind": "route", "vehicle": r.vehicle,
                                                                "altitude_m": r.altitude, **r.decimation.summary()}})
        features.append(plan_feature(r.vehicle, r.plan_latitude, r.plan_longitude, r.altitude))
    features += threat_features(projection, threats)
    features += ring_features(projection, rings)
    return {"type": "FeatureCollection", "features": features, "rosefly": {"scenario": scenario_name,
            "height": "m above the WGS84 ellipsoid (rosefly's sea level)"}}


def geojson_text(document: dict[str, Any]) -> str:
    """The document as JSON text (full double precision, no NaN)."""
    return json.dumps(document, allow_nan=False) + "\n"
