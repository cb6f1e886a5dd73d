"""The rendezvous mission: the ``[rendezvous]`` table, its checks, and each vehicle's length and schedule.

A scenario with a ``[rendezvous]`` table is an isochronous rendezvous (Hebert Sec. 6.2): the
vehicles it lists arrive at their goals at one time ``T*`` chosen by
:func:`rosefly.guidance.rendezvous.rendezvous`, each planned at its own ``speed`` (``L_i = V_i T*``) and
flown with time-of-arrival control (:mod:`rosefly.sim.missions.arrival_control`) within its
``[min_speed, max_speed]``, metered by the arrival meter (:mod:`rosefly.sim.missions.arrival_meter`).

The table is declared here (the scenario file format holds it under ``ScenarioFile.rendezvous``)
with its checks, run when the file is loaded (:func:`rendezvous_spec`): every name a vehicle of the
file, listed once; the speed range around the vehicle's speed and inside its aircraft's measured
envelope; no exact ``plan.length``; intervals of arrival times that overlap (Proposition 6.2.1).

Planning (:meth:`RendezvousSpec.plan`): :func:`plan_rendezvous` solves the rendezvous (every
participant's start, goal, budget and keep-in against all the threats, at its ``speed``); every
vehicle gets its task, the participants' with their :class:`Schedule`. ``scheme="baseline"`` plans
the literature's coordination instead (every vehicle at its own optimum, the early ones stretched to
the latest arrival), for the report's comparison; :func:`with_scheme` makes the scenario that flies
it (and :func:`with_time_control` one that flies with the control on or off).
"""

# No `from __future__ import annotations`: the file format's annotations are evaluated when its classes are
# made (as in sim/scenario/file_format.py), so that a field's metadata can use the names of this module.

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

from rosefly import guidance
from rosefly.aircraft.envelope import measured_speed_ranges
from rosefly.guidance.missions.rendezvous import (OBJECTIVES, RendezvousError, RendezvousPlan, VehicleCurve,
                                                 common_interval, rendezvous)
from rosefly.guidance.numerics.blas_threads import single_blas_thread

from ..file_schema import FileStruct, number, part, text
from ..scenario.limits import MAX_SPEED, NAME_PATTERN
from ..scenario.model import RunOptions, Scenario, ScenarioError, VehicleSpec
from .arrival_control import Schedule
from .arrival_meter import ArrivalMeter
from .task import VehicleTask
from .transit import plan_vehicle

__all__ = ["RendezvousVehicleTable", "RendezvousTable", "RendezvousVehicle", "RendezvousSpec", "rendezvous_spec",
           "check_rendezvous", "vehicle_problem", "SCHEMES", "plan_rendezvous", "rendezvous_tasks", "with_scheme",
           "with_time_control"]

SCHEMES = ("composite", "baseline")
"""What a rendezvous scenario flies: the composite optimum ``T*`` or the literature's baseline."""



class RendezvousVehicleTable(FileStruct, kw_only=True):
    """A vehicle that takes part in the rendezvous, and the airspeeds its arrival control may command."""

    name: Annotated[str, text("the name of a [[vehicles]] table", "The vehicle (its [[vehicles]] name)",
                              pattern=NAME_PATTERN)]
    min_speed: Annotated[float, number("m/s true airspeed", "Least airspeed the time-of-arrival control may command; "
                                       "at most the vehicle's speed, within its aircraft's measured envelope",
                                       gt=0.0, le=MAX_SPEED)]
    max_speed: Annotated[float, number("m/s true airspeed", "Greatest airspeed the time-of-arrival control may "
                                       "command; at least the vehicle's speed, within its aircraft's measured "
                                       "envelope", gt=0.0, le=MAX_SPEED)]


class RendezvousTable(FileStruct, kw_only=True):
    """An isochronous rendezvous: the vehicles listed arrive at their goals at one time."""

    vehicles: Annotated[list[RendezvousVehicleTable], part("a rendezvous vehicle { name, min_speed, max_speed }",
                                                           "The vehicles that take part, one [[rendezvous.vehicles]] "
                                                           "table each", min_length=2)]
    objective: Annotated[str, text("the rendezvous objective", "'sum': least total exposure; 'max': least exposure "
                                   "of the worst-exposed vehicle", choices=lambda: OBJECTIVES)] = "sum"
    time_control: Annotated[bool, part("true or false", "Time-of-arrival control: each vehicle adjusts its airspeed "
                                       "to arrive at the common time (false: hold speed)")] = True


@dataclass(frozen=True)
class RendezvousVehicle:
    """One vehicle of a rendezvous.

    Attributes
    ----------
    name : str
    index : int
        Its position in the scenario's vehicles.
    min_speed, max_speed : float
        The airspeeds its time-of-arrival control may command, m/s true.
    """

    name: str
    index: int
    min_speed: float
    max_speed: float


@dataclass(frozen=True)
class RendezvousSpec:
    """A scenario's rendezvous, validated.

    Attributes
    ----------
    vehicles : tuple of RendezvousVehicle
        In the order of the ``[[rendezvous.vehicles]]`` tables.
    objective : str
        ``"sum"`` or ``"max"``.
    time_control : bool
        Whether the vehicles adjust their airspeed to arrive on time.
    scheme : str
        What is flown: ``"composite"`` (the optimum ``T*``, what a file declares) or ``"baseline"``
        (the literature's coordination, for comparison; :func:`with_scheme`).
    """

    vehicles: tuple[RendezvousVehicle, ...]
    objective: str = "sum"
    time_control: bool = True
    scheme: str = "composite"

    def member(self, index: int) -> "RendezvousVehicle | None":
        """The rendezvous entry of scenario vehicle ``index``; None when it does not take part."""
        return next((v for v in self.vehicles if v.index == index), None)

    name = "rendezvous"
    plans_own_paths = False  # the start-goal problems, stretched: their flight time is bounded as usual

    def plan(self, scenario: Scenario) -> tuple[VehicleTask, ...]:
        """Every vehicle's task (:func:`rendezvous_tasks` of :func:`plan_rendezvous`)."""
        return rendezvous_tasks(scenario, plan_rendezvous(scenario))


def vehicle_problem(v: VehicleSpec, threats: Sequence[guidance.Threat]) -> guidance.PlanningProblem:
    """A rendezvous vehicle's planning problem: its budget and keep-in, its length left to the rendezvous."""
    return guidance.PlanningProblem(v.start, v.goal, tuple(threats), max_length=v.plan.max_length,
                                    max_range=v.plan.max_range)


def rendezvous_spec(table: RendezvousTable, scenario: Scenario) -> "RendezvousSpec":
    """The validated rendezvous of a decoded ``[rendezvous]`` table of ``scenario`` (loaded without a
    mission): its names and speeds (below), then :func:`check_rendezvous`.

    Raises
    ------
    ScenarioError
        Naming the file and the field.
    """
    vehicles = scenario.vehicles

    def error(field: str, reason: str) -> ScenarioError:
        return ScenarioError(scenario.source, field, reason)

    index = {v.name: i for i, v in enumerate(vehicles)}
    members: list[RendezvousVehicle] = []
    for k, entry in enumerate(table.vehicles):
        where = f"rendezvous.vehicles[{k}]"
        if entry.name not in index:
            raise error(f"{where}.name", f"{entry.name!r} is not a vehicle of this scenario; allowed: "
                        + ", ".join(repr(n) for n in index))
        if any(m.name == entry.name for m in members):
            raise error(f"{where}.name", f"vehicle {entry.name!r} is listed twice; allowed: each vehicle once")
        v = vehicles[index[entry.name]]
        if not entry.min_speed <= v.speed:
            raise error(f"{where}.min_speed", f"{entry.min_speed:g} m/s is above vehicle {v.name!r}'s speed "
                        f"{v.speed:g} m/s, which it is planned at; allowed: <= {v.speed:g} m/s")
        if not entry.max_speed >= v.speed:
            raise error(f"{where}.max_speed", f"{entry.max_speed:g} m/s is below vehicle {v.name!r}'s speed "
                        f"{v.speed:g} m/s, which it is planned at; allowed: >= {v.speed:g} m/s")
        if v.plan.length is not None:
            raise error(f"vehicles[{index[entry.name]}].plan.length", f"vehicle {v.name!r} takes part in the "
                        "rendezvous, which chooses its length; allowed: no plan.length (plan.max_length is its budget)")
        members.append(RendezvousVehicle(entry.name, index[entry.name], entry.min_speed, entry.max_speed))
    spec = RendezvousSpec(tuple(members), table.objective, table.time_control)
    check_rendezvous(spec, vehicles, scenario.threats, scenario.run, error)
    return spec


def check_rendezvous(spec: "RendezvousSpec", vehicles: Sequence[VehicleSpec],
                     threats: Sequence[guidance.Threat], run: RunOptions, error) -> None:
    """Speeds the aircraft can fly and arrival times the vehicles share, before anything flies.

    * ``[min_speed, max_speed]`` lies inside one interval of the aircraft's measured envelope at the
      vehicle's altitude and bank limit (unless ``run.check_feasibility`` is false);
    * a vehicle planned by the direct method has a budget (``plan.max_length``);
    * the vehicles' intervals of arrival times at their speeds overlap (Proposition 6.2.1): the
      message names the two vehicles that exclude each other and every interval.

    (The timeout is checked per vehicle by the scenario loader: each straight line fits in it, so the
    earliest common time does.) ``error(field, reason)`` makes the exception to raise.
    """
    for k, m in enumerate(spec.vehicles):
        v = vehicles[m.index]
        if run.check_feasibility:
            ranges = measured_speed_ranges(v.aircraft, v.altitude, v.max_bank)
            if not any(lo - 1e-9 <= m.min_speed and m.max_speed <= hi + 1e-9 for lo, hi in ranges):
                allowed = " or ".join(f"[{lo:g}, {hi:g}]" for lo, hi in ranges) or "none"
                bad = "min_speed" if not any(lo - 1e-9 <= m.min_speed <= hi + 1e-9 for lo, hi in ranges) else "max_speed"
                raise error(f"rendezvous.vehicles[{k}].{bad}", f"vehicle {v.name!r}: [{m.min_speed:g}, {m.max_speed:g}] "
                            f"m/s is outside the measured {v.aircraft} envelope at {v.altitude:g} m with max_bank "
                            f"{math.degrees(v.max_bank):g} deg; allowed: within {allowed} m/s true")
    curves = []
    for m in spec.vehicles:
        v = vehicles[m.index]
        try:
            curves.append(VehicleCurve(vehicle_problem(v, threats), f"vehicle {v.name!r}"))
        except guidance.PlanningError as exc:
            raise error(f"vehicles[{m.index}].plan" + (f".{exc.field}" if exc.field in ("max_length", "max_range")
                                                       else ""), str(exc)) from exc
    for m, curve in zip(spec.vehicles, curves):
        if curve.method == "direct" and curve.limit == "none":
            raise error(f"vehicles[{m.index}].plan.max_length", f"vehicle {m.name!r} is planned by the direct method, "
                        "which knows no longest minimising path: give it max_length (its budget, m) to bound its "
                        "arrival time")
    speeds = [vehicles[m.index].speed for m in spec.vehicles]
    try:
        common_interval(curves, speeds)
    except RendezvousError as exc:
        raise error("rendezvous.vehicles", str(exc)) from exc


def with_scheme(scenario: Scenario, scheme: str) -> Scenario:
    """The scenario flying ``scheme`` (one of :data:`SCHEMES`)."""
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    return dataclasses.replace(scenario, mission=dataclasses.replace(_spec(scenario), scheme=scheme))


def with_time_control(scenario: Scenario, on: bool) -> Scenario:
    """The scenario with time-of-arrival control on or off (its scheme kept)."""
    return dataclasses.replace(scenario, mission=dataclasses.replace(_spec(scenario), time_control=bool(on)))


def _spec(scenario: Scenario) -> RendezvousSpec:
    if not isinstance(scenario.mission, RendezvousSpec):
        raise ValueError(f"scenario {scenario.name!r} has no [rendezvous] table")
    return scenario.mission


def plan_rendezvous(scenario: Scenario) -> RendezvousPlan:
    """The rendezvous of a scenario: its cost curves, ``T*`` and the baseline.

    Raises
    ------
    ScenarioError
        No common arrival time, or a vehicle that cannot be planned, naming the vehicles.
    """
    spec = _spec(scenario)
    vehicles = [scenario.vehicles[m.index] for m in spec.vehicles]
    try:
        with single_blas_thread():  # the same curves on every machine (guidance.blas_threads)
            return rendezvous([vehicle_problem(v, scenario.threats) for v in vehicles],
                              speeds=[v.speed for v in vehicles], objective=spec.objective,
                              names=[f"vehicle {v.name!r}" for v in vehicles])
    except guidance.PlanningError as exc:
        raise ScenarioError(scenario.source, "rendezvous", f"cannot plan the rendezvous: {exc}") from exc


@single_blas_thread()  # the baseline's stretched plans are solved here: the same bits on every machine
def rendezvous_tasks(scenario: Scenario, solved: RendezvousPlan) -> tuple[VehicleTask, ...]:
    """Every vehicle's task: the participants' plans of exact length ``V_i T`` with their schedule.

    ``T`` is ``T*`` for the composite scheme, the latest individual arrival for the baseline.
    Vehicles that do not take part are planned as usual, with a schedule of no time to keep (their
    arrival is metered, not controlled). Every vehicle has the arrival meter.

    Parameters
    ----------
    scenario : Scenario
        With a rendezvous mission (its scheme and time control say what is flown).
    solved : RendezvousPlan
        :func:`plan_rendezvous` of the scenario (a report flies both schemes of one solve).

    Raises
    ------
    ScenarioError
        The baseline of a scenario where a vehicle cannot stretch to the latest arrival.
    """
    spec = _spec(scenario)
    if spec.scheme == "baseline" and solved.baseline is None:
        raise ScenarioError(scenario.source, "rendezvous", f"no baseline to fly: {solved.baseline_reason}")
    tasks: list[VehicleTask] = []
    for i in range(len(scenario.vehicles)):
        member = spec.member(i)
        if member is None:
            tasks.append(VehicleTask(plan_vehicle(scenario, i), schedule=Schedule(math.nan),
                                     meters=(ArrivalMeter,)))
            continue
        k = spec.vehicles.index(member)
        if spec.scheme == "composite":
            plan, arrival = solved.plans[k], solved.arrival_time
        else:
            plan, arrival = solved.baseline_plan(k), solved.baseline.arrival_time
        schedule = Schedule(arrival, member.min_speed, member.max_speed, spec.time_control)
        tasks.append(VehicleTask(plan, schedule=schedule, meters=(ArrivalMeter,)))
    return tuple(tasks)
