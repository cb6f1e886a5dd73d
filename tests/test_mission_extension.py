"""A new mission added from outside, without editing the core: its own table in the scenario file, its
plans, its law and its meter, planned by `rosefly plan`, flown on the real JSBSim by `rosefly fly`."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
import pytest

from rosefly import guidance
from rosefly.guidance.laws import PathFollowerLaw
from rosefly.guidance.plan import polyline_plan
from rosefly.sim.cli import main
from rosefly.sim.file_schema import FileStruct, number
from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.meters import MeterContext, SampleBlock, meter_factories
from rosefly.sim.missions import VehicleTask, plan_scenario, register_mission, unregister_mission
from rosefly.sim.scenario import ScenarioError, parse_scenario

WAYPOINT = (6000.0, 4000.0)

SCENARIO = f"""
name = "via_waypoint"
[world]
origin = {{ lat = 39.78, lon = -84.05 }}
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "c172"
aircraft = "c172x"
start = {{ east = 10000.0, north = 0.0 }}
goal = {{ east = 7071.068, north = 7071.068 }}
altitude = 1800.0
speed = 52.0
[run]
timeout = 300.0
[via]
east = {WAYPOINT[0]}
north = {WAYPOINT[1]}
"""
"""A C172 that must pass over a waypoint 4.5 km from its start on the way to its goal (about 160 s); the
straight line from start to goal passes 2.17 km from the waypoint."""


# --- the mission, as a user would write it -------------------------------------------------------

class ViaTable(FileStruct, kw_only=True):
    """A waypoint every vehicle flies over on its way to its goal."""

    east: Annotated[float, number("m", "East of the waypoint", ge=-1e6, le=1e6)]
    north: Annotated[float, number("m", "North of the waypoint", ge=-1e6, le=1e6)]


class WaypointMeter:
    """Closest approach to the waypoint (a report field) and the range to it at every tick (a column)."""

    columns = ("waypoint_range",)

    def __init__(self, context: MeterContext, waypoint: tuple[float, float]) -> None:
        self.waypoint, self.closest = waypoint, math.inf

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        ranges = np.hypot(block.east - self.waypoint[0], block.north - self.waypoint[1])
        self.closest = float(np.fmin.reduce(ranges, initial=self.closest))
        return {"waypoint_range": ranges}

    def report(self) -> dict[str, float]:
        return {"waypoint_miss": self.closest}


@dataclass(frozen=True)
class ViaWaypoint:
    """Every vehicle: the straight legs start -> waypoint -> goal, flown by a path follower of its own."""

    waypoint: tuple[float, float]
    name = "via"
    plans_own_paths = True

    def plan(self, scenario) -> tuple[VehicleTask, ...]:
        tasks = []
        for v in scenario.vehicles:
            path = [v.start, self.waypoint, v.goal]
            plan = polyline_plan(path, scenario.threats, "via-waypoint")
            tasks.append(VehicleTask(plan, laws={"feedback": self._law},
                                     meters=(lambda c, w=self.waypoint: WaypointMeter(c, w),)))
        return tuple(tasks)

    @staticmethod
    def _law(plan: guidance.Plan, turn_radius: float) -> PathFollowerLaw:
        return PathFollowerLaw(plan, approach_distance=max(turn_radius, 100.0))


def _build(table: ViaTable, scenario) -> ViaWaypoint:
    return ViaWaypoint((table.east, table.north))


def test_without_the_registration_the_table_is_an_unknown_key():
    with pytest.raises(ScenarioError) as info:
        parse_scenario(SCENARIO, source="via (test)")
    assert info.value.field == "via" and info.value.reason.startswith("unknown key 'via'")
    # (first in the file: the module-scoped registration below lasts to the end of the module)


@pytest.fixture(scope="module")
def registered():
    register_mission("via", ViaTable, _build)
    try:
        yield
    finally:
        unregister_mission("via")


@pytest.fixture(scope="module")
def flown(registered, tmp_path_factory):
    scenario = parse_scenario(SCENARIO, source="via (test)")
    return scenario, fly(scenario, logs_dir=tmp_path_factory.mktemp("via"))


def test_the_table_makes_the_mission_and_plan_scenario_plans_it(registered):
    scenario = parse_scenario(SCENARIO, source="via (test)")
    assert isinstance(scenario.mission, ViaWaypoint) and scenario.mission.waypoint == WAYPOINT
    (task,) = plan_scenario(scenario)
    assert task.plan.method == "via-waypoint"
    legs = math.dist((10000.0, 0.0), WAYPOINT) + math.dist(WAYPOINT, (7071.068, 7071.068))
    assert task.plan.length == pytest.approx(legs, rel=1e-12, abs=0.0)  # two straight legs, summed in floats


def test_the_mission_flies_over_the_waypoint_with_its_law_and_meter(flown):
    scenario, result = flown
    (v,) = result.vehicles
    assert (v.method, v.status) == ("via-waypoint", "arrived")
    states = read_flight_log(result.log_path).vehicles["c172"].states
    ranges = np.hypot(states["east"] - WAYPOINT[0], states["north"] - WAYPOINT[1])
    np.testing.assert_allclose(states["waypoint_range"], ranges, rtol=4e-16, atol=0.0)  # hypot, to the last bit
    assert v.extra["waypoint_miss"] == float(ranges.min())
    # The follower cuts the 64 deg corner: it starts its turn about one approach distance (the turn
    # radius at 52 m/s and 30 deg bank, 477 m) before the corner and flies the turn at that radius;
    # observed 568 m inside it, against 2.17 km for a plan that ignored the waypoint.
    assert v.extra["waypoint_miss"] < 700.0
    assert v.flown_length > math.dist((10000.0, 0.0), (7071.068, 7071.068)) + 500.0
    # the mission registered nothing: the meter came with the task
    assert not any(isinstance(f, type) and f is WaypointMeter for f in meter_factories())


def test_rosefly_plan_prints_the_missions_plan(registered, tmp_path, capsys):
    path = tmp_path / "via_waypoint.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    assert main(["plan", str(path), "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    (task,) = plan_scenario(parse_scenario(SCENARIO, source=str(path)))
    assert (row["method"], row["length"], row["cost"]) == ("via-waypoint", task.plan.length, task.plan.cost)


def test_its_table_is_checked_like_the_core_tables(registered):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(SCENARIO.replace("north = 4000.0", "north = 4000.0\nup = 1.0"), source="via (test)")
    assert info.value.field == "via.up" and info.value.reason.startswith("unknown key 'up'; allowed keys here: east, north")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(SCENARIO.replace("north = 4000.0", 'north = "far"'), source="via (test)")
    assert info.value.field == "via.north" and info.value.reason.endswith("got string 'far'")
    looks = ("[classification]\ntarget = { east = 0.0, north = 30000.0, a = 5.0, b = 10.0 }\n"
             "look_range = 300.0\nfootprint_radius = 150.0\n")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(SCENARIO + looks, source="via (test)")
    assert info.value.reason.startswith("the file declares two missions, [classification] and [via]")


def test_a_taken_or_malformed_table_name_is_refused():
    with pytest.raises(ValueError, match=r"^\[run\] is already a table of the scenario format"):
        register_mission("run", ViaTable, _build)
    with pytest.raises(ValueError, match="lower-case identifier"):
        register_mission("Via-Point", ViaTable, _build)
    with pytest.raises(TypeError, match="FileStruct subclass"):
        register_mission("via2", dict, _build)
