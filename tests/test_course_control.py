"""guidance.turn_rate_command: feed-forward, course-error feedback, wrap-around and the turn-rate limit.

Every expected value is worked out by hand; numbers are chosen exact in binary where the test
is about a boundary (so that ``==`` is the right comparison).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rosefly import guidance as g

LIMIT = math.radians(6.0)  # rad/s


def test_feed_forward_alone_is_ground_speed_times_curvature():
    # on course, so only the feed-forward: 64 m/s along a right turn of radius 2048 m, 1/32 rad/s
    c = g.turn_rate_command(0.7, 2.0**-11, 0.7, 64.0, LIMIT, course_gain=0.5)
    assert c == (2.0**-5, False)
    left = g.turn_rate_command(-2.0, -(2.0**-11), -2.0, 64.0, LIMIT, course_gain=0.5)
    assert left == (-(2.0**-5), False)
    assert g.turn_rate_command(1.0, 0.0, 1.0, 64.0, LIMIT, course_gain=0.5) == (0.0, False)


@pytest.mark.parametrize("gain", [0.25, 0.8])
def test_course_error_alone_is_gain_times_error(gain):
    # 0.05 rad to the right of the course flown: turn right at gain * 0.05 rad/s
    assert g.turn_rate_command(0.35, 0.0, 0.30, 50.0, LIMIT, course_gain=gain) == \
        pytest.approx((gain * 0.05, False), abs=1e-15)
    assert g.turn_rate_command(0.30, 0.0, 0.35, 50.0, LIMIT, course_gain=gain) == \
        pytest.approx((-gain * 0.05, False), abs=1e-15)
    # both terms add: 50 m/s * 4e-4 rad/m + gain * 0.05 rad
    both = g.turn_rate_command(0.35, 4e-4, 0.30, 50.0, LIMIT, course_gain=gain)
    assert both.turn_rate == pytest.approx(0.02 + gain * 0.05, abs=1e-15) and not both.saturated


@pytest.mark.parametrize("command, course, error", [
    (math.pi - 0.1, -math.pi + 0.1, -0.2),   # 0.2 rad to the left across the +-pi cut (south)
    (-math.pi + 0.05, math.pi - 0.05, 0.1),  # 0.1 rad to the right across it
    (3.0, -3.0, 6.0 - 2.0 * math.pi),         # the short way: -0.283 rad, not +6
    (0.1, 0.1 + 2.0 * math.pi, 0.0),          # the same course written another way round
    (-1.0, 2.5, 2.0 * math.pi - 3.5),         # 3.5 rad to the left is 2.78 rad to the right
])
def test_course_error_is_wrapped_to_the_short_way(command, course, error):
    wanted = 0.5 * error  # rad/s, with gain 0.5 and no feed-forward
    limit = 10.0  # far away: the wrap alone is under test
    c = g.turn_rate_command(command, 0.0, course, 50.0, limit, course_gain=0.5)
    assert c.turn_rate == pytest.approx(wanted, abs=1e-14) and not c.saturated  # observed 1.8e-16


def test_course_error_never_exceeds_half_a_turn():
    rng = np.random.default_rng(4)
    for command, course in rng.uniform(-10.0, 10.0, size=(200, 2)):
        rate = g.turn_rate_command(command, 0.0, course, 50.0, 100.0, course_gain=1.0).turn_rate
        assert -math.pi <= rate <= math.pi
        # it turns towards the command: a small step along the rate closes the gap
        before = abs(math.remainder(command - course, 2.0 * math.pi))
        after = abs(math.remainder(command - (course + 1e-3 * rate), 2.0 * math.pi))
        assert after < before or before == 0.0


def test_limit_and_saturation_flag():
    limit = 0.0625  # rad/s, exact in binary: 64 m/s * 2**-10 rad/m is exactly the limit
    at_limit = g.turn_rate_command(0.0, 2.0**-10, 0.0, 64.0, limit, course_gain=0.5)
    assert at_limit == (0.0625, False)  # reaching the limit is not exceeding it
    over = g.turn_rate_command(0.0, 2.0**-10, 0.0, 64.0, math.nextafter(limit, 0.0), course_gain=0.5)
    assert over == (math.nextafter(limit, 0.0), True)
    # a large course error, both ways: the limit with the error's sign
    assert g.turn_rate_command(math.pi / 2, 0.0, 0.0, 50.0, LIMIT) == (LIMIT, True)
    assert g.turn_rate_command(-math.pi / 2, 0.0, 0.0, 50.0, LIMIT) == (-LIMIT, True)
    # feed-forward and feedback of opposite signs can cancel below the limit
    c = g.turn_rate_command(0.0, 2.0**-10, 0.25, 64.0, limit, course_gain=0.25)  # 0.0625 - 0.0625
    assert c == (0.0, False)
    # a tight turn the aircraft cannot fly: saturated to the left
    assert g.turn_rate_command(0.0, -1.0 / 100.0, 0.0, 50.0, LIMIT, course_gain=0.5) == (-LIMIT, True)


@pytest.mark.parametrize("bad", [0.0, -0.1, math.nan])
def test_limit_must_be_positive(bad):
    with pytest.raises(ValueError, match="max_turn_rate must be > 0 rad/s"):
        g.turn_rate_command(0.0, 0.0, 0.0, 50.0, bad)


def test_closed_loop_course_capture_is_a_ramp_then_an_exponential():
    """A vehicle turning at the commanded rate towards a fixed course, 2.5 rad away across +-pi.

    With ``e`` the course error, ``de/dt = -min(gain e, limit)``: at the limit the error falls
    linearly until ``e1 = limit / gain`` (at ``t1 = (e0 - e1) / limit``), then as
    ``e1 exp(-gain (t - t1))``. Saturated exactly while ``e > e1``.
    """
    gain, speed = 0.4, 50.0
    command, course0 = -2.9, 2.9  # 0.483 rad to the right, the short way across south
    e0 = 2.0 * math.pi - 5.8
    e1 = LIMIT / gain
    t1 = (e0 - e1) / LIMIT

    def rate(_: float, y: np.ndarray) -> list[float]:
        return [g.turn_rate_command(command, 0.0, float(y[0]), speed, LIMIT, course_gain=gain).turn_rate]

    times = np.linspace(0.0, t1 + 10.0, 41)
    out = solve_ivp(rate, (0.0, times[-1]), [course0], method="DOP853", rtol=1e-11, atol=1e-12, t_eval=times,
                    max_step=0.05)
    hand_error = np.where(times < t1, e0 - LIMIT * times, e1 * np.exp(-gain * (times - t1)))
    error = np.array([math.remainder(command - c, 2.0 * math.pi) for c in out.y[0]])
    np.testing.assert_allclose(error, hand_error, atol=1e-9)  # observed 7.7e-11 (the kink at t1); 13x
    assert out.y[0, -1] > math.pi  # it went round through south, not the long way through north
    flags = [g.turn_rate_command(command, 0.0, float(c), speed, LIMIT, course_gain=gain).saturated for c in out.y[0]]
    assert flags == [bool(e > e1) for e in hand_error]
