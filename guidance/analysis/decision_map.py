"""Go between or go around two radars, for end points off the Voronoi edge (the question of Hebert Sec. 8.3).

Sec. 6.3.1 decides between and around only for end points on the Voronoi edge, with the around
path running out to infinity along the edge (Eq. 6.27-6.30, :func:`~rosefly.guidance.analysis.two_radar.decision_variable`);
Sec. 8.3 leaves the case of end points off the edge to "a numerical study". This module is that
study, for a length budget (a fuel limit ``max_length``): the start is fixed on one side of the
line through the radars, the goal sweeps a grid on the other side, and at every goal the best
path of length at most the budget is found in each class:

* **between**: the radars on either side of the path (it crosses the segment between them);
* **around**: both radars on the same side (it passes outside one of them; the cheaper of the two).

Each best path is an Euler-Lagrange extremal of ``int (G + lambda) ds`` (:mod:`rosefly.guidance.planners.extremal`),
free when the budget is slack (``lambda = 0``) and of the budget's length otherwise (``lambda > 0``,
Eq. 6.21-6.22). Extremals are continued over the grid: every goal is warm-started from the
collocation mesh of a solved neighbour of the same class, its end moved to the new goal, so a
grid of several hundred goals costs a few solver iterations per goal. A solution is kept only if
it is in the class its neighbour was (the angle it sweeps about each radar differs from the
neighbour's by less than ``pi``: a solution that jumped across a radar is refused and the goal
retried from another neighbour, then from a template path of the class).

A class is infeasible at a goal when the budget is not longer than the shortest path of the
class: the straight segment for between (when it passes between the radars; else the path
through a radar, of length ``|A - R_i| + |R_i - B|``) and the path through radar ``i`` for around
``i``; its cost is then infinite (the infimum is infinite as the path squeezes past the radar).

Units: east/north m; costs m**-3 for radars of power 1 (the threats' own units otherwise).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import PlanningError
from ..exposure import path_exposure
from ..planners.extremal import (ExposureField, ExtremalMesh, ExtremalSystem, estimate_multiplier_angle, mesh_from_path,
                                 solve_extremal, solve_mesh, solve_mesh_once)
from ..threats import Threat

__all__ = ["CLASSES", "DecisionMap", "ClassPath", "decision_map", "swept_angles", "class_of", "shortest_length",
           "best_in_class", "DEFAULT_TOLERANCE", "COST_SAMPLES"]

CLASSES: tuple[str, ...] = ("between", "around 1", "around 2")
"""The classes, by index: between the radars, outside radar 1 (``threats[0]``), outside radar 2."""

DEFAULT_TOLERANCE = 1e-4
"""``solve_bvp``'s relative residual over the grid: the costs then agree with those at 1e-6 to ~1e-6
(measured 1e-8 to 2e-6 relative on a 13 x 7 grid; an extremal's cost is stationary, its error second order)."""

COST_SAMPLES = 1024
"""Straight segments of the polyline whose exact exposure is a class's cost (chord error ~2e-6 relative)."""

# A solution may sweep about each radar at most this much more or less than its warm start did.
_SWEEP_JUMP = math.pi
# A warm start may grow the mesh to this many nodes (a converged neighbour's needs a few hundred;
# a failing solve stops here instead of at extremal's 5000), and is tried from this many neighbours.
_WARM_NODES = 1000
_WARM_SOURCES = 2
# Budget slack below which a class is not attempted from a template: its path squeezes past a
# radar (cost above 1/slack**3 of the radar's scale), and the other class wins by far.
_MIN_SLACK = 1e-3


def swept_angles(path: ArrayLike, threats: Sequence[Threat]) -> np.ndarray:
    """Angle the path sweeps as seen from each threat, rad (counter-clockwise positive), shape (K,).

    The sum of the wrapped changes of bearing between consecutive vertices: positive when the
    threat is on the path's left. Two paths with the same end points are in the same homotopy
    class of the plane without the threats when these agree.
    """
    p = np.asarray(path, dtype=float)
    out = np.empty(len(threats))
    for i, t in enumerate(threats):
        bearing = np.arctan2(p[:, 1] - t.north, p[:, 0] - t.east)
        out[i] = float(np.sum(np.angle(np.exp(1j * np.diff(bearing)))))
    return out


def class_of(path: ArrayLike, threats: Sequence[Threat]) -> int:
    """Index in :data:`CLASSES` of a path past two radars: between (0), around radar 1 (1) or 2 (2).

    Between when the radars are on opposite sides of the path; around radar ``i`` when both are on
    the same side, radar ``i`` being the one it wraps round (the larger swept angle: the other radar
    is seen beyond radar ``i``, across the path's detour).
    """
    s = swept_angles(path, threats)
    if s[0] * s[1] < 0.0:
        return 0
    return 1 if abs(s[0]) > abs(s[1]) else 2


@dataclass(frozen=True)
class _Frame:
    """The two radars in the map's normalised units: the start at the origin, unit radar separation."""

    start: np.ndarray
    scale: float
    c: float
    field: ExposureField
    radars: np.ndarray   # (2, 2), normalised
    along: np.ndarray    # unit vector radar 1 -> radar 2
    up: np.ndarray       # unit normal to the radar axis, pointing away from the start

    def to_normal(self, p: np.ndarray) -> np.ndarray:
        return (np.asarray(p, dtype=float) - self.start) / self.scale

    def to_world(self, p: np.ndarray) -> np.ndarray:
        return self.start + self.scale * np.asarray(p, dtype=float)


def _frame(start: np.ndarray, threats: tuple[Threat, Threat]) -> _Frame:
    positions = np.array([t.position for t in threats], dtype=float)
    scale = float(np.hypot(*(positions[1] - positions[0])))
    if scale <= 0.0:
        raise PlanningError("the two radars of a decision map must be at different positions", field="threats")
    k = np.array([t.exponent for t in threats], dtype=float)
    raw = np.array([t.power for t in threats], dtype=float) / scale ** k
    c = float(np.max(raw))
    radars = (positions - start) / scale
    along = radars[1] - radars[0]
    up = np.array([-along[1], along[0]])
    side = float(np.dot(-radars[0], up))      # the start's offset from the radar axis (normalised)
    if abs(side) < 1e-9:
        raise PlanningError("the start of a decision map must not lie on the line through the two radars "
                            "(between and around are told apart by the side the goal is on)", field="start")
    if side > 0.0:
        up = -up
    return _Frame(start=start, scale=scale, c=c, field=ExposureField(p=radars, w=raw / c, k=k), radars=radars,
                  along=along, up=up)


def _side(frame: _Frame, goal_n: np.ndarray) -> float:
    """Offset of a normalised goal from the radar axis towards the far side of the start (> 0 wanted)."""
    return float(np.dot(goal_n - frame.radars[0], frame.up))


def shortest_length(start: ArrayLike, goal: ArrayLike, threats: Sequence[Threat], which: int) -> float:
    """Length of the shortest path of class ``which`` (:data:`CLASSES`) from start to goal, m.

    For start and goal on opposite sides of the line through the radars: between is the straight
    segment when it crosses the line between the radars, else the path through the nearer radar;
    around radar ``i`` is the straight segment when it crosses the line outside radar ``i``, else
    the path through radar ``i``. The class's cost tends to infinity as a budget falls to this.
    """
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    r = np.array([t.position for t in threats[:2]], dtype=float)
    straight = float(np.hypot(*(b - a)))
    # where the segment crosses the radar axis, as a fraction u along radar 1 -> radar 2
    d = r[1] - r[0]
    n = np.array([-d[1], d[0]])
    sa, sb = float(np.dot(a - r[0], n)), float(np.dot(b - r[0], n))
    if sa * sb >= 0.0:
        raise PlanningError("start and goal must lie on opposite sides of the line through the radars")
    cross = a + (b - a) * (sa / (sa - sb))
    u = float(np.dot(cross - r[0], d) / np.dot(d, d))
    through = [float(np.hypot(*(a - ri)) + np.hypot(*(b - ri))) for ri in r]
    if which == 0:
        return straight if 0.0 < u < 1.0 else (through[0] if u <= 0.0 else through[1])
    if which == 1:
        return straight if u < 0.0 else through[0]
    if which == 2:
        return straight if u > 1.0 else through[1]
    raise PlanningError(f"class index must be 0, 1 or 2 ({', '.join(CLASSES)}), got {which!r}")


@dataclass(frozen=True)
class ClassPath:
    """The best path of one class to one goal within the budget.

    Attributes
    ----------
    path : numpy.ndarray, shape (COST_SAMPLES + 1, 2)
        East/north points, m.
    cost : float
        Exact exposure of the polyline.
    length : float
        Length of the extremal, m (the budget when ``multiplier > 0``).
    multiplier : float
        ``lambda``, exposure per m (0: the budget is slack).
    swept : numpy.ndarray, shape (2,)
        Angle swept about each radar, rad.
    """

    path: np.ndarray
    cost: float
    length: float
    multiplier: float
    swept: np.ndarray


def _moved(warm: ExtremalMesh, goal_n: np.ndarray) -> ExtremalMesh:
    """The warm mesh with its end moved to the new goal, linearly along the parameter."""
    y = warm.y.copy()
    y[:2] += warm.t[None, :] * (goal_n - y[:2, -1])[:, None]
    return ExtremalMesh(warm.t, y, warm.length, warm.b)


def _budgeted(frame: _Frame, goal_n: np.ndarray, limit_n: float, guess: ExtremalMesh, tol: float,
              max_nodes: int | None = None) -> tuple[ExtremalMesh, object] | None:
    """The extremal with length at most ``limit_n`` near ``guess``: free if no longer, else of that length.

    A constrained guess (``b > 0``) is solved at the budget first and released when its multiplier
    falls to 0 or below; a free one is solved free first and held to the budget when it grows past it.
    ``max_nodes`` (a warm start) makes a failing solve fail fast, without the coarse retry of
    :func:`~rosefly.guidance.planners.extremal.solve_extremal`.
    """
    def solve(system: ExtremalSystem, g: ExtremalMesh) -> tuple[ExtremalMesh, object] | None:
        return solve_mesh(system, g, tol) if max_nodes is None else solve_mesh_once(system, g, tol, max_nodes)

    fixed_system = ExtremalSystem(frame.field, goal_n, limit_n)
    free_system = ExtremalSystem(frame.field, goal_n, None)
    if guess.b > 0.0:
        fixed = solve(fixed_system, ExtremalMesh(guess.t, guess.y, limit_n, guess.b))
        if fixed is not None and fixed[0].b > 0.0:
            return fixed
        seed = fixed[0] if fixed is not None else guess
        free = solve(free_system, ExtremalMesh(seed.t, seed.y, seed.length, 0.0))
        return free if free is not None and free[0].length <= limit_n * (1.0 + 1e-12) else fixed
    free = solve(free_system, guess)
    if free is not None and free[0].length <= limit_n * (1.0 + 1e-12):
        return free
    seed = free[0] if free is not None else guess
    return solve(fixed_system, ExtremalMesh(seed.t, seed.y, limit_n, max(estimate_multiplier_angle(frame.field, seed), 0.0)))


def _template(frame: _Frame, goal_n: np.ndarray, which: int) -> np.ndarray:
    """A normalised polyline of class ``which``: through the radars' midpoint, or round a radar's outer side."""
    if which == 0:
        mid = frame.radars.mean(axis=0)
        return np.array([np.zeros(2), mid - 0.05 * frame.up, mid + 0.05 * frame.up, goal_n])
    r = frame.radars[which - 1]
    out = -frame.along if which == 1 else frame.along
    return np.array([np.zeros(2), r + 0.5 * out - 0.5 * frame.up, r + 0.5 * out + 0.5 * frame.up, goal_n])


def _class_path(frame: _Frame, out: tuple[ExtremalMesh, object], threats: tuple[Threat, Threat]) -> ClassPath:
    mesh, sol = out
    y = sol.sol(np.linspace(0.0, 1.0, COST_SAMPLES + 1))
    path = frame.to_world(y[:2].T)
    path.setflags(write=False)
    swept = swept_angles(path, threats)
    return ClassPath(path=path, cost=float(path_exposure(path, threats)), length=mesh.length * frame.scale,
                     multiplier=frame.c * math.tan(mesh.b) if mesh.b > 0.0 else 0.0, swept=swept)


def _from_template(frame: _Frame, threats: tuple[Threat, Threat], goal_n: np.ndarray, limit_n: float, which: int,
                   tol: float) -> tuple[ExtremalMesh, object] | None:
    """A class's extremal from its template path (by :func:`solve_extremal`'s continuation in length)."""
    template = frame.to_world(_template(frame, goal_n, which))
    goal = frame.to_world(goal_n)
    try:
        sol = solve_extremal(frame.start, goal, threats, template, max_length=limit_n * frame.scale, tol=tol,
                             samples=256)
    except PlanningError:
        return None
    if class_of(sol.path, threats) != which:
        return None
    guess = mesh_from_path(frame.to_normal(sol.path), frame.field)
    return _budgeted(frame, goal_n, limit_n, guess, tol)


def best_in_class(start: ArrayLike, goal: ArrayLike, threats: Sequence[Threat], budget: float, which: int, *,
                  guess: ArrayLike | None = None, tol: float = DEFAULT_TOLERANCE) -> ClassPath:
    """The least-exposure path of class ``which`` from start to goal with length at most ``budget``.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m, on opposite sides of the line through the radars.
    threats : sequence of two Threat
    budget : float
        Largest length, m.
    which : int
        Index in :data:`CLASSES`.
    guess : array_like, shape (N, 2), optional
        A path of the class from start to goal (or to a nearby goal: its end is moved), m; default a
        template of the class.
    tol : float
        ``solve_bvp``'s relative residual.

    Raises
    ------
    PlanningError
        The class is infeasible within the budget, or no extremal of the class was found.
    """
    radars = _two(threats)
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    frame = _frame(a, radars)
    goal_n = frame.to_normal(b)
    shortest = shortest_length(a, b, radars, which)
    if not budget > shortest:
        raise PlanningError(f"a budget of {budget:.9g} m does not exceed the shortest {CLASSES[which]} path, "
                            f"{shortest:.9g} m", field="max_length")
    limit_n = budget / frame.scale
    if guess is None:
        out = _from_template(frame, radars, goal_n, limit_n, which, tol)
    else:
        init = mesh_from_path(frame.to_normal(np.asarray(guess, dtype=float)), frame.field)
        out = _budgeted(frame, goal_n, limit_n, _moved(init, goal_n), tol)   # a neighbouring goal's path will do
    if out is None or class_of(frame.to_world(out[1].sol(np.linspace(0, 1, 257))[:2].T), radars) != which:
        raise PlanningError(f"no {CLASSES[which]} extremal found from start {_point(a)} to goal {_point(b)} "
                            f"within {budget:.9g} m")
    return _class_path(frame, out, radars)


def _point(p: np.ndarray) -> str:
    """An east/north point for a message, m."""
    return f"({float(p[0]):.6g}, {float(p[1]):.6g}) m"


def _two(threats: Sequence[Threat]) -> tuple[Threat, Threat]:
    items = tuple(threats)
    if len(items) != 2 or not all(isinstance(t, Threat) for t in items):
        raise PlanningError(f"a decision map is between exactly two threats, got {len(items)}", field="threats")
    return items[0], items[1]


@dataclass(frozen=True)
class DecisionMap:
    """Best cost of each class over a grid of goals, for a fixed start and budget.

    Attributes
    ----------
    start : tuple of float
        East/north start, m.
    threats : tuple of two Threat
    budget : float
        Largest path length, m.
    east, north : numpy.ndarray, shapes (nx,), (ny,)
        The goal grid, m.
    costs : numpy.ndarray, shape (3, ny, nx)
        Best exposure of each class of :data:`CLASSES` at each goal: ``inf`` where the class is
        infeasible within the budget, ``nan`` where no extremal was found (counted in ``unresolved``).
    multipliers : numpy.ndarray, shape (3, ny, nx)
        ``lambda`` of each best path (0 where the budget is slack; nan where there is none).
    solves : int
        Boundary-value solves attempted.
    unresolved : int
        Feasible (goal, class) pairs with no extremal found.
    """

    start: tuple[float, float]
    threats: tuple[Threat, Threat]
    budget: float
    east: np.ndarray
    north: np.ndarray
    costs: np.ndarray
    multipliers: np.ndarray
    solves: int
    unresolved: int

    @property
    def between(self) -> np.ndarray:
        """Best between cost, shape (ny, nx)."""
        return self.costs[0]

    @property
    def around(self) -> np.ndarray:
        """Best around cost (the cheaper radar to pass outside), shape (ny, nx)."""
        return np.fmin(self.costs[1], self.costs[2])

    @property
    def log_ratio(self) -> np.ndarray:
        """``ln(J_between / J_around)``: negative where going between is cheaper (Eq. 6.30's ``ln D``)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log(self.between) - np.log(self.around)

    @property
    def go_between(self) -> np.ndarray:
        """True where between is strictly cheaper, shape (ny, nx) (False where both are infeasible)."""
        return self.between < self.around


def _feasible(start: np.ndarray, goal: np.ndarray, threats: tuple[Threat, Threat], budget: float,
              which: int) -> float:
    """Relative slack of the budget over the class's shortest path (<= 0: infeasible)."""
    return budget / shortest_length(start, goal, threats, which) - 1.0


def _neighbours(i: int, j: int, ny: int, nx: int) -> list[tuple[int, int]]:
    out = []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if (di or dj) and 0 <= i + di < ny and 0 <= j + dj < nx:
                out.append((i + di, j + dj))
    return out


def _visit_order(feasible: np.ndarray, seed: tuple[int, int]) -> list[tuple[int, int]]:
    """The feasible goals in breadth-first order outwards from ``seed`` (8-neighbourhood)."""
    ny, nx = feasible.shape
    order = [seed]
    queued = {seed}
    head = 0
    while head < len(order):
        i, j = order[head]
        head += 1
        for n in _neighbours(i, j, ny, nx):
            if n not in queued and feasible[n]:
                queued.add(n)
                order.append(n)
    return order


def _continue_over(frame: _Frame, threats: tuple[Threat, Threat], goals: np.ndarray, slack: np.ndarray,
                   limit_n: float, which: int, tol: float, order: list[tuple[int, int]],
                   fallback: dict[tuple[int, int], tuple[ExtremalMesh, np.ndarray]]) -> tuple[dict, dict, int]:
    """One continuation sweep of class ``which`` over the goals in ``order``.

    Each goal is warm-started from its neighbours solved earlier in this sweep (the nearest first),
    then from ``fallback`` (the mesh another sweep found there), then from the class's template.
    Returns the meshes and paths found (by goal) and the number of solves.
    """
    ny, nx = slack.shape
    meshes: dict[tuple[int, int], tuple[ExtremalMesh, np.ndarray]] = {}
    found: dict[tuple[int, int], ClassPath] = {}
    solves = 0
    for i, j in order:
        goal_n = frame.to_normal(goals[i, j])
        sources = sorted((n for n in _neighbours(i, j, ny, nx) if n in meshes),
                         key=lambda n: abs(n[0] - i) + abs(n[1] - j))
        warm = [meshes[n] for n in sources[:_WARM_SOURCES]] + ([fallback[(i, j)]] if (i, j) in fallback else [])
        result = None
        for mesh, swept in warm:
            solves += 1
            out = _budgeted(frame, goal_n, limit_n, _moved(mesh, goal_n), tol, _WARM_NODES)
            if out is None:
                continue
            candidate = _class_path(frame, out, threats)
            if np.all(np.abs(candidate.swept - swept) < _SWEEP_JUMP) and class_of(candidate.path, threats) == which:
                result = (out[0], candidate)
                break
        if result is None and slack[i, j] > _MIN_SLACK:
            solves += 1
            out = _from_template(frame, threats, goal_n, limit_n, which, tol)
            if out is not None:
                result = (out[0], _class_path(frame, out, threats))
        if result is not None:
            meshes[(i, j)] = (result[0], result[1].swept)
            found[(i, j)] = result[1]
    return meshes, found, solves


def _sweep_class(frame: _Frame, threats: tuple[Threat, Threat], goals: np.ndarray, slack: np.ndarray,
                 limit_n: float, which: int, tol: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Costs and multipliers of class ``which`` over the goal grid (ny, nx, 2), by continuation.

    A class may have more than one extremal at a goal (a fold of the family: the continued branch
    stops being the cheapest, or ends). Two sweeps follow the branches from opposite directions:
    outwards from the goal of largest slack (solved from the class's template), then back in the
    reverse order; each goal keeps the cheaper. Returns costs, multipliers and the number of solves.
    """
    ny, nx = slack.shape
    costs = np.where(slack > 0.0, np.nan, np.inf)
    lambdas = np.full((ny, nx), np.nan)
    feasible = slack > 0.0
    if not feasible.any():
        return costs, lambdas, 0
    seed = tuple(int(v) for v in np.unravel_index(np.argmax(np.where(feasible, slack, -np.inf)), slack.shape))
    order = _visit_order(feasible, seed)
    meshes, first, solves = _continue_over(frame, threats, goals, slack, limit_n, which, tol, order, {})
    _, second, more = _continue_over(frame, threats, goals, slack, limit_n, which, tol, order[::-1], meshes)
    for key in set(first) | set(second):
        best = min((f[key] for f in (first, second) if key in f), key=lambda p: p.cost)
        costs[key] = best.cost
        lambdas[key] = best.multiplier
    return costs, lambdas, solves + more


def decision_map(start: ArrayLike, threats: Sequence[Threat], budget: float, east: ArrayLike, north: ArrayLike, *,
                 tol: float = DEFAULT_TOLERANCE) -> DecisionMap:
    """Best between and around costs from a fixed start to every goal of a grid, within a length budget.

    Parameters
    ----------
    start : array_like, shape (2,)
        East/north start, m, off the line through the radars.
    threats : sequence of two Threat
        The radars (any powers and exponents).
    budget : float
        Largest path length, m (``max_length``).
    east, north : array_like
        Increasing goal coordinates, m; every goal must lie on the far side of the line through the
        radars from the start.
    tol : float
        ``solve_bvp``'s relative residual.

    Returns
    -------
    DecisionMap

    Raises
    ------
    PlanningError
        Not two threats, a start on the radar axis, a goal on the start's side, a budget that is
        not a length > 0 m, or grids that are not increasing finite values.
    """
    radars = _two(threats)
    a = np.asarray(start, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"start must be a finite east/north point, got {start!r}", field="start")
    if not (isinstance(budget, (int, float)) and math.isfinite(budget) and budget > 0.0):
        raise PlanningError(f"budget must be a length > 0 m, got {budget!r}", field="max_length")
    if not (0.0 < tol < 1e-2):
        raise PlanningError(f"tol must be a relative residual in (0, 0.01), got {tol!r}")
    xs, ys = np.asarray(east, dtype=float).ravel(), np.asarray(north, dtype=float).ravel()
    for name, v in (("east", xs), ("north", ys)):
        if v.size < 1 or not np.all(np.isfinite(v)) or np.any(np.diff(v) <= 0.0):
            raise PlanningError(f"{name} must be increasing finite goal coordinates in m", field=name)
    frame = _frame(a, radars)
    goals = np.stack(np.meshgrid(xs, ys), axis=-1)            # (ny, nx, 2)
    for g in goals.reshape(-1, 2):
        if _side(frame, frame.to_normal(g)) <= 0.0:
            raise PlanningError(f"goal {_point(g)} is not on the far side of the line through the radars from the "
                                f"start {_point(a)}: every goal of the grid must be", field="north")
    limit_n = budget / frame.scale
    costs = np.empty((3, ys.size, xs.size))
    lambdas = np.empty_like(costs)
    solves = 0
    for which in range(3):
        slack = np.array([[_feasible(a, g, radars, budget, which) for g in row] for row in goals])
        costs[which], lambdas[which], n = _sweep_class(frame, radars, goals, slack, limit_n, which, tol)
        solves += n
    unresolved = int(np.isnan(costs).sum())
    for arr in (xs, ys, costs, lambdas):
        arr.setflags(write=False)
    return DecisionMap(start=(float(a[0]), float(a[1])), threats=radars, budget=float(budget), east=xs, north=ys,
                       costs=costs, multipliers=lambdas, solves=solves, unresolved=unresolved)
