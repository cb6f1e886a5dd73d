"""Scenario files: the shipped scenarios, the field-level validation and the helpers of sim.scenario."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.sim.file_schema import field_docs
from rosefly.sim.missions import plan_scenario, plan_vehicle
from rosefly.sim.scenario import ScenarioError, ScenarioFile, Wind, find_scenarios, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
EXAMPLE = SCENARIOS / "radar_symmetric.toml"
TERRAIN_EXAMPLE = Path(__file__).resolve().parent / "data" / "terrain_jacksboro.toml"

# A small valid scenario that each rejection case edits in one place.
BASE = """\
name = "base"
description = "test scenario"

[world]
origin = { lat = 39.78, lon = -84.05 }

[[threats]]
kind = "radar"
east = 0.0
north = 0.0

[[vehicles]]
name = "alpha"
start = { east = 10000.0, north = 0.0 }
goal = { east = 7071.068, north = 7071.068 }
altitude = 1500.0
speed = 52.0
max_bank = 30.0
heading = "plan"

[vehicles.plan]
method = "auto"

[run]
timeout = 400.0
guidance_law = "feedback"
"""


def edited(old: str, new: str) -> str:
    """BASE with one unique piece of text replaced."""
    assert BASE.count(old) == 1, old
    return BASE.replace(old, new)


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def rejection(tmp_path: Path, text: str) -> ScenarioError:
    """The ScenarioError of loading ``text`` from a file, checked to name that file."""
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    error = info.value
    assert error.source == str(path)
    assert str(path) in str(error)
    assert isinstance(error, ValueError)
    return error


def goal_at(range_m: float, angle_deg: float) -> str:
    """A goal line at a polar position about the origin (angle counter-clockwise from east)."""
    a = math.radians(angle_deg)
    return f"goal = {{ east = {range_m * math.cos(a)!r}, north = {range_m * math.sin(a)!r} }}"


BASE_GOAL = "goal = { east = 7071.068, north = 7071.068 }"

# (old text, new text, field the message must name, fragments of what is allowed)
REJECTIONS = [
    pytest.param('name = "base"', 'name = "base"\ncolour = "red"', "colour", ["allowed keys here", "vehicles"],
                 id="unknown-top-level-key"),
    pytest.param('name = "alpha"', 'name = "alpha"\ncolour = "red"', "vehicles[0].colour", ["allowed keys here", "max_bank"],
                 id="unknown-vehicle-key"),
    pytest.param('method = "auto"', 'method = "auto"\nfuel = 3.0', "vehicles[0].plan.fuel", ["allowed keys here", "max_length"],
                 id="unknown-plan-key"),
    pytest.param("lon = -84.05 }", "lon = -84.05, alt = 3.0 }", "world.origin.alt", ["allowed keys here", "lat, lon"],
                 id="unknown-origin-key"),
    pytest.param("speed = 52.0\n", "", "vehicles[0].speed", ["missing", "m/s"], id="missing-speed"),
    pytest.param('name = "base"\n', "", "name", ["missing", "letters, digits"], id="missing-name"),
    pytest.param("kind = \"radar\"\n", "", "threats[0].kind", ["missing", "'radar', 'passive'"], id="missing-kind"),
    pytest.param("[world]\norigin = { lat = 39.78, lon = -84.05 }\n", "", "world", ["missing", "origin"],
                 id="missing-world"),
    pytest.param("start = { east = 10000.0, north = 0.0 }", "start = { east = 10000.0 }", "vehicles[0].start.north",
                 ["missing", "m"], id="missing-north"),
    pytest.param("speed = 52.0", 'speed = "fast"', "vehicles[0].speed", ["expected a number in (0, 1000] m/s", "string"],
                 id="string-as-number"),
    pytest.param("altitude = 1500.0", "altitude = true", "vehicles[0].altitude", ["expected a number in [100, 20000] m", "boolean"],
                 id="bool-as-number"),
    pytest.param("east = 0.0\n", "east = false\n", "threats[0].east", ["expected a number", "boolean"],
                 id="bool-as-threat-east"),
    pytest.param("start = { east = 10000.0, north = 0.0 }", "start = [10000.0, 0.0]", "vehicles[0].start",
                 ["expected a table", "east, north"], id="array-as-point"),
    pytest.param("lat = 39.78", "lat = 91.0", "world.origin.lat", ["out of range", "[-90, 90] deg"], id="lat-out-of-range"),
    pytest.param("lon = -84.05", "lon = -181", "world.origin.lon", ["out of range", "[-180, 180] deg"], id="lon-out-of-range"),
    pytest.param("speed = 52.0", "speed = 0", "vehicles[0].speed", ["out of range", "(0, 1000] m/s"], id="zero-speed"),
    pytest.param("speed = 52.0", "speed = nan", "vehicles[0].speed", ["out of range", "(0, 1000] m/s"], id="nan-speed"),
    pytest.param("altitude = 1500.0", "altitude = 50000.0", "vehicles[0].altitude", ["out of range", "[100, 20000] m"],
                 id="altitude-out-of-range"),
    pytest.param("max_bank = 30.0", "max_bank = 0.0", "vehicles[0].max_bank", ["out of range", "(0, 60] deg"], id="zero-bank"),
    pytest.param("max_bank = 30.0", "max_bank = 61", "vehicles[0].max_bank", ["out of range", "(0, 60] deg"], id="steep-bank"),
    pytest.param('heading = "plan"', 'heading = "north"', "vehicles[0].heading", ["[0, 360] deg", '"plan"'], id="heading-word"),
    pytest.param('heading = "plan"', "heading = 400.0", "vehicles[0].heading", ["out of range", "[0, 360] deg"],
                 id="heading-out-of-range"),
    pytest.param("timeout = 400.0", "timeout = -5.0", "run.timeout", ["out of range", "> 0 s"], id="negative-timeout"),
    pytest.param('guidance_law = "feedback"', 'guidance_law = "pursuit"', "run.guidance_law", ["'feedback', 'open-loop'"],
                 id="unknown-guidance-law"),
    pytest.param("timeout = 400.0", "timeout = 400.0\nguidance_rate = 7.0", "run.guidance_rate", ["whole n >= 1"],
                 id="guidance-rate-not-dividing"),
    pytest.param("timeout = 400.0", "timeout = 400.0\ndt = 0.5", "run.dt", ["out of range", "[0.0001, 0.05] s"], id="dt-too-big"),
    pytest.param("timeout = 400.0", "timeout = 400.0\ndt = 1e-300", "run.dt", ["out of range", "[0.0001, 0.05] s"],
                 id="dt-too-small"),
    pytest.param('name = "alpha"', 'name = "alpha"\naircraft = "c173"', "vehicles[0].aircraft",
                 ["'c173' is not a JSBSim model", "supported: 787-8, J3Cub, OV10, c172x"], id="unknown-aircraft"),
    pytest.param('name = "alpha"', 'name = "alpha"\naircraft = "f16"', "vehicles[0].aircraft",
                 ["no tuned inner loops", "supported:"], id="untuned-aircraft"),
    pytest.param("altitude = 1500.0", "altitude = 9000.0", "vehicles[0].altitude", ["(0, 4000] m", "c172x"],
                 id="altitude-beyond-model"),
    pytest.param("speed = 52.0", "speed = 900.0", "vehicles[0].speed", ["[30, 80] m/s", "c172x"], id="speed-beyond-model"),
    pytest.param("lat = 39.78", "lat = 89.95", "world.origin.lat", ["(-89.9, 89.9) deg", "singular at a pole"],
                 id="polar-origin"),
    pytest.param('kind = "radar"', 'kind = "sam"', "threats[0].kind", ["'radar', 'passive'"], id="unknown-threat-kind"),
    pytest.param("north = 0.0\n\n[[vehicles]]", "north = 0.0\npower = 0.0\n\n[[vehicles]]", "threats[0].power", ["out of range", "> 0"],
                 id="zero-power"),
    pytest.param('method = "auto"', 'method = "best"', "vehicles[0].plan.method", ["'auto', 'closed-form', 'constrained', 'global', 'keep-in', 'direct', 'minimax', 'voronoi'"],
                 id="unknown-method"),
    pytest.param('name = "alpha"', 'name = "alpha/1"', "vehicles[0].name", ["letters, digits, '_' or '-'"], id="name-with-slash"),
    pytest.param('name = "alpha"', 'name = "alpha"\naircraft = ""', "vehicles[0].aircraft",
                 ["must not be empty", "JSBSim"], id="empty-aircraft"),
    pytest.param('method = "auto"', 'method = "auto"\nmax_length = 20000.0\nlength = 15000.0', "vehicles[0].plan",
                 ["at most one of them"], id="max-length-and-length"),
    pytest.param('method = "auto"', 'method = "auto"\nmax_length = 5000.0', "vehicles[0].plan.max_length",
                 ["straight line", ">= 7653"], id="max-length-below-distance"),
    pytest.param('method = "auto"', 'method = "auto"\nmax_range = 9000.0', "vehicles[0].plan.max_range",
                 ["beyond max_range = 9000 m", "within max_range of every threat"], id="max-range-excludes-start"),
    pytest.param("[run]", "[environment]\nwind = { from = 90.0, speed = 60.0 }\n\n[run]", "environment.wind.speed",
                 ["must be below 0.8 x the airspeed 52 m/s"], id="wind-faster-than-vehicle"),
    pytest.param("[run]", "[environment]\nwind = { from = 90.0, speed = 45.0 }\n\n[run]", "environment.wind.speed",
                 ["must be below 0.8 x the airspeed 52 m/s", "c172x"], id="wind-too-strong-to-fly"),
    pytest.param("[run]", "[environment]\nwind = { from = 90.0, speed = 10.0, gust = 3.0 }\n\n[run]", "environment.wind.gust",
                 ["allowed keys here", "from, speed"], id="unknown-wind-key"),
    pytest.param("start = { east = 10000.0, north = 0.0 }", "start = { east = 0.5, north = 0.5 }", "vehicles[0].start",
                 ["more than 1 m", "from every threat"], id="start-on-threat"),
    pytest.param(BASE_GOAL, "goal = { east = 0.0, north = 0.0 }", "vehicles[0].goal", ["more than 1 m", "from every threat"],
                 id="goal-on-threat"),
    pytest.param(BASE_GOAL, "goal = { east = 10000.0, north = 0.0 }", "vehicles[0].goal", ["equals the start",
                 "more than 1 m from the start"], id="start-equals-goal"),
    pytest.param(BASE_GOAL, "goal = { east = 10000.0, north = 100.0 }", "vehicles[0].goal", ["capture_radius"],
                 id="goal-inside-capture-radius"),
    pytest.param(BASE_GOAL, goal_at(10000.0, 75.0), "vehicles[0].plan", ["no optimal path", "theta_f = 75",
                 "theta_f < 60 deg", "max_length"], id="radar-beyond-60"),
    pytest.param(BASE_GOAL, goal_at(10000.0, -60.0), "vehicles[0].plan", ["no optimal path", "theta_f < 60 deg",
                 "max_length"], id="radar-at-60-clockwise"),
]


@pytest.mark.parametrize("old, new, field, allowed", REJECTIONS)
def test_rejections_name_file_field_and_what_is_allowed(tmp_path, old, new, field, allowed):
    error = rejection(tmp_path, edited(old, new))
    assert error.field == field
    assert f": {field}: " in str(error)
    for fragment in allowed:
        assert fragment in str(error), (fragment, str(error))


def test_passive_sensor_at_180_deg_needs_a_length_option(tmp_path):
    passive = edited('kind = "radar"', 'kind = "passive"')
    opposite = passive.replace(BASE_GOAL, "goal = { east = -10000.0, north = 0.0 }")
    error = rejection(tmp_path, opposite)
    assert error.field == "vehicles[0].plan"
    assert "180 deg" in str(error) and "max_length" in str(error)
    # the same problem with a fuel limit is well posed and loads; 179 deg loads without one
    load_scenario(write(tmp_path, opposite.replace('method = "auto"', 'method = "auto"\nmax_length = 40000.0'), "ok.toml"))
    at_179 = passive.replace(BASE_GOAL, goal_at(10000.0, 179.0)).replace("timeout = 400.0", "timeout = 1e5")
    load_scenario(write(tmp_path, at_179, "ok179.toml"))  # its plan is 3580 km long: 68844 s at 52 m/s


def test_radar_limit_is_the_polar_angle_seen_from_the_radar(tmp_path):
    # Radar off the origin: 59 deg round it loads, 61 deg does not; checked against plain vector maths.
    radar_at = "east = 3000.0\nnorth = -2000.0\n"
    text = edited("east = 0.0\nnorth = 0.0\n", radar_at)
    for angle_deg, ok in ((59.0, True), (61.0, False), (-59.0, True), (-61.0, False)):
        start = np.array([3000.0, -2000.0]) + 9000.0 * np.array([0.0, 1.0])  # due north of the radar
        a = math.radians(90.0 + angle_deg)
        goal = np.array([3000.0, -2000.0]) + 12000.0 * np.array([math.cos(a), math.sin(a)])
        u, w = start - [3000.0, -2000.0], goal - [3000.0, -2000.0]
        assert math.degrees(math.acos(u @ w / np.linalg.norm(u) / np.linalg.norm(w))) == pytest.approx(abs(angle_deg))
        case = text.replace("start = { east = 10000.0, north = 0.0 }", f"start = {{ east = {float(start[0])!r}, north = {float(start[1])!r} }}")
        case = case.replace(BASE_GOAL, f"goal = {{ east = {float(goal[0])!r}, north = {float(goal[1])!r} }}")
        case = case.replace("timeout = 400.0", "timeout = 2000.0")  # the 59 deg plan is 66.6 km long
        path = write(tmp_path, case, f"case{angle_deg}.toml")
        if ok:
            load_scenario(path)
        else:
            with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.plan: no optimal path"):
                load_scenario(path)


@pytest.mark.parametrize("angle_deg", [59.9999999, -59.99999])
def test_an_angle_within_a_microradian_of_the_radar_limit_counts_as_at_it(tmp_path, angle_deg):
    assert math.radians(60.0 - abs(angle_deg)) < 1e-6
    error = rejection(tmp_path, edited(BASE_GOAL, goal_at(10000.0, angle_deg)))
    assert error.field == "vehicles[0].plan" and "no optimal path" in str(error)


def test_radar_beyond_60_loads_with_a_fuel_limit(tmp_path):
    text = edited(BASE_GOAL, goal_at(10000.0, 75.0)).replace('method = "auto"', 'method = "auto"\nmax_length = 30000.0')
    scenario = load_scenario(write(tmp_path, text))
    assert scenario.vehicles[0].plan.max_length == 30000.0
    assert scenario.vehicles[0].plan.kwargs() == {"method": "auto", "max_length": 30000.0, "length": None,
                                                  "max_range": None, "length_weight": None, "options": {}}


def test_duplicate_vehicle_names_are_rejected(tmp_path):
    second = BASE[BASE.index("[[vehicles]]"):BASE.index("[run]")]
    text = BASE.replace("[run]", second + "[run]")
    error = rejection(tmp_path, text)
    assert error.field == "vehicles[1].name"
    assert "vehicles[0]" in str(error) and "unique" in str(error)


def test_toml_syntax_error_names_file_and_line(tmp_path):
    error = rejection(tmp_path, edited("speed = 52.0", "speed = = 52.0"))
    assert error.field is None
    line = BASE.splitlines().index("speed = 52.0") + 1
    assert "TOML syntax error" in str(error) and f"line {line}" in str(error)


def test_missing_file_is_a_scenario_error(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(ScenarioError, match="no such scenario file") as info:
        load_scenario(missing)
    assert info.value.source == str(missing) and info.value.field is None


def test_base_scenario_values_in_si_units():
    s = parse_scenario(BASE, source="base.toml")
    assert s.source == "base.toml" and s.path is None and s.text == BASE
    assert (s.name, s.description, s.origin_lat, s.origin_lon) == ("base", "test scenario", 39.78, -84.05)
    (threat,) = s.threats
    assert isinstance(threat, guidance.Radar) and (threat.east, threat.north, threat.up, threat.power) == (0, 0, 0, 1)
    (v,) = s.vehicles
    assert v.aircraft == "c172x"  # the default
    assert v.start == (10000.0, 0.0) and v.goal == (7071.068, 7071.068)
    assert v.max_bank == pytest.approx(math.pi / 6) and v.heading is None
    assert (s.wind.speed, s.wind.east, s.wind.north) == (0.0, 0.0, 0.0)
    run = s.run
    assert (run.timeout, run.capture_radius, run.guidance_law) == (400.0, 150.0, "feedback")
    assert run.dt == pytest.approx(1 / 120) and run.guidance_rate == 5.0 and run.steps_per_guidance == 24


def test_integers_are_accepted_as_floats_and_headings_convert_to_radians():
    text = edited("speed = 52.0", "speed = 52").replace('heading = "plan"', "heading = 270")
    v = parse_scenario(text).vehicles[0]
    assert v.speed == 52.0 and isinstance(v.speed, float)
    assert v.heading == pytest.approx(-math.pi / 2)  # 270 deg true, wrapped to (-pi, pi]


def test_optional_sections_take_their_defaults():
    text = BASE[:BASE.index("[vehicles.plan]")]  # no plan table and no [run]
    s = parse_scenario(text)
    assert s.vehicles[0].plan.kwargs() == {"method": "auto", "max_length": None, "length": None, "max_range": None,
                                           "length_weight": None, "options": {}}
    assert (s.run.timeout, s.run.capture_radius, s.run.guidance_law, s.run.guidance_rate) == (1800.0, 150.0, "feedback", 5.0)
    assert s.run.dt == pytest.approx(1 / 120)


@pytest.mark.parametrize("from_deg, east, north", [(270.0, 1.0, 0.0), (0.0, 0.0, -1.0), (90.0, -1.0, 0.0),
                                                   (180.0, 0.0, 1.0), (225.0, math.sqrt(0.5), math.sqrt(0.5))])
def test_wind_vector_points_where_the_air_goes(from_deg, east, north):
    text = BASE.replace("[run]", f"[environment]\nwind = {{ from = {from_deg}, speed = 10 }}\n\n[run]")
    wind = parse_scenario(text).wind
    assert wind.speed == 10.0
    assert (wind.east, wind.north) == pytest.approx((10.0 * east, 10.0 * north), abs=1e-9)
    assert Wind(from_direction=math.radians(from_deg), speed=10.0).east == pytest.approx(10.0 * east, abs=1e-9)


def test_subtable_syntax_is_the_same_as_inline_tables():
    text = edited("start = { east = 10000.0, north = 0.0 }\n", "").replace(
        "[vehicles.plan]", "[vehicles.start]\neast = 10000\nnorth = 0\n\n[vehicles.plan]")
    assert parse_scenario(text).vehicles[0].start == (10000.0, 0.0)


def test_plan_vehicle_plans_the_closed_form_and_converts_planning_errors(tmp_path):
    s = parse_scenario(BASE, source="base.toml")
    p = plan_vehicle(s, 0)
    # Hebert's radar optimum cost, Eq. 3.7 with Ro = Rf: sqrt(2 - 2 cos 3 theta_f) / (3 Ro^3)
    r0 = 10000.0
    theta_f = math.atan2(7071.068, 7071.068)
    assert p.cost == pytest.approx(math.sqrt(2.0 - 2.0 * math.cos(3.0 * theta_f)) / (3.0 * r0**3), rel=1e-6, abs=0.0)
    assert p.start == (10000.0, 0.0) and p.goal == (7071.068, 7071.068)
    # The closed-form optimum (13.2 km) is longer than this fuel limit: guidance says so without a solve,
    # so the file is rejected when loaded, on the planner it names.
    text = edited('method = "auto"', 'method = "closed-form"\nmax_length = 10000.0')
    error = rejection(tmp_path, text)
    assert error.field == "vehicles[0].plan.method"
    assert "13229 m long, above max_length = 10000 m" in str(error) and "'constrained'" in str(error)
    # Longer than the longest minimising path (18.16 km here, Proposition 5.3.1): only the solve finds
    # out, and plan_vehicle reports it on the field, naming the file and the bound.
    text = edited('method = "auto"', 'method = "constrained"\nlength = 900000.0').replace("timeout = 400.0",
                                                                                       "timeout = 2e4")
    too_long = load_scenario(write(tmp_path, text))
    with pytest.raises(ScenarioError) as info:
        plan_vehicle(too_long, 0)
    assert info.value.field == "vehicles[0].plan.length" and str(tmp_path / "case.toml") in str(info.value)
    assert "cannot plan vehicle 'alpha'" in str(info.value) and "longest minimising path" in str(info.value)
    assert "allowed: <= 18158.4 m" in str(info.value)
    with pytest.raises(IndexError, match="1 vehicle"):
        plan_vehicle(s, 1)


# --- the shipped scenarios ------------------------------------------------------------------------

SHIPPED = ["radar_symmetric", "radar_symmetric_open_loop", "radar_asymmetric", "passive_90", "radar_crosswind",
           "radar_crosswind_open_loop", "radar_heading_offset", "radar_heading_offset_open_loop",
           "radar_asymmetric_ov10", "two_vehicles", "radar_detection", "radar_escape_circle"]
# Shipped files whose vehicles need a numerical planner (chapter V), by planner.
SHIPPED_NUMERICAL = {"radar_exact_length": "constrained", "radar_130_max_length": "constrained",
                     "passive_fuel_limit": "constrained", "radar_130_max_range": "keep-in",
                     "two_radars_between": "global", "two_radars_around": "global", "two_radars_unequal": "global",
                     "radar_field_global": "global", "radar_field_geojson": "global", "radar_field_direct": "direct",
                     "radar_field_minimax": "minimax", "minimax_trap": "minimax",
                     "radar_border_fuel_limit": "constrained"}
# Over terrain (issue 24): one radar and a fuel limit, planned terrain-blind (the constrained planner) and
# terrain-aware (the global planner, the only one that plans over terrain).
SHIPPED_NUMERICAL |= {"terrain_jacksboro_blind": "constrained", "terrain_jacksboro_aware": "global"}
# Shipped classification missions (chapter VII): minimum-time looks, whatever the vehicles' planners.
SHIPPED_MISSIONS = {name: "min-time" for name in ("classify_two_looks", "classify_swerve", "classify_cooperative",
                                                   "classify_two_looks_wind")}
# A rendezvous flies exact lengths V_i T*: the constrained planner around one radar, the extremal
# family of the length-constrained problem between two.
SHIPPED_MISSIONS |= {"rendezvous_two_ship": "constrained", "rendezvous_four_around_radar": "constrained",
                     "rendezvous_three_two_radars": "extremal"}
# A re-planning transit (issue 26): the take-off plan of the one radar known then, by the global planner
# (it takes the length_weight); in flight it re-plans when the second radar pops up.
SHIPPED_MISSIONS |= {"popup_transit": "global"}
# Position estimates that converge on approach (issue 26): each update re-plans, by the global planner.
SHIPPED_MISSIONS |= {"refined_positions": "global"}


def polar(threat: guidance.Threat, point: tuple[float, float]) -> np.ndarray:
    return np.asarray(point) - [threat.east, threat.north]


def geometry(s) -> tuple[float, float, float]:
    """Start range, goal range (m) and signed polar angle from start to goal (deg, + counter-clockwise)."""
    (threat,), (v,) = s.threats, s.vehicles
    u, w = polar(threat, v.start), polar(threat, v.goal)
    angle = math.degrees(math.atan2(u[0] * w[1] - u[1] * w[0], u @ w))
    return float(np.linalg.norm(u)), float(np.linalg.norm(w)), angle


def test_every_shipped_file_loads_and_is_named_after_its_file():
    """Names, paths and run options here; each file's planner and its timeout against the planned flight
    time are checked on the plans tests/test_missions.py makes once (planning every file twice cost 18 s)."""
    found = find_scenarios([SCENARIOS])
    assert sorted(p.stem for p in found) == sorted(SHIPPED + list(SHIPPED_NUMERICAL) + list(SHIPPED_MISSIONS))
    for path in found:
        s = load_scenario(path)
        assert s.name == path.stem and s.path == path and s.description
        assert s.run.capture_radius == 150.0


@pytest.mark.parametrize("name, kind, r0, rf, angle", [
    ("radar_symmetric", "radar", 10000, 10000, 45), ("radar_asymmetric", "radar", 8000, 16000, -30),
    ("passive_90", "passive", 10000, 10000, 90), ("radar_asymmetric_ov10", "radar", 8000, 16000, -30),
])
def test_shipped_geometries(name, kind, r0, rf, angle):
    s = load_scenario(SCENARIOS / f"{name}.toml")
    assert s.threats[0].kind == kind and s.threats[0].power == 1.0
    assert geometry(s) == pytest.approx((r0, rf, angle), abs=1e-2)


def test_variants_differ_from_their_base_only_where_intended():
    def body(name: str) -> dict:
        data = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
        data.pop("name"), data.pop("description")
        return data

    symmetric = body("radar_symmetric_open_loop")
    assert symmetric["run"]["guidance_law"] == "open-loop"
    for name in ("radar_crosswind", "radar_heading_offset"):
        for suffix, law in (("", "feedback"), ("_open_loop", "open-loop")):
            data = body(name + suffix)
            assert data["run"]["guidance_law"] == law
            assert data["threats"] == symmetric["threats"]
            assert data["vehicles"][0]["start"] == symmetric["vehicles"][0]["start"]
            assert data["vehicles"][0]["goal"] == symmetric["vehicles"][0]["goal"]
    ov10, c172 = load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml"), load_scenario(SCENARIOS / "radar_asymmetric.toml")
    assert ov10.vehicles[0].aircraft == "OV10" and c172.vehicles[0].aircraft == "c172x"
    assert (ov10.vehicles[0].speed, ov10.vehicles[0].altitude) == (90.0, 2500.0)
    assert (c172.vehicles[0].speed, c172.vehicles[0].altitude) == (52.0, 1500.0)


def test_crosswind_blows_across_the_planned_departure():
    for name in ("radar_crosswind", "radar_crosswind_open_loop"):
        s = load_scenario(SCENARIOS / f"{name}.toml")
        course = plan_vehicle(s, 0).departure_course
        along = s.wind.east * math.sin(course) + s.wind.north * math.cos(course)
        assert s.wind.speed == 10.0 and abs(along) < 1e-3  # m/s; the goal is written to 1 mm


def test_heading_offset_is_30_deg_from_the_planned_departure():
    for name in ("radar_heading_offset", "radar_heading_offset_open_loop"):
        s = load_scenario(SCENARIOS / f"{name}.toml")
        course = plan_vehicle(s, 0).departure_course
        offset = guidance.wrap_angle(s.vehicles[0].heading - course)
        assert abs(math.degrees(offset)) == pytest.approx(30.0, abs=1e-3)


# Every field of the format, by table (the declaration's paths, e.g. "vehicles.plan" -> {"method", ...});
# the example file shows all of them. tests/test_schema.py checks FORMAT.md against the same declaration.
FIELDS: dict[str, set[str]] = {}
for _path in field_docs(ScenarioFile):
    _table, _, _key = _path.rpartition(".")
    FIELDS.setdefault(_table, set()).add(_key)
# length (exact) excludes max_length and forces the constrained planner; max_range forces the direct
# planner: the example shows them as commented lines.
COMMENTED_ONLY = {"length", "max_range", "length_weight", "step"}


def test_a_minimax_step_is_refused_for_another_planner_naming_the_field(tmp_path):
    text = (SCENARIOS / "radar_field_minimax.toml").read_text()
    assert load_scenario(SCENARIOS / "radar_field_minimax.toml").vehicles[0].plan.step == 2500.0
    other = text.replace('method = "minimax"', 'method = "global"', 1)
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.plan\.step: method 'global' takes no option 'step'; "
                                            r"its options: none"):
        parse_scenario(other, "field.toml")


def test_example_file_has_every_field_with_a_comment():
    text = EXAMPLE.read_text()
    data = tomllib.loads(text)
    lines = text.splitlines()
    for table, keys in FIELDS.items():
        if table.startswith("rendezvous"):  # a rendezvous needs two vehicles: rendezvous_two_ship.toml shows it
            continue
        if table == "threats.known_position":  # a re-planning flight's: popup_transit.toml shows appearances
            continue
        if table in ("vehicles.goal_line", "vehicles.goal_circle"):  # instead of goal: their shipped files show them
            shown = tomllib.loads((SCENARIOS / ("radar_border_fuel_limit.toml" if table.endswith("line")
                                                else "radar_escape_circle.toml")).read_text())
            assert set(shown["vehicles"][0][table.split(".")[1]]) == keys
            continue
        if table in ("vehicles.start", "vehicles.goal"):  # east and north here; radar_field_geojson.toml: lat, lon
            geodetic = tomllib.loads((SCENARIOS / "radar_field_geojson.toml").read_text())["vehicles"][0]
            assert set(data["vehicles"][0][table.split(".")[1]]) | set(geodetic[table.split(".")[1]]) == keys
            continue
        keys = keys - {"rendezvous"} if table == "" else keys
        if table.startswith("classification"):  # a mission changes what the example flies: commented out
            prefix = "# target = {" if table == "classification.target" else "# "
            for key in keys:
                assert any(line.startswith(prefix) and (f"{key} = " in line) for line in lines), (table, key)
            continue
        if table.startswith("dispersions"):  # a campaign's: campaigns/radar_symmetric_turbulence.toml shows them
            continue
        if table == "terrain":  # flown over real ground: tests/data/terrain_jacksboro.toml shows every key
            shown = tomllib.loads(TERRAIN_EXAMPLE.read_text())
            assert set(shown["terrain"]) == keys and "above_ground" in shown["threats"][0]
            continue
        if table in ("threats.detection", "vehicles.signature"):  # metered in flight: commented out, inline
            name = table.split(".")[1]
            (line,) = [line for line in lines if line.startswith(f"# {name} = {{")]
            assert all(key in line for key in keys), (table, keys)  # a signature's kinds take different keys
            continue
        keys = keys - {"dispersions", "terrain"} if table == "" else keys
        node = data
        for part in filter(None, table.split(".")):
            node = node[part][0] if isinstance(node[part], list) else node[part]
        present = set(node)
        # a pop-up threat's keys make the example a re-planning flight (popup_transit.toml shows them), and
        # above_ground needs a [terrain] table (tests/data/terrain_jacksboro.toml shows a threat's,
        # tests/data/terrain_following.toml a vehicle's); a vehicle has one goal:
        # radar_border_fuel_limit.toml and radar_escape_circle.toml show goal_line and goal_circle;
        # threats from a file (file) replace the [[threats]] tables (radar_field_geojson.toml shows it)
        if table == "vehicles":
            following = tomllib.loads((TERRAIN_EXAMPLE.parent / "terrain_following.toml").read_text())
            assert "above_ground" in following["vehicles"][0] and "altitude" not in following["vehicles"][0]
        keys = (keys - {"detection", "appears_at", "appears_within", "known_position", "refines_within",
                        "above_ground", "file"}
                if table == "threats" else keys - {"signature", "above_ground", "goal_line", "goal_circle"}
                if table == "vehicles" else keys)
        if table == "vehicles.plan":  # a re-planning flight's period: refined_positions.toml shows it, commented
            keys = keys - {"replan_period"}
            assert any(line.startswith("# replan_period = ")
                       for line in (SCENARIOS / "refined_positions.toml").read_text().splitlines())
        if table in ("vehicles.plan", "run"):  # a key that only makes sense in some files is commented out
            commented = COMMENTED_ONLY if table == "vehicles.plan" else {"check_feasibility"}
            # run.map changes only the log (tests/test_map_layers.py flies it): not in the shipped example, whose
            # logs stay byte for byte as they were
            assert present == keys - commented - {"map"}
            for key in commented:
                assert any(line.startswith(f"# {key} = ") for line in text.splitlines()), key
        else:
            assert present == keys - ({"classification"} if table == "" else set()), table
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            assert "#" in line, f"no comment on: {line}"


# --- find_scenarios -------------------------------------------------------------------------------

def test_find_scenarios_walks_folders_sorts_and_deduplicates(tmp_path):
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "deep").mkdir()
    for rel in ("z.toml", "b/a.toml", "b/deep/c.toml"):
        (tmp_path / rel).write_text(BASE)
    (tmp_path / "notes.txt").write_text("not a scenario")
    found = find_scenarios([tmp_path / "b", tmp_path, str(tmp_path / "z.toml")])
    assert found == sorted([tmp_path / "z.toml", tmp_path / "b" / "a.toml", tmp_path / "b" / "deep" / "c.toml"])
    assert find_scenarios([tmp_path / "b" / "deep"]) == [tmp_path / "b" / "deep" / "c.toml"]
    with pytest.raises(ScenarioError, match="no such scenario file or folder") as info:
        find_scenarios([tmp_path / "missing"])
    assert info.value.source == str(tmp_path / "missing")
    with pytest.raises(ScenarioError, match=r"\.toml"):
        find_scenarios([tmp_path / "notes.txt"])


# --- inputs that validate and then fail or hang (issue 9) ----------------------------------------

def test_a_plan_too_long_for_the_timeout_is_rejected_at_load(tmp_path):
    # theta_f = 59.999 deg about a radar, Ro = Rf = 10 km: the closed form is 797.9 km long, 15341 s at
    # 52 m/s less the capture radius; with timeout = 1800 s the flight could only time out
    text = edited(BASE_GOAL, goal_at(10000.0, 59.999)).replace("timeout = 400.0", "timeout = 1800.0")
    error = rejection(tmp_path, text)
    assert error.field == "run.timeout"
    assert "'alpha'" in error.reason and "797.916 km long" in error.reason and "timeout >= 15341" in error.reason
    # enough time loads; so does check_feasibility = false (to see the timeout happen)
    load_scenario(write(tmp_path, text.replace("timeout = 1800.0", "timeout = 15400.0"), "enough.toml"))
    load_scenario(write(tmp_path, text.replace("[run]", "[run]\ncheck_feasibility = false"), "on_purpose.toml"))


def test_the_timeout_bound_counts_the_wind_the_capture_radius_and_an_exact_length(tmp_path):
    # the shipped closed form is 13229 m: (13229 - 150) / 52 = 251.5 s; a 20 m/s tailwind at best, 181.7 s
    base = edited("timeout = 400.0", "timeout = 250.0")
    assert rejection(tmp_path, base).field == "run.timeout"
    windy = base + '\n[environment]\nwind = { from = 0.0, speed = 20.0 }\n'
    load_scenario(write(tmp_path, windy, "windy.toml"))
    # an exact length is the plan's length (the constrained planner is not run at load)
    exact = edited('method = "auto"', 'method = "auto"\nlength = 30000.0')
    error = rejection(tmp_path, exact)
    assert error.field == "run.timeout" and "plan.length is 30 km long" in error.reason


def test_a_guidance_rate_too_low_for_the_aircraft_is_rejected(tmp_path):
    # c172x at 52 m/s, 30 deg bank: 90 deg in 14.42 s, so at least 4 / 14.42 = 0.2773 Hz; 0.25 Hz is
    # a whole 480 steps of 1/120 s (the old check passed it) and leaves the aircraft 4 s unguided
    error = rejection(tmp_path, edited('guidance_law = "feedback"', 'guidance_law = "feedback"\nguidance_rate = 0.25'))
    assert error.field == "run.guidance_rate"
    assert "turns 90 deg in 14.4 s" in error.reason and "at least 0.2773 Hz" in error.reason
    assert "e.g. 0.277778 Hz" in error.reason  # 1 / (432 steps of 1/120 s), the lowest valid rate above it
    load_scenario(write(tmp_path, edited('guidance_law = "feedback"', 'guidance_law = "feedback"\n'
                                         'guidance_rate = 0.277777777778'), "ok.toml"))
    # a period longer than the timeout: the first update at t = 0 would be the only one before it
    slow = edited('guidance_law = "feedback"', 'guidance_law = "feedback"\nguidance_rate = 0.3\n'
                  'check_feasibility = false').replace("timeout = 400.0", "timeout = 3.0")
    error = rejection(tmp_path, slow)
    assert error.field == "run.guidance_rate" and "longer than run.timeout = 3 s" in error.reason


def test_an_open_loop_law_for_a_polyline_plan_is_an_error(tmp_path):
    # the constrained planner's plan is a polyline: only the path follower flies it (before, the
    # open-loop law asked for was silently replaced by the path follower)
    text = edited('method = "auto"', 'method = "auto"\nmax_length = 12500.0')
    error = rejection(tmp_path, text.replace('guidance_law = "feedback"', 'guidance_law = "open-loop"'))
    assert error.field == "run.guidance_law"
    assert "'alpha' gets a 'constrained' plan" in error.reason and "'feedback' or 'path-follower'" in error.reason
    load_scenario(write(tmp_path, text, "feedback.toml"))  # closed loop: the path follower flies it
    follower = load_scenario(write(tmp_path, text.replace('"feedback"', '"path-follower"'), "follower.toml"))
    assert follower.run.guidance_law == "path-follower"
    assert guidance.build_law(plan_vehicle(follower, 0), follower.run.guidance_law).name == "path-follower"
    load_scenario(write(tmp_path, edited('guidance_law = "feedback"', 'guidance_law = "open-loop"'), "cf.toml"))


def test_many_threats_try_a_bounded_number_of_polar_families():
    from rosefly.guidance.planners.direct import screening, transcription

    # 20 radars round a ring about the start-goal line: each sees start and goal > 10 deg apart
    threats = [guidance.Radar(east=5000.0 + 4000.0 * math.cos(2 * math.pi * k / 20),
                              north=4000.0 * math.sin(2 * math.pi * k / 20)) for k in range(20)]
    problem = guidance.PlanningProblem((0.0, 0.0), (10000.0, 0.0), threats, max_length=20000.0)
    candidates = screening._candidate_problems(transcription._normalised(problem))
    polar = [c.polar_threat for c in candidates if c.family == "polar"]
    assert len(candidates) == 1 + screening.MAX_POLAR_FAMILIES and len(polar) == screening.MAX_POLAR_FAMILIES
    # the kept ones expose the straight line most: the radars nearest it (k near 5 and 15 lie on it)
    nearest = sorted(range(20), key=lambda k: abs(math.sin(2 * math.pi * k / 20)))[:screening.MAX_POLAR_FAMILIES]
    assert set(polar) == set(nearest)
