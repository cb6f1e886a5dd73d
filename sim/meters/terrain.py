"""What the terrain hid of a vehicle in flight: each threat's line of sight and the exposure received while seen.

At every guidance tick the meter tests, for every threat ``j``, the line of sight from the threat
(its east, north and ``up``) to the aircraft (the tick's east, north, up) over the scenario's
terrain with its effective-Earth refraction (:func:`rosefly.guidance.line_of_sight.line_of_sight`:
terrain sampled every half grid cell along the ray, k = ``[terrain] refraction``), vectorised over
the block's ticks. Positions are the planning plane's with geodetic heights, as the log holds
them, so that the log can be tested again exactly; the Earth's curvature enters through the
effective-Earth bulge of the ray, not through the plane.

Log columns (per vehicle, on its state topic): ``visible_<j>`` (1 while threat j sees the vehicle,
0 while the terrain hides it, for every threat), ``ground_clearance`` (the aircraft's height above the
terrain under it, m; NaN beyond the grid) and ``masked_exposure`` (cumulative ``sum_j visible_j
power_j / r_j^n ds`` along the 3D path with the 3D range ``r_j``, trapezoidal between ticks).
Report fields: ``masked_exposure``, ``unmasked_exposure`` (the same integral with every threat
seen: what the terrain would not have hidden), ``visible_fraction_<j>`` (fraction of ticks threat j
saw the vehicle) and ``min_ground_clearance`` (m). A scenario without ``[terrain]`` gets no columns
and no fields (its logs and reports unchanged).
"""

from __future__ import annotations

import math

import numpy as np

from rosefly.guidance.line_of_sight import line_of_sight

from .samples import MeterContext, NullMeter, SampleBlock

__all__ = ["TerrainMeter", "terrain_meter"]


class TerrainMeter:
    """Line of sight of every threat over the terrain, and the exposure received while seen (see the module).

    Parameters
    ----------
    context : MeterContext
        Its ``terrain`` (not None), ``refraction`` and ``threats``.
    """

    def __init__(self, context: MeterContext) -> None:
        if context.terrain is None:
            raise ValueError("a terrain meter needs the scenario's terrain (MeterContext.terrain)")
        self._terrain = context.terrain
        self._k = float(context.refraction)
        self._threats = tuple(context.threats)
        self._positions = np.array([(t.east, t.north, t.up) for t in self._threats], dtype=float).reshape(-1, 3)
        self.columns = tuple(f"visible_{j}" for j in range(len(self._threats))) + ("ground_clearance",
                                                                                    "masked_exposure")
        self._seen = np.zeros(len(self._threats))  # ticks each threat saw the vehicle
        self._ticks = 0
        self._min_clearance = math.inf
        self._masked = 0.0
        self._unmasked = 0.0
        self._last: tuple[np.ndarray, float, float] | None = None  # last position, masked and unmasked rate

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """The block's columns (see the module docstring)."""
        here = np.column_stack((block.east, block.north, block.up)).astype(float).reshape(-1, 3)
        n = len(here)
        out: dict[str, np.ndarray] = {}
        masked_rate, unmasked_rate = np.zeros(n), np.zeros(n)
        for j, threat in enumerate(self._threats):
            seen = np.asarray(line_of_sight(self._terrain, self._positions[j], here, k=self._k),
                              dtype=bool).reshape(n)
            r = np.linalg.norm(here - self._positions[j], axis=1)
            rate = threat.power / r**threat.exponent
            out[f"visible_{j}"] = seen.astype(float)
            masked_rate += np.where(seen, rate, 0.0)
            unmasked_rate += rate
            self._seen[j] += np.count_nonzero(seen)
        clearance = here[:, 2] - self._terrain.elevation(here[:, 0], here[:, 1])
        out["ground_clearance"] = clearance
        if n and np.isfinite(clearance).any():
            self._min_clearance = min(self._min_clearance, float(np.nanmin(clearance)))
        self._ticks += n
        out["masked_exposure"] = self._integrate(here, masked_rate, unmasked_rate)
        return out

    def _integrate(self, here: np.ndarray, masked: np.ndarray, unmasked: np.ndarray) -> np.ndarray:
        """Cumulative masked exposure at each tick (and the unmasked total): trapezoids over the 3D chords."""
        if len(here) == 0:
            return np.zeros(0)
        previous, last_masked, last_unmasked = (here[0], masked[0], unmasked[0]) if self._last is None else self._last
        chords = np.linalg.norm(np.diff(np.vstack([previous[None, :], here]), axis=0), axis=1)
        rates = np.concatenate([[last_masked], masked])
        cumulative = self._masked + np.cumsum(0.5 * (rates[:-1] + rates[1:]) * chords)
        all_rates = np.concatenate([[last_unmasked], unmasked])
        self._unmasked += float(np.sum(0.5 * (all_rates[:-1] + all_rates[1:]) * chords))
        self._masked = float(cumulative[-1])
        self._last = (here[-1], float(masked[-1]), float(unmasked[-1]))
        return cumulative

    def report(self) -> dict[str, float]:
        """``masked_exposure``, ``unmasked_exposure``, ``visible_fraction_<j>`` and ``min_ground_clearance`` (m)."""
        fractions = self._seen / self._ticks if self._ticks else np.full(len(self._threats), math.nan)
        out = {"masked_exposure": self._masked, "unmasked_exposure": self._unmasked}
        out.update({f"visible_fraction_{j}": float(f) for j, f in enumerate(fractions)})
        out["min_ground_clearance"] = self._min_clearance if math.isfinite(self._min_clearance) else math.nan
        return out


def terrain_meter(context: MeterContext) -> TerrainMeter | NullMeter:
    """The built-in factory: a :class:`TerrainMeter` when the scenario has terrain, else a meter that
    records nothing."""
    return NullMeter() if context.terrain is None else TerrainMeter(context)
