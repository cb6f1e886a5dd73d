"""The path follower's bounded closest-point search against an exhaustive one, on tracks flown on JSBSim.

In a flight the follower searches only a few segments about its last closest point, as far as
the vehicle can have moved since (``search_reach``). Here the polyline plans are flown, and at
every logged tick the closest point of the whole path is found by brute force (every segment,
NumPy): the flight's follower must have found the same point, hence commanded the same course.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.aircraft import turn_limits
from rosefly.guidance.laws import FOLLOWER
from rosefly.guidance.laws.path_follower import search_reach
from rosefly.sim.flight import fly
from rosefly.sim.missions import plan_scenario
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
POLYLINES = ["radar_exact_length", "radar_130_max_range"]  # constrained (17 km), keep-in (55 km)


def _exhaustive(path: np.ndarray, arc: np.ndarray, east: float, north: float) -> tuple[float, float]:
    """Arc length (m) and distance (m) of the closest point of the whole polyline, by brute force."""
    a, b = path[:-1], path[1:]
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", np.array([east, north]) - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    foot = a + t[:, None] * d
    dist = np.hypot(foot[:, 0] - east, foot[:, 1] - north)
    i = int(np.argmin(dist))
    return float(arc[i] + t[i] * (arc[i + 1] - arc[i])), float(dist[i])


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    logs = tmp_path_factory.mktemp("follower")
    out = {}
    for name in POLYLINES:
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        result = fly(scenario, logs_dir=logs)
        assert result.vehicles[0].guidance_law == FOLLOWER
        out[name] = (scenario, plan_scenario(scenario)[0].plan, read_flight_log(result.log_path))
    return out


@pytest.mark.parametrize("name", POLYLINES)
def test_the_bounded_search_finds_the_closest_point_of_the_whole_path(flown, name):
    scenario, plan, log = flown[name]
    spec = scenario.vehicles[0]
    (track,) = log.vehicles.values()
    states = track.states
    east, north, logged_course = states["east"], states["north"], states["course_command"]
    radius = turn_limits(spec.speed, spec.max_bank).min_turn_radius
    law = guidance.build_law(plan, scenario.run.guidance_law, turn_radius=radius)  # as the flight built it
    reference = guidance.build_law(plan, scenario.run.guidance_law, turn_radius=radius).follower
    path, arc = np.asarray(plan.path), np.asarray(plan.arc_length)
    segments = np.diff(arc)
    scanned = []
    for k, (e, n) in enumerate(zip(east, north)):
        if k:  # the window the law searches at this tick: segments within its reach of its last point
            reach = search_reach(float(np.hypot(e - east[k - 1], n - north[k - 1])), law.cross_track,
                                 law.follower.max_curvature)
            scanned.append(len(arc) if reach is None else int(np.count_nonzero(np.abs(arc - law.along) <= reach)))
        command = law(guidance.LawState(float(e), float(n), 0.0, 0.0, 0.0))
        along, distance = _exhaustive(path, arc, float(e), float(n))
        # the same point: along within the rounding of the arc length, at the same distance
        assert law.along == pytest.approx(along, abs=1e-6), f"tick {k}"
        found = np.hypot(*(plan.point_at(law.along) - (e, n)))
        assert found == pytest.approx(distance, abs=1e-6), f"tick {k}"
        # the flight's command, bit for bit: its follower found that same point too
        assert command.course == logged_course[k], f"tick {k}"
        # and so does the follower with its whole window about the exhaustive point
        assert reference(float(e), float(n), along).course == command.course
    # what the bound saves: the window of 2000 m either side held hundreds of segments
    print(f"{name}: path vertices within the reach per tick: median {np.median(scanned)}, max {max(scanned)}, whole window "
          f"{sum(s == len(arc) for s in scanned)} of {len(scanned)} ticks; {len(arc) - 1} segments")
    assert np.median(scanned) <= 12, np.median(scanned)
    assert 2 * 2000.0 / np.median(segments) > 10 * np.median(scanned)
