"""From a course command to a turn-rate command the aircraft can fly.

The turn rate is the feed-forward ``ground_speed * curvature`` of the law plus a proportional
correction of the course error, and it is limited to the aircraft's maximum turn rate
``g tan(max_bank) / V``: a commanded course rate never exceeds what the vehicle can turn.
Courses are over ground, so a crab angle into the wind is taken up by the error term.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..frame import wrap_angle

__all__ = ["TurnRateCommand", "turn_rate_command", "COURSE_GAIN"]

COURSE_GAIN = 0.4
"""Default proportional gain of :func:`turn_rate_command` on the course error, 1/s."""


class TurnRateCommand(NamedTuple):
    """A limited turn-rate command.

    Attributes
    ----------
    turn_rate : float
        Commanded course rate, rad/s (positive: turning right), ``|turn_rate| <= max_turn_rate``.
    saturated : bool
        True when the unlimited command exceeded the limit.
    """

    turn_rate: float
    saturated: bool


def turn_rate_command(course_command: float, curvature: float, course: float, ground_speed: float,
                      max_turn_rate: float, course_gain: float = COURSE_GAIN) -> TurnRateCommand:
    """Turn rate that tracks a course command.

    Parameters
    ----------
    course_command : float
        Course to fly, rad true.
    curvature : float
        Feed-forward rate of the commanded course along the path, rad/m.
    course : float
        Course flown now (over ground), rad true.
    ground_speed : float
        m/s.
    max_turn_rate : float
        Limit, rad/s (> 0).
    course_gain : float
        Proportional gain on the course error, 1/s.

    Returns
    -------
    TurnRateCommand
    """
    if not max_turn_rate > 0.0:
        raise ValueError(f"max_turn_rate must be > 0 rad/s, got {max_turn_rate!r}")
    wanted = ground_speed * curvature + course_gain * wrap_angle(course_command - course)
    if abs(wanted) > max_turn_rate:
        return TurnRateCommand(math.copysign(max_turn_rate, wanted), True)
    return TurnRateCommand(wanted, False)
