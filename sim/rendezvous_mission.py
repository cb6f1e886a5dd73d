"""Planning a scenario's rendezvous: each vehicle's length and schedule, the composite or the baseline.

:func:`plan_rendezvous` solves the scenario's rendezvous (:func:`rosefly.guidance.rendezvous.rendezvous`
with every participant's start, goal, budget and keep-in against all the threats, at its ``speed``);
:func:`rendezvous_plans` gives every vehicle of the scenario its plan, the participants' with their
schedule in the plan's details (``scheduled_arrival``, ``min_speed``, ``max_speed``,
``time_control``: what :mod:`rosefly.sim.arrival_control` and :mod:`rosefly.sim.arrival_meter` read).

``scheme="baseline"`` plans the literature's coordination instead (every vehicle at its own
optimum, the early ones stretched to the latest arrival), for the report's comparison;
:func:`with_scheme` makes the scenario that flies it (and :func:`with_time_control` one that flies
with the control on or off).
"""

from __future__ import annotations

import dataclasses

from rosefly import guidance
from rosefly.guidance.missions.rendezvous import RendezvousPlan, rendezvous

from .arrival_meter import ensure_registered
from rosefly.guidance.numerics.blas_threads import single_blas_thread
from .rendezvous_spec import RendezvousSpec, vehicle_problem
from .scenario import Scenario, ScenarioError, plan_vehicle

__all__ = ["SCHEMES", "plan_rendezvous", "rendezvous_plans", "with_scheme", "with_time_control", "scheme_of"]

SCHEMES = ("composite", "baseline")
"""What a rendezvous scenario flies: the composite optimum ``T*`` or the literature's baseline."""

# Solved rendezvous by scenario text and source (a flight and its report plan it once).
_SOLVED: dict[tuple[str, str, str], RendezvousPlan] = {}


def scheme_of(scenario: Scenario) -> str:
    """``"composite"`` or ``"baseline"``: what the scenario's rendezvous flies."""
    return _spec(scenario).scheme


def with_scheme(scenario: Scenario, scheme: str) -> Scenario:
    """The scenario flying ``scheme`` (one of :data:`SCHEMES`)."""
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    return dataclasses.replace(scenario, rendezvous=dataclasses.replace(_spec(scenario), scheme=scheme))


def with_time_control(scenario: Scenario, on: bool) -> Scenario:
    """The scenario with time-of-arrival control on or off (its scheme kept)."""
    return dataclasses.replace(scenario, rendezvous=dataclasses.replace(_spec(scenario), time_control=bool(on)))


def _spec(scenario: Scenario) -> RendezvousSpec:
    if scenario.rendezvous is None:
        raise ValueError(f"scenario {scenario.name!r} has no [rendezvous] table")
    return scenario.rendezvous


def plan_rendezvous(scenario: Scenario) -> RendezvousPlan:
    """The rendezvous of a scenario (solved once per scenario text).

    Raises
    ------
    ScenarioError
        No common arrival time, or a vehicle that cannot be planned, naming the vehicles.
    """
    spec = _spec(scenario)
    key = (scenario.text, scenario.source, spec.objective)
    if key not in _SOLVED:
        vehicles = [scenario.vehicles[m.index] for m in spec.vehicles]
        try:
            with single_blas_thread():  # the same curves on every machine (guidance.blas_threads)
                _SOLVED[key] = rendezvous([vehicle_problem(v, scenario.threats) for v in vehicles],
                                          speeds=[v.speed for v in vehicles], objective=spec.objective,
                                          names=[f"vehicle {v.name!r}" for v in vehicles])
        except guidance.PlanningError as exc:
            raise ScenarioError(scenario.source, "rendezvous", f"cannot plan the rendezvous: {exc}") from exc
    return _SOLVED[key]


def rendezvous_plans(scenario: Scenario) -> list[guidance.Plan]:
    """Every vehicle's plan: the participants' of exact length ``V_i T`` with their schedule.

    ``T`` is ``T*`` for the composite scheme, the latest individual arrival for the baseline.
    Vehicles that do not take part are planned as usual, with a NaN ``scheduled_arrival``.

    Raises
    ------
    ScenarioError
        See :func:`plan_rendezvous`; the baseline of a scenario where a vehicle cannot stretch to
        the latest arrival.
    """
    spec = _spec(scenario)
    solved = plan_rendezvous(scenario)
    ensure_registered()  # the arrival meter, before the flight builds its meters
    scheme = scheme_of(scenario)
    if scheme == "baseline" and solved.baseline is None:
        raise ScenarioError(scenario.source, "rendezvous", f"no baseline to fly: {solved.baseline_reason}")
    plans: list[guidance.Plan] = []
    for i, v in enumerate(scenario.vehicles):
        member = spec.member(i)
        if member is None:
            p = plan_vehicle(scenario, i)
            plans.append(dataclasses.replace(p, details={**p.details, "scheduled_arrival": float("nan")}))
            continue
        k = spec.vehicles.index(member)
        if scheme == "composite":
            p, arrival = solved.plans[k], solved.arrival_time
        else:
            arrival = solved.baseline.arrival_time
            p = solved.baseline_plan(k)
        plans.append(dataclasses.replace(p, details={
            **p.details, "scheduled_arrival": arrival, "min_speed": member.min_speed, "max_speed": member.max_speed,
            "time_control": spec.time_control}))
    return plans
