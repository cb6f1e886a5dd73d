"""KML 2.2 (Google Earth): routes as LineStrings, threats as Points, exposure-rate rings as Polygons.

Coordinates are ``longitude,latitude,altitude`` (deg, deg, m). Routes and threats use
``altitudeMode`` ``absolute`` (metres above sea level: rosefly's altitude above its sea level,
the WGS84 ellipsoid, :mod:`.routes`); rings are drawn on the ground (``clampToGround``). A route's
decimation numbers are its Placemark's ``ExtendedData``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from rosefly.aircraft.geodesy import MapProjection
from rosefly.guidance.threats import Threat

from .rings import Ring
from .routes import Route, geodetic, threat_kind

__all__ = ["kml_text", "KML_NAMESPACE"]

KML_NAMESPACE = "http://www.opengis.net/kml/2.2"


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attributes: str) -> ET.Element:
    element = ET.SubElement(parent, f"{{{KML_NAMESPACE}}}{tag}", attributes)
    if text is not None:
        element.text = text
    return element


def _coordinates(lat, lon, height: float | None = None) -> str:
    if height is None:
        return " ".join(f"{float(b)!r},{float(a)!r}" for a, b in zip(lat, lon))
    return " ".join(f"{float(b)!r},{float(a)!r},{float(height)!r}" for a, b in zip(lat, lon))


def kml_text(scenario_name: str, projection: MapProjection, routes: Sequence[Route], threats: Sequence[Threat],
             rings: Sequence[Ring]) -> str:
    """The KML document's text."""
    ET.register_namespace("", KML_NAMESPACE)
    root = ET.Element(f"{{{KML_NAMESPACE}}}kml")
    doc = _sub(root, "Document")
    _sub(doc, "name", scenario_name)
    for r in routes:
        mark = _sub(doc, "Placemark")
        _sub(mark, "name", f"{r.vehicle} route")
        data = _sub(mark, "ExtendedData")
        for key, value in r.decimation.summary().items():
            _sub(_sub(data, "Data", name=key), "value", repr(value) if isinstance(value, float) else str(value))
        line = _sub(mark, "LineString")
        _sub(line, "altitudeMode", "absolute")
        _sub(line, "coordinates", _coordinates(r.latitude, r.longitude, r.altitude))
    for n, t in enumerate(threats):
        lat, lon, _, _ = projection.inverse(t.east, t.north)
        mark = _sub(doc, "Placemark")
        _sub(mark, "name", f"{threat_kind(t)} {n}")
        _sub(mark, "description", f"power {t.power!r}, up {t.up!r} m, exponent {t.exponent}")
        point = _sub(mark, "Point")
        _sub(point, "altitudeMode", "absolute")
        _sub(point, "coordinates", f"{lon!r},{lat!r},{float(t.up)!r}")
    for ring in rings:
        for parts in ring.polygons:
            mark = _sub(doc, "Placemark")
            _sub(mark, "name", f"exposure rate {ring.level:.3g} per m")
            polygon = _sub(mark, "Polygon")
            _sub(polygon, "altitudeMode", "clampToGround")
            for n, part in enumerate(parts):
                boundary = _sub(polygon, "outerBoundaryIs" if n == 0 else "innerBoundaryIs")
                lat, lon = geodetic(projection, part)
                _sub(_sub(boundary, "LinearRing"), "coordinates", _coordinates(lat, lon))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
