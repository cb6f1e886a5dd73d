"""Turn performance limits an aircraft offers to guidance."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .units import GRAVITY

__all__ = ["TurnLimits", "turn_limits"]


@dataclass(frozen=True)
class TurnLimits:
    """Level coordinated-turn limits at one true airspeed, relative to the air mass.

    Attributes
    ----------
    max_turn_rate : float
        ``g tan(max_bank) / V``, rad/s.
    min_turn_radius : float
        ``V**2 / (g tan(max_bank))``, m.
    max_bank : float
        Bank limit, rad.
    airspeed : float
        True airspeed ``V`` the limits are for, m/s.
    """

    max_turn_rate: float
    min_turn_radius: float
    max_bank: float
    airspeed: float


def turn_limits(airspeed: float, max_bank: float) -> TurnLimits:
    """Turn limits of a level coordinated turn.

    Parameters
    ----------
    airspeed : float
        True airspeed, m/s (> 0).
    max_bank : float
        Bank limit, rad (0 < max_bank < pi/2).
    """
    if not (math.isfinite(airspeed) and airspeed > 0.0):
        raise ValueError(f"airspeed must be finite and > 0 m/s, got {airspeed!r}")
    if not (math.isfinite(max_bank) and 0.0 < max_bank < math.pi / 2):
        raise ValueError(f"max_bank must be within (0, pi/2) rad, got {max_bank!r}")
    lateral = GRAVITY * math.tan(max_bank)  # horizontal acceleration at the bank limit, m/s**2
    return TurnLimits(max_turn_rate=lateral / airspeed, min_turn_radius=airspeed**2 / lateral,
                      max_bank=max_bank, airspeed=airspeed)
