"""Terrain masking in a real JSBSim flight (the visibility gate and the exposure meter behind it) over the Jacksboro DEM, recomputed from its own MCAP
log by an independent ray test; the [terrain] table's fields and refusals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.flight import fly
from rosefly.sim.logs.status import Status
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.meters import NullMeter, Visibility, VisibilityMeter, build_meters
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


def _chord_exposure(a: np.ndarray, b: np.ndarray, threat) -> np.ndarray:
    """Each chord's planar exposure by 8-point Gauss-Legendre quadrature (independent of guidance.exposure)."""
    nodes, weights = np.polynomial.legendre.leggauss(8)
    nodes, weights = 0.5 * (nodes + 1.0), 0.5 * weights
    points = a[:, None, :] + nodes[None, :, None] * (b - a)[:, None, :]
    r2 = np.sum((points - [threat.east, threat.north]) ** 2, axis=-1)
    return np.hypot(*(b - a).T) * np.sum(weights * threat.power / r2 ** (threat.exponent // 2), axis=1)


def test_the_exposure_meter_counts_nothing_while_the_terrain_hides_the_vehicle(flown):
    scenario, result, st = flown
    (radar,) = scenario.threats
    seen = st["visible_0"]
    ground = np.column_stack([st["east"], st["north"]])
    # the logged rate: the radar's planar rate where it sees the vehicle, zero where the terrain hides it
    rate = radar.power / np.sum((ground - [radar.east, radar.north]) ** 2, axis=1) ** 2
    np.testing.assert_allclose(st["exposure_rate"], seen * rate, rtol=1e-12, atol=0)
    # the planar exposure: every chord's integral weighted by the mean visibility of its ends, recomputed
    # by quadrature (8 Gauss points on chords of 10 m, 2 to 22 km from the radar: 1e-12 relative)
    chords = _chord_exposure(ground[:-1], ground[1:], radar) * 0.5 * (seen[:-1] + seen[1:])
    expected = np.concatenate([[0.0], np.cumsum(chords)])
    np.testing.assert_allclose(st["exposure_planar"], expected, rtol=1e-9, atol=1e-30)
    hidden = seen == 0.0
    step = np.diff(st["exposure_planar"])
    assert np.all(step[hidden[1:] & hidden[:-1]] == 0.0) and np.all(step >= 0.0)  # nothing while hidden
    (v,) = result.vehicles
    assert v.realised_planar == st["exposure_planar"][-1]
    # against the whole crossing seen: the terrain hid about half the exposure (the hidden stretch is the
    # near half of the track: more than its share)
    unmasked = float(np.sum(_chord_exposure(ground[:-1], ground[1:], radar)))
    assert 0.2 < v.realised_planar / unmasked < 0.8, v.realised_planar / unmasked
    # the slant and time exposures are the trapezoids of the gated rates: also zero over hidden stretches
    assert np.all(np.diff(st["exposure_slant"])[hidden[1:] & hidden[:-1]] == 0.0)
    assert v.realised_slant == pytest.approx(v.realised_planar, rel=0.05)  # 1000 m up at 2-22 km: cos^4 of slant


def test_ground_clearance_is_the_height_above_the_terrain(flown):
    scenario, result, st = flown
    terrain = scenario.terrain.terrain
    np.testing.assert_allclose(st["ground_clearance"], st["up"] - terrain.elevation(st["east"], st["north"]),
                               rtol=0, atol=1e-9)
    (v,) = result.vehicles
    assert v.extra["min_ground_clearance"] == pytest.approx(st["ground_clearance"].min(), abs=1e-12)
    assert v.extra["min_ground_clearance"] > 150.0  # the c172x holds 1000 m; the hills under it stay below 826 m
    assert v.status == "arrived"


def test_without_terrain_or_pop_up_there_is_no_gate_and_no_visibility_meter():
    scenario = load_scenario(SYMMETRIC)
    (task,) = plan_scenario(scenario)
    context = meter_context(scenario, 0, task.plan)
    meters = build_meters(context)
    assert context.visibility is None
    assert any(isinstance(m, NullMeter) for m in meters) and not any(isinstance(m, VisibilityMeter) for m in meters)
    with_terrain = load_scenario(JACKSBORO)
    (task,) = plan_scenario(with_terrain)
    context = meter_context(with_terrain, 0, task.plan)
    assert isinstance(context.visibility, Visibility)
    assert any(isinstance(m, VisibilityMeter) for m in build_meters(context))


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


def test_the_detection_meter_sees_through_the_same_gate(tmp_path):
    # the Jacksboro crossing with a detector on the radar (a scan every 10 s): a scan while the terrain hides
    # the vehicle detects nothing, and the signature-weighted exposure grows only while the radar sees it
    text = _edited("above_ground = 10.0", 'above_ground = 10.0\ndetection = { snr_db = 10.0, range_ref = 15000.0, '
                   'pfa = 1e-6, model = "swerling1", scan_period = 10.0 }')
    scenario = parse_scenario(text, "t.toml", path=JACKSBORO)
    result = fly(scenario, logs_dir=tmp_path)
    st = read_flight_log(result.log_path).vehicles["c172"].states
    seen = st["visible_0"] == 1.0
    scans = ~np.isnan(st["pd_0"])
    assert np.count_nonzero(scans & ~seen) >= 5 and np.count_nonzero(scans & seen) >= 5
    assert np.all(st["pd_0"][scans & ~seen] == 0.0) and np.all(st["pd_0"][scans & seen] > 0.0)
    hidden = ~seen
    assert np.all(np.diff(st["signature_exposure"])[hidden[1:] & hidden[:-1]] == 0.0)
    # the cumulative probability: 1 - prod(1 - Pd) over the scans seen (the hidden ones add nothing)
    expected = 1.0 - np.prod(1.0 - st["pd_0"][scans & seen])
    assert result.vehicles[0].extra["detection_probability"] == pytest.approx(expected, rel=1e-12)


def test_the_screened_gate_is_the_full_ray_test_at_every_tick(flown):
    # the raster screens the ray test: on the logged track, with the switch-on of every tick, the screened
    # gate and the gate that ray-tests every tick agree at every tick, and the screen spared most rays
    from rosefly.sim.meters import SampleBlock

    scenario, _, st = flown
    terrain, k = scenario.terrain.terrain, scenario.terrain.refraction
    # the track lowered and raised through the shadow edges too (every third tick of it): 200 m below, 400 m above
    rows = [np.asarray(st[c]) for c in ("time", "east", "north", "up")]
    for lift in (0.0, -200.0, 400.0):
        every = 1 if lift == 0.0 else 3
        block = SampleBlock(time=rows[0][::every], east=rows[1][::every], north=rows[2][::every],
                            up=rows[3][::every] + lift)
        screened = Visibility(scenario.threats, terrain, k, screen=True)
        full = Visibility(scenario.threats, terrain, k, screen=False)
        np.testing.assert_array_equal(screened.seen(block), full.seen(block))
        assert full.ray_tested == len(block)
        if lift == 0.0:
            assert screened.ray_tested < 0.2 * len(rows[0]), screened.ray_tested


def test_asked_one_tick_at_a_time_the_gate_answers_as_for_a_block(flown):
    # Visibility.seen_at (the Gymnasium environment's reward asks it at every tick) is seen of a one-tick
    # block: on the logged track, lowered and raised through the shadow edges, screened and ray-tested alike
    from rosefly.sim.meters import SampleBlock

    scenario, _, st = flown
    terrain, k = scenario.terrain.terrain, scenario.terrain.refraction
    rows = [np.asarray(st[c])[::4] for c in ("time", "east", "north", "up")]  # every fourth tick: ~0.5 s
    for lift in (0.0, -200.0, 400.0):
        block = SampleBlock(time=rows[0], east=rows[1], north=rows[2], up=rows[3] + lift)
        for screen in (True, False):
            whole = Visibility(scenario.threats, terrain, k, screen=screen).seen(block)
            gate = Visibility(scenario.threats, terrain, k, screen=screen)
            ticks = np.array([gate.seen_at(*p) for p in zip(rows[0], rows[1], rows[2], rows[3] + lift)]).T
            np.testing.assert_array_equal(ticks, whole)
            assert gate.switched_on == (True,)
        assert 0 < np.count_nonzero(whole) < len(rows[0])  # seen and hidden ticks alike


def test_a_flight_into_a_hill_ends_in_a_ground_strike(tmp_path):
    # the crossing at 800 m (the start 152 m above the terrain): the plan (bending north, away from the
    # radar) meets the hills north of the start. Flown with the tasks given (the path check of a planned flight
    # would refuse this plan), the flight ends at the first tick at or below the terrain
    scenario = parse_scenario(_edited("altitude = 1000.0", "altitude = 800.0"), "t.toml", path=JACKSBORO)
    result = fly(scenario, logs_dir=tmp_path, tasks=plan_scenario(scenario))
    (v,) = result.vehicles
    assert Status.of(v.status) is Status.GROUND_STRIKE and not result.ok
    assert v.status.startswith("ground_strike: the aircraft touched the terrain at ")
    log = read_flight_log(result.log_path)
    assert log.statuses["c172"] == v.status
    st = log.vehicles["c172"].states
    clearance = st["up"] - scenario.terrain.terrain.elevation(st["east"], st["north"])
    assert clearance[-1] <= 0.0 and np.all(clearance[:-1] > 0.0)  # it ends at the tick of the strike
    assert st["time"][-1] == v.flight_time and f"at {v.flight_time:.1f} s" in v.status
    assert f"east {st['east'][-1]:.0f} m, north {st['north'][-1]:.0f} m" in v.status
    assert v.extra["min_ground_clearance"] == pytest.approx(clearance.min(), abs=1e-9)


FOLLOWING = HERE / "data" / "terrain_following.toml"


def test_terrain_following_holds_its_height_above_the_hills_and_never_strikes(tmp_path):
    # a real JSBSim flight 150 m above the terrain ahead over the Jacksboro hills: the altitude hold inside
    # JSBSim flies 150 m above the reference the loop writes at every tick (the terrain ahead along the course)
    scenario = load_scenario(FOLLOWING)
    (v,) = scenario.vehicles
    ground = float(scenario.terrain.terrain.elevation(*v.start))
    assert v.above_ground == 150.0 and v.altitude == pytest.approx(ground + 150.0, abs=1e-9)
    result = fly(scenario, logs_dir=tmp_path)
    (record,) = result.vehicles
    assert record.status == "arrived"
    st = read_flight_log(result.log_path).vehicles["c172"].states
    agl = st["up"] - scenario.terrain.terrain.elevation(st["east"], st["north"])
    # measured: min 140.4 m, median 230.6 m, max 382.4 m (the c172x climbs and descends at most 3 m/s at
    # 52 m/s, 5.8 %, and the hills rise and fall by 15 % over kilometres: it rides over the valleys)
    assert 130.0 < agl.min() and 200.0 < np.median(agl) < 260.0 and agl.max() < 420.0, (agl.min(), np.median(agl),
                                                                                      agl.max())
    assert record.extra["min_ground_clearance"] == pytest.approx(agl.min(), abs=1e-9)
    # it climbs and descends with the terrain (measured: the altitude flown spans 0.65 of the terrain's span
    # under it, correlation 0.76; an altitude hold would span nothing); it starts at the reference ahead
    z = scenario.terrain.terrain.elevation(st["east"], st["north"])
    assert np.ptp(st["up"]) > 0.55 * np.ptp(z) and np.corrcoef(st["up"], z)[0, 1] > 0.7
    assert st["up"][0] > v.altitude + 10.0  # the ridge 4 km ahead raises the start above ground + 150 m
    assert np.isnan(record.max_altitude_error)  # no one altitude to hold


def test_the_reference_is_the_terrain_ahead_less_the_climb_it_allows():
    from rosefly.guidance.terrain import Terrain
    from rosefly.guidance.terrain_following import terrain_ahead

    # a ramp rising 10 % eastward from 100 m at east 0 (heights exact in the bilinear grid): flying east with a
    # 4 % gradient the largest z(x) - g x is at the end of the look-ahead; flying west, right under the aircraft
    ramp = Terrain(np.tile(100.0 + 0.1 * np.arange(0.0, 5001.0, 50.0), (11, 1)), 0.0, -250.0, 50.0, 50.0)
    east = terrain_ahead(ramp, 1000.0, 0.0, math.pi / 2, 2000.0, 0.04)
    assert east == pytest.approx(100.0 + 0.1 * 3000.0 - 0.04 * 2000.0, abs=1e-9)
    west = terrain_ahead(ramp, 3000.0, 0.0, -math.pi / 2, 2000.0, 0.04)
    assert west == pytest.approx(100.0 + 0.1 * 3000.0, abs=1e-9)
    # a gradient steeper than the ramp: the terrain under the aircraft decides either way
    assert terrain_ahead(ramp, 1000.0, 0.0, math.pi / 2, 2000.0, 0.2) == pytest.approx(200.0, abs=1e-9)
    assert math.isnan(terrain_ahead(ramp, -9000.0, 0.0, -math.pi / 2, 100.0, 0.0))  # off the grid
    with pytest.raises(ValueError, match="look-ahead distance"):
        terrain_ahead(ramp, 0.0, 0.0, 0.0, -1.0, 0.0)


def _following(old: str, new: str) -> str:
    text = FOLLOWING.read_text(encoding="utf-8")
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("old, new, field, reason", [
    ("above_ground = 150.0", "above_ground = 150.0\naltitude = 1000.0", "vehicles[0].above_ground", "not both"),
    ("above_ground = 150.0", "# neither altitude nor above_ground", "vehicles[0].altitude", "missing; allowed: altitude"),
    ("above_ground = 150.0", "above_ground = 50.0", "vehicles[0].above_ground",
     "below terrain.min_clearance; allowed: at least 100 m"),
    ('start = { east = -6000.0, north = 3000.0 }', 'start = { east = -60000.0, north = 3000.0 }', "vehicles[0].start",
     "lies beyond the terrain"),
    # the start altitude this puts beyond the c172x's envelope was refused naming vehicles[0].altitude
    ("above_ground = 150.0", "above_ground = 19999.0", "vehicles[0].above_ground",
     "m above the terrain puts the start at"),
])
def test_vehicle_height_refusals_name_the_field(old, new, field, reason):
    text = _following(old, new)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "t.toml", path=FOLLOWING)
    assert info.value.field == field and reason in info.value.reason, info.value.reason


def test_terrain_following_needs_a_terrain_table():
    text = SYMMETRIC.read_text(encoding="utf-8")
    text = text[:text.index("altitude =")] + "above_ground = 150.0\n" + text[text.index("speed ="):]
    with pytest.raises(ScenarioError, match=r"vehicles\[0\].above_ground: terrain following needs a \[terrain\]"):
        parse_scenario(text, "s.toml")


def test_a_planned_path_through_the_hills_is_refused_naming_the_vehicle(tmp_path):
    # at 800 m the start and goal clear the terrain by 150 m, the planned path does not: refused when the
    # flight plans it, before anything is flown
    scenario = parse_scenario(_edited("altitude = 1000.0", "altitude = 800.0"), "t.toml", path=JACKSBORO)
    with pytest.raises(ScenarioError) as info:
        fly(scenario, logs_dir=tmp_path)
    assert info.value.field == "vehicles[0].altitude"
    assert info.value.reason.startswith("vehicle 'c172''s planned path passes -") and "allowed: an altitude of at " \
        "least" in info.value.reason, info.value.reason
    assert not list(tmp_path.glob("*.mcap"))


def test_rosefly_plan_refuses_a_path_below_the_terrain_as_fly_does(tmp_path, capsys):
    from rosefly.sim.cli import main

    low = tmp_path / "low.toml"
    low.write_text(_edited("altitude = 1000.0", "altitude = 800.0").replace("#:schema ../../scenarios/",
                                                                            "#:schema "), encoding="utf-8")
    assert main(["plan", str(low)]) == 2
    err = capsys.readouterr().err
    assert "vehicles[0].altitude" in err and "vehicle 'c172''s planned path passes" in err, err


def test_the_default_gate_screens_once_the_ray_tests_would_have_paid_for_it(flown, monkeypatch):
    # a threat's screen is made after SCREEN_AFTER ticks ray-tested (here 500, for the test), unless one is
    # cached: a fresh copy of the terrain (another grid object) has none. Same answer as the full ray test.
    from rosefly.sim.meters import SampleBlock
    from rosefly.sim.meters import visibility

    scenario, _, st = flown
    terrain, k = scenario.terrain.terrain.offset(0.0, 0.0), scenario.terrain.refraction
    monkeypatch.setattr(visibility, "SCREEN_AFTER", 500)
    rows = [np.asarray(st[c]) for c in ("time", "east", "north", "up")]
    blocks = [SampleBlock(*(a[i:i + 512] for a in rows)) for i in range(0, len(rows[0]), 512)]
    auto, full = Visibility(scenario.threats, terrain, k), Visibility(scenario.threats, terrain, k, screen=False)
    for block in blocks:
        np.testing.assert_array_equal(auto.seen(block), full.seen(block))
    assert 512 <= auto.ray_tested < 512 + 0.2 * (len(rows[0]) - 512)  # the first block all, then the edges only
    again = Visibility(scenario.threats, terrain, k)  # the next flight: the screen is cached, used at once
    again.seen(blocks[0])
    assert again.ray_tested < 0.2 * len(blocks[0])


def test_a_goal_line_whose_plan_ends_beyond_the_terrain_is_refused(tmp_path, capsys):
    # the load checks a goal line's nearest point to the start; the plan's best end lay 7.4 km beyond the
    # elevation model, where the flight would have had no ground-strike check and no masking
    text = _following("goal = { east = 6000.0, north = 3000.0 }", "goal_line = { east = 6000.0, north = 0.0, "
                      "bearing = 0.0 }").replace("[run]", "[vehicles.plan]\nmax_length = 30000.0\n\n[run]", 1)
    path = tmp_path / "line.toml"
    path.write_text(text)
    (task,) = plan_scenario(load_scenario(path))
    east, north = task.plan.path[-1]
    assert north > load_scenario(path).terrain.terrain.bounds[3]  # the best end is north of the grid
    from rosefly.sim.cli import main

    assert main(["plan", str(path)]) == 2
    assert "vehicles[0].goal_line: " in capsys.readouterr().err
