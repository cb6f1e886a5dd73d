"""The International Standard Atmosphere, to turn a true airspeed at an altitude into a calibrated one.

Stall speeds are calibrated airspeeds, a start is given as a true airspeed: the envelope check
converts one into the other the way JSBSim does in its (default) standard atmosphere, so that a
start accepted here is not already stalled in the first state JSBSim reports. Valid from sea level
to 20 km (the troposphere and the lower stratosphere), subsonic.
"""

from __future__ import annotations

import math

from .units import GRAVITY

__all__ = ["SEA_LEVEL_PRESSURE", "SEA_LEVEL_TEMPERATURE", "isa", "calibrated_airspeed"]

SEA_LEVEL_TEMPERATURE = 288.15
"""ISA sea-level temperature, K."""
SEA_LEVEL_PRESSURE = 101325.0
"""ISA sea-level pressure, Pa."""
_LAPSE_RATE = 0.0065  # K/m of geopotential height, troposphere
_TROPOPAUSE = 11000.0  # m geopotential
_TOP = 20000.0  # m geopotential: the end of the isothermal layer
_GAS_CONSTANT = 287.05287  # J/(kg K), dry air
_GAMMA = 1.4  # ratio of specific heats of air
_EARTH_RADIUS = 6356766.0  # m, the radius of the geopotential height of the 1976 standard
_TROPOPAUSE_TEMPERATURE = SEA_LEVEL_TEMPERATURE - _LAPSE_RATE * _TROPOPAUSE
_TROPOPAUSE_PRESSURE = SEA_LEVEL_PRESSURE * (_TROPOPAUSE_TEMPERATURE / SEA_LEVEL_TEMPERATURE) ** (
    GRAVITY / (_LAPSE_RATE * _GAS_CONSTANT))
_SEA_LEVEL_SOUND = math.sqrt(_GAMMA * _GAS_CONSTANT * SEA_LEVEL_TEMPERATURE)  # m/s


def isa(altitude: float) -> tuple[float, float]:
    """ISA temperature and pressure at an altitude.

    Parameters
    ----------
    altitude : float
        Geometric altitude above sea level, m (0 to 20 km; converted to geopotential height).

    Returns
    -------
    temperature : float
        K.
    pressure : float
        Pa.
    """
    if not (math.isfinite(altitude) and 0.0 <= altitude):
        raise ValueError(f"altitude must be finite and >= 0 m, got {altitude!r}")
    height = _EARTH_RADIUS * altitude / (_EARTH_RADIUS + altitude)  # geopotential, m
    if height > _TOP:
        raise ValueError(f"altitude {altitude!r} m is above the {_TOP:g} m (geopotential) modelled here")
    if height <= _TROPOPAUSE:
        temperature = SEA_LEVEL_TEMPERATURE - _LAPSE_RATE * height
        return temperature, SEA_LEVEL_PRESSURE * (temperature / SEA_LEVEL_TEMPERATURE) ** (
            GRAVITY / (_LAPSE_RATE * _GAS_CONSTANT))
    return _TROPOPAUSE_TEMPERATURE, _TROPOPAUSE_PRESSURE * math.exp(
        -GRAVITY * (height - _TROPOPAUSE) / (_GAS_CONSTANT * _TROPOPAUSE_TEMPERATURE))


def calibrated_airspeed(true_airspeed: float, altitude: float) -> float:
    """Calibrated airspeed of a true airspeed at an altitude in the ISA, m/s.

    The speed that gives the same impact pressure at sea level (compressible, isentropic: what an
    airspeed indicator calibrated at sea level shows, and what JSBSim reports as ``vc``).

    Parameters
    ----------
    true_airspeed : float
        m/s, subsonic.
    altitude : float
        m above sea level (0 to 20 km).
    """
    temperature, pressure = isa(altitude)
    mach = true_airspeed / math.sqrt(_GAMMA * _GAS_CONSTANT * temperature)
    if not 0.0 <= mach < 1.0:
        raise ValueError(f"true airspeed {true_airspeed!r} m/s is not subsonic at {altitude!r} m")
    exponent = _GAMMA / (_GAMMA - 1.0)
    impact = pressure * ((1.0 + 0.5 * (_GAMMA - 1.0) * mach**2) ** exponent - 1.0)  # Pa
    return _SEA_LEVEL_SOUND * math.sqrt(2.0 / (_GAMMA - 1.0) * ((impact / SEA_LEVEL_PRESSURE + 1.0) ** (1.0 / exponent) - 1.0))
