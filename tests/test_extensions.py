"""The extension points, used without editing the core: a planner, a guidance law and a meter registered
from outside, named in a scenario file and flown on the real JSBSim."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rosefly import guidance
from rosefly.guidance.plan import polyline_plan
from rosefly.guidance.planners import PlannerEntry, register_planner, unregister_planner
from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.schema import STATE_FIELDS
from rosefly.sim.logs.summary import RunSummary, ScenarioRecord, read_summary, write_summary
from rosefly.sim.meters import MeterContext, SampleBlock, register_meter, unregister_meter
from rosefly.sim.scenario import parse_scenario

GOAL = (7071.068, 7071.068)

SCENARIO = f"""
name = "extensions"
[world]
origin = {{ lat = 39.78, lon = -84.05 }}
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "ov10"
aircraft = "OV10"
start = {{ east = 10000.0, north = 0.0 }}
goal = {{ east = {GOAL[0]}, north = {GOAL[1]} }}
altitude = 2500.0
speed = 90.0
[vehicles.plan]
method = "straight"
[run]
guidance_law = "aim"
timeout = 200.0
"""
"""An OV10 flying the straight line to a goal 7.65 km away, 45 deg round a radar (about 85 s)."""


# --- the extensions, as a user would write them ------------------------------------------------

def _straight(problem) -> guidance.Plan:
    """The straight segment from start to goal."""
    return polyline_plan([problem.start, problem.goal], problem.threats, "straight")


def _unconstrained(problem) -> str | None:
    if problem.max_length is not None or problem.length is not None or problem.max_range is not None:
        return "the straight line holds no length or range constraint"
    return None


class AimLaw:
    """Points the course at the goal (no curvature feed-forward)."""

    name = "aim"

    def __init__(self, plan: guidance.Plan) -> None:
        self.goal = plan.goal

    def __call__(self, state: guidance.LawState) -> guidance.CourseCommand:
        return guidance.CourseCommand(math.atan2(self.goal[0] - state.east, self.goal[1] - state.north), 0.0)


class GoalRangeMeter:
    """Ground range to the goal at every tick (a log column) and at the last tick (a report field)."""

    columns = ("goal_range",)

    def __init__(self, context: MeterContext) -> None:
        self.goal = context.goal
        self.last = math.nan

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        ranges = np.hypot(block.east - self.goal[0], block.north - self.goal[1])
        if len(ranges):
            self.last = float(ranges[-1])
        return {"goal_range": ranges}

    def report(self) -> dict[str, float]:
        return {"final_goal_range": self.last}


@pytest.fixture(scope="module")
def extended(tmp_path_factory):
    """The scenario flown with the planner, law and meter registered; all three removed afterwards."""
    register_planner(PlannerEntry("straight", _unconstrained, _straight))
    guidance.register_law("aim", lambda plan: plan.method == "straight", lambda plan, _: AimLaw(plan))
    register_meter(GoalRangeMeter)
    try:
        scenario = parse_scenario(SCENARIO, source="extensions (test)")
        result = fly(scenario, logs_dir=tmp_path_factory.mktemp("extensions"))
    finally:
        unregister_meter(GoalRangeMeter)
        guidance.unregister_law("aim")
        unregister_planner("straight")
    return scenario, result


def test_the_registered_planner_and_law_fly_the_scenario(extended):
    _, result = extended
    (v,) = result.vehicles
    assert (v.method, v.guidance_law, v.status) == ("straight", "aim", "arrived")
    # the straight line: planned length the distance, flown within 1 % of it (observed +0.06 %)
    assert v.planned_length == pytest.approx(math.dist((10000.0, 0.0), GOAL), rel=1e-12, abs=0.0)
    assert v.flown_length == pytest.approx(v.planned_length, rel=1e-2, abs=0.0)
    log = read_flight_log(result.log_path)
    assert log.vehicles["ov10"].plan.method == "straight"
    assert np.allclose(log.vehicles["ov10"].plan.path, [(10000.0, 0.0), GOAL])


def test_the_registered_meter_logs_its_column_and_reports_its_field(extended):
    _, result = extended
    (v,) = result.vehicles
    states = read_flight_log(result.log_path).vehicles["ov10"].states
    assert tuple(states) == STATE_FIELDS + ("goal_range",)  # the built-in columns unchanged, then the meter's
    expected = np.array([math.hypot(e - GOAL[0], n - GOAL[1]) for e, n in zip(states["east"], states["north"])])
    # the meter's NumPy hypot and math.hypot may differ in the last bit (observed 1.3e-16 on 3 of 427)
    np.testing.assert_allclose(states["goal_range"], expected, rtol=4e-16, atol=0.0)
    assert v.extra == {"final_goal_range": float(expected[-1])}
    assert expected[-1] < 150.0 and v.miss_distance <= expected[-1]  # it stopped past its closest approach
    assert list(v.to_dict())[-1] == "final_goal_range"


def test_the_meters_field_goes_through_the_run_summary(extended, tmp_path):
    _, result = extended
    summary = RunSummary(scenarios=(ScenarioRecord(file="extensions.toml", scenario="extensions",
                                                   vehicles=result.vehicles, log=str(result.log_path)),))
    json_path, csv_path = write_summary(summary, tmp_path)
    (vehicle,) = json.loads(json_path.read_text())["scenarios"][0]["vehicles"]
    assert vehicle["final_goal_range"] == result.vehicles[0].extra["final_goal_range"]
    assert csv_path.read_text().splitlines()[0].endswith(",final_goal_range")
    assert read_summary(json_path).scenarios[0].vehicles == result.vehicles


def test_without_the_registrations_the_core_is_as_it_was(extended, tmp_path):
    from rosefly.sim.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="straight"):  # the planner is gone: the file names an unknown method
        parse_scenario(SCENARIO, source="extensions (test)")
    assert "aim" not in guidance.LAW_NAMES and "straight" not in guidance.METHODS
