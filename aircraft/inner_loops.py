"""Inner loops: fly a commanded turn rate, altitude and true airspeed with JSBSim's controls.

- Turn rate ``omega`` (rad/s, + right): the coordinated-turn bank ``atan(V omega / g)``
  (feed-forward, limited to the bank limit and rate-limited for a smooth roll-in) tracked by
  ailerons with a PI on bank error and roll-rate damping; a yaw damper on the rudder.
- Altitude (m above sea level): a climb-rate command proportional to the altitude error
  (limited), tracked by a PI on climb rate that sets a pitch attitude about the trimmed one,
  tracked by the elevator with pitch-rate damping.
- True airspeed (m/s): PI on throttle.

Every loop starts from the trimmed control values (aileron and rudder trims are not zero after
trim; the pitch trim stays in ``fcs/pitch-trim-cmd-norm``). The loops run at a fraction of the
FDM rate (``Aircraft`` calls :meth:`InnerLoops.update` every few FDM steps), which keeps a closed-
loop flight nearly as fast as a bare ``fdm.run()`` loop; so they read and write cached property
nodes in JSBSim units, converting with the catalogue's factors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .models import LoopGains
from .properties import (AILERON_CMD, ALTITUDE_SL, ELEVATOR_CMD, HEADING_RATE, PITCH, PITCH_RATE, ROLL, ROLL_RATE, RUDDER_CMD,
                         THROTTLE_CMD, TRUE_AIRSPEED, VELOCITY_DOWN, YAW_RATE, BoundProperties)
from .units import GRAVITY

__all__ = ["TrimmedControls", "InnerLoops"]


@dataclass(frozen=True)
class TrimmedControls:
    """Control positions and attitude at trim: the loops' operating point.

    Parameters
    ----------
    aileron, elevator, rudder : float
        Normalised surface commands after trim.
    throttle : float
        Throttle after trim (of engine 0; all engines are driven alike), 0..1.
    pitch : float
        Pitch attitude at trim, rad.
    """

    aileron: float
    elevator: float
    rudder: float
    throttle: float
    pitch: float


_BANK_INTEGRATION_BAND = math.radians(3.0)  # rad
_PROTECTION_MARGIN = math.radians(1.0)  # rad below the bank limit where the protection starts
_PROTECTION_GAIN = 4.0  # times bank_kp
_PROTECTION_LEAD = 0.3  # s of roll rate added to the bank the protection acts on
_TURN_INTEGRATION_BAND = math.radians(0.5)  # rad/s
_TURN_INTEGRAL_LIMIT = math.radians(10.0)  # rad of heading lag the turn-rate integral may hold


def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


class InnerLoops:
    """The inner loops of one aircraft, with their integrator states.

    Parameters
    ----------
    properties : BoundProperties
        The aircraft's bound catalogue.
    gains : LoopGains
        The model's gains.
    trim : TrimmedControls
        The operating point the loops start from.
    max_bank : float
        Bank limit, rad (0 < max_bank < pi/2).
    period : float
        Time between calls of :meth:`update`, s.
    """

    def __init__(self, properties: BoundProperties, gains: LoopGains, trim: TrimmedControls,
                 max_bank: float, period: float) -> None:
        self.gains = gains
        self.trim = trim
        self.max_bank = max_bank
        self.period = period
        self._tan_max_bank = math.tan(max_bank)
        self._protected_bank = max_bank - _PROTECTION_MARGIN
        # Bound getters and setters: the loops run thousands of times per simulated minute.
        self._phi = properties.node(ROLL).get_double_value
        self._theta = properties.node(PITCH).get_double_value
        self._p = properties.node(ROLL_RATE).get_double_value
        self._q = properties.node(PITCH_RATE).get_double_value
        self._r = properties.node(YAW_RATE).get_double_value
        self._psidot = properties.node(HEADING_RATE).get_double_value
        self._vt = properties.node(TRUE_AIRSPEED).get_double_value
        self._vt_si = TRUE_AIRSPEED.to_si
        self._h = properties.node(ALTITUDE_SL).get_double_value
        self._h_si = ALTITUDE_SL.to_si
        self._vdown = properties.node(VELOCITY_DOWN).get_double_value
        self._vdown_si = VELOCITY_DOWN.to_si
        self._set_aileron = properties.node(AILERON_CMD).set_double_value
        self._set_elevator = properties.node(ELEVATOR_CMD).set_double_value
        self._set_rudder = properties.node(RUDDER_CMD).set_double_value
        self._set_throttles = tuple(n.set_double_value for n in properties.nodes(THROTTLE_CMD))
        self.reset()

    def reset(self) -> None:
        """Zero the integrators and start the bank command from the current bank."""
        self._bank_integral = 0.0
        self._turn_integral = 0.0
        self._climb_integral = 0.0
        self._speed_integral = 0.0
        self._bank_cmd = self._phi()

    def bank_command(self, turn_rate: float, airspeed: float) -> float:
        """Coordinated-turn bank for a turn rate (rad/s) at a true airspeed (m/s), limited, rad."""
        # Level coordinated turn: tan(phi) = V omega / g.
        tan_phi = _clip(airspeed * turn_rate / GRAVITY, -self._tan_max_bank, self._tan_max_bank)
        return math.atan(tan_phi)

    def update(self, turn_rate: float, altitude: float, airspeed: float) -> None:
        """Read the state, compute and write the control commands once.

        Parameters
        ----------
        turn_rate : float
            Commanded heading rate, rad/s, + right (clockwise seen from above).
        altitude : float
            Commanded altitude above sea level, m.
        airspeed : float
            Commanded true airspeed, m/s.
        """
        g = self.gains
        t = self.trim
        dt = self.period
        phi = self._phi()
        theta = self._theta()
        v = self._vt() * self._vt_si
        cos_phi = math.cos(phi)
        sin_phi = math.sin(phi)

        # Lateral: rate-limited feed-forward bank, PI + roll-rate damping on the ailerons.
        # Turn-rate integral (the heading lag behind the commanded turn): trims out the slow
        # heading drift of an untrimmed spiral mode and the bank error of a steady turn.
        speed = max(v, 1.0)
        demanded = turn_rate + g.turn_rate_ki * self._turn_integral
        target = self.bank_command(demanded, speed)
        saturated = abs(speed * demanded) >= GRAVITY * self._tan_max_bank
        turn_error = turn_rate - self._psidot()
        # Integrate near the commanded rate only: a roll-in's lag is not a drift to catch up.
        if abs(turn_error) < _TURN_INTEGRATION_BAND and (not saturated or (turn_error > 0.0) != (demanded > 0.0)):
            self._turn_integral = _clip(self._turn_integral + turn_error * dt, -_TURN_INTEGRAL_LIMIT,
                                        _TURN_INTEGRAL_LIMIT)
        # Reference model: first order with time constant bank_time_constant, rate-limited; it
        # eases into the target so that the bank does not overshoot the bank limit.
        step = g.max_roll_rate * dt
        approach = (target - self._bank_cmd) * min(1.0, dt / g.bank_time_constant)
        self._bank_cmd += _clip(approach, -step, step)
        bank_error = self._bank_cmd - phi
        if abs(bank_error) < _BANK_INTEGRATION_BAND:  # integrate near the target only: no roll-in windup
            self._bank_integral = _clip(self._bank_integral + bank_error * dt, -0.2, 0.2)
        roll_rate = self._p()
        aileron = t.aileron + g.bank_kp * bank_error + g.bank_ki * self._bank_integral - g.roll_rate_kd * roll_rate
        # Bank protection: the roll-in's transient (and the Dutch roll it excites) must not carry
        # the bank past its limit, so past the limit less a margin the ailerons push back hard.
        predicted = phi + _PROTECTION_LEAD * roll_rate  # where the bank is heading
        excess = abs(predicted) - self._protected_bank
        if excess > 0.0:
            aileron -= math.copysign(_PROTECTION_GAIN * g.bank_kp * excess, predicted)
        self._set_aileron(_clip(aileron, -1.0, 1.0))

        # Body rates of the steady level turn at the present bank: q = w sin(phi) cos(theta),
        # r = w cos(phi) cos(theta) with w = g tan(phi) / V. Damping acts on the excess only.
        turn = GRAVITY * math.tan(phi) / max(v, 1.0) * math.cos(theta)
        if g.yaw_damper:
            # + rudder yaws left, so excess right yaw rate needs + rudder.
            self._set_rudder(_clip(t.rudder + g.yaw_damper * (self._r() - turn * cos_phi), -1.0, 1.0))

        # Longitudinal: altitude -> climb rate -> pitch attitude -> elevator (+ pitches nose down).
        h = self._h() * self._h_si
        climb = -self._vdown() * self._vdown_si
        climb_cmd = _clip(g.altitude_kp * (altitude - h), -g.max_climb_rate, g.max_climb_rate)
        climb_error = climb_cmd - climb
        limit = g.max_pitch_offset
        integral = self._climb_integral + climb_error * dt
        if g.climb_ki > 0.0:  # anti-windup: the integral alone never asks for more than the pitch limit
            bound = limit / g.climb_ki
            integral = _clip(integral, -bound, bound)
        self._climb_integral = integral
        pitch_cmd = t.pitch + _clip(g.climb_kp * climb_error + g.climb_ki * integral, -limit, limit)
        elevator = t.elevator - g.pitch_kp * (pitch_cmd - theta) + g.pitch_rate_kd * (self._q() - turn * sin_phi)
        self._set_elevator(_clip(elevator, -1.0, 1.0))

        # Speed: PI on throttle with conditional integration (anti-windup).
        speed_error = airspeed - v
        throttle = t.throttle + g.speed_kp * speed_error + g.speed_ki * self._speed_integral
        if 0.0 < throttle < 1.0 or (throttle >= 1.0) != (speed_error > 0.0):
            self._speed_integral += speed_error * dt
        throttle = _clip(throttle, 0.0, 1.0)
        for set_throttle in self._set_throttles:
            set_throttle(throttle)
