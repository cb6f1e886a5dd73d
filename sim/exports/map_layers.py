"""A flight's map layers: its plans, threats and rings of equal exposure rate as GeoJSON documents, one per
layer, for the ``foxglove.GeoJSON`` messages of a flight log (``[run] map = true``).

Foxglove's Map panel draws every ``foxglove.GeoJSON`` topic as a layer over the vehicles'
``foxglove.LocationFix`` tracks, so the three layers are three topics (each can be shown or hidden):
``/map/plans`` (each vehicle's full plan, a LineString at its altitude), ``/map/threats`` (Points at
their heights ``up``) and ``/map/rings`` (MultiPolygons where the summed exposure rate is at least the
highest rate the plans meet, and 1/10 and 1/100 of it, :mod:`.rings`). The features are those of
``rosefly export --format geojson`` (:mod:`.geojson`: the same properties, RFC 7946 positions
``[longitude, latitude, height]``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rosefly.aircraft.geodesy import MapProjection
from rosefly.guidance.threats import Threat

from ..logs.schema import MAP_TOPICS
from .geojson import geojson_text, plan_feature, ring_features, threat_features
from .rings import rate_rings
from .routes import geodetic

__all__ = ["MAP_TOPICS", "map_layers"]



def map_layers(projection: MapProjection, vehicles: Sequence[str], paths: Sequence[np.ndarray],
               altitudes: Sequence[float], threats: Sequence[Threat]) -> dict[str, str]:
    """The GeoJSON text of each map layer, by topic (:data:`MAP_TOPICS`).

    Parameters
    ----------
    projection : MapProjection
        The scenario's planning plane.
    vehicles : sequence of str
        The vehicles' names.
    paths : sequence of numpy.ndarray, shape (N, 2)
        Their plans' vertices, east/north m.
    altitudes : sequence of float
        Their altitudes above sea level (the WGS84 ellipsoid), m.
    threats : sequence of Threat

    Returns
    -------
    dict of str to str
        Topic -> a FeatureCollection as JSON text (a layer with nothing to draw is an empty collection).
    """
    plans = []
    for name, path, altitude in zip(vehicles, paths, altitudes, strict=True):
        lat, lon = geodetic(projection, path)
        plans.append(plan_feature(name, lat, lon, float(altitude)))
    rings = rate_rings(threats, [np.asarray(p, dtype=float) for p in paths])
    layers = (plans, threat_features(projection, threats), ring_features(projection, rings))
    return {topic: geojson_text({"type": "FeatureCollection", "features": features})
            for topic, features in zip(MAP_TOPICS, layers)}
