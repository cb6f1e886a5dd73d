"""An independent line-of-sight test for the terrain tests: rays drawn straight on a true sphere of radius k R.

Not the effective-Earth parabola of :mod:`rosefly.guidance.line_of_sight` but the sphere itself: the two
agree to (d / kR)^2 relative, far below a metre over the sample DEM.
"""

from __future__ import annotations

import math

import numpy as np

from rosefly.guidance.line_of_sight import EARTH_RADIUS
from rosefly.guidance.terrain import Terrain


def sphere_ray_visible(terrain: Terrain, radar, point, k=4.0 / 3.0, samples=2000) -> bool:
    """An independent ray test: the radar and the point placed on a true sphere of radius k R (ground
    distance -> central angle, the plane's azimuth kept), the straight 3D chord between them sampled,
    each sample's ground position and height above the sphere read back."""
    rk = k * EARTH_RADIUS
    def to_3d(e, n, h):
        de, dn = e - radar[0], n - radar[1]
        s, az = math.hypot(de, dn), math.atan2(de, dn)
        a = s / rk
        return (rk + h) * np.array([math.sin(a) * math.sin(az), math.sin(a) * math.cos(az), math.cos(a)])
    a, b = to_3d(*radar), to_3d(*point)
    t = np.linspace(0.0, 1.0, samples)[1:-1, None]
    p = a + t * (b - a)
    rho = np.linalg.norm(p, axis=1)
    ang = np.arccos(np.clip(p[:, 2] / rho, -1.0, 1.0))
    az = np.arctan2(p[:, 0], p[:, 1])
    e, n = radar[0] + rk * ang * np.sin(az), radar[1] + rk * ang * np.cos(az)
    z = terrain.elevation(e, n)
    under = terrain.elevation(point[0], point[1])
    return bool(np.all(np.isnan(z) | (rho - rk >= z)) and not point[2] < under)
