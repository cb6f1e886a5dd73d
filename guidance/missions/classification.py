"""Minimum-time classification missions: looks at a target from chosen directions (Hebert 2001, Secs. 7.5-7.6).

A look is taken with a circular sensor footprint of radius ``r`` whose centre lies ``d`` ahead of
the vehicle. The vehicle enters the target circle of radius ``nu = d + r`` orthogonally (heading at
the target, Sec. 7.5) and flies straight on for ``r``: the look is taken when the footprint is
centred on the target, at range ``d``. The look's aspect is the direction of the line of sight,
the approach course ``psi``, relative to the target's axis (:mod:`rosefly.guidance.missions.atr`).

Looks are Delta* apart in aspect (Sec. 7.3, :func:`rosefly.guidance.missions.atr.second_look_angle`). By the
target's symmetry a second look ``Delta*`` from the first has four candidate approach courses,
``psi1 +- Delta*`` and ``psi1 + pi +- Delta*`` (Fig. 7.23).

* One vehicle, several looks: the first look at the free orthogonal entry of least time (Type 1 or
  Type 2, :func:`rosefly.guidance.kinematics.min_time.shortest_path_to_circle`), every later one from the
  previous look point to the best of its four candidates.
* Several vehicles (Sec. 7.6): vehicle ``k`` looks at ``psi + sum of the chosen offsets``; the common
  ``psi`` (a grid, then a golden-section polish), the offsets' signs and half-turns and the
  assignment of vehicles to looks are chosen to minimise the time of the last look; all the
  candidates are ranked.

Wind: every leg is a minimum-time path in the air frame (:func:`rosefly.guidance.kinematics.min_time.wind_times`),
the approach courses are ground courses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..errors import KinematicsError
from ..geometry import CALM, Point, Pose, Wind
from ..kinematics import min_time as mt
from ..kinematics.min_time.path import _pose_path
from ..kinematics.min_time.targets import _point_path
from ..kinematics.min_time.wind import _wind_path
from ..plan import Plan
from ..threats import Threat
from . import atr
from .look_assignment import MAX_VEHICLES, search_looks

__all__ = ["Target", "Sensor", "Look", "VehicleMission", "CooperativeCandidate", "approach_offsets",
           "look_times", "plan_single_vehicle", "plan_cooperative"]


@dataclass(frozen=True)
class Target:
    """A rectangular target.

    Attributes
    ----------
    east, north : float
        Position, m.
    a, b : float
        Sides, m: ``a`` seen face-on looking along the axis, ``b`` broadside.
    heading : float
        Direction of the axis, rad clockwise from north.
    """

    east: float
    north: float
    a: float
    b: float
    heading: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "east", checks.coordinate(self.east, "target east"))
        object.__setattr__(self, "north", checks.coordinate(self.north, "target north"))
        object.__setattr__(self, "a", checks.positive(self.a, "target a (side)", "m"))
        object.__setattr__(self, "b", checks.positive(self.b, "target b (side)", "m"))
        object.__setattr__(self, "heading", checks.finite(self.heading, "target heading", "rad clockwise from north"))

    def aspect(self, line_of_sight: ArrayLike) -> np.ndarray:
        """Aspect angle of a look along ``line_of_sight`` (rad true): relative to the axis, in (-pi, pi].

        A NaN or infinite line of sight is refused (ValueError)."""
        los = np.asarray(line_of_sight, float)
        if not np.all(np.isfinite(los)):
            raise ValueError(f"line_of_sight must be finite rad, got {line_of_sight!r}")
        d = los - self.heading
        return np.pi - np.mod(np.pi - d, 2 * np.pi)

    def probability(self, line_of_sight: ArrayLike) -> np.ndarray:
        """Single-look classification probability of a look along ``line_of_sight`` (Eq. 7.1)."""
        return atr.rho(self.aspect(line_of_sight), self.a, self.b)


@dataclass(frozen=True)
class Sensor:
    """A sensor with a circular footprint ahead of the vehicle.

    Attributes
    ----------
    look_range : float
        Distance from the vehicle to the footprint's centre, d, m.
    footprint_radius : float
        Footprint radius r, m.
    run_in : float
        Straight flown before the target circle, m: the entry is planned at ``nu + run_in`` (the
        problem of Sec. 7.5 with that radius), so that a path follower has settled on the approach
        line before the footprint reaches the target. 0 is the dissertation's problem.
    """

    look_range: float
    footprint_radius: float
    run_in: float = 0.0

    def __post_init__(self) -> None:
        for name in ("look_range", "footprint_radius", "run_in"):
            check = checks.non_negative if name == "run_in" else checks.positive
            object.__setattr__(self, name, check(getattr(self, name), f"sensor {name}", "m"))

    @property
    def entry_range(self) -> float:
        """nu + run_in = d + r + run_in: the radius of the circle entered orthogonally, m."""
        return self.look_range + self.footprint_radius + self.run_in

    @property
    def dash(self) -> float:
        """Straight from the entry to the look point, r + run_in, m."""
        return self.footprint_radius + self.run_in


@dataclass(frozen=True)
class Look:
    """A planned look.

    Attributes
    ----------
    course : float
        Approach course = line of sight, rad true.
    time : float
        Time of the look from the mission start, s.
    position : tuple of float
        Where the vehicle is at the look (range d from the target), m.
    aspect : float
        Aspect relative to the target's axis, rad.
    probability : float
        Its classification probability.
    """

    course: float
    time: float
    position: tuple[float, float]
    aspect: float
    probability: float


@dataclass(frozen=True)
class VehicleMission:
    """One vehicle's part of a classification mission: legs, looks and the Plan to fly.

    Attributes
    ----------
    legs : tuple of MinTimePath
        Start to the first entry, the dash to the look point, the next entry, ..., then the egress
        to the goal.
    looks : tuple of Look
    target : Target
    sensor : Sensor
    turn_radius : float
        Planning turn radius, m.
    """

    legs: tuple[mt.MinTimePath, ...]
    looks: tuple[Look, ...]
    target: Target
    sensor: Sensor
    turn_radius: float

    @property
    def last_look_time(self) -> float:
        """Time of the last look, s."""
        return self.looks[-1].time

    def plan(self, threats: tuple[Threat, ...] = ()) -> Plan:
        """The legs joined into one ``"min-time"`` Plan (this mission as its solution)."""
        pts, course = [], []
        for k, leg in enumerate(self.legs):
            p, c, _ = leg.sample()
            sl = slice(0 if k == 0 else 1, None)
            pts.append(p[sl]), course.append(c[sl])
        details = {"time": sum(leg.time for leg in self.legs), "turn_radius": self.turn_radius,
                   "last_look_time": self.last_look_time, "looks": len(self.looks),
                   "probability": atr.classification_probability([lk.probability for lk in self.looks])}
        return mt.path_plan(np.concatenate(pts), np.concatenate(course), tuple(threats), length=None,
                            details=details, solution=self)


EVERY_TIE = 2
"""Up to this many vehicles :func:`plan_cooperative` polishes every candidate the exhaustive search could
rank first (the same result bit for bit); with more, the least on the grid only."""


def approach_offsets(delta: float) -> tuple[float, ...]:
    """The four approach-course changes that change the aspect by ``delta`` (Fig. 7.23), rad."""
    return (delta, -delta, math.pi + delta, math.pi - delta)


def _entry(target: Target, nu: float, course: ArrayLike) -> np.ndarray:
    """Entry points at range ``nu`` before the target along each approach course, shape (..., 2)."""
    c = np.asarray(course, float)
    return np.stack([target.east - nu * np.sin(c), target.north - nu * np.cos(c)], axis=-1)


def look_times(position: ArrayLike, course: float, target: Target, sensor: Sensor, approach: ArrayLike,
               turn_radius: float, airspeed: float, wind: ArrayLike = (0.0, 0.0)) -> np.ndarray:
    """Minimum times to looks along many approach courses (vectorised), s.

    The time to the orthogonal entry at range ``nu + run_in`` with course ``approach`` plus the dash
    of ``r + run_in`` to the look point at the ground speed along it. A kernel: nothing is checked
    but the turn radius; NaN in, NaN out (a NaN course or position gives a NaN time).
    """
    app = np.asarray(approach, float)
    w = np.asarray(wind, float)
    pos = np.broadcast_to(np.asarray(position, float), app.shape + (2,))
    ent = _entry(target, sensor.entry_range, app)
    if not np.any(w):
        lengths, _ = mt.dubins_lengths(pos, np.full(app.shape, course), ent, app, turn_radius, segments=False)
        t = mt.shortest_word(lengths)[0] / airspeed
    else:
        t, _ = mt.wind_times(pos, np.full(app.shape, course), ent, app, turn_radius, airspeed, w)
    return t + sensor.dash / _ground_speed(app, airspeed, w)


def _ground_speed(course: np.ndarray, v: float, w: np.ndarray) -> np.ndarray:
    """Ground speed along ``course`` at airspeed ``v`` in wind ``w``, m/s."""
    ue, un = np.sin(course), np.cos(course)
    cross = w[0] * un - w[1] * ue
    return np.sqrt(v * v - cross * cross) + w[0] * ue + w[1] * un


def _leg_to_look(position: ArrayLike, course: float, target: Target, sensor: Sensor, approach: float, r: float,
                 v: float, w: np.ndarray) -> tuple[mt.MinTimePath, mt.MinTimePath]:
    """The path to the entry along ``approach`` and the dash to the look point."""
    ent = _entry(target, sensor.entry_range, np.array(approach))
    if np.any(w):
        leg = _wind_path(position, course, ent, approach, r, v, w)
    else:
        leg = _pose_path(position, course, ent, approach, r)
        leg = mt.MinTimePath(leg.start, leg.course, r, leg.word, leg.segments, airspeed=v)
    e = leg.end()
    gs = float(_ground_speed(np.array(approach), v, w))
    dash = mt.MinTimePath((e[0], e[1]), float(approach), r, "S", (sensor.dash * v / gs,), airspeed=v,
                          wind=(float(w[0]), float(w[1])))
    return leg, dash


def _look(target: Target, approach: float, time: float, dash: mt.MinTimePath) -> Look:
    """The look at the end of ``dash``."""
    e = dash.end()
    return Look(course=float(approach), time=float(time), position=(e[0], e[1]),
                aspect=float(target.aspect(approach)), probability=float(target.probability(approach)))


def _egress(position: ArrayLike, course: float, goal: ArrayLike, r: float, v: float, w: np.ndarray) -> mt.MinTimePath:
    """Least-time path from the last look to the goal, free final course."""
    if np.any(w):
        # free final course in wind: the best of 72 ground courses at the goal
        courses = np.linspace(-math.pi, math.pi, 72, endpoint=False)
        t, res = mt.wind_times(np.broadcast_to(np.asarray(position, float), (72, 2)), np.full(72, course),
                               np.broadcast_to(np.asarray(goal, float), (72, 2)), courses, r, v, w)
        t = np.where(res < 1e-6, t, np.inf)
        return _wind_path(position, course, goal, float(courses[int(np.argmin(t))]), r, v, w)
    p = _point_path(position, course, goal, r, 0.0, "point")
    return mt.MinTimePath(p.start, p.course, r, p.word, p.segments, airspeed=v, kind="point",
                          problem_type=p.problem_type)


def _first_course(position: ArrayLike, course: float, target: Target, sensor: Sensor, r: float, v: float,
                  w: np.ndarray) -> float:
    """Approach course of the least-time first look (free orthogonal entry)."""
    if not np.any(w):
        p = _point_path(position, course, (target.east, target.north), r, sensor.entry_range, "circle")
        return p.end()[2]
    grid = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    t = look_times(position, course, target, sensor, grid, r, v, w)
    k = int(np.argmin(t))
    fine = grid[k] + np.linspace(-math.pi / 360, math.pi / 360, 101)
    return float(fine[int(np.argmin(look_times(position, course, target, sensor, fine, r, v, w)))])


def plan_single_vehicle(start: Pose, goal: Point, target: Target, sensor: Sensor, turn_radius: float,
                        airspeed: float, *, looks: int = 2, wind: Wind = CALM,
                        model: atr.Model = "transcript") -> VehicleMission:
    """One vehicle: ``looks`` looks, each ``Delta*`` in aspect from the previous, in least time, then the goal.

    Parameters
    ----------
    start : Pose
        East/north (m) and start course over ground (rad).
    goal : Point
        East/north, m: where the vehicle goes after the last look.
    target : Target
    sensor : Sensor
    turn_radius : float
        R, m (in the air frame).
    airspeed : float
        m/s.
    looks : int
        Number of looks (>= 1).
    wind : Wind
        Steady wind, m/s.
    model : {"transcript", "piecewise"}
        The J model that sets Delta*.

    Raises
    ------
    KinematicsError
        If the start is inside the look circle, or the wind leaves no path.
    """
    looks = checks.integer(looks, "looks", minimum=1)
    checks.place(start, Pose, "start"), checks.place(goal, Point, "goal")
    checks.instance(target, Target, "target"), checks.instance(sensor, Sensor, "sensor")
    checks.positive(turn_radius, "turn_radius", "m"), checks.positive(airspeed, "airspeed", "m/s")
    checks.instance(wind, Wind, "wind")
    course = start.course
    start, goal = (start.east, start.north), (goal.east, goal.north)
    w = np.array([wind.east, wind.north])
    r, v = float(turn_radius), float(airspeed)
    _check_start(start, target, sensor)
    delta = atr.second_look_angle(target.a, target.b, model=model)
    approach = _first_course(start, course, target, sensor, r, v, w)
    legs: list[mt.MinTimePath] = []
    planned: list[Look] = []
    pos, crs, t0 = (float(start[0]), float(start[1])), float(course), 0.0
    for k in range(looks):
        if k > 0:
            cands = np.array([approach + o for o in approach_offsets(delta)])
            approach = float(cands[int(np.argmin(look_times(pos, crs, target, sensor, cands, r, v, w)))])
        leg, dash = _leg_to_look(pos, crs, target, sensor, approach, r, v, w)
        legs += [leg, dash]
        t0 += leg.time + dash.time
        lk = _look(target, approach, t0, dash)
        planned.append(lk)
        pos, crs = lk.position, approach
    legs.append(_egress(pos, crs, goal, r, v, w))
    return VehicleMission(tuple(legs), tuple(planned), target, sensor, r)


def _check_start(start: ArrayLike, target: Target, sensor: Sensor) -> None:
    """A start must lie outside the circle its looks enter."""
    rng = math.hypot(target.east - float(start[0]), target.north - float(start[1]))
    if rng <= sensor.entry_range:
        raise KinematicsError(f"a start {rng:.6g} m from the target is inside the look circle "
                         f"(look_range + footprint_radius = {sensor.entry_range:.6g} m)")


@dataclass(frozen=True)
class CooperativeCandidate:
    """One candidate of a cooperative mission (Sec. 7.6).

    Attributes
    ----------
    courses : tuple of float
        Each vehicle's approach course, rad, in vehicle order.
    times : tuple of float
        Each vehicle's look time, s.
    last_look_time : float
        The largest of ``times``: what candidates are ranked by.
    """

    courses: tuple[float, ...]
    times: tuple[float, ...]
    last_look_time: float


def plan_cooperative(starts: Sequence[Pose], goals: Sequence[Point], target: Target, sensor: Sensor,
                     turn_radii: ArrayLike, airspeeds: ArrayLike, *, wind: Wind = CALM,
                     model: atr.Model = "transcript", grid: int = 360
                     ) -> tuple[list[VehicleMission], list[CooperativeCandidate]]:
    """Several vehicles, one look each, consecutive looks ``Delta*`` apart, the last look as early as possible.

    Parameters
    ----------
    starts : sequence of Pose
        Each vehicle's east/north (m) and start course over ground (rad).
    goals : sequence of Point
        Each vehicle's goal after its look, east/north, m.
    target, sensor : Target, Sensor
    turn_radii, airspeeds : array_like, shape (n,)
        Each vehicle's R (m) and airspeed (m/s).
    wind : Wind
    model : {"transcript", "piecewise"}
    grid : int
        Samples of the common approach course before the polish.

    Returns
    -------
    missions : list of VehicleMission
        The best candidate's missions, in vehicle order.
    ranked : list of CooperativeCandidate
        Every candidate (each at its best common course), shortest last-look time first.
    """
    starts, goals = list(starts), list(goals)
    radii, speeds = np.atleast_1d(np.asarray(turn_radii, float)), np.atleast_1d(np.asarray(airspeeds, float))
    n = checks.same_length(("starts", starts), ("goals", goals), ("turn_radii", radii), ("airspeeds", speeds))
    if not 1 <= n <= MAX_VEHICLES:
        raise ValueError(f"plan_cooperative takes at least one and at most {MAX_VEHICLES} vehicles, got {n} "
                         "(the search grows as 4**(n-1) n! in the worst case)")
    grid = checks.integer(grid, "grid (samples of the common approach course)", minimum=4)
    for i in range(n):
        checks.place(starts[i], Pose, f"starts[{i}]"), checks.place(goals[i], Point, f"goals[{i}]")
        checks.positive(radii[i], f"turn_radii[{i}]", "m"), checks.positive(speeds[i], f"airspeeds[{i}]", "m/s")
    checks.instance(target, Target, "target"), checks.instance(sensor, Sensor, "sensor")
    checks.instance(wind, Wind, "wind")
    s = np.array([(p.east, p.north) for p in starts], float)
    c0 = np.array([p.course for p in starts], float)
    rs, vs = radii, speeds
    w = np.array([wind.east, wind.north])
    for p in s:
        _check_start(p, target, sensor)
    delta = atr.second_look_angle(target.a, target.b, model=model)
    # Look k's course is psi + offset_k; offsets are cumulative sums of the four changes of Fig. 7.23.
    changes = approach_offsets(delta)
    psi = np.linspace(-math.pi, math.pi, grid, endpoint=False)

    def times(vehicle: int, crs: np.ndarray) -> np.ndarray:
        return look_times(s[vehicle], c0[vehicle], target, sensor, crs, rs[vehicle], vs[vehicle], w)

    # Only the candidates the branch and bound cannot rule out are polished, in the order of the
    # exhaustive search (offset sequences sorted, assignments lexicographic), so that ties rank alike.
    found, _ = search_looks(n, times, changes, psi, every_tie=n <= EVERY_TIE)
    polished: dict[tuple[tuple[float, ...], tuple[int, ...]], CooperativeCandidate] = {}
    least = math.inf
    for c in found:  # least bound first: one whose bound is past the best polished cannot win
        if c.lower > least * (1.0 + 1e-9):
            break
        offs = tuple(np.cumsum((0.0,) + tuple(changes[j] for j in c.changes)))
        perm = c.assignment
        if (offs, perm) in polished:
            continue
        polished[(offs, perm)] = _polished(times, psi, offs, perm)
        least = min(least, polished[(offs, perm)].last_look_time)
    ranked = [polished[key] for key in sorted(polished)]
    ranked.sort(key=lambda c: c.last_look_time)
    unique: list[CooperativeCandidate] = []  # the same courses reached through different offsets
    for c in ranked:
        if not any(max(abs(math.remainder(x - y, 2 * math.pi)) for x, y in zip(c.courses, u.courses)) < 1e-6
                   for u in unique):
            unique.append(c)
    ranked = unique
    best = ranked[0]
    missions = []
    g = np.array([(p.east, p.north) for p in goals], float)
    for i in range(n):
        leg, dash = _leg_to_look(s[i], c0[i], target, sensor, best.courses[i], rs[i], vs[i], w)
        lk = _look(target, best.courses[i], leg.time + dash.time, dash)
        egress = _egress(lk.position, best.courses[i], g[i], rs[i], vs[i], w)
        missions.append(VehicleMission((leg, dash, egress), (lk,), target, sensor, float(rs[i])))
    return missions, ranked


def _polished(times: Callable[[int, np.ndarray], np.ndarray], psi: np.ndarray, offs: tuple[float, ...],
              perm: tuple[int, ...]) -> CooperativeCandidate:
    """Vehicle ``perm[k]`` takes look ``k`` at ``psi + offs[k]``: the best common course on the grid, polished."""
    n, grid = len(perm), len(psi)

    def last(ps: np.ndarray) -> np.ndarray:
        return np.max([times(perm[k], ps + offs[k]) for k in range(n)], axis=0)
    table = last(psi)
    k = int(np.argmin(table))
    best_psi = _polish(last, psi[k] - 2 * math.pi / grid, psi[k] + 2 * math.pi / grid, psi[k], table[k])
    crs = [0.0] * n
    for j in range(n):
        crs[perm[j]] = math.remainder(float(best_psi + offs[j]), 2 * math.pi)
    tt = tuple(float(times(i, np.array([crs[i]]))[0]) for i in range(n))
    return CooperativeCandidate(tuple(crs), tt, max(tt))


def _polish(f: Callable[[np.ndarray], np.ndarray], lo: float, hi: float, x0: float, f0: float,
            iterations: int = 40) -> float:
    """Golden-section minimum of f on [lo, hi], keeping the best point seen (f may jump)."""
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    best_x, best_f = x0, f0
    a, b = lo, hi
    c, d = b - gr * (b - a), a + gr * (b - a)
    fc, fd = float(f(np.array([c]))[0]), float(f(np.array([d]))[0])
    for _ in range(iterations):
        for x, fx in ((c, fc), (d, fd)):
            if fx < best_f:
                best_x, best_f = x, fx
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - gr * (b - a)
            fc = float(f(np.array([c]))[0])
        else:
            a, c, fc = c, d, fd
            d = a + gr * (b - a)
            fd = float(f(np.array([d]))[0])
    return best_x
