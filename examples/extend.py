"""A planner, a guidance law and a meter added from outside, named in a scenario and flown on JSBSim.

Nothing in rosefly is edited: each is registered, then a scenario names the planner
(``[vehicles.plan] method``) and the law (``[run] guidance_law``); a registered meter runs in every
flight. Run from any folder: ``python examples/extend.py``; it writes ``logs/`` there.
"""

import math

import numpy as np

from rosefly import guidance
from rosefly.guidance.plan import polyline_plan
from rosefly.guidance.planners import PlannerEntry, register_planner
from rosefly.sim.flight import fly
from rosefly.sim.meters import MeterContext, SampleBlock, register_meter
from rosefly.sim.scenario import parse_scenario


def straight(problem) -> guidance.Plan:
    """A planner: the straight segment from start to goal."""
    return polyline_plan([problem.start, problem.goal], problem.threats, "straight")


def accepts(problem) -> str | None:
    """Which problems it solves: None, or the reason it cannot."""
    if problem.max_length is not None or problem.length is not None or problem.max_range is not None:
        return "the straight line holds no length or range constraint"
    return None


class AimLaw:
    """A guidance law: point the course over ground at the goal (rad clockwise from north)."""

    name = "aim"

    def __init__(self, plan: guidance.Plan) -> None:
        self.goal = plan.goal

    def __call__(self, state: guidance.LawState) -> guidance.CourseCommand:
        return guidance.CourseCommand(math.atan2(self.goal[0] - state.east, self.goal[1] - state.north), 0.0)


class GoalRangeMeter:
    """A meter: the ground range to the goal at every tick (a log column) and at the end (a report field)."""

    columns = ("goal_range",)

    def __init__(self, context: MeterContext) -> None:
        self.goal, self.last = context.goal, math.nan

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        ranges = np.hypot(block.east - self.goal[0], block.north - self.goal[1])
        if len(ranges):
            self.last = float(ranges[-1])
        return {"goal_range": ranges}

    def report(self) -> dict[str, float]:
        return {"final_goal_range": self.last}


register_planner(PlannerEntry("straight", accepts, straight))
guidance.register_law("aim", lambda plan: plan.method == "straight", lambda plan, turn_radius: AimLaw(plan))
register_meter(GoalRangeMeter)

SCENARIO = """
name = "extensions"
[world]
origin = { lat = 39.78, lon = -84.05 }
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "ov10"
aircraft = "OV10"
start = { east = 10000.0, north = 0.0 }
goal = { east = 7071.068, north = 7071.068 }
altitude = 2500.0
speed = 90.0
[vehicles.plan]
method = "straight"
[run]
guidance_law = "aim"
timeout = 200.0
"""

result = fly(parse_scenario(SCENARIO, source="examples/extend.py"), logs_dir="logs")
v = result.vehicles[0]
print(f"{v.name}: planned by {v.method}, flown by {v.guidance_law}: {v.status}, "
      f"ratio {v.ratio:.4f}, final goal range {v.extra['final_goal_range']:.1f} m")
assert (v.method, v.guidance_law, v.status) == ("straight", "aim", "arrived")
