"""Classification missions in a scenario: the plans of a ``[classification]`` table and the look meter.

Planning (:func:`classification_plan`): each vehicle's planning turn radius is its aircraft's
minimum turn radius at its airspeed and bank limit (:func:`rosefly.aircraft.turn_limits`) times the
scenario's ``turn_radius_margin``; the wind is the scenario's. One vehicle flies ``looks`` looks
(:func:`rosefly.guidance.classification.plan_single_vehicle`), several vehicles one look each
(:func:`rosefly.guidance.classification.plan_cooperative`); then each flies to its goal. The start
course is the vehicle's heading made good over ground, or, for ``heading = "plan"``, the bearing to the
target.

Flying: the law named ``"feedback"`` of a mission plan is the path follower with an approach distance
of :data:`APPROACH_FRACTION` times the minimum turn radius (registered with
:func:`rosefly.guidance.register_law` for mission plans only).

The look meter (:class:`LookMeter`, registered with :func:`rosefly.sim.meters.register_meter` by
:func:`register_look_meter` when a mission is planned) takes a snapshot when the vehicle's range to the
target falls through ``look_range`` while it heads at the target (within 45 deg), up to the planned
number of looks. Each look is interpolated between guidance ticks: time, range, aspect relative to the
target's axis, whether the target lies in the footprint (``look_range`` ahead along the aircraft's
heading, radius ``footprint_radius``), its probability and the mission's so far. It logs
``target_range`` and ``mission_probability`` at every tick and reports, per look ``k``,
``look{k}_time``, ``look{k}_range``, ``look{k}_aspect`` (deg), ``look{k}_aspect_error`` (deg, flown
minus planned), ``look{k}_in_footprint`` (1 or 0), ``look{k}_probability``, and
``mission_probability``, ``last_look_time``, ``planned_last_look_time``, ``last_look_time_error``
(flown over planned, minus 1). A flight of a scenario without a mission gets no columns or fields.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from rosefly import aircraft
from rosefly.guidance.missions import classification as cl
from rosefly.guidance.geometry import Point, Pose, Wind
from rosefly.guidance import laws
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.plan import Plan

from .meters import MeterContext, NullMeter, Sample, SampleBlock, meter_factories, register_meter
from .scenario import ClassificationSpec, Scenario, ScenarioError, VehicleSpec

__all__ = ["classification_plan", "plan_missions", "planning_turn_radius", "LookMeter", "look_meter",
           "register_look_meter", "LOOK_HEADING_TOLERANCE", "APPROACH_FRACTION"]

LOOK_HEADING_TOLERANCE = math.radians(45.0)
"""A fall of the range through look_range is a look only when the course is this close to the line of sight."""


def planning_turn_radius(v: VehicleSpec, margin: float) -> float:
    """The turn radius a vehicle's mission is planned with: its minimum at speed and bank limit times ``margin``, m."""
    return aircraft.turn_limits(v.speed, v.max_bank).min_turn_radius * margin


def _start_course(v: VehicleSpec, spec: ClassificationSpec, wind: tuple[float, float]) -> float:
    if v.heading is None:
        return math.atan2(spec.target[0] - v.start[0], spec.target[1] - v.start[1])
    ve, vn = v.speed * math.sin(v.heading) + wind[0], v.speed * math.cos(v.heading) + wind[1]
    return math.atan2(ve, vn)


@functools.lru_cache(maxsize=32)
def _missions(spec: ClassificationSpec, vehicles: tuple[VehicleSpec, ...],
              wind: tuple[float, float]) -> tuple[cl.VehicleMission, ...]:
    target = cl.Target(spec.target[0], spec.target[1], spec.a, spec.b, spec.heading)
    sensor = cl.Sensor(spec.look_range, spec.footprint_radius, spec.run_in)
    radii = [planning_turn_radius(v, spec.turn_radius_margin) for v in vehicles]
    courses = [_start_course(v, spec, wind) for v in vehicles]
    if len(vehicles) == 1:
        v = vehicles[0]
        return (cl.plan_single_vehicle(Pose(*v.start, courses[0]), Point(*v.goal), target, sensor, radii[0],
                                       v.speed, looks=spec.looks, wind=Wind(*wind), model=spec.model),)
    missions, _ = cl.plan_cooperative([Pose(*v.start, c) for v, c in zip(vehicles, courses)],
                                      [Point(*v.goal) for v in vehicles], target, sensor, radii,
                                      [v.speed for v in vehicles], wind=Wind(*wind), model=spec.model)
    return tuple(missions)


def plan_missions(scenario: Scenario) -> tuple[cl.VehicleMission, ...]:
    """Every vehicle's mission, in scenario order (planned once per scenario, jointly).

    Raises
    ------
    ScenarioError
        The scenario has no ``[classification]`` table, or the mission cannot be planned (a wind too
        strong for a leg), naming the file and the table.
    """
    spec = scenario.classification
    if spec is None:
        raise ScenarioError(scenario.source, "classification", "the scenario has no [classification] table")
    try:
        return _missions(spec, tuple(scenario.vehicles), (scenario.wind.east, scenario.wind.north))
    except ValueError as exc:
        raise ScenarioError(scenario.source, "classification", f"cannot plan the mission: {exc}") from exc


def classification_plan(scenario: Scenario, index: int) -> Plan:
    """The ``"min-time"`` Plan of vehicle ``index`` (its :class:`VehicleMission` as ``plan.solution``).

    Also registers the look meter (:func:`register_look_meter`), so that the flight meters the looks.
    """
    register_look_meter()
    return plan_missions(scenario)[index].plan(tuple(scenario.threats))


class LookMeter:
    """Records the looks of one vehicle at its target (see the module docstring for columns and fields).

    Parameters
    ----------
    mission : VehicleMission
        The vehicle's planned mission (target, sensor, planned looks).
    """

    columns: tuple[str, ...] = ("target_range", "mission_probability")

    def __init__(self, mission: cl.VehicleMission) -> None:
        self._mission = mission
        self._t = mission.target
        self._d = mission.sensor.look_range
        self._r = mission.sensor.footprint_radius
        self._planned = mission.looks
        self._prev: tuple[float, float, float, float, float, float] | None = None
        self.looks: list[dict[str, float]] = []
        self._fail = 1.0
        self._range: list[float] = []
        self._prob: list[float] = []

    def _add(self, sample: Sample) -> None:
        """Take a tick: a look when the range falls through look_range heading at the target."""
        st = sample.state
        heading = st.heading if st is not None else math.nan
        course = st.course if st is not None else math.nan
        rng = math.hypot(self._t.east - sample.east, self._t.north - sample.north)
        now = (sample.time, sample.east, sample.north, rng, heading, course)
        prev = self._prev
        if prev is not None and len(self.looks) < len(self._planned) and prev[3] > self._d >= rng:
            self._record(prev, now)
        self._prev = now
        self._range.append(rng)
        self._prob.append(1.0 - self._fail)

    def _record(self, a: tuple[float, ...], b: tuple[float, ...]) -> None:
        f = (a[3] - self._d) / (a[3] - b[3])
        t, e, n = (a[i] + f * (b[i] - a[i]) for i in range(3))
        heading = a[4] + f * wrap_angle(b[4] - a[4])
        course = a[5] + f * wrap_angle(b[5] - a[5])
        los = math.atan2(self._t.east - e, self._t.north - n)
        if not abs(wrap_angle(los - course)) < LOOK_HEADING_TOLERANCE:
            return
        k = len(self.looks)
        aspect = float(self._t.aspect(los))
        p = float(self._t.probability(los))
        ce, cn = e + self._d * math.sin(heading), n + self._d * math.cos(heading)
        inside = math.hypot(self._t.east - ce, self._t.north - cn) <= self._r
        self._fail *= 1.0 - p
        self.looks.append({"time": t, "range": math.hypot(self._t.east - e, self._t.north - n),
                           "aspect": math.degrees(aspect),
                           "aspect_error": math.degrees(wrap_angle(aspect - self._planned[k].aspect)),
                           "in_footprint": 1.0 if inside else 0.0, "probability": p})

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """Step through a block's ticks (see :meth:`_add`); returns its columns."""
        for sample in block.samples():
            self._add(sample)
        return self._drain()

    def _drain(self) -> dict[str, np.ndarray]:
        """``target_range`` (m) and ``mission_probability`` since the last drain."""
        out = {"target_range": np.array(self._range), "mission_probability": np.array(self._prob)}
        self._range, self._prob = [], []
        return out

    def report(self) -> dict[str, float]:
        """Each planned look's fields (NaN for a look not taken) and the mission's."""
        out: dict[str, float] = {}
        for k in range(len(self._planned)):
            got = self.looks[k] if k < len(self.looks) else {}
            for key in ("time", "range", "aspect", "aspect_error", "in_footprint", "probability"):
                out[f"look{k + 1}_{key}"] = got.get(key, math.nan)
        planned_last = self._planned[-1].time
        last = self.looks[-1]["time"] if len(self.looks) == len(self._planned) else math.nan
        out.update(mission_probability=1.0 - self._fail, last_look_time=last, planned_last_look_time=planned_last,
                   last_look_time_error=last / planned_last - 1.0)
        return out


def look_meter(context: MeterContext) -> LookMeter | NullMeter:
    """The meter factory: a :class:`LookMeter` for a mission's plan, else a meter that records nothing."""
    mission = getattr(context.plan, "solution", None)
    return LookMeter(mission) if isinstance(mission, cl.VehicleMission) else NullMeter()


def register_look_meter() -> None:
    """Register :func:`look_meter` with the flight loop, and the mission's law, once (later calls do nothing)."""
    if look_meter not in meter_factories():
        register_meter(look_meter)
    if not any(e.flies is _is_mission for e in laws._registered):
        laws.register_law("feedback", _is_mission, _mission_law)


APPROACH_FRACTION = 0.5
"""Approach distance of the mission's path follower over the aircraft's minimum turn radius.

The built-in follower's ``2 R`` leaves cross-track errors of 30-50 m after each roll reversal that
decay over ~15 s, i.e. 5-13 deg of aspect at a look 300 m out (measured on the shipped two-look
mission); ``0.5 R`` settles within the run-in (1 deg), ``0.3 R`` saturates the bank and oscillates."""


def _is_mission(plan: Plan) -> bool:
    return isinstance(plan.solution, cl.VehicleMission)


def _mission_law(plan: Plan, turn_radius: float) -> laws.PathFollowerLaw:
    """The path follower with a tighter approach distance, for mission plans (the law named "feedback")."""
    return laws.PathFollowerLaw(plan, approach_distance=max(APPROACH_FRACTION * turn_radius, laws.MIN_APPROACH_DISTANCE))

