"""Threat positions known with an error that shrinks on approach (issue 26), checked on real JSBSim flights.

refined_positions.toml: the north radar is reported 2000 m north of where it is (``known_position``); within
``refines_within`` = 8 km of it the estimate's error halves, and again at every halving of the range, each
update a re-plan from the aircraft's pose. Flown three ways (re-planning, the take-off plan that ignores
the updates, the clairvoyant plan of the true positions); the exposures are read back from the logs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.sim.logs.status import Status
from rosefly.sim.missions.replanning import known_threats
from rosefly.sim.scenario import load_scenario, parse_scenario
from rosefly.sim.scenario.model import MAX_REFINEMENTS, Appearance, ScenarioError

from replanning_flights import fly_three

REFINED = Path(__file__).resolve().parents[1] / "scenarios" / "refined_positions.toml"
TRUE = (0.0, 2000.0)       # the north radar's true position, m
REPORTED = (0.0, 4000.0)   # its known_position, m


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    s = load_scenario(REFINED)
    return s, fly_three(s, tmp_path_factory.mktemp("refined"))


def test_the_error_halves_at_each_halving_of_the_range():
    a = Appearance(known=REPORTED, refines_within=8000.0)
    assert [a.refinements(d) for d in (8000.1, 8000.0, 4000.1, 4000.0, 2000.0, 1999.0, 1.0)] == [0, 1, 1, 2, 3, 3,
                                                                                                 MAX_REFINEMENTS]
    radar = guidance.Radar(*TRUE)
    for k in range(4):
        est = a.estimate(radar, k)
        # the estimate lies on the segment from the report to the truth, its error 2000 m / 2**k
        assert est.east == 0.0 and math.isclose(est.north - TRUE[1], 2000.0 / 2**k, rel_tol=1e-15)


def test_each_update_replans_from_the_logs(flights):
    s, out = flights
    result, track = out["b"]
    assert result.vehicles[0].status == Status.ARRIVED
    st = track.states
    d = np.hypot(st["east"] - TRUE[0], st["north"] - TRUE[1])
    # the updates expected from the flown track: the first tick within 8 km, within 4 km, ... of the true radar
    expected = [(f"threat 1 position updated (error {2000.0 / 2**k:.0f} m)", float(st["time"][np.argmax(d <= r)]))
                for k, r in ((1, 8000.0), (2, 4000.0), (3, 2000.0), (4, 1000.0)) if np.any(d <= r)]
    assert len(expected) >= 2  # the example re-plans at least twice
    assert [(r.event, r.time) for r in track.replans] == expected
    assert all(r.outcome == "switched" for r in track.replans)
    assert result.vehicles[0].extra["replans"] == float(len(expected))
    for k, r in enumerate(track.replans, start=1):
        # the re-plan's cost is its exposure to the threats as estimated then (recomputed independently)
        estimate = (guidance.Radar(0.0, -3000.0), guidance.Radar(0.0, TRUE[1] + 2000.0 / 2**k))
        assert math.isclose(guidance.path_exposure(r.path, estimate), r.cost, rel_tol=1e-9)
        i = int(np.searchsorted(st["time"], r.time))
        assert math.dist(r.path[0], (st["east"][i], st["north"][i])) < 1e-6  # it starts where the aircraft was


def test_known_threats_converge_to_the_true_position():
    s = load_scenario(REFINED)
    assert known_threats(s)[1].north == REPORTED[1]
    moved = dict(zip(("east", "north"), (0.0, 2600.0)))
    true = (s.threats[0], guidance.Radar(**moved))  # a campaign's realisation: the estimate converges to it
    assert known_threats(s, [False, False], [0, 2], true)[1].north == 2600.0 + 0.25 * (REPORTED[1] - 2600.0)


def test_replanning_saves_exposure_against_the_ignoring_plan(flights):
    _, out = flights
    exposure = {name: float(track.states["exposure_planar"][-1]) for name, (_, track) in out.items()}
    assert exposure["c"] < exposure["b"] < exposure["a"]
    fraction = (exposure["a"] - exposure["b"]) / (exposure["a"] - exposure["c"])
    assert 0.3 < fraction < 1.0, fraction  # measured 0.60: the updates come late, the flight is committed by then


@pytest.mark.parametrize("edit, field, match", [
    ("known_position = { east = 0.0, north = 4000.0 }", "threats[1].refines_within", "with known_position"),
    ("refines_within = 8000.0", "threats[1].refines_within", None),
])
def test_refines_within_is_validated(edit, field, match):
    text = REFINED.read_text()
    if edit.startswith("known"):
        text = text.replace(edit, "")
    else:
        text = text.replace(edit, "refines_within = -5.0")
    with pytest.raises(ScenarioError, match=match) as info:
        parse_scenario(text, source="refined")
    assert info.value.field == field
