"""Whether each threat sees a vehicle, tick by tick: the one gate of the exposure and detection meters.

A threat ``j`` sees the vehicle at a guidance tick when both hold:

* it is **switched on**: a threat known from take-off always is; a pop-up threat (``appears_at``,
  ``appears_within``: :class:`rosefly.sim.scenario.model.Appearance`) from the first tick at which
  :meth:`~rosefly.sim.scenario.model.Appearance.appeared` holds for this vehicle at the threat's
  true position, on (latched) from then on. That is the very test, on the very ticks, by which the
  vehicle's re-planner (:class:`rosefly.sim.missions.replanning.Replanner`) learns of the threat, so
  the meters start counting a pop-up radar at the tick the flight re-plans for it;
* it has a **line of sight** to the aircraft over the scenario's terrain (``[terrain]``; always, without
  one): :func:`rosefly.guidance.line_of_sight.line_of_sight` from the threat's east, north and
  ``up`` to the tick's east, north and up, with the terrain's effective-Earth refraction, terrain
  sampled every half grid cell along the ray. Positions are the planning plane's with geodetic
  heights, as the log holds them, so that a log can be tested again exactly.

The ray test of a block of ticks costs about 22 us per tick and threat on the sample DEM (``python -m
benchmarks terrain``); the gate screens it. Per threat and terrain (cached in the process), it sweeps
the threat's masking-altitude raster (:func:`rosefly.guidance.line_of_sight.masking_altitude`) and
measures the raster's error band (:func:`rosefly.guidance.line_of_sight.masking_band`: twice the
largest error found at 4000 points, plus a metre; 27.9 m for the example radar of
``tests/data/terrain_jacksboro.toml``). At each tick one bilinear lookup of the raster decides: a
height more than the band above the masking altitude is seen, more than the band below is hidden,
and only the ticks within the band (near a shadow edge) or off the raster are ray-tested. The answer
is the full ray test's at every tick of the flights checked (``tests/test_terrain_flight.py``).
Making a screen costs about 0.45 s (raster and band), the ray tests of some 20,000 ticks: the gate
uses a screen already made in the process at once (a batch's or campaign's later flights near the
same threat), and otherwise ray-tests every tick until a threat has had :data:`SCREEN_AFTER` ticks
ray-tested, then makes its screen. ``Visibility(..., screen=True)`` screens from the first tick,
``screen=False`` never does; the answer is the same.

:class:`Visibility` holds that gate for one vehicle (its state: which pop-ups are on); the meters of
the vehicle share it through :attr:`rosefly.sim.meters.MeterContext.visibility` and ask it once per
block (:meth:`Visibility.seen`, memoised on the block); a caller that needs each tick's answer as it is
flown (the Gymnasium environment's reward, :mod:`rosefly.sim.gym.env`) keeps a gate of its own over the same
threats and asks it tick by tick (:meth:`Visibility.seen_at`: the same code on a one-tick block, the
raster's lookup in scalar arithmetic to the same bits). The exposure meter
(:mod:`rosefly.sim.meters.exposure`) then counts a threat's rate only at the ticks it sees the
vehicle, the detection meter (:mod:`rosefly.sim.meters.detection`) its signature-weighted rate and its
scans. A scenario with neither terrain nor pop-up threats has no gate (``visibility`` None): every
threat sees the vehicle everywhere and its logs are what they were.

:class:`VisibilityMeter` logs the gate: ``visible_<j>`` (1 while threat j sees the vehicle, 0 while
it is off or the terrain hides the vehicle, for every threat) and, with terrain,
``ground_clearance`` (the aircraft's height above the terrain under it, m; NaN beyond the grid).
Report fields: ``visible_fraction_<j>`` (fraction of ticks threat j saw the vehicle) and, with
terrain, ``min_ground_clearance`` (m).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rosefly.guidance import Threat
from rosefly.guidance.line_of_sight import STANDARD_REFRACTION, line_of_sight, masking_altitude, masking_band
from rosefly.guidance.terrain import Terrain

from .samples import MeterContext, NullMeter, SampleBlock

__all__ = ["Visibility", "VisibilityMeter", "visibility_meter", "needs_visibility", "SCREEN_AFTER"]

SCREEN_AFTER = 20_000
"""Ticks ray-tested for a threat after which the gate makes its screen (when none is cached): about what
making one costs (0.45 s) in ray tests (22 us a tick on the sample DEM)."""


def needs_visibility(terrain: Terrain | None, appearances: Sequence) -> bool:
    """Whether a vehicle's meters need a :class:`Visibility` gate: the scenario has terrain or a pop-up threat."""
    return terrain is not None or any(a is not None and a.pops_up for a in appearances)


class Visibility:
    """Which threats see one vehicle at each tick (see the module): switched on, and in line of sight.

    Parameters
    ----------
    threats : sequence of Threat
        Every threat of the scenario, at its true position, in scenario order.
    terrain : Terrain, optional
        The ground under the scenario; None: nothing hides the vehicle.
    refraction : float
        The effective-Earth factor of the line of sight (4/3).
    appearances : sequence of Appearance, optional
        Each threat's appearance (:class:`rosefly.sim.scenario.model.Appearance`), in the order of
        ``threats``; empty: every threat is on from take-off.
    screen : bool or None
        Screen the ray test with each threat's masking-altitude raster (see the module): True from the
        first tick, False never, None (default) when a screen is cached or after :data:`SCREEN_AFTER`
        ticks ray-tested.

    Attributes
    ----------
    ray_tested, ticks : int
        Ticks ray-tested (of threats switched on) and ticks gated, summed over the threats.
    """

    def __init__(self, threats: Sequence[Threat], terrain: Terrain | None = None,
                 refraction: float = STANDARD_REFRACTION, appearances: Sequence = (), screen: bool | None = None) -> None:
        self.threats = tuple(threats)
        if appearances and len(appearances) != len(self.threats):
            raise ValueError(f"{len(appearances)} appearances for {len(self.threats)} threats; one per threat or none")
        self.terrain = terrain
        self.refraction = float(refraction)
        self._appearances = tuple(appearances) or (None,) * len(self.threats)
        self._pop_ups = [j for j, a in enumerate(self._appearances) if a is not None and a.pops_up]
        self._on = [j not in self._pop_ups for j in range(len(self.threats))]  # latched: on from its first tick
        self._positions = np.array([(t.east, t.north, t.up) for t in self.threats], dtype=float).reshape(-1, 3)
        self._block: SampleBlock | None = None
        self._seen = np.zeros((len(self.threats), 0), dtype=bool)
        self._screen = screen if terrain is not None else False
        self._tested = [0] * len(self.threats)  # ticks ray-tested per threat
        self.ray_tested = self.ticks = 0

    def seen(self, block: SampleBlock) -> np.ndarray:
        """Whether each threat sees the vehicle at each tick of the block, shape (threats, ticks), bool.

        Blocks come in time order, each once (a pop-up stays on from its first tick); asking again for
        the block just seen returns the same array (the meters of a vehicle share one gate).
        """
        if block is self._block:
            return self._seen
        seen = self._gate(block.time, block.east, block.north, block.up)
        self._block, self._seen = block, seen
        return seen

    def seen_at(self, time: float, east: float, north: float, up: float) -> tuple[bool, ...]:
        """Whether each threat sees the vehicle at one tick: :meth:`seen` of a block of that one tick.

        The same code as :meth:`seen` (so that the two cannot disagree), for a caller that needs each
        tick's answer as it is flown (:class:`rosefly.sim.gym.env.RoseflyEnv`'s reward). Ticks come in
        time order, each once, as blocks to :meth:`seen`: one gate is asked either per tick or per block.

        Parameters
        ----------
        time : float
            The tick's flight time, s.
        east, north, up : float
            The aircraft's position, m (planning plane; geodetic height above sea level).

        Returns
        -------
        tuple of bool
            One per threat, in scenario order.
        """
        seen = self._gate(np.array([time], dtype=float), np.array([east], dtype=float),
                          np.array([north], dtype=float), np.array([up], dtype=float))
        return tuple(seen[:, 0].tolist())

    @property
    def switched_on(self) -> tuple[bool, ...]:
        """Whether each threat is on after the ticks asked so far (a pop-up from the first tick it appeared)."""
        return tuple(self._on)

    def _gate(self, time: np.ndarray, east: np.ndarray, north: np.ndarray, up: np.ndarray) -> np.ndarray:
        """Whether each threat sees the vehicle at each of these ticks (s; m), shape (threats, ticks): the
        ticks after those asked before (see the module)."""
        n = len(time)
        seen = np.ones((len(self.threats), n), dtype=bool)
        for j in self._pop_ups:
            seen[j] = self._switched_on(j, time, east, north)
        if self.terrain is not None and n:
            here = np.column_stack((east, north, up)).astype(float).reshape(-1, 3)
            for j in range(len(self.threats)):
                on = seen[j].copy()
                self.ticks += n
                key = (self.terrain, tuple(self._positions[j]), self.refraction)
                screened = self._screen if self._screen is not None else (
                    self._tested[j] >= SCREEN_AFTER or key in _SCREENS)
                if screened and on.any():
                    mask, band = _screen(*key)
                    # one tick (seen_at): the raster's height_at, elevation's formula in scalar arithmetic
                    # (the same bits: tests/test_terrain.py) without NumPy's per-call cost
                    lookup = (mask.elevation(here[:, 0], here[:, 1]) if n > 1 else
                              np.array([mask.height_at(float(here[0, 0]), float(here[0, 1]))]))
                    above, below = here[:, 2] >= lookup + band, here[:, 2] < lookup - band  # NaN: neither
                    seen[j] = on & above
                    on &= ~(above | below)  # near the shadow edge or off the raster: the ray decides
                if on.any():  # a threat still off needs no ray
                    self.ray_tested += int(np.count_nonzero(on))
                    self._tested[j] += int(np.count_nonzero(on))
                    seen[j, on] = np.asarray(line_of_sight(self.terrain, self._positions[j], here[on],
                                                           k=self.refraction), dtype=bool).reshape(-1)
        return seen

    def _switched_on(self, j: int, time: np.ndarray, east: np.ndarray, north: np.ndarray) -> np.ndarray:
        """Pop-up threat j's switch over these ticks: the re-planner's own test, tick by tick until it holds."""
        n = len(time)
        if self._on[j]:
            return np.ones(n, dtype=bool)
        appearance, threat = self._appearances[j], self.threats[j]
        for i in range(n):
            if appearance.appeared(float(time[i]), float(east[i]), float(north[i]), threat):
                self._on[j] = True
                return np.arange(n) >= i
        return np.zeros(n, dtype=bool)


_SCREENS: dict[tuple, tuple[Terrain, float]] = {}  # made in this process: (terrain, radar, k) -> (raster, band)
_KEPT = 16  # screens kept (the oldest goes first)


def _screen(terrain: Terrain, radar: tuple[float, float, float], k: float) -> tuple[Terrain, float]:
    """A threat's masking-altitude raster over the terrain and its measured error band (m): made once per
    threat position, terrain and refraction in a process (a batch's or campaign's flights share it)."""
    key = (terrain, radar, k)  # a Terrain hashes by identity: one loaded grid
    if key not in _SCREENS:
        mask = masking_altitude(terrain, radar, k=k)
        _SCREENS[key] = (mask, masking_band(terrain, radar, mask, k=k))
        while len(_SCREENS) > _KEPT:
            del _SCREENS[next(iter(_SCREENS))]
    return _SCREENS[key]


class VisibilityMeter:
    """Logs a vehicle's :class:`Visibility` gate and its height above the terrain (see the module).

    Parameters
    ----------
    context : MeterContext
        Its ``visibility`` (not None).
    """

    def __init__(self, context: MeterContext) -> None:
        if context.visibility is None:
            raise ValueError("a visibility meter needs the vehicle's gate (MeterContext.visibility)")
        self._gate = context.visibility
        self._terrain = self._gate.terrain
        n = len(self._gate.threats)
        self.columns = tuple(f"visible_{j}" for j in range(n)) + (("ground_clearance",) if self._terrain else ())
        self._seen = np.zeros(n)  # ticks each threat saw the vehicle
        self._ticks = 0
        self._min_clearance = math.inf

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """The block's columns (see the module docstring)."""
        seen = self._gate.seen(block)
        out = {f"visible_{j}": row.astype(float) for j, row in enumerate(seen)}
        self._seen += np.count_nonzero(seen, axis=1)
        self._ticks += len(block)
        if self._terrain is not None:
            clearance = np.asarray(block.up, dtype=float) - self._terrain.elevation(block.east, block.north)
            out["ground_clearance"] = clearance
            if len(block) and np.isfinite(clearance).any():
                self._min_clearance = min(self._min_clearance, float(np.nanmin(clearance)))
        return out

    def report(self) -> dict[str, float]:
        """``visible_fraction_<j>`` and, with terrain, ``min_ground_clearance`` (m)."""
        fractions = self._seen / self._ticks if self._ticks else np.full(len(self._seen), math.nan)
        out = {f"visible_fraction_{j}": float(f) for j, f in enumerate(fractions)}
        if self._terrain is not None:
            out["min_ground_clearance"] = self._min_clearance if math.isfinite(self._min_clearance) else math.nan
        return out


def visibility_meter(context: MeterContext) -> VisibilityMeter | NullMeter:
    """The built-in factory: a :class:`VisibilityMeter` when the vehicle has a gate (terrain or a pop-up
    threat), else a meter that records nothing."""
    return NullMeter() if context.visibility is None else VisibilityMeter(context)
