"""In-flight exposure: what a vehicle actually receives along the track it flies.

Three integrals of the threats' rates are kept per vehicle:

* planar: ``sum P / r**n ds`` with ``r`` the ground range, over the ground track — the quantity
  the planners minimise. Each chord between two samples is integrated exactly (the same
  straight-segment integrals as :func:`rosefly.guidance.path_exposure`), so the result equals the
  exposure of the logged track.
* slant: the same rate with the true 3D range to the threat over the true 3D path, trapezoidal
  between samples. In a flight (an ``origin`` given) both are straight lines in WGS84 ECEF: the
  aircraft's ECEF position from JSBSim (``AircraftState.ecef``) and the threat's from its
  projected east and north (:class:`rosefly.aircraft.geodesy.MapProjection`) at the geodetic height
  ``up``; far from the origin the Earth's curvature lifts the path above a threat's horizon
  plane, which a flat east-north-up would miss (13 times too little exposure 500 km east at
  latitude 60). Samples made by hand without an origin use the flat east, north, up.
* time: the planar rate integrated over time (``P / r**n dt``, m**-4 s for a radar of power 1),
  what a sensor integrating energy sees when the ground speed is not constant (wind).

With a visibility gate (:mod:`rosefly.sim.meters.visibility`: terrain or pop-up threats) a threat counts
only while it sees the vehicle: its rates are zero at the ticks it does not (the logged ``exposure_rate``
too), and each chord's exact planar integral is weighted by the mean of its two ends' visibility (0,
1/2 or 1: the trapezoid rule of the on/off indicator, as the slant and time integrals' trapezoids of
the gated rates give), so a chord across a shadow edge counts half. Without a gate the integrals are
exactly those of an ungated meter.

Samples are integrated in vectorised blocks (:meth:`ExposureMeter.measure`): the per-sample cost
stays far below the flight dynamics' own. The meter is one of the flight loop's
plug-ins (:mod:`rosefly.sim.meters`): it logs the rate, the cumulative planar and slant exposure and the
arc length flown at every sample, and reports the three totals and the length flown.
"""

from __future__ import annotations

import numpy as np

from rosefly.guidance import Threat, segment_exposure

from rosefly.aircraft.geodesy import MapProjection

from ..logs.schema import EXPOSURE_FIELDS
from .samples import Gate, SampleBlock

__all__ = ["ExposureMeter"]


class ExposureMeter:
    """Integrates the exposure of one vehicle's samples (time s, east/north/up m).

    Parameters
    ----------
    threats : sequence of Threat
    origin : tuple of float, optional
        Latitude and longitude of the world origin, degrees: slant ranges are then true 3D ones in
        ECEF, from each sample's ``state.ecef`` (see the module docstring).
    visibility : Gate, optional
        Which threats see the vehicle at each tick (:class:`rosefly.sim.meters.visibility.Visibility`,
        over the same threats): a threat counts only while it does. None: every threat, everywhere.

    Attributes
    ----------
    columns : tuple of str
        ``exposure_rate`` (planar rate at each sample, per m of path), ``exposure_planar``,
        ``exposure_slant`` (cumulative exposure at each sample) and ``arc_length`` (ground track
        flown up to each sample, m).
    planar, slant, time, flown : float
        The totals so far: planar, slant and time exposure, and the ground track flown (m).
    """

    columns: tuple[str, ...] = EXPOSURE_FIELDS

    def __init__(self, threats: tuple[Threat, ...], origin: tuple[float, float] | None = None,
                 visibility: Gate | None = None) -> None:
        if not threats:
            raise ValueError("an exposure meter needs at least one threat")
        self._threats = tuple(threats)
        if visibility is not None and len(visibility.threats) != len(self._threats):
            raise ValueError(f"the visibility gate has {len(visibility.threats)} threats, the exposure meter "
                             f"{len(self._threats)}; one gate over the same threats")
        self._visibility = visibility
        self._last_seen: np.ndarray | None = None  # each threat's visibility at the last sample (with a gate)
        self._threat_ecef: np.ndarray | None = None
        if origin is not None:
            projection = MapProjection(*origin)
            self._threat_ecef = np.array([projection.to_ecef(t.east, t.north, t.up) for t in self._threats])
        self._last_ecef: np.ndarray | None = None
        self._last: tuple[float, float, float, float] | None = None
        self._last_rates = (0.0, 0.0)  # planar, slant rate at the last sample
        self.planar = 0.0
        self.slant = 0.0
        self.time = 0.0
        self.flown = 0.0

    def _rates(self, p: np.ndarray, ecef: np.ndarray | None,
               seen: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        planar = np.zeros(len(p))
        slant = np.zeros(len(p))
        for i, t in enumerate(self._threats):
            rate = t.rate(p[:, 1:3])
            if ecef is None:
                r2 = (p[:, 1] - t.east) ** 2 + (p[:, 2] - t.north) ** 2 + (p[:, 3] - t.up) ** 2  # flat 3D range
            else:
                r2 = np.sum((ecef - self._threat_ecef[i]) ** 2, axis=1)  # true 3D range
            slant_rate = t.power / r2 ** (t.exponent // 2)
            if seen is not None:  # nothing from a threat that does not see the vehicle
                rate, slant_rate = np.where(seen[i], rate, 0.0), np.where(seen[i], slant_rate, 0.0)
            planar += rate
            slant += slant_rate
        return planar, slant

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Integrate a block of samples (time s, east/north/up m; with an origin, the states' ECEF
        positions too), after the blocks before it; returns its :attr:`columns` (empty arrays for none)."""
        new = np.column_stack((block.time, block.east, block.north, block.up)).astype(float).reshape(-1, 4)
        new_ecef = None
        if self._threat_ecef is not None:
            if block.state is None:
                raise ValueError("an exposure meter with an origin needs each sample's state (its ECEF position)")
            new_ecef = np.asarray(block.state.ecef, dtype=float).reshape(-1, 3)
        seen = None if self._visibility is None else self._visibility.seen(block)
        rate, slant_rate = self._rates(new, new_ecef, seen)
        if len(new) == 0:
            return dict.fromkeys(self.columns, np.zeros(0))
        if self._last is None:  # the first sample is its own predecessor: a zero-length chord
            self._last, self._last_rates = tuple(new[0]), (float(rate[0]), float(slant_rate[0]))
            if new_ecef is not None:
                self._last_ecef = new_ecef[0]
            if seen is not None:
                self._last_seen = seen[:, 0].astype(float)
        points = np.vstack([np.array(self._last)[None, :], new])
        all_rate = np.concatenate([[self._last_rates[0]], rate])
        all_slant = np.concatenate([[self._last_rates[1]], slant_rate])
        d = np.diff(points, axis=0)
        ground = np.hypot(d[:, 1], d[:, 2])
        if seen is None:
            seg_planar = sum(segment_exposure(points[:-1, 1:3], points[1:, 1:3], t) for t in self._threats)
        else:  # each chord's exact integral, weighted by the mean visibility of its ends
            ends = np.hstack([self._last_seen[:, None], seen.astype(float)])
            weight = 0.5 * (ends[:, :-1] + ends[:, 1:])
            seg_planar = sum(weight[i] * segment_exposure(points[:-1, 1:3], points[1:, 1:3], t)
                             for i, t in enumerate(self._threats))
            self._last_seen = ends[:, -1]
        if new_ecef is None:
            chord = np.sqrt(ground**2 + d[:, 3] ** 2)
        else:
            chord = np.linalg.norm(np.diff(np.vstack([self._last_ecef[None, :], new_ecef]), axis=0), axis=1)
            self._last_ecef = new_ecef[-1]
        seg_slant = 0.5 * (all_slant[:-1] + all_slant[1:]) * chord
        seg_time = 0.5 * (all_rate[:-1] + all_rate[1:]) * d[:, 0]
        planar = self.planar + np.cumsum(seg_planar)
        slant = self.slant + np.cumsum(seg_slant)
        timed = self.time + np.cumsum(seg_time)
        flown = self.flown + np.cumsum(ground)
        self._last = tuple(new[-1])
        self._last_rates = (float(rate[-1]), float(slant_rate[-1]))
        self.planar, self.slant, self.time, self.flown = (float(planar[-1]), float(slant[-1]),
                                                          float(timed[-1]), float(flown[-1]))
        return dict(zip(self.columns, (rate, planar, slant, flown)))

    def report(self) -> dict[str, float]:
        """``realised_planar``, ``realised_slant``, ``realised_time`` and ``flown_length`` (m)."""
        return {"realised_planar": self.planar, "realised_slant": self.slant, "realised_time": self.time,
                "flown_length": self.flown}
