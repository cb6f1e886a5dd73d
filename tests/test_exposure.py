"""The exact polyline exposure against adaptive quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rosefly import guidance as g
from rosefly.guidance.exposure import segment_exposure_gradient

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


# --- the small-angle series and the segments that touch a threat ------------------------------

def _y_minus_sin_y_exact(y: float) -> float:
    """``y - sin y`` for a float y, as the exact rational sum of its series rounded once (|y| <= 1)."""
    from fractions import Fraction
    x = Fraction(y)
    term, total = x**3 / 6, Fraction(0)
    for k in range(1, 40):  # terms fall by y^2/((2k+2)(2k+3)) each: 40 terms are far below 2**-60
        total += term
        term *= -x * x / ((2 * k + 2) * (2 * k + 3))
    return float(total)


def test_small_angle_series_is_exact_to_round_off():
    # (2b - sin 2b) / 4 below the series limit, against the exact rational series: every term of
    # the Horner form matters here (a wrong factorial in the 9th-order term moves the result by
    # 7e-13 relative at b = 0.25, the sign of the 15th-order one by 2e-15). Observed <= 2.2e-16; 2x.
    from rosefly.guidance.exposure import _SERIES_LIMIT, _g_small
    b = np.concatenate([np.linspace(0.2, _SERIES_LIMIT, 400, endpoint=False), np.geomspace(1e-8, 0.2, 200)])
    exact = np.array([0.25 * _y_minus_sin_y_exact(2.0 * x) for x in b])
    np.testing.assert_allclose(_g_small(b), exact, rtol=4.5e-16, atol=0.0)


@pytest.mark.parametrize("threat", [g.Radar(0.0, 0.0, power=2.0), g.PassiveSensor(0.0, 0.0, power=2.0)])
def test_segments_on_a_line_through_the_threat(threat):
    # On the radial line (h = 0): a segment that starts 0.5 m past the threat and runs away from it
    # is finite, the antiderivative of u**-n; one that starts or ends on the threat, or crosses it
    # (even a 0.5 m one), is infinite; a segment of zero length has no exposure.
    n = threat.exponent
    finite = 2.0 * (0.5 ** (1 - n) - 10.0 ** (1 - n)) / (n - 1)
    assert float(g.segment_exposure([0.5, 0.0], [10.0, 0.0], threat)) == pytest.approx(finite, rel=1e-15, abs=0.0)
    assert float(g.segment_exposure([-10.0, 0.0], [-0.5, 0.0], threat)) == pytest.approx(finite, rel=1e-15, abs=0.0)
    # (the last one starts 1e-14 m abeam of the threat: within 1e-12 of its length, it counts as
    # through it, not as a finite 1e42)
    starts = [[0.0, 0.0], [-0.25, 0.0], [1.0, 1e-13], [0.0, 1e-14]]
    ends = [[10.0, 0.0], [0.25, 0.0], [-1.0, 1e-13], [10.0, 1e-14]]
    assert np.all(np.isposinf(g.segment_exposure(starts, ends, threat)))
    assert np.all(np.isposinf(g.segment_exposure(ends, starts, threat)))  # either direction
    assert np.isposinf(g.segment_exposure([10.0, 0.0], [0.0, 0.0], threat))  # ends on it
    assert float(g.segment_exposure([3.0, 4.0], [3.0, 4.0], threat)) == 0.0


@pytest.mark.parametrize("threat", [g.Radar(0.3, -0.2, power=2.0), g.PassiveSensor(0.1, 0.4, power=1.5)])
def test_segment_gradient_of_any_shape_matches_central_differences(threat):
    # one segment (shape (2,)) and a (3, 4, 2) batch: the same gradient as finite differences of
    # the exact exposure, whatever axis the coordinates are on
    rng = np.random.default_rng(11)
    a = rng.normal(size=(3, 4, 2)) * 2.0
    b = rng.normal(size=(3, 4, 2)) * 2.0
    eps = 1e-6
    for start, end in ((a, b), (a[1, 2], b[1, 2])):
        value, d_a, d_b = segment_exposure_gradient(start, end, threat)
        assert value.shape == np.shape(start)[:-1] and d_a.shape == d_b.shape == np.shape(start)
        np.testing.assert_array_equal(value, g.segment_exposure(start, end, threat))
        for k in range(2):
            e = np.zeros(2)
            e[k] = eps
            fd_a = (g.segment_exposure(start + e, end, threat) - g.segment_exposure(start - e, end, threat)) / (2 * eps)
            fd_b = (g.segment_exposure(start, end + e, threat) - g.segment_exposure(start, end - e, threat)) / (2 * eps)
            scale = np.abs(d_a).max(axis=-1) + np.abs(d_b).max(axis=-1)
            assert np.all(np.abs(fd_a - d_a[..., k]) <= 1e-6 * scale)
            assert np.all(np.abs(fd_b - d_b[..., k]) <= 1e-6 * scale)


def test_segment_gradient_of_a_zero_length_segment_is_zero_and_quiet():
    # a repeated vertex (zero length) has no exposure and no gradient; a segment from a point
    # 1e-160 m from the threat overflows r**-n internally (r**2 = 1e-320): no warning leaks (it is inf, not noise)
    import warnings
    radar = g.Radar(0.0, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value, d_a, d_b = segment_exposure_gradient([[3.0, 4.0]], [[3.0, 4.0]], radar)
        assert value.tolist() == [0.0] and d_a.tolist() == [[0.0, 0.0]] and d_b.tolist() == [[0.0, 0.0]]
        value, _, _ = segment_exposure_gradient([[1e-160, 0.0]], [[5.0, 0.0]], radar)
        assert np.isposinf(value[0]) or value[0] > 1e100


def test_threats_must_be_threats():
    with pytest.raises(TypeError, match=r"^threats must be Radar or PassiveSensor objects, got str$"):
        g.path_exposure([[1.0, 1.0], [2.0, 2.0]], ["radar"])


def _chords(rng, count, threats):
    """Random chords and guidance ticks (10 m chords 0.5-10 km out) no shorter than a thousandth of
    their range from any of ``threats``: the closed form's angle difference ``g(b0) - g(b1)`` then
    loses at most 3 digits, in either form, so that last-bit differences of the elementary
    functions stay below 1e-12 relative (a chord 1e-6 of its range out differs by up to 1e-9)."""
    a = rng.normal(size=(count, 2)) * 3000.0
    short = a + rng.normal(size=(count, 2)) * (3000.0 * 10.0 ** rng.uniform(-2.5, 0.5, count))[:, None]
    heading = rng.uniform(-math.pi, math.pi, count)
    far = rng.normal(size=(count, 2))
    far *= (rng.uniform(500.0, 10000.0, count) / np.hypot(*far.T))[:, None]
    ticks = far + 10.0 * np.column_stack([np.sin(heading), np.cos(heading)])
    starts, ends = np.concatenate([a, far]), np.concatenate([short, ticks])
    ranges = np.max([np.hypot(*(starts - t.position).T) for t in threats], axis=0)
    keep = np.hypot(*(ends - starts).T) >= 1e-3 * ranges
    return starts[keep], ends[keep]


def test_chord_exposure_is_segment_exposure_of_one_chord():
    # The scalar form of one chord (the Gymnasium environment's fast path) against the vectorised
    # one, several threats summed: the same formula and branches, math's elementary functions
    # instead of NumPy's (they differ in the last bit of atan2, hypot and pow); observed 3.4e-13
    # relative on these chords (4.2e-13 with other seeds), 1e-12 allowed (issue 28's bound).
    rng = np.random.default_rng(28)
    threats = [g.Radar(40.0, -25.0, power=2.0), g.PassiveSensor(-300.0, 120.0, power=0.7), g.Radar(0.0, 0.0)]
    starts, ends = _chords(rng, 2000, threats)
    assert len(starts) > 3000
    vectorised = sum(g.segment_exposure(starts, ends, t) for t in threats)
    scalar = np.array([g.chord_exposure(*s, *e, threats) for s, e in zip(starts, ends)])
    np.testing.assert_allclose(scalar, vectorised, rtol=1e-12, atol=0.0)
    for threat in threats:  # one threat at a time too
        one = np.array([g.chord_exposure(*s, *e, [threat]) for s, e in zip(starts[:200], ends[:200])])
        np.testing.assert_allclose(one, g.segment_exposure(starts[:200], ends[:200], threat), rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("threat", [g.Radar(0.0, 0.0, power=2.0), g.PassiveSensor(0.0, 0.0, power=2.0)])
def test_chord_exposure_on_a_line_through_the_threat(threat):
    # the edge cases of test_segments_on_a_line_through_the_threat, one chord at a time
    n = threat.exponent
    finite = 2.0 * (0.5 ** (1 - n) - 10.0 ** (1 - n)) / (n - 1)
    assert g.chord_exposure(0.5, 0.0, 10.0, 0.0, [threat]) == pytest.approx(finite, rel=1e-15, abs=0.0)
    assert g.chord_exposure(-10.0, 0.0, -0.5, 0.0, [threat]) == pytest.approx(finite, rel=1e-15, abs=0.0)
    for start, end in zip([[0.0, 0.0], [-0.25, 0.0], [1.0, 1e-13], [0.0, 1e-14]],
                          [[10.0, 0.0], [0.25, 0.0], [-1.0, 1e-13], [10.0, 1e-14]]):
        assert math.isinf(g.chord_exposure(*start, *end, [threat]))
        assert math.isinf(g.chord_exposure(*end, *start, [threat]))
    assert math.isinf(g.chord_exposure(10.0, 0.0, 0.0, 0.0, [threat, g.Radar(50.0, 50.0)]))
    assert g.chord_exposure(3.0, 4.0, 3.0, 4.0, [threat]) == 0.0
    assert g.chord_exposure(3.0, 4.0, 5.0, 4.0, []) == 0.0
    for h in (1e-14, 1e-10, 1e-7):  # near-radial: the series branch and the radial limit, as the vectorised form
        assert g.chord_exposure(1.0, h, 3.0, h, [threat]) == float(g.segment_exposure([1.0, h], [3.0, h], threat))


def test_chord_exposure_is_inf_where_float_arithmetic_overflows():
    # chords within ~1e-103 m of a threat: Python's float ** and / raised OverflowError and ZeroDivisionError
    # where the vectorised form gives inf (NumPy's overflow); the scalar form now says inf too
    radar, passive = g.Radar(0.0, 0.0), g.PassiveSensor(0.0, 0.0)
    for (start, end), threat in [(((1e-110, 0.0), (1.0, 0.0)), radar), (((1e-110, 1e-110), (2e-110, 3e-110)), radar),
                                 (((1e-320, 0.0), (1.0, 0.0)), passive)]:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            vectorised = float(g.segment_exposure(list(start), list(end), threat))
        assert math.isinf(vectorised)
        assert g.chord_exposure(*start, *end, [threat]) == math.inf
