"""Exposure over terrain: what the hills hide of a flight at a planned height, and the exposure of what they do not.

A radar ``j`` adds its rate ``P_j / r_j**n`` (``r_j`` the 3D range from the radar's east, north and
``up`` to the aircraft) only while it sees the aircraft over the terrain; the masked exposure of a
path is ``integral sum_j v_j(s) P_j / r_j(s)**n ds``, ``v_j`` 1 while visible and 0 while hidden
(issue 24). The flight's height is either a fixed height above sea level (``altitude``) or a fixed
height above the terrain under it (``above_ground``; beyond the terrain's grid the ground is taken
at sea level).

Three evaluations of it, each for its own use:

* :class:`TerrainMasking` (the planners' model): one masking-altitude raster per radar
  (:func:`rosefly.guidance.line_of_sight.masking_altitude`, a radial sweep at the terrain's spacing),
  so visibility is one bilinear lookup: the global planner's grid rate (:meth:`TerrainMasking.rate`),
  a plan's cost and exposure profile (:meth:`TerrainMasking.cumulative`, trapezoids at most half a
  terrain cell long), and the direct method's smooth surrogate (:meth:`TerrainMasking.smooth_exposure`).
* The smooth surrogate, for the refinement by the direct method (SLSQP needs a gradient): ``v_j``
  replaced by ``sigmoid((h - M_j) / SOFTNESS + SHADOW_BIAS)``, ``M_j`` the masking altitude (the
  raster smoothed over one cell, bilinear, with the interpolant's own gradient),
  ``h`` the flight height. The weight is 1/2 at ``SHADOW_BIAS * SOFTNESS`` m below the shadow's
  edge, so the optimum keeps that far inside a shadow rather than riding its edge, where the
  raster's resolution and a tracking error in flight would show the aircraft; a restriction of the
  refinement to each homotopy class of the shadows (the other choice) would need the shadows' own
  topology, which changes with the height and has no such margin.
* :func:`masked_path_exposure` (the exact evaluator, for scoring): the path resampled every ``step``
  m (half the terrain's spacing), a ray test (:func:`rosefly.guidance.line_of_sight.line_of_sight`)
  from every radar to every sample, trapezoids over the 3D chords, as the exposure meter integrates a
  flown track through its visibility gate (:mod:`rosefly.sim.meters.visibility`). Its quadrature error: where the rate is smooth,
  the trapezoid's ``(ds**2 / 12) integral |f''|``, below ``n (n + 1) (ds / r)**2 / 12`` relative
  (1e-3 at ``ds = 37 m`` from ``r = 1.5 km``); at each edge of a shadow the rate jumps, and the
  trapezoid straddling it is off by at most ``ds f / 2`` (half a sample's exposure at the edge).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .checks import finite, positive
from .line_of_sight import STANDARD_REFRACTION, line_of_sight, masking_altitude
from .terrain import Terrain
from .threats import Threat

__all__ = ["SOFTNESS", "SHADOW_BIAS", "TerrainMasking", "masked_path_exposure", "resample_path"]

SOFTNESS = 10.0
"""Height scale of the smooth visibility weight of the refinement, m (see the module)."""
SHADOW_BIAS = 2.0
"""The smooth weight is 1/2 at ``SHADOW_BIAS * SOFTNESS`` m below a shadow's edge (see the module)."""


def resample_path(path: ArrayLike, step: float) -> tuple[np.ndarray, np.ndarray]:
    """A polyline cut into equal pieces of at most ``step`` m per segment.

    Parameters
    ----------
    path : array_like, shape (N, 2)
        East/north vertices, m.
    step : float
        Largest piece, m (> 0).

    Returns
    -------
    points : ndarray, shape (M, 2)
        East/north samples, m, the original vertices among them.
    vertex : ndarray of int, shape (N,)
        Index in ``points`` of each original vertex.
    """
    p = np.asarray(path, dtype=float)
    seg = np.hypot(*np.diff(p, axis=0).T)
    pieces = np.maximum(1, np.ceil(seg / step)).astype(np.intp)
    owner = np.repeat(np.arange(seg.size), pieces)
    j = np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    t = (j / pieces[owner])[:, None]
    points = np.vstack([p[:-1][owner] + t * (p[1:] - p[:-1])[owner], p[-1:]])
    vertex = np.concatenate([[0], np.cumsum(pieces)])
    return points, vertex


def _flight_height(terrain: Terrain, east: np.ndarray, north: np.ndarray, altitude: float | None,
                   above_ground: float | None) -> np.ndarray:
    if altitude is not None:
        return np.full(np.shape(east), altitude)
    ground = terrain.elevation(east, north)
    return np.nan_to_num(ground, nan=0.0) + above_ground  # beyond the grid: ground at sea level


def _check_height(altitude: float | None, above_ground: float | None) -> tuple[float | None, float | None]:
    if (altitude is None) == (above_ground is None):
        raise ValueError("give the flight height as exactly one of altitude (m above sea level) and above_ground "
                         f"(m above the terrain), got altitude={altitude!r}, above_ground={above_ground!r}")
    if altitude is not None:
        return finite(altitude, "altitude", "m above sea level"), None
    return None, positive(above_ground, "above_ground", "m above the terrain")


def masked_path_exposure(path: ArrayLike, threats: Threat | tuple[Threat, ...], terrain: Terrain, *,
                         altitude: float | None = None, above_ground: float | None = None,
                         refraction: float = STANDARD_REFRACTION, step: float | None = None) -> float:
    """Exposure of a path counting only what the terrain does not hide, by a ray test at every sample.

    Parameters
    ----------
    path : array_like, shape (N, 2)
        East/north vertices, m.
    threats : Threat or tuple of Threat
        Radars and passive sensors (their ``up`` is their height above sea level, m).
    terrain : Terrain
    altitude : float, optional
        Flight height above sea level, m.
    above_ground : float, optional
        Flight height above the terrain under the aircraft, m (exactly one of the two).
    refraction : float
        Effective-Earth factor ``k`` of the rays.
    step : float, optional
        Largest distance between samples along the path, m (half the terrain's spacing).

    Returns
    -------
    float
        ``integral sum_j v_j P_j / r_j**n ds`` by trapezoids over the 3D chords between samples (the
        error is stated in the module), power-weighted (m**-3 for a radar of power 1).
    """
    altitude, above_ground = _check_height(altitude, above_ground)
    threats = (threats,) if isinstance(threats, Threat) else tuple(threats)
    step = 0.5 * terrain.spacing if step is None else positive(step, "step", "m")
    points, _ = resample_path(path, step)
    up = _flight_height(terrain, points[:, 0], points[:, 1], altitude, above_ground)
    here = np.column_stack([points, up])
    rate = np.zeros(len(here))
    for t in threats:
        seen = np.atleast_1d(line_of_sight(terrain, (t.east, t.north, t.up), here, k=refraction))
        r = np.linalg.norm(here - np.array([t.east, t.north, t.up]), axis=1)
        rate += np.where(seen, t.power / r**t.exponent, 0.0)
    chord = np.linalg.norm(np.diff(here, axis=0), axis=1)
    return float(np.sum(0.5 * (rate[:-1] + rate[1:]) * chord))


@functools.lru_cache(maxsize=16)
def _rasters(terrain: Terrain, radars: tuple[tuple[float, float, float], ...], k: float) -> tuple[Terrain, ...]:
    """One masking-altitude raster per radar position (a campaign plans the same terrain many times)."""
    return tuple(masking_altitude(terrain, r, k=k) for r in radars)


def _smoothed(raster: np.ndarray) -> np.ndarray:
    """The raster smoothed over one cell (NaN: far below, i.e. visible), for the refinement's gradient."""
    from scipy.ndimage import gaussian_filter

    return gaussian_filter(np.nan_to_num(raster, nan=-1e4), sigma=1.0, mode="nearest")


def _bilinear_gradient(grid: np.ndarray, terrain: Terrain, east: np.ndarray,
                       north: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear value of a grid on the terrain's nodes and its exact gradient (d/deast, d/dnorth), per m.

    The points must lie on the grid (the callers clip them); the gradient is that of the bilinear
    interpolant itself, so SLSQP's line searches see a consistent pair (it is discontinuous only
    across cell edges, where the one-cell smoothing has made the jumps small).
    """
    rows, cols = grid.shape
    r = np.clip((north - terrain.north0) / terrain.d_north, 0.0, rows - 1)
    c = np.clip((east - terrain.east0) / terrain.d_east, 0.0, cols - 1)
    i = np.minimum(r.astype(np.intp), rows - 2)
    j = np.minimum(c.astype(np.intp), cols - 2)
    fr, fc = r - i, c - j
    h00, h01, h10, h11 = grid[i, j], grid[i, j + 1], grid[i + 1, j], grid[i + 1, j + 1]
    low, high = h00 + (h01 - h00) * fc, h10 + (h11 - h10) * fc
    value = low + (high - low) * fr
    d_east = ((h01 - h00) * (1.0 - fr) + (h11 - h10) * fr) / terrain.d_east
    d_north = (high - low) / terrain.d_north
    return value, np.column_stack([d_east, d_north])


@dataclass(frozen=True, eq=False)
class TerrainMasking:
    """What the terrain hides of a flight at a planned height from each threat (see the module).

    Parameters
    ----------
    terrain : Terrain
    threats : tuple of Threat
    altitude : float, optional
        Flight height above sea level, m.
    above_ground : float, optional
        Flight height above the terrain, m (exactly one of the two).
    refraction : float
        Effective-Earth factor ``k``.

    Attributes
    ----------
    rasters : tuple of Terrain
        Each threat's masking altitude on the terrain's grid, m above sea level.
    """

    terrain: Terrain
    threats: tuple[Threat, ...]
    altitude: float | None = None
    above_ground: float | None = None
    refraction: float = STANDARD_REFRACTION

    def __post_init__(self) -> None:
        altitude, above_ground = _check_height(self.altitude, self.above_ground)
        object.__setattr__(self, "altitude", altitude)
        object.__setattr__(self, "above_ground", above_ground)
        object.__setattr__(self, "threats", tuple(self.threats))
        radars = tuple((float(t.east), float(t.north), float(t.up)) for t in self.threats)
        object.__setattr__(self, "rasters", _rasters(self.terrain, radars, float(self.refraction)))
        object.__setattr__(self, "_smooth", None)

    @property
    def step(self) -> float:
        """Largest piece of a path between two samples of :meth:`cumulative`, m (half a terrain cell)."""
        return 0.5 * self.terrain.spacing

    def height(self, east: ArrayLike, north: ArrayLike) -> np.ndarray:
        """Flight height above sea level at points of the plane, m."""
        e, n = np.broadcast_arrays(np.asarray(east, dtype=float), np.asarray(north, dtype=float))
        return _flight_height(self.terrain, e, n, self.altitude, self.above_ground)

    def visible(self, east: ArrayLike, north: ArrayLike) -> np.ndarray:
        """Whether each threat sees the aircraft at each point (raster lookup), shape (threats, ...)."""
        e, n = np.broadcast_arrays(np.asarray(east, dtype=float), np.asarray(north, dtype=float))
        h = self.height(e, n)
        out = np.empty((len(self.threats),) + e.shape, dtype=bool)
        for j, raster in enumerate(self.rasters):
            m = raster.elevation(e, n)
            out[j] = np.isnan(m) | (h >= m)  # beyond the grid the terrain hides nothing
        return out

    def rate(self, east: ArrayLike, north: ArrayLike, *, masked: bool = True) -> np.ndarray:
        """Exposure rate ``sum_j v_j P_j / r_j**n`` at points (3D range), per m; ``masked=False``: every
        threat seen."""
        e, n = np.broadcast_arrays(np.asarray(east, dtype=float), np.asarray(north, dtype=float))
        h = self.height(e, n)
        seen = self.visible(e, n) if masked else np.ones((len(self.threats),) + e.shape, dtype=bool)
        out = np.zeros(e.shape)
        for j, t in enumerate(self.threats):
            r2 = (e - t.east) ** 2 + (n - t.north) ** 2 + (h - t.up) ** 2
            out += np.where(seen[j], t.power / r2 ** (0.5 * t.exponent), 0.0)
        return out

    def cumulative(self, path: ArrayLike) -> np.ndarray:
        """Masked exposure accumulated to each vertex of a path (raster visibility, trapezoids at most
        :attr:`step` long over the 3D chords), shape (N,)."""
        points, vertex = resample_path(path, self.step)
        f = self.rate(points[:, 0], points[:, 1])
        h = self.height(points[:, 0], points[:, 1])
        chord = np.linalg.norm(np.diff(np.column_stack([points, h]), axis=0), axis=1)
        total = np.concatenate([[0.0], np.cumsum(0.5 * (f[:-1] + f[1:]) * chord)])
        return total[vertex]

    def _smooth_fields(self) -> tuple[tuple[np.ndarray, ...], np.ndarray | None]:
        """The rasters of the refinement's surrogate, smoothed over one cell: each threat's masking
        altitude (above the terrain for an above-ground flight), and the terrain (above-ground only)."""
        if self._smooth is None:
            agl = self.above_ground is not None
            rasters = tuple(_smoothed(r.heights - (self.terrain.heights if agl else 0.0)) for r in self.rasters)
            object.__setattr__(self, "_smooth", (rasters, _smoothed(self.terrain.heights) if agl else None))
        return self._smooth

    def smooth_exposure(self, points: np.ndarray) -> tuple[float, np.ndarray]:
        """The refinement's surrogate of the masked exposure of a polyline and its gradient by vertex.

        Parameters
        ----------
        points : ndarray, shape (M + 1, 2)
            East/north vertices, m (a finely sampled spline: trapezoids between vertices).

        Returns
        -------
        cost : float
            ``sum_i (f_i + f_{i+1}) L_i / 2`` with ``f`` the smooth-weighted rate (see the module) at
            the vertices and ``L_i`` the planar segment lengths.
        gradient : ndarray, shape (M + 1, 2)
            Its gradient with respect to the vertices, per m.
        """
        p = np.asarray(points, dtype=float)
        e, n = p[:, 0], p[:, 1]
        west, east, south, north = self.terrain.bounds
        inside = (e >= west) & (e <= east) & (n >= south) & (n <= north)
        margins, ground = self._smooth_fields()
        if ground is None:
            h, dh = np.full(e.shape, self.altitude), np.zeros((e.size, 2))
        else:
            z, dz_dp = _bilinear_gradient(ground, self.terrain, e, n)
            h = np.where(inside, z, 0.0) + self.above_ground
            dh = np.where(inside[:, None], dz_dp, 0.0)
        level = self.altitude if ground is None else self.above_ground
        f = np.zeros(e.size)
        df = np.zeros((e.size, 2))
        for t, margin in zip(self.threats, margins):
            m, dm = _bilinear_gradient(margin, self.terrain, e, n)
            u = (level - m) / SOFTNESS + SHADOW_BIAS
            du = -dm / SOFTNESS
            weight = np.where(inside, 0.5 * (1.0 + np.tanh(0.5 * u)), 1.0)  # the logistic sigmoid, without overflow
            dweight = np.where(inside, weight * (1.0 - weight), 0.0)[:, None] * du
            rel = np.column_stack([e - t.east, n - t.north])
            dz = h - t.up
            r2 = np.sum(rel**2, axis=1) + dz**2
            g = t.power * r2 ** (-0.5 * t.exponent)
            dg = (-t.exponent * g / r2)[:, None] * (rel + dz[:, None] * dh)
            f += weight * g
            df += weight[:, None] * dg + g[:, None] * dweight
        d = np.diff(p, axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        unit = d / np.where(seg > 0.0, seg, 1.0)[:, None]
        mean = 0.5 * (f[:-1] + f[1:])
        cost = float(np.sum(mean * seg))
        grad = np.zeros_like(p)
        grad[:-1] += 0.5 * seg[:, None] * df[:-1] - mean[:, None] * unit
        grad[1:] += 0.5 * seg[:, None] * df[1:] + mean[:, None] * unit
        return cost, grad
