"""Scenario files with a [rendezvous] table: what loads, and every error before flight, naming the vehicles."""

import math
from pathlib import Path

import pytest

from rosefly import guidance as g
from rosefly.sim.missions import plan_scenario
from rosefly.sim.missions.rendezvous import plan_rendezvous, rendezvous_tasks, with_scheme
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


TWO_SHIP = (SCENARIOS / "rendezvous_two_ship.toml").read_text(encoding="utf-8")


def load_text(text):
    return parse_scenario(text, "f.toml")


def test_two_ship_file_loads_and_plans_the_two_ship_example():
    scenario = load_scenario(SCENARIOS / "rendezvous_two_ship.toml")
    spec = scenario.mission
    assert [m.name for m in spec.vehicles] == ["ship1", "ship2"]
    assert (spec.objective, spec.time_control, spec.scheme) == ("sum", True, "composite")
    assert (spec.vehicles[0].min_speed, spec.vehicles[0].max_speed) == (40.0, 64.0)
    plan = plan_rendezvous(scenario)
    # 10 km units and 52 m/s: the common length is 10 km x 1.2543773 (tests/test_rendezvous.py), the
    # start coordinates rounded to the millimetre
    assert plan.lengths[0] == pytest.approx(12543.773, abs=0.05)
    assert plan.arrival_time == pytest.approx(plan.lengths[0] / 52.0, rel=1e-15, abs=0.0)
    tasks = plan_scenario(scenario)
    for t in tasks:
        s = t.schedule
        assert (s.arrival_time, s.min_speed, s.max_speed, s.time_control) == (plan.arrival_time, 40.0, 64.0, True)
        assert t.plan.length == pytest.approx(plan.lengths[0], rel=1e-7, abs=0.0)
        assert t.details()["scheduled_arrival"] == plan.arrival_time  # what the log stores with the plan
    baseline = with_scheme(scenario, "baseline")
    first = rendezvous_tasks(baseline, plan)
    for t in first:
        assert t.schedule.arrival_time == plan.baseline.arrival_time
        assert t.plan.length == pytest.approx(52.0 * plan.baseline.arrival_time, rel=1e-7, abs=0.0)
    # solved again from the file: the same tasks, to the bit (a solved rendezvous continues its curves
    # from the lengths it has already solved, so the first stretch of a fresh solve is compared)
    again = plan_scenario(baseline)
    assert [(t.plan.length, t.schedule) for t in again] == [(t.plan.length, t.schedule) for t in first]


def test_a_vehicle_outside_the_rendezvous_flies_its_own_plan_unscheduled():
    text = TWO_SHIP
    third = ('[[vehicles]]\nname = "solo"\nstart = { east = 10000.0, north = 0.0 }\n'
             'goal = { east = 7071.068, north = 7071.068 }\naltitude = 1800.0\nspeed = 52.0\n\n[rendezvous]')
    scenario = load_text(text.replace("[rendezvous]", third, 1))
    tasks = plan_scenario(scenario)
    assert not tasks[2].schedule.scheduled and tasks[2].plan.method == "closed-form"
    assert math.isnan(tasks[2].details()["scheduled_arrival"])  # logged as before: a NaN arrival, no speeds
    assert "min_speed" not in tasks[2].details()
    assert tasks[0].schedule.arrival_time == tasks[1].schedule.arrival_time


@pytest.mark.parametrize("old, new, field, words", [
    ('name = "ship2"      # a', 'name = "ship3"      # a', "rendezvous.vehicles[1].name",
     ["'ship3' is not a vehicle", "'ship1', 'ship2'"]),
    ('name = "ship2"      # a', 'name = "ship1"      # a', "rendezvous.vehicles[1].name", ["listed twice"]),
    ("min_speed = 40.0    # m/s", "min_speed = 55.0    # m/s", "rendezvous.vehicles[0].min_speed",
     ["above vehicle 'ship1'", "speed 52 m/s"]),
    ("max_speed = 64.0    # m/s", "max_speed = 50.0    # m/s", "rendezvous.vehicles[0].max_speed",
     ["below vehicle 'ship1'"]),
    ("max_speed = 64.0    # m/s", "max_speed = 70.0    # m/s", "rendezvous.vehicles[0].max_speed",
     ["vehicle 'ship1'", "outside the measured c172x envelope", "[30, 64.21]"]),
    ("min_speed = 40.0    # m/s", "min_speed = 20.0    # m/s", "rendezvous.vehicles[0].min_speed",
     ["vehicle 'ship1'", "outside the measured c172x envelope"]),
    ('objective = "sum"', 'objective = "mean"', "rendezvous.objective", ["'mean' is not allowed", "'sum', 'max'"]),
])
def test_bad_rendezvous_fields_are_named(old, new, field, words):
    assert old in TWO_SHIP
    with pytest.raises(ScenarioError) as info:
        load_text(TWO_SHIP.replace(old, new, 1))
    assert info.value.field == field, str(info.value)
    for w in words:
        assert w in info.value.reason, (w, info.value.reason)


def test_one_vehicle_is_not_a_rendezvous():
    cut = TWO_SHIP[:TWO_SHIP.rindex("[[rendezvous.vehicles]]")] + "[run]" + TWO_SHIP.split("[run]", 1)[1]
    with pytest.raises(ScenarioError) as info:
        load_text(cut)
    assert info.value.field == "rendezvous.vehicles"


def test_non_overlapping_intervals_are_rejected_naming_both_vehicles():
    # ship 2 starts 40 km out: its straight line (t >= 611 s) is beyond ship 1's longest minimising path (350 s)
    far = TWO_SHIP.replace("start = { east = 14772.116, north = 2604.723 }", "start = { east = 39392.3, north = 6945.9 }")
    far = far.replace("timeout = 400.0", "timeout = 1200.0")
    with pytest.raises(ScenarioError) as info:
        load_text(far)
    assert info.value.field == "rendezvous.vehicles"
    reason = info.value.reason
    assert "Proposition 6.2.1" in reason and "vehicle 'ship2' cannot arrive before" in reason
    assert "vehicle 'ship1' must arrive by" in reason
    # the intervals named are each ship's (distance / speed, longest minimising path / speed)
    ship1 = g.PlanningProblem((10000.0, 0.0), (7071.068, 7071.068), g.Radar(0.0, 0.0))
    assert f"({ship1.distance / 52.0:.6g}, {g.length_bounds(ship1)[1] * (1 - 1e-7) / 52.0:.6g}) s" in reason


def test_a_budget_too_short_for_the_other_ship_is_rejected():
    short = TWO_SHIP.replace('speed = 52.0        # m/s true airspeed\n\n[[vehicles]]',
                             'speed = 52.0        # m/s true airspeed\nplan = { max_length = 8000.0 }\n\n[[vehicles]]', 1)
    assert short != TWO_SHIP
    with pytest.raises(ScenarioError, match="vehicle 'ship1' must arrive by 153.846 s .its budget"):
        load_text(short)


def test_an_exact_length_is_not_allowed_for_a_participant():
    exact = TWO_SHIP.replace('speed = 52.0        # m/s true airspeed\n\n[[vehicles]]',
                             'speed = 52.0        # m/s true airspeed\nplan = { length = 13000.0 }\n\n[[vehicles]]', 1)
    with pytest.raises(ScenarioError) as info:
        load_text(exact)
    assert info.value.field == "vehicles[0].plan.length"
    assert "vehicle 'ship1' takes part in the rendezvous" in info.value.reason


def test_a_direct_vehicle_needs_a_budget():
    two = TWO_SHIP.replace("[[vehicles]]", '[[threats]]\nkind = "radar"\neast = 30000.0\nnorth = 30000.0\n\n'
                           "[[vehicles]]", 1)
    with pytest.raises(ScenarioError) as info:  # with two threats and nothing bounding it, no optimum exists
        load_text(two)
    assert info.value.field == "vehicles[0].plan"
    assert "Add a length term (max_length, length or length_weight) or a bound (max_range)" in info.value.reason
    # bounded by a keep-in range, the problem is well posed, but a rendezvous needs the budget
    ranged = two.replace("speed = 52.0        # m/s true airspeed\n",
                         "speed = 52.0        # m/s true airspeed\nplan = { max_range = 60000.0 }\n")
    assert ranged.count("max_range = 60000.0") == 2  # both ships
    with pytest.raises(ScenarioError) as info:
        load_text(ranged)
    assert info.value.field == "vehicles[0].plan.max_length"
    assert "vehicle 'ship1' is planned by the direct method" in info.value.reason


def test_the_two_ship_file_shows_every_rendezvous_field_with_a_comment():
    import tomllib

    from rosefly.sim.file_schema import field_docs
    from rosefly.sim.scenario import ScenarioFile

    declared = {p for p in field_docs(ScenarioFile) if p.startswith("rendezvous")}
    data = tomllib.loads(TWO_SHIP)
    shown = {"rendezvous"} | {f"rendezvous.{k}" for k in data["rendezvous"]}
    shown |= {f"rendezvous.vehicles.{k}" for entry in data["rendezvous"]["vehicles"] for k in entry}
    assert shown == declared
    block = TWO_SHIP[TWO_SHIP.index("[rendezvous]"):TWO_SHIP.index("[run]")]
    for line in block.splitlines():
        if "=" in line:
            assert "#" in line, f"no comment on: {line}"


def test_path_progress_against_a_brute_force_projection():
    """Distance along the plan of the nearest point, against the nearest of 200001 points sampled on it."""
    import numpy as np

    from rosefly.sim.missions.arrival_control import PathProgress

    plan = g.plan((10000.0, 0.0), (7071.068, 7071.068), g.Radar(0.0, 0.0), length=12543.8)
    progress = PathProgress(plan)
    s_fine = np.linspace(0.0, plan.length, 200001)
    fine = plan.point_at(s_fine)
    rng = np.random.default_rng(3)
    for s_true in np.linspace(50.0, plan.length - 50.0, 40):  # forward along the plan, 30 m off it
        point = plan.point_at(s_true) + rng.normal(0.0, 30.0, 2)
        s, te, tn = progress.locate(*point)
        brute = s_fine[np.argmin(np.hypot(*(fine - point).T))]
        assert abs(s - brute) <= 0.1  # the fine sampling's step is 0.06 m
        assert math.hypot(te, tn) == pytest.approx(1.0, abs=1e-12)


def test_a_rendezvous_and_a_classification_mission_are_not_combined():
    mission = ('[classification]\ntarget = { east = 0.0, north = 30000.0, a = 5.0, b = 10.0, heading = 30.0 }\n'
               'look_range = 300.0\nfootprint_radius = 150.0\nrun_in = 400.0\nlooks = 2\n\n[run]')
    with pytest.raises(ScenarioError) as info:
        load_text(TWO_SHIP.replace("[run]", mission, 1))
    assert info.value.field == "rendezvous" and info.value.reason.startswith(
        "the file declares two missions, [rendezvous] and [classification]; allowed: at most one mission table")
