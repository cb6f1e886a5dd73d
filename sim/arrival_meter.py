"""The time-of-arrival meter: each rendezvous vehicle's arrival against its schedule.

A plug-in of the flight loop, registered with :func:`rosefly.sim.meters.register_meter` by
:func:`ensure_registered` when a process first plans a rendezvous
(:func:`rosefly.sim.rendezvous_mission.rendezvous_plans`, before the flight builds its meters; batch
workers included). It meters the vehicles whose plan carries a schedule
(:func:`rosefly.sim.arrival_control.schedule_of`); later flights without one get a meter with no
column and no field, so their logs and reports are unchanged.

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

from .arrival_control import HOLD_TIME, ArrivalControl, along_track_speed, schedule_of
from .meters import MeterContext, NullMeter, Sample, SampleBlock, meter_factories, register_meter

__all__ = ["ARRIVAL_COLUMNS", "ArrivalMeter", "arrival_meter", "ensure_registered"]

ARRIVAL_COLUMNS = ("arrival_error",)
"""The log column of a scheduled vehicle."""


class ArrivalMeter:
    """Arrival-time error of one scheduled vehicle (see the module docstring).

    Parameters
    ----------
    context : MeterContext
        Its plan carries the schedule.
    """

    def __init__(self, context: MeterContext) -> None:
        schedule = schedule_of(context.plan)
        self.columns = ARRIVAL_COLUMNS
        self._goal = context.goal
        self._tick = context.tick
        self.scheduled = math.nan if schedule is None else schedule[0]
        # The same law as the vehicle's control (a copy: the meter only watches it).
        self._law = None if schedule is None else ArrivalControl(context.plan, schedule[0], schedule[1], schedule[2],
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


def arrival_meter(context: MeterContext) -> ArrivalMeter | NullMeter:
    """The meter factory: an :class:`ArrivalMeter` for a plan with a ``scheduled_arrival`` detail
    (NaN included: a rendezvous scenario's vehicle that does not take part), none otherwise."""
    if "scheduled_arrival" not in context.plan.details:
        return NullMeter()
    return ArrivalMeter(context)


def ensure_registered() -> None:
    """Register :func:`arrival_meter` with the flight loop's meters, once per process."""
    if arrival_meter not in meter_factories():
        register_meter(arrival_meter)
