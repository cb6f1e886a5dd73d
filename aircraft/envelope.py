"""Where the supported aircraft can be flown: the checks made before JSBSim sees a start.

One source of truth for the aircraft (``Aircraft`` refuses such starts) and for the scenario
loader (which rejects such files before any flight, naming the field). Importing it does not load
JSBSim (checking a scenario file stays quick).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .atmosphere import calibrated_airspeed
from .models import SUPPORTED_MODELS

__all__ = ["MAX_DT", "MIN_DT", "MAX_ORIGIN_LATITUDE", "MAX_WIND_FRACTION", "MAX_BANK_LIMIT",
           "EnvelopeProblem", "envelope_problems", "setup_problems"]

MAX_DT = 0.05
"""Largest JSBSim step, s: the models are tuned for 1/120 s and stay stable to about 1/30 s."""
MIN_DT = 1e-4
"""Smallest JSBSim step, s (10 kHz): below it a flight would take forever to simulate."""
MAX_ORIGIN_LATITUDE = 89.0
"""Largest |latitude| of the world origin, deg: no polar flights (the local frame degenerates)."""
MAX_WIND_FRACTION = 0.8
"""The wind speed must stay below this fraction of the true airspeed to make headway."""
MAX_BANK_LIMIT = math.radians(60.0)
"""Largest bank limit the inner loops accept, rad."""


@dataclass(frozen=True)
class EnvelopeProblem:
    """Why a start cannot be flown.

    Attributes
    ----------
    quantity : str
        ``"model"``, ``"altitude"``, ``"airspeed"``, ``"max_bank"``, ``"wind"``, ``"dt"`` or
        ``"origin_latitude"``.
    message : str
        What is wrong and what is allowed.
    """

    quantity: str
    message: str


def setup_problems(model: str, dt: float, origin_lat_deg: float) -> list[EnvelopeProblem]:
    """Problems with the model name, the step and the origin (empty when all is well)."""
    problems = []
    if model not in SUPPORTED_MODELS:
        from .loading import available_models  # JSBSim, only to say why a model is refused

        bundled = model in available_models()
        why = "bundled with JSBSim but rosefly has no tuned inner loops for it" if bundled else "not a JSBSim model"
        problems.append(EnvelopeProblem("model", f"{model!r} is {why}; supported: {', '.join(sorted(SUPPORTED_MODELS))}"))
    if not MIN_DT <= dt <= MAX_DT:
        problems.append(EnvelopeProblem("dt", f"dt must be within [{MIN_DT:g}, {MAX_DT:g}] s, got {dt!r}"))
    if not abs(origin_lat_deg) < MAX_ORIGIN_LATITUDE:
        problems.append(EnvelopeProblem("origin_latitude", f"origin latitude must be within (-{MAX_ORIGIN_LATITUDE:g}, "
                                        f"{MAX_ORIGIN_LATITUDE:g}) deg (no polar flights), got {origin_lat_deg!r}"))
    return problems


def envelope_problems(model: str, *, altitude: float, airspeed: float, max_bank: float,
                      wind_speed: float) -> list[EnvelopeProblem]:
    """Problems with a start of a supported model (empty when it can be flown).

    Parameters
    ----------
    model : str
        A key of :data:`~aircraft.models.SUPPORTED_MODELS`.
    altitude : float
        m above sea level.
    airspeed : float
        True airspeed, m/s; at ``altitude`` its calibrated airspeed in the standard atmosphere must
        be at least the model's stall speed (else the first state JSBSim reports is stalled).
    max_bank : float
        Bank limit, rad.
    wind_speed : float
        m/s.
    """
    spec = SUPPORTED_MODELS[model]
    problems = []
    if not 0.0 < altitude <= spec.max_altitude:
        problems.append(EnvelopeProblem("altitude", f"altitude must be within (0, {spec.max_altitude:g}] m above "
                                        f"sea level for {spec.name}, got {altitude!r}"))
    if not spec.min_airspeed <= airspeed <= spec.max_airspeed:
        problems.append(EnvelopeProblem("airspeed", f"airspeed must be within [{spec.min_airspeed:g}, "
                                        f"{spec.max_airspeed:g}] m/s true for {spec.name}, got {airspeed!r}"))
    elif 0.0 < altitude <= spec.max_altitude:
        calibrated = calibrated_airspeed(airspeed, altitude)
        if calibrated < spec.stall_speed:
            problems.append(EnvelopeProblem("airspeed", f"airspeed {airspeed:g} m/s true at {altitude:g} m is "
                                            f"{calibrated:.1f} m/s calibrated, below the {spec.name} stall speed "
                                            f"{spec.stall_speed:.1f} m/s calibrated"))
    if not 0.0 < max_bank <= MAX_BANK_LIMIT:
        problems.append(EnvelopeProblem("max_bank", f"max_bank must be within (0, 60] deg, got "
                                        f"{math.degrees(max_bank)!r} deg"))
    if not wind_speed < MAX_WIND_FRACTION * airspeed:
        problems.append(EnvelopeProblem("wind", f"wind speed {wind_speed:.3g} m/s must be below {MAX_WIND_FRACTION:g} x "
                                        f"the airspeed {airspeed:g} m/s of {spec.name}"))
    return problems
