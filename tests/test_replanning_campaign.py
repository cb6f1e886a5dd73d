"""The value of re-planning over a campaign (issue 26): campaigns/popup_transit.toml, a small version.

Each run's world (the pop-up radar drawn about its nominal position) is flown three ways: (b) the run,
re-planning; (a) the take-off plan that ignores the pop-up; (c) the clairvoyant plan of the run's true radars.
The fraction (a - b) / (a - c) of every run is recomputed here from the three MCAP logs, and its percentiles
from those fractions. The full 100-run numbers are in /work/notes/issue-26.md (and the baseline entry).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.dispersions import realise
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.reports.campaign_report import campaign_statistics
from rosefly.sim.runs.campaign_runs import fly_runs
from rosefly.sim.runs.replanning_value import NO_SAVING, saving_fraction, variant_log_name
from rosefly.sim.scenario import load_scenario, parse_scenario
from rosefly.sim.scenario.model import ScenarioError

CAMPAIGN = Path(__file__).resolve().parents[1] / "campaigns" / "popup_transit.toml"
RUNS = [0]  # one run flown three times in make test (the shipped campaign flies 60: make campaigns)


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    s = load_scenario(CAMPAIGN)
    logs = tmp_path_factory.mktemp("popup_campaign")
    records, stopped = fly_runs(CAMPAIGN.read_text(), str(CAMPAIGN), RUNS, s.dispersions.seed, logs_dir=str(logs))
    assert stopped == []
    return s, records, logs


def _final_exposure(path: Path) -> float:
    return float(read_flight_log(path).vehicles["c172"].states["exposure_planar"][-1])


@pytest.mark.accept  # three flights (a, b, c) of run 0, ~8 s of CPU; make test flies the same run in
# test_campaign's first run of every shipped campaign (its records, not its three logs)
def test_the_fraction_of_each_run_is_that_of_its_three_logs(flown):
    s, records, logs = flown
    assert [r.run for r in records] == RUNS
    fractions = []
    for r in records:
        a = _final_exposure(logs / variant_log_name(s, r.run, "ignoring"))
        b = _final_exposure(logs / f"{s.name}-run{r.run:07d}.mcap")
        c = _final_exposure(logs / variant_log_name(s, r.run, "clairvoyant"))
        # the record's exposures are the flights' reports; the logs hold the same meter's samples
        assert math.isclose(r.vehicle.realised_planar, b, rel_tol=1e-12)
        assert math.isclose(r.vehicle.extra["realised_ignoring"], a, rel_tol=1e-12)
        assert math.isclose(r.vehicle.extra["realised_clairvoyant"], c, rel_tol=1e-12)
        fraction = (a - b) / (a - c)
        assert math.isclose(r.vehicle.extra["replanning_fraction"], fraction, rel_tol=1e-9)
        assert r.vehicle.extra["replans"] == 1.0
        fractions.append(fraction)
        assert c < b < a
    # most of the clairvoyant saving (measured 0.998 on run 0; the 60-run campaign: P5 0.922, P50 0.995)
    assert min(fractions) >= 0.9, fractions
    stats = campaign_statistics(records)["metrics"]["replanning_fraction"]
    assert stats["count"] == len(RUNS)
    for p, value in stats["percentiles"].items():
        assert math.isclose(value, float(np.percentile(fractions, float(p[1:]))), rel_tol=1e-12)


@pytest.mark.accept  # three flights (a, b, c) of run 0, ~8 s of CPU; make test flies the same run in
# test_campaign's first run of every shipped campaign (its records, not its three logs)
def test_each_run_s_pop_up_switches_on_where_it_was_drawn(flown):
    s, records, logs = flown
    for r in records:
        world = realise(s, s.dispersions, r.run)
        assert world.threats[0] == s.threats[0]  # the known radar is not dispersed by popups.*
        east = s.threats[1].east + r.draws["popup_east_error.1"]
        north = s.threats[1].north + r.draws["popup_north_error.1"]
        assert (world.threats[1].east, world.threats[1].north) == (east, north)
        track = read_flight_log(logs / f"{s.name}-run{r.run:07d}.mcap").vehicles["c172"]
        (replan,) = track.replans
        st = track.states
        d = np.hypot(st["east"] - east, st["north"] - north)
        k = int(np.searchsorted(st["time"], replan.time))
        assert replan.event == "threat 1 appeared" and d[k] <= 5000.0 < d[k - 1]


def test_the_saving_fraction_and_when_it_is_undefined():
    assert saving_fraction(10.0, 3.0, 2.0) == 7.0 / 8.0
    assert saving_fraction(10.0, 1.0, 2.0) == 9.0 / 8.0  # re-planning may beat the clairvoyant take-off plan
    assert saving_fraction(10.0, 10.0, 10.0 * (1.0 - 0.5 * NO_SAVING)) is None  # no saving to share
    assert saving_fraction(None, 1.0, 2.0) is None


def test_pop_up_dispersions_need_a_pop_up_threat():
    text = CAMPAIGN.read_text().replace("appears_within = 5000.0", "")
    with pytest.raises(ScenarioError, match="no threat pops up") as info:
        parse_scenario(text, source="campaign")
    assert info.value.field == "dispersions.vary[0].quantity"
