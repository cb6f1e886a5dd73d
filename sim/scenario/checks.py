"""The checks of a scenario that span several fields, run after its file is decoded.

A goal beyond the capture radius, a guidance rate that divides the JSBSim rate and is fast enough
for the aircraft's turns, a guidance law that flies the plan, a plan that can arrive before the
timeout, the aircraft's envelope (as measured by flying it, ``aircraft/envelope_table.py``), the
extent of the planning plane and the well-posedness of each planning problem. Each raises a
:class:`~rosefly.sim.scenario.model.ScenarioError` naming the file, the field (a path such as
``vehicles[1].plan.max_length``) and what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from rosefly import aircraft
from rosefly import guidance
from rosefly.aircraft.envelope import measured_problems
from rosefly.aircraft.geodesy import PLANAR_EXPOSURE_TOLERANCE, planar_extent
from rosefly.guidance.planners.closed_form_plan import accepts as closed_form_accepts
from rosefly.guidance.laws import FOLLOWER
from rosefly.guidance.planners import check_options, planner as planner_entry

from .model import RunOptions, ScenarioError, TerrainSpec, VehicleSpec, Wind

__all__ = ["OPEN_LOOP_LAWS", "POLYLINE_PLANNERS", "MIN_GUIDANCE_TICKS_PER_QUARTER_TURN", "CLEARANCE", "check_names",
           "check_rates", "check_guidance_rate", "check_end_points", "check_problem", "check_law",
           "check_flight_time", "check_aircraft", "check_extent", "check_scan_periods", "vehicle_problem", "problem_field", "planning_reason"]

OPEN_LOOP_LAWS = ("open-loop",)
"""The built-in laws that fly closed-form plans only and have no stand-in for a polyline: a file that
names one for a polyline plan is an error. ("feedback" asks for closed-loop guidance: the optimal
feedback heading law for a closed-form plan, the path follower, a feedback law on the path, for a
polyline.)"""
POLYLINE_PLANNERS = ("constrained", "direct")
"""The built-in planners whose plans are polylines (flown by the path follower only)."""

MIN_GUIDANCE_TICKS_PER_QUARTER_TURN = 4
"""Guidance updates at least this many times in the time a vehicle takes to turn 90 deg at its
bank limit: between two updates the inner loops hold the last turn-rate command, so the heading
may move by up to 90 / 4 = 22.5 deg unobserved (the course error the feedback laws and the path
follower correct is then at most of that order, not a whole turn)."""

CLEARANCE = 1.0
"""m: start and goal must be farther than this from every threat."""
# 1 / (dt * guidance_rate) must be a whole number of FDM steps to this relative tolerance.
STEP_TOLERANCE = 1.0e-3


def check_names(source: str, vehicles: Sequence[VehicleSpec]) -> None:
    """Vehicle names are unique (they name log files and topics)."""
    seen: dict[str, int] = {}
    for i, v in enumerate(vehicles):
        if v.name in seen:
            raise ScenarioError(source, f"vehicles[{i}].name", f"{v.name!r} is already the name of "
                                f"vehicles[{seen[v.name]}]; allowed: a name unique within the scenario")
        seen[v.name] = i


def check_rates(source: str, run: RunOptions) -> None:
    """The guidance law runs every whole number of JSBSim steps."""
    steps = 1.0 / (run.dt * run.guidance_rate)  # FDM steps per guidance update
    whole = round(steps)
    if whole < 1 or abs(steps - whole) > STEP_TOLERANCE * whole:
        raise ScenarioError(source, "run.guidance_rate", f"{run.guidance_rate:g} Hz does not divide the JSBSim rate "
                            f"1/dt = {run.fdm_rate:.6g} Hz into a whole number of steps ({steps:.6g}); allowed: a "
                            f"rate 1/(dt * n) for a whole n >= 1, e.g. {run.fdm_rate / max(1, whole):.6g} Hz")


def quarter_turn_time(v: VehicleSpec) -> float:
    """Time vehicle ``v`` takes to turn 90 deg at its bank limit (level coordinated turn), s."""
    return 0.5 * math.pi / aircraft.turn_limits(v.speed, v.max_bank).max_turn_rate


def check_guidance_rate(source: str, run: RunOptions, vehicles: Sequence[VehicleSpec]) -> None:
    """Guidance often enough for the aircraft's turns, and its second update before the timeout.

    The first update is at t = 0, before the aircraft moves; the inner loops then hold its command
    until the next one, so the period bounds how far a vehicle turns unobserved.
    """
    period = 1.0 / run.guidance_rate
    quickest = min(range(len(vehicles)), key=lambda i: quarter_turn_time(vehicles[i]))
    v = vehicles[quickest]
    quarter = quarter_turn_time(v)
    lowest = max(MIN_GUIDANCE_TICKS_PER_QUARTER_TURN / quarter, 1.0 / run.timeout)  # Hz
    if run.guidance_rate >= lowest * (1.0 - 1e-9):
        return
    steps = max(1, math.floor(run.fdm_rate / lowest))  # the lowest valid rate at or above `lowest`
    if period > run.timeout:
        why = f"its period {period:.6g} s is longer than run.timeout = {run.timeout:g} s"
    else:
        why = (f"vehicle {v.name!r} ({v.aircraft} at {v.speed:g} m/s, {math.degrees(v.max_bank):g} deg bank) turns "
               f"90 deg in {quarter:.3g} s, and {period:.6g} s between updates leaves fewer than "
               f"{MIN_GUIDANCE_TICKS_PER_QUARTER_TURN} updates in such a turn")
    raise ScenarioError(source, "run.guidance_rate", f"{run.guidance_rate:g} Hz is too low: {why}; allowed: at "
                        f"least {lowest:.4g} Hz, e.g. {run.fdm_rate / steps:.6g} Hz")


def check_end_points(source: str, i: int, v: VehicleSpec, threats: Sequence[guidance.Threat],
                      run: RunOptions) -> None:
    """Start and goal clear of every threat, and a goal the flight does not capture at once."""
    for key, point in (("start", v.start), (v.goal_field, v.goal)):
        for j, threat in enumerate(threats):
            d = math.hypot(point[0] - threat.east, point[1] - threat.north)
            if d <= CLEARANCE:
                raise ScenarioError(source, f"vehicles[{i}].{key}", f"({point[0]:g}, {point[1]:g}) m is {d:.3g} m "
                                    f"from the {threat.label} threats[{j}] at ({threat.east:g}, {threat.north:g}) m, "
                                    f"where the exposure is infinite; allowed: more than {CLEARANCE:g} m "
                                    "(horizontally) from every threat")
    if v.goal_curve is not None:
        distance = v.goal_curve.distance_to(v.start)
        if distance <= CLEARANCE:
            raise ScenarioError(source, f"vehicles[{i}].{v.goal_field}", f"the start ({v.start[0]:g}, {v.start[1]:g}) m "
                                f"is {distance:.3g} m from the goal curve: nothing to plan; allowed: a start more "
                                f"than {CLEARANCE:g} m from the curve")
        return
    distance = math.dist(v.start, v.goal)
    if distance < CLEARANCE:
        raise ScenarioError(source, f"vehicles[{i}].goal", f"the goal ({v.goal[0]:g}, {v.goal[1]:g}) m equals the "
                            f"start: nothing to plan; allowed: a goal more than {CLEARANCE:g} m from the start")
    if distance <= run.capture_radius:
        raise ScenarioError(source, f"vehicles[{i}].goal", f"the goal is {distance:.6g} m from the start, within "
                            f"run.capture_radius = {run.capture_radius:g} m, so the flight would end at once; "
                            "allowed: a goal farther than the capture radius from the start")


# --- problems that no planner or flight can solve -------------------------------------------------

def vehicle_problem(v: VehicleSpec, threats: Sequence[guidance.Threat],
                    terrain: TerrainSpec | None = None) -> guidance.PlanningProblem:
    """The vehicle's planning problem (raises guidance.PlanningError naming a field of the problem).

    With a goal curve, the problem to its nearest point (:attr:`VehicleSpec.goal`), which the load's
    checks ask guidance about; the plan itself is to the curve (:func:`rosefly.sim.missions.transit.plan_vehicle`).
    With a terrain whose ``planning`` is ``"aware"`` the problem is over that terrain at the vehicle's
    altitude (m above sea level) or, terrain following, its ``above_ground`` height, with its refraction;
    otherwise over open ground.
    """
    p = v.plan
    over = {}
    if terrain is not None and terrain.aware:
        height = {"altitude": v.altitude} if v.above_ground is None else {"above_ground": v.above_ground}
        over = {"terrain": terrain.terrain, "refraction": terrain.refraction, **height}
    return guidance.PlanningProblem(v.start, v.goal, threats, max_length=p.max_length, length=p.length,
                                    max_range=p.max_range, length_weight=p.length_weight, **over)


def problem_field(i: int, field: str | None, goal_field: str = "goal") -> str:
    """The scenario field of a field of vehicle ``i``'s planning problem (``PlanningError.field``).

    ``goal_field`` is the file's name of the vehicle's goal (:attr:`VehicleSpec.goal_field`).
    """
    if field == "goal":
        return f"vehicles[{i}].{goal_field}"
    if field == "start":
        return f"vehicles[{i}].{field}"
    if field == "threats":
        return "threats"
    if field in ("altitude", "above_ground"):  # a problem over terrain (terrain.planning = "aware") flies at its height
        return f"vehicles[{i}].{field}"
    if field == "refraction":
        return "terrain.refraction"
    return f"vehicles[{i}].plan" + (f".{field}" if field else "")


def planning_reason(exc: guidance.PlanningError) -> str:
    """Guidance's message, with what the file may say instead where the remedy is a bound or an option."""
    message = str(exc).rstrip(".")
    if isinstance(exc, guidance.LengthBoundError):
        return f"{message}; allowed: {'>=' if exc.which == 'distance' else '<='} {exc.bound:.6g} m"
    if isinstance(exc, guidance.NoOptimalPathError):
        limit = 180.0 / (exc.exponent - 1)  # the existence limit the error was raised at, deg
        return (f"{message}; allowed: theta_f < {limit:.0f} deg, or plan.max_length, plan.length or plan.max_range (m), "
                "or plan.length_weight")
    return message


def check_problem(source: str, i: int, v: VehicleSpec, threats: Sequence[guidance.Threat],
                  terrain: TerrainSpec | None = None) -> str:
    """Reject vehicle problems that no registered planner can solve as posed, before any flight.

    ``terrain`` is the scenario's (its ``planning`` says whether the problem is over it).

    Whether a problem is well posed (existence theorems, length bounds, a keep-in range that excludes
    an end point, a planner that does not take it) is guidance's to say: it is asked, without a solve.
    """
    p = v.plan
    if p.max_length is not None and p.length is not None:
        raise ScenarioError(source, f"vehicles[{i}].plan", "both max_length and length are given; allowed: at most "
                            "one of them (max_length is a fuel limit, length an exact length)")
    try:
        try:
            name = guidance.check_problem(vehicle_problem(v, threats, terrain), p.method)
        except (guidance.NoOptimalPathError, guidance.LengthBoundError) as exc:
            # A goal curve's stand-in point is one end point of many: whether an optimum exists, or a
            # length is below the longest minimising path, depends on the end point, so planning
            # decides (a length below the distance to the curve is below every end point's: refused).
            if v.goal_curve is None or getattr(exc, "which", None) == "distance":
                raise
            return p.method
        check_options(planner_entry(name), p.options())
        return name
    except guidance.PlanningError as exc:
        raise ScenarioError(source, problem_field(i, exc.field, v.goal_field), planning_reason(exc)) from exc


def check_law(source: str, run: RunOptions, vehicles: Sequence[VehicleSpec], planners: Sequence[str]) -> None:
    """An open-loop law is not asked to fly a polyline plan (the path follower would fly it instead).

    Only built-in planners and laws are judged (what a registered one flies is known after planning).
    """
    if run.guidance_law not in OPEN_LOOP_LAWS:
        return
    for v, name in zip(vehicles, planners):
        if name in POLYLINE_PLANNERS:
            raise ScenarioError(source, "run.guidance_law", f"{run.guidance_law!r} flies closed-form plans only, but "
                                f"vehicle {v.name!r} gets a {name!r} plan (a polyline); allowed: "
                                f"'feedback' or '{FOLLOWER}' (closed-loop; the open-loop law flies closed-form plans only)")


def plan_length_bound(v: VehicleSpec, threats: Sequence[guidance.Threat], planner: str) -> tuple[float, str]:
    """A lower bound on the length of vehicle ``v``'s plan (m), and what it is.

    The closed form's length is :func:`rosefly.guidance.single_threat`'s (microseconds; the path
    itself is planned once, for the flight); an exact length is the length; otherwise the straight line from start
    to goal, which no plan is shorter than.
    """
    if v.goal_curve is not None:  # every path to the curve is at least as long as its distance
        return math.dist(v.start, v.goal), "the distance from the start to the goal curve"
    if planner == "closed-form":
        problem = vehicle_problem(v, threats)
        if closed_form_accepts(problem) is None:
            _, r0, rf, theta_f = problem.polar()
            return guidance.single_threat(r0, rf, theta_f, problem.threats[0].exponent).length, "the closed-form plan"
        # (not reached from load_scenario, whose problem check refuses such a vehicle first)
        return math.dist(v.start, v.goal), "the straight line from start to goal"
    if v.plan.length is not None:
        return v.plan.length, "plan.length"
    return math.dist(v.start, v.goal), "the straight line from start to goal"


def check_flight_time(source: str, v: VehicleSpec, threats: Sequence[guidance.Threat], planner: str, wind: Wind,
                       run: RunOptions) -> None:
    """Reject a plan that cannot be flown within the timeout, even at the airspeed plus the whole wind.

    The flight ends within the capture radius of the goal, so that much of the plan may be left.
    """
    length, what = plan_length_bound(v, threats, planner)
    shortest = max(0.0, length - run.capture_radius) / (v.speed + wind.speed)  # s
    if shortest > run.timeout:
        raise ScenarioError(source, "run.timeout", f"{run.timeout:g} s is too short for vehicle {v.name!r}: "
                            f"{what} is {length / 1000.0:.6g} km long, at least {shortest:.6g} s at "
                            f"{v.speed:g} m/s (+ {wind.speed:g} m/s wind); allowed: a timeout >= {shortest:.6g} s, "
                            f"or a shorter plan (plan.max_length, m), or check_feasibility = false")


_ENVELOPE_FIELDS = {"model": "{v}.aircraft", "altitude": "{v}.altitude", "airspeed": "{v}.speed",
                    "max_bank": "{v}.max_bank", "wind": "environment.wind.speed", "dt": "run.dt",
                    "origin_latitude": "world.origin.lat"}


def check_aircraft(source: str, i: int, v: VehicleSpec, wind: Wind, run: RunOptions, origin_lat: float) -> None:
    """Reject starts the aircraft cannot fly, naming the field: the aircraft package's sanity envelope,
    then (unless ``run.check_feasibility`` is false) the envelope measured by flying the model."""
    problems = aircraft.setup_problems(v.aircraft, run.dt, origin_lat)
    if not problems:
        problems = aircraft.envelope_problems(v.aircraft, altitude=v.altitude, airspeed=v.speed,
                                              max_bank=v.max_bank, wind_speed=wind.speed)
    if not problems and run.check_feasibility:
        problems = measured_problems(v.aircraft, altitude=v.altitude, airspeed=v.speed, max_bank=v.max_bank)
    if problems:
        first = problems[0]
        field = _ENVELOPE_FIELDS[first.quantity].format(v=f"vehicles[{i}]")
        message = first.message
        if first.quantity == "altitude" and v.above_ground is not None:
            # a terrain-following vehicle's start altitude is the terrain under (ahead of) it plus above_ground
            field = f"vehicles[{i}].above_ground"
            message = (f"{v.above_ground:g} m above the terrain puts the start at {v.altitude:.1f} m above sea level "
                       f"(the terrain {v.altitude - v.above_ground:.1f} m): {message}; allowed: an above_ground "
                       f"that keeps the start within the model's envelope")
        raise ScenarioError(source, field, f"{message} (vehicle {v.name!r})")


def check_scan_periods(source: str, run: RunOptions, detectors: Sequence[object]) -> None:
    """Every radar scans at guidance ticks: its scan period a whole number of guidance periods (the
    detection meter evaluates a scan at the tick it falls on, so the scans are neither moved nor missed)."""
    period = 1.0 / run.guidance_rate
    for j, detector in enumerate(detectors):
        if detector is None:
            continue
        ticks = detector.scan_period / period
        if round(ticks) < 1 or abs(ticks - round(ticks)) > STEP_TOLERANCE * max(1.0, round(ticks)):
            near = max(1, round(ticks)) * period
            raise ScenarioError(source, f"threats[{j}].detection.scan_period", f"{detector.scan_period:g} s is "
                                f"not a whole number of guidance periods ({period:g} s at run.guidance_rate = "
                                f"{run.guidance_rate:g} Hz); allowed: a multiple of {period:g} s, e.g. {near:g} s")


def check_extent(source: str, threats: Sequence[guidance.Threat], vehicles: Sequence[VehicleSpec]) -> None:
    """Every threat, start and goal near enough to the origin for the planar exposure to hold to 0.1%
    (:func:`rosefly.aircraft.geodesy.planar_extent` of the largest range exponent among the threats)."""
    exponent = max(t.exponent for t in threats)
    limit = planar_extent(exponent)
    points = [(f"threats[{j}]", (t.east, t.north)) for j, t in enumerate(threats)]
    points += [(f"vehicles[{i}].{key}", getattr(v, key)) for i, v in enumerate(vehicles) for key in ("start", "goal")]
    for field, (east, north) in points:
        distance = math.hypot(east, north)
        if distance > limit:
            raise ScenarioError(source, field, f"({east:g}, {north:g}) m is {distance / 1e3:.4g} km from world.origin; "
                                f"the planning plane (the azimuthal equidistant projection about it) keeps the planar "
                                f"exposure of a range exponent {exponent} correct to {PLANAR_EXPOSURE_TOLERANCE:.1%} "
                                f"only within {limit / 1e3:g} km; allowed: every threat, start and goal within "
                                f"{limit / 1e3:g} km of world.origin (move the origin into the scenario)")
