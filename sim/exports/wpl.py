"""MAVLink waypoint files, ``QGC WPL 110``: one vehicle's route as tab-separated mission items.

The format (mavlink.io, "File Formats"): the line ``QGC WPL 110``, then one line per item,
``INDEX CURRENT FRAME COMMAND PARAM1 PARAM2 PARAM3 PARAM4 LAT LON ALT AUTOCONTINUE`` separated by
tabs. Item 0 is the home position (ArduPilot's convention), the route's start, marked current; the
others are ``MAV_CMD_NAV_WAYPOINT`` (16). Every item is in ``MAV_FRAME_GLOBAL`` (0): altitude above
mean sea level, here rosefly's altitude above its sea level (the WGS84 ellipsoid, :mod:`.routes`).
The format has no place for metadata: ``rosefly export`` prints the decimation's numbers.
"""

from __future__ import annotations

from .routes import Route

__all__ = ["wpl_text", "HEADER"]

HEADER = "QGC WPL 110"
_WAYPOINT = 16
_GLOBAL = 0


def wpl_text(route: Route) -> str:
    """The waypoint file's text (coordinates to full double precision)."""
    lines = [HEADER]
    for n, (lat, lon) in enumerate(zip(route.latitude, route.longitude)):
        fields = (n, 1 if n == 0 else 0, _GLOBAL, _WAYPOINT, 0, 0, 0, 0, repr(float(lat)), repr(float(lon)),
                  repr(float(route.altitude)), 1)
        lines.append("\t".join(str(f) for f in fields))
    return "\n".join(lines) + "\n"
