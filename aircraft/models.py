"""The aircraft models rosefly supports: envelope, failure limits and inner-loop gains, as data.

Each supported JSBSim model has one :class:`ModelSpec`; adding a model is adding an entry to
``SUPPORTED_MODELS`` (after tuning its gains in a flight like those in ``tests/test_aircraft.py``).
Control surface commands are JSBSim's normalised ones (-1..1, throttle 0..1); gains are per SI
unit of the error (rad, rad/s, m, m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .units import KNOT

__all__ = ["LoopGains", "ModelSpec", "SUPPORTED_MODELS"]


@dataclass(frozen=True)
class LoopGains:
    """Gains of the inner loops (see :mod:`rosefly.aircraft.holds`).

    Parameters
    ----------
    turn_rate_ki : float
        Extra commanded turn rate per rad of accumulated turn-rate error (heading lag), 1/s.
    bank_kp, bank_ki : float
        Aileron per rad of bank error, and per rad*s of its integral.
    roll_rate_kd : float
        Aileron per rad/s of body roll rate (damping).
    max_roll_rate : float
        Rate limit of the bank command, rad/s (smooth roll-in, no overshoot past the bank limit).
    bank_time_constant : float
        Time constant of the bank command's approach to its target, s (> 0).
    yaw_damper : float
        Rudder per rad/s of body yaw rate beyond that of the steady turn.
    altitude_kp : float
        Commanded climb rate per m of altitude error, 1/s.
    max_climb_rate : float
        Limit of the commanded climb rate, m/s.
    climb_kp, climb_ki : float
        Pitch-attitude command per m/s of climb-rate error (rad s/m), and per m of its integral.
    max_pitch_offset : float
        Limit of the pitch command about the trimmed pitch, rad.
    pitch_kp : float
        Elevator per rad of pitch-attitude error.
    pitch_rate_kd : float
        Elevator per rad/s of body pitch rate beyond that of the steady turn (damping).
    speed_kp, speed_ki : float
        Throttle per m/s of true-airspeed error, and per m of its integral.
    """

    turn_rate_ki: float
    bank_kp: float
    bank_ki: float
    roll_rate_kd: float
    max_roll_rate: float
    bank_time_constant: float
    yaw_damper: float
    altitude_kp: float
    max_climb_rate: float
    climb_kp: float
    climb_ki: float
    max_pitch_offset: float
    pitch_kp: float
    pitch_rate_kd: float
    speed_kp: float
    speed_ki: float

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"LoopGains.{name} must be finite and >= 0, got {value!r}")
        if self.bank_time_constant <= 0.0 or self.max_roll_rate <= 0.0:
            raise ValueError("LoopGains.bank_time_constant and max_roll_rate must be > 0")


@dataclass(frozen=True)
class ModelSpec:
    """A supported JSBSim model.

    Parameters
    ----------
    name : str
        JSBSim model name.
    description : str
        What it is.
    min_airspeed, max_airspeed : float
        True airspeeds accepted by ``Aircraft.initialise``, m/s: a sanity envelope checked before
        JSBSim sees the request (trim may still fail inside it).
    max_altitude : float
        Highest altitude above sea level accepted by ``Aircraft.initialise``, m.
    stall_speed : float
        Calibrated airspeed below which a flight counts as failed (stalled), m/s: at or just above
        the speed where the model mushes at full back pressure. A start's true airspeed must be at
        least this calibrated at its altitude (see :mod:`rosefly.aircraft.envelope`).
    retract_gear : bool
        Retract the landing gear before trimming (the OV10 cannot trim with it down).
    throttle_guess : float
        Throttle the trim routine starts from, 0..1.
    gains : LoopGains
        Inner-loop gains.
    """

    name: str
    description: str
    min_airspeed: float
    max_airspeed: float
    max_altitude: float
    stall_speed: float
    retract_gear: bool
    throttle_guess: float
    gains: LoopGains


_GAINS = LoopGains(
    turn_rate_ki=0.2, bank_kp=1.5, bank_ki=0.3, roll_rate_kd=0.3, max_roll_rate=math.radians(15.0),
    bank_time_constant=0.5, yaw_damper=0.0, altitude_kp=0.2, max_climb_rate=3.0, climb_kp=0.03, climb_ki=0.01,
    max_pitch_offset=math.radians(12.0), pitch_kp=3.0, pitch_rate_kd=1.0, speed_kp=0.1, speed_ki=0.02)
"""The inner-loop gains tuned on the c172x; each other model changes only the gains its entry names."""

SUPPORTED_MODELS: dict[str, ModelSpec] = {
    spec.name: spec
    for spec in (
        ModelSpec(name="c172x", description="Cessna 172 (JSBSim c172x): trims 3-10 kft at 80-110 KCAS",
                  min_airspeed=30.0, max_airspeed=80.0, max_altitude=4000.0, stall_speed=49.0 * KNOT,
                  retract_gear=False, throttle_guess=0.6, gains=_GAINS),
        ModelSpec(name="OV10", description="North American OV-10 Bronco (JSBSim OV10): twin turboprop, ~180 KCAS",
                  min_airspeed=50.0, max_airspeed=140.0, max_altitude=7000.0, stall_speed=40.0,
                  retract_gear=True, throttle_guess=0.6,
                  gains=replace(_GAINS, yaw_damper=1.5, max_climb_rate=5.0)),
        ModelSpec(name="J3Cub", description="Piper J-3 Cub (JSBSim J3Cub): ~65 KCAS, below 10 kft",
                  min_airspeed=20.0, max_airspeed=50.0, max_altitude=3000.0, stall_speed=15.0,
                  retract_gear=False, throttle_guess=0.6, gains=replace(_GAINS, max_climb_rate=2.0)),
        # An airliner rolls and pitches gently: slower roll-in, smaller pitch authority.
        ModelSpec(name="787-8", description="Boeing 787-8 (JSBSim 787-8): twin turbofan airliner, ~250 KCAS",
                  min_airspeed=100.0, max_airspeed=260.0, max_altitude=13000.0, stall_speed=65.0,
                  retract_gear=True, throttle_guess=0.6,
                  gains=replace(_GAINS, max_roll_rate=math.radians(5.0), bank_time_constant=1.0,
                                max_climb_rate=5.0, max_pitch_offset=math.radians(8.0))),
    )
}
"""Supported models by JSBSim name."""
