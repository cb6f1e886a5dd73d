"""Where the supported aircraft can be flown: the checks made before JSBSim sees a start.

One source of truth for the aircraft (``Aircraft`` refuses such starts) and for the scenario
loader (which rejects such files before any flight, naming the field). Importing it does not load
JSBSim (checking a scenario file stays quick).

Two layers: :func:`envelope_problems` is the sanity box of each model (its ``ModelSpec``; what
``Aircraft.initialise`` accepts, so that the flight loop can still be exercised on starts that
fail), and :func:`measured_problems` is the envelope *measured* by flying every model on a grid of
altitude and speed (``aircraft/measure_envelope.py`` writes ``aircraft/envelope_table.py``): the
scenario loader accepts only starts where the model was seen to trim, fly straight and hold a turn
at the scenario's bank limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

from .atmosphere import calibrated_airspeed
from .models import SUPPORTED_MODELS

__all__ = ["MAX_DT", "MIN_DT", "MAX_ORIGIN_LATITUDE", "MAX_WIND_FRACTION", "MAX_BANK_LIMIT",
           "EnvelopeProblem", "envelope_problems", "setup_problems", "measured_speed_ranges", "measured_problems"]

MAX_DT = 0.05
"""Largest JSBSim step, s: the models are tuned for 1/120 s and stay stable to about 1/30 s."""
MIN_DT = 1e-4
"""Smallest JSBSim step, s (10 kHz): below it a flight would take forever to simulate."""
MAX_ORIGIN_LATITUDE = 89.9
"""Largest |latitude| of the world origin, deg: the planning plane (an azimuthal equidistant
projection) holds at the pole itself, but JSBSim's true heading is singular on it; 11 km off."""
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
                                        f"{MAX_ORIGIN_LATITUDE:g}) deg (JSBSim's heading is singular at a pole), got {origin_lat_deg!r}"))
    return problems


def envelope_problems(model: str, *, altitude: float, airspeed: float, max_bank: float,
                      wind_speed: float) -> list[EnvelopeProblem]:
    """Problems with a start of a supported model (empty when it can be flown).

    Parameters
    ----------
    model : str
        A key of :data:`~rosefly.aircraft.models.SUPPORTED_MODELS`.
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


# --- the measured envelope ------------------------------------------------------------------------

@cache
def _table() -> dict:
    from .envelope_table import TABLE  # a data module: installed with the package, no file lookup

    return TABLE


def _required_bank(max_bank_deg: float, banks: list[float]) -> float | None:
    """The smallest measured bank at or above ``max_bank_deg`` (the turn a point must have held), deg."""
    for bank in sorted(banks):
        if max_bank_deg <= bank + 1e-9:
            return bank
    return None


def measured_speed_ranges(model: str, altitude: float, max_bank: float) -> list[tuple[float, float]]:
    """The true airspeeds at which ``model`` was measured to fly at ``altitude`` with ``max_bank``.

    Conservative interpolation of the measured grid: at an altitude between two grid altitudes, a
    grid speed counts only if the model held it at *both* (at or above the smallest measured bank
    that is at least ``max_bank``); between two grid speeds, only if both ends count. Outside the
    grid's altitudes nothing counts.

    Parameters
    ----------
    model : str
        A key of :data:`~rosefly.aircraft.models.SUPPORTED_MODELS` present in the table.
    altitude : float
        m above sea level.
    max_bank : float
        Bank limit, rad.

    Returns
    -------
    list of (float, float)
        Closed true-airspeed intervals, m/s, in increasing order (an interval may be a single
        grid speed); empty when nothing was measured to fly there.
    """
    entry = _table()["models"].get(model)
    if entry is None:
        return []
    altitudes, speeds, capability = entry["altitudes"], entry["airspeeds"], entry["max_bank"]
    need = _required_bank(math.degrees(max_bank), _table()["banks_deg"])
    if need is None or not altitudes[0] <= altitude <= altitudes[-1]:
        return []
    upper = next(k for k, a in enumerate(altitudes) if a >= altitude)
    rows = {upper, max(0, upper - 1) if altitudes[upper] > altitude else upper}
    good = [all(capability[k][j] >= need for k in rows) for j in range(len(speeds))]
    ranges: list[tuple[float, float]] = []
    j = 0
    while j < len(speeds):
        if not good[j]:
            j += 1
            continue
        end = j
        while end + 1 < len(speeds) and good[end + 1]:
            end += 1
        ranges.append((speeds[j], speeds[end]))
        j = end + 1
    return ranges


def measured_problems(model: str, *, altitude: float, airspeed: float, max_bank: float) -> list[EnvelopeProblem]:
    """Why a start of a supported model lies outside its measured envelope (empty when inside).

    Parameters
    ----------
    model : str
        A key of :data:`~rosefly.aircraft.models.SUPPORTED_MODELS`.
    altitude : float
        m above sea level.
    airspeed : float
        True airspeed, m/s.
    max_bank : float
        Bank limit, rad; the start must have held a level turn at (the next measured bank above) it.
    """
    ranges = measured_speed_ranges(model, altitude, max_bank)
    if any(low - 1e-9 <= airspeed <= high + 1e-9 for low, high in ranges):
        return []
    bank = math.degrees(max_bank)
    need = _required_bank(bank, _table()["banks_deg"])
    where = f"at {altitude:g} m with max_bank {bank:g} deg"
    if ranges:
        allowed = " or ".join(f"[{low:g}, {high:g}]" for low, high in ranges)
        message = (f"airspeed {airspeed:g} m/s true is outside the measured {model} envelope {where}; allowed: "
                   f"{allowed} m/s true (where it trims, flies straight and holds a {need:g} deg bank turn)")
    else:
        message = (f"the measured {model} envelope has no speed {where} at which it trims, flies straight and "
                   f"holds a {need if need is not None else bank:g} deg bank turn; allowed: a lower altitude or "
                   "a smaller max_bank")
    return [EnvelopeProblem("airspeed", message)]
