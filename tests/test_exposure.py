"""The exact polyline exposure against adaptive quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rosefly import guidance as g

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")


def _quad_segment(a, b, threat):
    length = math.hypot(*(np.subtract(b, a)))
    direction = (np.asarray(b) - np.asarray(a)) / length
    value, _ = quad(lambda s: float(threat.rate(np.asarray(a) + s * direction)), 0.0, length,
                    epsabs=0.0, epsrel=1e-13, limit=500)
    return value


@pytest.mark.parametrize("threat", [g.Radar(0.3, -0.2, power=2.0), g.PassiveSensor(-1.0, 0.5, power=0.7)])
def test_segment_exposure_matches_quadrature(threat):
    rng = np.random.default_rng(7)
    for _ in range(150):
        a = rng.normal(size=2) * 3.0
        b = a + rng.normal(size=2) * rng.choice([1e-3, 0.1, 1.0, 5.0])
        exact = float(g.segment_exposure(a, b, threat))
        # observed 3.1e-12 (short segments far out lose digits in the angle differences); 10x
        assert exact == pytest.approx(_quad_segment(a, b, threat), rel=3e-11, abs=0.0)


def test_near_radial_segments_do_not_cancel():
    radar = g.Radar(0.0, 0.0)
    radial = (1.0 - 1.0 / 27.0) / 3.0  # int_1^3 du / u^4
    for h in (0.0, 1e-14, 1e-10, 1e-7):  # observed 1.3e-14 (h = 1e-7: the series branch); 10x
        assert float(g.segment_exposure([1.0, h], [3.0, h], radar)) == pytest.approx(radial, rel=1.3e-13, abs=0.0)
        # the same segment flown inwards
        assert float(g.segment_exposure([3.0, h], [1.0, h], radar)) == pytest.approx(radial, rel=1.3e-13, abs=0.0)
    passive = g.PassiveSensor(0.0, 0.0)
    assert float(g.segment_exposure([-3.0, 1e-12], [-1.0, 1e-12], passive)) == pytest.approx(2.0 / 3.0, rel=3e-15, abs=0.0)


def test_segment_through_threat_is_infinite():
    radar = g.Radar(0.0, 0.0)
    assert np.isinf(g.segment_exposure([-1.0, 0.0], [1.0, 0.0], radar))
    assert np.isinf(g.segment_exposure([0.0, 0.0], [1.0, 0.0], radar))


def test_path_exposure_sums_threats_and_powers():
    path = np.array([[0.0, 5.0], [3.0, 4.0], [6.0, 6.0], [9.0, 5.0]])
    threats = [g.Radar(2.0, 0.0, power=3.0), g.PassiveSensor(5.0, 1.0, power=0.5)]
    by_quad = sum(_quad_segment(path[i], path[i + 1], t) for t in threats for i in range(3))
    assert g.path_exposure(path, threats) == pytest.approx(by_quad, rel=3e-15, abs=0.0)  # observed 2.2e-16
    cumulative = g.cumulative_exposure(path, threats)
    assert cumulative[0] == 0.0
    # every step of the profile is its segment's exposure, summed over threats and powers
    steps = [sum(_quad_segment(path[i], path[i + 1], t) for t in threats) for i in range(3)]
    np.testing.assert_allclose(np.diff(cumulative), steps, rtol=3e-15)  # observed 2.2e-16
    # one threat of power 3 is three of power 1
    unit = g.Radar(2.0, 0.0)
    assert g.path_exposure(path, [threats[0]]) == pytest.approx(3.0 * g.path_exposure(path, [unit]), rel=3e-16, abs=0.0)


def test_smooth_dense_path_exposure_converges_to_curve_integral():
    """A dense polyline of a circle arc approaches the curve's exposure integral (quadrature)."""
    radar = g.Radar(0.0, 0.0)
    t = np.linspace(0.0, 1.0, 20001)
    path = np.stack([3.0 + 2.0 * np.cos(t), 2.0 * np.sin(t)], axis=1)
    curve, _ = quad(lambda u: 2.0 * float(radar.rate([3.0 + 2.0 * math.cos(u), 2.0 * math.sin(u)])),
                    0.0, 1.0, epsrel=1e-13)
    assert g.path_exposure(path, radar) == pytest.approx(curve, rel=1e-9, abs=0.0)  # chords: observed 2.2e-10; 4.5x


def test_bad_paths_are_rejected():
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        g.path_exposure([[0.0, 1.0]], g.Radar(0.0, 0.0))
    with pytest.raises(ValueError, match="finite"):
        g.path_exposure([[0.0, 1.0], [np.nan, 2.0]], g.Radar(0.0, 0.0))
    with pytest.raises(ValueError, match="power"):
        g.Radar(0.0, 0.0, power=-1.0)


@pytest.mark.parametrize("path, message", [
    ([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]], r"^a path is an \(N, 2\) array .* got shape \(2, 3\)$"),  # east/north/up
    ([[1.0, 1.0]], r"^a path is an \(N, 2\) array .* got shape \(1, 2\)$"),  # one point
    ([1.0, 2.0, 3.0], r"^a path is an \(N, 2\) array .* got shape \(3,\)$"),
    ([[1.0, 1.0], [None, 2.0]], r"^a path must contain only finite coordinates$"),  # None becomes nan
    ([[1.0, 1.0], [math.inf, 2.0]], r"^a path must contain only finite coordinates$"),
])
def test_a_path_that_is_not_n_by_2_finite_points_is_refused(path, message):
    with pytest.raises(ValueError, match=message):
        g.path_exposure(path, [g.Radar(0.0, 0.0)])


def test_exposure_needs_a_threat():
    with pytest.raises(ValueError, match=r"^at least one threat is needed to evaluate exposure$"):
        g.path_exposure([[1.0, 1.0], [2.0, 2.0]], [])
