"""WGS84 geodetic, Earth-centred Earth-fixed (ECEF), local east-north-up (ENU) and the planning plane.

The planners work on a plane about the world origin: :class:`MapProjection`, the azimuthal
equidistant projection (PROJ's ``aeqd`` on WGS84), with geodetic heights as the third
coordinate. A flight's position is JSBSim's latitude and longitude projected, so a logged track
and its plan share that plane; JSBSim's directions (heading, course, wind), measured from true
north where the aircraft is, are carried into the plane by the projection's differential
(:meth:`MapProjection.to_grid`). :func:`planar_extent` is how far from the origin the planar
exposure stays within 0.1% of the exposure on the ellipsoid. Slant ranges are true 3D ones, in
ECEF. :class:`LocalFrame` is the origin's tangent frame (ENU), exact too, kept for 3D geometry
near the origin. Directions are wrapped to (-pi, pi] like guidance's.

Angles are radians unless a name ends in ``_deg``; lengths are metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pyproj import Geod

__all__ = [
    "WGS84_A",
    "WGS84_F",
    "WGS84_B",
    "WGS84_E2",
    "geodetic_to_ecef",
    "ecef_to_geodetic",
    "LocalFrame",
    "MapProjection",
    "PLANAR_EXPOSURE_TOLERANCE",
    "planar_extent",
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


_GEOD = Geod(ellps="WGS84")  # Karney's geodesics: the same computation as PROJ's ellipsoidal aeqd


class MapProjection:
    """The planning plane: WGS84 azimuthal equidistant projection about the world origin.

    Exactly PROJ's ``+proj=aeqd +lat_0=<lat> +lon_0=<lon> +ellps=WGS84`` (tests check it against
    pyproj's transformer to 1 mm): a point's ``(east, north)`` is ``s * (sin a, cos a)`` with
    ``s`` the geodesic distance from the origin and ``a`` the geodesic's azimuth at the origin.
    Distances and directions from the origin are true; across them lengths are stretched by the
    transverse scale ``k = s / m`` (``m`` the reduced length), ``1 + (s / R)**2 / 6`` to first
    order: 1.00004 at 100 km, 1.0004 at 300 km, 1.001 at 500 km. Heights are not projected: the
    third coordinate is the geodetic height above the WGS84 ellipsoid (JSBSim's sea level).

    It holds at the poles (an origin at a pole is the polar aeqd) and across the antimeridian
    (longitudes are differences, wrapped by the geodesic solver). One point costs one geodesic
    (about 2 us), cheap enough for every guidance tick.

    Parameters
    ----------
    latitude_deg, longitude_deg : float
        Geodetic latitude and longitude of the origin, degrees.
    """

    def __init__(self, latitude_deg: float, longitude_deg: float) -> None:
        _check_finite(latitude_deg=latitude_deg, longitude_deg=longitude_deg)
        if not -90.0 <= latitude_deg <= 90.0:
            raise ValueError(f"origin latitude must be within [-90, 90] deg, got {latitude_deg!r}")
        self.latitude_deg = float(latitude_deg)
        self.longitude_deg = float(longitude_deg)
        sin_lat = math.sin(math.radians(latitude_deg))
        # Gaussian mean radius at the origin, m: the sphere that the transverse scale is taken on
        w2 = 1.0 - WGS84_E2 * sin_lat * sin_lat
        self.radius = WGS84_A * math.sqrt(1.0 - WGS84_E2) / w2

    @property
    def definition(self) -> str:
        """The projection as a PROJ string."""
        return f"+proj=aeqd +lat_0={self.latitude_deg!r} +lon_0={self.longitude_deg!r} +ellps=WGS84 +units=m"

    def forward(self, latitude_deg: float, longitude_deg: float) -> tuple[float, float, float, float]:
        """Projected position of a geodetic point, and the grid rotation there.

        Returns
        -------
        east, north : float
            m.
        azimuth_out, azimuth_at_point : float
            Azimuth of the geodesic from the origin, rad clockwise from true north, at the origin
            (its direction in the plane) and at the point (pass both to :meth:`to_grid`).
        """
        az_origin, back, distance = _GEOD.inv(self.longitude_deg, self.latitude_deg, longitude_deg, latitude_deg)
        a = math.radians(az_origin)
        return distance * math.sin(a), distance * math.cos(a), a, math.radians(back) + math.pi

    def inverse(self, east: float, north: float) -> tuple[float, float, float, float]:
        """Geodetic latitude and longitude (degrees) of a projected point (m), and its grid rotation.

        Returns
        -------
        latitude_deg, longitude_deg : float
        azimuth_out, azimuth_at_point : float
            As :meth:`forward`, rad.
        """
        _check_finite(east=east, north=north)
        distance = math.hypot(east, north)
        a = math.atan2(east, north)
        longitude, latitude, back = _GEOD.fwd(self.longitude_deg, self.latitude_deg, math.degrees(a), distance)
        return latitude, longitude, a, math.radians(back) + math.pi

    def transverse_scale(self, east: float, north: float) -> float:
        """Scale of lengths across the line from the origin at a projected point (>= 1).

        ``c / sin c`` with ``c`` the distance in radians of the origin's Gaussian sphere; within
        1e-3 of its own excess over 1 of the ellipsoid's ``s / m`` to 1000 km (a direction error
        below 1e-6 rad).
        """
        c = math.hypot(east, north) / self.radius
        return 1.0 + c * c / 6.0 if c < 1e-4 else c / math.sin(c)

    def to_grid(self, v_east: float, v_north: float, azimuth_out: float, azimuth_at_point: float,
                scale: float) -> tuple[float, float]:
        """A horizontal vector (true east and north at a point) in the projected plane.

        The projection's differential at the point: the component along the geodesic from the
        origin keeps its length and turns from ``azimuth_at_point`` to ``azimuth_out``; the
        component across it is stretched by ``scale`` (:meth:`transverse_scale`). For a
        direction, ``atan2`` of the result is its bearing in the plane (the grid convergence,
        ``azimuth_out - azimuth_at_point``, plus a skew of at most ``(scale - 1) / 2``).
        """
        su, cu = math.sin(azimuth_at_point), math.cos(azimuth_at_point)
        along, across = v_east * su + v_north * cu, v_east * cu - v_north * su
        across *= scale
        so, co = math.sin(azimuth_out), math.cos(azimuth_out)
        return along * so + across * co, along * co - across * so

    def from_grid(self, g_east: float, g_north: float, azimuth_out: float, azimuth_at_point: float,
                  scale: float) -> tuple[float, float]:
        """The inverse of :meth:`to_grid`: a vector in the plane as true east and north at the point."""
        so, co = math.sin(azimuth_out), math.cos(azimuth_out)
        along, across = g_east * so + g_north * co, (g_east * co - g_north * so) / scale
        su, cu = math.sin(azimuth_at_point), math.cos(azimuth_at_point)
        return along * su + across * cu, along * cu - across * su

    def to_ecef(self, east: float, north: float, height: float) -> tuple[float, float, float]:
        """ECEF position (m) of a projected point (m) at a geodetic height (m above the ellipsoid)."""
        latitude, longitude, _, _ = self.inverse(east, north)
        return geodetic_to_ecef(math.radians(latitude), math.radians(longitude), height)


PLANAR_EXPOSURE_TOLERANCE = 1e-3
"""Relative error of a planar exposure that :func:`planar_extent` keeps within."""


def planar_extent(exponent: int) -> float:
    """Largest distance from the origin (m) at which a threat's planar exposure is correct to 0.1%.

    The planners integrate ``P / r**n ds`` in the projected plane; on the ellipsoid (geodesic
    ``r`` and ``ds``) the same path differs by the projection's distortion: lengths across the
    line from the origin are stretched by ``k = 1 + (D / R)**2 / 6`` at a distance ``D``, and
    an exposure of exponent ``n`` moves by at most ``(n - 1) (k - 1)`` (the range stretched
    where the path is along that line). Measured against the ellipsoid
    (``tests/test_geodesy.py``, worst over origin latitudes 0, 45, 89.5 deg, threat bearings and
    path directions): 1.24e-4 at 100 km and 1.11e-3 at 300 km for a radar (n = 4), 4.4e-5 at
    100 km for a passive sensor (n = 2). This returns 0.9 of the distance where the first-order
    error reaches 0.1%, rounded down to 10 km: 250 km for a radar, 440 km for a passive sensor.

    Parameters
    ----------
    exponent : int
        The threat's range exponent (>= 2).
    """
    if exponent < 2:
        raise ValueError(f"exponent must be >= 2, got {exponent!r}")
    distance = 0.9 * 6371e3 * math.sqrt(6.0 * PLANAR_EXPOSURE_TOLERANCE / (exponent - 1))
    return math.floor(distance / 10e3) * 10e3
