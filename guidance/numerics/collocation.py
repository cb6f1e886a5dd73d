"""Chebyshev collocation, Newton's method and continuation for boundary-value problems on [0, 1].

A problem is written in integral form on Chebyshev-Lobatto nodes ``t_j = (1 - cos(pi j / n)) / 2``
(spectral integration matrix, Clenshaw-Curtis weights), its unknowns a vector ``z`` that holds
``fields`` functions sampled at the nodes followed by scalars. A :class:`CollocationSystem` gives
the residual and Jacobian of its equations; the last equation *closes* the system, ``f(z) =
param`` for a closing function named by a string (e.g. a length, or one unknown fixed), so that
``dz/d(param)`` is one back-substitution with the factorised Jacobian. On that:

* :func:`solve`: Newton's method with step halving that keeps ``z`` admissible;
* :func:`refine`: double the nodes until the Chebyshev tail of the node values is small;
* :func:`switch`: the same solution closed by another equation;
* :func:`continue_to`: natural-parameter continuation with tangent predictors, step doubling and
  halving, and finer grids when a step fails on a coarse one.

The constrained planner (:mod:`rosefly.guidance.planners.constrained`) solves its Euler-Lagrange problem with it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

import numpy as np
from numpy.polynomial import chebyshev as cheb
from scipy.fft import dct
from scipy.linalg import lu_factor, lu_solve

from ..errors import PlanningError

__all__ = ["ChebyshevGrid", "chebyshev_grid", "chebyshev_coefficients", "resample", "CollocationSystem",
           "Point", "Settings", "solve", "tangent", "tail", "refine", "finer", "switch", "continue_to"]


@dataclass(frozen=True)
class ChebyshevGrid:
    """Chebyshev-Lobatto nodes on [0, 1] and what integrates on them.

    Attributes
    ----------
    n : int
        Degree: ``n + 1`` nodes.
    t : numpy.ndarray, shape (n + 1,)
        Nodes ``(1 - cos(pi j / n)) / 2``, from 0 to 1.
    integral : numpy.ndarray, shape (n + 1, n + 1)
        ``(integral @ f)_i = int_0^t_i f dt`` for ``f`` sampled at the nodes.
    weights : numpy.ndarray, shape (n + 1,)
        ``weights @ f = int_0^1 f dt`` (Clenshaw-Curtis): the last row of ``integral``.
    """

    n: int
    t: np.ndarray
    integral: np.ndarray
    weights: np.ndarray


@lru_cache(maxsize=16)
def chebyshev_grid(n: int) -> ChebyshevGrid:
    """The grid of degree ``n`` (cached; its arrays are read-only)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    coeffs = chebyshev_coefficients(np.eye(n + 1))        # column j: coefficients of e_j
    antider = cheb.chebint(coeffs, lbnd=1.0, axis=0)      # int_1^x in x; t = (1 - x) / 2
    integral = -0.5 * cheb.chebval(x, antider).T
    integral[0] = 0.0
    weights = integral[-1].copy()
    t = (1.0 - x) / 2.0
    for a in (t, integral, weights):
        a.setflags(write=False)
    return ChebyshevGrid(n=n, t=t, integral=integral, weights=weights)


def chebyshev_coefficients(values: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients (in ``x = 1 - 2 t``) of values at the Lobatto nodes (DCT-I, along axis 0)."""
    n = values.shape[0] - 1
    a = dct(values, type=1, axis=0) / n
    a[0] /= 2.0
    a[-1] /= 2.0
    return a


def resample(values: np.ndarray, n: int) -> np.ndarray:
    """Values at the ``n + 1`` Lobatto nodes of the interpolant through ``values``."""
    return cheb.chebval(1.0 - 2.0 * chebyshev_grid(n).t, chebyshev_coefficients(values))


class CollocationSystem(Protocol):
    """A family of collocation equations ``F(z) = 0`` closed by ``closing(z) = param``.

    Attributes
    ----------
    name : str
        What the messages of failures call the solver (e.g. ``"constrained planner"``).
    fields : int
        How many functions ``z`` holds at the nodes (first, one after another); the scalar
        unknowns follow.
    """

    name: str
    fields: int

    def equations(self, grid: ChebyshevGrid, z: np.ndarray, closing: str, target: float
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Residual and Jacobian at ``z``; the last row is ``closing(z) - target``."""
        ...

    def admissible(self, grid: ChebyshevGrid, z: np.ndarray) -> bool:
        """Whether ``z`` lies where the equations are defined (Newton's steps are halved until it does)."""
        ...

    def step_scale(self, z: np.ndarray) -> float:
        """What a Newton step is measured against: converged when ``max|step| / step_scale(z) < tol``."""
        ...

    def closing_value(self, grid: ChebyshevGrid, z: np.ndarray, closing: str) -> float:
        """The value of the closing function ``closing`` at ``z``."""
        ...


@dataclass(frozen=True)
class Settings:
    """Tolerances and sizes of the solvers.

    Attributes
    ----------
    max_nodes : int
        Largest degree of a grid.
    coarse_tail : float
        Chebyshev tail above which a continuation step moves to a finer grid.
    tail_tol : float
        Chebyshev tail :func:`refine` goes down to by default.
    newton_tol : float
        Relative Newton step of final solutions.
    continue_tol : float
        Relative Newton step of solutions on the way.
    newton_iterations : int
        Newton steps before giving up.
    """

    max_nodes: int = 512
    coarse_tail: float = 1e-7
    tail_tol: float = 1e-10
    newton_tol: float = 1e-13
    continue_tol: float = 1e-10
    newton_iterations: int = 30


@dataclass(frozen=True)
class Point:
    """A converged solution: its grid, unknowns, factorised Jacobian and closing equation.

    Attributes
    ----------
    grid : ChebyshevGrid
    z : numpy.ndarray
        The unknowns (node values of each field, then the scalars).
    lu : tuple
        LU factors of the Jacobian at ``z`` (for tangents).
    closing : str
        The closing equation's name.
    param : float
        Its value.
    """

    grid: ChebyshevGrid
    z: np.ndarray
    lu: tuple
    closing: str
    param: float


def _newton(system: CollocationSystem, grid: ChebyshevGrid, z: np.ndarray, closing: str, target: float,
            tol: float, iterations: int) -> tuple[np.ndarray, tuple] | None:
    """Newton's method with step halving that keeps ``z`` admissible; None if it fails.

    Converged when a full step is below ``tol`` (relative), or below 1e3 ``tol`` and no longer
    shrinking (round-off of the collocation sums).
    """
    previous = math.inf
    for _ in range(iterations):
        res, jac = system.equations(grid, z, closing, target)
        if not np.all(np.isfinite(res)):
            return None
        try:
            lu = lu_factor(jac, check_finite=False)
            step = lu_solve(lu, -res, check_finite=False)
        except (ValueError, np.linalg.LinAlgError):
            return None
        if not np.all(np.isfinite(step)):
            return None
        t = 1.0
        while not system.admissible(grid, z + t * step):
            t *= 0.5
            if t < 1e-6:
                return None
        z = z + t * step
        size = float(np.max(np.abs(step))) / system.step_scale(z)
        if t == 1.0 and (size < tol or (size < 1e3 * tol and size > 0.25 * previous)):
            res, jac = system.equations(grid, z, closing, target)
            return z, lu_factor(jac, check_finite=False)
        previous = size if t == 1.0 else math.inf
    return None


def solve(system: CollocationSystem, grid: ChebyshevGrid, z: np.ndarray, closing: str, target: float,
          tol: float, settings: Settings = Settings()) -> Point | None:
    """The solution closed by ``closing = target`` from the guess ``z``, or None when Newton fails.

    Parameters
    ----------
    system : CollocationSystem
    grid : ChebyshevGrid
    z : numpy.ndarray
        Initial guess.
    closing : str
        Closing equation.
    target : float
        Its value.
    tol : float
        Relative Newton step at convergence.
    settings : Settings
    """
    out = _newton(system, grid, z, closing, target, tol, settings.newton_iterations)
    if out is None:
        return None
    z, lu = out
    return Point(grid=grid, z=z, lu=lu, closing=closing, param=target)


def tangent(point: Point) -> np.ndarray:
    """``dz/d(param)`` along the family at ``point`` (the closing equation is ``f(z) - param = 0``)."""
    e = np.zeros(point.z.size)
    e[-1] = 1.0
    return lu_solve(point.lu, e, check_finite=False)


def tail(system: CollocationSystem, point: Point) -> float:
    """Largest of the last four Chebyshev coefficients of the node values (truncation error estimate)."""
    m = point.grid.n + 1
    return max(float(np.max(np.abs(chebyshev_coefficients(point.z[f * m:(f + 1) * m])[-4:])))
               for f in range(system.fields))


def finer(system: CollocationSystem, point: Point, tol: float, settings: Settings = Settings()) -> Point | None:
    """The same solution on the grid of twice the degree (at most ``settings.max_nodes``); None if Newton fails."""
    n, m = min(2 * point.grid.n, settings.max_nodes), point.grid.n + 1
    fields = [resample(point.z[f * m:(f + 1) * m], n) for f in range(system.fields)]
    z = np.concatenate([*fields, point.z[system.fields * m:]])
    return solve(system, chebyshev_grid(n), z, point.closing, point.param, tol, settings)


def refine(system: CollocationSystem, point: Point, tol: float | None = None, newton_tol: float | None = None,
           settings: Settings = Settings()) -> Point:
    """Double the degree until the Chebyshev tail is below ``tol``, then polish with ``newton_tol``.

    ``tol`` and ``newton_tol`` default to ``settings.tail_tol`` and ``settings.newton_tol``.
    """
    tol = settings.tail_tol if tol is None else tol
    newton_tol = settings.newton_tol if newton_tol is None else newton_tol
    while tail(system, point) > tol and point.grid.n < settings.max_nodes:
        better = finer(system, point, newton_tol, settings)
        if better is None:
            break
        point = better
    polished = solve(system, point.grid, point.z, point.closing, point.param, newton_tol, settings)
    return point if polished is None else polished


def switch(system: CollocationSystem, point: Point, closing: str, settings: Settings = Settings()) -> Point:
    """The same solution closed by the equation ``closing`` instead.

    Raises
    ------
    PlanningError
        Newton's method failed.
    """
    if closing == point.closing:
        return point
    value = system.closing_value(point.grid, point.z, closing)
    out = solve(system, point.grid, point.z, closing, value, settings.continue_tol, settings)
    if out is None:
        raise PlanningError(f"{system.name}: Newton's method failed when switching the continuation parameter")
    return out


def continue_to(system: CollocationSystem, point: Point, closing: str, target: float, *,
                stop: Callable[[Point], bool] | None = None, settings: Settings = Settings()) -> Point:
    """Continue the family from ``point`` to ``closing = target`` with tangent predictors.

    Steps double after a success and halve after a failure; a failed step on a grid whose tail
    is above ``settings.coarse_tail`` retries on a finer grid, and solutions on the way are
    refined to that tail.

    Parameters
    ----------
    system : CollocationSystem
    point : Point
        Where to start (switched to ``closing`` first).
    closing : str
    target : float
    stop : callable, optional
        ``stop(point) -> bool``: return the first solution on the way for which it is True.
    settings : Settings

    Raises
    ------
    PlanningError
        The step fell below 1e-10 of the parameter (the continuation stalled).
    """
    point = switch(system, point, closing, settings)
    step = target - point.param
    while point.param != target:
        remaining = target - point.param
        if abs(step) >= abs(remaining) or step * remaining < 0.0:
            step = remaining
        value = point.param + step if abs(step) < abs(remaining) else target
        guess = point.z + step * tangent(point)
        if not system.admissible(point.grid, guess):
            guess = point.z
        nxt = solve(system, point.grid, guess, closing, value, settings.continue_tol, settings)
        if nxt is None and point.grid.n < settings.max_nodes and tail(system, point) > settings.coarse_tail:
            better = finer(system, point, settings.continue_tol, settings)
            if better is not None:
                point = better
                continue
        if nxt is None:
            step *= 0.5
            if abs(step) < 1e-10 * (1.0 + abs(point.param)):
                raise PlanningError(
                    f"{system.name}: continuation stalled at {closing} = {point.param:.9g} "
                    f"(scaled) on the way to {target:.9g} with {point.grid.n} collocation nodes")
            continue
        point = nxt
        if tail(system, point) > settings.coarse_tail and point.grid.n < settings.max_nodes:
            point = refine(system, point, settings.coarse_tail, settings.continue_tol, settings)
        if stop is not None and stop(point):
            return point
        step *= 2.0
    return point
