"""App. B, radar exposure maximisation (issue 25 item 4): the extremals of Eq. B.5 by quadrature of the first
integral, checked by an independent ODE shooting of the Euler-Lagrange equation and by a fine direct
optimisation; the dissertation's Fig. B.2 value (l ~ 0.8418 at lambda = -8.9) is not reproduced, and the test
pins what is (see rosefly.guidance.analysis.exposure_max).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize

from rosefly.guidance.analysis.exposure_max import FIG_B2_THETA_F, exposure_extremals


def _shoot(lam, theta_f, delta):
    """Integrate the Euler-Lagrange equation of integral f ds, f = r^-4 - lam (unit speed: f psi' = grad f . n),
    from A = (1, 0) with heading chord + delta, until the polar angle reaches theta_f: (r there - 1, length)."""
    def rhs(s, z):
        x, y, psi = z
        r2 = x * x + y * y
        f = r2**-2 - lam
        gx, gy = -4.0 * x * r2**-3, -4.0 * y * r2**-3
        return [math.cos(psi), math.sin(psi), (-gx * math.sin(psi) + gy * math.cos(psi)) / f]

    event = lambda s, z: math.atan2(z[1], z[0]) - theta_f  # noqa: E731
    event.terminal, event.direction = True, 1
    psi0 = math.pi / 2 + theta_f / 2 + delta
    sol = solve_ivp(rhs, (0.0, 3.0), [1.0, 0.0, psi0], events=event, rtol=1e-12, atol=1e-13, max_step=0.01)
    if not sol.t_events[0].size:
        return math.nan, math.nan
    x, y, _ = sol.y_events[0][0]
    return math.hypot(x, y) - 1.0, float(sol.t_events[0][0])


def _shot_lengths(lam, theta_f, low=0.005, high=1.2):
    """Every delta in (low, high) rad whose shot ends at unit range, and its path length."""
    deltas = np.linspace(low, high, 80)
    miss = [_shoot(lam, theta_f, d)[0] for d in deltas]
    out = []
    for a, b, ma, mb in zip(deltas[:-1], deltas[1:], miss[:-1], miss[1:]):
        if math.isfinite(ma) and math.isfinite(mb) and ma * mb < 0:
            d = brentq(lambda x: _shoot(lam, theta_f, x)[0], a, b, xtol=1e-13)
            out.append(_shoot(lam, theta_f, d)[1])
    return sorted(out)


@pytest.mark.parametrize("lam", [8.9, 12.0])
def test_the_maximising_extremals_agree_with_an_ode_shooting(lam):
    extremals = exposure_extremals(FIG_B2_THETA_F, lam)
    assert len(extremals) == 2 and all(e.legendre_max for e in extremals)
    assert [e.length for e in sorted(extremals, key=lambda e: e.length)] == pytest.approx(
        _shot_lengths(lam, FIG_B2_THETA_F), rel=1e-7)
    for e in extremals:  # the path reaches B and its polyline length is the integral's
        assert e.path[-1] == pytest.approx([math.cos(FIG_B2_THETA_F), math.sin(FIG_B2_THETA_F)], abs=1e-9)
        assert float(np.sum(np.hypot(*np.diff(e.path, axis=0).T))) == pytest.approx(e.length, rel=1e-4)


def test_fig_b2_as_printed_is_not_reproduced_and_what_is():
    (minimiser,) = exposure_extremals(FIG_B2_THETA_F, -8.9)  # Eq. B.5's sign as printed
    assert not minimiser.legendre_max
    assert minimiser.length == pytest.approx(0.769545, abs=2e-6)
    assert _shot_lengths(-8.9, FIG_B2_THETA_F) == []  # none bows towards the radar
    assert minimiser.length == pytest.approx(_shot_lengths(-8.9, FIG_B2_THETA_F, -0.6, -0.001)[0], rel=1e-7)
    near, far = exposure_extremals(FIG_B2_THETA_F, 8.9)
    assert (near.length, far.length) == pytest.approx((0.787950, 0.878072), abs=2e-6)
    # the printed l ~ 0.8418 is the far branch at lambda = 8.242, near the fold at lambda_c = 8.093
    assert exposure_extremals(FIG_B2_THETA_F, 8.242048)[-1].length == pytest.approx(0.8418, abs=1e-6)
    assert exposure_extremals(FIG_B2_THETA_F, 8.09) == ()
    assert len(exposure_extremals(FIG_B2_THETA_F, 8.1)) == 2


OPTIONS = {"maxiter": 50000, "maxfun": 10**7, "ftol": 1e-15, "gtol": 1e-12}


def _augmented(r_inner, lam, n):
    theta = np.linspace(0.0, FIG_B2_THETA_F, n + 1)
    r = np.concatenate([[1.0], r_inner, [1.0]])
    x, y = r * np.cos(theta), r * np.sin(theta)
    ds = np.hypot(np.diff(x), np.diff(y))
    rm = 0.5 * (r[1:] + r[:-1])
    return float(np.sum(ds * (rm**-4 - lam))), float(np.sum(ds))


@pytest.mark.accept  # a fine direct optimisation, 4-6 s: make accept (the ODE shooting checks stay in make test)
def test_the_near_branch_is_a_local_maximum_and_the_minimiser_a_minimum_by_direct_optimisation():
    n = 100
    near = exposure_extremals(FIG_B2_THETA_F, 8.9)[0]
    res = minimize(lambda r: -_augmented(r, 8.9, n)[0], np.full(n - 1, 0.85), method="L-BFGS-B",
                   bounds=[(0.65, 1.2)] * (n - 1), options=OPTIONS)
    assert _augmented(res.x, 8.9, n)[1] == pytest.approx(near.length, rel=2e-3)
    assert res.x.min() == pytest.approx(near.r_min, abs=3e-3)
    low = exposure_extremals(FIG_B2_THETA_F, -8.9)[0]
    res = minimize(lambda r: _augmented(r, -8.9, n)[0], np.full(n - 1, 0.97), method="L-BFGS-B",
                   bounds=[(0.5, 2.0)] * (n - 1), options=OPTIONS)
    assert _augmented(res.x, -8.9, n)[1] == pytest.approx(low.length, rel=2e-3)


def test_refusals():
    with pytest.raises(ValueError, match="theta_f"):
        exposure_extremals(0.0, 8.9)
    with pytest.raises(ValueError, match="lambda"):
        exposure_extremals(FIG_B2_THETA_F, -1.0)
