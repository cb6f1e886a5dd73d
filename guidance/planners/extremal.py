"""The Euler-Lagrange extremal of the exposure to any set of threats, as a boundary-value problem.

The exposure of a path to threats ``i`` of power ``P_i`` and exponent ``k_i`` is ``J = int G ds``
with ``G = sum_i P_i / r_i**k_i``; a path of given length ``L`` is an extremal of the augmented
functional ``int (G + lambda) ds`` (Hebert Eq. 6.21-6.22 for two radars, Eq. 5.11 for one). The
integrand ``g = G + lambda`` is a refractive index and the extremals are its light rays: with the
unit tangent ``T = (cos psi, sin psi)`` and the left normal ``N = (-sin psi, cos psi)``, the
Euler-Lagrange equation ``d/ds (g T) = grad g`` reads

    dpsi/ds = (grad G . N) / (G + lambda),

the curvature equals the normal derivative of ``ln g``. This is Hebert's Eq. 6.13/6.16 (and
6.20/6.25 solved for ``R''``) written along arc length instead of the polar angle about one
radar, which stays regular where a path doubles back in angle and for any number of threats.

With ``t = s / S`` on [0, 1] (``S`` the length), the states ``x, y, psi`` obey

    x' = S cos psi,  y' = S sin psi,  psi' = S (grad G . N) q,  q = cos b / (G cos b + sin b),

with ``lambda = tan b`` (in normalised units): ``b = 0`` is the free problem, ``b -> pi/2`` the
straight segment (``lambda -> inf``), so the unknown stays bounded. Four boundary conditions (the
end points) close the three states plus one unknown parameter: the length ``S`` of the free
extremal (``b = 0``), or the multiplier ``b`` of an extremal of given length. SciPy's
``solve_bvp`` (4th-order collocation with an analytic Jacobian) solves it from an initial guess
path, which makes it a local refinement of any path (a direct-method plan, a grid path, a path
of another homotopy class); it converges to the extremal nearest the guess, not the global
optimum.

Units are normalised inside: the start at the origin, unit start-goal distance, ``G`` divided by
its largest threat scale ``P_i / D**k_i``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_bvp

from .. import checks
from ..errors import PlanningError
from ..exposure import arc_length, path_exposure
from ..frame import course_of_direction
from ..numerics.blas_threads import single_blas_thread
from ..plan import Plan, polyline_plan
from ..problem import PlanningProblem, as_problem, check_well_posed, signature_refusal
from ..threats import Threat
from .direct import MAX_SAMPLES

__all__ = ["ExtremalSolution", "solve_extremal", "plan_extremal", "METHOD", "DEFAULT_TOLERANCE",
           "DEFAULT_SAMPLES",
           # the mesh-level interface, for continuation from a solved neighbour (guidance.missions.class_curves
           # along the length, guidance.analysis.decision_map over a grid of goals)
           "ExposureField", "normalise", "ExtremalSystem", "ExtremalMesh", "estimate_multiplier_angle",
           "mesh_from_path", "solve_mesh", "solve_mesh_once", "finish_solution"]

METHOD = "extremal"

DEFAULT_TOLERANCE = 1e-8
"""``solve_bvp``'s relative collocation residual; the cost then agrees with a fine direct solve to ~1e-8."""

DEFAULT_SAMPLES = 4096
"""Straight segments of the plan's polyline: its exposure is within ~1.5e-7 of the smooth extremal's
(measured 3-6e-7 with 2048, the direct method's count; chord errors fall as the square)."""

# Mesh nodes the guess is resampled to, and the most solve_bvp may add.
_GUESS_NODES = 64
_MAX_NODES = 5000
# A length within this relative margin of the straight-line distance is the straight segment.
_STRAIGHT = 1e-9
# The tolerance of a first pass when a tight one fails from a coarse guess.
_COARSE_TOLERANCE = 1e-6
# The smallest tol: solve_bvp raises its own tol to 100 machine epsilons (with a warning) below it.
_MIN_TOL = 100 * float(np.finfo(float).eps)
# Largest number of halvings of a continuation step in length, and the mesh nodes of its members.
_MAX_HALVINGS = 8
_CONTINUATION_NODES = 1000


@dataclass(frozen=True)
class ExtremalSolution:
    """A converged Euler-Lagrange extremal.

    Attributes
    ----------
    path : numpy.ndarray, shape (M + 1, 2)
        East/north points at equal arc length along the extremal, m (the plan's polyline).
    course : numpy.ndarray, shape (M + 1,)
        True course at those points, rad clockwise from north.
    length : float
        Length of the extremal, m (the solved parameter ``S``).
    multiplier : float
        ``lambda``, the price of length ``-dJ/dL`` in exposure per m (0 for the free extremal).
    constrained : bool
        Whether the length was imposed (``lambda`` solved for) rather than free.
    nodes : int
        Collocation nodes of the final mesh.
    residual : float
        Largest relative collocation residual ``solve_bvp`` reports.
    """

    path: np.ndarray
    course: np.ndarray
    length: float
    multiplier: float
    constrained: bool
    nodes: int
    residual: float


@dataclass(frozen=True)
class ExposureField:
    """The threats in normalised units: positions ``p`` (K, 2), weights ``w`` (K,), exponents ``k`` (K,)."""

    p: np.ndarray
    w: np.ndarray
    k: np.ndarray

    def gradient_hessian(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``G`` (M,), its gradient (2, M) and Hessian (2, 2, M) at the points ``(x, y)``."""
        dx = x[None, :] - self.p[:, 0, None]
        dy = y[None, :] - self.p[:, 1, None]
        r2 = dx * dx + dy * dy
        k = self.k[:, None]
        w = self.w[:, None]
        rk = w * r2 ** (-k / 2.0)                  # w / r**k
        a = -k * rk / r2                           # -k w / r**(k+2)
        b = k * (k + 2.0) * rk / (r2 * r2)         # k (k+2) w / r**(k+4)
        g = rk.sum(0)
        grad = np.stack([(a * dx).sum(0), (a * dy).sum(0)])
        hess = np.empty((2, 2, x.size))
        hess[0, 0] = (a + b * dx * dx).sum(0)
        hess[1, 1] = (a + b * dy * dy).sum(0)
        hess[0, 1] = hess[1, 0] = (b * dx * dy).sum(0)
        return g, grad, hess


def normalise(start: np.ndarray, goal: np.ndarray, threats: Sequence[Threat]) -> tuple[float, float, ExposureField]:
    """Scale ``D`` (m), exposure-rate scale ``c`` and the normalised threats (start at the origin)."""
    scale = float(np.hypot(*(goal - start)))
    k = np.array([t.exponent for t in threats], dtype=float)
    raw = np.array([t.power for t in threats]) / scale ** k
    c = float(np.max(raw))
    p = (np.array([t.position for t in threats]) - start) / scale
    return scale, c, ExposureField(p=p, w=raw / c, k=k)


class ExtremalSystem:
    """Right-hand side, boundary conditions and Jacobians of the extremal BVP in normalised units.

    ``length`` None: the free extremal, parameter ``S``; else the extremal of that length, parameter ``b``.
    """

    def __init__(self, field: ExposureField, goal: np.ndarray, length: float | None) -> None:
        self.field, self.goal, self.length = field, goal, length

    def _parts(self, y: np.ndarray, p: np.ndarray) -> tuple:
        s, b = (p[0], 0.0) if self.length is None else (self.length, p[0])
        g, grad, hess = self.field.gradient_hessian(y[0], y[1])
        cos_b, sin_b = math.cos(b), math.sin(b)
        den = g * cos_b + sin_b
        q = cos_b / den
        c, sn = np.cos(y[2]), np.sin(y[2])
        n = np.stack([-sn, c])
        gn = (grad * n).sum(0)
        return s, q, den, c, sn, n, gn, grad, hess

    def fun(self, t: np.ndarray, y: np.ndarray, p: np.ndarray) -> np.ndarray:
        s, q, _, c, sn, _, gn, _, _ = self._parts(y, p)
        return np.stack([s * c, s * sn, s * q * gn])

    def jac(self, t: np.ndarray, y: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s, q, den, c, sn, n, gn, grad, hess = self._parts(y, p)
        m = y.shape[1]
        dfdy = np.zeros((3, 3, m))
        dfdy[0, 2] = -s * sn
        dfdy[1, 2] = s * c
        hn = np.einsum("ijm,jm->im", hess, n)
        # d(q grad G . N)/dX = q H N - q**2 (grad G . N) grad G  (dq/dG = -q**2)
        dfdy[2, 0] = s * (q * hn[0] - q * q * gn * grad[0])
        dfdy[2, 1] = s * (q * hn[1] - q * q * gn * grad[1])
        dfdy[2, 2] = -s * q * (grad[0] * c + grad[1] * sn)      # dN/dpsi = -T
        if self.length is None:
            dfdp = np.stack([c, sn, q * gn])[:, None, :]
        else:
            dfdp = np.stack([np.zeros(m), np.zeros(m), -s * gn / (den * den)])[:, None, :]  # dq/db = -1/den**2
        return dfdy, dfdp

    def bc(self, ya: np.ndarray, yb: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.array([ya[0], ya[1], yb[0] - self.goal[0], yb[1] - self.goal[1]])

    def bc_jac(self, ya: np.ndarray, yb: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        dya = np.zeros((4, 3))
        dyb = np.zeros((4, 3))
        dya[0, 0] = dya[1, 1] = 1.0
        dyb[2, 0] = dyb[3, 1] = 1.0
        return dya, dyb, np.zeros((4, 1))


@dataclass(frozen=True)
class ExtremalMesh:
    """A mesh ``t`` with states ``y`` (3, M), the length ``S`` and the multiplier parameter ``b``."""

    t: np.ndarray
    y: np.ndarray
    length: float
    b: float


def estimate_multiplier_angle(field: ExposureField, guess: ExtremalMesh) -> float:
    """Least-squares multiplier of a guess path from its curvature: ``kappa (G + lambda) = grad G . N``."""
    g, grad, _ = field.gradient_hessian(guess.y[0], guess.y[1])
    kappa = np.gradient(np.unwrap(guess.y[2]), guess.t) / guess.length
    n = np.stack([-np.sin(guess.y[2]), np.cos(guess.y[2])])
    gn = (grad * n).sum(0)
    kk = float(np.sum(kappa * kappa))
    if kk <= 1e-24 * guess.t.size:
        return math.pi / 2.0
    lam = float(np.sum(kappa * (gn - kappa * g)) / kk)
    return math.atan(lam)


def mesh_from_path(path: np.ndarray, field: ExposureField, nodes: int = _GUESS_NODES) -> ExtremalMesh:
    """Resample a normalised polyline at equal arc length: positions and tangent angle."""
    s = arc_length(path)
    keep = np.concatenate([[True], np.diff(s) > 0.0])
    path, s = path[keep], s[keep]
    total = float(s[-1])
    t = np.linspace(0.0, 1.0, max(nodes, 8))
    x = np.interp(t * total, s, path[:, 0])
    y = np.interp(t * total, s, path[:, 1])
    d = np.diff(path, axis=0)
    seg_psi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    mid = 0.5 * (s[1:] + s[:-1])
    psi = np.interp(t * total, mid, seg_psi)
    y3 = np.stack([x, y, psi])
    guess = ExtremalMesh(t=t, y=y3, length=total, b=0.0)
    return ExtremalMesh(t=t, y=y3, length=total, b=estimate_multiplier_angle(field, guess))


def solve_mesh(system: ExtremalSystem, guess: ExtremalMesh, tol: float) -> tuple[ExtremalMesh, object] | None:
    """The converged mesh and solution at ``tol``, or None; a failure at a tight ``tol`` retries at
    ``1e-6`` and tightens from there (a coarse guess may need more nodes than a tight first pass allows)."""
    out = solve_mesh_once(system, guess, tol)
    if out is None and tol < _COARSE_TOLERANCE:
        coarse = solve_mesh_once(system, guess, _COARSE_TOLERANCE)
        if coarse is not None:
            out = solve_mesh_once(system, coarse[0], tol)
    return out


def solve_mesh_once(system: ExtremalSystem, guess: ExtremalMesh, tol: float,
                    max_nodes: int = _MAX_NODES) -> tuple[ExtremalMesh, object] | None:
    """One ``solve_bvp`` run (at most ``max_nodes``); the converged mesh and solution, or None."""
    p0 = np.array([guess.length if system.length is None else guess.b])
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            sol = solve_bvp(system.fun, system.bc, guess.t, guess.y, p0, fun_jac=system.jac, bc_jac=system.bc_jac,
                            tol=tol, max_nodes=max_nodes)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError):
            return None
    if sol.status != 0 or not np.all(np.isfinite(sol.y)) or not np.all(np.isfinite(sol.p)):
        return None
    if system.length is None:
        length, b = float(sol.p[0]), 0.0
        if length <= 0.0:
            return None
    else:
        length, b = system.length, float(sol.p[0])
        if not -math.pi / 2 < b <= math.pi / 2 + 1e-9:
            return None
    g, _, _ = system.field.gradient_hessian(sol.y[0], sol.y[1])
    if np.any(g * math.cos(b) + math.sin(b) <= 0.0):   # g = G + lambda must stay positive (a metric)
        return None
    return ExtremalMesh(t=sol.x, y=sol.y, length=length, b=b), sol


def _continue_length(field: ExposureField, goal: np.ndarray, known: ExtremalMesh, target: float,
                     tol: float) -> tuple[ExtremalMesh, object] | None:
    """Continue an extremal of length ``known.length`` to ``target`` in steps (halved on failure)."""
    step = target - known.length
    current = known
    last = None
    halvings = 0
    while True:
        remaining = target - current.length
        if abs(remaining) <= 1e-14 * target and last is not None:
            return current, last
        if abs(step) > abs(remaining):
            step = remaining
        value = current.length + step if abs(step) < abs(remaining) else target
        # Stretch the guess to the new length (positions kept, the speed S changes); members on the
        # way are solved coarsely (fewer nodes: a failing step costs little), the last at ``tol``.
        guess = ExtremalMesh(current.t, current.y, value, current.b)
        system = ExtremalSystem(field, goal, value)
        out = (solve_mesh(system, guess, tol) if value == target else
               solve_mesh_once(system, guess, _COARSE_TOLERANCE, _CONTINUATION_NODES))
        if out is None:
            step *= 0.5
            halvings += 1
            if halvings > _MAX_HALVINGS:
                return None
            continue
        current, last = out
        step *= 2.0


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def solve_extremal(start: ArrayLike, goal: ArrayLike, threats: Threat | Iterable[Threat],
                   guess: ArrayLike | None = None, *, length: float | None = None,
                   max_length: float | None = None, tol: float = DEFAULT_TOLERANCE,
                   samples: int = DEFAULT_SAMPLES) -> ExtremalSolution:
    """The Euler-Lagrange extremal of the exposure near a guess path, free or of given length.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m.
    threats : Threat or iterable of Threat
        The exposure rate is the sum of theirs.
    guess : array_like, shape (N, 2), optional
        East/north polyline from start to goal, m, in the homotopy class wanted (which side of
        each threat it passes). Default: the straight segment.
    length : float, optional
        Exact length, m (the multiplier is solved for).
    max_length : float, optional
        Fuel limit, m: the free extremal when it is no longer, else the extremal of this length.
    tol : float
        Relative collocation residual of ``solve_bvp``.
    samples : int
        Segments of the returned polyline.

    Returns
    -------
    ExtremalSolution

    Raises
    ------
    PlanningError
        Bad options, or no extremal found from the guess (the free problem may have no
        minimiser: the BVP then diverges; add a length or give a better guess).
    """
    # the problem's own checks (finite end points within range, threats, lengths within MAX_LENGTH, a
    # length not below the distance): a NaN start reached solve_bvp before (fuzzing, issue 30)
    posed = PlanningProblem(start, goal, threats, length=length, max_length=max_length)
    check_well_posed(posed, local=True)
    a, b, items = np.asarray(posed.start), np.asarray(posed.goal), posed.threats
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and _MIN_TOL <= tol < 1e-2):
        raise PlanningError(f"tol must be a relative residual in [{_MIN_TOL:.2g}, 0.01) (solve_bvp's floor is "
                            f"100 machine epsilons), got {tol!r}")
    samples = checks.integer(samples, "samples", minimum=8, maximum=MAX_SAMPLES)
    scale, c, field = normalise(a, b, items)
    goal_n = (b - a) / scale
    if guess is None:
        path = np.stack([np.zeros(2), goal_n])
    else:
        path = np.asarray(guess, dtype=float)
        if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2 or not np.all(np.isfinite(path)):
            raise PlanningError(f"guess must be an (N, 2) array of finite east/north points, N >= 2, "
                                f"got shape {np.shape(guess)}")
        path = (path - a) / scale
        if np.hypot(*path[0]) > 1e-6 or np.hypot(*(path[-1] - goal_n)) > 1e-6:
            raise PlanningError("guess must run from start to goal (its first and last points, to 1e-6 of the "
                                "start-goal distance)")
        path = path.copy()
        path[0], path[-1] = 0.0, goal_n
    if not math.isfinite(path_exposure(a + scale * path, items)):
        raise PlanningError("the guess passes through a threat (infinite exposure): give a guess path that goes "
                            "round it" + (" (the default guess is the straight segment)" if guess is None else ""))
    init = mesh_from_path(path, field)
    limit = None if length is None and max_length is None else (length if length is not None else max_length) / scale
    if limit is not None and limit < 1.0 - _STRAIGHT:
        raise PlanningError(f"a length of {limit * scale:.9g} m is below the start-goal distance {scale:.9g} m: "
                            "no path exists", field="length" if length is not None else "max_length")
    if limit is not None and limit <= 1.0 + _STRAIGHT:
        straight = np.linspace(0.0, 1.0, samples + 1)[:, None] * goal_n
        psi = np.full(samples + 1, math.atan2(goal_n[1], goal_n[0]))
        return _finish(straight, psi, scale, c, a, b, math.pi / 2, 1.0, True, 2, 0.0)
    which = "length" if length is not None else "max_length"
    if limit is None:
        free = solve_mesh(ExtremalSystem(field, goal_n, None), init, tol)
        if free is None:
            raise PlanningError(
                "the free Euler-Lagrange extremal did not converge from this guess: the problem may have no "
                "minimiser (ever longer paths lower the exposure); add a length limit (max_length) or give a "
                "guess closer to the optimum")
        return finish_solution(free, scale, c, a, b, constrained=False, samples=samples)
    fixed = _solve_fixed(field, goal_n, init, limit, tol)
    # A fuel limit is active when the extremal of that length has lambda > 0 (dJ/dL = -lambda < 0);
    # else the free extremal, shorter, is the answer (tried from the fixed one, then from the guess).
    if length is None and (fixed is None or fixed[0].b <= 0.0):
        free = None
        for seed in ([fixed[0]] if fixed is not None else []) + [init]:
            free = solve_mesh(ExtremalSystem(field, goal_n, None), seed, tol)
            if free is not None:
                break
        if free is not None and free[0].length <= limit * (1.0 + 1e-12):
            return finish_solution(free, scale, c, a, b, constrained=False, samples=samples)
        fixed = None if fixed is None or fixed[0].b < 0.0 else fixed
        if fixed is None and free is not None:   # the free extremal is too long: shorten it to the limit
            fixed = _continue_length(field, goal_n, free[0], limit, tol)
    if fixed is None:
        raise PlanningError(
            f"no Euler-Lagrange extremal of length {limit * scale:.9g} m was found from this guess "
            "(solve_bvp did not converge, also by continuation in length from the guess)", field=which)
    return finish_solution(fixed, scale, c, a, b, constrained=True, samples=samples)


def _solve_fixed(field: ExposureField, goal: np.ndarray, init: ExtremalMesh, limit: float,
                 tol: float) -> tuple[ExtremalMesh, object] | None:
    """The extremal of normalised length ``limit`` from the guess, else by continuation from its own length."""
    out = solve_mesh(ExtremalSystem(field, goal, limit), ExtremalMesh(init.t, init.y, limit, init.b), tol)
    if out is None and init.length > 1.0 + _STRAIGHT and abs(init.length - limit) > 1e-12 * limit:
        own = solve_mesh(ExtremalSystem(field, goal, init.length), init, tol)
        if own is not None:
            out = _continue_length(field, goal, own[0], limit, tol)
    return out


def finish_solution(out: tuple[ExtremalMesh, object], scale: float, c: float, a: np.ndarray, b: np.ndarray, *,
                    constrained: bool, samples: int) -> ExtremalSolution:
    """The solution in metres of a converged mesh (:func:`solve_mesh`'s result), for a problem from ``a``
    to ``b`` normalised by :func:`normalise` (``scale`` m, rate scale ``c``), sampled at ``samples`` + 1 points."""
    mesh, sol = out
    y = sol.sol(np.linspace(0.0, 1.0, samples + 1))
    return _finish(y[:2].T, y[2], scale, c, a, b, mesh.b, mesh.length, constrained, mesh.t.size,
                   float(np.max(sol.rms_residuals)))


def _finish(path_n: np.ndarray, psi: np.ndarray, scale: float, c: float, a: np.ndarray, b: np.ndarray,
            b_multiplier: float, length_n: float, constrained: bool, nodes: int, residual: float) -> ExtremalSolution:
    """Back to physical units, the end points exact; ``lambda = c tan(b)`` (infinite for the straight segment)."""
    path = a + scale * path_n
    path[0], path[-1] = a, b
    course = course_of_direction(np.cos(psi), np.sin(psi))
    multiplier = math.inf if b_multiplier >= math.pi / 2 else c * math.tan(b_multiplier)
    for arr in (path, course):
        arr.setflags(write=False)
    return ExtremalSolution(path=path, course=course, length=length_n * scale, multiplier=multiplier,
                            constrained=constrained, nodes=nodes, residual=residual)


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan_extremal(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
                  threats: Threat | Iterable[Threat] | None = None, *, guess: ArrayLike | None = None,
                  max_length: float | None = None, length: float | None = None, max_range: float | None = None,
                  tol: float = DEFAULT_TOLERANCE, samples: int = DEFAULT_SAMPLES) -> Plan:
    """A plan along the Euler-Lagrange extremal nearest ``guess`` (a local refinement of it).

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem, or the east/north start, m.
    goal, threats : optional
        The rest of the problem when ``start`` is a point.
    guess : array_like, shape (N, 2), optional
        Initial path from start to goal, m (e.g. another planner's ``plan.path``); default straight.
    max_length, length : float, optional
        Length constraints, m (see :func:`solve_extremal`).
    max_range : float, optional
        Not handled: a problem with a keep-in range is refused (use the direct method).
    tol, samples
        See :func:`solve_extremal`.

    Returns
    -------
    Plan
        ``method = "extremal"``; ``plan.cost`` is the exact exposure of ``plan.path``;
        ``plan.solution`` the :class:`ExtremalSolution`; ``details["lambda"]`` the multiplier of
        an imposed length.

    Raises
    ------
    PlanningError
        As :func:`solve_extremal`, and problems that are not well posed (a length below the
        distance); a ``max_range`` is not handled (use the direct method).
    """
    problem = as_problem(start, goal, threats, max_length=max_length, length=length, max_range=max_range)
    check_well_posed(problem, local=True)  # a local extremal from the guess: no global minimiser needed
    refusal = signature_refusal(problem, METHOD)
    if refusal is not None:
        raise PlanningError(refusal, field="signature")
    if problem.max_range is not None:
        raise PlanningError("the extremal planner does not handle max_range (a keep-in range); use the direct "
                            "method", field="max_range")
    sol = solve_extremal(problem.start, problem.goal, problem.threats, guess, length=problem.length,
                         max_length=problem.max_length, tol=tol, samples=samples)
    details = {"nodes": sol.nodes, "residual": sol.residual, "constrained": sol.constrained}
    if sol.constrained and math.isfinite(sol.multiplier):
        details["lambda"] = sol.multiplier
    return polyline_plan(sol.path, problem.threats, METHOD, course=sol.course,
                         length=sol.length if sol.constrained else None, details=details, solution=sol)
