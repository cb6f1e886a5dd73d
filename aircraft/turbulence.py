"""Atmospheric turbulence in JSBSim's own model (FGWinds), seeded through JSBSim's generator.

JSBSim carries the Dryden (``"milspec"``) and Tustin-discretised Dryden (``"tustin"``) turbulence
models of MIL-F-8785C / MIL-HDBK-1797: above 2000 ft their intensity is read from the standard's
probability-of-exceedance table (``severity``: row 1 = 2e-1 ... row 7 = 1e-6), below 1000 ft from the
wind speed 20 ft above ground. FGWinds draws its white noise from its own generator, whose seed is
the property ``atmosphere/randomseed``: the same seed gives the same gusts, bit for bit (measured:
two executives with seed 5 give identical turbulence velocities over 1200 steps, seed 6 different
ones). Turbulence is switched on after trim (JSBSim's trim would chase the gusts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the properties import JSBSim; a scenario check uses the tables above without it
    from .properties import BoundProperties

__all__ = ["Turbulence", "TURBULENCE_MODELS", "SEVERITIES", "MAX_SEED", "apply_turbulence"]

TURBULENCE_MODELS = {"milspec": 3, "tustin": 4}
"""Turbulence model name -> JSBSim's ``atmosphere/turb-type`` (FGWinds::tType: ttMilspec, ttTustin)."""

SEVERITIES = {"light": 3, "moderate": 4, "severe": 6}
"""Severity name -> row of the MIL-F-8785C exceedance table (probability 2e-2, 1e-3, 1e-5), as
FlightGear maps its light, moderate and severe turbulence onto JSBSim's."""

MAX_SEED = 2**31 - 1
"""Largest seed JSBSim's int property holds."""


@dataclass(frozen=True)
class Turbulence:
    """A turbulence setting for one flight.

    Attributes
    ----------
    model : str
        A key of :data:`TURBULENCE_MODELS`.
    severity : str
        A key of :data:`SEVERITIES`.
    wind_at_20ft : float
        Wind speed 20 ft above ground, m/s (the low-altitude intensity, >= 0).
    seed : int
        Seed of JSBSim's turbulence generator, 0..:data:`MAX_SEED`.
    """

    model: str
    severity: str
    wind_at_20ft: float
    seed: int

    def __post_init__(self) -> None:
        if self.model not in TURBULENCE_MODELS:
            raise ValueError(f"turbulence model {self.model!r}; allowed: {', '.join(TURBULENCE_MODELS)}")
        if self.severity not in SEVERITIES:
            raise ValueError(f"turbulence severity {self.severity!r}; allowed: {', '.join(SEVERITIES)}")
        if not (math.isfinite(self.wind_at_20ft) and self.wind_at_20ft >= 0.0):
            raise ValueError(f"wind_at_20ft must be a finite number >= 0 m/s, got {self.wind_at_20ft!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed <= MAX_SEED:
            raise ValueError(f"turbulence seed must be an int in [0, {MAX_SEED}], got {self.seed!r}")


def apply_turbulence(properties: BoundProperties, turbulence: Turbulence) -> None:
    """Seed JSBSim's turbulence generator and switch the turbulence on.

    Parameters
    ----------
    properties : BoundProperties
        The aircraft's bound properties (``Aircraft.properties``), after trim.
    turbulence : Turbulence
    """
    from .properties import ATMOSPHERE_RANDOM_SEED, TURBULENCE_SEVERITY, TURBULENCE_TYPE, TURBULENCE_WIND_20FT

    # The seed first: FGWinds reseeds its generator when the property is written.
    properties.set(ATMOSPHERE_RANDOM_SEED, float(turbulence.seed))
    properties.set(TURBULENCE_WIND_20FT, turbulence.wind_at_20ft)
    properties.set(TURBULENCE_SEVERITY, float(SEVERITIES[turbulence.severity]))
    properties.set(TURBULENCE_TYPE, float(TURBULENCE_MODELS[turbulence.model]))
