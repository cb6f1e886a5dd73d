"""The direct method: minimum-exposure paths as optimised polylines (Hebert chapter V).

The path from start to goal is cut into ``N`` pieces at knots that move along fixed lines, so a
path is a vector ``x`` of ``N - 1`` numbers:

* one threat (``theta_f >= 10 deg``): knots equally spaced in polar angle about the threat, the
  unknowns their ranges (Sec. 5.2, Fig. 2.1);
* one threat almost in line with start and goal: knots at equal fractions of the start-goal
  line, the unknowns their lateral offsets from it ("lateral"). Such a path crosses every
  perpendicular of the start-goal line once; it cannot double back.
* several threats: the lateral family (from several initial guesses, both sides of the threats
  near the line) *and* the polar family about each threat that sees start and goal at least
  10 deg apart, the exposure of every threat summed in each. The family of least cost at the
  coarsest ``N`` is refined. The polar family about a dominant threat follows optima the
  lateral one cannot: for ``r0 = rf`` the single-threat optimum leaves at ``2 theta_f`` to the
  start-goal line, so beyond 45 deg it bends back past the perpendicular.

Every exposure is exact: each straight segment is integrated in closed form
(:func:`~rosefly.guidance.exposure.segment_exposure_gradient`), and SciPy's SLSQP minimises it with the
analytic gradient. Two path families share this machinery:

* ``smooth=False``, Hebert's piecewise-linear path: the ``N`` straight segments between the
  knots (Eq. 5.1). Its discrete minima converge to the optimum from above with order 2 in
  ``N`` (Table 5.1).
* ``smooth=True`` (plans): the not-a-knot cubic spline through the knots (in ``r(theta)`` or in
  the lateral offset), sampled at ``samples + 1`` points; the polyline through the samples is
  the path, and the cost and the constraints are evaluated exactly on it. A path follower flies
  it without corners, and its cost converges much faster in ``N``.

``N`` is doubled, each solve warm-started from the last by cubic interpolation, until the cost
changes by less than a relative tolerance (Eq. 5.2). A smooth free optimum settles at ``N`` near
16 (cost within 1e-7 of the closed form); an active range limit leaves a jump in curvature where
the path meets the circle, and those plans need ``N`` of 64-128.

Constraints: ``max_length`` (fuel), ``length`` (exact length, i.e. arrival time) and
``max_range`` (Sec. 5.2.2): every sample stays within ``max_range`` of *every* threat. The
intersection of the disks is convex, so the straight segments between the samples stay inside
too, and the constraint is smooth; with one threat it is Hebert's ``max R(theta) <= R``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from itertools import product
from types import SimpleNamespace

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize

from ..errors import PlanningError, PlanningWarning
from ..exposure import segment_exposure, segment_exposure_gradient
from ..frame import ThreatFrame, course_of_direction
from ..numerics.blas_threads import single_blas_thread
from ..numerics.ranking import cheapest
from ..plan import CONSTRAINT_TOLERANCE, Plan, polyline_plan
from ..problem import PlannerEntry, PlanningProblem, as_problem, check_well_posed, require
from ..threats import Threat

__all__ = ["DirectSolution", "solve_direct", "plan_direct", "plan_along", "GUIDE_POINTS", "DEFAULT_TOLERANCE", "DEFAULT_SAMPLES", "METHOD",
           "ENTRY", "accepts", "solve"]

METHOD = "direct"

DEFAULT_TOLERANCE = 1e-6
"""Relative change of the cost between two refinements that ends them (Eq. 5.2)."""

DEFAULT_SAMPLES = 2048
"""Number of straight segments of a smooth path (its chord error is ~1e-7 relative)."""

# Below this polar angle the wedge of the polar family is too narrow to bend a path in, and the
# lateral family is used instead, rad.
_MIN_POLAR_ANGLE = math.radians(10.0)
# Knots move at most this many start-goal distances from the start-goal line (or from a threat):
# a solution that rides this bound has run away towards infinite range (no optimum exists).
_SEARCH_RADIUS = 100.0
# SLSQP settings: the objective is normalised to about 1.
_FTOL = 1e-12
_MAX_ITERATIONS = 300
_MAX_CONSTRAINT_ROUNDS = 6
# Samples of the spline on which plan_direct compares its families at the first N.
_SCREEN_SAMPLES = 512
# SLSQP can stop short on a degenerate step (a failed line search) at a point that differs with the
# BLAS kernel, just outside the constraints: radar_field_direct at N = 64 on the Katmai kernel
# stopped with status 8 after 213 iterations, 1.08e-8 above its fuel limit, and the planner took
# that for "no feasible path" (converged on one kernel, not on another). A restart from that point
# measured no better (status 8 again); a Gauss-Newton step onto the constraints recovers it
# (:func:`_restore_feasibility`).
# At most 2**_MAX_SIDE_THREATS initial guesses pass the threats nearest the line on either side.
_MAX_SIDE_THREATS = 4
# Initial guesses pass those threats at this lateral distance, in start-goal distances.
_CLEARANCE = 0.3
# With several threats, polar families are tried about at most this many threats: those that
# expose the straight start-goal line most (a polar family helps where one threat dominates, and the
# dominant one is among the most exposing). With the side guesses capped too, the first, coarsest
# round makes at most 1 + 2**_MAX_SIDE_THREATS + MAX_POLAR_FAMILIES solves whatever the number of
# threats, each costing time linear in it. Up to 8 qualifying threats nothing changes; a cap of 3
# was tried and lost 17% of cost on an 8-threat field (the winning polar threat was not among the
# 3 most exposing ones), so beyond 8 a better polar family may be missed.
MAX_POLAR_FAMILIES = 8


@dataclass(frozen=True)
class DirectSolution:
    """One direct solve with a fixed number of knots.

    Attributes
    ----------
    path : numpy.ndarray, shape (M + 1, 2)
        East/north vertices of the optimised path, m: the knots for a polyline, the spline
        samples for a smooth path.
    knots : numpy.ndarray, shape (N + 1, 2)
        East/north knots (start, the ``N - 1`` optimised waypoints, goal), m.
    course : numpy.ndarray or None, shape (M + 1,)
        True course of the smooth path at its vertices, rad clockwise from north (from the
        spline's derivative); None for a polyline.
    cost : float
        Exact exposure of ``path`` (sum over the threats).
    length : float
        Length of ``path``, m.
    segments : int
        ``N``, the number of pieces between knots.
    smooth : bool
        Whether ``path`` samples the spline through the knots.
    family : str
        ``"polar"`` or ``"lateral"``: what the unknowns are.
    polar_threat : int or None
        Polar family: the index (in the threats given) of the threat the knots turn about;
        None for the lateral family.
    iterations : int
        SLSQP iterations (summed over the initial guesses tried).
    success : bool
        Whether SLSQP reported convergence.
    message : str
        SLSQP's message.
    length_multiplier : float
        ``lambda = -d(cost)/d(length)`` of an active length constraint (the multiplier of the
        augmented integrand ``P / r**n + lambda``, Eq. 5.11), in exposure per m; NaN when no
        length constraint is active.
    at_search_bound : bool
        True when some knot rides the search bound (the path ran away towards infinity).
    """

    path: np.ndarray
    knots: np.ndarray
    course: np.ndarray | None
    cost: float
    length: float
    segments: int
    smooth: bool
    family: str
    polar_threat: int | None
    iterations: int
    success: bool
    message: str
    length_multiplier: float
    at_search_bound: bool


@dataclass(frozen=True)
class _Problem:
    """A planning problem in normalised units: start at the origin, unit start-goal distance."""

    origin: np.ndarray          # physical start, m
    scale: float                # physical start-goal distance, m
    goal: np.ndarray            # normalised goal
    threats: tuple[Threat, ...]  # normalised threats (powers rescaled so exposures are equal)
    max_length: float | None    # normalised
    length: float | None        # normalised
    max_range: float | None     # normalised
    family: str
    polar_threat: int | None    # polar family: index of the threat the frame is about
    frame: ThreatFrame | None   # polar family: the threat frame (normalised)
    theta_f: float
    r0: float
    rf: float
    length_weight: float = 0.0  # normalised: exposure per unit normalised length (w * scale)

    @property
    def unbounded(self) -> bool:
        """No length term and no range bound: the optimum may run away towards infinity."""
        return (self.max_length is None and self.length is None and self.max_range is None
                and self.length_weight == 0.0)

    def to_physical(self, points: np.ndarray) -> np.ndarray:
        return self.origin + self.scale * points


@dataclass(frozen=True)
class _Family:
    """Knot values ``x`` -> path vertices ``base + g(S @ x_all)[:, None] * direction``.

    ``S`` is the linear map from the ``N + 1`` knot values to the vertex values (the identity
    for a polyline, the cubic spline for a smooth path) and ``g(y) = y**(1/k)``: the polar
    family's knot values are ``r**k`` with ``k = n - 1``, in which the unconstrained optimum is a
    sinusoid, ``r**k = r0**k sin(k theta + phi) / sin(phi)`` (Eq. 3.4 / 4.4), so the spline
    follows steep departures from the threat well; the lateral family has ``k = 1``.
    """

    tau_knots: np.ndarray   # (N + 1,) knot parameters in [0, 1]
    ends: np.ndarray        # (2,) fixed first and last knot values
    base: np.ndarray        # (M + 1, 2)
    direction: np.ndarray   # (M + 1, 2) unit vectors
    spline: np.ndarray      # (M + 1, N + 1) linear map from knot values to vertex values
    spline_rate: np.ndarray | None  # (M + 1, N + 1) the same for d/dtau (smooth paths)
    base_rate: np.ndarray   # (M + 1, 2) d base / d tau
    direction_rate: np.ndarray  # (M + 1, 2) d direction / d tau
    knot_base: np.ndarray       # (N + 1, 2) base and direction at the knots
    knot_direction: np.ndarray
    k: int
    lower: float
    upper: float

    @property
    def segments(self) -> int:
        return self.tau_knots.size - 1

    def knot_values(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([[self.ends[0]], x, [self.ends[1]]])

    def values(self, x: np.ndarray) -> np.ndarray:
        return self.spline @ self.knot_values(x)

    def offsets(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``g(y)`` and ``g'(y)``."""
        if self.k == 1:
            return y, np.ones_like(y)
        g = np.maximum(y, 0.0) ** (1.0 / self.k)
        with np.errstate(divide="ignore"):
            return g, np.where(y > 0.0, g / (self.k * y), 0.0)

    def vertices(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vertices, shape (M + 1, 2), and ``d vertex / d y`` along the direction, shape (M + 1,)."""
        g, slope = self.offsets(self.values(x))
        return self.base + g[:, None] * self.direction, slope

    def pull_back(self, vertex_gradient: np.ndarray, slope: np.ndarray) -> np.ndarray:
        """Gradient with respect to the unknowns from a gradient with respect to the vertices."""
        return self.spline[:, 1:-1].T @ (np.sum(vertex_gradient * self.direction, axis=1) * slope)

    def knot_points(self, x: np.ndarray) -> np.ndarray:
        """The knots as points, shape (N + 1, 2)."""
        g, _ = self.offsets(self.knot_values(x))
        return self.knot_base + g[:, None] * self.knot_direction

    def course(self, x: np.ndarray) -> np.ndarray | None:
        """True course of a smooth path at its vertices, rad, from the spline's derivative."""
        if self.spline_rate is None:
            return None
        knots = self.knot_values(x)
        g, slope = self.offsets(self.spline @ knots)
        rate = slope * (self.spline_rate @ knots)
        velocity = self.base_rate + rate[:, None] * self.direction + g[:, None] * self.direction_rate
        return course_of_direction(velocity[:, 0], velocity[:, 1])


def _make_family(problem: _Problem, segments: int, smooth: bool, samples: int) -> _Family:
    tau_knots = np.linspace(0.0, 1.0, segments + 1)
    if smooth:
        tau = np.linspace(0.0, 1.0, max(samples, 4 * segments) + 1)
        spline_fn = CubicSpline(tau_knots, np.eye(segments + 1), axis=0, bc_type="not-a-knot")
        spline, spline_rate = spline_fn(tau), spline_fn(tau, 1)
    else:
        tau, spline, spline_rate = tau_knots, np.eye(segments + 1), None
    if problem.family == "polar":
        frame = problem.frame
        k = problem.threats[problem.polar_threat].exponent - 1

        def geometry(t: np.ndarray) -> tuple[np.ndarray, ...]:
            angle = frame.bearing0 + frame.sense * problem.theta_f * t
            direction = np.stack([np.cos(angle), np.sin(angle)], axis=1)
            base = np.broadcast_to(np.array([frame.east, frame.north]), direction.shape).copy()
            rate = frame.sense * problem.theta_f * np.stack([-np.sin(angle), np.cos(angle)], axis=1)
            return base, direction, np.zeros_like(base), rate

        ends = np.array([problem.r0**k, problem.rf**k])
        lower = (1e-3 * min(problem.r0, problem.rf)) ** k
        upper = (_SEARCH_RADIUS * max(problem.r0, problem.rf, 1.0)) ** k
    else:
        k = 1
        normal = np.array([-problem.goal[1], problem.goal[0]])  # left of the unit start-goal line

        def geometry(t: np.ndarray) -> tuple[np.ndarray, ...]:
            direction = np.broadcast_to(normal, (t.size, 2)).copy()
            return (t[:, None] * problem.goal, direction,
                    np.broadcast_to(problem.goal, direction.shape).copy(), np.zeros_like(direction))

        ends = np.zeros(2)
        reach = max([1.0] + [float(np.hypot(*t.position)) for t in problem.threats])
        lower, upper = -_SEARCH_RADIUS * reach, _SEARCH_RADIUS * reach
    base, direction, base_rate, direction_rate = geometry(tau)
    knot_base, knot_direction, _, _ = geometry(tau_knots)
    return _Family(tau_knots=tau_knots, ends=ends, base=base, direction=direction, spline=spline,
                   spline_rate=spline_rate, base_rate=base_rate, direction_rate=direction_rate,
                   knot_base=knot_base, knot_direction=knot_direction, k=k, lower=lower, upper=upper)


class _Objective:
    """Exposure, length and range constraints of a family, with gradients, cached per ``x``."""

    def __init__(self, problem: _Problem, family: _Family, cost_scale: float) -> None:
        self.problem, self.family, self.cost_scale = problem, family, cost_scale
        self._key: bytes | None = None
        # threats of one kind are integrated in one call, as unit threats at the origin seen from the
        # path shifted to each (NumPy's per-call overhead, not the arithmetic, dominated a loop over
        # ten threats: 1.45x faster); the exposure is linear in power.
        self._groups = []
        for kind in dict.fromkeys(type(t) for t in problem.threats):
            members = [t for t in problem.threats if type(t) is kind]
            self._groups.append((kind(0.0, 0.0), np.array([t.position for t in members])[:, None, :],
                                 np.array([t.power for t in members])[:, None]))

    def evaluate(self, x: np.ndarray) -> None:
        key = x.tobytes()
        if key == self._key:
            return
        p, slope = self.family.vertices(x)
        cost, grad = 0.0, np.zeros_like(p)
        for unit_threat, positions, powers in self._groups:
            value, d_start, d_end = segment_exposure_gradient(p[:-1] - positions, p[1:] - positions, unit_threat)
            cost += float(np.sum(value * powers))
            grad[:-1] += np.sum(d_start * powers[..., None], axis=0)
            grad[1:] += np.sum(d_end * powers[..., None], axis=0)
        d = np.diff(p, axis=0)
        seg = np.hypot(d[:, 0], d[:, 1])
        unit = d / np.where(seg > 0.0, seg, 1.0)[:, None]
        length_grad = np.zeros_like(p)
        length_grad[:-1] -= unit
        length_grad[1:] += unit
        self.points, self.slope, self.cost = p, slope, cost
        self.cost_gradient = self.family.pull_back(grad, slope)
        self.length, self.length_gradient = float(np.sum(seg)), self.family.pull_back(length_grad, slope)
        self._key = key

    def fun(self, x: np.ndarray) -> float:
        # min integral (G + w) ds: the exposure plus the length weight times the length
        self.evaluate(x)
        value = self.cost + self.problem.length_weight * self.length
        return value / self.cost_scale if math.isfinite(value) else 1e300

    def jac(self, x: np.ndarray) -> np.ndarray:
        self.evaluate(x)
        g = (self.cost_gradient + self.problem.length_weight * self.length_gradient) / self.cost_scale
        return g if np.all(np.isfinite(g)) else np.zeros_like(g)

    def length_value(self, x: np.ndarray) -> float:
        self.evaluate(x)
        return self.length

    def length_jac(self, x: np.ndarray) -> np.ndarray:
        self.evaluate(x)
        return self.length_gradient

    def range_value(self, x: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """``1 - (r / max_range)**2`` at the vertices ``rows`` (default all), threat by threat (>= 0 inside)."""
        self.evaluate(x)
        rr = self.problem.max_range
        p = self.points if rows is None else self.points[rows]
        return np.concatenate([1.0 - np.sum((p - t.position) ** 2, axis=1) / rr**2
                               for t in self.problem.threats])

    def range_jac(self, x: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        self.evaluate(x)
        rr, fam = self.problem.max_range, self.family
        rows = np.arange(self.points.shape[0]) if rows is None else rows
        out = []
        for t in self.problem.threats:
            radial = np.sum((self.points[rows] - t.position) * fam.direction[rows], axis=1)
            out.append((-2.0 * radial * self.slope[rows] / rr**2)[:, None] * fam.spline[rows, 1:-1])
        return np.vstack(out)


def _constraints(problem: _Problem, objective: _Objective, range_rows: np.ndarray) -> list[dict]:
    out: list[dict] = []
    if problem.length is not None:
        target = problem.length
        out.append({"type": "eq", "fun": lambda x: objective.length_value(x) / target - 1.0,
                    "jac": lambda x: objective.length_jac(x) / target})
    if problem.max_length is not None:
        limit = problem.max_length
        out.append({"type": "ineq", "fun": lambda x: 1.0 - objective.length_value(x) / limit,
                    "jac": lambda x: -objective.length_jac(x) / limit})
    if problem.max_range is not None:
        out.append({"type": "ineq", "fun": lambda x: objective.range_value(x, range_rows),
                    "jac": lambda x: objective.range_jac(x, range_rows)})
    return out


def _length_multiplier(problem: _Problem, objective: _Objective, x: np.ndarray, family: _Family) -> float:
    """``-d cost / d length`` from the KKT conditions, physical units; NaN if no length constraint is active.

    Least squares of ``grad J + lambda grad L + sum mu_i grad c_i = 0`` over the free unknowns,
    with the active range constraints ``c_i`` as further columns.
    """
    objective.evaluate(x)
    target = problem.length if problem.length is not None else problem.max_length
    if target is None or abs(objective.length / target - 1.0) > 1e-7:
        return math.nan
    free = (x > family.lower * (1 + 1e-9) + 1e-12) & (x < family.upper * (1 - 1e-9))
    columns = [objective.length_gradient[free]]
    if problem.max_range is not None:
        values, jac = objective.range_value(x), objective.range_jac(x)
        columns += [row[free] for row in jac[values < 1e-7]]
    a = np.stack(columns, axis=1)
    coefficients, *_ = np.linalg.lstsq(a, -objective.cost_gradient[free], rcond=None)
    # normalised exposure per normalised length -> physical: lengths scale by `scale`, the
    # normalised threats already give physical exposure.
    return float(coefficients[0]) / problem.scale


def _restore_feasibility(objective: _Objective, family: _Family, x: np.ndarray, constraints: list[dict],
                         steps: int = 3) -> np.ndarray:
    """Gauss-Newton steps onto the constraints SLSQP left violated (equalities, and inequalities
    below zero), by the least change of the free unknowns; ``x`` unchanged if they do not help.

    SLSQP that stops short (a failed line search) can leave a fuel limit exceeded by ~1e-8
    relative, just outside :data:`CONSTRAINT_TOLERANCE`; its cost is already stationary, so the
    step onto the constraint moves the cost by the multiplier times ~1e-8 of the length.
    """
    def violation(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows, values = [], []
        for c in constraints:
            value, jac = np.atleast_1d(c["fun"](z)), np.atleast_2d(c["jac"](z))
            bad = np.ones(value.shape, bool) if c["type"] == "eq" else value < 0.0
            values.append(value[bad])
            rows.append(jac[bad])
        return np.concatenate(values), np.concatenate(rows, axis=0)

    if not constraints:  # a length weight alone: nothing to restore
        return x
    free = (x > family.lower) & (x < family.upper)
    best, (c, _) = x, violation(x)
    best_norm = float(np.max(np.abs(c), initial=0.0))
    z = x.copy()
    for _ in range(steps):
        c, a = violation(z)
        if c.size == 0 or not np.any(free):
            break
        step, *_ = np.linalg.lstsq(a[:, free], -c, rcond=None)
        z = z.copy()
        z[free] = np.clip(z[free] + step, family.lower, family.upper)
        norm = float(np.max(np.abs(violation(z)[0]), initial=0.0))
        if norm < best_norm:
            best, best_norm = z, norm
    return best


def _kkt_residual(objective: _Objective, constraints: list[dict], x: np.ndarray, free: np.ndarray,
                  active: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gradient of the objective, Jacobian and values of the active constraint rows, over ``free``."""
    grad = objective.jac(x)[free]
    rows = [np.atleast_2d(c["jac"](x))[keep][:, free] for c, keep in zip(constraints, active)]
    values = [np.atleast_1d(c["fun"](x))[keep] for c, keep in zip(constraints, active)]
    width = int(np.count_nonzero(free))
    return (grad, np.concatenate(rows, axis=0) if rows else np.zeros((0, width)),
            np.concatenate(values) if values else np.zeros(0))


def _kkt_polish(family: _Family, x: np.ndarray, constraints: list[dict], objective: _Objective) -> np.ndarray:
    """Newton steps on the optimality conditions of SLSQP's active set; ``x`` itself if they do not help.

    SLSQP stops when the cost changes by less than ``ftol`` (1e-12 relative), so the knots are
    known to about its square root: where it stopped changed with the BLAS kernel, and with it
    radar_field_direct's length by 3e-8 relative and its courses by 1e-6 rad, although the cost
    agreed to 1e-12. Newton on ``grad J = A^T lambda``, ``c_active = 0`` (the Hessian of the
    Lagrangian by forward differences of the exact gradients, once) converges to one point from
    each of them (there: lengths to 2e-15, courses to 7e-11 rad on four kernels). Bounds and
    inequalities active at SLSQP's point (within 1e-9) stay active, redundant rows compressed to
    the directions they constrain; a step is kept only if it lowers the residual, keeps every
    constraint within :data:`CONSTRAINT_TOLERANCE` and, from a feasible start, does not raise the
    cost beyond rounding.
    A spline riding a keep-in circle (radar_130_max_range: 969 active samples of rank 77 on 127
    knots) defeats it: the first step raises the cost and SLSQP's point is kept.
    """
    span = family.upper - family.lower
    free = (x - family.lower > 1e-9 * span) & (family.upper - x > 1e-9 * span)
    if not np.any(free):
        return x
    active = []
    for c in constraints:
        value = np.atleast_1d(c["fun"](x))
        active.append(np.ones(value.shape, bool) if c["type"] == "eq" else value < 1e-9)

    def residual(z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Norm, gradient, compressed active Jacobian and values, their multipliers, and the
        multipliers of the raw rows (``A_raw^T lam_raw = A^T lam``)."""
        grad, a, values = _kkt_residual(objective, constraints, z, free, active)
        lam, lam_raw = np.zeros(0), np.zeros(a.shape[0])
        if a.shape[0]:
            u, sigma, vt = np.linalg.svd(a, full_matrices=False)
            keep = sigma > 1e-8 * sigma[0]
            a, values, u = sigma[keep, None] * vt[keep], u[:, keep].T @ values, u[:, keep]
            lam = np.linalg.lstsq(a.T, grad, rcond=None)[0]
            lam_raw = u @ lam
        stationarity = grad - a.T @ lam
        norm = float(max(np.max(np.abs(stationarity)), np.max(np.abs(values), initial=0.0)))
        return norm, grad, a, values, lam, lam_raw

    start_cost, start_within = objective.fun(x), _within(constraints, x)
    best, (best_norm, grad, a, values, lam, lam_raw) = x, residual(x)
    index = np.flatnonzero(free)
    _, a_raw, _ = _kkt_residual(objective, constraints, x, free, active)
    base = grad - a_raw.T @ lam_raw
    columns = []
    for j in index:
        h = 1e-7 * max(abs(float(x[j])), 1e-3 * span)
        shifted = x.copy()
        shifted[j] += h
        g2, a2, _ = _kkt_residual(objective, constraints, shifted, free, active)
        columns.append((g2 - a2.T @ lam_raw - base) / h)
    hessian = np.array(columns).T
    hessian = 0.5 * (hessian + hessian.T)
    z = x
    for _ in range(4):
        m = a.shape[0]
        kkt = np.block([[hessian, -a.T], [a, np.zeros((m, m))]])
        delta = np.linalg.lstsq(kkt, -np.concatenate([grad - a.T @ lam, values]), rcond=1e-13)[0]
        z = z.copy()
        z[index] += delta[:index.size]
        if np.any(z[index] <= family.lower) or np.any(z[index] >= family.upper):
            break
        norm, grad, a, values, lam, lam_raw = residual(z)
        # from a feasible start the cost may not rise beyond rounding; from an infeasible one it
        # rises as the step restores the constraints
        cost_ok = objective.fun(z) <= start_cost * (1 + 1e-12) or not start_within
        if not (norm < best_norm and _within(constraints, z) and cost_ok):
            break
        best, best_norm = z, norm
        if norm < 1e-13:
            break
    return best


def _within(constraints: list[dict], x: np.ndarray) -> bool:
    """Whether ``x`` meets every constraint to :data:`CONSTRAINT_TOLERANCE`."""
    for c in constraints:
        value = np.atleast_1d(c["fun"](x))
        if np.any(np.abs(value) > CONSTRAINT_TOLERANCE) if c["type"] == "eq" else np.any(value < -CONSTRAINT_TOLERANCE):
            return False
    return True


def _scaled_objective(problem: _Problem, family: _Family, x: np.ndarray) -> _Objective:
    """The family's objective normalised by its value at ``x`` (SLSQP's tolerances then relative)."""
    value = _Objective(problem, family, 1.0).fun(x)
    return _Objective(problem, family, value if math.isfinite(value) and 0.0 < value < 1e299 else 1.0)


def _polished(problem: _Problem, family: _Family, x: np.ndarray,
              solution: DirectSolution) -> tuple[DirectSolution, np.ndarray]:
    """The final solution after :func:`_kkt_polish` (range constraints at every vertex)."""
    objective = _scaled_objective(problem, family, x)
    rows = np.arange(family.base.shape[0])
    polished = _kkt_polish(family, x, _constraints(problem, objective, rows), objective)
    if polished is x:
        return solution, x
    status = SimpleNamespace(success=solution.success, message=solution.message)
    return _solution(problem, family, polished, status, objective, solution.iterations), polished


def _solve(problem: _Problem, family: _Family, x0: np.ndarray) -> tuple[np.ndarray, object, _Objective]:
    x0 = np.clip(x0, family.lower, family.upper)
    objective = _scaled_objective(problem, family, x0)
    vertices = family.base.shape[0]
    # Range constraints on a subset of the vertices (a few per knot interval), and then on every
    # vertex found outside (constraint generation): SLSQP slows down badly with thousands.
    rows = np.unique(np.round(np.linspace(0, vertices - 1, min(vertices, 4 * family.segments + 1))).astype(int))
    iterations, x = 0, x0
    for _ in range(_MAX_CONSTRAINT_ROUNDS):
        result = minimize(objective.fun, x, jac=objective.jac, method="SLSQP",
                          bounds=[(family.lower, family.upper)] * x0.size,
                          constraints=_constraints(problem, objective, rows),
                          options={"ftol": _FTOL, "maxiter": _MAX_ITERATIONS})
        x = np.asarray(result.x, dtype=float)
        iterations += int(result.nit)
        if not result.success and np.all(np.isfinite(x)):
            x = _restore_feasibility(objective, family, x, _constraints(problem, objective, rows))
        if problem.max_range is None:
            break
        outside = np.flatnonzero(np.min(objective.range_value(x).reshape(len(problem.threats), -1), axis=0) < -1e-10)
        if outside.size == 0:
            break
        rows = np.union1d(rows, outside)
    result.nit = iterations
    return x, result, objective


def _feasible(problem: _Problem, objective: _Objective, x: np.ndarray) -> bool:
    objective.evaluate(x)
    ok = math.isfinite(objective.cost)
    if problem.length is not None:
        ok &= abs(objective.length / problem.length - 1.0) <= CONSTRAINT_TOLERANCE
    if problem.max_length is not None:
        ok &= objective.length <= problem.max_length * (1.0 + CONSTRAINT_TOLERANCE)
    if problem.max_range is not None:
        ok &= bool(np.all(objective.range_value(x) >= -CONSTRAINT_TOLERANCE))
    return bool(ok)


def _initial_guesses(problem: _Problem, family: _Family) -> list[np.ndarray]:
    """Starting knot values: a spiral about a single threat; both sides of threats near the line otherwise."""
    tau = family.tau_knots[1:-1]
    if problem.family == "polar":
        limit = problem.max_range if problem.max_range is not None else math.inf
        r = np.minimum(problem.r0 ** (1.0 - tau) * problem.rf**tau, limit)  # log-linear range: a spiral
        return [r**family.k]
    normal = np.array([-problem.goal[1], problem.goal[0]])
    along = [float(t.position @ problem.goal) for t in problem.threats]
    lateral = [float(t.position @ normal) for t in problem.threats]
    # the threats a path must pass on one side or the other: the nearest to the start-goal line
    candidates = sorted((i for i in range(len(along)) if -0.5 < along[i] < 1.5),
                        key=lambda i: abs(lateral[i]))[:_MAX_SIDE_THREATS]
    guesses = [np.zeros_like(tau)]
    for sides in product((-1.0, 1.0), repeat=len(candidates)):
        s = [0.0] + [float(np.clip(along[i], 0.05, 0.95)) for i in candidates] + [1.0]
        o = [0.0] + [lateral[i] + side * _CLEARANCE for i, side in zip(candidates, sides)] + [0.0]
        order = np.argsort(s, kind="stable")
        guesses.append(np.interp(tau, np.asarray(s)[order], np.asarray(o)[order]))
    return guesses


def _solution(problem: _Problem, family: _Family, x: np.ndarray, result, objective: _Objective,
              iterations: int) -> DirectSolution:
    objective.evaluate(x)
    at_bound = bool(np.any(np.abs(x) > 0.99 * max(abs(family.upper), abs(family.lower))))
    return DirectSolution(path=problem.to_physical(objective.points),
                          knots=problem.to_physical(family.knot_points(x)), course=family.course(x),
                          cost=float(objective.cost), length=float(objective.length * problem.scale),
                          segments=family.segments, smooth=family.spline_rate is not None,
                          family=problem.family, polar_threat=problem.polar_threat,
                          iterations=iterations, success=bool(result.success),
                          message=str(result.message),
                          length_multiplier=_length_multiplier(problem, objective, x, family),
                          at_search_bound=at_bound)


def _normalised(problem: PlanningProblem) -> _Problem:
    """The problem in normalised units (start at the origin, unit start-goal distance)."""
    s = np.asarray(problem.start, dtype=float)
    f = np.asarray(problem.goal, dtype=float)
    scale = float(np.hypot(*(f - s)))
    normalised = tuple(type(t)(east=(t.east - s[0]) / scale, north=(t.north - s[1]) / scale,
                               power=t.power * scale ** (1 - t.exponent), up=t.up) for t in problem.threats)
    div = (lambda v: None if v is None else v / scale)
    out = _Problem(origin=s, scale=scale, goal=(f - s) / scale, threats=normalised,
                   max_length=div(problem.max_length), length=div(problem.length),
                   max_range=div(problem.max_range), family="lateral", polar_threat=None, frame=None,
                   theta_f=0.0, r0=0.0, rf=0.0, length_weight=(problem.length_weight or 0.0) * scale)
    if len(normalised) == 1:
        polar = _polar_problem(out, 0)
        if polar.theta_f >= _MIN_POLAR_ANGLE:
            return polar
    return out


def _polar_problem(problem: _Problem, index: int) -> _Problem:
    """The same problem in the polar family about threat ``index``."""
    frame, r0, rf, theta_f = ThreatFrame.from_points(problem.threats[index].position, np.zeros(2), problem.goal)
    return replace(problem, family="polar", polar_threat=index, frame=frame, theta_f=theta_f, r0=r0, rf=rf)


def _candidate_problems(problem: _Problem) -> list[_Problem]:
    """The families to try: one threat -> its own; several -> lateral, then polar about each threat.

    A polar family needs ``theta_f >= 10 deg`` about its threat; without any constraint also
    ``k theta_f < pi`` (beyond it that family only runs away to infinite range, Theorem 3.3.1).
    Of the threats that qualify, only the :data:`MAX_POLAR_FAMILIES` whose exposure of the straight
    start-goal line is largest get one (in the order of the threats given).
    """
    if len(problem.threats) == 1:
        return [problem]
    unbounded = problem.unbounded
    polar = []
    for i, threat in enumerate(problem.threats):
        candidate = _polar_problem(problem, i)
        if candidate.theta_f >= _MIN_POLAR_ANGLE and not (
                unbounded and (threat.exponent - 1) * candidate.theta_f >= math.pi):
            polar.append(candidate)
    if len(polar) > MAX_POLAR_FAMILIES:
        line = [float(segment_exposure(np.zeros(2), problem.goal, problem.threats[c.polar_threat])) for c in polar]
        kept = sorted(sorted(range(len(polar)), key=lambda j: -line[j])[:MAX_POLAR_FAMILIES])
        polar = [polar[j] for j in kept]
    return [problem, *polar]


def _best_start(problem: _Problem, family: _Family, guesses: list[np.ndarray]) -> tuple[DirectSolution, np.ndarray]:
    """Solve from every guess; the feasible solution of least cost and its knot values."""
    feasible: list[tuple[float, np.ndarray, object, _Objective]] = []
    iterations = 0
    for x0 in guesses:
        x, result, objective = _solve(problem, family, x0)
        iterations += int(result.nit)
        if _feasible(problem, objective, x):
            feasible.append((objective.cost, x, result, objective))
    if not feasible:
        raise PlanningError(f"the direct planner found no feasible path with {family.segments} segments from "
                            f"{len(guesses)} initial guesses; the constraints may be too tight")
    # mirror-image guesses (both sides of a threat on the start-goal line) tie: the first wins
    _, x, result, objective = cheapest(feasible, lambda entry: entry[0])
    return _solution(problem, family, x, result, objective, iterations), x


def _best_family(candidates: list[_Problem], segments: Callable[[_Problem], int], smooth: bool,
                 samples: int) -> tuple[_Problem, _Family, DirectSolution, np.ndarray, int]:
    """Solve every candidate family with ``segments(problem)`` pieces; the one of least cost.

    Returns the problem, family, solution and knot values of the winner, and the SLSQP
    iterations of all candidates.
    """
    solved: list[tuple[_Problem, _Family, DirectSolution, np.ndarray]] = []
    error: PlanningError | None = None
    iterations = 0
    for problem in candidates:
        family = _make_family(problem, segments(problem), smooth, samples)
        try:
            solution, x = _best_start(problem, family, _initial_guesses(problem, family))
        except PlanningError as exc:  # no feasible path in this family: another may have one
            error = error or exc
            continue
        iterations += solution.iterations
        solved.append((problem, family, solution, x))
    if not solved:
        raise error
    # families that tie (polar about either of two mirror-image threats): the first tried wins
    return (*cheapest(solved, lambda entry: entry[2].cost), iterations)


def _refined_guess(family: _Family, x: np.ndarray, new_family: _Family) -> np.ndarray:
    """Warm start for more knots: the cubic interpolant of the knot values at the new knots."""
    values = family.knot_values(x)
    spline = CubicSpline(family.tau_knots, values, bc_type="not-a-knot") if values.size > 2 else None
    return spline(new_family.tau_knots[1:-1]) if spline is not None else np.interp(
        new_family.tau_knots[1:-1], family.tau_knots, values)


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def solve_direct(start: ArrayLike, goal: ArrayLike, threats: Threat | Iterable[Threat], segments: int, *,
                 max_length: float | None = None, length: float | None = None,
                 max_range: float | None = None, smooth: bool = False,
                 samples: int = DEFAULT_SAMPLES, length_weight: float | None = None) -> DirectSolution:
    """Direct solve with a fixed number of pieces ``N`` (Sec. 5.2).

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m.
    threats : Threat or iterable of Threat
        Exposure is summed over them.
    segments : int
        ``N >= 2``: the path has ``N - 1`` optimised waypoints.
    max_length, length : float, optional
        Fuel limit or exact path length, m (at most one).
    max_range : float, optional
        Keep-in distance from every threat, m.
    smooth : bool
        False: the ``N``-segment polyline (Hebert's method, Table 5.1). True: the cubic spline
        through the knots, sampled as ``samples`` segments.
    samples : int
        Segments of a smooth path (at least ``4 N`` are used).
    length_weight : float, optional
        Exposure per metre added to the integrand (``integral (G + w) ds``).

    Returns
    -------
    DirectSolution
        The best of the initial guesses tried (both sides of the threats near the start-goal
        line for the lateral family) and, with several threats, of the families tried (lateral,
        and polar about each threat seeing start and goal at least 10 deg apart).

    Raises
    ------
    NoOptimalPathError
        One threat, ``theta_f`` at or beyond the existence limit and no constraint.
    InfeasiblePlanError
        A length below the start-goal distance, or an end point beyond ``max_range``.
    PlanningError
        Bad input, or no feasible path found.
    """
    if not isinstance(segments, (int, np.integer)) or segments < 2:
        raise PlanningError(f"segments must be an integer >= 2, got {segments!r}")
    if not isinstance(samples, (int, np.integer)) or samples < 2:
        raise PlanningError(f"samples must be an integer >= 2, got {samples!r}")
    posed = PlanningProblem(start, goal, threats, max_length=max_length, length=length, max_range=max_range,
                            length_weight=length_weight)
    require(posed, ENTRY)
    _, _, solution, _, iterations = _best_family(_candidate_problems(_normalised(posed)), lambda _: int(segments),
                                                 smooth, int(samples))
    return replace(solution, iterations=iterations)


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_direct(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                threats: Threat | Iterable[Threat] | None = None, *,
                max_length: float | None = None, length: float | None = None,
                max_range: float | None = None, tolerance: float = DEFAULT_TOLERANCE,
                smooth: bool = True, samples: int = DEFAULT_SAMPLES, initial_segments: int | None = None,
                max_segments: int = 128, length_weight: float | None = None) -> Plan:
    """Minimum-exposure plan by the direct method, refined until the cost settles (Eq. 5.2).

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem (then none of ``goal``, ``threats``, ``max_length``, ``length``,
        ``max_range``), or the start (east, north), m.
    goal : array_like, shape (2,), optional
        East/north goal, m.
    threats : Threat or iterable of Threat, optional
        Exposure is summed over them.
    max_length : float, optional
        Fuel limit, m.
    length : float, optional
        Exact path length, m.
    max_range : float, optional
        Keep-in: every point of the path stays within this distance of every threat, m
        (Sec. 5.2.2).
    tolerance : float
        Relative change of the cost between ``N`` and ``2 N`` that ends the refinement.
    smooth : bool
        True (default): the path is the spline through the knots, sampled as ``samples``
        segments (smooth for a path follower). False: Hebert's ``N``-segment polyline (needs
        ``N`` near 1000 for 1e-6).
    samples : int
        Segments of a smooth path.
    initial_segments : int, optional
        First ``N`` (4 for the polar family, 8 for the lateral one); with several threats
        every family is solved at it and only the cheapest is refined.
    max_segments : int
        Largest ``N`` tried; the plan reports ``converged = False`` if the tolerance was not met.
    length_weight : float, optional
        Exposure per metre added to the integrand: minimises ``integral (G + w) ds``; the plan's
        ``cost`` is the exposure alone.

    Returns
    -------
    Plan
        ``method = "direct"``; ``cost`` is the exact exposure of ``path``; ``solution`` the
        :class:`DirectSolution` of the last refinement; ``converged`` False (and ``message``
        why) when the tolerance was not met within ``max_segments``. Diagnostics:
        ``segments`` (N), ``samples``, ``iterations`` (SLSQP, all solves), ``refinements``,
        ``converged``, ``cost_change`` (last relative change), ``polar`` (1 for the polar
        family), ``polar_threat`` (its threat's index in ``threats``, polar family only),
        ``families`` (how many families were compared at the first ``N``), and ``lambda``
        (``-d cost / d length``, exposure per m) when a length constraint is active.

    Raises
    ------
    NoOptimalPathError
        One threat with ``theta_f >= 60 deg`` (radar) or ``180 deg`` (passive) and none of
        ``max_length``, ``length``, ``max_range``.
    InfeasiblePlanError
        Constraints that no path meets.
    PlanningError
        Bad input; or, with several threats and no constraint, a best path that runs away
        towards infinite range or does not converge (no optimum exists: add ``max_length`` or
        ``max_range``). When the cheapest family is the polar one about a threat with
        ``k theta_f < pi`` and it converges (one threat dominates), the plan is returned.
    """
    if not (math.isfinite(tolerance) and tolerance > 0.0):
        raise PlanningError(f"tolerance must be a relative change > 0, got {tolerance!r}")
    posed = as_problem(start, goal, threats, max_length=max_length, length=length, max_range=max_range,
                       length_weight=length_weight)
    require(posed, ENTRY)
    problem = _normalised(posed)
    candidates = _candidate_problems(problem)

    def first_segments(candidate: _Problem) -> int:
        return initial_segments or (4 if candidate.family == "polar" else 8)

    for n in {first_segments(c) for c in candidates}:
        if n < 2 or n > max_segments:
            raise PlanningError(f"initial_segments must lie in [2, max_segments = {max_segments}], got {n}")
    # Several threats: every family at its coarsest N (cheap), then only the cheapest is refined.
    # The families are compared on a spline sampled at _SCREEN_SAMPLES points (the knots, the
    # unknowns, do not depend on the sampling): the cheapest is then solved again, sampled in full,
    # from its knots (radar_field_direct's 9 families: 7.7 s of its 14 s, at 2048 samples).
    screen = min(samples, _SCREEN_SAMPLES) if smooth and len(candidates) > 1 else samples
    problem, family, solution, x, iterations = _best_family(candidates, first_segments, smooth, screen)
    if screen < samples:
        try:
            full = _make_family(problem, family.segments, smooth, samples)
            solution, x = _best_start(problem, full, [x])
            family = full
            iterations += solution.iterations
        except PlanningError:  # the screened knots fail in full: compare the families in full
            problem, family, solution, x, more = _best_family(candidates, first_segments, smooth, samples)
            iterations += more  # (every family's iterations, the winner's among them)
    refinements, converged, change = 0, False, math.inf
    while 2 * family.segments <= max_segments:
        finer = _make_family(problem, 2 * family.segments, smooth, samples)
        guesses = [_refined_guess(family, x, finer)]
        try:
            refined, x_refined = _best_start(problem, finer, guesses)
        except PlanningError:  # SLSQP failed to finish a finer solve: keep the last (converged = False)
            break
        iterations += refined.iterations
        refinements += 1
        change = abs(refined.cost - solution.cost) / abs(refined.cost)
        family, x, solution = finer, x_refined, refined
        if change < tolerance:
            converged = True
            break
    solution, x = _polished(problem, family, x, solution)
    unbounded = problem.unbounded
    if solution.at_search_bound and unbounded:
        raise PlanningError(
            f"the direct planner's path runs out to the edge of its search region "
            f"({_SEARCH_RADIUS:g} times the problem size): no minimum-exposure path exists, only an "
            "infimum approached by ever longer paths (cf. Theorem 3.3.1). Add max_length or max_range.")
    if unbounded and not converged:
        raise PlanningError(
            f"the direct planner did not converge (relative cost change {change:.2g} > tolerance {tolerance:.2g} "
            f"with {solution.segments} segments): the problem may have no optimum (paths that run out "
            "towards infinite range keep lowering the cost). Add max_length or max_range, or raise "
            "max_segments.")
    message = ""
    if not converged:
        message = (f"the direct planner stopped before converging (relative cost change {change:.2g} > "
                   f"tolerance {tolerance:.2g} with {solution.segments} segments): the plan may be "
                   "sub-optimal; diagnostics['converged'] is False")
        warnings.warn(message, PlanningWarning, stacklevel=3)  # 3: past single_blas_thread's frame
    details = {"segments": solution.segments, "samples": solution.path.shape[0] - 1,
               "iterations": iterations, "refinements": refinements, "converged": converged,
               "cost_change": change, "tolerance": tolerance,
               "polar": problem.family == "polar", "families": len(candidates)}
    if problem.polar_threat is not None:
        details["polar_threat"] = problem.polar_threat
    if math.isfinite(solution.length_multiplier):
        details["lambda"] = solution.length_multiplier
    return polyline_plan(solution.path, posed.threats, METHOD, course=solution.course, details=details,
                         solution=solution, converged=converged, message=message)


def _guide_family(problem: _Problem, curve: CubicSpline, segments: int, samples: int) -> _Family:
    """Knots moving along the normals of a smooth guide curve ``curve(tau)``, tau in [0, 1] (normalised units).

    The lateral family with the straight start-goal line replaced by the curve: a vertex is
    ``curve(tau) + y(tau) n(tau)``, ``n`` the unit normal to the left, ``y`` the spline through
    the knot offsets (zero at both ends).
    """
    tau_knots = np.linspace(0.0, 1.0, segments + 1)
    tau = np.linspace(0.0, 1.0, max(samples, 4 * segments) + 1)
    spline_fn = CubicSpline(tau_knots, np.eye(segments + 1), axis=0, bc_type="not-a-knot")

    def geometry(t: np.ndarray) -> tuple[np.ndarray, ...]:
        base, rate, curvature = curve(t), curve(t, 1), curve(t, 2)
        speed = np.hypot(rate[:, 0], rate[:, 1])
        unit = rate / speed[:, None]
        unit_rate = (curvature - np.sum(curvature * unit, axis=1)[:, None] * unit) / speed[:, None]
        left = np.array([[0.0, -1.0], [1.0, 0.0]])  # a quarter turn counter-clockwise
        return base, unit @ left.T, rate, unit_rate @ left.T

    base, direction, base_rate, direction_rate = geometry(tau)
    knot_base, knot_direction, _, _ = geometry(tau_knots)
    reach = _SEARCH_RADIUS * max([1.0] + [float(np.hypot(*t.position)) for t in problem.threats])
    return _Family(tau_knots=tau_knots, ends=np.zeros(2), base=base, direction=direction, spline=spline_fn(tau),
                   spline_rate=spline_fn(tau, 1), base_rate=base_rate, direction_rate=direction_rate,
                   knot_base=knot_base, knot_direction=knot_direction, k=1, lower=-reach, upper=reach)


# A guide path is resampled at this many points equally spaced in arc length before the spline
# through them: enough to follow a path's bends around threats, few enough that a guide traced on
# a grid (a staircase at the cell size) gives a curve without wiggles.
GUIDE_POINTS = 12


def _guide_curve(guide: np.ndarray) -> CubicSpline:
    """The not-a-knot cubic spline through ``GUIDE_POINTS + 1`` points of a polyline, equally spaced in arc length."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(guide, axis=0).T))])
    keep = np.concatenate([[True], np.diff(s) > 0.0])
    s, guide = s[keep] / s[-1], guide[keep]
    tau = np.linspace(0.0, 1.0, GUIDE_POINTS + 1)
    points = np.stack([np.interp(tau, s, guide[:, 0]), np.interp(tau, s, guide[:, 1])], axis=1)
    return CubicSpline(tau, points, axis=0, bc_type="not-a-knot")


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_along(problem: PlanningProblem, guide: ArrayLike, *, method: str = METHOD,
               tolerance: float = DEFAULT_TOLERANCE, samples: int = DEFAULT_SAMPLES, initial_segments: int = 8,
               max_segments: int = 128, coarse_samples: int | None = 512) -> Plan:
    """The direct method started from a guide path, in the family of offsets normal to it.

    A global planner finds paths in several homotopy classes on a grid; this refines one of them
    with exact segment exposure (Sec. 5.2): the guide is smoothed into a spline, the knots move
    along its normals, ``N`` doubles from ``initial_segments`` until the cost (exposure plus
    ``length_weight`` times length) changes by less than ``tolerance`` (Eq. 5.2), under the
    problem's length and range constraints.

    Parameters
    ----------
    problem : PlanningProblem
        Well posed (:func:`~rosefly.guidance.problem.check_well_posed`).
    guide : array_like, shape (M, 2)
        East/north polyline from start to goal, m (its end points are replaced by the problem's).
    method : str
        The name the plan reports.
    tolerance, samples, max_segments
        As for :func:`plan_direct`.
    initial_segments : int
        First ``N``.
    coarse_samples : int or None
        Spline samples while ``N`` is being settled (None: ``samples`` throughout). At 512 the
        settled cost is within ~1e-5 of the finely sampled one, whose one final solve from the
        settled knots then takes few iterations.

    Returns
    -------
    Plan
        ``cost`` the exact exposure of ``path``; ``converged`` False when the tolerance was not met
        (no warning: the caller compares candidates). Details as :func:`plan_direct`'s, with
        ``objective`` (exposure plus weight times length).

    Raises
    ------
    PlanningError
        No feasible path found from the guide.
    """
    check_well_posed(problem)
    g = np.array(guide, dtype=float)
    if g.ndim != 2 or g.shape[0] < 2 or g.shape[1] != 2 or not np.all(np.isfinite(g)):
        raise PlanningError(f"a guide path must be a finite (M >= 2, 2) array of east/north points, got shape "
                            f"{g.shape}")
    base = replace(_normalised(problem), family="along", polar_threat=None, frame=None, theta_f=0.0, r0=0.0, rf=0.0)
    g = (g - base.origin) / base.scale
    g[0], g[-1] = 0.0, base.goal
    curve = _guide_curve(g)
    objective = (lambda sol: sol.cost + base.length_weight * sol.length / base.scale)
    # the rounds that settle N sample the spline at min(samples, coarse_samples) points; the last
    # N is then solved once more at `samples` (warm: the knots have converged, only the chord error
    # of the sampling changes)
    coarse = min(samples, coarse_samples or samples)
    family = _guide_family(base, curve, initial_segments, coarse)
    solution, x = _best_start(base, family, [np.zeros(initial_segments - 1)])
    iterations, refinements, converged, change = solution.iterations, 0, False, math.inf
    while 2 * family.segments <= max_segments:
        finer = _guide_family(base, curve, 2 * family.segments, coarse)
        try:
            refined, x_refined = _best_start(base, finer, [_refined_guess(family, x, finer)])
        except PlanningError:  # a finer solve failed: keep the last (converged = False)
            break
        iterations += refined.iterations
        refinements += 1
        change = abs(objective(refined) - objective(solution)) / abs(objective(refined))
        family, x, solution = finer, x_refined, refined
        if change < tolerance:
            converged = True
            break
    if coarse < samples:
        final = _guide_family(base, curve, family.segments, samples)
        try:
            solution, x = _best_start(base, final, [x])
            iterations += solution.iterations
            family = final
        except PlanningError:
            pass  # keep the coarsely sampled path: its cost is still exact
    solution, x = _polished(base, family, x, solution)
    message = "" if converged else (f"stopped before converging (relative cost change {change:.2g} > tolerance "
                                    f"{tolerance:.2g} with {solution.segments} segments)")
    details = {"segments": solution.segments, "samples": solution.path.shape[0] - 1, "iterations": iterations,
               "refinements": refinements, "converged": converged, "cost_change": change, "tolerance": tolerance,
               "objective": objective(solution)}
    if math.isfinite(solution.length_multiplier):
        details["lambda"] = solution.length_multiplier
    return polyline_plan(solution.path, problem.threats, method, course=solution.course, details=details,
                         solution=solution, converged=converged, message=message)


def accepts(problem: PlanningProblem) -> str | None:
    """The direct planner takes every well-posed problem: any threats, any constraints (always None)."""
    return None


def solve(problem: PlanningProblem) -> Plan:
    """The direct plan of a well-posed problem, with the default options of :func:`plan_direct`."""
    return plan_direct(problem)


ENTRY = PlannerEntry(METHOD, accepts, solve)
"""The direct planner's registry entry."""
