"""Terrain following: the reference height an altitude hold flies above, from the terrain ahead along the course.

An aircraft that holds a height ``h`` above the terrain cannot climb faster than its hold's climb-rate
limit, so the height of the terrain right under it is a poor reference: a ridge ahead comes too late.
The reference here looks ahead along the present course over a horizon of ``T`` seconds of ground track
(``L = V_g T``) and takes the terrain as it matters *now* to an aircraft that climbs at a gradient
``g`` (m of climb per m of ground; a share of the hold's climb rate over the ground speed):

    ``reference = max over 0 <= x <= L of [ z(p + x u) - g x ]``

with ``p`` the present position, ``u`` the unit vector of the course and ``z`` the terrain. Flying
``reference + h``, then climbing at ``g`` from there, the aircraft passes at least ``h`` above every
point of the next ``L`` of track (on a straight course); the ``x = 0`` term keeps it ``h`` above the
terrain under it. Over falling terrain the reference falls as fast as the terrain ahead does.
The terrain is sampled every half grid cell along the look-ahead (bilinear between nodes); beyond the
grid it is unknown and ignored.
"""

from __future__ import annotations

import math

import numpy as np

from .terrain import Terrain

__all__ = ["terrain_ahead"]


def terrain_ahead(terrain: Terrain, east: float, north: float, course: float, distance: float,
                  gradient: float, step: float | None = None) -> float:
    """The terrain-following reference at a point flying a course (see the module).

    Parameters
    ----------
    terrain : Terrain
    east, north : float
        Present position, m.
    course : float
        Course over the ground, rad clockwise from north.
    distance : float
        Look-ahead along the course, m (>= 0): the ground speed times the horizon.
    gradient : float
        Climb gradient the aircraft can count on, m per m of ground (>= 0).
    step : float, optional
        Largest distance between terrain samples, m (half the terrain's spacing).

    Returns
    -------
    float
        m above sea level; NaN when no sample of the look-ahead lies over the terrain.
    """
    if not (math.isfinite(distance) and distance >= 0.0 and math.isfinite(gradient) and gradient >= 0.0):
        raise ValueError(f"the look-ahead distance (m) and the climb gradient are finite and >= 0, got "
                         f"{distance!r} and {gradient!r}")
    step = 0.5 * terrain.spacing if step is None else float(step)
    x = np.linspace(0.0, distance, max(2, int(math.ceil(distance / step)) + 1))
    z = terrain.elevation(east + x * math.sin(course), north + x * math.cos(course)) - gradient * x
    return float(np.nanmax(z)) if not np.all(np.isnan(z)) else math.nan
