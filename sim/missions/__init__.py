"""Missions: what each vehicle of a scenario is to fly, planned one way for every command.

A scenario's mission (:attr:`rosefly.sim.scenario.model.Scenario.mission`, made from its mission
table; :class:`~rosefly.sim.missions.transit.Transit` without one) plans one
:class:`~rosefly.sim.missions.task.VehicleTask` per vehicle: the plan, an optional schedule, the
mission's laws and meters. :func:`plan_scenario` is the one way to plan a scenario; the closed loop
flies the tasks without asking which mission made them.

* :mod:`~rosefly.sim.missions.transit`: each vehicle's own problem (the default);
* :mod:`~rosefly.sim.missions.rendezvous`: an isochronous rendezvous (Hebert Sec. 6.2), flown with
  time-of-arrival control (:mod:`~rosefly.sim.missions.arrival_control`) and metered by
  :mod:`~rosefly.sim.missions.arrival_meter`;
* :mod:`~rosefly.sim.missions.classification`: minimum-time looks at a target (Hebert ch. VII);
* :mod:`~rosefly.sim.missions.registry`: which table declares which mission; :func:`register_mission`
  adds one.

The names below are imported on first use (PEP 562), so that the loop's modules can import the task
and schedule types without loading every mission.
"""

from __future__ import annotations

from ..lazy_exports import lazy_exports

_EXPORTS = {
    "VehicleTask": "task", "LawFactory": "task", "Schedule": "arrival_control", "plan_scenario": "plan",
    "mission_of": "plan", "Transit": "transit", "TRANSIT": "transit", "plan_vehicle": "transit",
    "MissionKind": "registry", "register_mission": "registry", "unregister_mission": "registry",
    "mission_kinds": "registry", "RendezvousSpec": "rendezvous", "ClassificationSpec": "classification",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
