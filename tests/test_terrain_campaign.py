"""campaigns/terrain_jacksboro.toml (issue 24): a dispersion in the radar's position moves what the hills hide.

The drawn radar stands on its mast wherever it truly is (its height above the terrain kept), so the
ridge's shadow moves with it while the plan, made for the nominal radar, stays; the campaign's records keep
the masked exposure each run received. A short campaign (two runs) is flown; the full one's numbers are in
the issue's note.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rosefly.guidance.masking import masked_path_exposure
from rosefly.sim.dispersions import realise
from rosefly.sim.missions import plan_scenario
from rosefly.sim.runs.campaign import read_records, run_campaign
from rosefly.sim.scenario import load_scenario

CAMPAIGN = Path(__file__).resolve().parent.parent / "campaigns" / "terrain_jacksboro.toml"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(CAMPAIGN)


def test_a_drawn_radar_keeps_its_mast_above_the_terrain(scenario):
    (nominal,) = scenario.threats
    terrain = scenario.terrain.terrain
    mast = nominal.up - float(terrain.elevation(nominal.east, nominal.north))
    assert mast == pytest.approx(10.0, abs=1e-9)
    for index in range(5):
        (true,) = realise(scenario, scenario.dispersions, index).threats
        assert (true.east, true.north) != (nominal.east, nominal.north)
        assert true.up - float(terrain.elevation(true.east, true.north)) == pytest.approx(10.0, abs=1e-9)


def test_the_shadow_moves_with_the_radar_and_the_plan_does_not(scenario):
    (task,) = plan_scenario(scenario)
    altitude = scenario.vehicles[0].altitude
    received = []
    for index in range(4):
        threats = realise(scenario, scenario.dispersions, index).threats
        received.append(masked_path_exposure(task.plan.path, threats, scenario.terrain.terrain, altitude=altitude,
                                             step=100.0))
    nominal = masked_path_exposure(task.plan.path, scenario.threats, scenario.terrain.terrain, altitude=altitude,
                                   step=100.0)
    # the same path against radars 1-3 km from the planned one: what it receives spreads by tens of per cent
    assert np.ptp(received) > 0.1 * nominal


@pytest.mark.accept  # two 692 s flights on JSBSim: about 10 s of CPU; make test flies run 0 in test_campaign's
# first run of every shipped campaign
def test_a_short_campaign_keeps_the_masked_exposure_of_every_run(tmp_path):
    result = run_campaign(CAMPAIGN, runs=2, jobs=1, logs_dir=tmp_path, report=False)
    assert result.failed == 0 and result.flown == 2
    rows = read_records(result.table)
    assert [r["status"] for r in rows] == ["arrived", "arrived"]
    for r in rows:
        assert 0.0 < r["realised_slant"]  # counted only while the radar saw the aircraft (sim.meters.visibility)
        assert r["draw.threat_east_error.0"] is not None and r["draw.threat_north_error.0"] is not None
    assert rows[0]["realised_slant"] != rows[1]["realised_slant"]
