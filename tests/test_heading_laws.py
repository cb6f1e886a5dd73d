"""Heading laws (Hebert Eq. 3.28, open loop and optimal feedback) against courses derived by hand.

The reference courses never go through guidance's frames or Eq. 3.5: they come from the map
``w = z**-k`` of the plane about the threat (z complex, east + i north relative to the threat),
under which the exposure is arc length, so the optimum from ``z0`` to ``zg`` is the preimage of
the straight segment ``w0 -> wg`` (when ``k |dtheta| < pi``). Since ``dz = -(1/k) z**(k+1) dw``,
the optimal velocity at ``z0`` points along ``-z0**(k+1) (zg**-k - z0**-k)``, and along the path
``arg dz = const + (k+1) arg z``: the course (clockwise from north) changes at
``-(k+1) d(arg z)/ds = -(k+1) Im(conj(z0) v) / |z0|**2`` per metre, ``v`` the unit velocity.
Integer powers are single-valued, so the goal's side (counter-clockwise or clockwise from the
vehicle, as seen from the threat) enters only through ``zg``, never through a sense flag.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rosefly import guidance as g

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

THREAT_EN = (1500.0, -2500.0)  # off the origin, so the law's frame is not the identity
START_BEARING = math.radians(20.0)  # of the start, counter-clockwise from east, seen from the threat


def _at(r: float, bearing_deg: float, sense: int) -> tuple[float, float]:
    """East/north of range ``r`` m at ``bearing_deg`` from the start's bearing, turned in ``sense``."""
    a = START_BEARING + sense * math.radians(bearing_deg)
    return THREAT_EN[0] + r * math.cos(a), THREAT_EN[1] + r * math.sin(a)


def _z(point: tuple[float, float]) -> complex:
    return complex(point[0] - THREAT_EN[0], point[1] - THREAT_EN[1])


def _course(v: complex) -> float:
    """True course of a direction (east + i north), rad clockwise from north."""
    return math.atan2(v.real, v.imag)


def _hand_optimal(point: tuple[float, float], goal: tuple[float, float], k: int) -> tuple[float, float]:
    """Course (rad) and its rate along the path (rad/m) of the optimum from ``point`` to ``goal``.

    Beyond the existence limit (``k |dtheta| >= pi``) the law flies radially outwards: course of
    ``z0``, no turn.
    """
    z0, zg = _z(point), _z(goal)
    dtheta = math.atan2((zg / z0).imag, (zg / z0).real)  # signed: > 0 when the goal is counter-clockwise
    if k * abs(dtheta) >= math.pi:
        return _course(z0), 0.0
    v = -(z0 ** (k + 1)) * (zg**-k - z0**-k)
    v /= abs(v)
    return _course(v), -(k + 1) * (z0.conjugate() * v).imag / abs(z0) ** 2


def _hand_cost(point: tuple[float, float], goal: tuple[float, float], k: int, power: float) -> float:
    """Exposure of the optimum: the length of the w segment over k (Sec. 3.3), power-weighted."""
    return power * abs(_z(goal) ** -k - _z(point) ** -k) / k


def _plan(kind: type[g.Threat], sense: int) -> g.Plan:
    """Start 10 km out, goal 12 km out and 45 deg round from it in ``sense`` (+1 counter-clockwise)."""
    threat = kind(*THREAT_EN, power=2.0)
    p = g.plan(_at(10e3, 0.0, sense), _at(12e3, 45.0, sense), [threat])
    assert p.method == "closed-form"
    return p


# (range m, angle from the start in the plan's sense deg): where the goal (at 45 deg) lies from there
AHEAD = [(9e3, 15.0), (11e3, -10.0), (14e3, 40.0)]  # the goal further round in the plan's sense
OTHER_WAY_ROUND = [(11e3, 60.0), (8e3, 75.0), (13e3, 46.0)]  # past the goal: it lies the other way round
BEYOND_LIMIT_RADAR = [(9e3, -20.0), (10e3, 110.0)]  # 65 deg either way: no radar optimum, fly outwards

# The laws and the w-map agree to round-off: observed 4.0e-15 rad (course) and 1.7e-14 relative
# (curvature) over every case below; a 10x margin.
COURSE_TOL = 4e-14
CURVATURE_RTOL = 2e-13


def _course_error(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2.0 * math.pi))


@pytest.mark.parametrize("sense", [1, -1], ids=["plan-ccw", "plan-cw"])
@pytest.mark.parametrize("where", AHEAD + OTHER_WAY_ROUND, ids=lambda w: f"{w[0]:.0f}m-{w[1]:g}deg")
@pytest.mark.parametrize("kind", [g.Radar, g.PassiveSensor], ids=["radar", "passive"])
def test_feedback_course_is_the_optimum_from_where_the_vehicle_is(kind, where, sense):
    p = _plan(kind, sense)
    point = _at(where[0], where[1], sense)
    k = kind.exponent - 1
    course, curvature = _hand_optimal(point, p.goal, k)
    command = g.FeedbackHeadingLaw(p)(*point)
    assert _course_error(command.course, course) < COURSE_TOL
    assert command.curvature == pytest.approx(curvature, rel=CURVATURE_RTOL, abs=0.0)
    # the goal's side as seen from the threat decides which way the course turns off the radial
    towards_goal_ccw = (_z(p.goal) / _z(point)).imag > 0.0
    off_radial = math.remainder(_course(_z(point)) - command.course, 2.0 * math.pi)  # > 0: left of it
    assert (off_radial > 0.0) == towards_goal_ccw
    assert (command.curvature < 0.0) == towards_goal_ccw  # and keeps turning that way (left)


@pytest.mark.parametrize("sense", [1, -1], ids=["plan-ccw", "plan-cw"])
@pytest.mark.parametrize("where", BEYOND_LIMIT_RADAR, ids=lambda w: f"{w[1]:g}deg")
def test_feedback_beyond_the_existence_limit_flies_outwards(where, sense):
    p = _plan(g.Radar, sense)
    point = _at(where[0], where[1], sense)
    command = g.FeedbackHeadingLaw(p)(*point)
    assert _course_error(command.course, _course(_z(point))) < COURSE_TOL  # the outward radial
    assert command.curvature == 0.0


@pytest.mark.parametrize("sense", [1, -1], ids=["plan-ccw", "plan-cw"])
@pytest.mark.parametrize("kind", [g.Radar, g.PassiveSensor], ids=["radar", "passive"])
def test_feedback_commands_of_many_points_are_the_hand_courses(kind, sense):
    p = _plan(kind, sense)
    law, k = g.FeedbackHeadingLaw(p), kind.exponent - 1
    places = AHEAD + OTHER_WAY_ROUND + (BEYOND_LIMIT_RADAR if kind is g.Radar else [])
    points = np.array([_at(r, a, sense) for r, a in places])
    course, curvature = law.commands(points[:, 0], points[:, 1])
    assert course.shape == curvature.shape == (len(places),)
    for i, point in enumerate(points):
        hand_course, hand_curvature = _hand_optimal(tuple(point), p.goal, k)
        assert _course_error(course[i], hand_course) < COURSE_TOL
        assert curvature[i] == pytest.approx(hand_curvature, rel=CURVATURE_RTOL, abs=0.0)
        assert -math.pi < course[i] <= math.pi


@pytest.mark.parametrize("sense", [1, -1], ids=["plan-ccw", "plan-cw"])
@pytest.mark.parametrize("where", OTHER_WAY_ROUND[:2], ids=lambda w: f"{w[1]:g}deg")
@pytest.mark.parametrize("kind", [g.Radar, g.PassiveSensor], ids=["radar", "passive"])
def test_feedback_flown_from_past_the_goal_comes_back_along_the_optimum(kind, where, sense):
    """The law integrated as an ODE reaches the goal, and the track's exposure is the optimum's."""
    p = _plan(kind, sense)
    law, k = g.FeedbackHeadingLaw(p), kind.exponent - 1
    start = _at(where[0], where[1], sense)

    def velocity(_: float, y: np.ndarray) -> list[float]:
        c = law(y[0], y[1]).course
        return [math.sin(c), math.cos(c)]

    def reached(_: float, y: np.ndarray) -> float:
        return math.dist(y, p.goal) - 1.0

    reached.terminal = True
    straight = math.dist(start, p.goal)
    out = solve_ivp(velocity, (0.0, 3.0 * straight), start, method="DOP853", rtol=1e-10,
                    atol=1e-9 * straight, events=reached, dense_output=True)
    assert out.status == 1  # stopped by reaching 1 m of the goal
    track = np.vstack([out.sol(np.linspace(0.0, out.t[-1], 4001)).T, p.goal])
    # the polyline's sag and the ODE's error: observed 9.3e-9 relative; 10x
    assert g.path_exposure(track, p.threats) == pytest.approx(_hand_cost(start, p.goal, k, 2.0), rel=1e-7, abs=0.0)
    # the track is the optimum from ``start``: its image under w = z**-k lies on the segment w0 -> wg
    w0, wg = _z(start) ** -k, _z(p.goal) ** -k
    w = np.array([_z(tuple(point)) ** -k for point in track[1:-1]])
    off_line = np.abs(((w - w0) * np.conj(wg - w0)).imag) / abs(wg - w0) ** 2
    assert off_line.max() < 5e-8  # observed 4.7e-9 of |wg - w0|; 10x


@pytest.mark.parametrize("sense", [1, -1], ids=["plan-ccw", "plan-cw"])
@pytest.mark.parametrize("kind", [g.Radar, g.PassiveSensor], ids=["radar", "passive"])
def test_open_loop_keeps_the_planned_departure_angle(kind, sense):
    """Off the path the open-loop law flies ``k theta + phi`` from the radial, phi from the plan."""
    p = _plan(kind, sense)
    law, k = g.OpenLoopHeadingLaw(p), kind.exponent - 1
    z_start = _z(p.start)
    departure, _ = _hand_optimal(p.start, p.goal, k)
    phi = math.remainder(_course(z_start) - departure, 2.0 * math.pi) * sense  # from the radial, plan's sense
    assert 0.0 < phi < math.pi
    for r, angle in AHEAD + OTHER_WAY_ROUND:
        point = _at(r, angle, sense)
        from_radial = k * math.radians(angle) + phi
        # the course: the outward radial turned by from_radial in the plan's sense (course is clockwise)
        expected = _course(_z(point)) - sense * from_radial
        command = law(*point)
        assert _course_error(command.course, expected) < COURSE_TOL
        expected_curvature = -sense * (k + 1) * math.sin(from_radial) / r
        assert command.curvature == pytest.approx(expected_curvature, rel=CURVATURE_RTOL, abs=0.0)
        c, kappa = law.commands(np.array([point[0]]), np.array([point[1]]))
        assert _course_error(float(c[0]), expected) < COURSE_TOL
        assert float(kappa[0]) == pytest.approx(expected_curvature, rel=CURVATURE_RTOL, abs=0.0)
    # at the start both laws fly the plan's departure course
    assert _course_error(law(*p.start).course, p.departure_course) < COURSE_TOL
    assert _course_error(g.FeedbackHeadingLaw(p)(*p.start).course, departure) < COURSE_TOL


@pytest.mark.parametrize("law_name", ["feedback", "open-loop"])
@pytest.mark.parametrize("sense", [1, -1], ids=["plan-ccw", "plan-cw"])
def test_curvature_is_the_rate_of_the_course_along_the_commanded_direction(law_name, sense):
    """Central differences of the law's own course field, 0.1 m either way along its course."""
    p = _plan(g.Radar, sense)
    law = g.heading_law(p, law_name)
    h = 0.1
    for r, angle in AHEAD + OTHER_WAY_ROUND:
        e, n = _at(r, angle, sense)
        c = law(e, n)
        ahead = law(e + h * math.sin(c.course), n + h * math.cos(c.course)).course
        behind = law(e - h * math.sin(c.course), n - h * math.cos(c.course)).course
        rate = math.remainder(ahead - behind, 2.0 * math.pi) / (2.0 * h)
        # O(h^2) truncation and round-off: observed 4.6e-9 relative (13 km, 46 deg: 1 km from the goal); 10x
        assert rate == pytest.approx(c.curvature, rel=5e-8, abs=0.0)


def test_heading_law_names():
    p = _plan(g.Radar, 1)
    assert type(g.heading_law(p)) is g.FeedbackHeadingLaw
    assert type(g.heading_law(p, "feedback")) is g.FeedbackHeadingLaw
    assert type(g.heading_law(p, "open-loop")) is g.OpenLoopHeadingLaw
    with pytest.raises(ValueError, match="unknown guidance law 'bang-bang'.*'feedback', 'open-loop'"):
        g.heading_law(p, "bang-bang")


@pytest.mark.parametrize("law_name", ["feedback", "open-loop"])
def test_a_heading_law_refuses_a_plan_that_is_not_closed_form_and_names_the_follower(law_name):
    # a polyline plan (here a dog-leg between two radars) has no closed-form solution to steer by
    from rosefly.guidance.plan import polyline_plan
    two = polyline_plan([[0.0, 0.0], [1500.0, 1000.0], [3000.0, 2000.0]],
                        (g.Radar(1500.0, 300.0), g.Radar(1500.0, 1700.0)), "direct")
    with pytest.raises(ValueError, match=r"^heading laws fly closed-form plans; this plan's method is 'direct': "
                                         r"fly it with guidance\.PathFollower$"):
        g.heading_law(two, law_name)
