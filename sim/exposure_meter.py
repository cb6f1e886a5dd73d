"""In-flight exposure: what a vehicle actually receives along the track it flies.

Three integrals of the threats' rates are kept per vehicle:

* planar: ``sum P / r**n ds`` with ``r`` the ground range, over the ground track — the quantity
  the planners minimise. Each chord between two samples is integrated exactly (the same
  straight-segment integrals as :func:`guidance.path_exposure`), so the result equals the
  exposure of the logged track.
* slant: the same rate with the 3D range to the threat (its ``up`` included) over the 3D
  path, trapezoidal between samples.
* time: the planar rate integrated over time (``P / r**n dt``, m**-4 s for a radar of power 1),
  what a sensor integrating energy sees when the ground speed is not constant (wind).

Samples are buffered and integrated in vectorised blocks (:meth:`ExposureMeter.drain`): the
per-sample cost stays far below the flight dynamics' own. The meter is one of the flight loop's
plug-ins (:mod:`sim.meters`): it logs the rate, the cumulative planar and slant exposure and the
arc length flown at every sample, and reports the three totals and the length flown.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from rosefly.guidance import Threat, segment_exposure

from .logs.schema import EXPOSURE_FIELDS

if TYPE_CHECKING:
    from .meters import Sample

__all__ = ["ExposureMeter"]


class ExposureMeter:
    """Integrates the exposure of one vehicle's samples (time s, east/north/up m).

    Parameters
    ----------
    threats : sequence of Threat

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

    def __init__(self, threats: tuple[Threat, ...]) -> None:
        if not threats:
            raise ValueError("an exposure meter needs at least one threat")
        self._threats = tuple(threats)
        self._pending: list[tuple[float, float, float, float]] = []
        self._last: tuple[float, float, float, float] | None = None
        self._last_rates = (0.0, 0.0)  # planar, slant rate at the last sample
        self.planar = 0.0
        self.slant = 0.0
        self.time = 0.0
        self.flown = 0.0

    def add(self, sample: Sample) -> None:
        """Record one sample: its time (s) and position (m)."""
        self._pending.append((sample.time, sample.east, sample.north, sample.up))

    def _rates(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        planar = np.zeros(len(p))
        slant = np.zeros(len(p))
        for t in self._threats:
            planar += t.rate(p[:, 1:3])
            r2 = (p[:, 1] - t.east) ** 2 + (p[:, 2] - t.north) ** 2 + (p[:, 3] - t.up) ** 2  # 3D range
            slant += t.power / r2 ** (t.exponent // 2)
        return planar, slant

    def drain(self) -> dict[str, np.ndarray]:
        """Integrate the pending samples; returns their :attr:`columns` (empty arrays when none)."""
        new = np.array(self._pending, dtype=float).reshape(-1, 4)
        self._pending.clear()
        rate, slant_rate = self._rates(new)
        if len(new) == 0:
            return dict.fromkeys(self.columns, np.zeros(0))
        if self._last is None:  # the first sample is its own predecessor: a zero-length chord
            self._last, self._last_rates = tuple(new[0]), (float(rate[0]), float(slant_rate[0]))
        points = np.vstack([np.array(self._last)[None, :], new])
        all_rate = np.concatenate([[self._last_rates[0]], rate])
        all_slant = np.concatenate([[self._last_rates[1]], slant_rate])
        d = np.diff(points, axis=0)
        ground = np.hypot(d[:, 1], d[:, 2])
        seg_planar = sum(segment_exposure(points[:-1, 1:3], points[1:, 1:3], t) for t in self._threats)
        seg_slant = 0.5 * (all_slant[:-1] + all_slant[1:]) * np.sqrt(ground**2 + d[:, 3] ** 2)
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
