"""What the pictures and the replay draw over a flight, computed from its log: no drawing library.

The ground rings where a threat's exposure rate equals a multiple of a vehicle's planned mean
rate (``plan.cost / plan.length``), and the planned cumulative exposure at the arc lengths a
vehicle flew. :mod:`.pictures` (matplotlib) and :mod:`.replay` (Rerun) both use them, so drawing
a PNG never loads Rerun and a replay never loads matplotlib.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..logs.reader import PlanRecord, ThreatRecord

__all__ = ["RING_RATE_FACTORS", "equal_rate_range", "threat_rings", "planned_exposure_at"]

RING_RATE_FACTORS = (1.0, 10.0)
"""Rings are drawn where a threat's rate is these multiples of the planned mean rate."""

_RING_POINTS = 181


def equal_rate_range(power: float, exponent: int, rate: float) -> float:
    """Range at which a threat's exposure rate ``power / r**exponent`` equals ``rate``, m.

    Parameters
    ----------
    power : float
        Threat power (rate at unit range).
    exponent : int
        4 for a radar, 2 for a passive sensor.
    rate : float
        Exposure rate per m of path (> 0).

    Returns
    -------
    float
        ``(power / rate) ** (1 / exponent)``, m.
    """
    if not (math.isfinite(rate) and rate > 0.0):
        raise ValueError(f"rate must be a finite exposure rate > 0 per m, got {rate!r}")
    if not (math.isfinite(power) and power > 0.0) or exponent <= 0:
        raise ValueError(f"a threat needs power > 0 and exponent > 0, got power={power!r}, exponent={exponent!r}")
    return (power / rate) ** (1.0 / exponent)


def threat_rings(threat: ThreatRecord, plan: PlanRecord,
                 factors: Sequence[float] = RING_RATE_FACTORS) -> list[tuple[float, np.ndarray]]:
    """Ground rings around ``threat`` where its rate is ``factor * plan.cost / plan.length``.

    Returns
    -------
    list of (float, numpy.ndarray)
        Per factor the radius, m, and the closed ring as an (N, 3) ENU polyline at ground level
        (up = 0). Empty when the plan has no positive mean rate.
    """
    if not (plan.length > 0.0 and plan.cost > 0.0 and math.isfinite(plan.cost)):
        return []
    mean_rate = plan.cost / plan.length
    angle = np.linspace(0.0, 2.0 * math.pi, _RING_POINTS)
    rings = []
    for factor in factors:
        radius = equal_rate_range(threat.power, threat.exponent, factor * mean_rate)
        rings.append((radius, np.column_stack([threat.east + radius * np.sin(angle),
                                               threat.north + radius * np.cos(angle),
                                               np.zeros_like(angle)])))
    return rings


def planned_exposure_at(plan: PlanRecord, flown_arc_length: np.ndarray) -> np.ndarray:
    """Planned cumulative exposure at the flown arc lengths (clipped to the plan's ends)."""
    return np.interp(flown_arc_length, plan.arc_length, plan.cumulative_exposure)
