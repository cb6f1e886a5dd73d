"""The direct method's objective: exposure, length and range constraints of a family, with exact gradients.

Every straight segment between the path's vertices is integrated in closed form
(:func:`~rosefly.guidance.exposure.segment_exposure_gradient`) and its gradient pulled back
through the family's map to the unknowns; the length and the keep-in constraints (every vertex
within ``max_range`` of every threat) likewise. SLSQP sees them as SciPy constraint dicts
(:func:`_constraints`), the objective normalised to about 1 (:func:`_scaled_objective`). A
signature-weighted problem (issue 23) integrates ``sigma(aspect) P / r**4`` by quadrature instead, with the
gradient of the quadrature sum (:mod:`.weighted_objective`); a problem over terrain (issue 24) the smooth
surrogate of the masked exposure (:meth:`rosefly.guidance.masking.TerrainMasking.smooth_exposure`).
"""

from __future__ import annotations

import math

import numpy as np

from ...exposure import segment_exposure_gradient
from .transcription import _Family, _Problem
from .weighted_objective import weighted_exposure_gradient

__all__: list[str] = []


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
        if self.problem.masking is not None:  # issue 24: the smooth masked exposure, in physical units
            cost, grad = self.problem.masking.smooth_exposure(self.problem.to_physical(p))
            grad = grad * self.problem.scale
        elif self.problem.signature is not None:  # issue 23: sigma(aspect) P / r**4 by quadrature (.weighted_objective)
            cost, grad = weighted_exposure_gradient(p, self.problem.threats, self.problem.heights,
                                                    self.problem.signature)
        else:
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


def _scaled_objective(problem: _Problem, family: _Family, x: np.ndarray) -> _Objective:
    """The family's objective normalised by its value at ``x`` (SLSQP's tolerances then relative)."""
    value = _Objective(problem, family, 1.0).fun(x)
    return _Objective(problem, family, value if math.isfinite(value) and 0.0 < value < 1e299 else 1.0)
