"""The state of a flying aircraft, in SI units and the local east-north-up frame."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["AircraftState"]


@dataclass(frozen=True, slots=True)
class AircraftState:
    """A snapshot of an aircraft's state.

    Attributes
    ----------
    time : float
        Simulation time since initialisation, s.
    east, north, up : float
        Position in the local ENU frame about the world origin, m.
    altitude : float
        Altitude above sea level, m (``up`` falls below it away from the origin: Earth curvature).
    altitude_agl : float
        Height above the ground, m.
    latitude, longitude : float
        Geodetic latitude and longitude, degrees (the only non-SI fields, for location fixes).
    course : float
        True course over the ground, rad clockwise from north, in (-pi, pi].
    heading : float
        True heading (yaw) of the nose, rad clockwise from north, in (-pi, pi].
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
        Rate of change of the heading, rad/s, + right (clockwise).
    failed : str or None
        Why the flight has failed (crashed, stalled, NaN state), or None while it is healthy.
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
