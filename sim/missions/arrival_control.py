"""Time-of-arrival control: a vehicle adjusts its airspeed to reach its goal at the scheduled time.

A rendezvous (:mod:`rosefly.sim.missions.rendezvous`) gives each vehicle a path of length
``L_i = V_i T*`` and a schedule: arrive at ``T*``. In flight the vehicle falls behind or ahead of
it (wind, the turns the path follower flies wider or tighter, the airspeed hold's lag). At every
guidance tick :class:`ArrivalControl` compares the time to go along the plan with the time left to
``T*``:

* progress ``s`` along the plan: the nearest point of the planned polyline (a window ahead of the
  last one: the vehicle moves forward along its plan), the distance to go ``L - s``;
* the along-track ground speed needed, ``v_req = (L - s) / (T* - t)``;
* the airspeed command ``V_air + (v_req - v_along)``, with ``v_along`` the ground velocity along
  the plan's tangent: in a steady wind the ground speed along the track changes one for one with
  the airspeed, so the command closes the speed gap at once, and as the airspeed hold settles the
  arrival error is driven out (a proportional law on the schedule, no integrator to wind up);
* limited to the vehicle's ``[min_speed, max_speed]`` (checked inside its aircraft's measured
  envelope when the scenario is loaded). A command at a limit means the range cannot absorb the
  error: the arrival meter (:mod:`rosefly.sim.missions.arrival_meter`) counts that time and the report says
  so.

In the last :data:`HOLD_TIME` seconds the command is held: ``v_req`` divides by a vanishing time
left and would chase the sampling noise of the position.

The schedule travels with the plan in the vehicle's task (:class:`Schedule`,
:class:`rosefly.sim.missions.VehicleTask`), so that the flight loop needs no scenario and asks no
mission to build the control (:func:`arrival_control`). A log keeps it with the plan's diagnostics
(:meth:`Schedule.details`: ``scheduled_arrival`` s, ``min_speed`` and ``max_speed`` m/s,
``time_control`` 1 or 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rosefly import guidance

__all__ = ["HOLD_TIME", "Schedule", "PathProgress", "ArrivalControl", "along_track_speed", "arrival_control"]

HOLD_TIME = 5.0
"""s before the scheduled arrival from which the airspeed command is held."""

# Vertices of the plan searched ahead of (and behind) the last nearest one at each tick.
_AHEAD, _BEHIND = 400, 20


@dataclass(frozen=True)
class Schedule:
    """When a vehicle is to arrive at its goal, and the airspeeds its time-of-arrival control may command.

    Attributes
    ----------
    arrival_time : float
        Scheduled arrival, s from the start of the flight; NaN for a vehicle of a scheduled mission
        that has no time to keep (a scenario vehicle that does not take part in the rendezvous: its
        arrival is metered, not controlled).
    min_speed, max_speed : float
        Airspeed range of the control, m/s true (NaN without a time to keep).
    time_control : bool
        Whether the airspeed is controlled to the schedule (False: flown at the planned speed and
        metered against the schedule, the literature's open-loop rendezvous).
    """

    arrival_time: float
    min_speed: float = math.nan
    max_speed: float = math.nan
    time_control: bool = True

    @property
    def scheduled(self) -> bool:
        """Whether there is an arrival time to keep (a finite ``arrival_time``)."""
        return math.isfinite(self.arrival_time)

    def details(self) -> dict[str, float | bool]:
        """The schedule as a log stores it among the plan's diagnostics: ``scheduled_arrival`` alone
        (NaN) without a time to keep."""
        if not self.scheduled:
            return {"scheduled_arrival": self.arrival_time}
        return {"scheduled_arrival": self.arrival_time, "min_speed": self.min_speed, "max_speed": self.max_speed,
                "time_control": self.time_control}


class PathProgress:
    """Distance flown along a planned polyline, by projection onto it (monotone windowed search).

    Parameters
    ----------
    plan : guidance.Plan
    """

    def __init__(self, plan: guidance.Plan) -> None:
        self._path = np.asarray(plan.path, dtype=float)
        self._s = np.asarray(plan.arc_length, dtype=float)
        self._d = np.diff(self._path, axis=0)
        self._l2 = np.maximum(np.einsum("ij,ij->i", self._d, self._d), 1e-300)
        self.length = float(plan.length)
        self._segment = 0

    def locate(self, east: float, north: float) -> tuple[float, float, float]:
        """``(s, tangent east, tangent north)``: distance along the plan (m) of the nearest point and
        the unit tangent of its segment."""
        lo = max(self._segment - _BEHIND, 0)
        hi = min(self._segment + _AHEAD, self._d.shape[0])
        a, d = self._path[lo:hi], self._d[lo:hi]
        rel = np.array([east, north]) - a
        t = np.clip(np.einsum("ij,ij->i", rel, d) / self._l2[lo:hi], 0.0, 1.0)
        gap = rel - t[:, None] * d
        k = int(np.argmin(np.einsum("ij,ij->i", gap, gap)))
        self._segment = lo + k
        seg = self._segment
        s = self._s[seg] + t[k] * (self._s[seg + 1] - self._s[seg])
        norm = math.sqrt(self._l2[seg])
        return float(min(s, self.length)), float(self._d[seg, 0] / norm), float(self._d[seg, 1] / norm)


def along_track_speed(state, tangent_east: float, tangent_north: float) -> float:
    """Ground velocity along the plan's tangent, m/s (``state`` an AircraftState: course rad true)."""
    return state.ground_speed * (math.sin(state.course) * tangent_east + math.cos(state.course) * tangent_north)


class ArrivalControl:
    """The airspeed command that brings a vehicle to its goal at ``arrival_time``.

    Parameters
    ----------
    plan : guidance.Plan
        The vehicle's plan (its length is the distance to fly).
    arrival_time : float
        Scheduled arrival, s from the start of the flight.
    min_speed, max_speed : float
        Airspeed range of the command, m/s true.
    nominal : float
        The airspeed it was planned at, m/s (the first command).

    Attributes
    ----------
    command : float
        The last airspeed command, m/s.
    saturated : bool
        Whether the last command was at a limit of the range.
    """

    def __init__(self, plan: guidance.Plan, arrival_time: float, min_speed: float, max_speed: float,
                 nominal: float) -> None:
        if not (0.0 < min_speed <= max_speed):
            raise ValueError(f"the airspeed range must satisfy 0 < min_speed <= max_speed, got [{min_speed}, {max_speed}]")
        self.progress = PathProgress(plan)
        self.arrival_time, self.min_speed, self.max_speed = arrival_time, min_speed, max_speed
        self.command = min(max(nominal, min_speed), max_speed)
        self.saturated = False

    def required(self, time: float, east: float, north: float, state) -> float:
        """The unlimited airspeed command at ``time`` (s) and position (m) for ``state``, m/s."""
        s, te, tn = self.progress.locate(east, north)
        left = self.arrival_time - time
        v_req = (self.progress.length - s) / left
        return state.airspeed + (v_req - along_track_speed(state, te, tn))

    def __call__(self, sample) -> float:
        """The airspeed command for one guidance tick's :class:`rosefly.sim.meters.Sample`, m/s."""
        if self.arrival_time - sample.time <= HOLD_TIME:
            return self.command
        wanted = self.required(sample.time, sample.east, sample.north, sample.state)
        self.command = min(max(wanted, self.min_speed), self.max_speed)
        self.saturated = self.command != wanted
        return self.command


def arrival_control(plan: guidance.Plan, schedule: Schedule | None, nominal: float) -> ArrivalControl | None:
    """The time-of-arrival control of a plan flown to ``schedule`` with its control on; None otherwise
    (no schedule, no time to keep, or the control off)."""
    if schedule is None or not schedule.scheduled or not schedule.time_control:
        return None
    return ArrivalControl(plan, schedule.arrival_time, schedule.min_speed, schedule.max_speed, nominal)
