"""The vector-field path follower: hand-derivable fields, and flown by a kinematic vehicle.

The turn-rate command it is flown with has its own tests (tests/test_course_control.py).
"""

import bisect
import math
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.guidance.laws import PathFollowerLaw
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.laws.path_follower import search_reach
from rosefly.guidance.plan import polyline_plan
from rosefly.sim.missions import plan_scenario
from rosefly.sim.scenario import load_scenario

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")


def _fly_kinematic(plan, start, heading, speed=50.0, max_turn_rate=math.radians(6.0), dt=0.1):
    """A unicycle with a turn-rate limit following ``plan``; returns its track and commands."""
    follower = g.PathFollower(plan, approach_distance=300.0)
    e, n, course, hint = start[0], start[1], heading, 0.0
    track, rates, cross, along = [(e, n)], [], [], []
    for _ in range(int(3 * plan.length / speed / dt)):
        c = follower(e, n, hint)
        hint = c.along
        cross.append(c.cross_track)
        along.append(c.along)
        cmd = g.turn_rate_command(c.course, c.curvature, course, speed, max_turn_rate)
        rates.append(cmd.turn_rate)
        course += cmd.turn_rate * dt
        e, n = e + speed * dt * math.sin(course), n + speed * dt * math.cos(course)
        track.append((e, n))
        if math.dist((e, n), plan.goal) < 20.0:
            break
    return np.array(track), np.array(rates), np.array(cross), np.array(along)


def _polyline_copy(plan):
    """The closed-form plan as a bare polyline (no heading law attached)."""
    return polyline_plan(plan.path, plan.threats, "polyline")


def test_follower_on_path_commands_the_tangent_of_the_curve():
    """On the polyline of a closed-form path: the curve's own course and curvature (Eq. 3.28)."""
    closed = g.plan((10000.0, 0.0), (7071.068, 7071.068), [g.Radar(0.0, 0.0)])
    p = _polyline_copy(closed)  # course profile from the vertices alone
    tangent = g.OpenLoopHeadingLaw(closed)
    f = g.PathFollower(p)
    for s in (0.1, 0.4, 0.8):
        point = p.point_at(s * p.length)
        c = f(point[0], point[1], s * p.length)
        assert abs(c.cross_track) < 1e-12  # observed 3.4e-13 m on a 13 km path
        assert c.along == pytest.approx(s * p.length, rel=3e-15, abs=0.0)  # observed 3.3e-16
        exact = tangent(*point)
        # central differences of the vertices against the exact tangent: observed 1.2e-7 rad, 1.6e-5; 2.5x, 10x
        assert abs(g.wrap_angle(c.course - exact.course)) < 3e-7
        assert c.curvature == pytest.approx(exact.curvature, rel=1.6e-4, abs=0.0)


def test_follower_converges_from_an_offset_and_realises_the_plan():
    radar = g.Radar(0.0, 0.0)
    closed = g.plan((10000.0, 0.0), (7071.068, 7071.068), [radar])
    p = _polyline_copy(closed)
    track, rates, cross, along = _fly_kinematic(p, start=(10400.0, -300.0), heading=closed.departure_course + 0.5)
    assert math.dist(track[-1], p.goal) < 20.0
    assert abs(cross[0]) > 200.0
    half = len(cross) // 2
    assert np.max(np.abs(cross[half:])) < 5.0  # converged onto the path (observed 0.33 m)
    assert np.max(np.abs(rates)) <= math.radians(6.0)
    # once on the path, the exposure flown is the plan's over the same stretch: observed 8.5e-8; 12x
    flown = g.path_exposure(track[half:-1], [radar])  # along[i] is where track[i] projects on the path
    planned = float(closed.exposure_at(along[-1]) - closed.exposure_at(along[half]))
    assert flown == pytest.approx(planned, rel=1e-6, abs=0.0)


def test_cross_track_sign_and_correction_direction():
    p = polyline_plan(np.array([[0.0, 0.0], [0.0, 1000.0], [0.0, 2000.0]]), (g.Radar(5000.0, 0.0),), "line")
    f = g.PathFollower(p, approach_distance=100.0)
    right = f(50.0, 500.0, 500.0)  # east of a northbound path: right of it
    left = f(-50.0, 500.0, 500.0)
    assert right.cross_track == pytest.approx(50.0, abs=1e-12) and left.cross_track == pytest.approx(-50.0, abs=1e-12)
    assert g.wrap_angle(right.course) < 0.0 < g.wrap_angle(left.course)  # both turn back towards the path


def test_vector_field_of_a_straight_path_by_hand():
    """Northbound line: course ``-chi (2/pi) atan(x / d)`` at ``x`` m east of it, no feed-forward."""
    p = polyline_plan(np.array([[0.0, 0.0], [0.0, 1000.0], [0.0, 2000.0]]), (g.Radar(5000.0, 0.0),), "line")
    chi, d = math.radians(50.0), 120.0
    f = g.PathFollower(p, approach_distance=d, course_approach=chi)
    for x in (-3e5, -240.0, -120.0, -7.5, 0.0, 7.5, 120.0, 240.0, 3e5):
        c = f(x, 1234.5, 1200.0)
        assert c.cross_track == pytest.approx(x, abs=1e-12)
        assert c.along == pytest.approx(1234.5, abs=1e-12)
        assert c.course == pytest.approx(-chi * (2.0 / math.pi) * math.atan(x / d), abs=1e-15)
        assert c.curvature == 0.0
    assert f(120.0, 500.0, 500.0).course == pytest.approx(-chi / 2.0, abs=1e-15)  # half the approach at d
    assert abs(f(3e5, 500.0, 500.0).course + chi) < chi * 1e-3  # approaches chi far away


def test_curvature_of_an_arc_is_fed_forward():
    """A right turn on a 2 km circle (clockwise from north): curvature +1/R, course the tangent."""
    radius = 2000.0
    a = np.linspace(0.0, 1.0, 401)
    p = polyline_plan(np.stack([radius * np.sin(a), radius * np.cos(a)], axis=1), (g.Radar(1e5, 1e5),), "arc")
    chi, d = math.radians(45.0), 250.0
    f = g.PathFollower(p, approach_distance=d, course_approach=chi)
    for s in (0.2, 0.5, 0.9):
        point = p.point_at(s * p.length)
        c = f(point[0], point[1], s * p.length)
        # chords of 5 m: observed 2.6e-7 (curvature), 3.3e-14 rad (course: the vertex tangents); 10x
        assert c.curvature * radius == pytest.approx(1.0, rel=3e-6, abs=0.0)
        assert abs(g.wrap_angle(c.course - (math.pi / 2 + math.atan2(point[0], point[1])))) < 5e-13
    # 50 m inside the turn is right of the path: the course turns left by chi (2/pi) atan(50 / d);
    # 5 m chords: observed 3.9e-5 m and 3.1e-5 rad; 3x
    point = 0.975 * p.point_at(0.5 * p.length)
    inside = f(*point, 0.5 * p.length)
    assert inside.cross_track == pytest.approx(50.0, rel=0.0, abs=1.2e-4)
    tangent = math.pi / 2 + math.atan2(point[0], point[1])
    expected = tangent - chi * (2.0 / math.pi) * math.atan(50.0 / d)
    assert abs(g.wrap_angle(inside.course - expected)) < 1e-4


def test_bad_follower_parameters():
    plan = g.plan((10000.0, 0.0), (7071.068, 7071.068), [g.Radar(0.0, 0.0)])
    with pytest.raises(ValueError, match="approach_distance"):
        g.PathFollower(plan, approach_distance=0.0)
    for bad in (0.0, math.pi / 2):
        with pytest.raises(ValueError, match="course_approach"):
            g.PathFollower(plan, course_approach=bad)


# --- the law's bounded search (PathFollower.bounded) against the follower's own search ----------

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _reference_command(f, east, north, hint, reach):
    """PathFollower.__call__ as it was written before ``bounded`` and ``_command`` (d45aa0c), kept
    here as the reference: its window, its one-segment-at-a-time scan (or the NumPy scan), its tail.
    Returns (course, curvature, along, cross_track)."""
    half = f._window if reach is None else min(reach, f._window)
    s = f._s_list
    lo = max(bisect.bisect_left(s, hint - half) - 1, 0)
    hi = min(bisect.bisect_left(s, hint + half) + 1, len(s) - 1)
    pe, pn = f._path[:, 0].tolist(), f._path[:, 1].tolist()
    se, sn, l2 = f._seg[:, 0].tolist(), f._seg[:, 1].tolist(), f._seg_len2.tolist()
    if hi - lo <= 64:
        best, i, tj = math.inf, lo, 0.0
        for j in range(lo, hi):
            re, rn = east - pe[j], north - pn[j]
            de, dn = se[j], sn[j]
            t = (re * de + rn * dn) / l2[j]
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            oe, on = re - t * de, rn - t * dn
            d2 = oe * oe + on * on
            if d2 < best:
                best, i, tj = d2, j, t
    else:
        i, tj = f._closest_array(east, north, lo, hi)
    along = s[i] + tj * (s[i + 1] - s[i])
    c, k = f._course.tolist(), f._curvature.tolist()
    path_course = c[i] + tj * (c[i + 1] - c[i])
    curvature = k[i] + tj * (k[i + 1] - k[i])
    de, dn = se[i], sn[i]
    re, rn = east - pe[i], north - pn[i]
    cross = (re - tj * de) * dn - (rn - tj * dn) * de
    cross /= math.sqrt(de * de + dn * dn) or 1.0
    correction = f._course_approach * (2.0 / math.pi) * math.atan(cross / f._approach_distance)
    return wrap_angle(path_course - correction), curvature, along, cross


class _ReferenceLaw:
    """The law as it was written before (d45aa0c): :func:`search_reach` of the distance flown since
    the last call, then :func:`_reference_command`."""

    def __init__(self, follower):
        self.follower, self.along, self.cross_track, self.last = follower, 0.0, 0.0, None

    def __call__(self, east, north):
        last = self.last
        reach = None if last is None else search_reach(math.hypot(east - last[0], north - last[1]),
                                                       self.cross_track, self.follower.max_curvature)
        c = _reference_command(self.follower, east, north, self.along, reach)
        self.last, self.along, self.cross_track = (east, north), c[2], c[3]
        return c


def _flown_like(plan, speed=52.0, rate=5.0, seed=0):
    """Positions (m) at each guidance tick of a vehicle flying ``plan`` off its path, and which are near it.

    Every ``speed / rate`` m of arc length, off the path by a slowly varying offset of up to 60 m
    and a little noise; with a few jumps: ahead by 400 m and back by 200 m (windows too large to
    scan one by one), 3 km off the path (no bound: the whole window), and three ticks in place
    (nothing flown: the least window).
    """
    rng = np.random.default_rng(seed)
    path, arc = np.asarray(plan.path), np.asarray(plan.arc_length)
    normal = np.gradient(path, arc, axis=0)[:, ::-1] * (1.0, -1.0)  # to the right of the path
    s_ticks = list(np.arange(0.0, plan.length, speed / rate))
    offset = 60.0 * np.sin(np.asarray(s_ticks) / 700.0) + rng.normal(0.0, 2.0, len(s_ticks))
    points, near = [], []
    for k, (s, off) in enumerate(zip(s_ticks, offset)):
        jump = {300: 400.0, 600: -200.0}.get(k, 0.0)
        s = min(max(s + jump, 0.0), plan.length)
        i = min(int(np.searchsorted(arc, s)), len(arc) - 1)
        far = 3000.0 if k in (900, 901) else 0.0
        p = plan.point_at(s) + (off + far) * normal[i]
        for _ in range(3 if k == 450 else 1):
            points.append((float(p[0]), float(p[1])))
            near.append(far == 0.0)
    return points, near


def _hairpin():
    """A U-turn whose legs are 120 m apart: the whole path's closest point is often on the other leg."""
    a = np.linspace(0.0, math.pi, 60)
    leg = np.linspace(0.0, 3000.0, 1200)
    path = np.concatenate([np.stack([np.zeros_like(leg), leg], axis=1),
                           np.stack([60.0 - 60.0 * np.cos(a[1:]), 3000.0 + 60.0 * np.sin(a[1:])], axis=1),
                           np.stack([np.full_like(leg[1:], 120.0), leg[::-1][1:]], axis=1)])
    return polyline_plan(path, (g.Radar(5e4, 0.0),), "hairpin")


def _bits(*values):
    return [float(v).hex() for v in values]


@pytest.mark.parametrize("name", ["radar_exact_length", "radar_130_max_range", "hairpin"])
def test_the_law_commands_what_the_follower_searched_with_the_reach_commands(name):
    """Bit for bit along a flown-like sequence of positions: the same course, curvature, along and cross-track."""
    if name == "hairpin":
        plan, radius = _hairpin(), 100.0
    else:
        plan, radius = plan_scenario(load_scenario(SCENARIOS / f"{name}.toml"))[0].plan, 300.0
    law = g.build_law(plan, "feedback", turn_radius=radius)
    assert isinstance(law, PathFollowerLaw)
    reference = _ReferenceLaw(g.PathFollower(plan, approach_distance=law.follower._approach_distance))
    whole = g.PathFollower(plan)  # the independent check: the closest point of the whole path, NumPy
    s, segments = whole._s_list, len(plan.path) - 1
    points, near = _flown_like(plan)
    agree = 0
    for k, ((e, n), close) in enumerate(zip(points, near)):
        command = law(g.LawState(e, n, 0.2 * k, 0.0, 52.0))
        expected = reference(e, n)
        assert type(command) is g.CourseCommand
        assert _bits(*command, law.along, law.cross_track) == _bits(*expected), f"tick {k}"
        i, t = whole._closest_array(e, n, 0, segments)
        if close and name != "hairpin":  # paths that do not come back near themselves: the same point
            assert _bits(law.along) == _bits(s[i] + t * (s[i + 1] - s[i])), f"tick {k}"
        agree += law.along == s[i] + t * (s[i + 1] - s[i])
    if name == "hairpin":  # the window kept the law on its leg where the whole path's closest point was not
        assert agree < len(points)


def test_bounded_is_the_follower_with_the_reach_of_search_reach():
    """Every branch: the scalar scan (clamped at either end or not), a window too large to scan one by
    one, no bound (far from the path, NaN before a first call), the whole window."""
    plan = _hairpin()
    f = g.PathFollower(plan, approach_distance=150.0)
    rng = np.random.default_rng(1)
    cases = [(30.0, 1500.0, 1500.0, math.nan, 0.0), (30.0, 1500.0, 1500.0, 0.0, 0.0), (1e4, 0.0, 0.0, 10.0, 5e3),
             (61.0, 3000.0, 3050.0, 12.0, 1.0), (0.0, 0.0, 0.0, 10.0, 0.0), (120.0, 0.0, plan.length, 10.0, 0.0)]
    for _ in range(400):
        s = rng.uniform(0.0, plan.length)
        e, n = plan.point_at(s) + rng.normal(0.0, 40.0, 2)
        cases.append((float(e), float(n), float(s + rng.normal(0.0, 5.0)), float(rng.choice([0.0, 10.4, 300.0])),
                      float(rng.normal(0.0, 40.0))))
    for e, n, hint, flown, cross in cases:
        reach = search_reach(flown, cross, f.max_curvature)
        expected = _reference_command(f, e, n, hint, reach)
        assert _bits(*f.bounded(e, n, hint, flown, cross)) == _bits(*expected), (e, n, hint, flown, cross)
        assert _bits(*f(e, n, hint, reach)) == _bits(*expected), (e, n, hint, reach)
