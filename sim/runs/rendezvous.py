"""Flying a rendezvous for its report: the scenario as declared, its baseline and, optionally, the
composite without time-of-arrival control (what :mod:`rosefly.sim.reports.rendezvous_report` reports).

The rendezvous is solved once (:func:`rosefly.sim.missions.rendezvous.plan_rendezvous`) and every
flight flies tasks made from that solution.
"""

from __future__ import annotations

from pathlib import Path

from ..flight import fly
from ..logs.summary import VehicleRecord
from ..missions.rendezvous import RendezvousSpec, plan_rendezvous, rendezvous_tasks, with_scheme, with_time_control
from ..reports.rendezvous_report import ArrivalRow, FlownRendezvous, RendezvousReport
from ..scenario.model import Scenario

__all__ = ["fly_rendezvous"]


def _flown(scenario: Scenario, records: tuple[VehicleRecord, ...], log_path: Path | None) -> FlownRendezvous:
    """What one flight of the rendezvous of ``scenario`` gave its participants (the arrival meter's fields)."""
    spec = scenario.mission
    rows = []
    for member in spec.vehicles:
        r = records[member.index]
        x = r.extra
        rows.append(ArrivalRow(name=r.name, status=r.status, scheduled=x["scheduled_arrival"],
                               arrival_time=x["arrival_time"], arrival_error=x["arrival_error"],
                               planned_cost=r.planned_cost, realised_cost=r.realised_planar,
                               speed_limited_time=x["speed_limited_time"]))
    return FlownRendezvous(spec.scheme, spec.time_control, tuple(rows), log_path)


def fly_rendezvous(scenario: Scenario, logs_dir: Path | str = "logs", *, baseline: bool = True,
                   uncontrolled: bool = False) -> RendezvousReport:
    """Fly a rendezvous scenario, its baseline and (optionally) the composite without time control.

    Parameters
    ----------
    scenario : Scenario
        With a ``[rendezvous]`` table.
    logs_dir : path
        Logs ``<name>.mcap``, ``<name>_baseline.mcap`` and ``<name>_uncontrolled.mcap``.
    baseline, uncontrolled : bool
        Which comparison flights to fly.

    Raises
    ------
    ValueError
        A scenario without a rendezvous.
    ScenarioError
        A rendezvous that cannot be planned.
    """
    if not isinstance(scenario.mission, RendezvousSpec):
        raise ValueError(f"scenario {scenario.name!r} has no [rendezvous] table")
    plan = plan_rendezvous(scenario)  # solved once: every flight below flies tasks made from it

    def flown(s: Scenario, log_name: str | None = None) -> FlownRendezvous:
        result = fly(s, logs_dir=logs_dir, log_name=log_name, tasks=rendezvous_tasks(s, plan))
        return _flown(s, result.vehicles, result.log_path)

    composite_scenario = with_scheme(scenario, "composite")
    composite = flown(composite_scenario)
    flown_baseline, reason = None, plan.baseline_reason
    if baseline and plan.baseline is not None:
        flown_baseline = flown(with_scheme(scenario, "baseline"), f"{scenario.name}_baseline.mcap")
    off = None
    if uncontrolled:
        off = flown(with_time_control(composite_scenario, False), f"{scenario.name}_uncontrolled.mcap")
    return RendezvousReport(scenario.name, plan, composite, flown_baseline, off, reason)
