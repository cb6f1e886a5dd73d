"""WGS84 geodetic, Earth-centred Earth-fixed (ECEF) and local east-north-up (ENU) coordinates and directions.

JSBSim reports its position exactly in WGS84 ECEF (``position/ecef-{x,y,z}-ft``); the planner
works in a flat local frame about a world origin. This module converts between the two, exactly
(no flat-Earth approximation), so that a flight's logged track and its plan share one frame.
JSBSim's directions (heading, course, wind) are measured from true north where the aircraft is,
which turns away from the frame's north axis as it flies east or west of the origin (the meridian
convergence, :meth:`LocalFrame.convergence`); directions are wrapped to (-pi, pi] like guidance's.

Angles are radians unless a name ends in ``_deg``; lengths are metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "WGS84_A",
    "WGS84_F",
    "WGS84_B",
    "WGS84_E2",
    "geodetic_to_ecef",
    "ecef_to_geodetic",
    "LocalFrame",
    "wrap_angle",
]

WGS84_A = 6378137.0
"""WGS84 semi-major axis, m."""
WGS84_F = 1.0 / 298.257223563
"""WGS84 flattening."""
WGS84_B = WGS84_A * (1.0 - WGS84_F)
"""WGS84 semi-minor axis, m."""
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
"""First eccentricity squared."""
_EP2 = WGS84_E2 / (1.0 - WGS84_E2)  # second eccentricity squared


def wrap_angle(angle: float) -> float:
    """Angle wrapped to (-pi, pi], rad.

    The convention of ``rosefly.guidance.frame.wrap_angle`` (written again here: the aircraft
    package does not depend on guidance); tests check that the two agree, at +-pi too. An angle
    already inside comes back unchanged, to the bit (``math.remainder`` is exact).
    """
    wrapped = math.remainder(angle, 2.0 * math.pi)  # in [-pi, pi]: -pi only for a tie
    return math.pi if wrapped == -math.pi else wrapped


def _check_finite(**values: float) -> None:
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")


def geodetic_to_ecef(latitude: float, longitude: float, height: float) -> tuple[float, float, float]:
    """ECEF position of a geodetic point.

    Parameters
    ----------
    latitude, longitude : float
        Geodetic latitude and longitude, rad.
    height : float
        Height above the WGS84 ellipsoid, m.

    Returns
    -------
    x, y, z : float
        ECEF coordinates, m.
    """
    _check_finite(latitude=latitude, longitude=longitude, height=height)
    if abs(latitude) > math.pi / 2:
        raise ValueError(f"latitude must be within [-pi/2, pi/2] rad, got {latitude!r}")
    sin_lat, cos_lat = math.sin(latitude), math.cos(latitude)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)  # prime-vertical radius
    return (
        (n + height) * cos_lat * math.cos(longitude),
        (n + height) * cos_lat * math.sin(longitude),
        (n * (1.0 - WGS84_E2) + height) * sin_lat,
    )


def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Geodetic latitude, longitude (rad) and ellipsoidal height (m) of an ECEF point (m).

    Bowring's (1976) closed-form latitude refined by three fixed-point iterations of the exact
    latitude equation: sub-nanometre agreement in round trips from below sea level to orbit.
    """
    _check_finite(x=x, y=y, z=z)
    p = math.hypot(x, y)
    longitude = math.atan2(y, x)
    if p < 1e-9:  # on the polar axis
        latitude = math.copysign(math.pi / 2, z) if z != 0.0 else 0.0
        return latitude, 0.0, abs(z) - WGS84_B
    # Bowring (1976) parametric-latitude start, then iterate the exact latitude equation.
    beta = math.atan2(z * WGS84_A, p * WGS84_B)
    latitude = math.atan2(z + _EP2 * WGS84_B * math.sin(beta) ** 3, p - WGS84_E2 * WGS84_A * math.cos(beta) ** 3)
    for _ in range(3):
        sin_lat = math.sin(latitude)
        n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)
        latitude = math.atan2(z + WGS84_E2 * n * sin_lat, p)
    sin_lat, cos_lat = math.sin(latitude), math.cos(latitude)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)
    # Height along the normal; the form below stays well-conditioned at any latitude.
    height = p * cos_lat + z * sin_lat - WGS84_A * math.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)
    return latitude, longitude, height


@dataclass(frozen=True)
class LocalFrame:
    """A local east-north-up tangent frame about a geodetic origin.

    Parameters
    ----------
    latitude_deg, longitude_deg : float
        Geodetic latitude and longitude of the origin, degrees.
    height : float
        Ellipsoidal height of the origin, m (0 for an origin at sea level).
    """

    latitude_deg: float
    longitude_deg: float
    height: float = 0.0

    def __post_init__(self) -> None:
        _check_finite(latitude_deg=self.latitude_deg, longitude_deg=self.longitude_deg, height=self.height)
        if not -90.0 <= self.latitude_deg <= 90.0:
            raise ValueError(f"origin latitude must be within [-90, 90] deg, got {self.latitude_deg!r}")
        if not -180.0 <= self.longitude_deg <= 360.0:
            raise ValueError(f"origin longitude must be within [-180, 360] deg, got {self.longitude_deg!r}")
        lat, lon = math.radians(self.latitude_deg), math.radians(self.longitude_deg)
        # computed once: every state read converts a position through them
        object.__setattr__(self, "_origin", geodetic_to_ecef(lat, lon, self.height))
        object.__setattr__(self, "_sincos", (math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)))

    @property
    def origin_ecef(self) -> tuple[float, float, float]:
        """ECEF position of the origin, m."""
        return self._origin

    def _rotation(self) -> tuple[float, float, float, float]:
        return self._sincos

    def ecef_to_enu(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """East, north, up (m) of an ECEF point (m) in this frame."""
        x0, y0, z0 = self.origin_ecef
        dx, dy, dz = x - x0, y - y0, z - z0
        sl, cl, so, co = self._rotation()
        east = -so * dx + co * dy
        north = -sl * co * dx - sl * so * dy + cl * dz
        up = cl * co * dx + cl * so * dy + sl * dz
        return east, north, up

    def enu_to_ecef(self, east: float, north: float, up: float) -> tuple[float, float, float]:
        """ECEF point (m) of east, north, up (m) in this frame."""
        _check_finite(east=east, north=north, up=up)
        x0, y0, z0 = self.origin_ecef
        sl, cl, so, co = self._rotation()
        return (
            x0 - so * east - sl * co * north + cl * co * up,
            y0 + co * east - sl * so * north + cl * so * up,
            z0 + cl * north + sl * up,
        )

    def enu_to_geodetic(self, east: float, north: float, up: float) -> tuple[float, float, float]:
        """Geodetic latitude, longitude (rad) and ellipsoidal height (m) of an ENU point (m)."""
        return ecef_to_geodetic(*self.enu_to_ecef(east, north, up))

    def geodetic_to_enu(self, latitude: float, longitude: float, height: float) -> tuple[float, float, float]:
        """East, north, up (m) of a geodetic point (rad, rad, m above the ellipsoid)."""
        return self.ecef_to_enu(*geodetic_to_ecef(latitude, longitude, height))

    def convergence(self, latitude: float, longitude: float) -> float:
        """Direction of true north at a geodetic point, rad clockwise from this frame's north axis.

        The meridian convergence between the point and the origin: add it to a direction measured
        from true north at the point (a course, a heading) to measure it in this frame, subtract it
        for the reverse. Zero on the origin's meridian; about ``-sin(latitude) * (longitude -
        origin longitude)`` near the origin (-0.08 deg 10 km east of an origin at 40 deg N, -5 deg
        at 89 deg N).

        Parameters
        ----------
        latitude, longitude : float
            Geodetic latitude and longitude of the point, rad.
        """
        sin_lat0, cos_lat0, _, _ = self._sincos
        sin_lat, cos_lat = math.sin(latitude), math.cos(latitude)
        dlon = longitude - math.radians(self.longitude_deg)
        sin_dlon, cos_dlon = math.sin(dlon), math.cos(dlon)
        # The point's north unit vector, (-sin lat cos lon, -sin lat sin lon, cos lat) in ECEF,
        # on this frame's east and north axes; its small part along this frame's up is dropped.
        east = -sin_lat * sin_dlon
        north = sin_lat0 * sin_lat * cos_dlon + cos_lat0 * cos_lat
        return math.atan2(east, north)

    def geodetic_at(self, east: float, north: float, height: float) -> tuple[float, float, float]:
        """The geodetic point at local ``east``, ``north`` (m) and ellipsoidal ``height`` (m).

        Far from the origin the Earth curves away below the tangent plane, so a point at a given
        height above the ellipsoid has an ``up`` below that height (about ``d**2 / (2 R)``: 8 m at
        10 km). This finds the ``up`` at which the ENU point has the requested height.

        Returns
        -------
        latitude, longitude : float
            rad.
        up : float
            The point's local ``up`` coordinate, m.
        """
        up = height
        for _ in range(8):
            latitude, longitude, h = self.enu_to_geodetic(east, north, up)
            if abs(h - height) < 1e-6:
                break
            up += height - h  # dh/du is cos of the angle between the normals: 1 to within 1e-5
        return latitude, longitude, up
