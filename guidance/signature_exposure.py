"""Signature-weighted exposure of polylines: the independent evaluator of issue 23's planning problem.

A radar sees the echo of the aircraft's cross-section ``sigma`` (m^2), which depends on the aspect
the aircraft shows it (:mod:`rosefly.guidance.signature`). The signature-weighted exposure of a path is

``J = integral sigma(los_body) P / r**4 ds``

with ``r`` the **slant** range from the aircraft, flying at height ``altitude`` (m, the frame of the
threats' ``up``), to the radar: ``r = sqrt(ground**2 + (altitude - up)**2)``. The plan assumes level,
unbanked flight (pitch = bank = 0) with the heading along each straight segment, so on a segment
the heading is constant and the line of sight in body axes
(:func:`~rosefly.guidance.signature.line_of_sight_body`) turns smoothly as the aircraft passes the
radar. Hebert's exposure (Eq. 3.1) is the isotropic planar case: ``SphereRCS(1.0)`` with ``altitude``
equal to the radar's ``up`` gives exactly :func:`rosefly.guidance.exposure.path_exposure`.

A **passive sensor** (rate ``P / r**2``, Eq. 4.1) receives the aircraft's own emissions, not an echo
of the radar's: it is *not* weighted by ``sigma``; with a signature given it is still evaluated at
the slant range, ``integral P / r**2 ds``, in closed form.

Quadrature
----------
On a segment with along-track coordinate ``u`` measured from the point of closest approach to the
radar, lateral offset ``l`` (radar to the right positive) and height ``h = altitude - up``, let
``D = sqrt(l**2 + h**2)`` and ``u = D tan(phi)``. Then ``ds / r**4 = cos(phi)**2 dphi / D**3`` and the
body-axis line of sight is ``(-sin(phi), cos(phi) l / D, cos(phi) h / D)``: the integrand in ``phi``
is ``sigma(phi) cos(phi)**2 P / D**3``, bounded and smooth on ``phi`` in (-pi/2, pi/2) whatever the
segment's length or its distance from the radar. It is integrated by :data:`NODES`-point
Gauss-Legendre quadrature on panels of ``phi`` no wider than

* :data:`PANEL` (1 deg) for any signature;
* for an :class:`~rosefly.guidance.signature.EllipsoidRCS` also ``min(a, b, c) / max(a, b, c)`` rad:
  the poles of ``sigma(phi)`` in the complex plane lie about that far from the real axis (for
  broadside ``q = a**2 sin(phi)**2 + B cos(phi)**2``, zero at ``tan(phi) = +-i sqrt(B) / a``), so
  every panel's Bernstein ellipse parameter is at least ``2 + sqrt(5)`` and the relative error of a
  panel below ``(2 + sqrt 5)**(-2 NODES)``, 3e-13 (the sphere's ``cos**2`` is integrated exactly);
* for a :class:`~rosefly.guidance.signature.TabulatedRCS` the panels are also split at every
  ``phi`` where the line of sight crosses a grid azimuth or elevation (closed forms: ``tan(phi) =
  -(l / D) cot(az)`` and ``tan(phi)**2 = (h / D)**2 / tan(el)**2 - (l / D)**2``), so that each panel
  sees one cell of the log-bilinear interpolant, analytic inside it, and the quadrature converges
  as for a smooth integrand (measured against a brute-force trapezoid in the tests: 1e-9 relative).

A segment on the line through a radar at its own height (``D = 0``, possible only for
``altitude == up``) sees a constant line of sight (the nose towards the radar, the tail past it):
its exposure is ``sigma`` there times the planar radial integral, infinite through the radar.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike

from .signature import EllipsoidRCS, Signature, SphereRCS, TabulatedRCS
from .threats import Threat, as_path, threat_list

__all__ = ["signature_segment_exposures", "signature_path_exposure", "signature_cumulative_exposure",
           "direction_averaged_rcs", "NODES", "PANEL"]

NODES = 10
"""Gauss-Legendre nodes per panel of line-of-sight angle."""

PANEL = math.radians(1.0)
"""Widest panel of the line-of-sight angle ``phi`` (rad) for any signature."""

_GL_X, _GL_W = np.polynomial.legendre.leggauss(NODES)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W  # on [0, 1]


def _check_altitude(altitude: object, threats: Iterable[Threat]) -> float:
    try:
        height = float(altitude)
    except (TypeError, ValueError):
        height = math.nan
    if isinstance(altitude, bool) or not math.isfinite(height):
        raise ValueError(f"altitude must be a finite height in m (the frame of the threats' up), got {altitude!r}")
    for j, t in enumerate(threats):
        if height < t.up:
            raise ValueError(f"altitude = {height:g} m is below the {t.label} threats[{j}] at up = {t.up:g} m: the "
                             "evaluator assumes level flight at or above every threat")
    return height


def _panel_width(signature: Signature) -> float:
    if isinstance(signature, EllipsoidRCS):
        return min(PANEL, min(signature.semi_axes) / max(signature.semi_axes))
    return PANEL


def _table_breaks(signature: TabulatedRCS, cy: float, cz: float) -> np.ndarray:
    """Angles ``phi`` (rad, in (-pi/2, pi/2)) where the line of sight crosses a grid line of the table."""
    az = np.radians(np.asarray(signature.azimuth_deg, dtype=float))
    az = np.concatenate([az, [math.pi]])
    s = np.sin(az)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = [np.arctan(-cy * np.cos(az[np.abs(s) > 1e-15]) / s[np.abs(s) > 1e-15])]
        el = np.radians(np.asarray(signature.elevation_deg, dtype=float))
        el = el[(np.abs(el) > 1e-15) & (np.abs(el) < math.pi / 2 - 1e-15)]
        t2 = cz**2 / np.tan(el) ** 2 - cy**2
        root = np.arctan(np.sqrt(t2[t2 >= 0.0]))
    out += [root, -root]
    return np.concatenate(out)


def _radial(u0: np.ndarray, u1: np.ndarray, n: int) -> np.ndarray:
    """``integral du / |u|**n`` from ``u0`` to ``u1`` on a line through the threat; inf if it crosses or touches it."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        value = np.abs(np.abs(u0) ** (1 - n) - np.abs(u1) ** (1 - n)) / (n - 1)
    return np.where((u0 < 0.0) & (u1 > 0.0) | (u0 == 0.0) | (u1 == 0.0), np.inf, value)


def _radar_segments(a: np.ndarray, b: np.ndarray, threat: Threat, signature: Signature,
                    height: float) -> np.ndarray:
    """``integral sigma P / r**4 ds`` over each segment ``a -> b`` (east/north m, shape (K, 2))."""
    rel_a = a - threat.position
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    has = length > 0.0
    tau = d / np.where(has, length, 1.0)[:, None]
    u0 = np.sum(rel_a * tau, axis=1)  # along-track coordinate of the aircraft from the closest point
    u1 = u0 + length
    # radar relative to the aircraft: -rel; its body y (right) component is tau_N dE - tau_E dN
    lateral = -(tau[:, 1] * rel_a[:, 0] - tau[:, 0] * rel_a[:, 1])
    dist = np.hypot(lateral, height)
    out = np.zeros(a.shape[0])
    degenerate = has & (dist <= 1e-12 * np.maximum(np.abs(u0), np.abs(u1)))
    if np.any(degenerate):  # on the line through a radar at its own height: constant aspect
        nose = np.where(0.5 * (u0 + u1)[degenerate] < 0.0, 1.0, -1.0)
        los = np.stack([nose, np.zeros_like(nose), np.zeros_like(nose)], axis=1)
        out[degenerate] = signature.rcs(los) * threat.power * _radial(u0[degenerate], u1[degenerate], 4)
    regular = has & ~degenerate
    if not np.any(regular):
        return out
    idx = np.flatnonzero(regular)
    D, cy, cz = dist[idx], lateral[idx] / dist[idx], height / dist[idx]
    phi0, phi1 = np.arctan2(u0[idx], D), np.arctan2(u1[idx], D)
    width = _panel_width(signature)
    if isinstance(signature, TabulatedRCS):
        lefts, rights, owner = [], [], []
        for k in range(idx.size):
            n = max(1, math.ceil((phi1[k] - phi0[k]) / width))
            edges = np.linspace(phi0[k], phi1[k], n + 1)
            breaks = _table_breaks(signature, float(cy[k]), float(cz[k]))
            breaks = breaks[(breaks > phi0[k]) & (breaks < phi1[k])]
            edges = np.unique(np.concatenate([edges, breaks]))
            lefts.append(edges[:-1])
            rights.append(edges[1:])
            owner.append(np.full(edges.size - 1, k))
        left, right, seg = np.concatenate(lefts), np.concatenate(rights), np.concatenate(owner)
    else:
        counts = np.maximum(1, np.ceil((phi1 - phi0) / width).astype(int))
        seg = np.repeat(np.arange(idx.size), counts)
        j = np.arange(seg.size) - np.repeat(np.cumsum(counts) - counts, counts)
        step = (phi1 - phi0)[seg] / counts[seg]
        left = phi0[seg] + j * step
        right = left + step
    phi = left[:, None] + (right - left)[:, None] * _GL_X  # (panels, NODES)
    c, s = np.cos(phi), np.sin(phi)
    los = np.stack([-s, c * cy[seg][:, None], c * cz[seg][:, None]], axis=-1)
    sigma = signature.rcs(los)
    panel = (right - left) * np.sum(_GL_W * sigma * c * c, axis=1)
    values = np.bincount(seg, weights=panel, minlength=idx.size)
    out[idx] = threat.power * values / D**3
    return out


def _passive_segments(a: np.ndarray, b: np.ndarray, threat: Threat, height: float) -> np.ndarray:
    """``integral P / r**2 ds`` at slant range (closed form; a passive sensor sees no echo, no sigma)."""
    rel_a = a - threat.position
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    has = length > 0.0
    tau = d / np.where(has, length, 1.0)[:, None]
    u0 = np.sum(rel_a * tau, axis=1)
    lateral = tau[:, 1] * rel_a[:, 0] - tau[:, 0] * rel_a[:, 1]
    dist = np.hypot(lateral, height)
    radial = has & (dist <= 1e-12 * np.maximum(np.abs(u0), np.abs(u0 + length)))
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.where(radial, _radial(u0, u0 + length, 2),
                         (np.arctan2(u0 + length, dist) - np.arctan2(u0, dist)) / dist)
    return threat.power * np.where(has, value, 0.0)


def signature_segment_exposures(path: ArrayLike, threats: Threat | Iterable[Threat], signature: Signature,
                                altitude: float) -> np.ndarray:
    """Signature-weighted exposure of each segment of a polyline, summed over the threats, shape (N-1,).

    Parameters
    ----------
    path : array_like, shape (N, 2)
        East/north vertices, m.
    threats : Threat or iterable of Threat
        Radars are weighted by ``sigma``; passive sensors are not (see the module notes).
    signature : Signature
        The aircraft's cross-section by body-axis line of sight, m^2.
    altitude : float
        Flight height, m, at or above every threat's ``up``.

    Returns
    -------
    numpy.ndarray, shape (N-1,)
        ``integral sigma P / r**4 ds`` (m^-1 for a radar of power 1 and sigma in m^2) plus
        ``integral P / r**2 ds`` of the passive sensors, per segment.
    """
    p = as_path(path)
    items = threat_list(threats)
    if not isinstance(signature, Signature):
        raise TypeError(f"signature must be a Signature (with .rcs(los_body)), got {type(signature).__name__}")
    height = _check_altitude(altitude, items)
    total = np.zeros(p.shape[0] - 1)
    for t in items:
        if t.exponent == 4:
            total = total + _radar_segments(p[:-1], p[1:], t, signature, height - t.up)
        else:
            total = total + _passive_segments(p[:-1], p[1:], t, height - t.up)
    return total


def signature_path_exposure(path: ArrayLike, threats: Threat | Iterable[Threat], signature: Signature,
                            altitude: float) -> float:
    """Signature-weighted exposure of a polyline (see :func:`signature_segment_exposures`)."""
    return float(np.sum(signature_segment_exposures(path, threats, signature, altitude)))


def signature_cumulative_exposure(path: ArrayLike, threats: Threat | Iterable[Threat], signature: Signature,
                                  altitude: float) -> np.ndarray:
    """Signature-weighted exposure from the first vertex to each vertex, shape (N,), starting at 0."""
    return np.concatenate([[0.0], np.cumsum(signature_segment_exposures(path, threats, signature, altitude))])


def direction_averaged_rcs(signature: Signature, height: float, ground: np.ndarray, headings: int = 36) -> np.ndarray:
    """``sigma`` seen by a radar at ground ranges ``ground`` (m) and depth ``height`` (m) below level flight,
    averaged over ``headings`` equally spaced headings, m^2, shape of ``ground``.

    A grid planner's cost field must not depend on direction (the eikonal equation of
    :mod:`rosefly.guidance.planners.global_planner` is isotropic): it takes this average as its guide and
    leaves the true, heading-dependent objective to the direct method's refinement.
    """
    if isinstance(signature, SphereRCS):
        return np.full(np.shape(ground), float(signature.area))
    g = np.asarray(ground, dtype=float)
    psi = 2.0 * math.pi * (np.arange(headings) + 0.5) / headings
    # the radar straight ahead of a point at ground range g, for an aircraft at heading psi relative to it
    los = np.stack(np.broadcast_arrays(g[..., None] * np.cos(psi), g[..., None] * np.sin(psi),
                                       np.full(g.shape + (1,), float(height))), axis=-1)
    los = np.where(np.linalg.norm(los, axis=-1, keepdims=True) > 0.0, los, np.array([0.0, 0.0, 1.0]))
    return np.mean(signature.rcs(los), axis=-1)
