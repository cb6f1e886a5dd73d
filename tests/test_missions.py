"""The missions layer: one way to plan a scenario (plan_scenario), the task a vehicle flies, and what
refuses a malformed mission or task with a clear error."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.sim.missions import TRANSIT, Schedule, VehicleTask, plan_scenario, plan_vehicle
from rosefly.sim.missions.classification import ClassificationSpec
from rosefly.sim.missions.rendezvous import RendezvousSpec
from rosefly.sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
# Every shipped scenario but the direct method's field (7.7 s of planning, a transit like a dozen others;
# test_regress flies it and compares its plan with `rosefly plan`'s).
SHIPPED = sorted(p for p in SCENARIOS.glob("*.toml") if p.stem != "radar_field_direct")


@pytest.fixture(scope="module")
def planned():
    """The shipped scenarios and their tasks (planned once for the module: about 7 s of CPU)."""
    return {p.stem: (s, plan_scenario(s)) for p in SHIPPED for s in [load_scenario(p)]}


def test_every_shipped_scenario_plans_one_task_per_vehicle_by_its_mission(planned):
    kinds = {}
    for name, (scenario, tasks) in planned.items():
        assert len(tasks) == len(scenario.vehicles) and all(isinstance(t, VehicleTask) for t in tasks)
        kinds[name] = type(scenario.mission).__name__ if scenario.mission is not None else "Transit"
        if scenario.mission is None:  # a transit: each vehicle's own plan, nothing else
            for i, t in enumerate(tasks):
                assert (t.schedule, dict(t.laws), t.meters) == (None, {}, ())
                assert t.plan.cost == plan_vehicle(scenario, i).cost  # the same planner, the same bits
    assert sorted(k for k, v in kinds.items() if v == "RendezvousSpec") == [
        "rendezvous_four_around_radar", "rendezvous_three_two_radars", "rendezvous_two_ship"]
    assert sorted(k for k, v in kinds.items() if v == "ClassificationSpec") == [
        "classify_cooperative", "classify_swerve", "classify_two_looks", "classify_two_looks_wind"]


def test_a_rendezvous_schedules_every_participant_for_one_time(planned):
    for name in ("rendezvous_two_ship", "rendezvous_four_around_radar", "rendezvous_three_two_radars"):
        scenario, tasks = planned[name]
        assert isinstance(scenario.mission, RendezvousSpec)
        arrival = {t.schedule.arrival_time for t in tasks}
        assert len(arrival) == 1 and math.isfinite(arrival.pop())
        for v, t in zip(scenario.vehicles, tasks):
            # L_i = V_i T* (Sec. 6.2): each plan's length is its speed times the common time, to the
            # planner's length tolerance
            assert t.plan.length == pytest.approx(v.speed * t.schedule.arrival_time, rel=1e-7, abs=0.0)
            assert t.schedule.min_speed <= v.speed <= t.schedule.max_speed
            assert len(t.meters) == 1  # the arrival meter


def test_a_classification_gives_its_law_and_look_meter(planned):
    scenario, tasks = planned["classify_two_looks"]
    assert isinstance(scenario.mission, ClassificationSpec) and scenario.mission.plans_own_paths
    (t,) = tasks
    assert t.plan.method == "min-time" and t.schedule is None
    law = t.laws["feedback"](t.plan, 300.0)
    assert law.name == "path-follower"


def test_tasks_pickle_to_the_same_values_for_a_campaigns_workers(planned):
    """A campaign plans once and sends the tasks to its worker processes."""
    for name, (_, tasks) in planned.items():
        back = pickle.loads(pickle.dumps(tasks))
        for a, b in zip(tasks, back):
            assert str(a.summary()) == str(b.summary()), name  # str: NaN details compare as text
            for field in ("path", "arc_length", "cumulative_exposure", "course"):
                assert np.array_equal(getattr(a.plan, field), getattr(b.plan, field))
                assert not getattr(b.plan, field).flags.writeable  # read-only, as planned
            assert dict(b.plan.diagnostics) == pytest.approx(dict(a.plan.diagnostics), nan_ok=True, rel=0, abs=0)
            assert (a.schedule, dict(a.laws), a.meters) == (b.schedule, dict(b.laws), b.meters)


def test_a_schedule_is_logged_as_the_plan_details_it_replaced():
    """Logs keep the schedule among the plan's diagnostics, named as before the missions layer."""
    on = Schedule(241.5, 40.0, 64.0, True)
    assert on.details() == {"scheduled_arrival": 241.5, "min_speed": 40.0, "max_speed": 64.0, "time_control": True}
    unscheduled = Schedule(math.nan)
    assert not unscheduled.scheduled and list(unscheduled.details()) == ["scheduled_arrival"]
    plan = guidance.plan((10000.0, 0.0), (7071.068, 7071.068), guidance.Radar(0.0, 0.0))
    task = VehicleTask(plan, schedule=on)
    assert list(task.details())[-4:] == ["scheduled_arrival", "min_speed", "max_speed", "time_control"]
    assert list(task.summary())[-1] == "converged"


def test_a_malformed_task_is_refused_naming_the_field():
    plan = guidance.plan((10000.0, 0.0), (7071.068, 7071.068), guidance.Radar(0.0, 0.0))
    with pytest.raises(TypeError, match=r"^VehicleTask.plan must be a rosefly.guidance.Plan, got tuple$"):
        VehicleTask((0.0, 1.0))
    with pytest.raises(TypeError, match=r"^VehicleTask.schedule must be a Schedule or None, got float$"):
        VehicleTask(plan, schedule=240.0)
    with pytest.raises(TypeError, match=r"^VehicleTask.laws maps law names to factories"):
        VehicleTask(plan, laws={"feedback": "follower"})
    with pytest.raises(TypeError, match=r"^VehicleTask.meters holds meter factories"):
        VehicleTask(plan, meters=("exposure",))


class _OneTaskShort:
    """A defective mission: one task fewer than the vehicles."""

    name = "short"
    plans_own_paths = False

    def plan(self, scenario):
        return TRANSIT.plan(scenario)[1:]


def test_a_mission_that_plans_the_wrong_tasks_is_named(planned):
    import dataclasses

    scenario, _ = planned["two_vehicles"]
    broken = dataclasses.replace(scenario, mission=_OneTaskShort())
    with pytest.raises(TypeError, match=r"^mission 'short' planned \(VehicleTask\) for the 2 vehicle\(s\) of "
                       r"'two_vehicles'; a mission's plan\(scenario\) gives one VehicleTask per vehicle$"):
        plan_scenario(broken)


def test_each_shipped_file_is_planned_by_its_planner_with_a_timeout_of_1_3_to_2_flight_times(planned):
    """(Moved from test_scenario, which planned every file a second time.) radar_field_direct, left out of
    the fixture, is checked without a solve: guidance.check_problem names the planner "auto" picks."""
    from rosefly.sim.scenario.checks import vehicle_problem
    from test_scenario import SHIPPED_MISSIONS, SHIPPED_NUMERICAL

    expected = {**SHIPPED_NUMERICAL, **SHIPPED_MISSIONS}
    for name, (scenario, tasks) in planned.items():
        times = []
        for v, task in zip(scenario.vehicles, tasks):
            assert task.plan.method == expected.get(name, "closed-form"), name
            times.append(task.plan.length / v.speed)
        assert 1.3 * max(times) <= scenario.run.timeout <= 2.0 * max(times), name
    direct = load_scenario(SCENARIOS / "radar_field_direct.toml")
    (v,) = direct.vehicles
    assert guidance.check_problem(vehicle_problem(v, direct.threats), v.plan.method) == expected["radar_field_direct"]
