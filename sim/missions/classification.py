"""The classification mission: the ``[classification]`` table, its plans, its law and the look meter.

Planning (:func:`classification_tasks`): each vehicle's planning turn radius is its aircraft's
minimum turn radius at its airspeed and bank limit (:func:`rosefly.aircraft.turn_limits`) times the
scenario's ``turn_radius_margin``; the wind is the scenario's. One vehicle flies ``looks`` looks
(:func:`rosefly.guidance.classification.plan_single_vehicle`), several vehicles one look each
(:func:`rosefly.guidance.classification.plan_cooperative`); then each flies to its goal. The start
course is the vehicle's heading made good over ground, or, for ``heading = "plan"``, the bearing to the
target.

Flying: the law named ``"feedback"`` of a mission's task (:attr:`rosefly.sim.missions.VehicleTask.laws`)
is the path follower with an approach distance of :data:`APPROACH_FRACTION` times the minimum turn
radius.

The look meter (:class:`LookMeter`, the meter of every vehicle's task) takes a snapshot when the vehicle's range to the
target falls through ``look_range`` while it heads at the target (within 45 deg), up to the planned
number of looks. Each look is interpolated between guidance ticks: time, range, aspect relative to the
target's axis, whether the target lies in the footprint (``look_range`` ahead along the aircraft's
heading, radius ``footprint_radius``), its probability and the mission's so far. It logs
``target_range`` and ``mission_probability`` at every tick and reports, per look ``k``,
``look{k}_time``, ``look{k}_range``, ``look{k}_aspect`` (deg), ``look{k}_aspect_error`` (deg, flown
minus planned), ``look{k}_in_footprint`` (1 or 0), ``look{k}_probability``, and
``mission_probability``, ``last_look_time``, ``planned_last_look_time``, ``last_look_time_error``
(flown over planned, minus 1).
"""
# No `from __future__ import annotations`: the file format's annotations are evaluated when its classes are
# made (as in sim/scenario/file_format.py), so that a field's metadata can use the names of this module.

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np

from rosefly import aircraft
from rosefly.guidance.missions import classification as cl
from rosefly.guidance import laws
from rosefly.guidance.numerics.blas_threads import single_blas_thread
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.geometry import Point, Pose
from rosefly.guidance.plan import Plan

from ..file_schema import FileStruct, number, part, text
from ..meters.samples import MeterContext, Sample, SampleBlock
from ..scenario.limits import COORDINATE, DIRECTION
from ..scenario.model import Scenario, ScenarioError, VehicleSpec
from .task import VehicleTask

__all__ = ["TargetTable", "ClassificationTable", "ClassificationSpec", "classification_spec", "plan_missions",
           "classification_tasks", "planning_turn_radius", "LookMeter", "look_meter", "mission_law",
           "LOOK_HEADING_TOLERANCE", "APPROACH_FRACTION"]



class TargetTable(FileStruct, kw_only=True):
    """The rectangular target of a classification mission."""

    east: Annotated[float, number("m", "East coordinate of the target", **COORDINATE)]
    north: Annotated[float, number("m", "North coordinate of the target", **COORDINATE)]
    a: Annotated[float, number("m", "Side seen face-on when looking along the target's axis", gt=0.0, le=10000.0)]
    b: Annotated[float, number("m", "Side seen broadside (along the axis)", gt=0.0, le=10000.0)]
    heading: Annotated[float, number("deg", "Direction of the target's axis, clockwise from north",
                                     **DIRECTION)] = 0.0


class ClassificationTable(FileStruct, kw_only=True):
    """A classification mission: every vehicle looks at the target in least time, then flies to its goal."""

    target: Annotated[TargetTable, part("the target table", "The target { east, north, a, b, heading }")]
    look_range: Annotated[float, number("m", "Distance from the vehicle to the centre of its sensor footprint",
                                        gt=0.0, le=100000.0)]
    footprint_radius: Annotated[float, number("m", "Radius of the circular sensor footprint", gt=0.0,
                                              le=100000.0)]
    run_in: Annotated[float, number("m", "Straight flown on the approach line before the look circle (the "
                                    "entry is planned at look_range + footprint_radius + run_in), so that the "
                                    "path follower has settled before the look", ge=0.0, le=100000.0)] = 0.0
    looks: Annotated[int, part("a whole number in [1, 6]", "Looks of a vehicle flying alone, each Delta* in aspect "
                               "from the last; several vehicles look once each", ge=1, le=6)] = 2
    model: Annotated[str, text("the two-look model", "The model of Sec. 7.3 that sets Delta*: 'transcript' "
                               "(Eq. 7.8) or 'piecewise' (Eq. 7.1 in every quadrant)",
                               choices=lambda: ("transcript", "piecewise"))] = "transcript"
    turn_radius_margin: Annotated[float, number("(factor)", "Planning turn radius over the aircraft's minimum "
                                                "turn radius at its speed and bank limit (bank left for the wind "
                                                "and the path follower)", ge=1.0, le=5.0)] = 1.25


@dataclass(frozen=True)
class ClassificationSpec:
    """A classification mission (Hebert ch. VII): every vehicle looks at the target, then flies to its goal.

    Attributes
    ----------
    target : tuple of float
        East/north of the target, m.
    a, b : float
        Target sides, m: ``a`` seen face-on looking along its axis, ``b`` broadside.
    heading : float
        Direction of the target's axis, rad clockwise from north.
    look_range : float
        Distance from the vehicle to the centre of its sensor footprint, m.
    footprint_radius : float
        Radius of the footprint, m.
    run_in : float
        Straight flown before the look circle, m.
    looks : int
        Looks of a vehicle flying alone (several vehicles look once each).
    model : str
        The two-look model that sets the change of aspect: ``"transcript"`` or ``"piecewise"``.
    turn_radius_margin : float
        Planning turn radius over the aircraft's minimum turn radius at its speed and bank limit.
    """

    name = "classification"
    plans_own_paths = True  # the looks, then the goal: not the start-goal problem

    target: tuple[float, float]
    a: float
    b: float
    heading: float
    look_range: float
    footprint_radius: float
    run_in: float = 0.0
    looks: int = 2
    model: str = "transcript"
    turn_radius_margin: float = 1.25

    def plan(self, scenario: Scenario) -> tuple[VehicleTask, ...]:
        """Every vehicle's task (:func:`classification_tasks`)."""
        return classification_tasks(scenario)


def classification_spec(table: ClassificationTable, scenario: Scenario) -> ClassificationSpec:
    """The mission of a decoded ``[classification]`` table of ``scenario`` (loaded without a mission);
    every start must lie outside the look circle (else a ScenarioError naming the vehicle's start)."""
    source, vehicles = scenario.source, scenario.vehicles
    t = table.target
    spec = ClassificationSpec(target=(t.east, t.north), a=t.a, b=t.b, heading=wrap_angle(math.radians(t.heading)),
                              look_range=table.look_range, footprint_radius=table.footprint_radius, run_in=table.run_in,
                              looks=table.looks, model=table.model, turn_radius_margin=table.turn_radius_margin)
    circle = spec.look_range + spec.footprint_radius + spec.run_in
    for i, v in enumerate(vehicles):
        distance = math.dist(v.start, spec.target)
        if distance <= circle:
            raise ScenarioError(source, f"vehicles[{i}].start", f"is {distance:g} m from classification.target, "
                                f"inside the look circle of look_range + footprint_radius + run_in = {circle:g} m; allowed: "
                                "a start farther out (the target is approached from outside the circle)")
    return spec


# --- entry points ---------------------------------------------------------------------------------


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


def plan_missions(scenario: Scenario) -> tuple[cl.VehicleMission, ...]:
    """Every vehicle's mission, in scenario order, planned jointly.

    Raises
    ------
    ScenarioError
        The scenario has no classification mission, or the mission cannot be planned (a wind too
        strong for a leg), naming the file and the table.
    """
    spec = scenario.mission
    if not isinstance(spec, ClassificationSpec):
        raise ScenarioError(scenario.source, "classification", "the scenario has no [classification] table")
    air = scenario.wind.velocity
    wind = (air.east, air.north)
    vehicles = scenario.vehicles
    target = cl.Target(spec.target[0], spec.target[1], spec.a, spec.b, spec.heading)
    sensor = cl.Sensor(spec.look_range, spec.footprint_radius, spec.run_in)
    radii = [planning_turn_radius(v, spec.turn_radius_margin) for v in vehicles]
    courses = [_start_course(v, spec, wind) for v in vehicles]
    try:
        if len(vehicles) == 1:
            v = vehicles[0]
            return (cl.plan_single_vehicle(Pose(*v.start, courses[0]), Point(*v.goal), target, sensor, radii[0],
                                           v.speed, looks=spec.looks, wind=air, model=spec.model),)
        missions, _ = cl.plan_cooperative([Pose(*v.start, c) for v, c in zip(vehicles, courses)],
                                          [Point(*v.goal) for v in vehicles], target, sensor, radii,
                                          [v.speed for v in vehicles], wind=air, model=spec.model)
    except ValueError as exc:
        raise ScenarioError(scenario.source, "classification", f"cannot plan the mission: {exc}") from exc
    return tuple(missions)


def classification_tasks(scenario: Scenario) -> tuple[VehicleTask, ...]:
    """Every vehicle's task: its ``"min-time"`` Plan (its :class:`VehicleMission` as ``plan.solution``),
    the mission's law for ``"feedback"`` and the look meter."""
    threats = tuple(scenario.threats)
    with single_blas_thread():  # the same plans on every machine (guidance.blas_threads)
        plans = [m.plan(threats) for m in plan_missions(scenario)]
    return tuple(VehicleTask(p, laws={"feedback": mission_law}, meters=(look_meter,)) for p in plans)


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


def look_meter(context: MeterContext) -> LookMeter:
    """The meter factory: a :class:`LookMeter` of the mission that is ``context.plan.solution``."""
    mission = context.plan.solution
    if not isinstance(mission, cl.VehicleMission):
        raise TypeError(f"the look meter meters a classification mission's plan, not a {context.plan.method!r} plan")
    return LookMeter(mission)


APPROACH_FRACTION = 0.5
"""Approach distance of the mission's path follower over the aircraft's minimum turn radius.

The built-in follower's ``2 R`` leaves cross-track errors of 30-50 m after each roll reversal that
decay over ~15 s, i.e. 5-13 deg of aspect at a look 300 m out (measured on the shipped two-look
mission); ``0.5 R`` settles within the run-in (1 deg), ``0.3 R`` saturates the bank and oscillates."""


def mission_law(plan: Plan, turn_radius: float) -> laws.PathFollowerLaw:
    """The path follower with a tighter approach distance: the law named ``"feedback"`` of a mission task."""
    return laws.PathFollowerLaw(plan, approach_distance=max(APPROACH_FRACTION * turn_radius, laws.MIN_APPROACH_DISTANCE))

