"""A mission added from outside: its own table in the scenario file, its plans, its law and its meter.

Every vehicle must fly over a waypoint given in a ``[via]`` table. The mission is registered with
the table that declares it (a msgspec struct: checked like every other table), and turns a loaded
scenario into one :class:`~rosefly.sim.missions.VehicleTask` per vehicle. Run from any folder:
``python examples/custom_mission.py``; it writes ``logs/`` there.
"""

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np

from rosefly import guidance
from rosefly.guidance.laws import PathFollowerLaw
from rosefly.guidance.plan import polyline_plan
from rosefly.sim.file_schema import FileStruct, number
from rosefly.sim.flight import fly
from rosefly.sim.meters import MeterContext, SampleBlock
from rosefly.sim.missions import VehicleTask, plan_scenario, register_mission
from rosefly.sim.scenario import parse_scenario


class ViaTable(FileStruct, kw_only=True):
    """The [via] table: a waypoint every vehicle flies over on its way to its goal."""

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
    """The mission: straight legs start -> waypoint -> goal, flown by a path follower."""

    waypoint: tuple[float, float]
    name = "via"
    plans_own_paths = True

    def plan(self, scenario) -> tuple[VehicleTask, ...]:
        return tuple(VehicleTask(polyline_plan([v.start, self.waypoint, v.goal], scenario.threats, "via-waypoint"),
                                 laws={"feedback": self._law},
                                 meters=(lambda c, w=self.waypoint: WaypointMeter(c, w),))
                     for v in scenario.vehicles)

    @staticmethod
    def _law(plan: guidance.Plan, turn_radius: float) -> PathFollowerLaw:
        return PathFollowerLaw(plan, approach_distance=max(turn_radius, 100.0))


register_mission("via", ViaTable, lambda table, scenario: ViaWaypoint((table.east, table.north)))

SCENARIO = """
name = "via_waypoint"
[world]
origin = { lat = 39.78, lon = -84.05 }
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "c172"
aircraft = "c172x"
start = { east = 10000.0, north = 0.0 }
goal = { east = 7071.068, north = 7071.068 }
altitude = 1800.0
speed = 52.0
[run]
timeout = 300.0
[via]
east = 6000.0
north = 4000.0
"""

scenario = parse_scenario(SCENARIO, source="examples/custom_mission.py")
(task,) = plan_scenario(scenario)                      # what `rosefly plan` prints and `fly` flies
print(f"planned: {task.plan.method}, {task.plan.length:.0f} m through the waypoint")
result = fly(scenario, logs_dir="logs")
v = result.vehicles[0]
print(f"{v.name}: {v.status}, passed {v.extra['waypoint_miss']:.1f} m from the waypoint")
# The path follower cuts the corner by about a turn radius (477 m at 52 m/s and 30 deg of bank):
# observed 568 m, against 2.17 km for the straight line that ignores the waypoint.
assert v.status == "arrived" and v.extra["waypoint_miss"] < 700.0
