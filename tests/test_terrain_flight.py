"""The terrain masking meter in a real JSBSim flight over the Jacksboro DEM, recomputed from its own MCAP
log by an independent ray test; the [terrain] table's fields and refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.meters import NullMeter, TerrainMeter, build_meters
from rosefly.sim.flight import meter_context
from rosefly.sim.missions import plan_scenario
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

from terrain_rays import sphere_ray_visible

HERE = Path(__file__).resolve().parent
JACKSBORO = HERE / "data" / "terrain_jacksboro.toml"
SYMMETRIC = HERE.parent / "scenarios" / "radar_symmetric.toml"


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    scenario = load_scenario(JACKSBORO)
    result = fly(scenario, logs_dir=tmp_path_factory.mktemp("terrain"))
    return scenario, result, read_flight_log(result.log_path).vehicles["c172"].states


def test_the_radar_stands_on_its_mast_above_the_terrain():
    scenario = load_scenario(JACKSBORO)
    (radar,) = scenario.threats
    ground = float(scenario.terrain.terrain.elevation(radar.east, radar.north))
    assert radar.up == pytest.approx(ground + 10.0, abs=1e-9)
    assert scenario.terrain.refraction == pytest.approx(4.0 / 3.0) and scenario.terrain.min_clearance == 150.0


def test_visibility_at_every_sample_agrees_with_an_independent_ray_test(flown):
    scenario, result, st = flown
    (radar,) = scenario.threats
    terrain = scenario.terrain.terrain
    here = np.column_stack([st["east"], st["north"], st["up"]])
    independent = np.array([sphere_ray_visible(terrain, (radar.east, radar.north, radar.up), p) for p in here])
    logged = st["visible_0"] == 1.0
    assert set(np.unique(st["visible_0"])) <= {0.0, 1.0}
    # the two tests sample the rays differently (every half cell on the plane; 2000 points on the sphere's
    # chord): they could differ only on a ray grazing a crest within centimetres; on this flight they never do
    np.testing.assert_array_equal(logged, independent)
    (v,) = result.vehicles
    assert v.extra["visible_fraction_0"] == pytest.approx(logged.mean(), abs=1e-15)
    assert 0.3 < logged.mean() < 0.7  # the hills hide part of the crossing, not all of it
    changes = np.count_nonzero(np.diff(logged.astype(int)))
    assert changes >= 1  # at least one stretch seen and one hidden


def test_masked_exposure_is_the_trapezoid_of_the_seen_rate_along_the_3d_track(flown):
    scenario, result, st = flown
    (radar,) = scenario.threats
    here = np.column_stack([st["east"], st["north"], st["up"]])
    r = np.linalg.norm(here - [radar.east, radar.north, radar.up], axis=1)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(here, axis=0), axis=1))])
    rate = radar.power / r**4
    (v,) = result.vehicles
    # the same trapezoids summed in another order: rounding only
    assert v.extra["masked_exposure"] == pytest.approx(np.trapezoid(st["visible_0"] * rate, s), rel=1e-12)
    assert v.extra["unmasked_exposure"] == pytest.approx(np.trapezoid(rate, s), rel=1e-12)
    assert st["masked_exposure"][-1] == v.extra["masked_exposure"]
    assert np.all(np.diff(st["masked_exposure"]) >= 0.0)
    hidden = st["visible_0"] == 0.0
    assert np.all(np.diff(st["masked_exposure"])[hidden[1:] & hidden[:-1]] == 0.0)  # nothing while hidden
    # the unmasked integral on the plane with geodetic heights against the ECEF slant exposure of the
    # exposure meter: the Earth's curvature lifts the track by at most d^2 / 2R = 30 m at 20 km (1000 m up)
    assert v.extra["unmasked_exposure"] == pytest.approx(v.realised_slant, rel=0.05)
    assert 0.3 < v.extra["masked_exposure"] / v.extra["unmasked_exposure"] < 0.8


def test_ground_clearance_is_the_height_above_the_terrain(flown):
    scenario, result, st = flown
    terrain = scenario.terrain.terrain
    np.testing.assert_allclose(st["ground_clearance"], st["up"] - terrain.elevation(st["east"], st["north"]),
                               rtol=0, atol=1e-9)
    (v,) = result.vehicles
    assert v.extra["min_ground_clearance"] == pytest.approx(st["ground_clearance"].min(), abs=1e-12)
    assert v.extra["min_ground_clearance"] > 150.0  # the c172x holds 1000 m; the hills under it stay below 826 m
    assert v.status == "arrived"


def test_without_terrain_the_meter_is_a_null_meter():
    scenario = load_scenario(SYMMETRIC)
    (task,) = plan_scenario(scenario)
    meters = build_meters(meter_context(scenario, 0, task.plan))
    assert any(isinstance(m, NullMeter) for m in meters) and not any(isinstance(m, TerrainMeter) for m in meters)
    with_terrain = load_scenario(JACKSBORO)
    (task,) = plan_scenario(with_terrain)
    assert any(isinstance(m, TerrainMeter) for m in build_meters(meter_context(with_terrain, 0, task.plan)))


def _edited(old: str, new: str) -> str:
    text = JACKSBORO.read_text(encoding="utf-8")
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("old, new, field, reason", [
    ('source = "jacksboro"', 'source = "alps"', "terrain.source", "neither a sample nor an elevation file; allowed: "
     "'jacksboro' or a file ending .npz, .tif, .tiff"),
    ('source = "jacksboro"', 'source = "missing.npz"', "terrain.source", "no such elevation file"),
    ("refraction = 1.3333333333333333", "refraction = 0.0", "terrain.refraction", "allowed: a number in (0, 100]"),
    ("altitude = 1000.0", "altitude = 700.0", "vehicles[0].altitude", "allowed: at least"),
    ('start = { east = -6000.0, north = 3000.0 }', 'start = { east = -60000.0, north = 3000.0 }',
     "vehicles[0].start", "lies beyond the terrain 'jacksboro'"),
    ("above_ground = 10.0", "above_ground = 10.0\nup = 500.0", "threats[0].above_ground", "one of up"),
    ("north = -11000.0", "north = -40000.0", "threats[0]", "lies beyond the terrain"),
])
def test_refusals_name_the_field_and_what_is_allowed(old, new, field, reason):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_edited(old, new), "t.toml", path=JACKSBORO)
    assert info.value.field == field and info.value.source == "t.toml"
    assert reason in info.value.reason, info.value.reason


def test_above_ground_needs_a_terrain_table():
    text = SYMMETRIC.read_text(encoding="utf-8").replace('kind = "radar"', 'kind = "radar"\nabove_ground = 5.0', 1)
    with pytest.raises(ScenarioError, match=r"threats\[0\].above_ground: a height above the terrain needs a "
                                            r"\[terrain\] table"):
        parse_scenario(text, "s.toml")
