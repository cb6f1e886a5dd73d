"""The direct method's signature-weighted exposure and its analytic gradient with respect to the path's vertices.

With a signature (issue 23) the exposure rate of a radar is ``sigma(los_body) P / r**n`` (``n = 4``,
slant range ``r``, level unbanked flight with the heading along each segment), which depends on the
heading: Hebert's closed-form segment integrals (Eq. 3.1 integrated exactly,
:func:`~rosefly.guidance.exposure.segment_exposure_gradient`) no longer apply. Each segment ``a -> b``
is integrated by a composite Gauss-Legendre rule in the arc-length fraction ``t``:

``E = L sum_i w_i f(a + t_i (b - a), tau)``, ``L = |b - a|``, ``tau = (b - a) / L``,

with ``m`` equal pieces of :data:`NODES` nodes each, ``m = ceil(L / (kappa D))`` for ``D`` the segment's
closest slant distance to the radar and ``kappa`` the signature's smoothness (0.5 for a sphere, whose
``1 / r**4`` has its poles at ``D``; ``min / max`` semi-axis for an ellipsoid, whose ``sigma`` has its
poles about that fraction of ``D`` from the point of closest approach; 0.05 otherwise). A piece then
spans at most half the distance to the nearest complex singularity and its relative error is below
``(2 + sqrt 5)**(-2 NODES)``, ~1e-10 (a plan's 2048 samples leave ``m = 1`` almost everywhere). ``m`` is
piecewise constant in the unknowns: where it steps the objective jumps by the quadrature error.

The gradient is that of the quadrature sum itself, exact (no finite differences) for
:class:`~rosefly.guidance.signature.SphereRCS` and :class:`~rosefly.guidance.signature.EllipsoidRCS`:
with ``d`` the radar relative to the aircraft in body axes, ``d = (tau . D, tau_N D_E - tau_E D_N, h)``
for ``D`` the planar offset radar minus aircraft and ``h = altitude - up``,

``dE/db = tau F + L sum w_i t_i grad_p f_i + (I - tau tau^T) G``,
``dE/da = -tau F + L sum w_i (1 - t_i) grad_p f_i - (I - tau tau^T) G``,

``F = sum w_i f_i``, ``G = sum w_i df_i/dtau``, with ``df/dtau`` through ``sigma``'s dependence on the
heading and ``grad_p f`` through its dependence on the position and through ``r``. For any other
signature the gradient of ``sigma`` with respect to the line of sight is a central difference
(:func:`_rcs_gradient_central`, relative step :data:`_CENTRAL_STEP`): a table's log-bilinear
interpolant has kinks, at which no derivative exists anyway. Passive sensors are not weighted by
``sigma`` (they see no echo): their rate is ``P / r**2`` at slant range.
"""

from __future__ import annotations

import math

import numpy as np

from ...signature import EllipsoidRCS, Signature, SphereRCS
from ...threats import Threat

__all__: list[str] = []

NODES = 8
_GL_X, _GL_W = np.polynomial.legendre.leggauss(NODES)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W  # on [0, 1]
_MAX_PIECES = 256
_CENTRAL_STEP = 1e-6


def _smoothness(signature: Signature) -> float:
    if isinstance(signature, SphereRCS):
        return 0.5
    if isinstance(signature, EllipsoidRCS):
        return min(signature.semi_axes) / max(signature.semi_axes)
    return 0.05


def _rcs_gradient_central(signature: Signature, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sigma(d)`` and its gradient with respect to the (unnormalised) body vector ``d`` by central
    differences of relative step :data:`_CENTRAL_STEP` (for signatures without an analytic gradient)."""
    sigma = signature.rcs(d)
    step = _CENTRAL_STEP * np.linalg.norm(d, axis=-1, keepdims=True)
    grad = np.empty_like(d)
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        grad[..., j] = (signature.rcs(d + step * e) - signature.rcs(d - step * e)) / (2.0 * step[..., 0])
    return sigma, grad


def rcs_and_gradient(signature: Signature, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sigma`` (m^2) along body vectors ``d`` (shape (..., 3), any length) and ``d sigma / d d`` (m^2 per m)."""
    if isinstance(signature, SphereRCS):
        return signature.rcs(d), np.zeros_like(d)
    if isinstance(signature, EllipsoidRCS):
        axes2 = np.asarray(signature.semi_axes) ** 2
        d2 = np.sum(d * d, axis=-1, keepdims=True)
        q = np.sum(axes2 * d * d, axis=-1, keepdims=True) / d2  # a^2 u^2 + b^2 v^2 + c^2 w^2
        sigma = math.pi * float(np.prod(axes2)) / q ** 2
        dq = 2.0 * (axes2 * d - q * d) / d2
        return sigma[..., 0], -2.0 * sigma / q * dq
    return _rcs_gradient_central(signature, d)


def _nodes(length: np.ndarray, closest: np.ndarray, kappa: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Composite rule per segment: owner segment, fraction ``t`` and weight of every node."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(length > 0.0, length / (kappa * closest), 1.0)
    pieces = np.clip(np.ceil(np.nan_to_num(ratio, nan=1.0, posinf=_MAX_PIECES)), 1, _MAX_PIECES).astype(int)
    owner = np.repeat(np.arange(length.size), pieces)
    j = np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    m = pieces[owner][:, None]
    t = (j[:, None] + _GL_X) / m
    w = np.broadcast_to(_GL_W, t.shape) / m
    return np.repeat(owner, NODES), t.ravel(), w.ravel()


def _threat_terms(a: np.ndarray, b: np.ndarray, threat: Threat, height: float,
                  signature: Signature) -> tuple[float, np.ndarray, np.ndarray]:
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    tau = d / np.where(length > 0.0, length, 1.0)[:, None]
    rel = a - threat.position
    along = np.clip(-np.sum(rel * tau, axis=1), 0.0, length)  # closest point's arc length from a
    ground = rel + along[:, None] * tau
    closest = np.sqrt(np.sum(ground * ground, axis=1) + height * height)
    kappa = _smoothness(signature) if threat.exponent == 4 else 0.5
    owner, t, w = _nodes(length, closest, kappa)
    tk, lk = tau[owner], length[owner]
    offset = -(rel[owner] + t[:, None] * d[owner])  # radar minus aircraft, planar
    right = np.stack([tk[:, 1], -tk[:, 0]], axis=1)
    n = threat.exponent
    r2 = np.sum(offset * offset, axis=1) + height * height
    inv = r2 ** (-n / 2)
    if n == 4:
        body = np.stack([np.sum(tk * offset, axis=1), np.sum(right * offset, axis=1), np.full(t.size, height)],
                        axis=1)
        sigma, g = rcs_and_gradient(signature, body)
    else:  # a passive sensor sees no echo: not weighted by sigma
        sigma, g = np.ones(t.size), np.zeros((t.size, 3))
    f = threat.power * sigma * inv
    # d f / d offset (tau fixed) and d f / d tau (offset fixed)
    d_offset = threat.power * (inv[:, None] * (g[:, :1] * tk + g[:, 1:2] * right)
                               - (n * sigma * inv / r2)[:, None] * offset)
    swapped = np.stack([-offset[:, 1], offset[:, 0]], axis=1)
    d_tau = threat.power * inv[:, None] * (g[:, :1] * offset + g[:, 1:2] * swapped)
    grad_p = -d_offset
    k = a.shape[0]
    F = np.bincount(owner, w * f, minlength=k)
    G = np.stack([np.bincount(owner, w * d_tau[:, j], minlength=k) for j in range(2)], axis=1)
    Gb = np.stack([np.bincount(owner, w * t * lk * grad_p[:, j], minlength=k) for j in range(2)], axis=1)
    Ga = np.stack([np.bincount(owner, w * (1.0 - t) * lk * grad_p[:, j], minlength=k) for j in range(2)], axis=1)
    G_perp = G - np.sum(G * tau, axis=1)[:, None] * tau
    has = (length > 0.0)[:, None]
    d_end = np.where(has, tau * F[:, None] + Gb + G_perp, 0.0)
    d_start = np.where(has, -tau * F[:, None] + Ga - G_perp, 0.0)
    return float(np.sum(length * F)), d_start, d_end


def weighted_exposure_gradient(points: np.ndarray, threats: tuple[Threat, ...], heights: tuple[float, ...],
                               signature: Signature) -> tuple[float, np.ndarray]:
    """Signature-weighted exposure of the polyline ``points`` (shape (M + 1, 2)) and its gradient with respect
    to the vertices, shape (M + 1, 2); ``heights[j]`` is the flight height above ``threats[j]`` (any
    consistent length unit: the direct method's normalised one)."""
    cost, grad = 0.0, np.zeros_like(points)
    for threat, height in zip(threats, heights):
        value, d_start, d_end = _threat_terms(points[:-1], points[1:], threat, height, signature)
        cost += value
        grad[:-1] += d_start
        grad[1:] += d_end
    return cost, grad
