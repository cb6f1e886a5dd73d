"""Re-planning in flight (issue 26), checked on real JSBSim flights from their own MCAP logs.

popup_transit.toml flown three ways: (b) the re-planning mission, (a) the take-off plan that ignores the
pop-up radar, (c) the clairvoyant plan that knew it at take-off; the value of re-planning is
(a - b) / (a - c) of the realised (planar) exposures read back from the logs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.status import Status
from rosefly.sim.missions.replanning import REPLANNING
from rosefly.sim.scenario import load_scenario, parse_scenario
from rosefly.sim.scenario.model import ScenarioError

from replanning_flights import fly_three

POPUP = Path(__file__).resolve().parents[1] / "scenarios" / "popup_transit.toml"


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    s = load_scenario(POPUP)
    return s, fly_three(s, tmp_path_factory.mktemp("replanning"))


def test_pop_up_fields_imply_the_replanning_mission():
    s = load_scenario(POPUP)
    assert s.mission is REPLANNING and s.appearances[1].within == 5000.0 and not s.appearances[0].pops_up


def test_the_flight_replans_once_and_logs_it(flights):
    s, out = flights
    result, track = out["b"]
    assert result.vehicles[0].status == Status.ARRIVED and result.vehicles[0].extra["replans"] == 1.0
    (replan,) = track.replans
    assert replan.event == "threat 1 appeared" and replan.outcome == "switched" and replan.reason == ""
    states = track.states
    k = int(np.searchsorted(states["time"], replan.time))
    assert states["time"][k] == replan.time
    # the threat appeared at the first tick within 5 km of it (c172 at 52 m/s: 10.4 m per 0.2 s tick)
    d = np.hypot(states["east"] - 3500.0, states["north"] - 5200.0)
    assert d[k] <= 5000.0 < d[k - 1]
    # the new path starts where the aircraft was, on its course (the join is tangent, no step in heading)
    assert math.dist(replan.path[0], (states["east"][k], states["north"][k])) < 1e-6
    assert abs(replan.course[0] - states["course"][k]) < 1e-9
    # the take-off plan's log is unchanged: /plan holds the first plan only
    assert track.plan.method == "global" and not track.plan.method.startswith("replan")


def test_the_switch_has_no_transient_beyond_the_turn_rate_limit(flights):
    _, out = flights
    _, track = out["b"]
    st = track.states
    rate = st["course_rate_command"]
    limit = 9.81 * math.tan(math.radians(30.0)) / 52.0  # g tan(bank) / V: the c172's turn-rate limit, rad/s
    assert np.max(np.abs(rate)) <= limit * 1.05  # the limiter's own bound, 5 % for the true airspeed's drift
    k = int(np.searchsorted(st["time"], track.replans[0].time))
    # the course command moves by at most the turn-rate limit over a tick at the switch (plus the path
    # follower's correction of a few degrees): no step
    step = abs(math.remainder(st["course_command"][k] - st["course_command"][k - 1], math.tau))
    assert step < limit * 0.2 + math.radians(5.0)


def test_replanning_captures_most_of_the_clairvoyant_saving(flights):
    _, out = flights
    exposure = {name: float(track.states["exposure_planar"][-1]) for name, (_, track) in out.items()}
    assert all(r.vehicles[0].status == Status.ARRIVED for r, _ in out.values())
    assert exposure["a"] > 10 * exposure["c"]  # the ignoring plan flies close by the pop-up radar
    fraction = (exposure["a"] - exposure["b"]) / (exposure["a"] - exposure["c"])
    # issue 26's target on this example: measured 0.9941 with the pop-up radar counted from its switch-on
    # (0.9925 when it was counted over the whole flight); the clairvoyant path never comes within 5 km, so
    # the radar never switches on for it
    assert fraction >= 0.9, fraction
    assert out["c"][1].states["visible_1"].max() == 0.0


def test_the_pop_up_radar_counts_only_from_the_tick_it_switches_on(flights):
    s, out = flights
    _, track = out["b"]
    st = track.states
    k = int(np.searchsorted(st["time"], track.replans[0].time))
    # the gate switches at the re-plan's tick and stays on; the known radar sees the vehicle throughout
    np.testing.assert_array_equal(st["visible_1"], (np.arange(len(st["time"])) >= k).astype(float))
    assert np.all(st["visible_0"] == 1.0)
    # before the switch the logged rate is the known radar's alone: P / r^4 of the ground range
    known, pop_up = s.threats
    def rate(t):
        return t.power / ((st["east"] - t.east) ** 2 + (st["north"] - t.north) ** 2) ** 2
    np.testing.assert_allclose(st["exposure_rate"][:k], rate(known)[:k], rtol=1e-12, atol=0)
    np.testing.assert_allclose(st["exposure_rate"][k:], (rate(known) + rate(pop_up))[k:], rtol=1e-12, atol=0)
    # the ignoring plan flies by the pop-up radar: it counts from that flight's own first tick within 5 km
    st_a = out["a"][1].states
    within = np.hypot(st_a["east"] - pop_up.east, st_a["north"] - pop_up.north) <= 5000.0
    first = int(np.argmax(within))
    assert within.any() and st_a["visible_1"][:first].max() == 0.0 and st_a["visible_1"][first:].min() == 1.0


def test_an_event_beyond_the_fuel_limit_ends_the_flight_unreachable(tmp_path):
    text = POPUP.read_text().replace("length_weight = 4.0e-16", "max_length = 20500.0")
    s = parse_scenario(text, source="popup_fuel")
    # a fuel limit 500 m over the straight line, spent by the constrained take-off plan: at the event less
    # than the join allowance is left over the distance to the goal
    result = fly(s, logs_dir=tmp_path)
    assert result.vehicles[0].status == Status.UNREACHABLE
    (replan,) = read_flight_log(result.log_path).vehicles["c172"].replans
    assert replan.outcome == "unreachable" and "m" in replan.reason and math.isnan(replan.cost)
    assert read_flight_log(result.log_path).statuses["c172"] == "unreachable"


@pytest.mark.parametrize("edit, field", [
    ("appears_within = 5000.0", "threats[1].appears_within"),
    ("appears_within = -1.0", "threats[1].appears_within"),
])
def test_appearance_fields_are_validated_naming_the_field(edit, field):
    text = POPUP.read_text().replace("appears_within = 5000.0", edit if edit.startswith("appears_within = -")
                                     else "appears_at = 10.0\nappears_within = 5000.0")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, source="popup")
    assert info.value.field == field


def test_every_threat_popping_up_is_refused():
    text = POPUP.read_text().replace("north = -2500.0  # m: known from take-off", "north = -2500.0\nappears_at = 5.0")
    with pytest.raises(ScenarioError, match="at least one threat") as info:
        parse_scenario(text, source="popup")
    assert info.value.field == "threats"


def test_replan_period_replans_every_period_as_well_as_at_events(tmp_path):
    text = POPUP.read_text().replace("length_weight = 4.0e-16", "length_weight = 4.0e-16\nreplan_period = 150.0")
    s = parse_scenario(text, source="popup_period")
    assert s.vehicles[0].plan.replan_period == 150.0
    result = fly(s, logs_dir=tmp_path)
    track = read_flight_log(result.log_path).vehicles["c172"]
    assert result.vehicles[0].status == Status.ARRIVED
    times = track.states["time"]
    periodic = [r for r in track.replans if "periodic re-plan" in r.event]
    # one at the first tick at or after every multiple of the period flown (0.2 s ticks)
    due = [150.0 * k for k in range(1, int(times[-1] // 150.0) + 1)]
    expected = [float(times[np.searchsorted(times, t - 1e-9)]) for t in due]
    assert [r.time for r in periodic] == expected and len(expected) >= 4
    assert [r.event for r in track.replans if r not in periodic] == ["threat 1 appeared"]
    assert all(r.outcome == "switched" for r in track.replans)
    assert result.vehicles[0].extra["replans"] == float(len(track.replans))
    for r in track.replans:  # every switch starts where the aircraft was, tangent to its course
        k = int(np.searchsorted(times, r.time))
        assert math.dist(r.path[0], (track.states["east"][k], track.states["north"][k])) < 1e-6
        assert abs(math.remainder(r.course[0] - track.states["course"][k], math.tau)) < 1e-9


@pytest.mark.parametrize("pops_up, period, match", [
    (True, "0.0", "replan_period"),          # the period must be positive
    (False, "60.0", "re-planning flight"),   # no threat appears or is mis-known: nothing re-plans
])
def test_replan_period_is_validated(pops_up, period, match):
    text = POPUP.read_text().replace("length_weight = 4.0e-16", f"length_weight = 4.0e-16\nreplan_period = {period}")
    if not pops_up:
        text = text.replace("appears_within = 5000.0", "")
    with pytest.raises(ScenarioError, match=match) as info:
        parse_scenario(text, source="popup")
    assert info.value.field == "vehicles[0].plan.replan_period"
