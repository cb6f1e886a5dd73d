"""Exposure of a polyline by Gauss-Legendre quadrature: a reference independent of guidance.exposure,
shared by the planner tests."""

import numpy as np

# 8-point Gauss-Legendre nodes and weights on [0, 1].
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
_NODES, _WEIGHTS = 0.5 * (_NODES + 1.0), 0.5 * _WEIGHTS


def quadrature_exposure(path, threats) -> float:
    """Exposure of a polyline by 8-point Gauss-Legendre quadrature on every segment."""
    path = np.asarray(path, dtype=float)
    a, b = path[:-1], path[1:]
    points = a[:, None, :] + _NODES[None, :, None] * (b - a)[:, None, :]
    lengths = np.hypot(*(b - a).T)
    total = 0.0
    for t in threats:
        r2 = np.sum((points - t.position) ** 2, axis=-1)
        total += float(np.sum(lengths * np.sum(_WEIGHTS * t.power / r2 ** (t.exponent // 2), axis=1)))
    return total
