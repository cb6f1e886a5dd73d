"""guidance.plan for one threat anywhere in the plane: the closed-form plan as a path."""

import math

import numpy as np
import pytest

from rosefly import guidance as g

from quadrature import quadrature_exposure

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

def _w_map_exposure(threat, start, points):
    """Exposure along the optimum from ``start`` to each point of it, by hand (Sec. 3.3).

    Under ``w = z**-k`` (z relative to the threat) the exposure is ``|dw| / k`` and the optimum is
    the straight segment in w: the exposure to a point of it is ``power |w - w_start| / k``.
    """
    k = threat.exponent - 1
    z = (np.asarray(points, dtype=float) - threat.position) @ np.array([1.0, 1j])
    z_start = complex(start[0] - threat.east, start[1] - threat.north)
    return threat.power * np.abs(z**-k - z_start**-k) / k


def _random_problems(seed, count):
    rng = np.random.default_rng(seed)
    found = 0
    while found < count:
        kind = g.Radar if rng.random() < 0.5 else g.PassiveSensor
        threat = kind(*rng.normal(size=2) * 3000.0, power=rng.uniform(0.5, 3.0))
        start = threat.position + rng.normal(size=2) * 8000.0
        goal = threat.position + rng.normal(size=2) * 8000.0
        try:
            p = g.plan(start, goal, [threat])
        except g.NoOptimalPathError:
            continue
        found += 1
        yield threat, start, goal, p


def test_random_plans_are_consistent():
    for threat, start, goal, p in _random_problems(1, 60):
        exact = float(_w_map_exposure(threat, start, [goal])[0])
        assert p.method == "closed-form"
        # the plan's cost is the exposure of its polyline (quadrature: observed 9.6e-14; 10x) ...
        assert p.cost == pytest.approx(quadrature_exposure(p.path, [threat]), rel=1e-12, abs=0.0)
        # ... which samples the optimum finely: observed 1.8e-7 above the exact optimum; 5x
        assert p.cost == pytest.approx(exact, rel=1e-6, abs=0.0) and p.cost >= exact
        assert p.diagnostics["exact_cost"] == pytest.approx(exact, rel=1e-14, abs=0.0)  # observed 6.7e-16; 15x
        # the exposure profile along the plan is the w-map's at every vertex (observed 1.8e-7 of the cost)
        np.testing.assert_allclose(p.exposure_at(p.arc_length), _w_map_exposure(threat, start, p.path),
                                   rtol=0.0, atol=1e-6 * exact)
        assert g.path_length(p.path) == pytest.approx(p.length, rel=1e-6, abs=0.0)  # chords vs Remark 3.8.2: observed 6e-7
        np.testing.assert_allclose(p.path[0], start, atol=1e-9)
        np.testing.assert_allclose(p.path[-1], goal, atol=1e-9)
        # departure course is the direction of the first segment, to within the chord's turn
        d = p.path[1] - p.path[0]
        chord_turn = abs(g.OpenLoopHeadingLaw(p)(*start).curvature) * math.hypot(*d)
        assert abs(g.wrap_angle(p.departure_course - math.atan2(d[0], d[1]))) <= chord_turn + 1e-9
        assert not p.path.flags.writeable


def test_cost_scales_with_power_and_frame():
    base = g.plan((10000.0, 0.0), (10000 * math.cos(0.7), 10000 * math.sin(0.7)), [g.Radar(0.0, 0.0)])
    moved = g.plan((13000.0, -5000.0), (3000 + 10000 * math.cos(0.7), -5000 + 10000 * math.sin(0.7)),
                   [g.Radar(3000.0, -5000.0, power=4.0)])
    assert moved.cost == pytest.approx(4.0 * base.cost, rel=2e-14, abs=0.0)  # observed 1.3e-15; 15x
    mirrored = g.plan((10000.0, 0.0), (10000 * math.cos(0.7), -10000 * math.sin(0.7)), [g.Radar(0.0, 0.0)])
    assert mirrored.cost == pytest.approx(base.cost, rel=1e-15, abs=0.0)  # observed 0: the mirror is exact
    np.testing.assert_allclose(mirrored.path[:, 1], -base.path[:, 1], atol=1e-11)  # observed 0 m
    np.testing.assert_allclose(mirrored.path[:, 0], base.path[:, 0], atol=1e-11)


def test_perturbations_never_lower_the_cost():
    rng = np.random.default_rng(3)
    for threat, start, goal, p in _random_problems(2, 12):
        s = p.arc_length / p.length
        tangent = np.gradient(p.path, axis=0)
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
        normal /= np.hypot(*normal.T)[:, None]
        for _ in range(8):
            bump = sum(rng.normal() * np.sin((m + 1) * math.pi * s) / (m + 1) for m in range(4))
            amplitude = rng.choice([1e-3, 1e-2, 5e-2]) * p.length
            perturbed = p.path + (amplitude * bump)[:, None] * normal
            assert g.path_exposure(perturbed, [threat]) > p.cost


@pytest.mark.parametrize("law", ["open-loop", "feedback"])
def test_heading_law_integrated_as_ode_reproduces_path(law):
    from scipy.integrate import solve_ivp

    for threat, start, goal, p in _random_problems(5, 6):
        command = g.heading_law(p, law)

        def rhs(_, y):
            c = command(y[0], y[1])
            return [math.sin(c.course), math.cos(c.course)]

        # up to just short of the goal, where the feedback law's re-solved problem degenerates
        s_end = p.length * (1.0 - 1e-3)
        out = solve_ivp(rhs, (0.0, s_end), start, method="DOP853", rtol=1e-10, atol=1e-10 * p.length,
                        dense_output=True)
        # the polyline's chords against the curve: observed 3.1e-7 of the length; 3x
        assert math.dist(out.y[:, -1], p.point_at(s_end)) < 1e-6 * p.length
        mid = out.sol(0.5 * p.length)
        assert math.dist(mid, p.point_at(0.5 * p.length)) < 1e-6 * p.length


def test_heading_laws_agree_on_path_and_course_rate_is_derivative():
    threat, start, goal, p = next(_random_problems(9, 1))
    open_loop, feedback = g.OpenLoopHeadingLaw(p), g.FeedbackHeadingLaw(p)
    idx = np.arange(5, len(p.path) - 5, 97)
    c1, k1 = open_loop.commands(p.path[idx, 0], p.path[idx, 1])
    c2, k2 = feedback.commands(p.path[idx, 0], p.path[idx, 1])
    # two formulas, one path: observed 1.8e-15 rad and 4e-15 relative; 10x
    np.testing.assert_allclose(np.angle(np.exp(1j * (c1 - c2))), 0.0, atol=2e-14)
    np.testing.assert_allclose(k1, k2, rtol=4e-14, atol=0.0)
    # curvature = d(course)/ds along the plan, by finite differences of the course profile
    course = np.unwrap(p.course)
    fd = np.gradient(course, p.arc_length)[idx]
    np.testing.assert_allclose(k1, fd, rtol=1e-6, atol=1e-10)  # observed 6.1e-8 relative, 1.2e-11 rad/m
    # the scalar (math) and array (NumPy) implementations: observed 2.2e-16; 50x
    i = idx[3]
    assert open_loop(*p.path[i]).course == pytest.approx(c1[3], abs=1e-14)
    assert feedback(*p.path[i]).curvature == pytest.approx(k2[3], rel=1e-14, abs=0.0)


def test_feedback_corrects_a_displacement():
    p = g.plan((10000.0, 0.0), (7071.0678, 7071.0678), [g.Radar(0.0, 0.0)])
    law = g.FeedbackHeadingLaw(p)
    # displaced outward from the path, the re-solved optimum from there still reaches the goal
    from scipy.integrate import solve_ivp

    start = p.point_at(0.3 * p.length) * 1.05
    reached = lambda _, y: math.dist(y, p.goal) - 1.0  # noqa: E731
    reached.terminal = True
    out = solve_ivp(lambda _, y: [math.sin(law(*y).course), math.cos(law(*y).course)], (0.0, 2 * p.length),
                    start, rtol=1e-8, events=reached)
    assert out.status == 1  # terminated by reaching 1 m of the goal
    assert out.t[-1] < 0.75 * p.length  # and without a detour


def test_plan_errors():
    radar = g.Radar(100.0, 200.0)
    with pytest.raises(g.PlanningError, match="start .* lies on a radar"):
        g.plan((100.0, 200.0), (5000.0, 0.0), [radar])
    with pytest.raises(g.PlanningError, match="goal .* lies on a radar"):
        g.plan((5000.0, 0.0), (100.0, 200.0), [radar])
    with pytest.raises(g.NoOptimalPathError, match="max_length"):
        g.plan((10000.0, 0.0), (0.0, 10000.0), [g.Radar(0.0, 0.0)])
    with pytest.raises(g.PlanningError, match="same point"):
        g.plan((1.0, 1.0), (1.0, 1.0), [radar])
    with pytest.raises(g.PlanningError, match="unknown planning method"):
        g.plan((1.0, 1.0), (2.0, 1.0), [radar], method="magic")
    with pytest.raises(g.PlanningError, match="max_length must be"):
        g.plan((1.0, 1.0), (2.0, 1.0), [radar], max_length=-3.0)
    with pytest.raises(ValueError, match="heading laws fly closed-form plans"):
        g.OpenLoopHeadingLaw(_polyline_plan(radar))


def _polyline_plan(radar):
    from rosefly.guidance.plan import polyline_plan

    return polyline_plan(np.array([[5000.0, 0.0], [5000.0, 5000.0]]), (radar,), "test")


def test_inactive_max_length_keeps_closed_form():
    p = g.plan((10000.0, 0.0), (7071.0678, 7071.0678), [g.Radar(0.0, 0.0)], max_length=20000.0)
    assert p.method == "closed-form" and p.length < 20000.0


def test_no_optimum_reports_the_physical_infimum():
    with pytest.raises(g.NoOptimalPathError) as info:
        g.plan((10000.0, 0.0), (0.0, 10000.0), [g.Radar(0.0, 0.0, power=2.0)])
    # Eq. 3.45 by hand: power (Ro**-3 + Rf**-3) / 3 with Ro = Rf = 10 km
    assert info.value.infimum_cost == pytest.approx(2.0 * 2.0e-12 / 3.0, rel=1e-15, abs=0.0)


@pytest.mark.parametrize("bearing", [0.7, -2.0])
@pytest.mark.parametrize("kind", [g.Radar, g.PassiveSensor])
def test_start_and_goal_on_one_ray_up_to_round_off(bearing, kind):
    """cos/sin round-off leaves theta_f ~ 1e-17 here: the plan must still be the radial segment."""
    u = np.array([math.cos(bearing), math.sin(bearing)])
    start, goal = 3e4 * u, 1e4 * u
    p = g.plan(start, goal, [kind(0.0, 0.0)])
    # observed 0 and 2.8e-15 (length), 4.4e-15 (cost, against Eq. 3.44 by hand); 10x or more
    assert p.length == pytest.approx(2e4, rel=3e-14, abs=0.0) and g.path_length(p.path) == pytest.approx(2e4, rel=3e-14, abs=0.0)
    k = kind.exponent - 1
    assert p.cost == pytest.approx((1e4**-k - 3e4**-k) / k, rel=5e-14, abs=0.0)
