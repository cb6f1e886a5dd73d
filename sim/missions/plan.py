"""The one way to plan a scenario: its mission's tasks, checked, one per vehicle.

``rosefly plan``, ``fly``, ``batch``, ``campaign``, the rendezvous report and the Python API all plan
through :func:`plan_scenario`, so that a file is planned the same way whatever flies it.
"""

from __future__ import annotations

from rosefly.guidance.numerics.blas_threads import single_blas_thread

from ..scenario.model import Scenario
from .task import VehicleTask
from .transit import TRANSIT

__all__ = ["plan_scenario", "mission_of"]


def mission_of(scenario: Scenario):
    """The scenario's mission: its :attr:`~rosefly.sim.scenario.model.Scenario.mission`, or the transit."""
    return TRANSIT if scenario.mission is None else scenario.mission


def plan_scenario(scenario: Scenario) -> tuple[VehicleTask, ...]:
    """Every vehicle's task, in scenario order, as the scenario's mission plans it.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario.

    Returns
    -------
    tuple of VehicleTask
        One per vehicle of ``scenario.vehicles``.

    Raises
    ------
    ScenarioError
        A vehicle or the mission cannot be planned (before any flight), naming the file and the field.
    TypeError
        A mission whose ``plan`` does not give one VehicleTask per vehicle (a defect of the mission,
        named).
    """
    mission = mission_of(scenario)
    with single_blas_thread():  # the same plans on every machine and in every worker (guidance.blas_threads)
        tasks = tuple(mission.plan(scenario))
    name = getattr(mission, "name", type(mission).__name__)
    if len(tasks) != len(scenario.vehicles) or not all(isinstance(t, VehicleTask) for t in tasks):
        got = ", ".join(type(t).__name__ for t in tasks)
        raise TypeError(f"mission {name!r} planned ({got}) for the {len(scenario.vehicles)} vehicle(s) of "
                        f"{scenario.name!r}; a mission's plan(scenario) gives one VehicleTask per vehicle")
    return tasks
