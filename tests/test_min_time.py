"""guidance.kinematics.min_time against independent searches.

* Poses: the exhaustive search of tests/dubins_search.py (each word's one-parameter family, roots
  bracketed and bisected, every candidate flown by composing its segments).
* Points and circles: a search over the final course of the pose distance (the point/circle
  distance is the minimum over the free final course of the distance to a pose).
* Wind: the first sign change of D(T) - V T on a fine grid of T, and the ground track integrated as
  an ODE (scipy solve_ivp) from the path's controls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rosefly.guidance.kinematics import min_time as mt
from rosefly.guidance.kinematics.min_time.path import _pose_path
from rosefly.guidance.kinematics.min_time.wind import _wind_path
from rosefly.guidance.kinematics.min_time.words import _SIGN
from rosefly.guidance.errors import KinematicsError
from rosefly.guidance.frame import wrap_angle
from rosefly.guidance.geometry import Point, Pose, Wind

import dubins_search as ds

R = 1.0


def _queries(n, seed, span=5.0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-span, span, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(-span, span, (n, 2)),
            rng.uniform(-4, 4, n))


def test_dubins_lengths_agree_with_exhaustive_search():
    s, c0, g, c1 = _queries(20_000, 12)  # 2e4 queries (1e5 took 10 s): each of the six words wins 655 to 4919 times
    lengths, _ = mt.dubins_lengths(s, c0, g, c1, R)
    best, k = mt.shortest_word(lengths)
    found = ds.exhaustive_min(s[:, 0], s[:, 1], np.pi / 2 - c0, g[:, 0], g[:, 1], np.pi / 2 - c1, R, mt.WORDS,
                              grid=12)
    search_best = np.nanmin(found, axis=1)
    # Observed max relative difference 2.4e-14 (bisection to 9e-14 rad).
    assert np.max(np.abs(search_best - best) / best) < 1e-9
    # The chosen word is never longer than another feasible one, of any of the six words.
    assert np.all(best <= np.nanmin(np.where(np.isnan(found), np.inf, found), axis=1) * (1 + 1e-12))
    # Each closed-form word the search also finds has the same length or a longer one (the search
    # also finds a word's other construction, e.g. a CCC middle arc < pi, which is never optimal).
    both = ~np.isnan(lengths) & ~np.isnan(found)
    assert np.all(found[both] <= lengths[both] * (1 + 1e-9))
    assert np.array_equal(np.isnan(lengths[:, :4]), np.isnan(found[:, :4]))  # CSC: exist iff found


def test_scalar_and_paths_reach_the_goal_pose():
    s, c0, g, c1 = _queries(3000, 7)
    lengths, _ = mt.dubins_lengths(s, c0, g, c1, 150.0)
    best, k = mt.shortest_word(lengths)
    for i in range(len(s)):
        p = mt.shortest_path_to_pose(Pose(*s[i], c0[i]), Pose(*g[i], c1[i]), 150.0)
        assert p.length == pytest.approx(best[i], rel=1e-12)
        assert p.word == mt.WORDS[k[i]]
        e = p.end()
        assert math.hypot(e[0] - g[i, 0], e[1] - g[i, 1]) < 1e-9 * 150.0 * 10
        assert abs(wrap_angle(e[2] - c1[i])) < 1e-10


def _golden_min(f, lo, hi, iterations=60):
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = lo.copy(), hi.copy()
    c, d = b - gr * (b - a), a + gr * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        left = fc < fd
        a, b = np.where(left, a, c), np.where(left, d, b)
        new = np.where(left, b - gr * (b - a), a + gr * (b - a))
        fn = f(new)
        c, d = np.where(left, new, d), np.where(left, c, new)
        fc, fd = np.where(left, fn, fd), np.where(left, fc, fn)
    # The minimum may sit at a jump of the distance (a word ceasing to exist just past it), so
    # the best value seen is returned, not the value at the bracket's midpoint.
    return np.minimum(f(0.5 * (a + b)), np.minimum(fc, fd))


def _search_over_final_course(s, c0, target, nu, r, grid=360):
    """min over the entry course psi of the Dubins distance to (target - nu u(psi), psi)."""
    n = len(s)

    def dist(psi):
        entry = target - nu[:, None] * np.stack([np.sin(psi), np.cos(psi)], axis=-1)
        return mt.shortest_word(mt.dubins_lengths(s, c0, entry, psi, r, segments=False)[0])[0]
    psi = np.linspace(0.0, 2 * np.pi, grid, endpoint=False)
    table = np.stack([dist(np.full(n, p)) for p in psi], axis=1)
    k = np.argmin(table, axis=1)
    step = 2 * np.pi / grid
    return np.minimum(_golden_min(dist, psi[k] - step, psi[k] + step), table.min(axis=1))


def test_point_target_against_search_over_final_course():
    rng = np.random.default_rng(3)
    n = 10_000
    s, c0, p = rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(-3, 3, (n, 2))
    nu = np.zeros(n)
    lengths, _ = mt.point_lengths(s, c0, p, R, nu)
    best, k = mt.shortest_word(lengths)
    search = _search_over_final_course(s, c0, p, nu, R)
    # Observed 1e-14.
    assert np.max(np.abs(best - search) / search) < 1e-9


def test_circle_target_against_search_over_final_course():
    rng = np.random.default_rng(4)
    n = 10_000
    s, c0, p = rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(-3, 3, (n, 2))
    nu = rng.uniform(0.0, 2.0, n)
    outside = np.hypot(*(p - s).T) > nu
    s, c0, p, nu = s[outside], c0[outside], p[outside], nu[outside]
    lengths, seg = mt.point_lengths(s, c0, p, R, nu)
    best, k = mt.shortest_word(lengths)
    search = _search_over_final_course(s, c0, p, nu, R)
    rel = (best - search) / search
    # Never longer than anything the search finds.
    assert np.max(rel) < 1e-9
    # A 1-deg grid of the entry course misses the optimum in a narrow valley: when the optimal dash
    # is nearly zero (the target near the critical circle, or the start near the circle) a small
    # change of the entry course needs a loop. For those queries (0.3 %) the search is done again on
    # a 0.018-deg grid, and the pose the closed form ends on is checked to be reached by a Dubins
    # path of the closed form's length (so the closed form is a shortest path to a pose on the
    # circle, and nothing on the grid is shorter). Observed: 3 of 9011 queries still need the latter.
    again = np.abs(rel) > 1e-9
    assert np.mean(again) < 0.01
    idx = np.nonzero(again)[0]
    fine = _search_over_final_course(s[idx], c0[idx], p[idx], nu[idx], R, grid=20000)
    assert np.all(best[idx] <= fine * (1 + 1e-9))
    for i in idx[np.abs(best[idx] - fine) > 1e-9 * fine]:
        w = mt.POINT_WORDS[k[i]]
        path = mt.MinTimePath(tuple(s[i]), float(c0[i]), R, w, tuple(seg[i, k[i], :2]))
        e = path.end()
        # the entry course may sit where a word just ceases to exist: look a hair either side too
        psi = e[2] + np.array([-1e-10, 0.0, 1e-10])
        entry = p[i] - nu[i] * np.stack([np.sin(psi), np.cos(psi)], axis=-1)
        d, _ = mt.shortest_word(mt.dubins_lengths(np.broadcast_to(s[i], (3, 2)), np.full(3, c0[i]), entry, psi,
                                                  R)[0])
        assert np.min(d) == pytest.approx(best[i], rel=1e-7)  # a hair of course moves the end by 1e-10 R


def test_circle_paths_end_heading_at_the_target_and_type_1_is_turn_then_dash():
    rng = np.random.default_rng(8)
    types = []
    for _ in range(2000):
        s, c0, p, nu = rng.uniform(-3, 3, 2), rng.uniform(-4, 4), rng.uniform(-3, 3, 2), rng.uniform(0, 2)
        if math.hypot(*(p - s)) <= nu:
            with pytest.raises(KinematicsError, match="inside the look range"):
                mt.shortest_path_to_circle(Pose(*s, c0), Point(*p), nu, R)
            continue
        path = mt.shortest_path_to_circle(Pose(*s, c0), Point(*p), nu, R)
        e = path.end()
        assert math.hypot(p[0] - e[0], p[1] - e[1]) == pytest.approx(nu, abs=1e-9)
        assert abs(wrap_angle(math.atan2(p[0] - e[0], p[1] - e[1]) - e[2])) < 1e-7 or nu < 1e-9
        # Prop. 7.5.1 / Theorem 7.5.1: outside the critical circle, turn then dash; inside, a swerve.
        assert path.word in (("LS", "RS") if path.problem_type == 1 else ("LR", "RL"))
        types.append(path.problem_type)
    assert 1 in types and 2 in types


@pytest.mark.parametrize("d,phi", [(1.5, 0.1), (2.0, 0.3), (2.5, 0.05), (1.2, -0.1), (1.8, 0.45)])
def test_swerve_eq_7_11_holds_and_eq_7_12_needs_d2_minus_r2(d, phi):
    """Fig. 7.7: left circle centred at the origin, the vehicle at (R, 0) heading north, Pf inside the right circle."""
    target = (d * math.cos(phi), d * math.sin(phi))
    assert (target[0] - 2) ** 2 + target[1] ** 2 < 1
    path = mt.shortest_path_to_point(Pose(1.0, 0.0, 0.0), Point(*target), R)
    lengths, _ = mt.point_lengths(np.array([1.0, 0.0]), 0.0, np.array(target), R)
    alpha = math.acos((5 - d * d) / 4)
    beta = math.acos((3 / d + d) / 4)
    assert path.word == "LR"  # Theorem 7.4.1: the swerve wins
    assert path.length == pytest.approx(beta + phi + 2 * math.pi - alpha, rel=1e-12)  # Eq. 7.11
    # Theorem 7.4.1's turns: left phi + beta, right 2 pi - alpha (the transcript prints 2 pi - beta).
    assert path.segments[0] == pytest.approx(phi + beta, rel=1e-12)
    assert path.segments[1] == pytest.approx(2 * math.pi - alpha, rel=1e-12)
    assert path.segments[1] != pytest.approx(2 * math.pi - beta, rel=1e-3)
    # Eq. 7.12, turn left then dash: the dash is sqrt(d**2 - R**2), not the printed sqrt(d**2 + R**2).
    ls = lengths[0]
    assert ls == pytest.approx(2 * math.pi + phi - math.acos(1 / d) + math.sqrt(d * d - 1), rel=1e-12)
    assert ls != pytest.approx(2 * math.pi + phi - math.acos(1 / d) + math.sqrt(d * d + 1), rel=1e-3)
    assert ls > path.length  # Prop. 7.4.3


def test_plan_is_a_polyline_with_exact_course_and_length():
    path = mt.shortest_path_to_pose(Pose(0.0, 0.0, 0.3), Pose(900.0, -400.0, 2.0), 250.0)
    plan = path.plan()
    assert plan.method == "min-time"
    assert plan.length == pytest.approx(path.length, rel=1e-15)
    # The sampled polyline is shorter than the arcs by the chord error, (R dth**2 / 24) per chord.
    n_arcs = sum(np.ceil(x / (250.0 * math.radians(2.0))) for x, w in zip(path.segments, path.word) if w != "S")
    chord_deficit = n_arcs * 250.0 * math.radians(2.0) ** 3 / 24.0
    assert plan.arc_length[-1] == pytest.approx(path.length - chord_deficit, rel=1e-3)
    e = path.end()
    assert plan.path[-1] == pytest.approx(e[:2], abs=1e-9)
    assert plan.arrival_course == pytest.approx(e[2], abs=1e-12)
    assert plan.departure_course == pytest.approx(0.3, abs=1e-12)
    assert plan.solution is path and plan.details["time"] == path.time


def _ode_end(path):
    """Ground end of a path by integrating x' = V u(theta) + w, theta' = s V / R segment by segment."""
    v, w, r = path.airspeed, path.wind, path.turn_radius
    th = math.pi / 2 - mt.air_heading(path.course, v, Wind(*w))
    state = np.array([path.start[0], path.start[1], th])
    for kind, length in zip(path.word, path.segments):
        rate = 0.0 if kind == "S" else _SIGN[kind] * v / r

        def rhs(t, y):
            return [v * math.cos(y[2]) + w[0], v * math.sin(y[2]) + w[1], rate]
        state = solve_ivp(rhs, (0.0, length / v), state, rtol=1e-11, atol=1e-9).y[:, -1]
    vx, vy = v * math.cos(state[2]) + w[0], v * math.sin(state[2]) + w[1]
    return state[0], state[1], math.atan2(vx, vy)


def test_zero_wind_is_the_calm_path_exactly():
    s, c0, g, c1 = _queries(200, 21, span=2000.0)
    t, res = mt.wind_times(s, c0, g, c1, 300.0, 50.0, (0.0, 0.0))
    calm, _ = mt.shortest_word(mt.dubins_lengths(s, c0, g, c1, 300.0)[0])
    assert np.array_equal(t, calm / 50.0)
    p = mt.shortest_path_in_wind(Pose(*s[0], c0[0]), Pose(*g[0], c1[0]), 300.0, 50.0, Wind(0.0, 0.0))
    q = mt.shortest_path_to_pose(Pose(*s[0], c0[0]), Pose(*g[0], c1[0]), 300.0)
    assert p.word == q.word and p.segments == q.segments


def test_wind_paths_reach_the_ground_pose_at_the_first_root():
    rng = np.random.default_rng(5)
    n, v, r = 300, 50.0, 300.0
    s, c0, g, c1 = _queries(n, 22, span=3000.0)
    ang = rng.uniform(0, 2 * np.pi, n)
    speeds = rng.uniform(0.0, 15.0, n)
    for i in range(n):
        w = (speeds[i] * math.sin(ang[i]), speeds[i] * math.cos(ang[i]))
        t, res = mt.wind_times(s[i], c0[i], g[i], c1[i], r, v, w)
        # Brute force: every word's L_w(T) - V T on a fine grid of T (step 2e-4 of the bound); the
        # earliest change of sign of any word that is a crossing, not a jump (a step of less than
        # 3 (V + |w|) dT: a path's length changes by at most that while its goal drifts).
        hg = np.linspace(0.0, (math.hypot(*(g[i] - s[i])) + 4 * math.pi * r) / (v - speeds[i]), 5001)
        h0, h1 = mt.air_heading(c0[i], v, Wind(*w)), mt.air_heading(c1[i], v, Wind(*w))
        goal_air = g[i][None, :] - np.outer(hg, w)
        lw = mt.dubins_lengths(np.broadcast_to(s[i], goal_air.shape), np.full(len(hg), h0), goal_air,
                               np.full(len(hg), h1), r, segments=False)[0] - v * hg[:, None]
        step = hg[1] - hg[0]
        cross = (lw[:-1] > 0) & (lw[1:] <= 0) & (np.abs(lw[1:] - lw[:-1]) < 3 * (v + speeds[i]) * step)
        first = min(hg[np.argmax(cross[:, j])] for j in range(6) if cross[:, j].any())
        assert first - 1e-9 <= float(t) <= first + step + 1e-9
        assert float(res) < 1e-6
        path = mt.shortest_path_in_wind(Pose(*s[i], c0[i]), Pose(*g[i], c1[i]), r, v, Wind(*w))
        assert path.time == pytest.approx(float(t), rel=1e-9)
        e = path.end()
        assert math.hypot(e[0] - g[i, 0], e[1] - g[i, 1]) < 1e-6
        assert abs(wrap_angle(e[2] - c1[i])) < 1e-9
        if i < 15:  # the ODE is slow: a few
            o = _ode_end(path)
            assert math.hypot(o[0] - g[i, 0], o[1] - g[i, 1]) < 1e-5
            assert abs(wrap_angle(o[2] - c1[i])) < 1e-7


def test_wind_roots_are_exact_for_every_query():
    s, c0, g, c1 = _queries(20_000, 23, span=3000.0)
    t, res = mt.wind_times(s, c0, g, c1, 300.0, 50.0, (7.0, -7.0))
    # D(T) jumps (a word appears, disappears or an arc wraps) in ~3 % of queries; those are solved
    # word by word, so every arrival is exact (observed max 3e-12 m).
    assert np.max(res) < 1e-6


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="turn_radius"):
        mt.dubins_lengths([0, 0], 0.0, [1, 1], 0.0, -1.0)
    with pytest.raises(ValueError, match="below the airspeed"):
        mt.wind_times([0, 0], 0.0, [1000, 0], 0.0, 100.0, 20.0, (30.0, 0.0))


def test_infeasible_kinematics_is_a_kinematics_error_and_still_a_value_error():
    s, c0, g, c1 = _queries(4, 31, span=2000.0)
    for wind in ((50.0, 0.0), (40.0, -40.0)):  # as strong as the airspeed, and stronger
        with pytest.raises(KinematicsError, match="below the airspeed"):
            mt.wind_times(s, c0, g, c1, 300.0, 50.0, wind)
        with pytest.raises(ValueError):
            mt.shortest_path_in_wind(Pose(*s[0], c0[0]), Pose(*g[0], c1[0]), 300.0, 50.0, Wind(*wind))
    with pytest.raises(KinematicsError, match="crosswind"):  # the wind triangle has no solution
        mt.air_heading(0.0, 20.0, Wind(25.0, 0.0))
    with pytest.raises(KinematicsError, match="inside the look range"):  # an unreachable leg
        mt.shortest_path_to_circle(Pose(0.0, 0.0, 0.0), Point(100.0, 0.0), 450.0, 300.0)
    assert issubclass(KinematicsError, ValueError)
    with pytest.raises(ValueError, match="turn_radius") as bad:  # a bad argument is not infeasible kinematics
        mt.shortest_path_to_pose(Pose(0.0, 0.0, 0.0), Pose(900.0, 0.0, 0.0), -1.0)
    assert not isinstance(bad.value, KinematicsError)


def test_the_pose_functions_are_the_plain_number_paths_bit_for_bit():
    s, c0, g, c1 = _queries(50, 32, span=3000.0)
    c0, c1 = np.arctan2(np.sin(c0), np.cos(c0)), np.arctan2(np.sin(c1), np.cos(c1))  # a Pose keeps these as given
    for i in range(len(s)):
        a = mt.shortest_path_to_pose(Pose(*s[i], c0[i]), Pose(*g[i], c1[i]), 300.0)
        b = _pose_path(s[i], c0[i], g[i], c1[i], 300.0)
        assert (a.start, a.course, a.word, a.segments) == (b.start, b.course, b.word, b.segments)
        a = mt.shortest_path_in_wind(Pose(*s[i], c0[i]), Pose(*g[i], c1[i]), 300.0, 50.0, Wind(6.0, -8.0))
        b = _wind_path(s[i], c0[i], g[i], c1[i], 300.0, 50.0, (6.0, -8.0))
        assert (a.word, a.segments, a.time) == (b.word, b.segments, b.time)
