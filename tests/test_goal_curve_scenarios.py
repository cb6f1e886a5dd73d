"""Goal curves in scenario files (issue 25, Sec. 8.3's variable end point): a line or a circle as a vehicle's goal,
planned by plan_scenario and flown on JSBSim until the vehicle crosses it."""

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.missions import plan_scenario
from rosefly.sim.scenario import ScenarioError, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
CIRCLE = SCENARIOS / "radar_escape_circle.toml"
BORDER = SCENARIOS / "radar_border_fuel_limit.toml"
CIRCLE_LINE = "goal_circle = { east = 0.0, north = 0.0, radius = 8000.0 }"


def _variant(path: Path, old: str, new: str) -> str:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path.name}"
    return text.replace(old, new, 1)


def test_a_goal_circle_loads_as_the_curve_with_its_nearest_point():
    (v,) = load_scenario(CIRCLE).vehicles
    assert v.goal_curve == guidance.GoalCircle((0.0, 0.0), 8000.0) and v.goal_field == "goal_circle"
    r0 = math.hypot(*v.start)
    np.testing.assert_allclose(v.goal, np.asarray(v.start) * 8000.0 / r0, rtol=1e-15)


def test_a_goal_line_loads_from_its_bearing():
    (v,) = load_scenario(BORDER).vehicles
    line = v.goal_curve
    assert isinstance(line, guidance.GoalLine) and v.goal_field == "goal_line"
    # bearing 90 deg true (clockwise from north): the line runs east
    np.testing.assert_allclose(line.direction, (1.0, 0.0), atol=1e-16)
    assert v.goal == pytest.approx((3000.0, 5000.0), abs=1e-9)  # the foot of the perpendicular from the start


def test_the_circle_is_planned_radially_at_the_closed_form_cost():
    scenario = load_scenario(CIRCLE)
    (task,) = plan_scenario(scenario)
    (v,) = scenario.vehicles
    p = task.plan
    r0, big_r = math.hypot(*v.start), 8000.0
    assert p.method == "closed-form"
    # one radar left from inside: the radial path, cost (1/r0**3 - 1/R**3)/3 for unit power (Sec. 8.3);
    # the closed form at the curve's best point, found by Brent to 1e-7 of the scan step
    assert p.cost == pytest.approx((r0**-3 - big_r**-3) / 3.0, rel=1e-12)
    assert math.hypot(*p.path[-1]) == pytest.approx(big_r, rel=1e-12)
    assert abs(p.details["transversality"]) < 1e-6


def test_the_border_is_met_orthogonally_by_the_constrained_plan():
    scenario = load_scenario(BORDER)
    (task,) = plan_scenario(scenario)
    p = task.plan
    assert p.method == "constrained" and p.length == pytest.approx(9000.0, rel=1e-7)
    assert p.path[-1][1] == pytest.approx(5000.0, abs=1e-6)
    # transversality: the arrival is due north, orthogonal to the east-west border (observed 1e-8)
    assert abs(p.details["transversality"]) < 1e-6
    # the best point beats its neighbours on the line (an independent check of the end-point search)
    t = p.details["end_parameter"]
    line, threats = scenario.vehicles[0].goal_curve, scenario.threats
    for dt in (-200.0, 200.0):
        other = guidance.plan(scenario.vehicles[0].start, line.point_at(t + dt), threats, max_length=9000.0)
        assert other.cost > p.cost


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    logs = tmp_path_factory.mktemp("goal_curves")
    return {path.stem: fly(load_scenario(path), logs_dir=logs) for path in (CIRCLE, BORDER)}


@pytest.mark.parametrize("path", [CIRCLE, BORDER], ids=lambda p: p.stem)
def test_the_flight_ends_on_crossing_the_curve_and_realises_the_plan(flown, path):
    result = flown[path.stem]
    (v,) = result.vehicles
    scenario = load_scenario(path)
    curve = scenario.vehicles[0].goal_curve
    (task,) = plan_scenario(scenario)
    assert v.status == "arrived"
    # rosefly plan and rosefly fly plan the same way (plan_scenario): the flown plan is the planned one
    assert v.planned_cost == task.plan.cost and v.planned_length == task.plan.length
    # observed: realised/planned 1.0002 (circle), 0.9996 (border); flown 8 m and 5 m beyond the plan
    assert v.ratio == pytest.approx(1.0, abs=2e-3)
    log = read_flight_log(result.log_path)
    states = log.vehicles[v.name].states
    east, north = states["east"], states["north"]
    sides = np.array([curve.side((e, n)) for e, n in zip(east, north)])
    start_side = curve.side(scenario.vehicles[0].start)
    # every tick but the last on the start's side; the last one past the curve, at most one tick of
    # flight (52 m/s x 0.2 s, plus the wind-free ground speed's margin) beyond it
    assert np.all(sides[:-1] * start_side > 0.0) and sides[-1] * start_side <= 0.0
    assert abs(sides[-1]) <= 52.0 * 0.2 * 1.1
    assert v.flown_length == pytest.approx(task.plan.length, abs=52.0 * 0.2 * 1.1 + 0.002 * task.plan.length)


def test_bad_goals_are_refused_naming_the_field():
    both = _variant(CIRCLE, CIRCLE_LINE, CIRCLE_LINE + "\ngoal = { east = 9000.0, north = 0.0 }")
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal_circle.*one goal, but goal and goal_circle is "
                       r"given; allowed: exactly one of goal"):
        parse_scenario(both, source="both.toml")
    none = _variant(CIRCLE, CIRCLE_LINE, "")
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal.*none of them is given"):
        parse_scenario(none, source="none.toml")
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal_circle\.radius"):
        parse_scenario(_variant(CIRCLE, "radius = 8000.0", "radius = 0.0"), source="radius.toml")
    on_curve = _variant(CIRCLE, "radius = 8000.0", "radius = 3162.2776601683795")
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal_circle.*from the goal curve: nothing to plan"):
        parse_scenario(on_curve, source="on.toml")
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal_line\.bearing"):
        parse_scenario(_variant(BORDER, "bearing = 90.0", "bearing = 400.0"), source="bearing.toml")


def test_a_border_without_a_length_term_is_refused_at_planning_with_the_remedy():
    unbounded = parse_scenario(_variant(BORDER, "max_length = 9000.0  # m, fuel limit (active)", ""),
                               source="unbounded.toml")
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal_line.*runs to the end of the search along the "
                       r"line.*add a length term"):
        plan_scenario(unbounded)


def test_missions_other_than_the_transit_refuse_a_goal_curve():
    text = (SCENARIOS / "popup_transit.toml").read_text()
    start = text.index("goal = {")
    end = text.index("}", start) + 1
    popup = text[:start] + 'goal_circle = { east = 0.0, north = 0.0, radius = 30000.0 }' + text[end:]
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.goal_circle.*re-planning mission.*plans to goal "
                       r"points; a goal curve is planned and flown by the transit only"):
        parse_scenario(popup, source="popup.toml")


@pytest.mark.parametrize("path", [CIRCLE, BORDER], ids=lambda p: p.stem)
def test_the_flight_picture_draws_the_goal_curve(flown, path):
    from rosefly.sim.reports.pictures import GOAL_CURVE_LABEL, flight_figure

    fig = flight_figure(flown[path.stem].log_path)
    curve = load_scenario(path).vehicles[0].goal_curve
    (line,) = [ln for ln in fig.axes[0].lines if ln.get_label() == GOAL_CURVE_LABEL.format(vehicle="c172")]
    points = np.column_stack(line.get_data()) * 1000.0  # km -> m
    # drawn on the curve (a 361-point circle, a two-point line): to rounding of the km conversion
    assert max(curve.distance_to(p) for p in points) < 1e-6


@pytest.mark.parametrize("field, value", [("length", "12000.0"), ("max_range", "12000.0")])
def test_an_exact_length_or_a_keep_in_range_with_a_goal_curve_is_refused(field, value):
    # an exact length longer than the best path crossed the circle early (the flight ended there, 2994 m of a
    # 30000 m plan); a keep-in range was refused for the curve's nearest point only, and the API's search ran
    # for minutes: both are refused up front, in the file and in the API
    text = _variant(BORDER, "max_length = 9000.0", f"{field} = {value}")
    with pytest.raises(ScenarioError, match=rf"vehicles\[0\]\.plan\.{field}: not with a goal_line"):
        parse_scenario(text, source="border.toml")
    radar = guidance.Radar(east=0.0, north=0.0)
    with pytest.raises(guidance.PlanningError, match=f"{field} with a goal curve") as caught:
        guidance.plan((-6000.0, 500.0), guidance.GoalCircle((0.0, 0.0), 9000.0), [radar], **{field: float(value)})
    assert caught.value.field == field
