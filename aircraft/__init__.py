"""JSBSim aircraft for rosefly: loading, trim, inner loops, turn limits and SI state.

The only package that knows JSBSim and its units. Typical use::

    from rosefly.aircraft import Aircraft
    with Aircraft("c172x", origin_lat_deg=45.0, origin_lon_deg=-100.0, output_dir=run_dir) as plane:
        plane.initialise(east=0.0, north=0.0, altitude=1500.0, airspeed=52.0, heading=0.0)
        plane.step(turn_rate=math.radians(3.0), altitude=1500.0, airspeed=52.0, steps=120)
        state = plane.state
"""

from .aircraft import DEFAULT_INNER_LOOP_RATE, DEFAULT_MAX_BANK, Aircraft
from .envelope import MAX_DT, MIN_DT, EnvelopeProblem, envelope_problems, setup_problems
from .errors import AircraftError, TrimError, UnknownAircraftError, UnknownPropertyError
from .limits import TurnLimits, turn_limits
from .loading import available_models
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
