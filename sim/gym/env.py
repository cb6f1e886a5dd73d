"""A Gymnasium environment over the closed loop of :func:`rosefly.sim.flight.fly`, scored against the optimum.

One episode is one flight of a single-vehicle scenario on JSBSim: the same aircraft, inner loops
(inside JSBSim), meters and log as :func:`~rosefly.sim.flight.fly` (the same
:class:`~rosefly.sim.flight.ClosedLoop`), with the vehicle's guidance law replaced by the agent. One
step is one guidance tick (``1 / guidance_rate`` s, 0.2 s at the default 5 Hz: ``dt * guidance_rate``
FDM steps).

Action
    ``Box(-1, 1, (1,), float32)``, held until the next tick (a value outside [-1, 1] is clipped to it,
    a non-finite one refused), by the option ``action``:

    ``"course_rate"`` (default)
        The course-rate command as a fraction of the aircraft's maximum turn rate
        ``g tan(max_bank) / V`` (+ turning right); the holds inside JSBSim fly it as
        :func:`~rosefly.sim.flight.fly` flies a law's turn-rate command.
    ``"course"``
        The course to fly, true over ground, as a fraction of pi (0 north, 0.5 east, +-1 south):
        turned into a limited turn rate at every tick as :func:`~rosefly.sim.flight.fly` turns a
        law's course command (:func:`rosefly.guidance.turn_rate_command`: the course error times
        0.4 /s, limited to the turn limit), with no curvature feed-forward. The agent then commands
        a direction, the flight-control system turns to it.

Observation
    ``Box(float64)`` of ``7 + 2 * n + p`` values (``n`` threats, ``p`` of them pop-up threats), SI, in
    the scenario's east-north plane:

    ====================  ======  ================================================================
    index                 unit    what
    ====================  ======  ================================================================
    0, 1                  m       the goal's east, north minus the aircraft's
    2 + 2i, 3 + 2i        m       threat i's east, north minus the aircraft's (the threats of the
                                  task: the file's, or a drawn task's true ones); 0, 0 for a
                                  pop-up threat not yet switched on
    2 + 2n                rad     course over ground, true, in (-pi, pi]
    3 + 2n                m/s     ground speed
    4 + 2n                m/s     true airspeed
    5 + 2n                1       planar exposure received so far / the optimum's cost
    6 + 2n                s       time since the start of the flight
    7 + 2n + k            1       pop-up threat k (the k-th threat with ``appears_at`` or
                                  ``appears_within``, in file order): 1 once switched on, else 0
    ====================  ======  ================================================================

    A pop-up threat is not given away before it switches on: its position reads 0, 0 and its flag 0
    until the tick at which the flight's re-planner learns of it (the visibility gate's switch-on,
    :mod:`rosefly.sim.meters.visibility`), its true relative position and 1 from then on. A scenario
    without pop-up threats has no flags (``p = 0``). Over terrain nothing more is observed: whether
    the terrain hides the aircraft from a threat is the reward's business, not the observation's.

Reward
    ``-(planar exposure received this step) / J*``, with ``J*`` the cost of the plan the scenario's
    planners make for the same problem (:func:`rosefly.sim.missions.plan_scenario`: the closed form,
    the constrained optimum, the global plan; the take-off plan, which knows no pop-up threat). The
    exposure of a step is the exact integral over the chord between two ticks
    (:func:`rosefly.guidance.chord_exposure`: the exposure meter's
    :func:`~rosefly.guidance.segment_exposure` for one chord, in scalar arithmetic), in the true
    threats. Over terrain or with pop-up threats a threat counts only while it sees the aircraft, as
    in the exposure meter (:mod:`rosefly.sim.meters.exposure`): threat j's integral over the chord is
    weighted by ``(seen_j(last tick) + seen_j(this tick)) / 2`` (0, 1/2 or 1), with ``seen_j`` the
    visibility gate's (:class:`rosefly.sim.meters.visibility.Visibility`: switched on and in line of
    sight over the terrain), so that the episode's exposure is the flight's ``realised_planar``
    whatever the scenario. On arrival ``+1``: the return of an episode that arrives is then
    ``-regret``, with ``regret = realised / J* - 1``. On a miss, a failure (crash, stall) or the
    timeout, ``-miss_penalty`` (default 10: worse than an arrival with a regret up to 1000 %).

Randomised tasks
    ``reset(options={"dispersed": True})`` draws the task from a campaign file's ``[dispersions]``
    (threat positions, wind, start position and errors, turbulence), reproducibly from the seed, its
    optimum planned per draw and cached (:mod:`rosefly.sim.gym.tasks`).

Termination
    ``terminated``: arrived, missed (went by the goal and is leaving it), failed or ended by the
    mission; ``truncated``: the scenario's timeout.

Info
    At every step ``optimum`` (J*, m^-3 for a radar of power 1), ``exposure`` (received so far),
    ``regret`` (``exposure / optimum - 1`` so far) and ``status`` (None while flying, else the
    flight's status). From ``reset`` and at the end of an episode also ``method`` (the optimum's
    planner), ``time`` (s; the observation's value 6 + 2n at every step) and ``run`` (a drawn task's
    run index, else None); at the end also ``flight``, the :class:`~rosefly.sim.flight.FlightResult`
    (its meters' report, and its log if the environment logs). (The steps in between carry four keys,
    not seven: a vector environment batches every key of every sub-environment's info at every step,
    about 2.5 us a key.)
"""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

import gymnasium
import numpy as np
from gymnasium import spaces

from rosefly.guidance import CourseCommand, chord_exposure
from rosefly.aircraft.state import RECORD_FIELDS

from ..flight import ClosedLoop, FlightResult, visibility_gate
from ..logs.status import Status
from ..meters.visibility import Visibility, needs_visibility
from ..missions.plan import plan_scenario
from ..scenario.loading import load_scenario
from ..scenario.model import Scenario
from .tasks import DrawnTask, TaskDraws

__all__ = ["RoseflyEnv", "ACTIONS", "open_ground"]

ACTIONS = ("course_rate", "course")
"""What an environment's action can command (the option ``action``): a turn rate, or a course."""

_AIRSPEED, _UP = RECORD_FIELDS.index("airspeed"), RECORD_FIELDS.index("height")


def open_ground(scenario: Scenario) -> bool:
    """Whether every threat of ``scenario`` sees its vehicle all the time: no ``[terrain]`` and no pop-up threat.

    The reward of such a scenario is every threat's chord exposure, with no visibility gate to ask
    (:func:`rosefly.sim.flight.visibility_gate` gives None); otherwise each threat counts only while it
    sees the aircraft (the module docstring's Reward)."""
    terrain = None if scenario.terrain is None else scenario.terrain.terrain
    return not needs_visibility(terrain, scenario.appearances)


class RoseflyEnv(gymnasium.Env):
    """A single-vehicle scenario as a Gymnasium environment (see the module docstring for the spaces).

    Parameters
    ----------
    scenario : str, Path or Scenario
        A scenario file or a loaded scenario, with one vehicle and at least one threat.
    logs_dir : str or Path, optional
        Write each episode as an MCAP log there (``<scenario>-<episode>.mcap``, replayable as any
        flight's); default: no log.
    miss_penalty : float
        Subtracted from the last reward of an episode that does not arrive (> 0).
    action : {"course_rate", "course"}
        What the action commands: a fraction of the maximum turn rate (default), or a course (see the
        module docstring).
    render_mode : None
        No rendering: replay a logged episode in Rerun (``rosefly replay``).

    Attributes
    ----------
    plan : rosefly.guidance.Plan
        The episode's planned optimum (the scenario's, or a drawn task's).
    optimum : float
        J*, its cost (m^-3 for a radar of power 1); ``method`` its planner.
    max_turn_rate, turn_radius : float
        The aircraft's turn limit (rad/s, the action's scale) and minimum turn radius (m), from the first reset.
    result : FlightResult or None
        The flight of the last episode that ended (one left by a reset or ``close`` ends ``interrupted``).

    Raises
    ------
    ValueError
        A scenario with several vehicles, without threats, or whose plan has no positive finite cost.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Path | Scenario, *, logs_dir: str | Path | None = None,
                 miss_penalty: float = 10.0, render_mode: None = None, action: str = "course_rate") -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        name = self.scenario.name
        if len(self.scenario.vehicles) != 1:
            raise ValueError(f"{name!r} has {len(self.scenario.vehicles)} vehicles; a rosefly environment flies one")
        if not self.scenario.threats:
            raise ValueError(f"{name!r} has no threats: no exposure to score")
        if not (math.isfinite(miss_penalty) and miss_penalty > 0.0):
            raise ValueError(f"miss_penalty must be a finite number > 0, got {miss_penalty!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (replay a logged episode in Rerun), got {render_mode!r}")
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {', '.join(map(repr, ACTIONS))}, got {action!r}")
        self.action = action
        self._course_action = action == "course"
        self.render_mode = None
        self.tasks = plan_scenario(self.scenario)
        plan = self.tasks[0].plan
        if not (math.isfinite(plan.cost) and plan.cost > 0.0):
            raise ValueError(f"the plan of {name!r} costs {plan.cost!r}; the reward needs a positive finite optimum")
        self.plan, self.optimum, self.method = plan, float(plan.cost), plan.method
        self.run: int | None = None  # the drawn task's run index (None: the scenario's own task)
        self._draws = None if self.scenario.dispersions is None else TaskDraws(self.scenario)
        self.miss_penalty = float(miss_penalty)
        self.logs_dir = None if logs_dir is None else Path(logs_dir)
        self._work = Path(tempfile.mkdtemp(prefix=f"rosefly-gym-{name}-"))  # JSBSim's folder when nothing is logged
        self._targets: tuple[tuple[float, float], ...] = ()  # the goal's and the threats' east, north (m)
        n = len(self.scenario.threats)
        # the pop-up threats' indices: hidden from the observation until they switch on, each with a flag
        self._pop_ups = tuple(j for j, a in enumerate(self.scenario.appearances) if a is not None and a.pops_up)
        size = 7 + 2 * n + len(self._pop_ups)
        low = np.full(size, -np.inf)
        high = np.full(size, np.inf)
        low[2 + 2 * n:7 + 2 * n], high[2 + 2 * n] = (-math.pi, 0.0, 0.0, 0.0, 0.0), math.pi
        low[7 + 2 * n:], high[7 + 2 * n:] = 0.0, 1.0
        self._time = 6 + 2 * n  # the observation's index of the time
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._loop: ClosedLoop | None = None
        self._episodes = 0
        self._threats: tuple = ()
        # the action's scale (rad/s) and the aircraft's minimum turn radius (m), known from the first reset
        self.max_turn_rate = self.turn_radius = self._exposure = 0.0
        self._obs = np.zeros(size)
        self._position: tuple[float, float] | None = None
        self._gate: Visibility | None = None  # the episode's own visibility gate (terrain or pop-ups), else None
        self._seen: tuple[bool, ...] = ()  # each threat's visibility at the last tick (with a gate)
        self._take = self._take_open
        self.result: FlightResult | None = None

    def _start(self, task: DrawnTask | None) -> None:
        """A new flight of the scenario's task (or of a drawn one) at its start, observed at its first tick."""
        self._end()
        self._episodes += 1
        scenario, tasks, realisation = (self.scenario, self.tasks, None) if task is None else task[1:]
        self.plan = tasks[0].plan
        self.optimum, self.method = float(self.plan.cost), self.plan.method
        self.run = None if task is None else task.index
        self._targets = ((*scenario.vehicles[0].goal,),) + tuple((t.east, t.north) for t in scenario.threats)
        name = self.scenario.name
        logs_dir = self._work if self.logs_dir is None else self.logs_dir
        # The reward's gate and the meters' must answer alike at every tick. Their answers could differ
        # only where one screens a tick with the masking raster and the other ray-tests it (the raster is
        # designed to agree, not proven to), and a default gate (screen=None) starts screening at a block
        # boundary, or as soon as another gate has cached a screen: so both are given the same fixed
        # choice. The ray test and the lookup are per point (line_of_sight samples each ray on its own),
        # so a tick's answer does not depend on the block it is asked in. Screened: the scenario's own
        # threats, the same every episode (the raster, 0.45-1.5 s a threat, is made once in the process
        # and serves every later episode); ray-tested: a drawn task's (new positions at each draw: a
        # raster would cost more than ray-testing the whole flight).
        screen = task is None
        loop = ClosedLoop(scenario, logs_dir=logs_dir, log_name=f"{name}-{self._episodes}.mcap",
                          log=self.logs_dir is not None, tasks=tasks, realisation=realisation, screen=screen)
        loop.start()
        self._loop = loop
        self._threats = tuple(loop.world.threats)
        # the reward's own gate over the world the loop flies (its meters' threats, terrain, refraction and
        # pop-ups: rosefly.sim.flight.visibility_gate), asked once a tick; None over open ground, whose
        # steps then run the open-ground _take and test nothing more (Env.step's overhead is benchmarked)
        self._gate = visibility_gate(loop.world, screen=screen)
        self._take = self._take_open if self._gate is None else self._take_gated
        self._seen = ()
        self.max_turn_rate = loop.vehicles[0].max_turn_rate
        self.turn_radius = loop.vehicles[0].limits.min_turn_radius
        self._exposure = 0.0
        self._position = None
        self._take(loop.observe())

    def _take_open(self, observed: list) -> float:
        """The observation of this tick (``observed``: :meth:`ClosedLoop.observe`'s), a new array; returns
        the planar exposure of the chord flown since the last tick, in the true threats (over open ground:
        every threat sees the aircraft all the time).

        Scalar Python and one array made at the end: at every step this is most of the environment's
        own cost (issue 28 item 5: the step's overhead beyond the FDM steps it runs)."""
        if not observed:
            return 0.0  # a non-finite position: the flight has failed, the last observation stands
        v = observed[0]
        state = v.state
        east, north = state.east, state.north
        gained = 0.0
        last = self._position
        if last is not None:
            gained = chord_exposure(last[0], last[1], east, north, self._threats)
            self._exposure += gained
        self._position = (east, north)
        values: list[float] = []
        for target_east, target_north in self._targets:
            values += (target_east - east, target_north - north)
        values += (state.course, state.ground_speed, v.record[_AIRSPEED], self._exposure / self.optimum, state.time)
        self._obs = np.array(values)
        return gained

    def _take_gated(self, observed: list) -> float:
        """:meth:`_take_open` with the episode's visibility gate: each threat's exposure of the chord weighted
        by the mean of its visibility at the chord's two ends (the exposure meter's weighting:
        :mod:`rosefly.sim.meters.exposure`), and the pop-up threats hidden until they switch on."""
        if not observed:
            return 0.0  # a non-finite position: the flight has failed, the last observation stands
        v = observed[0]
        state = v.state
        east, north = state.east, state.north
        # the tick's time, position and height as the meters' blocks hold them (state.time is the command's t)
        seen = self._gate.seen_at(state.time, east, north, v.record[_UP])
        gained = 0.0
        last = self._position
        if last is not None:
            for threat, before, now in zip(self._threats, self._seen, seen):
                weight = 0.5 * (before + now)  # 0, 1/2 or 1, as the meter's
                if weight:
                    gained += weight * chord_exposure(last[0], last[1], east, north, (threat,))
            self._exposure += gained
        self._position, self._seen = (east, north), seen
        on = self._gate.switched_on
        goal_east, goal_north = self._targets[0]
        values: list[float] = [goal_east - east, goal_north - north]
        for j, (target_east, target_north) in enumerate(self._targets[1:]):
            values += (target_east - east, target_north - north) if on[j] else (0.0, 0.0)  # not given away
        values += (state.course, state.ground_speed, v.record[_AIRSPEED], self._exposure / self.optimum, state.time)
        values += [1.0 if on[j] else 0.0 for j in self._pop_ups]
        self._obs = np.array(values)
        return gained

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode: the aircraft trimmed at the start, on the plan's departure heading.

        Parameters
        ----------
        seed : int, optional
            Seeds the environment's generator, which only the drawn tasks use: the flight itself
            draws nothing at random, and the same task and actions give the same observations bit for bit.
        options : dict, optional
            ``{"dispersed": True}``: a task drawn from the scenario's ``[dispersions]`` with the
            environment's generator (reproducible from ``seed``); ``{"run": i}``: the task of the
            campaign's run ``i`` (:mod:`rosefly.sim.gym.tasks`: the drawn threats, wind and start, the
            optimum planned for them). Default: the scenario's own task.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        dispersed, run = bool(options.pop("dispersed", False)), options.pop("run", None)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; allowed: 'dispersed' (bool), 'run' (int >= 0)")
        task = None
        if dispersed or run is not None:
            if self._draws is None:
                raise ValueError(f"{self.scenario.name!r} has no [dispersions] section: no tasks to draw")
            if run is not None and (isinstance(run, bool) or not isinstance(run, (int, np.integer)) or run < 0):
                raise ValueError(f"the reset option 'run' must be an int >= 0, got {run!r}")
            task = self._draws.task(int(run)) if run is not None else self._draws.draw(self.np_random)
        self._start(task)
        return self._obs.copy(), self._info(None, True)

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One guidance tick: fly ``action`` (a fraction of the maximum turn rate, or with ``action="course"`` the
        course to fly / pi) to the next tick."""
        loop = self._loop
        if loop is None or not loop.active:
            raise RuntimeError("the episode is over (or never began): call reset()")
        try:
            value = float(action.item(0))  # an array's first value (the action space's arrays: (1,) float32)
        except AttributeError:
            value = float(np.ravel(action)[0])
        if not -math.inf < value < math.inf:
            raise ValueError(f"the action must be finite (a fraction in [-1, 1]), got {action!r}")
        fraction = min(max(value, -1.0), 1.0)
        # the turn rate flown (rad/s), or the course to fly (rad) turned into one as a law's is (ClosedLoop.command)
        command = CourseCommand(math.pi * fraction, 0.0) if self._course_action else fraction * self.max_turn_rate
        loop.command((command,))
        gained = self._take(loop.observe())
        reward = -gained / self.optimum
        status = loop.vehicles[0].status
        if status is None:
            return self._obs, reward, False, False, self._info(None, False)  # _take made the observation's array
        loop.command((command,))  # the last tick: logged and metered with the command held
        self.result = loop.close()
        self._loop = None
        reward += 1.0 if status == Status.ARRIVED else -self.miss_penalty
        info = self._info(status, True)
        info["flight"] = self.result
        return self._obs.copy(), reward, status != Status.TIMEOUT, status == Status.TIMEOUT, info

    def _info(self, status: str | None, full: bool) -> dict:
        """The info of a reset or the last step (``full``), or of a step in between (see the module docstring)."""
        info = {"optimum": self.optimum, "exposure": self._exposure, "regret": self._exposure / self.optimum - 1.0,
                "status": None if status is None else str(status)}
        if full:
            info.update(method=self.method, time=float(self._obs[self._time]), run=self.run)
        return info

    def _end(self) -> None:
        """End a flight still under way (``interrupted``), its log closed."""
        if self._loop is not None:
            loop, self._loop = self._loop, None
            loop.stop()
            self.result = loop.close()

    def close(self) -> None:
        """End the flight under way and remove JSBSim's folder."""
        self._end()
        shutil.rmtree(self._work, ignore_errors=True)
        super().close()
