"""One flight: every vehicle of a scenario flown closed-loop on JSBSim, metered and logged.

The loop, at the scenario's guidance rate (default 5 Hz) and for every vehicle still flying:
read the aircraft's tick record (:meth:`rosefly.aircraft.Aircraft.fix`: JSBSim's values in SI and
the projected position, course and ground speed), call the vehicle's guidance law with it (whatever
law :func:`rosefly.guidance.build_law` chose for the plan: a heading law for a closed-form plan, the
path follower for a polyline, a registered law, or the law the vehicle's mission task names), turn the course command into a turn-rate command
limited to the aircraft's maximum turn rate, buffer the record with the commands; then the
aircraft's inner loops, inside JSBSim, fly the commands for the FDM steps up to the next guidance
tick (Python writes three commands and runs the steps, nothing more). Every 512 ticks (and at the
end) the buffered records become one block: the aircraft states, made from them with NumPy
(:func:`rosefly.aircraft.state.state_block`), go to the vehicle's meters as a
:class:`~rosefly.sim.meters.SampleBlock` (:mod:`rosefly.sim.meters`: the exposure meter and the
others), and the states with the meters' columns to the log
(:meth:`~rosefly.sim.logs.writer.FlightLogWriter.log_states`). A tick costs the read, the law and
the termination checks; everything else is done a block at a time.

:class:`ClosedLoop` is that loop a tick at a time (:meth:`~ClosedLoop.observe`, then :meth:`~ClosedLoop.command`
with the laws' commands or given turn rates): :func:`fly` runs it, :mod:`rosefly.sim.gym` steps it.

A vehicle whose goal is a line or a circle (Sec. 8.3's variable end point) ends *arrived* at the
first guidance tick past the curve (the sign of :meth:`~rosefly.guidance.GoalCurve.side` changed),
or *timeout*; its miss distance is its closest approach to the plan's end. Otherwise a vehicle ends
*arrived* at its closest approach to the goal when that lies within the capture
radius (it flies on through the capture circle until the range to the goal grows, so that its
exposure covers the whole path); *missed* when it went by the goal farther out and is leaving it
(see :func:`_went_by`); *timeout* at the first guidance tick at or after the scenario's timeout
(time counted in whole FDM steps); *ground_strike: ...* at the first tick at which the aircraft is at or
below the scenario's terrain under it (``[terrain]``: JSBSim knows only its sea-level ground); or
*failed: ...* (crash, stall, NaN). The log is closed in
every case, a failed flight included.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rosefly import guidance
from rosefly.guidance.geometry import air_heading, chord_approach
from rosefly.guidance.line_of_sight import STANDARD_REFRACTION
from rosefly.guidance.laws.waypoint_law import WAYPOINTS
from rosefly.guidance.signature import SphereRCS
from rosefly.guidance.terrain_following import terrain_ahead
from rosefly.aircraft import Aircraft, TurnLimits

from rosefly.aircraft.state import RECORD_FIELDS, state_block
from rosefly.aircraft.turbulence import apply_turbulence

from .dispersions import Realisation, StartState
from .logs.files import lock_folder
from .logs.schema import LOOP_FIELDS, check_state_fields
from .logs.status import Status
from .logs.summary import REPORT_FIELDS, VehicleRecord
from .logs.writer import FlightLogWriter
from .meters import Meter, MeterContext, Sample, SampleBlock, build_meters
from .meters.visibility import Visibility, needs_visibility
from .missions.arrival_control import Schedule, arrival_control
from .missions.plan import plan_scenario
from .missions.task import PlanSwitch, VehicleTask
from .scenario.model import Scenario, VehicleSpec
from .scenario.terrain_table import check_paths

LawState, turn_rate_command = guidance.LawState, guidance.turn_rate_command  # called at every tick
CourseCommand, TurnRateCommand = guidance.CourseCommand, guidance.TurnRateCommand

__all__ = ["VehicleReport", "FlightResult", "ClosedLoop", "fly", "meter_context", "visibility_gate",
           "TerrainFollowing"]

VehicleReport = VehicleRecord
"""What one vehicle planned and what it realised: the :class:`rosefly.sim.logs.summary.VehicleRecord` that
a run summary holds per vehicle (one type for the flight, the summary, the report and regression)."""

# A block of samples integrated and logged at once (guidance ticks): 512 ticks, 102 s at 5 Hz (the
# meters', states' and log's per-block costs then weigh little: 3 us a tick less than at 256, in CPU
# time inside a flight; 1024 gained nothing more).
_LOG_BLOCK = 512
# A timeout this close below a whole number of FDM steps (in steps) counts as that number: a dt
# written as a decimal (0.008333333333333333 for 1/120 s) must not move the timeout by a step.
_STEP_ROUNDING = 1e-6
# The order in which _flush assembles the loop's part of a logged row; the meters' columns follow.
_ROW_FIELDS = ("time", "east", "north", "up", "latitude", "longitude", "course", "course_command",
               "course_rate_command", "heading", "bank", "pitch", "airspeed", "ground_speed", "vertical_speed")
if LOOP_FIELDS != _ROW_FIELDS:  # pragma: no cover - a guard against the log schema drifting
    raise ImportError(f"sim.flight assembles log rows as {_ROW_FIELDS}, the log expects {LOOP_FIELDS}")
# What _guide appends to a tick's record (RECORD_FIELDS), in this order, and _flush takes back
_COMMAND_COLUMNS = ("time", "course_command", "curvature_command", "turn_rate_command", "saturated")
# where _guide finds the projected position, course and ground speed, and the height, in a tick record
_EAST, _UP = RECORD_FIELDS.index("east"), RECORD_FIELDS.index("height")
if RECORD_FIELDS[_EAST:_EAST + 4] != ("east", "north", "course", "ground_speed"):  # pragma: no cover
    raise ImportError(f"sim.flight reads east, north, course, ground_speed in a row of a tick record, not {RECORD_FIELDS}")


@dataclass(frozen=True)
class FlightResult:
    """The result of :func:`fly`.

    Attributes
    ----------
    scenario : str
        Scenario name.
    scenario_file : str or None
    log_path : pathlib.Path or None
        The MCAP log of the flight (None for a flight flown with ``log=False``).
    vehicles : tuple of VehicleRecord
        Each vehicle's report, in scenario order.
    loop_seconds, loop_cpu_seconds : float
        Wall-clock and CPU time of the closed loop alone (no planning, loading or trim), s. They
        vary from run to run, so they are not part of the vehicles' reports.
    fdm_steps : int
        JSBSim steps run by the loop, all vehicles together.
    """

    scenario: str
    scenario_file: str | None
    log_path: Path | None
    vehicles: tuple[VehicleRecord, ...]
    loop_seconds: float = 0.0
    loop_cpu_seconds: float = 0.0
    fdm_steps: int = 0

    @property
    def ok(self) -> bool:
        """True when every vehicle arrived within its capture radius."""
        return all(v.status == Status.ARRIVED for v in self.vehicles)


class _Vehicle:
    """The flight state of one vehicle inside the loop (mutable; private to this module).

    Parameters
    ----------
    spec : VehicleSpec
    task : VehicleTask
        What its mission gives it to fly: the plan, a schedule, laws.
    scenario : Scenario
    plane : Aircraft
        Initialised at the vehicle's start.
    meters : sequence of Meter
        The vehicle's meters (:func:`rosefly.sim.meters.build_meters`).
    """

    def __init__(self, spec: VehicleSpec, task: VehicleTask, scenario: Scenario, plane: Aircraft,
                 meters: Sequence[Meter], true_threats: Sequence[guidance.Threat] = ()) -> None:
        plan = task.plan
        self.spec, self.plan, self.plane = spec, plan, plane
        self.limits: TurnLimits = plane.limits
        self.laws, self.preference = task.laws, scenario.run.guidance_law
        self.law = _law(task.laws, plan, self.preference, self.limits.min_turn_radius)
        # the task's re-planner for this flight (asked at every tick), and how often it switched plans
        self.replanner = None if task.replan is None else task.replan(tuple(true_threats), self.limits.min_turn_radius)
        self.replans = 0
        self.meters = tuple(meters)
        # each tick's record (RECORD_FIELDS), then _guide's _COMMAND_COLUMNS
        self.rows: list[list[float]] = []
        self.fix = plane.fix  # bound once: called at every guidance tick
        self.status: str | None = None
        self.turn_rate = 0.0
        self.miss = math.inf
        # a goal curve (Sec. 8.3): the flight ends when the vehicle crosses it; the goal point watched
        # for the closest approach is then the plan's end, the curve's best point
        self.curve = spec.goal_curve
        goal = spec.goal if self.curve is None else _plan_end(plan)
        self.start_side = 0.0 if self.curve is None else self.curve.side(plan.path[0])
        self.start_range = math.dist(spec.start, goal)  # m from the goal, where the plan starts
        # a closest approach within this of the goal (m) is a pass by it, not a point of a path that
        # swings out and comes back: two turn diameters would have been enough to reach the goal
        self.pass_range = 4.0 * self.limits.min_turn_radius
        self.last_en: tuple[float, float] | None = None
        # looked up once: the loop reads them at every guidance tick
        self.goal = goal
        self.altitude = spec.altitude
        self.speed = spec.speed  # the commanded true airspeed, m/s
        self.max_turn_rate = self.limits.max_turn_rate
        self.step = plane.step
        self.ground_flown = 0.0
        self.half_length = 0.5 * plan.length  # m: a vehicle goes by its goal only after flying this much
        self.steps = 0  # FDM steps flown: time is steps * dt, exact, never a sum of dt
        self.time = 0.0
        # time-of-arrival control of a scheduled task (sim.missions.arrival_control): the airspeed per tick
        self.speed_control = arrival_control(plan, task.schedule, spec.speed)
        # this tick's reading (_observe), for its command (_command)
        self.state: guidance.LawState | None = None
        self.record: list[float] = []
        self.failed: str | None = None
        # the terrain's height under a point (m above sea level), asked at every tick for a ground strike
        self.ground = None if scenario.terrain is None else scenario.terrain.terrain.height_at
        # terrain following: the altitude command is then the height above the terrain ahead, the hold's reference
        self.follow = None
        if spec.above_ground is not None:
            self.follow = TerrainFollowing(scenario.terrain.terrain, spec.speed, plane.max_climb_rate)
            self.altitude = spec.above_ground


def _plan_end(plan: guidance.Plan) -> tuple[float, float]:
    """The east/north end of a plan, m: a goal curve's point the plan ends at."""
    return float(plan.path[-1][0]), float(plan.path[-1][1])


def _law(laws, plan: guidance.Plan, preference: str, turn_radius: float) -> guidance.GuidanceLaw:
    """The law that flies a task's plan: the mission's law (``laws``) of the preferred name, else guidance's choice."""
    build = laws.get(preference)
    if build is None and preference == WAYPOINTS:  # the exported waypoints, flown by the L1 law
        from .exports.waypoint_flight import waypoint_law as build
    if build is None:
        return guidance.build_law(plan, preference, turn_radius=turn_radius)
    return build(plan, turn_radius)


def meter_context(scenario: Scenario, index: int, plan: guidance.Plan,
                  schedule: Schedule | None = None, *, screen: bool | None = None) -> MeterContext:
    """What the meters of vehicle ``index`` of ``scenario``, flying ``plan`` (to ``schedule``), are made from;
    ``screen`` is the visibility gate's (:class:`~rosefly.sim.meters.visibility.Visibility`: None, its default,
    screens once a screen is cached or paid for)."""
    spec, run = scenario.vehicles[index], scenario.run
    signature = spec.signature
    if signature is None and (scenario.detectors or any(v.signature is not None for v in scenario.vehicles)):
        signature = SphereRCS(1.0)  # one flight logs one layout: a vehicle without a signature is a 1 m^2 sphere
    goal = spec.goal if spec.goal_curve is None else _plan_end(plan)
    terrain = None if scenario.terrain is None else scenario.terrain.terrain
    refraction = STANDARD_REFRACTION if scenario.terrain is None else scenario.terrain.refraction
    gate = visibility_gate(scenario, screen=screen)  # the vehicle's one gate of what each threat sees, shared by its meters
    return MeterContext(vehicle=spec.name, threats=tuple(scenario.threats), plan=plan, goal=goal,
                        altitude=spec.altitude if spec.above_ground is None else math.nan,
                        airspeed=spec.speed, tick=run.steps_per_guidance * run.dt,
                        origin=(scenario.origin_lat, scenario.origin_lon), schedule=schedule, signature=signature,
                        detectors=tuple(scenario.detectors), terrain=terrain, refraction=refraction, visibility=gate)


def visibility_gate(scenario: Scenario, *, screen: bool | None = None) -> Visibility | None:
    """A new visibility gate of one vehicle of ``scenario`` (the world flown: a run's true threats), as its
    meters get it (:func:`meter_context`), or None when the scenario has neither terrain nor pop-up threats.

    Parameters
    ----------
    scenario : Scenario
    screen : bool or None
        The gate's screen (:class:`~rosefly.sim.meters.visibility.Visibility`).
    """
    terrain = None if scenario.terrain is None else scenario.terrain.terrain
    if not needs_visibility(terrain, scenario.appearances):
        return None
    refraction = STANDARD_REFRACTION if scenario.terrain is None else scenario.terrain.refraction
    return Visibility(scenario.threats, terrain, refraction, scenario.appearances, screen=screen)


def _log_map_layers(log: FlightLogWriter, scenario: Scenario, tasks: Sequence[VehicleTask]) -> None:
    """The plans, threats and exposure-rate rings as map layers of the log (``[run] map = true``): the
    threats planned against (a re-planning flight's pop-ups too: they are the scenario's)."""
    from rosefly.aircraft.geodesy import MapProjection  # a flight without map layers imports neither

    from .exports.map_layers import map_layers

    layers = map_layers(MapProjection(scenario.origin_lat, scenario.origin_lon), [v.name for v in scenario.vehicles],
                        [t.plan.path for t in tasks], [v.altitude for v in scenario.vehicles], scenario.threats)
    for topic, document in layers.items():
        log.log_geojson(topic, document)


def _state_fields(meters: Sequence[Sequence[Meter]]) -> tuple[str, ...]:
    """The log's state fields: the loop's, then every meter's columns (the same for every vehicle)."""
    layouts = {tuple(c for m in vehicle for c in m.columns) for vehicle in meters}
    if len(layouts) > 1:
        raise ValueError(f"the vehicles' meters log different columns ({sorted(layouts)}); one flight log "
                         "holds one layout")
    return LOOP_FIELDS + (layouts.pop() if layouts else ())


class ClosedLoop:
    """The closed loop of one flight, a guidance tick at a time: what :func:`fly` runs, and what an
    environment steps (:mod:`rosefly.sim.gym`).

    ``with ClosedLoop(scenario) as loop: loop.run()`` is :func:`fly`. Stepped from outside, a tick is
    :meth:`observe` (every vehicle still flying reads its state: position, course, and whether it
    has arrived, missed, timed out or failed) then :meth:`command` (each vehicle's command, from its
    law or given, is buffered with its state, and the vehicles still flying run the FDM steps up to
    the next tick); :meth:`close` (or leaving the ``with``) flushes the meters and the log, and
    :attr:`result` holds the :class:`FlightResult`. The parameters are :func:`fly`'s, and ``screen``: the
    ``screen`` of the meters' visibility gates (:class:`~rosefly.sim.meters.visibility.Visibility`; None, the
    default, is :func:`fly`'s), for a caller that runs a gate of its own beside them and needs the same
    answers at every tick (:mod:`rosefly.sim.gym`).
    """

    def __init__(self, scenario: Scenario, *, logs_dir: Path | str = "logs", log_name: str | None = None,
                 realisation: Realisation | None = None, log: bool = True,
                 tasks: Sequence[VehicleTask] | None = None, screen: bool | None = None) -> None:
        if tasks is None:
            tasks = plan_scenario(scenario)
            check_paths(scenario, tasks)  # a planned path at the vehicle's altitude clears the terrain
        tasks = tuple(tasks)
        if len(tasks) != len(scenario.vehicles) or not all(isinstance(t, VehicleTask) for t in tasks):
            raise ValueError(f"{len(tasks)} tasks given for the {len(scenario.vehicles)} vehicles of "
                             f"{scenario.name!r}; allowed: one VehicleTask per vehicle, in order "
                             "(rosefly.sim.missions.plan_scenario)")
        self.scenario, self.tasks, self.realisation = scenario, tasks, realisation
        self.world = scenario if realisation is None else realisation.world(scenario)  # the true threats and wind
        self._meters = [build_meters(meter_context(self.world, i, t.plan, t.schedule, screen=screen), t.meters)
                        for i, t in enumerate(tasks)]
        self.logs_dir = Path(logs_dir)
        self.log_path = self.logs_dir / (log_name or f"{scenario.name}.mcap") if log else None
        run = scenario.run
        self._steps, self._dt, self._capture = run.steps_per_guidance, run.dt, run.capture_radius
        self._limit = _timeout_steps(run.timeout, run.dt)
        self.vehicles: list[_Vehicle] = []
        self.active: list[_Vehicle] = []  # the vehicles still flying
        self._observed: list[_Vehicle] = []  # observed at this tick, their commands due
        self.fdm_steps = 0
        self.result: FlightResult | None = None
        self._log: FlightLogWriter | None = None
        self._stack: contextlib.ExitStack | None = None
        self._started = self._started_cpu = self._loop_seconds = self._loop_cpu_seconds = 0.0

    def __enter__(self) -> ClosedLoop:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self._close(*exc)

    def start(self) -> None:
        """Open the log, load and initialise every aircraft at its start: the loop is then at its first tick."""
        scenario, tasks, world, realisation, run = self.scenario, self.tasks, self.world, self.realisation, self.scenario.run
        self.logs_dir.mkdir(parents=True, exist_ok=True)
        stack = self._stack = contextlib.ExitStack()
        try:
            work = Path(tempfile.mkdtemp(prefix=f".{scenario.name}-jsbsim-", dir=self.logs_dir))  # JSBSim's own output
            stack.callback(lock_folder(work).close)  # held while flying: another run's sweep_stale leaves the folder alone
            stack.callback(shutil.rmtree, work, ignore_errors=True)
            stack.callback(self._close_planes)
            fields = check_state_fields(_state_fields(self._meters))  # a bad meter column fails with or without a log
            metadata = {"guidance_law": run.guidance_law, "dt": repr(run.dt), "guidance_rate": repr(run.guidance_rate)}
            log = None if self.log_path is None else stack.enter_context(FlightLogWriter(
                self.log_path, scenario_name=scenario.name, scenario_file=scenario.path, scenario_text=scenario.text,
                metadata=metadata, state_fields=fields))
            self._log = log
            if log is not None:
                log.log_threats(scenario.threats)
                for spec, task in zip(scenario.vehicles, tasks):
                    log.log_plan(spec.name, task.plan, task.details())
                if run.map:
                    _log_map_layers(log, scenario, tasks)
            for i, (spec, task, vehicle_meters) in enumerate(zip(scenario.vehicles, tasks, self._meters)):
                plane = Aircraft(spec.aircraft, scenario.origin_lat, scenario.origin_lon, work, dt=run.dt)
                heading = spec.heading
                if heading is None:
                    heading = air_heading(task.plan.departure_course, spec.speed, world.wind.velocity)
                start = StartState(*spec.start, spec.speed, heading)
                if realisation is not None:
                    start = realisation.initial(i, start)
                altitude = spec.altitude
                if spec.above_ground is not None:  # terrain following: start at the reference ahead on the first course
                    altitude = spec.above_ground + TerrainFollowing(scenario.terrain.terrain, spec.speed,
                                                                    plane.max_climb_rate)(
                        start.east, start.north, task.plan.departure_course, spec.speed)
                plane.initialise(east=start.east, north=start.north, altitude=altitude, airspeed=start.airspeed,
                                 heading=start.heading, wind_east=world.wind.east, wind_north=world.wind.north,
                                 max_bank=spec.max_bank)
                if realisation is not None and realisation.turbulence is not None:
                    apply_turbulence(plane.properties, realisation.turbulence)
                self.vehicles.append(_Vehicle(spec, task, scenario, plane, vehicle_meters, world.threats))
        except BaseException:
            if not stack.__exit__(*sys.exc_info()):
                raise
        self.active = list(self.vehicles)
        stack.callback(self._end_clock)  # after the flush below
        stack.callback(self._flush_all)  # an exception still logs every buffered sample and the statuses known so far
        self._started, self._started_cpu = time.perf_counter(), time.process_time()

    def run(self, should_stop: Callable[[], bool] | None = None) -> None:
        """Fly until every vehicle has a status (``interrupted`` once ``should_stop()``), each by its law."""
        self.fdm_steps += _loop(self.active, self.scenario, self._log, should_stop)
        self.active = []

    def observe(self) -> list[_Vehicle]:
        """This tick's reading of every vehicle still flying, and its status; returns the vehicles read
        (``state``: a ``LawState``, ``record``: the tick's record), all but those whose position is not finite."""
        self._observed = [v for v in self.active if _observe(v, self._log, self._dt, self._capture, self._limit)]
        return list(self._observed)

    def command(self, turn_rates: Sequence[float | guidance.CourseCommand | None] | None = None) -> None:
        """Each observed vehicle's command (its law's, or ``turn_rates[i]`` for vehicle ``i`` when not None: a
        turn rate, rad/s, or a :class:`~rosefly.guidance.CourseCommand` turned into one as a law's is),
        buffered with its state; then the vehicles still flying fly to the next tick."""
        for v in self._observed:
            _command(v, self._log, None if turn_rates is None else turn_rates[self.vehicles.index(v)])
        self._observed = []
        self.active, steps = _advance(self.active, self._steps)
        self.fdm_steps += steps

    def stop(self) -> None:
        """End the vehicles still flying ``interrupted`` (their ticks so far are metered and logged)."""
        for v in self.active:
            v.status = Status.INTERRUPTED
        self.active = []

    def close(self) -> FlightResult:
        """Meter and log the buffered ticks, close the log and the aircraft; returns :attr:`result`."""
        self._close(None, None, None)
        return self.result

    def _close(self, *exc) -> None:
        stack, self._stack = self._stack, None
        if stack is None:
            return
        stack.__exit__(*exc)
        if exc[0] is not None:
            return  # the exception goes on; no report is made of an aborted flight
        reports = tuple(_report(v, self.log_path) for v in self.vehicles)
        scenario = self.scenario
        self.result = FlightResult(scenario=scenario.name, scenario_file=str(scenario.path) if scenario.path else None,
                                   log_path=self.log_path, vehicles=reports, loop_seconds=self._loop_seconds,
                                   loop_cpu_seconds=self._loop_cpu_seconds, fdm_steps=self.fdm_steps)

    def _flush_all(self) -> None:
        for v in self.vehicles:
            _flush(v, self._log)
            if self._log is not None:
                self._log.set_status(v.spec.name, v.status or Status.failure("the flight was aborted"))

    def _end_clock(self) -> None:
        self._loop_seconds = time.perf_counter() - self._started
        self._loop_cpu_seconds = time.process_time() - self._started_cpu

    def _close_planes(self) -> None:
        for v in self.vehicles:
            v.plane.close()


def fly(scenario: Scenario, *, logs_dir: Path | str = "logs", log_name: str | None = None,
        should_stop: Callable[[], bool] | None = None, realisation: Realisation | None = None,
        log: bool = True, tasks: Sequence[VehicleTask] | None = None) -> FlightResult:
    """Fly every vehicle of a scenario and log the flight.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario (see :func:`rosefly.sim.scenario.load_scenario`).
    logs_dir : path
        Folder for the MCAP log and JSBSim's own files (created if missing).
    log_name : str, optional
        File name of the log; default ``<scenario name>.mcap``.
    should_stop : callable, optional
        Asked before every guidance tick; when it returns True the vehicles still flying end
        ``interrupted`` and the log is closed as usual (a batch's SIGINT/SIGTERM, see
        :mod:`rosefly.sim.runs.interrupts`).
    realisation : sim.dispersions.Realisation, optional
        One campaign run's world: the vehicles plan against the scenario's nominal threats, and fly
        and are metered in the true threats, wind, initial errors and turbulence of the realisation.
    log : bool
        False flies without writing a log (the meters and the report are the same): a campaign's
        runs whose logs are not kept (:mod:`rosefly.sim.runs.campaign`); `make bench` measures the saving.
    tasks : sequence of VehicleTask, optional
        The vehicles' tasks, one per vehicle in order, as :func:`rosefly.sim.missions.plan_scenario`
        makes them (default: planned here): a campaign plans its nominal scenario once and flies every
        run with them. Planned here over a ``[terrain]``, an ``altitude`` vehicle's path is checked to
        clear the terrain by ``min_clearance`` (:func:`rosefly.sim.scenario.terrain_table.check_paths`);
        given tasks are flown as given.

    Returns
    -------
    FlightResult

    Raises
    ------
    ScenarioError
        A vehicle's planning problem cannot be solved, or its planned path passes below the terrain
        (before anything is flown).
    aircraft.AircraftError
        An unknown model or a trim failure (the log is closed, marked failed).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import rosefly.sim
    >>> from rosefly.sim.scenario import load_scenario
    >>> shipped = Path(rosefly.sim.__file__).resolve().parents[1] / "scenarios"
    >>> result = fly(load_scenario(shipped / "radar_symmetric.toml"), logs_dir=tempfile.mkdtemp())
    >>> v = result.vehicles[0]
    >>> v.status, v.method, abs(v.ratio - 1.0) < 0.01, v.miss_distance < 150.0
    ('arrived', 'closed-form', True, True)
    >>> result.log_path.suffix
    '.mcap'
    """
    loop = ClosedLoop(scenario, logs_dir=logs_dir, log_name=log_name, realisation=realisation, log=log, tasks=tasks)
    with loop:
        loop.run(should_stop)
    return loop.result


def _timeout_steps(timeout: float, dt: float) -> int:
    """The number of FDM steps at which a flight times out: the least n with n * dt >= timeout.

    Counted in whole steps so that rounding in a sum of ``dt`` (JSBSim's clock reads
    19.99999999999 s after 2400 steps of 1/120 s) cannot fire the timeout a tick late.

    Parameters
    ----------
    timeout, dt : float
        s (> 0).
    """
    return max(0, math.ceil(timeout / dt - _STEP_ROUNDING))


def _loop(vehicles: list[_Vehicle], scenario: Scenario, log: FlightLogWriter | None,
          should_stop: Callable[[], bool] | None = None) -> int:
    """Fly until every vehicle has a status (``interrupted`` once ``should_stop()``), each by its law;
    returns the number of FDM steps run."""
    run = scenario.run
    steps = run.steps_per_guidance
    limit = _timeout_steps(run.timeout, run.dt)
    dt, capture_radius = run.dt, run.capture_radius
    active = list(vehicles)
    fdm_steps = 0
    while active:
        if should_stop is not None and should_stop():
            for v in active:
                v.status = Status.INTERRUPTED
            break
        for v in active:
            if _observe(v, log, dt, capture_radius, limit):
                _command(v, log)
        active, flown = _advance(active, steps)
        fdm_steps += flown
    return fdm_steps


def _advance(active: list[_Vehicle], steps: int) -> tuple[list[_Vehicle], int]:
    """The vehicles still flying, each flown ``steps`` FDM steps to the next tick; and the FDM steps run."""
    if any(v.status is not None for v in active):
        active = [v for v in active if v.status is None]
    for v in active:
        v.step(v.turn_rate, v.altitude, v.speed, steps)  # the holds fly the commands inside JSBSim
        v.steps += steps
    return active, steps * len(active)


def _observe(v: _Vehicle, log: FlightLogWriter | None, dt: float, capture_radius: float, limit: int) -> bool:
    """The first half of one guidance tick of one vehicle: the state record, a re-plan, the closest
    approach and termination; False when the position is not finite (the vehicle then ends, its
    ticks flushed, and has no command to make: :func:`_command`).

    ``dt`` is the FDM step (s) and ``limit`` the timeout in FDM steps (:func:`_timeout_steps`).
    """
    record, failed = v.fix()
    v.time = t = v.steps * dt  # the loop's clock; JSBSim's own accumulates rounding
    if failed is not None:
        v.status = Status.failure(failed)
    east, north, course, ground_speed = record[_EAST:_EAST + 4]
    if not (math.isfinite(east) and math.isfinite(north)):
        v.status = v.status or Status.failure("non-finite position")
        _flush(v, log)
        return False
    v.record, v.failed = record, failed
    if v.replanner is not None:  # a mission that re-plans in flight (sim.missions.replanning)
        switch = v.replanner(LawState(east, north, t, course, ground_speed), v.ground_flown)
        if switch is not None:
            _switch(v, switch, log)
    v.state = LawState(east, north, t, course, ground_speed)
    ge, gn = v.goal
    here = math.hypot(east - ge, north - gn)
    last = v.last_en
    receding = False
    if last is None:
        v.miss = min(v.miss, here)
    else:
        chord = math.hypot(east - last[0], north - last[1])
        v.ground_flown += chord
        # no point of the chord is nearer than here - chord, so far from the goal (with a metre to
        # spare) its closest approach is not looked for
        if here - chord < v.miss + 1.0:
            nearest, _, receding = chord_approach(last, (east, north), v.goal)
            v.miss = min(v.miss, nearest)
    v.last_en = (east, north)
    if v.status is None and v.ground is not None:
        _ground_strike(v, east, north, record[_UP], t)
    if v.status is None and v.curve is not None:
        # a goal curve: arrived on crossing it (its side's sign changes from the start's); no miss
        if v.curve.side((east, north)) * v.start_side <= 0.0:
            v.status = Status.ARRIVED
        elif v.steps >= limit:
            v.status = Status.TIMEOUT
    elif v.status is None:
        if v.miss <= capture_radius and receding:  # inside the capture radius and past the closest approach
            v.status = Status.ARRIVED
        elif _went_by(v, here, capture_radius):
            v.status = Status.MISSED
        elif v.steps >= limit:
            v.status = Status.TIMEOUT
    return True


class TerrainFollowing:
    """The altitude hold's reference of a terrain-following vehicle at a tick: the terrain ahead along
    its course (:func:`rosefly.guidance.terrain_following.terrain_ahead`) over :attr:`HORIZON` s of
    ground track, with a climb gradient of :attr:`CLIMB_SHARE` of the hold's climb-rate limit over the
    commanded airspeed, once every :attr:`PERIOD` s. Beyond the terrain's grid the last reference is kept.

    Parameters
    ----------
    terrain : Terrain
    airspeed : float
        Commanded true airspeed, m/s.
    max_climb_rate : float
        The altitude hold's climb-rate limit, m/s.
    """

    HORIZON = 60.0
    """s of ground track looked ahead (3.1 km at 52 m/s: a 5.8 % climb gains 180 m over it)."""
    CLIMB_SHARE = 0.5
    """Share of the hold's climb-rate limit counted on (the hold's climb command is proportional below it)."""
    PERIOD = 1.0
    """s between two computations of the reference (held between them): the look-ahead spans 60 of them,
    and one costs about 70 us, a quarter of a tick's FDM steps."""

    def __init__(self, terrain, airspeed: float, max_climb_rate: float) -> None:
        self.terrain = terrain
        self.gradient = self.CLIMB_SHARE * max_climb_rate / airspeed
        self.last = math.nan
        self.due = -math.inf  # flight time of the next computation, s

    def __call__(self, east: float, north: float, course: float, ground_speed: float,
                 time: float | None = None) -> float:
        """The reference, m above sea level, at a position (m) on a course (rad) at a ground speed (m/s);
        given the flight ``time`` (s), computed again only :attr:`PERIOD` after the last computation."""
        if time is not None:
            if time < self.due:
                return self.last
            self.due = time + self.PERIOD
        reference = terrain_ahead(self.terrain, east, north, course, max(ground_speed, 0.0) * self.HORIZON,
                                  self.gradient)
        if math.isfinite(reference):
            self.last = reference
        elif not math.isfinite(self.last):
            raise ValueError(f"terrain following at east {east:.0f} m, north {north:.0f} m: no terrain under or "
                             "ahead of the aircraft")
        return self.last


def _ground_strike(v: _Vehicle, east: float, north: float, up: float, t: float) -> None:
    """End the flight ``ground_strike`` when the aircraft is at or below the terrain under it (m, s)."""
    ground = v.ground(east, north)
    if up - ground <= 0.0:  # NaN beyond the grid: nothing to strike
        v.status = Status.struck(f"the aircraft touched the terrain at {t:.1f} s, east {east:.0f} m, north "
                                 f"{north:.0f} m: {up:.1f} m above sea level, the terrain {ground:.1f} m")


def _command(v: _Vehicle, log: FlightLogWriter | None,
             turn_rate: float | guidance.CourseCommand | None = None) -> None:
    """The second half of one guidance tick of one vehicle: its command, buffered with the state record
    (the meters and the log take the buffered ticks a block at a time, :func:`_flush`).

    The command is the law's, or a course command given from outside, turned into a limited turn
    rate; or ``turn_rate`` (rad/s, limited to the aircraft's maximum turn rate) given from outside:
    its course command is then the course flown and its curvature ``turn_rate / ground_speed``,
    what a law asking for that turn rate asks.
    """
    state, record = v.state, v.record
    if turn_rate is None or isinstance(turn_rate, CourseCommand):
        command = v.law(state) if turn_rate is None else turn_rate
        turn = turn_rate_command(command.course, command.curvature, state.course, state.ground_speed,
                                 v.max_turn_rate)
    else:
        limited = min(max(float(turn_rate), -v.max_turn_rate), v.max_turn_rate)
        command = CourseCommand(state.course, limited / state.ground_speed if state.ground_speed > 0.0 else 0.0)
        turn = TurnRateCommand(limited, abs(limited) >= v.max_turn_rate)
    v.turn_rate = turn.turn_rate
    t = state.time
    if v.follow is not None and t >= v.follow.due:  # the terrain ahead, the altitude hold's reference, once a
        # second (TerrainFollowing.PERIOD): the hold keeps it in between
        v.plane.follow_terrain(v.follow(state.east, state.north, state.course, state.ground_speed, t))
    if v.speed_control is not None:  # time-of-arrival control: the airspeed to fly until the next tick
        v.speed = v.speed_control(Sample(t, state.east, state.north, record[_UP], v.plane.state_of(record, v.failed),
                                         command, turn))
    record += (t, command.course, command.curvature, turn.turn_rate, turn.saturated)  # _COMMAND_COLUMNS
    v.rows.append(record)
    if v.status is not None or len(v.rows) >= _LOG_BLOCK:
        _flush(v, log)


def _switch(v: _Vehicle, switch: PlanSwitch, log: FlightLogWriter | None) -> None:
    """Log a re-planner's event; fly its plan from this tick (a new law), or end the flight it ends."""
    if log is not None:
        log.log_replan(v.spec.name, switch)
    if switch.plan is not None:
        v.law = _law(v.laws, switch.plan, v.preference, v.limits.min_turn_radius)
        v.replans += 1
        v.half_length = v.ground_flown + 0.5 * switch.plan.length  # _went_by: half of the plan flown now
    if switch.ends is not None and v.status is None:
        v.status = switch.ends


def _went_by(v: _Vehicle, here: float, capture_radius: float) -> bool:
    """Whether a vehicle outside the capture radius went by its goal and is leaving it.

    It must have flown half its plan, come closer to the goal than where it started (by the
    capture radius), passed within :attr:`_Vehicle.pass_range` of it, and be farther now than its
    closest approach by the capture radius. A vehicle that turns away at the start, or swings out
    on a path re-solved from a disturbed start, has not gone by the goal: it flies on (to its
    timeout at worst).
    """
    return (v.ground_flown >= v.half_length and v.miss < v.start_range - capture_radius
            and v.miss <= v.pass_range and here > v.miss + capture_radius)


def _flush(v: _Vehicle, log: FlightLogWriter | None) -> None:
    """Make the buffered ticks one block: their states, the meters' columns, and the log's rows (if any)."""
    if not v.rows:
        return
    rows = np.array(v.rows, dtype=float)
    v.rows.clear()
    n = len(rows)
    state = state_block(rows[:, :len(RECORD_FIELDS)], v.plane.start_time)
    commands = rows[:, len(RECORD_FIELDS):]
    time, course_command, curvature_command, turn_rate_command, saturated = commands.T  # _COMMAND_COLUMNS
    block = SampleBlock(time=time, east=state.east, north=state.north, up=state.up, state=state,
                        course_command=course_command, curvature_command=curvature_command,
                        turn_rate_command=turn_rate_command, saturated=saturated > 0.5)
    columns = [time, state.east, state.north, state.up, state.latitude, state.longitude, state.course, course_command,
               turn_rate_command, state.heading, state.bank, state.pitch, state.airspeed, state.ground_speed,
               state.vertical_speed]  # in _ROW_FIELDS order
    for meter in v.meters:
        measured = meter.measure(block)
        if not isinstance(measured, dict) or measured.keys() != set(meter.columns):
            got = sorted(measured) if isinstance(measured, dict) else type(measured).__name__
            raise ValueError(f"{type(meter).__name__} measured {got}, its columns are {list(meter.columns)}")
        for name in meter.columns:
            try:  # one value per sample (a constant stands for all of them)
                columns.append(np.broadcast_to(np.asarray(measured[name], dtype=float), (n,)))
            except ValueError:
                raise ValueError(f"{type(meter).__name__} measured {np.shape(measured[name])} values of {name!r} for "
                                 f"{n} samples") from None
    if log is not None:
        log.log_states(v.spec.name, np.column_stack(columns))


def _report(v: _Vehicle, log_path: Path | None) -> VehicleRecord:
    """The vehicle's report: the loop's own fields, then its meters' (the unknown ones in ``extra``)."""
    metered: dict[str, float] = {}
    for meter in v.meters:
        fields = meter.report()
        repeated = metered.keys() & fields.keys()
        if repeated:
            raise ValueError(f"{type(meter).__name__} reports {sorted(repeated)}, which another meter reports too")
        metered.update(fields)
    own = {"name": v.spec.name, "aircraft": v.spec.aircraft, "status": str(v.status or Status.UNKNOWN),
           "method": v.plan.method, "guidance_law": v.law.name, "planned_cost": v.plan.cost,
           "planned_length": v.plan.length, "ratio": metered.get("realised_planar", math.nan) / v.plan.cost,
           "flight_time": v.time, "miss_distance": v.miss, "log_path": None if log_path is None else str(log_path),
           "plan_converged": v.plan.converged, "plan_message": v.plan.message}
    clash = own.keys() & metered.keys()
    if clash:
        raise ValueError(f"meters report {sorted(clash)}, which the flight loop reports itself")
    known = {k: metered.pop(k) for k in list(metered) if k in REPORT_FIELDS}
    if v.replanner is not None:
        metered["replans"] = float(v.replans)
    return VehicleRecord(**own, **known, extra=metered)
