"""A scenario's vehicles as routes: decimated waypoints in latitude and longitude, with their altitude.

Every waypoint format takes its waypoints from :func:`scenario_routes`: each vehicle's plan
(:func:`rosefly.sim.missions.plan.plan_scenario`) decimated by :func:`.decimation.decimate` at the
vehicle's minimum turn radius (:func:`rosefly.aircraft.turn_limits` at its speed and bank), and
projected to latitude and longitude through the scenario's planning plane
(:class:`rosefly.aircraft.geodesy.MapProjection` about ``world.origin``).

Heights: rosefly's sea level is the WGS84 ellipsoid (JSBSim's), and a vehicle flies at its
``altitude`` above it. Formats that ask for altitude above mean sea level receive that number as it
is (rosefly has no geoid model: the difference, the geoid undulation, up to about 100 m, is not applied).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rosefly.aircraft.geodesy import MapProjection
from rosefly.aircraft.limits import turn_limits
from rosefly.guidance.threats import Threat

from ..missions.plan import plan_scenario
from ..scenario.model import Scenario, ScenarioError
from .decimation import DEFAULT_MAX_WAYPOINTS, Decimation, decimate

__all__ = ["Route", "scenario_routes", "geodetic", "threat_kind"]


@dataclass(frozen=True)
class Route:
    """One vehicle's exported waypoints.

    Attributes
    ----------
    vehicle : str
    latitude, longitude : numpy.ndarray, shape (M,)
        Of the waypoints, deg (start first, goal last).
    altitude : float
        Above sea level (the WGS84 ellipsoid), m.
    speed : float
        True airspeed, m/s.
    decimation : Decimation
        The waypoints in east/north and how they were chosen.
    plan_latitude, plan_longitude : numpy.ndarray, shape (N,)
        The full plan's vertices, deg.
    """

    vehicle: str
    latitude: np.ndarray
    longitude: np.ndarray
    altitude: float
    speed: float
    decimation: Decimation
    plan_latitude: np.ndarray
    plan_longitude: np.ndarray


def geodetic(projection: MapProjection, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Latitudes and longitudes (deg) of east/north points (m, shape (N, 2)) of the planning plane."""
    out = np.array([projection.inverse(float(e), float(n))[:2] for e, n in np.asarray(points, dtype=float)])
    return out[:, 0], out[:, 1]


def threat_kind(threat: Threat) -> str:
    """``"radar"`` or ``"passive"``: the threat's kind as scenario files name it."""
    return str(getattr(threat, "kind", type(threat).__name__.lower()))


def scenario_routes(scenario: Scenario, max_waypoints: int = DEFAULT_MAX_WAYPOINTS,
                    vehicles: Sequence[str] | None = None) -> tuple[Route, ...]:
    """Every (or the named) vehicle's route: its plan decimated at its turn radius, in degrees.

    Parameters
    ----------
    scenario : Scenario
    max_waypoints : int
        The waypoint budget of each route (start and goal included).
    vehicles : sequence of str, optional
        Names of the vehicles to export, in scenario order; None: all.

    Raises
    ------
    ScenarioError
        A name that is not one of the scenario's vehicles (``field`` ``"vehicles"``).
    """
    names = [v.name for v in scenario.vehicles]
    wanted = names if vehicles is None else list(vehicles)
    unknown = [n for n in wanted if n not in names]
    if unknown:
        raise ScenarioError(scenario.source, "vehicles", f"no vehicle named {', '.join(map(repr, unknown))}; "
                            f"the scenario's vehicles: {', '.join(names)}")
    projection = MapProjection(scenario.origin_lat, scenario.origin_lon)
    routes = []
    for spec, task in zip(scenario.vehicles, plan_scenario(scenario)):
        if spec.name not in wanted:
            continue
        radius = turn_limits(spec.speed, spec.max_bank).min_turn_radius
        d = decimate(task.plan.path, scenario.threats, max_waypoints=max_waypoints, turn_radius=radius)
        lat, lon = geodetic(projection, d.waypoints)
        plan_lat, plan_lon = geodetic(projection, task.plan.path)
        routes.append(Route(spec.name, lat, lon, spec.altitude, spec.speed, d, plan_lat, plan_lon))
    return tuple(routes)
