"""The time-of-arrival meter: each scheduled vehicle's arrival against its schedule.

A meter a mission gives its vehicles (:attr:`rosefly.sim.missions.VehicleTask.meters`: the
rendezvous gives it to every vehicle, so that one flight logs one layout). It meters a vehicle
against the :class:`~rosefly.sim.missions.arrival_control.Schedule` of its task
(:attr:`rosefly.sim.meters.MeterContext.schedule`); a vehicle with no time to keep logs NaN.

* log column ``arrival_error``: at every tick the predicted arrival (the time now plus the distance
  to go along the plan over the ground speed along it) less the scheduled one, s;
* report fields ``scheduled_arrival`` (s), ``arrival_time`` (s: the time of the closest approach to
  the goal, interpolated on the chord between two ticks, like the flight's miss distance),
  ``arrival_error`` (``arrival_time - scheduled_arrival``, s) and ``speed_limited_time`` (s during
  which the airspeed the arrival control asked for lay outside the vehicle's ``[min_speed,
  max_speed]``: the speed range could not absorb the error then; with the control off, the time it
  would have asked for one).
"""

from __future__ import annotations

import math

import numpy as np

from rosefly.guidance.geometry import chord_approach

from ..meters.samples import MeterContext, Sample, SampleBlock
from .arrival_control import HOLD_TIME, ArrivalControl, along_track_speed

__all__ = ["ARRIVAL_COLUMNS", "ArrivalMeter"]

ARRIVAL_COLUMNS = ("arrival_error",)
"""The log column of a scheduled vehicle."""


class ArrivalMeter:
    """Arrival-time error of one scheduled vehicle (see the module docstring).

    Parameters
    ----------
    context : MeterContext
        Its ``schedule`` is the vehicle's (None or no time to keep: the meter logs NaN).
    """

    def __init__(self, context: MeterContext) -> None:
        schedule = context.schedule
        if schedule is not None and not schedule.scheduled:
            schedule = None
        self.columns = ARRIVAL_COLUMNS
        self._goal = context.goal
        self._tick = context.tick
        self.scheduled = math.nan if schedule is None else schedule.arrival_time
        # The same law as the vehicle's control (a copy: the meter only watches it).
        self._law = None if schedule is None else ArrivalControl(context.plan, schedule.arrival_time,
                                                                 schedule.min_speed, schedule.max_speed,
                                                                 context.airspeed)
        self._errors: list[float] = []
        self._last: tuple[float, float, float] | None = None
        self.closest = math.inf
        self.arrival_time = math.nan
        self.limited_time = 0.0

    def _add(self, sample: Sample) -> None:
        """Predict the arrival, track the closest approach to the goal, count speed-limited ticks."""
        t, e, n = sample.time, sample.east, sample.north
        error = math.nan
        if self._law is not None and sample.state is not None:
            s, te, tn = self._law.progress.locate(e, n)
            along = along_track_speed(sample.state, te, tn)
            error = t + (self._law.progress.length - s) / max(along, 1.0) - self.scheduled
            if self.scheduled - t > HOLD_TIME:
                wanted = self._law.required(t, e, n, sample.state)
                if not self._law.min_speed <= wanted <= self._law.max_speed:
                    self.limited_time += self._tick
        self._errors.append(error)
        self._closest_on_chord(t, e, n)
        self._last = (t, e, n)

    def _closest_on_chord(self, t: float, e: float, n: float) -> None:
        a_t, a_e, a_n = (t, e, n) if self._last is None else self._last
        r, f, _ = chord_approach((a_e, a_n), (e, n), self._goal)
        if r < self.closest:
            self.closest, self.arrival_time = r, a_t + f * (t - a_t)

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Step through a block's ticks (see :meth:`_add`); returns its columns."""
        for sample in block.samples():
            self._add(sample)
        return self._drain()

    def _drain(self) -> dict[str, np.ndarray]:
        """``arrival_error`` of the samples since the last drain (NaN for a vehicle without a schedule)."""
        out = {"arrival_error": np.array(self._errors, dtype=float)}
        self._errors = []
        return out

    def report(self) -> dict[str, float]:
        """``scheduled_arrival``, ``arrival_time``, ``arrival_error`` and ``speed_limited_time``, s."""
        return {"scheduled_arrival": self.scheduled, "arrival_time": self.arrival_time,
                "arrival_error": self.arrival_time - self.scheduled, "speed_limited_time": self.limited_time}
