"""The meters of the inner loops' own performance, in every flight's report (no log columns)."""

from __future__ import annotations

import math

import numpy as np

from .samples import SampleBlock

__all__ = ["HoldsMeter", "SaturationMeter"]


class HoldsMeter:
    """Largest deviations from the commanded altitude and airspeed (report only, no log columns).

    Parameters
    ----------
    altitude : float
        Commanded altitude above sea level, m (NaN: a terrain-following vehicle).
    airspeed : float
        Commanded true airspeed, m/s.
    """

    columns: tuple[str, ...] = ()

    def __init__(self, altitude: float, airspeed: float) -> None:
        self._altitude, self._airspeed = altitude, airspeed
        self.max_altitude_error = 0.0
        self.max_airspeed_error = 0.0

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Update the largest deviations with the block's aircraft states; no columns."""
        s = block.state
        if s is None:
            raise ValueError("the holds meter needs the aircraft states of the samples")
        # a NaN deviation is passed over, as max() passed over it sample by sample
        altitude = np.abs(s.altitude - self._altitude)
        airspeed = np.abs(s.airspeed - self._airspeed)
        self.max_altitude_error = float(np.fmax.reduce(altitude, initial=self.max_altitude_error))
        self.max_airspeed_error = float(np.fmax.reduce(airspeed, initial=self.max_airspeed_error))
        return {}

    def report(self) -> dict[str, float]:
        """``max_altitude_error`` (m; NaN for a terrain-following vehicle, which holds no one altitude) and
        ``max_airspeed_error`` (m/s)."""
        altitude = math.nan if math.isnan(self._altitude) else self.max_altitude_error
        return {"max_altitude_error": altitude, "max_airspeed_error": self.max_airspeed_error}


class SaturationMeter:
    """Longest run of consecutive ticks whose turn-rate command is at the aircraft's limit.

    Parameters
    ----------
    tick : float
        Time between guidance ticks, s: a saturated command is held this long.
    """

    columns: tuple[str, ...] = ()

    def __init__(self, tick: float) -> None:
        self._tick = tick
        self._run = 0  # consecutive saturated ticks up to the last sample
        self.max_run = 0

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Count the block's saturated ticks into runs (a run may go on from the last block); no columns."""
        if block.saturated is None:
            raise ValueError("the saturation meter needs the turn-rate commands of the samples")
        saturated = np.asarray(block.saturated, dtype=bool)
        if len(saturated):
            count = np.cumsum(saturated)  # saturated ticks up to each tick
            ended = np.maximum.accumulate(~saturated)  # a tick at or before this one was not saturated
            since = np.maximum.accumulate(np.where(saturated, 0, count))  # the count at the last unsaturated tick
            run = np.where(ended, count - since, self._run + count)
            self.max_run = max(self.max_run, int(run.max()))
            self._run = int(run[-1])
        return {}

    def report(self) -> dict[str, float]:
        """``max_saturation_time``, s: the longest run times the tick."""
        return {"max_saturation_time": self.max_run * self._tick}
