"""Tacview ACMI 2.2 text from a flown log: each vehicle's track with its attitude, threats as ground objects.

The header is ``FileType=text/acmi/tacview`` and ``FileVersion=2.2``; global properties are lines of
object 0 (``ReferenceTime``, ``ReferenceLongitude``, ``ReferenceLatitude``, ``Title``, ``Comments``).
Each ``#t`` line starts the frame at ``t`` seconds after the reference time (simulation time; the
reference time is a fixed 2000-01-01T00:00:00Z, a log has no wall clock). An object line is its
hexadecimal id, then ``T=lon|lat|alt|roll|pitch|yaw``: longitude and latitude in degrees relative to
the reference (the scenario's origin), altitude in metres above sea level (rosefly's altitude
above the WGS84 ellipsoid, :mod:`.routes`), roll positive right wing down, pitch positive nose up,
yaw the true heading clockwise from north, all in degrees. Threats are ground objects at t = 0
(``Type=Ground+AntiAircraft`` for a radar, ``Ground+Static`` for a passive sensor).
"""

from __future__ import annotations

import math

from ..logs.reader import FlightLog

__all__ = ["acmi_text", "REFERENCE_TIME", "vehicle_id", "threat_id"]

REFERENCE_TIME = "2000-01-01T00:00:00Z"
_TYPES = {"radar": "Ground+AntiAircraft", "passive": "Ground+Static"}


def vehicle_id(n: int) -> str:
    """The ACMI object id (hexadecimal) of the n-th vehicle (from 0)."""
    return format(0x100 + n, "x")


def threat_id(n: int) -> str:
    """The ACMI object id (hexadecimal) of the n-th threat (from 0)."""
    return format(0x1000 + n, "x")


def _number(value: float) -> str:
    return repr(float(value))


def acmi_text(log: FlightLog, origin_lat: float, origin_lon: float) -> str:
    """The ACMI text of a flight log whose scenario's origin is ``(origin_lat, origin_lon)`` deg."""
    from rosefly.aircraft.geodesy import MapProjection

    projection = MapProjection(origin_lat, origin_lon)
    lines = ["FileType=text/acmi/tacview", "FileVersion=2.2", f"0,ReferenceTime={REFERENCE_TIME}",
             f"0,ReferenceLongitude={_number(origin_lon)}", f"0,ReferenceLatitude={_number(origin_lat)}",
             f"0,Title={log.scenario_name}", "0,Comments=rosefly flight log; altitudes m above sea level (WGS84 ellipsoid)"]
    frames: dict[float, list[str]] = {0.0: []}
    for n, threat in enumerate(log.threats):
        lat, lon, _, _ = projection.inverse(threat.east, threat.north)
        frames[0.0].append(f"{threat_id(n)},T={_number(lon - origin_lon)}|{_number(lat - origin_lat)}|"
                           f"{_number(threat.up)},Type={_TYPES.get(threat.kind, 'Ground+Static')},"
                           f"Name={threat.kind} {n},Coalition=Enemies,Color=Red")
    for n, (name, track) in enumerate(log.vehicles.items()):
        s = track.states
        for k in range(len(s["time"])):
            t = round(float(s["time"][k]), 6)
            heading = math.degrees(float(s["heading"][k])) % 360.0
            line = (f"{vehicle_id(n)},T={_number(float(s['longitude'][k]) - origin_lon)}|"
                    f"{_number(float(s['latitude'][k]) - origin_lat)}|{_number(s['up'][k])}|"
                    f"{_number(math.degrees(float(s['bank'][k])))}|{_number(math.degrees(float(s['pitch'][k])))}|"
                    f"{_number(heading)}")
            if k == 0:
                line += f",Type=Air+FixedWing,Name={name},Coalition=Allies,Color=Blue"
            frames.setdefault(t, []).append(line)
    for t in sorted(frames):
        lines.append(f"#{t:g}" if t != 0.0 else "#0")
        lines.extend(frames[t])
    return "\n".join(lines) + "\n"
