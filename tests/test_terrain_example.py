"""The shipped terrain example (issue 24): scenarios/terrain_jacksboro_aware.toml and its blind twin.

Both files are planned the way ``rosefly plan`` and ``rosefly fly`` plan them (plan_scenario); the cheap
test scores the two plans with an independent ray test on a true sphere (tests/terrain_rays.py). The
acceptance test flies both on JSBSim and recomputes the masked exposure each received from its own MCAP
log with the same independent ray test at every logged sample: aware < blind by the measured factor.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rosefly.guidance.masking import resample_path
from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.missions import plan_scenario
from rosefly.sim.scenario import load_scenario

from terrain_rays import sphere_ray_visible

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
FILES = {mode: SCENARIOS / f"terrain_jacksboro_{mode}.toml" for mode in ("aware", "blind")}


def independent_masked_exposure(scenario, points: np.ndarray) -> tuple[float, float]:
    """Trapezoids of the seen rate over the 3D chords of ``points`` (east, north, up), every sample's
    visibility by the sphere ray test (not the planner's raster, not the meter's plane ray); and the
    fraction of samples seen."""
    (radar,) = scenario.threats
    position = (radar.east, radar.north, radar.up)
    seen = np.array([sphere_ray_visible(scenario.terrain.terrain, position, p, k=scenario.terrain.refraction,
                                        samples=600) for p in points])
    r = np.linalg.norm(points - position, axis=1)
    rate = np.where(seen, radar.power / r**radar.exponent, 0.0)
    chord = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return float(np.sum(0.5 * (rate[1:] + rate[:-1]) * chord)), float(seen.mean())


@pytest.fixture(scope="module")
def planned():
    out = {}
    for mode, path in FILES.items():
        scenario = load_scenario(path)
        (task,) = plan_scenario(scenario)
        out[mode] = scenario, task.plan
    return out


def test_the_twins_differ_only_in_how_they_plan(planned):
    aware, blind = planned["aware"][0], planned["blind"][0]
    assert aware.terrain.planning == "aware" and blind.terrain.planning == "blind"
    a_text = FILES["aware"].read_text(encoding="utf-8").replace("aware", "MODE")
    b_text = FILES["blind"].read_text(encoding="utf-8").replace("blind", "MODE")
    differing = [(x, y) for x, y in zip(a_text.splitlines(), b_text.splitlines()) if x != y]
    assert all("planning" in x or "#" in x for x, _ in differing), differing
    assert planned["aware"][1].method == "global" and planned["blind"][1].method == "constrained"


def test_the_aware_plan_goes_behind_the_ridge_and_the_blind_one_around_in_view(planned):
    (scenario, aware), (_, blind) = planned["aware"], planned["blind"]
    (radar,) = scenario.threats
    assert aware.path[:, 0].min() < radar.east - 9000.0  # west, beyond the fault ridge
    assert blind.path[:, 0].min() >= min(blind.start[0], blind.goal[0]) - 1.0  # east of the start-goal line
    z = scenario.terrain.terrain.elevation(aware.path[:, 0], aware.path[:, 1])
    assert np.nanmax(z) < scenario.vehicles[0].altitude - 50.0  # over the ridge with room to spare


def test_planned_masked_exposure_by_an_independent_ray_test(planned):
    altitude = planned["aware"][0].vehicles[0].altitude
    scores = {}
    for mode, (scenario, plan) in planned.items():
        points, _ = resample_path(plan.path, 250.0)
        scores[mode] = independent_masked_exposure(scenario, np.column_stack([points, np.full(len(points),
                                                                                               altitude)]))
    (aware, aware_seen), (blind, blind_seen) = scores["aware"], scores["blind"]
    # measured 8.6e-13 against 1.92e-12 (250 m samples: the trapezoid at the shadow's edges, ~1%)
    assert aware < blind / 2.0
    assert blind_seen == 1.0 and aware_seen < 0.6
    # the aware plan's own cost (raster visibility) agrees with the independent score
    assert planned["aware"][1].cost == pytest.approx(aware, rel=0.02)


@pytest.mark.accept  # two 692 s flights on JSBSim with the terrain meter and the sphere ray test: ~30 s of CPU
def test_flown_masked_exposure_recomputed_from_the_logs(planned, tmp_path):
    received = {}
    for mode, (scenario, plan) in planned.items():
        result = fly(scenario, logs_dir=tmp_path / mode)
        (v,) = result.vehicles
        assert v.status == "arrived"
        track = read_flight_log(result.log_path).vehicles["c172"]
        # rosefly fly flew the plan rosefly plan makes
        np.testing.assert_array_equal(track.plan.path, plan.path)
        st = track.states
        here = np.column_stack([st["east"], st["north"], st["up"]])
        received[mode], seen = independent_masked_exposure(scenario, here)
        # the exposure meter's own slant integral over the same track, counted through the visibility gate
        # (its ray on the plane, k R parabola; ECEF ranges) agrees: 1 % for the trapezoid at the shadow edges
        assert v.realised_slant == pytest.approx(received[mode], rel=0.01)
        assert v.extra["visible_fraction_0"] == pytest.approx(seen, abs=0.01)
    # measured 8.67e-13 (aware) against 1.908e-12 (blind): 2.20 times less
    assert received["aware"] < received["blind"] / 2.0


def test_aware_planning_with_a_mission_is_refused():
    from rosefly.sim.scenario import ScenarioError, parse_scenario

    text = FILES["aware"].read_text(encoding="utf-8")
    text = text.replace("[[vehicles]]", '[[threats]]\nkind = "radar"\neast = -5000.0\nnorth = 0.0\nup = 500.0\n'
                        "appears_within = 5000.0\n\n[[vehicles]]", 1)  # a pop-up radar: the re-planning mission
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "t.toml")
    assert info.value.field == "terrain.planning" and "plans over open ground" in info.value.reason
