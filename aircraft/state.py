"""The state of a flying aircraft, in SI units and the planning plane (a map projection)."""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["AircraftState"]


class AircraftState(NamedTuple):
    """A snapshot of an aircraft's state (immutable; a named tuple, made at every guidance tick:
    a frozen dataclass took 2.4 us to build, ten times as long).

    Attributes
    ----------
    time : float
        Simulation time since initialisation, s.
    east, north : float
        Position in the planning plane, the azimuthal equidistant projection about the world
        origin (:class:`rosefly.aircraft.geodesy.MapProjection`), m.
    up : float
        Geodetic height above the WGS84 ellipsoid, m (that of ``ecef``; not the height above the
        origin's tangent plane, which falls below it away from the origin: 4.3 km at 235 km).
    altitude : float
        Altitude above sea level, m.
    altitude_agl : float
        Height above the ground, m.
    latitude, longitude : float
        Geodetic latitude and longitude, degrees (the only non-SI fields, for location fixes).
    course : float
        Course over the ground, rad clockwise from the plane's north axis (not from true north
        where the aircraft is), in (-pi, pi]: the direction in which ``east`` and ``north`` advance.
    heading : float
        Heading (yaw) of the nose, rad clockwise from the plane's north axis, in (-pi, pi].
    bank : float
        Bank (roll) angle, rad, + right wing down.
    pitch : float
        Pitch angle, rad, + nose up.
    airspeed : float
        True airspeed, m/s.
    calibrated_airspeed : float
        Calibrated airspeed, m/s (what the stall limit applies to).
    ground_speed : float
        Horizontal speed over the ground, m/s.
    vertical_speed : float
        Climb rate, m/s, + up.
    turn_rate : float
        Rate of change of the true heading, rad/s, + right (clockwise); that of ``heading`` differs
        by the rate of the grid convergence, about ``ground_speed * sin(course) * tan(latitude) / R``
        (under 1e-5 rad/s at 40 deg latitude and 60 m/s).
    failed : str or None
        Why the flight has failed (crashed, stalled, NaN state), or None while it is healthy.
    ecef : tuple of float
        WGS84 Earth-centred Earth-fixed position x, y, z, m (NaN when not known): the true 3D
        position that slant ranges are measured from.
    """

    time: float
    east: float
    north: float
    up: float
    altitude: float
    altitude_agl: float
    latitude: float
    longitude: float
    course: float
    heading: float
    bank: float
    pitch: float
    airspeed: float
    calibrated_airspeed: float
    ground_speed: float
    vertical_speed: float
    turn_rate: float
    failed: str | None = None
    ecef: tuple[float, float, float] = (math.nan, math.nan, math.nan)
