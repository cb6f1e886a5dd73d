"""Conversion factors between JSBSim's units and SI, used only at the JSBSim boundary, and standard gravity.

Multiply a value in the named unit by the factor to get SI.
"""

from __future__ import annotations

import math

__all__ = ["FOOT", "KNOT", "DEGREE", "GRAVITY"]

FOOT = 0.3048
"""m per ft (exact)."""
KNOT = 1852.0 / 3600.0
"""m/s per kt (exact)."""
DEGREE = math.pi / 180.0
"""rad per degree."""
GRAVITY = 9.80665
"""Standard gravity, m/s**2 (exact): the g of turn physics and of the standard atmosphere."""
