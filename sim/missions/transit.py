"""The default mission: every vehicle flies its own planning problem, from its start to its goal.

A scenario without a mission table flies a transit: each vehicle's plan is
:func:`rosefly.guidance.plan` of its start, goal and planner options against all the scenario's
threats (:func:`plan_vehicle`), flown by the law the scenario names, metered by the built-in meters.
"""

from __future__ import annotations

from rosefly import guidance
from rosefly.guidance.numerics.blas_threads import single_blas_thread

from ..scenario.checks import planning_reason, problem_field, vehicle_problem
from ..scenario.model import Scenario, ScenarioError
from .task import VehicleTask

__all__ = ["Transit", "TRANSIT", "plan_vehicle"]


def plan_vehicle(scenario: Scenario, index: int) -> guidance.Plan:
    """Plan the path of ``scenario.vehicles[index]`` with its planner options.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario.
    index : int
        Position of the vehicle in ``scenario.vehicles``, from 0.

    Returns
    -------
    guidance.Plan
        The plan of :func:`rosefly.guidance.plan` for the vehicle's start, goal (a point, or its goal
        curve: the plan then ends at the curve's best point) and options against all the scenario's
        threats (whatever the scenario's mission: this is the vehicle's own problem); over the
        scenario's terrain at the vehicle's height when ``[terrain] planning = "aware"``.

    Raises
    ------
    IndexError
        For an index outside the scenario's vehicles.
    ScenarioError
        When the planner cannot solve the problem (a :class:`rosefly.guidance.PlanningError`), naming the
        file and ``vehicles[index].plan``.
    """
    if not 0 <= index < len(scenario.vehicles):
        raise IndexError(f"scenario {scenario.name!r} has {len(scenario.vehicles)} vehicle(s); "
                         f"index {index} is out of range")
    v = scenario.vehicles[index]
    with single_blas_thread():  # the same plan on every machine and in every worker (guidance.blas_threads)
        try:
            if v.goal_curve is not None:  # the variable end point of Sec. 8.3: the best point of the curve
                return guidance.plan(v.start, v.goal_curve, tuple(scenario.threats), **v.plan.kwargs())
            return guidance.plan(vehicle_problem(v, scenario.threats, scenario.terrain), method=v.plan.method,
                                 options=v.plan.options())
        except guidance.PlanningError as exc:
            raise ScenarioError(scenario.source, problem_field(index, exc.field, v.goal_field),
                                f"cannot plan vehicle {v.name!r}: {planning_reason(exc)}") from exc


class Transit:
    """Each vehicle flies its own problem (:func:`plan_vehicle`); no schedule, law or meter of its own."""

    name = "transit"
    plans_own_paths = False

    def plan(self, scenario: Scenario) -> tuple[VehicleTask, ...]:
        """One task per vehicle: its own plan."""
        return tuple(VehicleTask(plan_vehicle(scenario, i)) for i in range(len(scenario.vehicles)))


TRANSIT = Transit()
"""The mission of a scenario without a mission table."""
