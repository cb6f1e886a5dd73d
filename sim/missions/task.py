"""What a mission gives each vehicle to fly: its plan, and what the loop needs beyond it.

A :class:`VehicleTask` is the whole of a vehicle's part in a mission, as the closed loop
(:func:`rosefly.sim.flight.fly`) takes it: the :class:`~rosefly.guidance.Plan`; an optional
:class:`~rosefly.sim.missions.arrival_control.Schedule` (the loop flies it with time-of-arrival
control and logs it with the plan); laws that fly the mission's plans, by the name a scenario's
``run.guidance_law`` gives; and the mission's meters, after the built-in ones. The loop never asks
which mission made it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from rosefly.guidance import GuidanceLaw, Plan

from ..meters.samples import MeterFactory
from .arrival_control import Schedule

__all__ = ["VehicleTask", "LawFactory", "PlanSwitch", "ReplannerFactory"]

LawFactory = Callable[[Plan, float], GuidanceLaw]
"""Makes the law that flies a plan: ``factory(plan, turn_radius) -> GuidanceLaw`` (``turn_radius``
the vehicle's minimum turn radius, m), as :func:`rosefly.guidance.register_law`'s ``build``."""



@dataclass(frozen=True)
class PlanSwitch:
    """What a re-planner tells the loop at a tick: an event, and the plan to fly from now on.

    Attributes
    ----------
    time : float
        Flight time of the event, s.
    event : str
        What happened (``"threat 1 appeared"``).
    plan : guidance.Plan or None
        The plan to switch to (it starts at the aircraft's position, tangent to its course); None:
        keep the last plan.
    reason : str
        Why there is no plan (a failed re-plan, the goal out of reach); empty with a plan.
    ends : str or None
        A status that ends the vehicle's flight (``Status.UNREACHABLE``); None: fly on.
    """

    time: float
    event: str
    plan: Plan | None
    reason: str = ""
    ends: str | None = None


ReplannerFactory = Callable[..., Callable[..., "PlanSwitch | None"]]
"""Makes one flight's re-planner: ``factory(true_threats, turn_radius) -> replanner``, and the loop asks
``replanner(state, flown) -> PlanSwitch | None`` at every guidance tick (``state`` a
:class:`rosefly.guidance.LawState`, ``flown`` the ground distance flown, m)."""


@dataclass(frozen=True)
class VehicleTask:
    """One vehicle's part in a mission.

    Attributes
    ----------
    plan : guidance.Plan
        The path to fly.
    schedule : Schedule or None
        When to arrive and the airspeeds the time-of-arrival control may command; None: fly the
        plan at the vehicle's speed.
    laws : Mapping[str, LawFactory]
        Laws of the mission, by guidance-law name: when the scenario's ``run.guidance_law`` names one,
        it flies the plan instead of :func:`rosefly.guidance.build_law`'s choice.
    meters : tuple of MeterFactory
        The mission's meters, made for this vehicle after the built-in and registered ones
        (:func:`rosefly.sim.meters.build_meters`). Every vehicle of a flight logs the same columns,
        so a mission gives all its vehicles the same meters.
    replan : ReplannerFactory or None
        Makes the vehicle's re-planner for one flight (:mod:`rosefly.sim.missions.replanning`); the
        loop asks it at every tick whether to switch plans. None: the plan is flown to the end.
    """

    plan: Plan
    schedule: Schedule | None = None
    laws: Mapping[str, LawFactory] = field(default_factory=dict)
    meters: tuple[MeterFactory, ...] = ()
    replan: ReplannerFactory | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.plan, Plan):
            raise TypeError(f"VehicleTask.plan must be a rosefly.guidance.Plan, got {type(self.plan).__name__}")
        if self.schedule is not None and not isinstance(self.schedule, Schedule):
            raise TypeError(f"VehicleTask.schedule must be a Schedule or None, got {type(self.schedule).__name__}")
        laws = dict(self.laws)
        bad = [name for name, build in laws.items() if not (isinstance(name, str) and callable(build))]
        if bad:
            raise TypeError(f"VehicleTask.laws maps law names to factories factory(plan, turn_radius) -> law; "
                            f"got {bad!r}")
        object.__setattr__(self, "laws", MappingProxyType(laws))
        object.__setattr__(self, "meters", tuple(self.meters))
        if not all(callable(m) for m in self.meters):
            raise TypeError("VehicleTask.meters holds meter factories factory(context) -> Meter")
        if self.replan is not None and not callable(self.replan):
            raise TypeError("VehicleTask.replan is a factory(true_threats, turn_radius) -> replanner, or None")

    def __getstate__(self) -> dict[str, object]:
        """What pickling keeps (a campaign sends its tasks to its workers): ``laws`` as a plain dict."""
        return {**self.__dict__, "laws": dict(self.laws)}

    def __setstate__(self, state: dict[str, object]) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)
        self.__post_init__()

    def details(self) -> dict[str, float | bool]:
        """The plan's details, then the schedule's (:meth:`Schedule.details`): what a log stores as the
        plan's diagnostics and ``rosefly plan --json`` prints."""
        return {**dict(self.plan.details), **({} if self.schedule is None else self.schedule.details())}

    def summary(self) -> dict[str, object]:
        """:meth:`rosefly.guidance.Plan.summary` with the schedule's fields (SI units, courses in rad)."""
        summary = self.plan.summary()
        converged = summary.pop("converged")
        return {**summary, **({} if self.schedule is None else self.schedule.details()), "converged": converged}
