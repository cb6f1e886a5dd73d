"""JSBSim aircraft for rosefly: loading, trim, inner loops, turn limits and SI state.

The only package that knows JSBSim and its units. Typical use::

    from rosefly.aircraft import Aircraft
    with Aircraft("c172x", origin_lat_deg=45.0, origin_lon_deg=-100.0, output_dir=run_dir) as plane:
        plane.initialise(east=0.0, north=0.0, altitude=1500.0, airspeed=52.0, heading=0.0)
        plane.step(turn_rate=math.radians(3.0), altitude=1500.0, airspeed=52.0, steps=120)
        state = plane.state

The names that need JSBSim (``Aircraft``, its defaults, ``available_models``) are imported on
first use, so that checking a scenario against the envelope (``envelope_problems``) does not load
JSBSim.
"""

from __future__ import annotations

import importlib

from .envelope import MAX_DT, MIN_DT, EnvelopeProblem, envelope_problems, setup_problems
from .errors import AircraftError, TrimError, UnknownAircraftError, UnknownPropertyError
from .limits import TurnLimits, turn_limits
from .models import SUPPORTED_MODELS, LoopGains, ModelSpec
from .state import AircraftState

__all__ = [
    "Aircraft",
    "AircraftState",
    "TurnLimits",
    "turn_limits",
    "available_models",
    "SUPPORTED_MODELS",
    "ModelSpec",
    "LoopGains",
    "AircraftError",
    "UnknownAircraftError",
    "UnknownPropertyError",
    "TrimError",
    "DEFAULT_MAX_BANK",
    "DEFAULT_INNER_LOOP_RATE",
    "EnvelopeProblem",
    "envelope_problems",
    "setup_problems",
    "MAX_DT",
    "MIN_DT",
]

_NEED_JSBSIM = {"Aircraft": "aircraft", "DEFAULT_MAX_BANK": "aircraft", "DEFAULT_INNER_LOOP_RATE": "aircraft",
                "available_models": "loading"}  # name -> the module of this package that defines it


def __getattr__(name: str) -> object:
    """A name that needs JSBSim, imported from its module on first use."""
    module = _NEED_JSBSIM.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later uses do not come here again
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_NEED_JSBSIM))
