"""The least exposure among several threats as a function of path length, ``J*(L)``, per homotopy class.

With several threats the least-exposure path of a given length may lie in any homotopy class
(which side of each threat it passes, Sec. 6.3), and a local planner started in one class stays
there. This module builds ``J*(L)`` of a several-threat vehicle for the isochronous rendezvous
(Sec. 6.2) in two steps:

1. Classes. The global planner (:func:`rosefly.guidance.planners.plan` with ``method="global"``,
   an eikonal solve over every class) is run at a few exact lengths; every refined candidate
   (``plan.candidates``, one per class found) becomes a *branch*, seeded with its path.
2. Continuation. Along each branch the Euler-Lagrange extremal of exact length
   (:mod:`rosefly.guidance.planners.extremal`, the light rays of ``G + lambda``, Eq. 6.21-6.22) is continued
   in ``L`` with warm starts: each member is solved from the converged mesh and multiplier of the
   nearest member already solved (a step of a few per cent of the length converges in a few
   Newton iterations), halving the step when it fails. A member whose path changed class, or that
   cannot be reached, leaves the branch undefined at that length.

``J*(L)`` is the least cost of the branches at ``L``, and ``lambda = -dJ*/dL`` that branch's
multiplier (Eq. 5.11: the extremal's own ``lambda``). Where two branches cross ``J*`` has a kink
(``lambda`` jumps up: the minimum of two curves is concave there), never a minimum of a sum.

Costs are the exact exposure of the extremal's polyline of
:data:`~rosefly.guidance.planners.extremal.DEFAULT_SAMPLES` segments (within ~1.5e-7 of the smooth curve's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import checks
from ..errors import PlanningError
from ..exposure import path_exposure
from ..plan import HomotopyClass, Plan, polyline_plan
from ..planners import extremal as _extremal
from ..planners import plan as plan_problem
from ..planners.global_planner import homotopy_class
from ..problem import PlanningProblem

__all__ = ["TOLERANCE", "Branch", "ClassCurve"]

TOLERANCE = _extremal.DEFAULT_TOLERANCE
"""``solve_bvp``'s relative residual for every member (the cost then agrees with a fine direct solve
to ~1e-8)."""

# Largest relative step in length between the member a solve starts from and its target; longer
# steps go through intermediate members (continuation).
_STEP = 0.1
# Halvings of a failing step before the branch is declared undefined at a length.
_HALVINGS = 6
# A length this close (relative) to a solved member's is that member.
_SAME = 1e-13


@dataclass(frozen=True)
class _Member:
    """A converged extremal of one branch: its normalised mesh (``extremal.ExtremalMesh``) and solution."""

    mesh: object
    solution: object
    cost: float
    multiplier: float


class Branch:
    """The extremals of one homotopy class, continued in length.

    Parameters
    ----------
    curve : ClassCurve
        The vehicle's problem and normalisation.
    homotopy : HomotopyClass
        The class (from the global planner's candidate).
    seed : Plan
        The candidate: its path guides the first solve at its length.
    """

    def __init__(self, curve: "ClassCurve", homotopy: HomotopyClass, seed: Plan) -> None:
        self.curve, self.homotopy = curve, homotopy
        self.members: dict[float, _Member] = {}
        self._failed: set[float] = set()
        init = _extremal.mesh_from_path((np.asarray(seed.path) - curve.start) / curve.scale, curve.field)
        self.seed_length = init.length
        first = self._converge(init, init.length)
        if first is not None:
            self.members[init.length] = first

    @property
    def alive(self) -> bool:
        """Whether any member converged in this class."""
        return bool(self.members)

    def _converge(self, guess, length: float) -> _Member | None:
        """Solve the extremal of normalised ``length`` from ``guess``; None if it fails or leaves the class."""
        c = self.curve
        solved = self._solve_in_class(length, _extremal.ExtremalMesh(guess.t, guess.y, length, guess.b))
        if solved is None:
            return None
        mesh, sol, path = solved
        lam = c.rate * math.tan(mesh.b) if mesh.b < math.pi / 2 else math.inf
        return _Member(mesh=mesh, solution=sol, cost=path_exposure(path, c.threats), multiplier=lam)

    def free(self, near: _Member) -> tuple[float, float] | None:
        """The free extremal of this class (``lambda = 0``) from member ``near``: normalised length and cost."""
        solved = self._solve_in_class(None, near.mesh)
        if solved is None:
            return None
        mesh, _, path = solved
        return mesh.length, path_exposure(path, self.curve.threats)

    def _solve_in_class(self, length: float | None, guess: "_extremal.ExtremalMesh") -> tuple | None:
        """The extremal of normalised ``length`` (None: the free one) from ``guess``: its mesh, solution and
        path in metres (exact end points); None when the solve fails or the path leaves this branch's class."""
        c = self.curve
        out = _extremal.solve_mesh(_extremal.ExtremalSystem(c.field, c.goal_n, length), guess, TOLERANCE)
        if out is None:
            return None
        mesh, sol = out
        path = c.start + c.scale * sol.sol(np.linspace(0.0, 1.0, _extremal.DEFAULT_SAMPLES + 1))[:2].T
        path[0], path[-1] = c.start, c.goal
        return (mesh, sol, path) if homotopy_class(path, c.threats) == self.homotopy else None

    def at(self, length: float) -> _Member | None:
        """The member of normalised ``length`` (continued from the nearest solved one); None if undefined."""
        for known, m in self.members.items():
            if abs(known - length) <= _SAME * length:
                return m
        if length in self._failed or not self.members:
            return None
        near = min(self.members, key=lambda k: abs(k - length))
        current, reached = self.members[near], near
        step = math.copysign(min(abs(length - near), _STEP * length), length - near)
        halvings = 0
        while abs(length - reached) > _SAME * length:
            value = length if abs(step) >= abs(length - reached) else reached + step
            out = self._converge(current.mesh, value)
            if out is None:
                step *= 0.5
                halvings += 1
                if halvings > _HALVINGS:
                    self._failed.add(length)
                    return None
                continue
            current, reached = out, value
            self.members[value] = out
            step = math.copysign(min(2.0 * abs(step), _STEP * length), step)
        return current


class ClassCurve:
    """``J*(L)`` of a vehicle among several threats: global classes, extremals continued in length.

    Parameters
    ----------
    problem : PlanningProblem
        Start, goal, threats (any number), ``max_length`` the budget; no ``length`` or
        ``max_range`` (the extremal does not handle a keep-in).
    name : str
        The vehicle's name in messages.
    """

    def __init__(self, problem: PlanningProblem, name: str) -> None:
        checks.instance(problem, PlanningProblem, "problem")  # (an AttributeError before; fuzzing, issue 30)
        if problem.max_range is not None:
            raise PlanningError(f"{name}: the extremal cost curve does not handle max_range (a keep-in range)",
                                field="max_range")
        self.problem, self.name = problem, name
        self.threats = problem.threats
        self.start, self.goal = np.asarray(problem.start, float), np.asarray(problem.goal, float)
        self.scale, self.rate, self.field = _extremal.normalise(self.start, self.goal, problem.threats)
        self.goal_n = (self.goal - self.start) / self.scale
        self.branches: list[Branch] = []
        self.searched: list[float] = []
        self.global_solves = 0

    def _length(self, value: float, field: str) -> float:
        """A path length (m) this curve is asked at: within :data:`~rosefly.guidance.checks.MAX_LENGTH` and not
        below the start-goal distance, else a PlanningError naming ``field`` (a length of -1 m ran the global
        planner for seconds before failing; fuzzing, issue 30)."""
        length = checks.distance(value, field)
        d = self.problem.distance
        if length < d * (1.0 - 1e-12):
            raise PlanningError(f"{self.name}: {field} = {length:.9g} m is below the straight-line distance {d:.9g} m "
                                "from start to goal: no path is that short", field="max_length")
        return length

    def search(self, budget: float) -> Plan:
        """Run the global planner with ``max_length = budget`` (m); a branch for every new class found.

        Each class's candidate is its own optimum within the budget (the free extremal when it is
        shorter), which seeds the branch. Returns the global plan (an independent value of the
        vehicle's own optimum).
        """
        budget = self._length(budget, "budget")
        problem = PlanningProblem(self.problem.start, self.problem.goal, self.threats, max_length=float(budget))
        found = plan_problem(problem, method="global")
        self.global_solves += 1
        self.searched.append(float(budget))
        known = {b.homotopy for b in self.branches}
        for candidate in found.candidates or (found,):
            cls = candidate.homotopy or homotopy_class(candidate.path, self.threats)
            if cls not in known:
                branch = Branch(self, cls, candidate)
                if branch.alive:
                    self.branches.append(branch)
                    known.add(cls)
        return found

    def prepare(self, longest: float) -> None:
        """Search for classes within the budget ``longest`` (m), once."""
        longest = self._length(longest, "longest")
        if self.searched:
            return
        self.search(longest)
        if not self.branches:
            raise PlanningError(f"{self.name}: no extremal of any class the global planner found within "
                                f"{longest:.6g} m converged")

    def _best(self, length: float) -> tuple[Branch, _Member]:
        length = self._length(length, "length")
        if not self.searched:  # the classes at the budget (or at this length when there is none)
            self.prepare(max(float(length), self.problem.max_length or 0.0))
        n = float(length) / self.scale
        best = None
        for b in self.branches:
            m = b.at(n)
            if m is not None and (best is None or m.cost < best[1].cost):
                best = (b, m)
        if best is None:
            raise PlanningError(f"{self.name}: no extremal of length {length:.9g} m was found in any of the "
                                f"{len(self.branches)} classes the global planner found", field="max_length")
        return best

    def exact(self, length: float) -> tuple[float, float]:
        """``J*(length)`` and ``lambda = -dJ*/dL`` (exposure per m) of the cheapest class at ``length`` (m)."""
        _, m = self._best(length)
        return m.cost, m.multiplier

    def sample(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Costs and multipliers at increasing ``lengths`` (m): every branch continued along them.

        Each branch is continued outwards from its member nearest the lengths, so that every solve
        starts from its neighbour.
        """
        try:
            lengths = np.asarray(lengths, dtype=float)
        except (TypeError, ValueError):
            raise PlanningError(f"{self.name}: lengths must be a 1-D array of lengths in m, got {lengths!r}") from None
        if lengths.ndim != 1 or lengths.size == 0 or not np.all(np.isfinite(lengths)) or np.any(np.diff(lengths) <= 0.0):
            raise PlanningError(f"{self.name}: lengths must be a non-empty, increasing 1-D array of finite lengths in m, got "
                                f"shape {lengths.shape}")  # (an IndexError for [] before; fuzzing, issue 30)
        for x in (lengths[0], lengths[-1]):
            self._length(float(x), "lengths")
        self.prepare(float(lengths[-1]))
        n = lengths / self.scale
        for b in self.branches:
            near = int(np.argmin([min(abs(k - x) for k in b.members) for x in n]))
            for k in list(range(near, n.size)) + list(range(near - 1, -1, -1)):
                b.at(float(n[k]))
        values = np.array([self.exact(x) for x in lengths])
        return values[:, 0], values[:, 1]

    def plan(self, length: float) -> Plan:
        """The cheapest class's extremal of exact ``length`` (m) as a plan (``method = "extremal"``)."""
        branch, m = self._best(length)
        sol = _extremal.finish_solution((m.mesh, m.solution), self.scale, self.rate, self.start, self.goal,
                                         constrained=True, samples=_extremal.DEFAULT_SAMPLES)
        details = {"nodes": sol.nodes, "residual": sol.residual, "constrained": True,
                   "classes": len(self.branches), "global_solves": self.global_solves}
        if math.isfinite(sol.multiplier):
            details["lambda"] = sol.multiplier
        p = polyline_plan(sol.path, self.threats, _extremal.METHOD, course=sol.course, length=sol.length,
                          details=details, solution=sol)
        return replace(p, homotopy=branch.homotopy)

    def own_optimum(self, budget: float) -> tuple[float, float]:
        """The vehicle's own least exposure within ``budget`` (m): its length and cost.

        Per branch: its seed is the global planner's optimum of the class within the budget; when
        shorter than the budget, the free extremal (``lambda = 0``, the length solved for) from it,
        else the extremal of the budget's length. The least of the branches'.
        """
        budget = self._length(budget, "budget")
        self.prepare(budget)
        n = float(budget) / self.scale
        best: tuple[float, float] | None = None
        for b in self.branches:
            candidate = None
            if b.seed_length < n * (1.0 - 1e-6):
                free = b.free(b.members[b.seed_length])
                if free is not None and free[0] <= n:
                    candidate = (free[0] * self.scale, free[1])
            if candidate is None:
                m = b.at(n)
                candidate = None if m is None else (float(budget), m.cost)
            if candidate is not None and (best is None or candidate[1] < best[1]):
                best = candidate
        if best is None:
            raise PlanningError(f"{self.name}: no extremal within its budget {budget:.9g} m was found in any "
                                "class the global planner found", field="max_length")
        return best
