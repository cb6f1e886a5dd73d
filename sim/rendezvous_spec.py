"""The ``[rendezvous]`` table of a scenario file: which vehicles meet, the objective, their speed ranges.

A scenario with a ``[rendezvous]`` table is an isochronous rendezvous (Hebert Sec. 6.2): the
vehicles it lists arrive at their goals at one time ``T*`` chosen by
:func:`rosefly.guidance.rendezvous.rendezvous`, each planned at its own ``speed`` (``L_i = V_i T*``) and
flown with time-of-arrival control (:mod:`rosefly.sim.arrival_control`) within its
``[min_speed, max_speed]``. The table is declared here (``sim/scenario.py`` holds it under
``ScenarioFile.rendezvous``) with its checks, run when the file is loaded: every name a vehicle of the
file, listed once; the speed range around the vehicle's speed and inside its aircraft's measured
envelope; no exact ``plan.length``; intervals of arrival times that overlap (Proposition 6.2.1).
"""

# No `from __future__ import annotations`: the file format's annotations are evaluated when its classes are
# made (as in sim/scenario.py), so that a field's metadata can use the names of this module.

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated

import msgspec

from rosefly import guidance
from rosefly.aircraft.envelope import measured_speed_ranges
from rosefly.guidance.missions.rendezvous import OBJECTIVES, RendezvousError, VehicleCurve, common_interval

from .file_schema import FileStruct, number, part, text

if TYPE_CHECKING:
    from .scenario import RunOptions, VehicleSpec

__all__ = ["RendezvousVehicleTable", "RendezvousTable", "RendezvousVehicle", "RendezvousSpec", "rendezvous_spec",
           "check_rendezvous", "vehicle_problem"]

_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$(?!\n)"  # the vehicles' own name rule (sim.scenario)
_MAX_SPEED = 1000.0  # m/s, the bound of [[vehicles]].speed


class RendezvousVehicleTable(FileStruct, kw_only=True):
    """A vehicle that takes part in the rendezvous, and the airspeeds its arrival control may command."""

    name: Annotated[str, text("the name of a [[vehicles]] table", "The vehicle (its [[vehicles]] name)",
                              pattern=_NAME_PATTERN)]
    min_speed: Annotated[float, number("m/s true airspeed", "Least airspeed the time-of-arrival control may command; "
                                       "at most the vehicle's speed, within its aircraft's measured envelope",
                                       gt=0.0, le=_MAX_SPEED)]
    max_speed: Annotated[float, number("m/s true airspeed", "Greatest airspeed the time-of-arrival control may "
                                       "command; at least the vehicle's speed, within its aircraft's measured "
                                       "envelope", gt=0.0, le=_MAX_SPEED)]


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
        (the literature's coordination, for comparison; :func:`rosefly.sim.rendezvous_mission.with_scheme`).
    """

    vehicles: tuple[RendezvousVehicle, ...]
    objective: str = "sum"
    time_control: bool = True
    scheme: str = "composite"

    def member(self, index: int) -> "RendezvousVehicle | None":
        """The rendezvous entry of scenario vehicle ``index``; None when it does not take part."""
        return next((v for v in self.vehicles if v.index == index), None)


def vehicle_problem(v: "VehicleSpec", threats: Sequence[guidance.Threat]) -> guidance.PlanningProblem:
    """A rendezvous vehicle's planning problem: its budget and keep-in, its length left to the rendezvous."""
    return guidance.PlanningProblem(v.start, v.goal, tuple(threats), max_length=v.plan.max_length,
                                    max_range=v.plan.max_range)


def rendezvous_spec(table: "RendezvousTable | msgspec.UnsetType", vehicles: "Sequence[VehicleSpec]",
                    error) -> "RendezvousSpec | None":
    """The validated rendezvous of a decoded file (None without a table).

    ``error(field, reason)`` makes the exception to raise (a ScenarioError of the file).
    """
    if isinstance(table, msgspec.UnsetType):
        return None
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
    return RendezvousSpec(tuple(members), table.objective, table.time_control)


def check_rendezvous(spec: "RendezvousSpec", vehicles: "Sequence[VehicleSpec]",
                     threats: Sequence[guidance.Threat], run: "RunOptions", error) -> None:
    """Speeds the aircraft can fly and arrival times the vehicles share, before anything flies.

    * ``[min_speed, max_speed]`` lies inside one interval of the aircraft's measured envelope at the
      vehicle's altitude and bank limit (unless ``run.check_feasibility`` is false);
    * a vehicle planned by the direct method has a budget (``plan.max_length``);
    * the vehicles' intervals of arrival times at their speeds overlap (Proposition 6.2.1): the
      message names the two vehicles that exclude each other and every interval.

    (The timeout is checked per vehicle by the scenario loader: each straight line fits in it, so the
    earliest common time does.)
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
