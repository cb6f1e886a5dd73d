"""guidance.plan for one threat anywhere in the plane: the closed-form plan as a path."""

import math

import numpy as np
import pytest

import guidance as g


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
        sol_cost = p.diagnostics["exact_cost"]
        assert p.method == "closed-form"
        assert g.path_exposure(p.path, [threat]) == pytest.approx(sol_cost, rel=1e-6)
        assert p.cost == pytest.approx(sol_cost, rel=1e-6)
        assert g.path_length(p.path) == pytest.approx(p.length, rel=1e-6)
        np.testing.assert_allclose(p.path[0], start, atol=1e-9)
        np.testing.assert_allclose(p.path[-1], goal, atol=1e-9)
        # departure course is the direction of the first segment, to within the chord's turn
        d = p.path[1] - p.path[0]
        chord_turn = abs(g.OpenLoopHeadingLaw(p)(*start).curvature) * math.hypot(*d)
        assert abs(g.wrap_angle(p.departure_course - math.atan2(d[0], d[1]))) <= chord_turn + 1e-9
        assert p.exposure_at(p.length) == pytest.approx(p.cost)
        assert not p.path.flags.writeable


def test_cost_scales_with_power_and_frame():
    base = g.plan((10000.0, 0.0), (10000 * math.cos(0.7), 10000 * math.sin(0.7)), [g.Radar(0.0, 0.0)])
    moved = g.plan((13000.0, -5000.0), (3000 + 10000 * math.cos(0.7), -5000 + 10000 * math.sin(0.7)),
                   [g.Radar(3000.0, -5000.0, power=4.0)])
    assert moved.cost == pytest.approx(4.0 * base.cost, rel=1e-9)
    mirrored = g.plan((10000.0, 0.0), (10000 * math.cos(0.7), -10000 * math.sin(0.7)), [g.Radar(0.0, 0.0)])
    assert mirrored.cost == pytest.approx(base.cost, rel=1e-12)
    np.testing.assert_allclose(mirrored.path[:, 1], -base.path[:, 1], atol=1e-6)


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
        assert math.dist(out.y[:, -1], p.point_at(s_end)) < 1e-6 * p.length
        mid = out.sol(0.5 * p.length)
        assert math.dist(mid, p.point_at(0.5 * p.length)) < 1e-6 * p.length


def test_heading_laws_agree_on_path_and_course_rate_is_derivative():
    threat, start, goal, p = next(_random_problems(9, 1))
    open_loop, feedback = g.OpenLoopHeadingLaw(p), g.FeedbackHeadingLaw(p)
    idx = np.arange(5, len(p.path) - 5, 97)
    c1, k1 = open_loop.commands(p.path[idx, 0], p.path[idx, 1])
    c2, k2 = feedback.commands(p.path[idx, 0], p.path[idx, 1])
    np.testing.assert_allclose(np.angle(np.exp(1j * (c1 - c2))), 0.0, atol=1e-9)
    np.testing.assert_allclose(k1, k2, rtol=1e-6, atol=1e-15)
    # curvature = d(course)/ds along the plan, by finite differences of the course profile
    course = np.unwrap(p.course)
    fd = np.gradient(course, p.arc_length)[idx]
    np.testing.assert_allclose(k1, fd, rtol=2e-3, atol=1e-3 * np.max(np.abs(fd)))
    # the scalar call equals the array call
    i = idx[3]
    assert open_loop(*p.path[i]).course == pytest.approx(c1[3])
    assert feedback(*p.path[i]).curvature == pytest.approx(k2[3])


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
    from guidance.plan import polyline_plan

    return polyline_plan(np.array([[5000.0, 0.0], [5000.0, 5000.0]]), (radar,), "test")


def test_inactive_max_length_keeps_closed_form():
    p = g.plan((10000.0, 0.0), (7071.0678, 7071.0678), [g.Radar(0.0, 0.0)], max_length=20000.0)
    assert p.method == "closed-form" and p.length < 20000.0


def test_no_optimum_reports_the_physical_infimum():
    with pytest.raises(g.NoOptimalPathError) as info:
        g.plan((10000.0, 0.0), (0.0, 10000.0), [g.Radar(0.0, 0.0, power=2.0)])
    assert info.value.infimum_cost == pytest.approx(2.0 * g.go_around_cost(10000.0, 10000.0), rel=1e-12)


@pytest.mark.parametrize("bearing", [0.7, -2.0])
@pytest.mark.parametrize("kind", [g.Radar, g.PassiveSensor])
def test_start_and_goal_on_one_ray_up_to_round_off(bearing, kind):
    """cos/sin round-off leaves theta_f ~ 1e-17 here: the plan must still be the radial segment."""
    u = np.array([math.cos(bearing), math.sin(bearing)])
    start, goal = 3e4 * u, 1e4 * u
    p = g.plan(start, goal, [kind(0.0, 0.0)])
    assert p.length == pytest.approx(2e4, rel=1e-12) and g.path_length(p.path) == pytest.approx(2e4, rel=1e-12)
    k = kind.exponent - 1
    assert p.cost == pytest.approx((1e4**-k - 3e4**-k) / k, rel=1e-9)
