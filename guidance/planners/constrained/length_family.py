"""The optimal exposure as a function of path length about one threat: ``J*(L)`` and ``lambda(L)``.

:func:`cost_length_curve` continues the extremals of :mod:`.extremal` over a range of exact
lengths (Fig. 5.10, Fig. 6.2); :class:`LengthFamily` keeps the members it solved so that many
lengths (the isochronous rendezvous) warm-start from the nearest one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ...closed_form import single_threat
from ...errors import LengthBoundError, PlanningError
from ...numerics.collocation import Point, refine
from ...plan import Plan, polyline_plan
from ...problem import PlanningProblem, as_problem
from ...threats import Threat
from .extremal import (_SETTINGS, _STRAIGHT_REL, _beta, _check_problem, _continue, _distance, _fold, _fold_member,
                       _solution, _span, _start, _u)
from .plan import METHOD, _details, _one_threat, _polyline

__all__ = ["CostLengthCurve", "cost_length_curve", "LengthFamily"]


@dataclass(frozen=True)
class CostLengthCurve:
    """Optimal exposure as a function of path length, ``J*(L)`` (Fig. 5.10, Fig. 6.2).

    Attributes
    ----------
    lengths : numpy.ndarray
        Path lengths, m, increasing.
    costs : numpy.ndarray
        Optimal exposure at each length (power-weighted; m**-3 for a radar of power 1).
    lambdas : numpy.ndarray
        Multiplier at each length, ``-dJ*/dL`` (power-weighted, m**-exponent).
    min_length : float
        Straight-line distance, m: no path is shorter.
    max_length : float
        Longest minimising path, m (``inf`` beyond 60 deg for a radar).
    unconstrained_length : float
        Length of the closed-form optimum (``lambda = 0``), m; ``inf`` when it does not exist.
    """

    lengths: np.ndarray
    costs: np.ndarray
    lambdas: np.ndarray
    min_length: float
    max_length: float
    unconstrained_length: float


def cost_length_curve(start: ArrayLike, goal: ArrayLike, threat: Threat,
                      lengths: Sequence[float] | np.ndarray) -> CostLengthCurve:
    """Optimal cost and multiplier over a range of exact lengths, by continuation.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m.
    threat : Threat
    lengths : array_like
        Exact lengths, m, each strictly between the bounds of :func:`length_bounds` (they are
        sorted; neighbours warm-start each other).

    Returns
    -------
    CostLengthCurve
        Costs and multipliers of the smooth extremals (the quadrature values, not polylines).

    Raises
    ------
    LengthBoundError
        A length outside (distance, longest minimising path); the message names it and the bound.
    """
    wanted = np.sort(np.asarray(lengths, dtype=float).ravel())
    if wanted.size == 0 or not np.all(np.isfinite(wanted)):
        raise PlanningError("cost_length_curve needs at least one finite length in m")
    problem = as_problem(start, goal, threat)
    threat, _, r0, rf, theta_f = _one_threat(problem, "cost_length_curve")
    d = problem.distance
    if wanted[0] <= d * (1.0 + _STRAIGHT_REL):
        raise LengthBoundError(f"length {wanted[0]:.9g} m is not above the straight-line distance "
                               f"{d:.9g} m (Remark 5.3.1)", length=float(wanted[0]), bound=d,
                               which="distance")
    if theta_f == 0.0:
        raise LengthBoundError(f"start and goal lie on one ray from the {threat.label}: the only "
                               f"minimising path is the radial segment of length {d:.9g} m",
                               length=float(wanted[-1]), bound=d, which="longest")
    prob = _check_problem(r0, rf, theta_f, threat.exponent)
    unconstrained = prob.k * prob.theta_f < math.pi
    start_point = _start(prob)
    l_star = single_threat(r0, rf, theta_f, threat.exponent).length if unconstrained else math.inf
    longest = math.inf
    if unconstrained:
        fold = _fold_member(prob, *_fold(prob, start_point))
        longest = fold.param * r0
        if wanted[-1] >= longest:
            raise LengthBoundError(
                f"length {wanted[-1]:.9g} m is not below the longest minimising path {longest:.9g} m "
                f"(Proposition 5.3.1: lambda_c = {math.tan(_beta(fold)) / r0**prob.n:.6g} m**-{prob.n} "
                "for unit power)", length=float(wanted[-1]), bound=longest, which="longest")
    costs, lambdas = np.empty(wanted.size), np.empty(wanted.size)
    scaled = wanted / r0
    # Continue outwards from the start member: up through the longer lengths, down through the shorter.
    above = np.flatnonzero(scaled >= start_point.param)
    below = np.flatnonzero(scaled < start_point.param)[::-1]
    for order in (above, below):
        point = start_point
        for i in order:
            point = _continue(prob, point, "length", float(scaled[i]))
            sol = _solution(prob, refine(prob, point, settings=_SETTINGS), r0)
            costs[i], lambdas[i] = sol.cost * threat.power, sol.multiplier * threat.power
    for a in (wanted, costs, lambdas):
        a.setflags(write=False)
    return CostLengthCurve(lengths=wanted, costs=costs, lambdas=lambdas, min_length=d,
                           max_length=longest, unconstrained_length=l_star)


class LengthFamily:
    """One threat's family of length-constrained extremals, for many lengths: ``J*(L)`` and ``lambda(L)``.

    The start member and the fold of the multiplier (Proposition 5.3.1) are found once; every
    length is then continued from the nearest member already solved (a warm start along ``L``) and
    refined as :func:`cost_length_curve` refines it, and only the cost (Clenshaw-Curtis quadrature)
    and the multiplier are computed, not the path. :func:`cost_length_curve` and
    :func:`constrained_extremal` restart from the closed form and search the fold at every call;
    the isochronous rendezvous (:mod:`rosefly.guidance.missions.rendezvous`) asks for the same family at
    some hundred lengths.

    Parameters
    ----------
    r0, rf : float
        Start and goal range, m.
    theta_f : float
        Polar angle of the goal, rad, in (0, pi].
    exponent : int
        4 (radar) or 2 (passive sensor).

    Attributes
    ----------
    distance : float
        The straight-line distance, m.
    longest : float
        The longest minimising path (the fold), m; ``inf`` when no unconstrained optimum exists.
    """

    def __init__(self, r0: float, rf: float, theta_f: float, exponent: int = 4) -> None:
        self._prob = _check_problem(r0, rf, theta_f, exponent)
        self._r0 = float(r0)
        self.distance = _distance(r0, rf, theta_f)
        start = _start(self._prob)
        self._points: dict[float, Point] = {start.param: start}
        self.longest = math.inf
        if self._prob.k * self._prob.theta_f < math.pi:
            before, after = _fold(self._prob, start)
            fold = _fold_member(self._prob, before, after)
            self.longest = fold.param * self._r0
            self._points[before.param] = before

    def _check(self, length: float) -> None:
        if not self.distance * (1.0 + _STRAIGHT_REL) < length < self.longest:
            raise LengthBoundError(f"length {length:.9g} m is not strictly between the straight-line distance "
                                   f"{self.distance:.9g} m and the longest minimising path {self.longest:.9g} m",
                                   length=float(length), bound=self.distance if length <= self.distance
                                   else self.longest, which="distance" if length <= self.distance else "longest")

    def _values(self, point: Point) -> tuple[float, float]:
        """Cost and multiplier (unit power) of a refined member: the quadrature of ``_solution``."""
        n, u = self._prob.n, _u(point)
        u[-1] = self._prob.uf
        cost = float(_span(point) * (point.grid.weights @ np.exp((1 - n) * u))) * self._r0 ** (1 - n)
        return cost, math.tan(_beta(point)) / self._r0 ** n

    def at(self, length: float) -> tuple[float, float]:
        """Cost and multiplier (unit power) at ``length``, m, continued from the nearest member."""
        self._check(length)
        scaled = float(length) / self._r0
        near = self._points[min(self._points, key=lambda p: abs(p - scaled))]
        point = refine(self._prob, _continue(self._prob, near, "length", scaled), settings=_SETTINGS)
        self._points[scaled] = point
        return self._values(point)

    def sample(self, lengths: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Costs and multipliers (unit power) at increasing ``lengths``, m: each from its neighbour."""
        wanted = np.asarray(lengths, dtype=float)
        for x in (wanted[0], wanted[-1]):
            self._check(float(x))
        costs, lambdas = np.empty(wanted.size), np.empty(wanted.size)
        first = min(self._points, key=lambda p: abs(p - wanted[0] / self._r0))
        point = self._points[first]
        for i, length in enumerate(wanted):  # outwards from the member nearest the first length
            point = _continue(self._prob, point, "length", float(length) / self._r0)
            refined = refine(self._prob, point, settings=_SETTINGS)
            self._points[float(length) / self._r0] = refined
            costs[i], lambdas[i] = self._values(refined)
        return costs, lambdas

    def plan(self, problem: PlanningProblem, length: float) -> Plan:
        """The constrained plan of ``problem`` (this family's geometry) at exact ``length``, m.

        The same plan as :func:`solve` of the problem with that exact length, from the member
        continued here rather than from a new start and fold search.
        """
        threat, frame, r0, _, _ = _one_threat(problem, f"method {METHOD!r}")
        if not math.isclose(r0, self._r0, rel_tol=1e-12):
            raise PlanningError(f"the problem's start range {r0:.9g} m is not this family's {self._r0:.9g} m")
        self.at(length)
        point = self._points[float(length) / self._r0]
        sol = _solution(self._prob, point, r0)
        path, course = _polyline(frame, sol)
        path[0], path[-1] = problem.start, problem.goal
        return polyline_plan(path, (threat,), METHOD, course=course, details=_details(sol, threat, True),
                             solution=sol)
