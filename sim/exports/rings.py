"""Rings of equal exposure rate: where the summed rate of a scenario's threats equals a level.

The exposure rate ``G(x) = sum_i P_i / r_i**n_i`` (per metre of path) is contoured on a grid over the
scenario's threats and plans (contourpy, matplotlib's contouring); each level gives the regions
where ``G >= level`` as polygons with holes. The default levels are the highest rate the plan
meets (the plan touches that ring and never enters it) and one and two decades below it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from contourpy import FillType, contour_generator

from rosefly.guidance.threats import Threat

__all__ = ["Ring", "exposure_rate", "rate_rings", "default_levels"]

_GRID = 401  # points per side of the contouring grid


@dataclass(frozen=True)
class Ring:
    """The region where the exposure rate is at least ``level``.

    Attributes
    ----------
    level : float
        Exposure rate, per m of path (m**-4 for radars of power 1).
    polygons : list of list of numpy.ndarray
        Each polygon: its outer boundary, then its holes, each an (K, 2) closed ring of east/north m
        (first point repeated last).
    """

    level: float
    polygons: list[list[np.ndarray]]


def exposure_rate(points: np.ndarray, threats: Sequence[Threat]) -> np.ndarray:
    """Summed exposure rate of ``threats`` at east/north ``points`` (shape (..., 2), m)."""
    total = np.zeros(np.shape(points)[:-1])
    for threat in threats:
        total = total + threat.rate(points)
    return total


def default_levels(paths: Sequence[np.ndarray], threats: Sequence[Threat]) -> list[float]:
    """The highest rate on the paths' vertices, and 1/10 and 1/100 of it (highest first)."""
    peak = max(float(np.max(exposure_rate(np.asarray(p, dtype=float), threats))) for p in paths)
    return [peak, peak / 10.0, peak / 100.0]


def rate_rings(threats: Sequence[Threat], paths: Sequence[np.ndarray], levels: Sequence[float] | None = None,
               margin: float = 0.25) -> list[Ring]:
    """Rings of equal exposure rate over the box around the threats and ``paths``.

    Parameters
    ----------
    threats : sequence of Threat
    paths : sequence of numpy.ndarray, shape (N, 2)
        East/north m; their box (with the threats), grown by ``margin`` of its size on each side, is
        contoured.
    levels : sequence of float, optional
        Rates (per m); default :func:`default_levels`.
    margin : float
        Fraction of the box's larger side added on every side.

    Returns
    -------
    list of Ring
        One per level, in the order given (a level above the whole grid has no polygons).
    """
    if not threats:
        return []
    levels = default_levels(paths, threats) if levels is None else list(levels)
    pts = np.vstack([np.asarray(p, dtype=float) for p in paths] + [np.array([t.position for t in threats])])
    low, high = pts.min(axis=0), pts.max(axis=0)
    pad = margin * max(float(np.max(high - low)), 1.0)
    east = np.linspace(low[0] - pad, high[0] + pad, _GRID)
    north = np.linspace(low[1] - pad, high[1] + pad, _GRID)
    grid = np.stack(np.meshgrid(east, north), axis=-1)
    with np.errstate(divide="ignore"):
        rate = np.log10(np.maximum(exposure_rate(grid, threats), 1e-300))
    # on a log scale, so that the contour lines of 1/r^n fields are smooth where they are tight
    generator = contour_generator(east, north, np.minimum(rate, 300.0), fill_type=FillType.OuterOffset)
    rings = []
    for level in levels:
        points, offsets = generator.filled(np.log10(level), 301.0)
        polygons = []
        for poly_points, poly_offsets in zip(points, offsets):
            parts = [poly_points[a:b] for a, b in zip(poly_offsets[:-1], poly_offsets[1:])]
            polygons.append(parts)
        rings.append(Ring(float(level), polygons))
    return rings
