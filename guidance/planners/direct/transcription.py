"""The direct method's transcription: a problem in normalised units and the path families.

A path from start to goal is a vector ``x`` of ``N - 1`` knot values; a family maps it to the
path's vertices (the knots for Hebert's polyline, the samples of the not-a-knot cubic spline
through them for a smooth path). The families: ``"polar"`` (knots at equal polar angles about one
threat, the unknowns ``r**k`` of their ranges), ``"lateral"`` (knots at equal fractions of the
start-goal line, the unknowns their lateral offsets) and the offsets normal to a guide curve
(:func:`_guide_family`, for :func:`~rosefly.guidance.planners.direct.plan.plan_along`). Every
family is built in normalised units: start at the origin, unit start-goal distance, threat powers
rescaled so exposures are unchanged (:func:`_normalised`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import CubicSpline

from ...frame import ThreatFrame, course_of_direction
from ...masking import TerrainMasking
from ...problem import PlanningProblem
from ...signature import Signature
from ...threats import Threat

__all__ = ["GUIDE_POINTS"]

# Below this polar angle the wedge of the polar family is too narrow to bend a path in, and the
# lateral family is used instead, rad.
_MIN_POLAR_ANGLE = math.radians(10.0)
# Knots move at most this many start-goal distances from the start-goal line (or from a threat):
# a solution that rides this bound has run away towards infinite range (no optimum exists).
_SEARCH_RADIUS = 100.0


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
    signature: Signature | None = None  # signature-weighted exposure (issue 23), else isotropic planar
    heights: tuple[float, ...] | None = None  # with a signature: (altitude - up) / scale per threat
    masking: TerrainMasking | None = None  # over terrain (issue 24): the smooth masked exposure, physical units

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
    if problem.signature is not None:
        out = replace(out, signature=problem.signature,
                      heights=tuple((problem.altitude - t.up) / scale for t in problem.threats))
    if problem.terrain is not None:
        out = replace(out, masking=problem.masking)
    if len(normalised) == 1:
        polar = _polar_problem(out, 0)
        if polar.theta_f >= _MIN_POLAR_ANGLE:
            return polar
    return out


def _polar_problem(problem: _Problem, index: int) -> _Problem:
    """The same problem in the polar family about threat ``index``."""
    frame, r0, rf, theta_f = ThreatFrame.from_points(problem.threats[index].position, np.zeros(2), problem.goal)
    return replace(problem, family="polar", polar_threat=index, frame=frame, theta_f=theta_f, r0=r0, rf=rf)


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
