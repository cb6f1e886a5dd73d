"""Flying a plan as an autopilot would: its exported waypoints followed by the L1 waypoint law.

``[run] guidance_law = "waypoints"`` flies each vehicle's plan the way a ground station would send
it to ArduPilot or PX4: the plan decimated exactly as ``rosefly export`` decimates it
(:func:`.decimation.decimate`, at most :data:`.decimation.DEFAULT_MAX_WAYPOINTS` waypoints, at the
vehicle's minimum turn radius), then flown leg by leg by
:class:`rosefly.guidance.laws.waypoint_law.WaypointLaw`. The realised over planned exposure of such a
flight, next to the path follower's (which flies the full plan), is what the autopilot costs.
"""

from __future__ import annotations

from rosefly.guidance.laws.waypoint_law import WaypointLaw
from rosefly.guidance.plan import Plan

from .decimation import DEFAULT_MAX_WAYPOINTS, decimate

__all__ = ["waypoint_law"]


def waypoint_law(plan: Plan, turn_radius: float, max_waypoints: int = DEFAULT_MAX_WAYPOINTS) -> WaypointLaw:
    """The L1 waypoint law flying ``plan``'s exported waypoints.

    Parameters
    ----------
    plan : Plan
        Any plan with a path; its threats weigh the decimation.
    turn_radius : float
        The vehicle's minimum turn radius, m (> 0): the decimation's corners and the law's turn limit.
    max_waypoints : int
        The export's waypoint budget.

    Returns
    -------
    WaypointLaw
    """
    waypoints = decimate(plan.path, plan.threats, max_waypoints=max_waypoints, turn_radius=turn_radius).waypoints
    return WaypointLaw(waypoints, turn_radius)
