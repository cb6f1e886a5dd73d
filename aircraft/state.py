"""The state of a flying aircraft, in SI units and the planning plane (a map projection).

Two forms: :class:`AircraftState`, one instant (``Aircraft.state``), and :class:`StateBlock`, the
same fields as arrays over many instants. The flight loop reads a lean *record* at every guidance
tick (:meth:`rosefly.aircraft.Aircraft.fix`: JSBSim's raw values in SI and the projected position,
course and ground speed that the guidance law needs) and turns a block of records into a
:class:`StateBlock` at once with NumPy (:func:`state_block`), so that a tick costs only the read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["AircraftState", "StateBlock", "RECORD_FIELDS", "RAW_FIELDS", "state_block"]

RAW_FIELDS = ("ecef_x", "ecef_y", "ecef_z", "v_north", "v_east", "v_down", "sim_time", "altitude", "altitude_agl",
              "true_heading", "bank", "pitch", "airspeed", "calibrated_airspeed", "turn_rate", "weight_on_wheels",
              "latitude_rad", "longitude_rad", "height")
"""What one state read takes from JSBSim, SI (m, m/s, s, rad; weight on wheels 0 or 1), in order."""

RECORD_FIELDS = RAW_FIELDS + ("east", "north", "course", "ground_speed", "azimuth_out", "azimuth_here", "scale")
"""A tick's record (:meth:`rosefly.aircraft.Aircraft.fix`): the raw read, then the projected position
(m), course (rad, in the plane) and ground speed (m/s), and the projection's azimuths at the origin
and at the point (rad) and transverse scale there (:class:`rosefly.aircraft.geodesy.MapProjection`)."""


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


@dataclass(frozen=True)
class StateBlock:
    """:class:`AircraftState`'s fields as arrays, one element per instant (SI, the same meanings).

    ``ecef`` is an ``(n, 3)`` array; ``failed`` is not kept (a flight ends at its first failure).
    """

    time: np.ndarray
    east: np.ndarray
    north: np.ndarray
    up: np.ndarray
    altitude: np.ndarray
    altitude_agl: np.ndarray
    latitude: np.ndarray
    longitude: np.ndarray
    course: np.ndarray
    heading: np.ndarray
    bank: np.ndarray
    pitch: np.ndarray
    airspeed: np.ndarray
    calibrated_airspeed: np.ndarray
    ground_speed: np.ndarray
    vertical_speed: np.ndarray
    turn_rate: np.ndarray
    ecef: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    def row(self, i: int) -> AircraftState:
        """The state at instant ``i``, as one :class:`AircraftState` (``failed`` None)."""
        return AircraftState(float(self.time[i]), float(self.east[i]), float(self.north[i]), float(self.up[i]),
                             float(self.altitude[i]), float(self.altitude_agl[i]), float(self.latitude[i]),
                             float(self.longitude[i]), float(self.course[i]), float(self.heading[i]),
                             float(self.bank[i]), float(self.pitch[i]), float(self.airspeed[i]),
                             float(self.calibrated_airspeed[i]), float(self.ground_speed[i]),
                             float(self.vertical_speed[i]), float(self.turn_rate[i]), None,
                             tuple(float(x) for x in self.ecef[i]))


_R = {name: i for i, name in enumerate(RECORD_FIELDS)}


def state_block(records: np.ndarray, start_time: float = 0.0) -> StateBlock:
    """The states of a block of tick records (rows in :data:`RECORD_FIELDS` order), vectorised.

    The same conversions as :attr:`rosefly.aircraft.Aircraft.state` (tests check them against it):
    the true heading is carried into the plane by the projection's differential at each point
    (its azimuths and transverse scale in the record; NumPy's trigonometry puts it within 4e-15
    rad of the scalar one), the position, course and ground speed are the record's own (what the
    guidance law was given), the other fields the same bits.

    Parameters
    ----------
    records : ndarray
        ``(n, len(RECORD_FIELDS))`` tick records.
    start_time : float
        JSBSim's time at the start of the flight, s (``time`` counts from it).
    """
    r = np.asarray(records, dtype=float)
    if r.ndim != 2 or r.shape[1] != len(RECORD_FIELDS):
        raise ValueError(f"tick records are rows of {len(RECORD_FIELDS)} values ({', '.join(RECORD_FIELDS)}), "
                         f"got an array of shape {r.shape}")
    col = r.T
    heading, ah, ao, scale = col[_R["true_heading"]], col[_R["azimuth_here"]], col[_R["azimuth_out"]], col[_R["scale"]]
    su, cu, so, co = np.sin(ah), np.cos(ah), np.sin(ao), np.cos(ao)
    sh, ch = np.sin(heading), np.cos(heading)
    along, across = sh * su + ch * cu, (sh * cu - ch * su) * scale
    grid_heading = np.arctan2(along * so + across * co, along * co - across * so)
    grid_heading[grid_heading == -math.pi] = math.pi  # (-pi, pi], as geodesy.wrap_angle
    return StateBlock(time=col[_R["sim_time"]] - start_time, east=col[_R["east"]], north=col[_R["north"]],
                      up=col[_R["height"]], altitude=col[_R["altitude"]], altitude_agl=col[_R["altitude_agl"]],
                      latitude=np.degrees(col[_R["latitude_rad"]]), longitude=np.degrees(col[_R["longitude_rad"]]),
                      course=col[_R["course"]], heading=grid_heading, bank=col[_R["bank"]], pitch=col[_R["pitch"]],
                      airspeed=col[_R["airspeed"]], calibrated_airspeed=col[_R["calibrated_airspeed"]],
                      ground_speed=col[_R["ground_speed"]], vertical_speed=-col[_R["v_down"]],
                      turn_rate=col[_R["turn_rate"]], ecef=r[:, 0:3])
