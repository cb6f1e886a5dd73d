"""Line of sight over terrain on a round Earth with refraction, the radar horizon and the masking altitude.

The effective-Earth model
-------------------------
A radar's beam bends down with the air's refraction index gradient; the standard model replaces the
Earth of radius ``R`` by one of radius ``k R`` and draws the rays straight (``k = 4/3`` for the
standard atmosphere: :data:`STANDARD_REFRACTION`; ``k = 1`` is the geometric line of sight).
Over a ground distance ``x`` from the radar, the Earth's surface falls ``x**2 / (2 k R)`` below the
radar's horizontal plane (the parabolic approximation, to ``(x / kR)**2`` relative: 1e-5 at 100 km).
Between the radar at ground distance 0 and a point at ground distance ``d``, the straight ray
then clears the terrain at ``x`` by

    ``c(x) = h_r + (x / d) (h_p - h_r) - x (d - x) / (2 k R) - z(x)``

with ``h_r``, ``h_p`` the radar's and the point's heights above sea level and ``z(x)`` the terrain's
height under the ray (heights on the plane's own vertical, positions on the planning plane). The
point is visible when ``c(x) >= 0`` for every ``x`` in (0, d) and the point is not below the terrain.
On level terrain the horizon is then exactly :func:`radar_horizon`,
``sqrt(2 k R) (sqrt(h_r) + sqrt(h_p))``.

:func:`clearance` and :func:`line_of_sight` sample ``z`` along each ray at most ``step`` apart (half
the terrain's spacing by default; the terrain is bilinear between its nodes, so a ridge is missed
by at most the height it rises within ``step``). :func:`masking_altitude` sweeps rays once from a
radar and gives, for every node of the terrain's grid, the lowest height above sea level at which
a point there is visible: one bilinear lookup per point afterwards.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .terrain import Terrain

__all__ = ["EARTH_RADIUS", "STANDARD_REFRACTION", "radar_horizon", "clearance", "line_of_sight", "visible_height",
           "masking_altitude", "masking_band"]

EARTH_RADIUS = 6_371_000.0
"""Mean Earth radius, m (IUGG), the ``R`` of the effective Earth ``k R``."""
STANDARD_REFRACTION = 4.0 / 3.0
"""The effective-Earth factor ``k`` of the standard atmosphere's radar refraction."""

_CHUNK = 4_000_000  # ray samples evaluated at once (memory: about 100 MB of temporaries)


def _check_model(k: float, radius: float) -> None:
    if not (math.isfinite(k) and k > 0.0):
        raise ValueError(f"the effective-Earth factor k is a positive number (4/3 for radar refraction), got {k!r}")
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"the Earth radius is a positive length in m, got {radius!r}")


def _rays(terrain: Terrain, radar: ArrayLike, points: ArrayLike, k: float, radius: float,
          step: float | None) -> tuple[np.ndarray, np.ndarray, bool, float]:
    """The checked arguments of a ray test: the radar (3,), the points (N, 3), whether one point was
    given, and the ground step of the rays' samples (m; half the terrain's spacing by default)."""
    _check_model(k, radius)
    r = np.asarray(radar, dtype=float).reshape(3)
    p = np.asarray(points, dtype=float)
    single = p.ndim == 1
    step = 0.5 * terrain.spacing if step is None else float(step)
    if not (math.isfinite(step) and step > 0.0):
        raise ValueError(f"step is a positive ground distance in m, got {step!r}")
    return r, p.reshape(-1, 3), single, step


def radar_horizon(h_radar: ArrayLike, h_target: ArrayLike, k: float = STANDARD_REFRACTION,
                  radius: float = EARTH_RADIUS) -> np.ndarray:
    """Ground distance at which a target at ``h_target`` rises above the horizon of a radar at ``h_radar``.

    Parameters
    ----------
    h_radar, h_target : array_like
        Heights above a level Earth, m (non-negative).
    k : float
        Effective-Earth factor (4/3: standard refraction; 1: geometric).
    radius : float
        Earth radius, m.

    Returns
    -------
    ndarray
        ``sqrt(2 k R) (sqrt(h_radar) + sqrt(h_target))``, m.
    """
    _check_model(k, radius)
    h1, h2 = np.asarray(h_radar, dtype=float), np.asarray(h_target, dtype=float)
    if np.any(h1 < 0.0) or np.any(h2 < 0.0):
        raise ValueError("radar_horizon takes heights above the level Earth, m, non-negative")
    return np.sqrt(2.0 * k * radius) * (np.sqrt(h1) + np.sqrt(h2))


def clearance(terrain: Terrain, radar: ArrayLike, points: ArrayLike, k: float = STANDARD_REFRACTION,
              step: float | None = None, radius: float = EARTH_RADIUS) -> np.ndarray:
    """How far each ray from the radar passes above the terrain, at its lowest (see the module).

    Parameters
    ----------
    terrain : Terrain
    radar : array_like, shape (3,)
        The radar's east, north (m, on the plane) and height above sea level (m).
    points : array_like, shape (N, 3) or (3,)
        Points' east, north and height above sea level, m.
    k : float
        Effective-Earth factor.
    step : float, optional
        Largest ground distance between terrain samples along a ray, m (half the terrain's spacing).
    radius : float
        Earth radius, m.

    Returns
    -------
    ndarray, shape (N,) (or a scalar for one point)
        ``min(c(x))`` over the ray's inner samples and the point's own height above the terrain under
        it, m: negative when the terrain hides the point. Terrain beyond the grid (NaN) hides nothing;
        a point beyond the grid has only its ray tested. Each ray is sampled on its own (``ceil(d /
        step)`` equal parts of its ground length ``d``): a point's answer does not depend on the others.
    """
    r, p, single, step = _rays(terrain, radar, points, k, radius, step)
    out = np.empty(len(p))
    if len(p) == 0:
        return out
    d = np.hypot(p[:, 0] - r[0], p[:, 1] - r[1])
    own = p[:, 2] - terrain.elevation(p[:, 0], p[:, 1])
    # each ray is sampled as if it were tested alone (n = ceil(d / step) equal parts, its n - 1 inner
    # fractions), so that a point's answer never depends on the other points of the call
    counts = np.maximum(1.0, np.ceil(d / step))
    samples = int(np.max(counts))
    index = np.arange(1, samples, dtype=float)
    per = max(1, _CHUNK // max(1, len(index)))
    for a in range(0, len(p), per):
        b = min(len(p), a + per)
        if len(index) == 0:
            out[a:b] = np.inf
            continue
        n = counts[a:b, None]
        tt = index[None, :] / n  # beyond a ray's own n - 1 samples the fractions pass the point: not tested
        pe, pn, pu, dd = p[a:b, 0:1], p[a:b, 1:2], p[a:b, 2:3], d[a:b, None]
        ray = r[2] + tt * (pu - r[2]) - (tt * dd) * ((1.0 - tt) * dd) / (2.0 * k * radius)
        z = terrain.elevation(r[0] + tt * (pe - r[0]), r[1] + tt * (pn - r[1]))
        margin = np.where(np.isnan(z) | (index[None, :] >= n), np.inf, ray - z)
        out[a:b] = margin.min(axis=1)
    out = np.minimum(out, np.where(np.isnan(own), np.inf, own))
    return out[0] if single else out


def line_of_sight(terrain: Terrain, radar: ArrayLike, points: ArrayLike, k: float = STANDARD_REFRACTION,
                  step: float | None = None, radius: float = EARTH_RADIUS) -> np.ndarray:
    """Whether the radar sees each point over the terrain: :func:`clearance` ``>= 0``.

    Parameters and the model as :func:`clearance`; returns an array of bool (a bool for one point).
    """
    c = clearance(terrain, radar, points, k=k, step=step, radius=radius)
    return c >= 0.0


def masking_altitude(terrain: Terrain, radar: ArrayLike, k: float = STANDARD_REFRACTION,
                     spacing: float | None = None, radius: float = EARTH_RADIUS) -> Terrain:
    """The lowest visible height above each node of the terrain's grid, by one radial sweep.

    From the clearance condition, a point at ground distance ``d`` along a ray is visible from height

        ``H(d) = max(z(d), h_r + d**2 / (2 k R) + d * max_{x < d} [(z(x) - h_r) / x - x / (2 k R)])``

    up: the inner maximum is a running maximum along the ray. Rays leave the radar at angular steps
    that are ``spacing`` apart at the grid's farthest corner, sampled every ``spacing / 2`` along
    them; each node takes ``H`` interpolated linearly in range on its nearest ray (so its resolution
    is ``spacing`` across rays and ``spacing / 2`` along them; a node within a cell of a ridge's
    shadow edge may be off by the shadow's step).

    Parameters
    ----------
    terrain : Terrain
    radar : array_like, shape (3,)
        East, north (m) and height above sea level (m) of the radar.
    k : float
        Effective-Earth factor.
    spacing : float, optional
        The sweep's resolution, m (the terrain's spacing when absent).
    radius : float
        Earth radius, m.

    Returns
    -------
    Terrain
        On the terrain's grid: at each node the masking altitude, m above sea level (NaN where the
        terrain is unknown). A point at ``(east, north, up)`` is visible when ``up >=
        result.elevation(east, north)``.
    """
    _check_model(k, radius)
    r = np.asarray(radar, dtype=float).reshape(3)
    spacing = terrain.spacing if spacing is None else float(spacing)
    west, east, south, north = terrain.bounds
    corners = np.array([(west, south), (west, north), (east, south), (east, north)]) - r[:2]
    r_max = float(np.max(np.hypot(corners[:, 0], corners[:, 1]))) + spacing
    n_angles = max(8, int(math.ceil(2.0 * math.pi * r_max / spacing)))
    ds = 0.5 * spacing
    ranges = ds * np.arange(1, int(math.ceil(r_max / ds)) + 1)
    angles = 2.0 * math.pi * np.arange(n_angles) / n_angles
    out = np.empty((n_angles, len(ranges)))
    two_kr = 2.0 * k * radius
    per = max(1, _CHUNK // len(ranges))
    for a in range(0, n_angles, per):
        b = min(n_angles, a + per)
        az = angles[a:b, None]
        z = terrain.elevation(r[0] + ranges * np.sin(az), r[1] + ranges * np.cos(az))
        slope = np.where(np.isnan(z), -np.inf, (z - r[2]) / ranges - ranges / two_kr)
        before = np.maximum.accumulate(slope, axis=1)
        before = np.concatenate([np.full((b - a, 1), -np.inf), before[:, :-1]], axis=1)  # strictly nearer samples
        h = r[2] + ranges**2 / two_kr + ranges * before
        out[a:b] = np.fmax(h, z)  # NaN terrain: the ray's own bound; -inf: nothing nearer hides it
    out = np.maximum(out, -1e9)
    rows, cols = terrain.shape
    ee, nn = np.meshgrid(west + terrain.d_east * np.arange(cols), south + terrain.d_north * np.arange(rows))
    de, dn = ee - r[0], nn - r[1]
    dist = np.hypot(de, dn)
    ray = np.round(np.mod(np.arctan2(de, dn), 2.0 * math.pi) / (2.0 * math.pi) * n_angles).astype(np.intp) % n_angles
    pos = dist / ds - 1.0  # fractional index into `ranges`
    i0 = np.clip(np.floor(pos).astype(np.intp), 0, len(ranges) - 2)
    f = np.clip(pos - i0, 0.0, 1.0)
    mask = out[ray, i0] * (1.0 - f) + out[ray, i0 + 1] * f
    mask = np.where(dist < ds, terrain.heights, mask)  # within half a sample of the radar: its own ground
    mask = np.where(np.isnan(terrain.heights), np.nan, np.maximum(mask, terrain.heights))
    return Terrain(mask, terrain.east0, terrain.north0, terrain.d_east, terrain.d_north,
                   f"masking altitude of {terrain.name}")


def visible_height(terrain: Terrain, radar: ArrayLike, points: ArrayLike, k: float = STANDARD_REFRACTION,
                   step: float | None = None, radius: float = EARTH_RADIUS) -> np.ndarray:
    """The lowest height at which each point's east and north is visible, by the ray test of :func:`clearance`.

    The clearance condition ``c(x) >= 0`` at a ray's sample ``x = t d`` reads ``h_p >= h_r + (z(x) - h_r
    + x (d - x) / (2 k R)) / t``; the lowest visible height is the largest of these over the ray's
    samples (those :func:`clearance` takes for a point at that ground distance) and the terrain under the
    point. A point is visible when its height is at least this (to the rounding of the two forms).

    Parameters and the model as :func:`clearance` (the points' heights are not used).

    Returns
    -------
    ndarray, shape (N,) (or a scalar for one point)
        m above sea level; -inf where nothing along the ray or under the point is known (beyond the grid).
    """
    r, p, single, step = _rays(terrain, radar, points, k, radius, step)
    d = np.hypot(p[:, 0] - r[0], p[:, 1] - r[1])
    own = terrain.elevation(p[:, 0], p[:, 1])
    out = np.where(np.isnan(own), -np.inf, own)
    counts = np.maximum(1.0, np.ceil(d / step))  # clearance's samples of each ray
    index = np.arange(1, int(np.max(counts, initial=1.0)), dtype=float)
    per = max(1, _CHUNK // max(1, len(index)))
    for a in range(0, len(p) if len(index) else 0, per):
        b = min(len(p), a + per)
        n = counts[a:b, None]
        tt = index[None, :] / n
        dd = d[a:b, None]
        z = terrain.elevation(r[0] + tt * (p[a:b, 0:1] - r[0]), r[1] + tt * (p[a:b, 1:2] - r[1]))
        need = r[2] + (z - r[2] + (tt * dd) * ((1.0 - tt) * dd) / (2.0 * k * radius)) / tt
        need = np.where(np.isnan(z) | (index[None, :] >= n), -np.inf, need)
        out[a:b] = np.maximum(out[a:b], need.max(axis=1))
    return out[0] if single else out


def masking_band(terrain: Terrain, radar: ArrayLike, mask: Terrain, k: float = STANDARD_REFRACTION,
                 points: int = 4000, seed: int = 0, radius: float = EARTH_RADIUS) -> float:
    """How far a masking-altitude raster's lookup may be from the ray test: a measured error band, m.

    The raster (:func:`masking_altitude`) approximates each point's lowest visible height
    (:func:`visible_height`) by its nearest sweep ray and bilinear interpolation; its error grows
    with the terrain's roughness across rays. This measures it: at ``points`` points spread uniformly
    (seeded: the same points every time) over the grid, the largest ``|mask(e, n) -
    visible_height(e, n)|``, doubled, plus a metre. A point whose height lies farther than the band
    from the lookup is, in every measurement made so far, on the side of the shadow edge the lookup
    says (see ``tests/test_terrain_flight.py``, which checks that on a real flight).

    Parameters
    ----------
    terrain : Terrain
    radar : array_like, shape (3,)
        East, north and height above sea level of the radar, m (the raster's).
    mask : Terrain
        The radar's masking altitude over ``terrain``.
    k : float
        Effective-Earth factor (the raster's).
    points : int
        How many points to measure at (4000: about 1.6 million terrain samples on the sample DEM).
    seed : int
        Seed of the points' positions.
    radius : float
        Earth radius, m.

    Returns
    -------
    float
        The band, m (positive).
    """
    west, east, south, north = terrain.bounds
    rng = np.random.default_rng(seed)
    e, n = rng.uniform(west, east, points), rng.uniform(south, north, points)
    lookup = mask.elevation(e, n)
    exact = visible_height(terrain, radar, np.column_stack([e, n, np.zeros(points)]), k=k, radius=radius)
    known = np.isfinite(lookup) & np.isfinite(exact)
    error = float(np.max(np.abs(lookup[known] - exact[known]), initial=0.0))
    return 2.0 * error + 1.0
