"""Isochronous rendezvous: several vehicles, one arrival time, least exposure (Hebert Sec. 6.2).

Hebert's hierarchical scheme. At the lower level each vehicle ``i`` knows its optimal exposure as
a function of its path length, ``J_i(L)``: the length-constrained optimum of Sec. 5.3.2 (one
threat: :mod:`rosefly.guidance.planners.constrained`, exact extremals and ``dJ_i/dL = -lambda_i``) or the
direct method with an exact length (several threats or a keep-in range:
:mod:`rosefly.guidance.planners.direct`). With speeds ``V_i`` a common arrival time ``T`` means lengths
``L_i = V_i T`` (equal speeds of 1: the time *is* the common length, as in the dissertation). At
the upper level a central decision maker picks the ``T*`` that minimises the composite cost

* ``objective="sum"``: ``sum_i J_i(V_i T)``; at an interior optimum its derivative
  ``-sum_i V_i lambda_i`` vanishes, so for equal speeds the multipliers add to zero;
* ``objective="max"``: ``max_i J_i(V_i T)`` (the worst-exposed vehicle).

Each vehicle can only arrive in its feasible interval of times: from its straight-line distance
``d_i / V_i`` (Remark 5.3.1) to its longest minimising path ``L_i^max / V_i`` (the fold of the
multiplier, Proposition 5.3.1) or its fuel budget (``max_length``), whichever is shorter. When the
intervals do not share a time there is no rendezvous (Proposition 6.2.1):
:class:`RendezvousError` names the two vehicles that exclude each other and every interval.

The composite optimum is found on cost curves sampled at ``curve_points`` Chebyshev-Gauss nodes of
the common interval (interior nodes: the straight line at the lower end has ``lambda = inf``), with
their exact multipliers. "sum": every sign change of ``sum_i V_i lambda_i`` between two nodes
brackets a minimum, solved by Brent's method with exact multipliers (the upper end when the total
still falls there; the least total of the candidates wins). "max": the curves are interpolated by
cubic Hermite splines in the exact slopes ``-V_i lambda_i``, and the least point of their maximum is
refined by a bounded Brent minimisation of the exact maximum. So ``T*`` is limited by the planners'
accuracy, not by the sampling.

For comparison, :class:`RendezvousPlan` also holds the scheme found in the literature
(:class:`Baseline`): every vehicle flies its own optimum, and those that would arrive early
stretch their paths to the latest arrival with the least-exposure path of that length. ``T*``
minimises over an interval that contains the baseline's time, so the composite total is never
above the baseline's.

Ship 2 of the two-ship example (Fig. 6.1-6.4): Remark 6.2.1 transforms it to ``Ro = 1,
Rf = 1.5 cos 10 deg, theta_f = 35 deg`` (Fig. 6.2 is labelled ``Rf: 1.477``). A rotation keeps
ranges: the equivalent problem, flown backwards from the goal, is ``Ro = 1, Rf = 1.5, theta_f =
35 deg``. Its optimal length is 1.18764, not the printed 1.1646 (which is the closed-form length
of the ``Rf = 1.477`` problem, 1.16457): see ``tests/test_rendezvous.py``, which also checks the
composite optimum of both geometries against a fine grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import brentq, minimize_scalar

from ..closed_form import single_threat
from ..errors import PlanningError
from ..plan import Plan
from ..planners import plan as plan_problem
from ..planners.constrained import LengthFamily
from ..planners.direct import plan_direct, solve_direct
from ..problem import PlanningProblem, check_well_posed, optimum_exists
from .class_curves import ClassCurve

__all__ = ["OBJECTIVES", "CURVE_POINTS", "DIRECT_CURVE_POINTS", "DIRECT_CURVE_SEGMENTS", "FOLD_MARGIN", "RendezvousError", "VehicleOptimum",
           "Baseline", "RendezvousCurves", "RendezvousPlan", "VehicleCurve", "common_interval", "rendezvous"]

OBJECTIVES = ("sum", "max")
"""The composite costs :func:`rendezvous` minimises: the vehicles' total exposure or the worst one's."""

CURVE_POINTS = 50
"""Samples of a one-threat vehicle's cost curve (exact extremals, about 2 ms each)."""

DIRECT_CURVE_POINTS = 8
"""Samples of a direct-method vehicle's cost curve."""

DIRECT_CURVE_SEGMENTS = 16
"""Knots of the direct solves of a cost curve: one smooth solve of ``N = 16`` (about 0.5 s; the
refined plans of ``plan_direct`` take 3-30 s each). Its cost lies within ~1% of the refined plan's
(two radars, observed) and its multiplier within ~2%, so ``T*`` is optimal for these curves; the plans
at ``T*`` are then refined, and their costs and multipliers are what the rendezvous reports."""

_DIRECT_CURVE_SAMPLES = 512

FOLD_MARGIN = 1e-7
"""Relative margin below the fold of the multiplier kept by the longest usable length: at the fold
itself ``d lambda / dL = 0`` and the continuation of the constrained planner cannot tell a member
before it from one after it (the fold is located to ~1e-13 relative)."""

# Dense evaluation of the interpolated composite cost, points over the common interval.
_DENSE = 4001
# Relative tolerance on T* of the exact refinement.
_T_TOL = 1e-12


class RendezvousError(PlanningError):
    """No rendezvous can be planned: no common arrival time (Proposition 6.2.1), or a vehicle whose
    problem cannot take part (an exact length given, no bound on its length).

    Attributes
    ----------
    vehicles : tuple of int
        The indices of the vehicles at fault.
    intervals : tuple of (float, float)
        Every vehicle's feasible interval of arrival times, s (empty when not known yet).
    """

    def __init__(self, message: str, *, vehicles: Sequence[int], intervals: Sequence[tuple[float, float]] = (),
                 field: str | None = None) -> None:
        super().__init__(message, field=field)
        self.vehicles = tuple(vehicles)
        self.intervals = tuple(intervals)


@dataclass(frozen=True)
class VehicleOptimum:
    """A vehicle's own optimum, as if it flew alone.

    Attributes
    ----------
    length : float
        Its optimal path length, m (the closed-form optimum, or its budget when that binds).
    cost : float
        Its optimal exposure (power-weighted).
    arrival_time : float
        ``length / speed``, s.
    """

    length: float
    cost: float
    arrival_time: float


@dataclass(frozen=True)
class Baseline:
    """The literature's coordination: own optima, the early vehicles stretched to the latest arrival.

    Attributes
    ----------
    arrival_time : float
        The latest individual arrival, s.
    lengths, costs : tuple of float
        Each vehicle's length (m) and least exposure at that length.
    total_cost : float
        Sum of ``costs``.
    """

    arrival_time: float
    lengths: tuple[float, ...]
    costs: tuple[float, ...]
    total_cost: float


@dataclass(frozen=True)
class RendezvousCurves:
    """The sampled cost curves the composite optimum was bracketed on (read-only arrays).

    Attributes
    ----------
    times : numpy.ndarray, shape (n,)
        Arrival times, s, increasing, inside the common interval.
    lengths, costs, multipliers : numpy.ndarray, shape (N, n)
        Each vehicle's length ``V_i T`` (m), optimal exposure and ``lambda_i = -dJ_i/dL`` there.
    """

    times: np.ndarray
    lengths: np.ndarray
    costs: np.ndarray
    multipliers: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """The summed curve ``sum_i J_i`` at :attr:`times`."""
        return self.costs.sum(axis=0)


@dataclass(frozen=True)
class RendezvousPlan:
    """The composite optimum of an isochronous rendezvous.

    Attributes
    ----------
    arrival_time : float
        ``T*``, s (the common length in m when every speed is 1).
    objective : str
        ``"sum"`` or ``"max"``.
    speeds : tuple of float
        Each vehicle's speed, m/s.
    lengths : tuple of float
        Each vehicle's length ``V_i T*``, m.
    costs : tuple of float
        Each vehicle's optimal exposure at its length (the smooth extremal's for one threat, the
        refined direct plan's otherwise).
    total_cost : float
        Sum of :attr:`costs`.
    worst_cost : float
        Largest of :attr:`costs`.
    multipliers : tuple of float
        ``lambda_i = -dJ_i/dL`` at each length (exposure per m).
    plans : tuple of Plan
        Each vehicle's plan of exact length ``V_i T*``.
    individual : tuple of VehicleOptimum
        Each vehicle's own optimum and its arrival time.
    interval : tuple of float
        The feasible interval of ``T``, s: ``(max_i d_i / V_i, min_i L_i^max / V_i)``.
    intervals : tuple of (float, float)
        Each vehicle's feasible interval of arrival times, s.
    at_bound : int or None
        The vehicle whose longest usable length limits ``T*`` when the optimum lies on the upper end
        of the interval; None for an interior optimum.
    baseline : Baseline or None
        The literature's scheme; None when a vehicle cannot stretch to the latest arrival.
    baseline_reason : str
        Why there is no baseline ("" when there is one).
    curves : RendezvousCurves
    vehicles : tuple of VehicleCurve
        Each vehicle's cost curve as solved (its cache and, for several threats, its classes), which
        :meth:`baseline_plan` reuses.
    """

    arrival_time: float
    objective: str
    speeds: tuple[float, ...]
    lengths: tuple[float, ...]
    costs: tuple[float, ...]
    total_cost: float
    worst_cost: float
    multipliers: tuple[float, ...]
    plans: tuple[Plan, ...]
    individual: tuple[VehicleOptimum, ...]
    interval: tuple[float, float]
    intervals: tuple[tuple[float, float], ...]
    at_bound: int | None
    baseline: Baseline | None
    baseline_reason: str
    curves: RendezvousCurves
    vehicles: tuple["VehicleCurve", ...] = field(default=(), repr=False, compare=False)

    def baseline_plan(self, index: int) -> Plan:
        """Vehicle ``index``'s least-exposure plan at its baseline length (its solved curve reused)."""
        if self.baseline is None:
            raise PlanningError(f"no baseline: {self.baseline_reason}")
        return self.vehicles[index].plan(self.baseline.lengths[index])

    @property
    def savings(self) -> float:
        """Total exposure the composite optimum saves over the baseline (NaN without a baseline)."""
        return math.nan if self.baseline is None else self.baseline.total_cost - self.total_cost


# --------------------------------------------------------------------------------------------
# One vehicle: its lengths, its exact J(L) and lambda(L)


class VehicleCurve:
    """One vehicle's optimal exposure as a function of its path length, evaluated exactly.

    Parameters
    ----------
    problem : PlanningProblem
        Start, goal, threats; ``max_length`` is the vehicle's budget, ``max_range`` a keep-in. No
        ``length`` (the rendezvous chooses it).
    name : str
        The vehicle's name in messages.

    Attributes
    ----------
    method : str
        ``"constrained"`` (one threat, no keep-in: :class:`~rosefly.guidance.planners.constrained.LengthFamily`),
        ``"extremal"`` (several threats, no keep-in: :class:`~rosefly.guidance.missions.class_curves.ClassCurve`)
        or ``"direct"`` (a keep-in range).
    min_length, max_length : float
        The open interval of lengths of minimising paths, m: the straight-line distance, and the
        fold less :data:`FOLD_MARGIN` or the budget (inf when neither bounds it).
    limit : str
        What ``max_length`` is: ``"longest minimising path"``, ``"budget"`` or ``"none"``.
    """

    def __init__(self, problem: PlanningProblem, name: str) -> None:
        if not isinstance(problem, PlanningProblem):
            raise TypeError(f"{name}: a rendezvous vehicle is a PlanningProblem, got {type(problem).__name__}")
        if problem.length is not None:
            raise PlanningError(f"{name} has an exact length ({problem.length:.9g} m): the rendezvous chooses "
                                "each vehicle's length; give max_length (a budget) instead", field="length")
        self.problem, self.name = problem, name
        self.min_length = problem.distance
        single = len(problem.threats) == 1 and problem.max_range is None
        # several threats: the global planner's classes, extremals continued in length (class_curves)
        self.method = "constrained" if single else "direct" if problem.max_range is not None else "extremal"
        self._classes = ClassCurve(problem, name) if self.method == "extremal" else None
        if self.method == "extremal" and problem.max_length is None:
            raise PlanningError(f"{name} has several threats and no budget: its least exposure keeps falling "
                                "with longer paths around them, so no arrival time bounds it; give it max_length "
                                "(its budget, m)", field="max_length")
        longest = math.inf
        if single:
            _, self._r0, self._rf, self._theta_f = problem.polar()
            if self._theta_f == 0.0:
                raise PlanningError(f"{name}: start and goal lie on one ray from the {problem.threats[0].label}; the "
                                    "only minimising path is the radial segment, of one length: it cannot wait",
                                    field="goal")
            # the family's start and fold found once; every length then warm-starts from its neighbour
            self._family = LengthFamily(self._r0, self._rf, self._theta_f, problem.threats[0].exponent)
            longest = self._family.longest * (1.0 - FOLD_MARGIN)
        budget = math.inf if problem.max_length is None else problem.max_length
        if problem.max_length is not None:
            check_well_posed(problem)
        self.max_length = min(longest, budget)
        self.limit = ("none" if math.isinf(self.max_length) else
                      "budget" if budget <= longest else "longest minimising path")
        self._cache: dict[float, tuple[float, float]] = {}

    @property
    def classes(self) -> ClassCurve | None:
        """The several-threat curve (global classes, continued extremals); None for other methods."""
        return self._classes

    def exact(self, length: float) -> tuple[float, float]:
        """The optimal exposure at ``length`` (m) and its multiplier ``lambda = -dJ/dL``.

        Exact extremals for one threat; for the direct method one smooth solve of
        :data:`DIRECT_CURVE_SEGMENTS` knots.
        """
        key = float(length)
        if key not in self._cache:
            if self.method == "constrained":
                power = self.problem.threats[0].power
                cost, lam = self._family.at(key)
                self._cache[key] = (cost * power, lam * power)
            elif self.method == "extremal":
                self._cache[key] = self._classes.exact(key)
            else:
                p = self.problem
                sol = solve_direct(p.start, p.goal, p.threats, DIRECT_CURVE_SEGMENTS, length=key, max_range=p.max_range,
                                   smooth=True, samples=_DIRECT_CURVE_SAMPLES)
                self._cache[key] = (sol.cost, sol.length_multiplier)
        return self._cache[key]

    def sample(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Costs and multipliers at increasing ``lengths`` (m): by continuation for one threat."""
        if self.method == "constrained":
            power = self.problem.threats[0].power
            costs, lambdas = self._family.sample(lengths)
            costs, lambdas = costs * power, lambdas * power
            for length, c, lam in zip(lengths, costs, lambdas):
                self._cache.setdefault(float(length), (float(c), float(lam)))
            return costs, lambdas
        if self.method == "extremal":
            costs, lambdas = self._classes.sample(lengths)
            for length, c, lam in zip(lengths, costs, lambdas):
                self._cache.setdefault(float(length), (float(c), float(lam)))
            return costs, lambdas
        values = np.array([self.exact(length) for length in lengths])
        return values[:, 0], values[:, 1]

    def plan(self, length: float) -> Plan:
        """The vehicle's least-exposure plan of exact ``length``, m."""
        p = self.problem
        exact = PlanningProblem(p.start, p.goal, p.threats, length=float(length), max_range=p.max_range)
        if self.method == "direct":
            return plan_direct(exact)
        if self.method == "extremal":
            return self._classes.plan(float(length))
        return self._family.plan(exact, float(length))

    def individual(self, speed: float) -> VehicleOptimum:
        """The vehicle's own optimum at ``speed`` (m/s).

        Raises
        ------
        PlanningError
            No optimum of its own exists (a radar at 60 deg or more, no budget); ``field =
            "max_length"``.
        """
        p = self.problem
        if self.method == "constrained":
            threat = p.threats[0]
            if optimum_exists(self._theta_f, threat.exponent):
                sol = single_threat(self._r0, self._rf, self._theta_f, threat.exponent)
                if sol.length <= self.max_length:
                    return VehicleOptimum(sol.length, sol.cost * threat.power, sol.length / speed)
            if self.limit != "budget":
                raise PlanningError(f"{self.name} has no optimum of its own (theta_f = "
                                    f"{math.degrees(self._theta_f):.6g} deg about the {threat.label}: longer paths "
                                    "always cost less); give it max_length (its budget)", field="max_length")
            return VehicleOptimum(self.max_length, self.exact(self.max_length)[0], self.max_length / speed)
        if self.method == "extremal":
            length, cost = self._classes.own_optimum(self.max_length)
            return VehicleOptimum(length, cost, length / speed)
        own = plan_problem(p, method="direct")
        return VehicleOptimum(own.length, own.cost, own.length / speed)


# --------------------------------------------------------------------------------------------
# The composite optimum


def _speeds(speeds: float | Sequence[float] | None, count: int) -> tuple[float, ...]:
    if speeds is None:
        return (1.0,) * count
    values = [speeds] * count if np.isscalar(speeds) else list(speeds)
    if len(values) != count:
        raise PlanningError(f"speeds has {len(values)} entries for {count} vehicles; give one speed (m/s) per vehicle")
    out = []
    for i, v in enumerate(values):
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        if not (math.isfinite(x) and x > 0.0):
            raise PlanningError(f"speeds[{i}] must be a finite speed > 0 m/s, got {v!r}")
        out.append(x)
    return tuple(out)


def common_interval(curves: Sequence[VehicleCurve], speeds: Sequence[float]) -> tuple[
        tuple[float, float], list[tuple[float, float]]]:
    """The common interval of arrival times, s, and every vehicle's (Proposition 6.2.1).

    Raises
    ------
    RendezvousError
        The intervals do not overlap (naming the vehicle that arrives earliest at the latest and the
        one that must arrive first), or none is bounded above.
    """
    intervals = [(c.min_length / v, c.max_length / v) for c, v in zip(curves, speeds)]
    first = max(range(len(curves)), key=lambda i: intervals[i][0])
    last = min(range(len(curves)), key=lambda i: intervals[i][1])
    lo, hi = intervals[first][0], intervals[last][1]
    listing = "; ".join(f"{c.name}: ({a:.6g}, {b:.6g}) s" for c, (a, b) in zip(curves, intervals))
    if math.isinf(hi):
        raise RendezvousError(f"no vehicle's length is bounded, so no arrival time is optimal: give at least one "
                              f"vehicle max_length (its budget); intervals: {listing}",
                              vehicles=range(len(curves)), intervals=intervals, field="max_length")
    if not lo < hi:
        a, b = curves[first], curves[last]
        raise RendezvousError(
            f"no common arrival time (Proposition 6.2.1): {a.name} cannot arrive before {lo:.6g} s (its straight "
            f"line, {a.min_length:.6g} m at {speeds[first]:.6g} m/s) but {b.name} must arrive by {hi:.6g} s (its "
            f"{b.limit}, {b.max_length:.6g} m at {speeds[last]:.6g} m/s); intervals: {listing}",
            vehicles=(first, last), intervals=intervals)
    return (lo, hi), intervals


def _chebyshev_gauss(lo: float, hi: float, count: int) -> np.ndarray:
    """``count`` interior Chebyshev-Gauss nodes of (lo, hi), increasing: dense near both ends."""
    k = np.arange(count, 0, -1)
    return lo + (hi - lo) * 0.5 * (1.0 + np.cos((2 * k - 1) * math.pi / (2 * count)))


class _Composite:
    """Exact evaluation of the vehicles at a common time."""

    def __init__(self, curves: Sequence[VehicleCurve], speeds: Sequence[float]) -> None:
        self.curves, self.speeds = curves, speeds

    def at(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Costs and multipliers of every vehicle at arrival time ``time``, s."""
        values = np.array([c.exact(v * time) for c, v in zip(self.curves, self.speeds)])
        return values[:, 0], values[:, 1]

    def slope_sum(self, time: float) -> float:
        """``sum_i V_i lambda_i = -d(sum J_i)/dT``: positive while the total still falls."""
        return float(np.dot(self.speeds, self.at(time)[1]))


def _sum_optimum(comp: _Composite, curves: RendezvousCurves, lo: float, hi: float) -> tuple[float, bool]:
    """``T*`` minimising the total, and whether it is the upper end ``hi`` of the interval.

    Candidates: every sign change of ``sum V_i lambda_i`` from + to - between neighbouring nodes
    (each solved by Brent's method with exact multipliers), the upper end when the total still
    falls at the last node. The least exact total wins (the summed curve need not be convex).
    """
    f = curves.multipliers.T @ np.array(comp.speeds)
    t = curves.times
    candidates: list[tuple[float, bool]] = []
    for j in np.flatnonzero((f[:-1] > 0.0) & (f[1:] <= 0.0)):
        a, b = float(t[j]), float(t[j + 1])
        root = b if f[j + 1] == 0.0 else brentq(comp.slope_sum, a, b, xtol=_T_TOL * b, rtol=4 * np.finfo(float).eps)
        candidates.append((root, False))
    if f[-1] > 0.0:
        if comp.slope_sum(hi) >= 0.0:
            candidates.append((hi, True))
        else:
            candidates.append((brentq(comp.slope_sum, float(t[-1]), hi, xtol=_T_TOL * hi), False))
    if f[0] <= 0.0:  # the total rises from the first node: its minimum lies between the lower end and it
        a = float(t[0])
        for _ in range(60):  # towards the lower end, where one vehicle flies straight (lambda = inf)
            a = lo + 0.5 * (a - lo)
            if comp.slope_sum(a) > 0.0:
                candidates.append((brentq(comp.slope_sum, a, float(t[0]), xtol=_T_TOL * t[0]), False))
                break
    if not candidates:  # cannot happen with exact multipliers: at the lower end one of them is infinite
        raise PlanningError(f"the rendezvous found no minimum of the total exposure on ({lo:.9g}, {hi:.9g}) s: the "
                            "vehicles' multipliers never make it fall (a planner that did not converge?)")
    return min(candidates, key=lambda c: float(comp.at(c[0])[0].sum()))


def _max_optimum(comp: _Composite, curves: RendezvousCurves, lo: float, hi: float) -> tuple[float, bool]:
    """``T*`` minimising the worst exposure: the interpolated curves' minimum, refined exactly.

    Each curve is a cubic Hermite spline in the exact slopes; the maximum is evaluated densely, and
    a bounded Brent minimisation of the exact maximum between the dense neighbours of its least
    point gives ``T*``.
    """
    t = curves.times
    slopes = -curves.multipliers * np.array(comp.speeds)[:, None]
    dense = np.linspace(t[0], t[-1], _DENSE)
    worst = np.max([CubicHermiteSpline(t, c, s)(dense) for c, s in zip(curves.costs, slopes)], axis=0)
    k = int(np.argmin(worst))
    a = float(dense[max(k - 1, 0)]) if k > 0 else 0.5 * (lo + float(t[0]))
    b = float(dense[min(k + 1, dense.size - 1)]) if k < dense.size - 1 else hi
    result = minimize_scalar(lambda x: float(comp.at(x)[0].max()), bounds=(a, b), method="bounded",
                             options={"xatol": 1e-10 * b})
    best = float(result.x)
    if k == dense.size - 1 and comp.at(hi)[0].max() <= comp.at(best)[0].max():
        return hi, True
    return best, False


def _baseline(curves: Sequence[VehicleCurve], speeds: Sequence[float],
              individual: Sequence[VehicleOptimum]) -> tuple[Baseline | None, str]:
    """Own optima, the early vehicles stretched to the latest arrival (None and why if one cannot)."""
    latest = max(range(len(curves)), key=lambda i: individual[i].arrival_time)
    time = individual[latest].arrival_time
    lengths, costs = [], []
    for i, (c, v, own) in enumerate(zip(curves, speeds, individual)):
        if i == latest or math.isclose(own.arrival_time, time, rel_tol=1e-15):
            lengths.append(own.length)
            costs.append(own.cost)
            continue
        length = v * time
        if length > c.max_length:
            return None, (f"{c.name} cannot stretch to {curves[latest].name}'s arrival at {time:.6g} s: "
                          f"{length:.6g} m is beyond its {c.limit} {c.max_length:.6g} m")
        lengths.append(length)
        costs.append(c.exact(length)[0])
    return Baseline(time, tuple(lengths), tuple(costs), float(sum(costs))), ""


def rendezvous(problems: Sequence[PlanningProblem], speeds: float | Sequence[float] | None = None,
               objective: str = "sum", *, names: Sequence[str] | None = None,
               curve_points: int | None = None) -> RendezvousPlan:
    """Plan an isochronous rendezvous: one arrival time for every vehicle, least composite exposure.

    Parameters
    ----------
    problems : sequence of PlanningProblem
        One per vehicle (any goals, any threats). ``max_length`` is a vehicle's budget and
        ``max_range`` a keep-in; ``length`` is not allowed (it is what is chosen).
    speeds : float or sequence of float, optional
        Each vehicle's speed, m/s (``L_i = V_i T``); default 1 for all, so that times are lengths.
    objective : str
        ``"sum"`` (total exposure) or ``"max"`` (the worst vehicle's).
    names : sequence of str, optional
        The vehicles' names in messages (default ``"vehicle 0"``, ...).
    curve_points : int, optional
        Samples of each cost curve over the common interval (default :data:`CURVE_POINTS`, or
        :data:`DIRECT_CURVE_POINTS` when a vehicle uses the direct method); at least 3.

    Returns
    -------
    RendezvousPlan

    Raises
    ------
    RendezvousError
        The vehicles' intervals of arrival times do not overlap (Proposition 6.2.1), naming the two
        vehicles that exclude each other and every interval; or no vehicle's length is bounded.
    PlanningError
        Bad input (an unknown objective, a speed that is not positive, an exact length given, a
        vehicle with no optimum of its own and no budget); the message names the vehicle.
    """
    if objective not in OBJECTIVES:
        raise PlanningError(f"objective must be one of {', '.join(map(repr, OBJECTIVES))}, got {objective!r}")
    problems = list(problems)
    if len(problems) < 2:
        raise PlanningError(f"a rendezvous needs at least two vehicles, got {len(problems)}")
    names = [f"vehicle {i}" for i in range(len(problems))] if names is None else list(names)
    if len(names) != len(problems):
        raise PlanningError(f"names has {len(names)} entries for {len(problems)} vehicles")
    speeds = _speeds(speeds, len(problems))
    curves = [VehicleCurve(p, n) for p, n in zip(problems, names)]
    (lo, hi), intervals = common_interval(curves, speeds)
    if curve_points is None:
        curve_points = DIRECT_CURVE_POINTS if any(c.method == "direct" for c in curves) else CURVE_POINTS
    if not (isinstance(curve_points, (int, np.integer)) and curve_points >= 3):
        raise PlanningError(f"curve_points must be an integer >= 3, got {curve_points!r}")
    individual = tuple(c.individual(v) for c, v in zip(curves, speeds))
    times = _chebyshev_gauss(lo, hi, int(curve_points))
    lengths = np.array([v * times for v in speeds])
    sampled = [c.sample(row) for c, row in zip(curves, lengths)]
    sampled_curves = RendezvousCurves(times=times, lengths=lengths, costs=np.array([s[0] for s in sampled]),
                                      multipliers=np.array([s[1] for s in sampled]))
    for a in (times, lengths, sampled_curves.costs, sampled_curves.multipliers):
        a.setflags(write=False)
    comp = _Composite(curves, speeds)
    if objective == "sum":
        best, upper = _sum_optimum(comp, sampled_curves, lo, hi)
    else:
        best, upper = _max_optimum(comp, sampled_curves, lo, hi)
    costs, lambdas = comp.at(best)
    plans = tuple(c.plan(v * best) for c, v in zip(curves, speeds))
    for i, (c, p) in enumerate(zip(curves, plans)):
        if c.method == "direct":  # the refined plan's cost and multiplier, not the curve's
            costs[i], lambdas[i] = p.cost, float(p.details.get("lambda", lambdas[i]))
    at_bound = None
    if upper:
        at_bound = min(range(len(curves)), key=lambda i: intervals[i][1])
    baseline, reason = _baseline(curves, speeds, individual)
    return RendezvousPlan(
        arrival_time=best, objective=objective, speeds=speeds, lengths=tuple(v * best for v in speeds),
        costs=tuple(float(c) for c in costs), total_cost=float(costs.sum()), worst_cost=float(costs.max()),
        multipliers=tuple(float(x) for x in lambdas), plans=plans, individual=individual, interval=(lo, hi),
        intervals=tuple(intervals), at_bound=at_bound, baseline=baseline, baseline_reason=reason,
        curves=sampled_curves, vehicles=tuple(curves))
