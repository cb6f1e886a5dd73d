"""Re-planning in flight: threats that appear (pop-up radars) and a plan made again from where the aircraft is.

A scenario whose threats carry ``appears_at``, ``appears_within`` or ``known_position``
(:class:`~rosefly.sim.scenario.model.Appearance`) flies this mission; no table declares it. Each vehicle
takes off with the plan of the threats known at take-off, at the positions the planner is told
(:func:`known_threats`). In flight, its :class:`Replanner` (the task's ``replan``, asked by the loop at
every guidance tick) watches the pop-up threats at their *true* positions; when one switches on, it
plans again from the aircraft's present position to the same goal with the threats known then, and
joins the new path tangent to the present course: the shortest path of the vehicle's minimum turn
radius from the present pose to a pose on the new path (a Dubins join, :func:`joined_plan`), then the
re-planned path from there. The loop flies the joined plan with a new law (the path follower for a
polyline), logs every event (:meth:`~rosefly.sim.logs.writer.FlightLogWriter.log_replan`) and
counts the re-plans in the vehicle's report (``replans``).

Two more kinds of event re-plan the same way: a position estimate that improves (a threat with
``known_position`` and ``refines_within``: the error of the position the planner is told halves as the
aircraft closes on the true one, :meth:`~rosefly.sim.scenario.model.Appearance.refinements`), and the
period ``plan.replan_period`` (s). A re-plan by the global planner is warm-started from the last plan
(:func:`~rosefly.guidance.planners.global_planner.plan_global`'s ``warm``; benchmarks/bench_replanning.py).

A re-plan that fails (the planner raises) keeps the last plan and logs why. An event after which the
goal cannot be reached within the fuel limit (``plan.max_length`` less the ground flown) ends the
flight with status ``unreachable``. Re-plans are computed at the tick of the event; the simulated
clock waits for them (their CPU time is measured by ``make bench``, not flown).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rosefly import guidance
from rosefly.guidance.geometry import Pose
from rosefly.guidance.kinematics.min_time import shortest_path_to_pose
from rosefly.guidance.numerics.blas_threads import single_blas_thread
from rosefly.guidance.plan import polyline_plan
from rosefly.guidance.planners.global_planner import plan_global

from ..logs.status import Status
from ..scenario.checks import planning_reason
from ..scenario.model import Scenario, ScenarioError, VehicleSpec
from .task import PlanSwitch, VehicleTask

__all__ = ["Replanning", "REPLANNING", "Replanner", "known_threats", "joined_plan", "ignoring_plan",
           "clairvoyant_plan", "JOIN_RADII", "JOIN_ALLOWANCE"]

JOIN_RADII = (2.0, 3.0, 4.0, 6.0, 8.0)
"""Where the join may meet the re-planned path: this many minimum turn radii along it (the cheapest
join wins). Two radii let a join turn through up to about 90 deg; eight let it reverse the course."""

JOIN_ALLOWANCE = 2.0
"""Turn radii of fuel kept for the join: a re-plan under a fuel limit plans within what is left less this."""


def known_threats(scenario: Scenario, appeared: Sequence[bool] | None = None,
                  refined: Sequence[int] | None = None,
                  true_threats: Sequence[guidance.Threat] | None = None) -> tuple[guidance.Threat, ...]:
    """The threats the planner knows: those known from take-off and the appeared ones, at their known positions.

    Parameters
    ----------
    scenario : Scenario
    appeared : sequence of bool, optional
        Per threat, whether it has switched on; default none has (take-off).
    refined : sequence of int, optional
        Per threat, how many times its position estimate's error has halved
        (:meth:`~rosefly.sim.scenario.model.Appearance.refinements`); default none (take-off).
    true_threats : sequence of Threat, optional
        The true threats the estimates converge to (a campaign run's realisation); default the
        scenario's. Needed only with ``refined``.
    """
    true = scenario.threats if true_threats is None else tuple(true_threats)
    out = []
    for j, threat in enumerate(scenario.threats):
        a = scenario.appearances[j] if scenario.appearances else None
        if a is None:
            out.append(threat)
        elif not a.pops_up or (appeared is not None and appeared[j]):
            k = 0 if refined is None else refined[j]
            out.append(a.planned(threat) if k == 0 else a.estimate(true[j], k))
    return tuple(out)


def _plan(v: VehicleSpec, start: Sequence[float], threats: Sequence[guidance.Threat],
          max_length: float | None, warm: guidance.Plan | None = None) -> guidance.Plan:
    """guidance.plan of the vehicle's options from ``start`` (m) to its goal (raises PlanningError).

    ``warm``: the last plan, when it is the global planner's: the re-plan is the global planner's too,
    warm-started from it (:func:`rosefly.guidance.planners.global_planner.plan_global`'s ``warm``).
    """
    p = v.plan
    here = (float(start[0]), float(start[1]))
    with single_blas_thread():
        if warm is not None and warm.method == "global":
            problem = guidance.PlanningProblem(here, v.goal, tuple(threats), max_length=max_length,
                                               max_range=p.max_range, length_weight=p.length_weight)
            return plan_global(problem, warm=warm)
        return guidance.plan(here, v.goal, tuple(threats), method=p.method, max_length=max_length,
                             max_range=p.max_range, length_weight=p.length_weight, options=p.options())


def ignoring_plan(scenario: Scenario, index: int) -> guidance.Plan:
    """Vehicle ``index``'s take-off plan: the threats known at take-off, where the planner is told they are."""
    v = scenario.vehicles[index]
    return _plan(v, v.start, known_threats(scenario), v.plan.max_length)


def clairvoyant_plan(scenario: Scenario, index: int,
                     true_threats: Sequence[guidance.Threat] | None = None) -> guidance.Plan:
    """The plan of vehicle ``index`` that knew every threat, at its true position, at take-off.

    ``true_threats``: the true threats (a campaign run's realisation); default the scenario's.
    """
    v = scenario.vehicles[index]
    return _plan(v, v.start, scenario.threats if true_threats is None else tuple(true_threats), v.plan.max_length)


def joined_plan(pose: Pose, turn_radius: float, plan: guidance.Plan,
                threats: Sequence[guidance.Threat]) -> guidance.Plan:
    """A plan from ``pose`` tangent to its course: a Dubins join of ``turn_radius``, then ``plan`` from where it meets it.

    Parameters
    ----------
    pose : Pose
        The aircraft's position (m) and course over ground (rad), where the joined plan starts.
    turn_radius : float
        The join's turn radius, m (the vehicle's minimum).
    plan : guidance.Plan
        The re-planned path from (about) the pose's position to the goal.
    threats : sequence of Threat
        What the joined plan's cost is counted against (the known threats).

    Returns
    -------
    guidance.Plan
        A polyline plan (method ``"replan:<plan.method>"``) whose first course is ``pose.course``; it
        meets ``plan`` at one of its vertices, with that vertex's course, at :data:`JOIN_RADII` turn
        radii along it or at its goal, whichever joined path exposes least.
    """
    s, path = np.asarray(plan.arc_length), np.asarray(plan.path)
    course = np.unwrap(np.asarray(plan.course))
    step = turn_radius * math.radians(5.0)
    best = None
    meets = sorted({int(min(np.searchsorted(s, k * turn_radius), len(s) - 1)) for k in JOIN_RADII})
    for k in meets:
        if k == 0:
            continue
        join = shortest_path_to_pose(pose, Pose(float(path[k, 0]), float(path[k, 1]), float(course[k])), turn_radius)
        points, _, _ = join.sample(step)
        vertices = np.vstack([points[:-1], path[k:]])
        keep = np.concatenate([[True], np.hypot(*np.diff(vertices, axis=0).T) > 1e-6])  # no repeated vertex
        vertices = vertices[keep]
        if len(vertices) < 2:
            continue
        candidate = polyline_plan(vertices, tuple(threats), f"replan:{plan.method}",
                                  details={"join_length": join.length, "join_meets": float(s[k])})
        if best is None or candidate.cost < best.cost:
            best = candidate
    if best is None:
        raise guidance.PlanningError(f"the re-planned path ({s[-1]:.0f} m) is too short to join from the present "
                                     "course")
    # the first vertex's course is the pose's (the polyline's own first course is a one-sided difference)
    c = np.asarray(best.course).copy()
    c[0] = pose.course
    return polyline_plan(best.path, tuple(threats), best.method, course=c, details=best.details)


class Replanner:
    """One vehicle's re-planning in one flight (mutable: which threats have appeared, what is known of them).

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario (what the planner is told).
    index : int
        The vehicle's position in ``scenario.vehicles``.
    true_threats : sequence of Threat
        The threats as they are (a campaign run's realisation), in scenario order: a pop-up switches
        on by its true position, and a position estimate converges to it.
    turn_radius : float
        The vehicle's minimum turn radius, m (of its join).
    last : guidance.Plan, optional
        The take-off plan (a global plan warm-starts the first re-plan).

    Notes
    -----
    The events of a tick, in this order: threats that switch on (``"threat 1 appeared"``), position
    estimates that improve (``"threat 2 position updated (error 250 m)"``: the error of the known
    position halves at ``refines_within`` and every halving of the range, see
    :class:`~rosefly.sim.scenario.model.Appearance`), and the period (``"periodic re-plan"``, every
    ``plan.replan_period`` s from take-off). Several at one tick make one re-plan, their events joined by
    ``"; "``. An estimate of a threat not yet switched on improves silently (it is not planned against).
    """

    def __init__(self, scenario: Scenario, index: int, true_threats: Sequence[guidance.Threat],
                 turn_radius: float, last: guidance.Plan | None = None) -> None:
        self.scenario, self.vehicle = scenario, scenario.vehicles[index]
        self.true = tuple(true_threats)
        self.turn_radius = float(turn_radius)
        self.appeared = [False] * len(self.true)
        self.refined = [0] * len(self.true)
        self.watch = [j for j, a in enumerate(scenario.appearances) if a.pops_up]
        self.refining = [j for j, a in enumerate(scenario.appearances) if a.refines_within is not None]
        self.period = self.vehicle.plan.replan_period
        self.next_periodic = self.period
        self.last = last

    def _events(self, state: guidance.LawState) -> list[str]:
        """This tick's events (:class:`Replanner`'s notes); updates what is known."""
        events = []
        a = self.scenario.appearances
        new = [j for j in self.watch if not self.appeared[j]
               and a[j].appeared(state.time, state.east, state.north, self.true[j])]
        for j in new:
            self.appeared[j] = True
        if new:
            events.append(f"threat {', '.join(str(j) for j in new)} appeared")
        for j in self.refining:
            k = a[j].refinements(math.hypot(state.east - self.true[j].east, state.north - self.true[j].north))
            if k <= self.refined[j]:
                continue
            self.refined[j] = k
            if a[j].pops_up and not self.appeared[j]:
                continue
            known = a[j].known
            error = 2.0 ** -k * math.hypot(known[0] - self.true[j].east, known[1] - self.true[j].north)
            events.append(f"threat {j} position updated (error {error:.0f} m)")
        if self.period is not None and state.time >= self.next_periodic - 1e-9:
            while self.next_periodic <= state.time + 1e-9:
                self.next_periodic += self.period
            events.append("periodic re-plan")
        return events

    def __call__(self, state: guidance.LawState, flown: float) -> PlanSwitch | None:
        """The plan to switch to at this tick (None: fly on).

        Parameters
        ----------
        state : guidance.LawState
            The tick's position (m), time (s), course (rad) and ground speed (m/s).
        flown : float
            Ground distance flown so far, m (against the fuel limit).
        """
        events = self._events(state)
        if not events:
            return None
        event = "; ".join(events)
        threats = known_threats(self.scenario, self.appeared, self.refined, self.true)
        v = self.vehicle
        budget = None if v.plan.max_length is None else v.plan.max_length - flown
        here = (state.east, state.north)
        if budget is not None and budget < math.dist(here, v.goal):
            return PlanSwitch(state.time, event, None, f"{budget:.0f} m of fuel left, the goal is "
                              f"{math.dist(here, v.goal):.0f} m away", Status.UNREACHABLE)
        try:
            # the join may add up to about two turn radii to the re-planned path: plan within what is left of that
            replanned = _plan(v, here, threats, None if budget is None else budget - JOIN_ALLOWANCE * self.turn_radius,
                              self.last)
            joined = joined_plan(Pose(state.east, state.north, state.course), self.turn_radius, replanned, threats)
        except guidance.PlanningError as exc:
            if isinstance(exc, guidance.LengthBoundError) and exc.which == "distance":
                return PlanSwitch(state.time, event, None, planning_reason(exc), Status.UNREACHABLE)
            return PlanSwitch(state.time, event, None, f"re-plan failed, the last plan kept: {planning_reason(exc)}")
        if budget is not None and joined.length > budget:
            return PlanSwitch(state.time, event, None, f"the joined re-plan is {joined.length:.0f} m, {budget:.0f} m "
                              "of fuel left", Status.UNREACHABLE)
        self.last = replanned
        return PlanSwitch(state.time, event, joined, "")


@dataclass(frozen=True)
class _ReplannerFactory:
    """``factory(true_threats, turn_radius) -> Replanner`` of one vehicle (picklable, for campaigns)."""

    scenario: Scenario
    index: int
    plan: guidance.Plan | None = None

    def __call__(self, true_threats: Sequence[guidance.Threat], turn_radius: float) -> Replanner:
        return Replanner(self.scenario, self.index, true_threats, turn_radius, self.plan)


class Replanning:
    """Each vehicle flies its own problem with the threats known at take-off, and re-plans as threats appear."""

    name = "replanning"
    plans_own_paths = False

    def plan(self, scenario: Scenario) -> tuple[VehicleTask, ...]:
        """One task per vehicle: the take-off plan (:func:`ignoring_plan`) and its re-planner."""
        tasks = []
        for i, v in enumerate(scenario.vehicles):
            try:
                plan = ignoring_plan(scenario, i)
            except guidance.PlanningError as exc:
                raise ScenarioError(scenario.source, f"vehicles[{i}].plan",
                                    f"cannot plan vehicle {v.name!r} against the threats known at take-off: "
                                    f"{planning_reason(exc)}") from exc
            tasks.append(VehicleTask(plan, replan=_ReplannerFactory(scenario, i, plan)))
        return tuple(tasks)


REPLANNING = Replanning()
"""The mission of a scenario whose threats carry appearance fields."""
