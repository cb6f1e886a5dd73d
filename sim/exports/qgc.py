"""QGroundControl ``.plan`` files (JSON): one vehicle's route as a mission of NAV_WAYPOINT items.

The layout is QGroundControl's documented Plan format (docs.qgroundcontrol.com, "Plan File Format"):
``fileType`` ``"Plan"``, ``version`` 1, ``groundStation``, ``mission`` (version 2, ``items`` of
``SimpleItem``\\ s, ``plannedHomePosition`` ``[lat, lon, alt]``), ``geoFence`` and ``rallyPoints``.
The home position is the route's start; every other waypoint is a ``MAV_CMD_NAV_WAYPOINT`` (16)
in ``MAV_FRAME_GLOBAL`` (0): altitude above mean sea level, ``AltitudeMode`` 2 (absolute), with
rosefly's altitude above its sea level (the WGS84 ellipsoid, see :mod:`.routes`). The decimation's
numbers are under the top-level key ``"rosefly"`` (QGroundControl ignores keys it does not know).
"""

from __future__ import annotations

import json
from typing import Any

from .routes import Route

__all__ = ["plan_document", "plan_text", "MAV_CMD_NAV_WAYPOINT", "MAV_FRAME_GLOBAL"]

MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0  # altitude above mean sea level
MAV_TYPE_FIXED_WING = 1
MAV_AUTOPILOT_GENERIC = 0
ALTITUDE_MODE_ABSOLUTE = 2  # QGroundControl's AltitudeMode: 1 relative to home, 2 AMSL


def plan_document(route: Route, scenario_name: str) -> dict[str, Any]:
    """The ``.plan`` JSON document of ``route`` (degrees, metres AMSL, m/s)."""
    items = [{"AMSLAltAboveTerrain": None, "Altitude": route.altitude, "AltitudeMode": ALTITUDE_MODE_ABSOLUTE,
              "autoContinue": True, "command": MAV_CMD_NAV_WAYPOINT, "doJumpId": n, "frame": MAV_FRAME_GLOBAL,
              "params": [0, 0, 0, None, float(lat), float(lon), route.altitude], "type": "SimpleItem"}
             for n, (lat, lon) in enumerate(zip(route.latitude[1:], route.longitude[1:]), start=1)]
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {"cruiseSpeed": route.speed, "firmwareType": MAV_AUTOPILOT_GENERIC,
                    "globalPlanAltitudeMode": ALTITUDE_MODE_ABSOLUTE, "hoverSpeed": route.speed, "items": items,
                    "plannedHomePosition": [float(route.latitude[0]), float(route.longitude[0]), route.altitude],
                    "vehicleType": MAV_TYPE_FIXED_WING, "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
        "rosefly": {"scenario": scenario_name, "vehicle": route.vehicle, "altitude_frame": "AMSL (WGS84 ellipsoid)",
                    **route.decimation.summary()},
    }


def plan_text(route: Route, scenario_name: str) -> str:
    """The ``.plan`` file's text (coordinates to full double precision)."""
    return json.dumps(plan_document(route, scenario_name), indent=4, allow_nan=False) + "\n"
