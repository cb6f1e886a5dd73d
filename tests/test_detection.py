"""Probability of detection (guidance/detection.py) against a Monte Carlo of the detector, quadrature, hand loops."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.spatial.transform import Rotation
from scipy.stats import ncx2

from rosefly import guidance as g

# --- single-pulse Pd against a Monte Carlo of the square-law detector ---

SAMPLES = 400_000
PFA = 1e-3


def _monte_carlo_pd(model, snr, pfa, rng):
    """Fraction of looks in which |s + n|^2 exceeds the threshold set by Pfa on noise alone.

    Noise: complex Gaussian with E|n|^2 = 1, so |n|^2 is exponential and the threshold is T = ln(1 / Pfa).
    Signal: a constant amplitude sqrt(S) (steady target: a Rice statistic), a complex Gaussian of power
    S (Swerling 1: Rayleigh amplitude) or a power S/4 * chi-square(4) with a uniform phase (Swerling 3).
    """
    noise = (rng.standard_normal(SAMPLES) + 1j * rng.standard_normal(SAMPLES)) / math.sqrt(2.0)
    if model == "swerling0":
        signal = math.sqrt(snr)
    elif model == "swerling1":
        signal = (rng.standard_normal(SAMPLES) + 1j * rng.standard_normal(SAMPLES)) * math.sqrt(snr / 2.0)
    else:
        signal = np.sqrt(snr / 4.0 * rng.chisquare(4, SAMPLES)) * np.exp(2j * math.pi * rng.random(SAMPLES))
    return float(np.mean(np.abs(signal + noise) ** 2 > -math.log(pfa)))


@pytest.mark.parametrize("model", g.DETECTION_MODELS)
@pytest.mark.parametrize("snr_db", [-math.inf, 3.0, 8.0, 12.0, 16.0])
def test_pd_matches_a_monte_carlo_of_the_detector(model, snr_db):
    rng = np.random.default_rng([23, g.DETECTION_MODELS.index(model), int(snr_db) if math.isfinite(snr_db) else 99])
    pd = float(g.probability_of_detection(snr_db, PFA, model))
    estimate = _monte_carlo_pd(model, 10 ** (snr_db / 10), PFA, rng)
    standard_error = math.sqrt(pd * (1 - pd) / SAMPLES)
    # 4 standard errors of a binomial fraction: a false alarm of this test has chance 6e-5 per case, and
    # the seeds are fixed; a wrong formula (e.g. Swerling 1 for 3) misses by tens of standard errors here
    assert abs(estimate - pd) <= 4 * standard_error, (estimate, pd, standard_error)


def _quadrature_pd(snr, pfa, shape):
    """Steady-target Pd averaged over a gamma-distributed SNR of the given shape and mean ``snr``."""
    threshold = -math.log(pfa)

    def integrand(s):
        density = s ** (shape - 1) * math.exp(-shape * s / snr) / (math.gamma(shape) * (snr / shape) ** shape)
        return ncx2.sf(2 * threshold, 2, 2 * s) * density

    value, _ = quad(integrand, 0.0, math.inf, epsabs=0.0, epsrel=1e-12, limit=500)
    return value


@pytest.mark.parametrize("model, shape", [("swerling1", 1), ("swerling3", 2)])
@pytest.mark.parametrize("snr_db", [-5.0, 0.0, 7.0, 13.0, 20.0, 30.0])
@pytest.mark.parametrize("pfa", [1e-2, 1e-6])
def test_the_fluctuating_closed_forms_are_the_steady_pd_averaged_over_the_fluctuation(model, shape, snr_db, pfa):
    # Swerling 1: the SNR is exponential (gamma of shape 1); Swerling 3: chi-square with 4 degrees of
    # freedom (gamma of shape 2). The closed forms must equal the quadrature of the Marcum Q over it:
    # quad's requested 1e-12 relative, and ncx2.sf's own ~1e-13; 1e-9 leaves room for both.
    expected = _quadrature_pd(10 ** (snr_db / 10), pfa, shape)
    assert float(g.probability_of_detection(snr_db, pfa, model)) == pytest.approx(expected, rel=1e-9)


def test_pd_against_the_textbook_operating_point():
    # Pfa = 1e-6, Pd = 0.9 of a steady target needs 13.2 dB single-pulse (Skolnik, Introduction to Radar
    # Systems, the Pd-SNR chart of the radar-equation chapter; Albersheim's approximation gives 13.1 dB):
    # read off a chart to 0.1 dB, about 0.01 of Pd at this slope
    assert float(g.probability_of_detection(13.2, 1e-6, "swerling0")) == pytest.approx(0.9, abs=0.015)
    # Swerling 1 in closed form: Pd = 0.9 at S = ln(1e-6) / ln(0.9) - 1 = 130.1 (21.14 dB); exact arithmetic
    snr_db = 10 * math.log10(math.log(1e-6) / math.log(0.9) - 1)
    assert float(g.probability_of_detection(snr_db, 1e-6, "swerling1")) == pytest.approx(0.9, rel=1e-13)


@pytest.mark.parametrize("model", g.DETECTION_MODELS)
def test_pd_is_vectorised_monotone_and_runs_from_pfa_to_one(model):
    snr_db = np.linspace(-30.0, 40.0, 141)
    pd = g.probability_of_detection(snr_db, 1e-5, model)
    assert pd.shape == snr_db.shape
    assert np.all(np.diff(pd) >= 0)
    assert np.all(np.diff(pd[pd < 0.999]) > 0)  # strictly below saturation (Pd rounds to 1.0 at high SNR)
    assert pd[0] == pytest.approx(1e-5, rel=0.02)  # -30 dB: S = 1e-3 raises Pd above Pfa by about 1 %
    assert pd[-1] > 0.99
    # the limits exactly: no signal is the false-alarm rate, an infinite one always detected
    np.testing.assert_allclose(g.probability_of_detection([-np.inf, np.inf], 1e-5, model), [1e-5, 1.0], rtol=1e-12)
    # pfa broadcasts against snr_db
    grid = g.probability_of_detection(snr_db[:, None], np.array([1e-6, 1e-3]), model)
    assert grid.shape == (141, 2) and np.all(grid[:, 1] >= grid[:, 0]) and grid[0, 1] > grid[0, 0]


@pytest.mark.parametrize("args, error, words", [
    ((10.0, 0.0, "swerling1"), ValueError, "pfa must be in \\(0, 1\\)"),
    ((10.0, 1.0, "swerling1"), ValueError, "pfa must be in \\(0, 1\\)"),
    ((10.0, math.nan, "swerling1"), ValueError, "pfa must be in"),
    ((10.0, "1e-6", "swerling1"), TypeError, "pfa"),
    ((10.0, 1e-6, "swerling2"), ValueError, "model must be one of swerling0, swerling1, swerling3"),
    ((10.0, 1e-6, 1), TypeError, "model must be one of"),
    ((math.nan, 1e-6, "swerling0"), ValueError, "snr_db must not be NaN"),
    (("loud", 1e-6, "swerling0"), TypeError, "snr_db"),
])
def test_bad_detection_arguments_are_named(args, error, words):
    with pytest.raises(error, match=words):
        g.probability_of_detection(*args)


# --- the detector: SNR scaled by sigma and range, looks along a track ---

def test_the_detector_scales_the_reference_snr_by_sigma_and_range_to_the_fourth():
    detector = g.Detector(snr_db=12.0, range_ref=40e3, pfa=1e-6, model="swerling1", scan_period=10.0)
    # 10 log10(sigma) + 40 log10(range_ref / r), by hand: the same few logs, a few ulp
    assert float(detector.snr_db(1.0, 40e3)) == pytest.approx(12.0, abs=1e-12)
    assert float(detector.snr_db(10.0, 40e3)) == pytest.approx(22.0, abs=1e-12)
    assert float(detector.snr_db(1.0, 20e3)) == pytest.approx(12.0 + 40 * math.log10(2), abs=1e-12)
    assert float(detector.snr_db(0.5, 80e3)) == pytest.approx(12.0 - 10 * math.log10(2) - 40 * math.log10(2),
                                                              abs=1e-12)
    assert float(detector.snr_db(0.0, 1e3)) == -math.inf  # no echo
    rcs, r = np.array([0.3, 3.0, 30.0]), np.array([10e3, 40e3, 90e3])
    np.testing.assert_array_equal(detector.pd(rcs, r),
                                  g.probability_of_detection(detector.snr_db(rcs, r), 1e-6, "swerling1"))
    assert detector.reference_snr_db == 12.0 and detector.scan_period == 10.0
    assert detector == g.Detector(12.0, 40e3, 1e-6, "swerling1", 10.0)
    import pickle
    assert pickle.loads(pickle.dumps(detector)) == detector
    with pytest.raises(AttributeError, match="immutable"):
        detector.pfa = 0.1


@pytest.mark.parametrize("kwargs, error, words", [
    (dict(range_ref=0.0), ValueError, "Detector.range_ref must be finite and > 0"),
    (dict(range_ref=-5.0), ValueError, "Detector.range_ref"),
    (dict(scan_period=0.0), ValueError, "Detector.scan_period must be finite and > 0"),
    (dict(scan_period=math.inf), ValueError, "Detector.scan_period"),
    (dict(snr_db=math.inf), ValueError, "Detector.snr_db must be finite"),
    (dict(snr_db="13"), TypeError, "Detector.snr_db must be a number"),
    (dict(pfa=1.5), ValueError, "Detector.pfa must be in"),
    (dict(pfa=True), TypeError, "Detector.pfa"),
    (dict(model="swerling4"), ValueError, "Detector.model must be one of"),
    (dict(range_ref="far"), TypeError, "Detector.range_ref must be a number"),
])
def test_a_bad_detector_is_refused_by_field(kwargs, error, words):
    fields = dict(snr_db=13.0, range_ref=50e3, pfa=1e-6, model="swerling0", scan_period=5.0) | kwargs
    with pytest.raises(error, match=words):
        g.Detector(**fields)


def test_the_detector_refuses_bad_ranges_and_cross_sections():
    detector = g.Detector(13.0, 50e3, 1e-6, "swerling0", 5.0)
    with pytest.raises(ValueError, match="r must be finite and > 0"):
        detector.pd(1.0, 0.0)
    with pytest.raises(ValueError, match="rcs must be finite and >= 0"):
        detector.pd(-1.0, 1e3)


def _turning_track():
    """A track sampled irregularly that turns through south (heading across +-pi), banks and climbs."""
    time = np.concatenate([[0.0], np.cumsum(np.random.default_rng(8).uniform(0.3, 1.7, 60))])
    heading = 2.6 + 0.02 * time  # 2.6 rad -> beyond pi
    heading = (heading + math.pi) % (2 * math.pi) - math.pi  # as a log stores it, wrapped to [-pi, pi)
    speed = 60.0
    track = {
        "time": time,
        "east": 8e3 + speed * np.cumsum(np.concatenate([[0.0], np.diff(time)]) * np.sin(heading)),
        "north": 12e3 + speed * np.cumsum(np.concatenate([[0.0], np.diff(time)]) * np.cos(heading)),
        "up": 1500.0 + 2.0 * time,
        "heading": heading,
        "pitch": 0.03 + 0.01 * np.sin(time / 7),
        "bank": 0.35 * np.sin(time / 11),
    }
    return track


def _hand_cumulative(track, radar, signature, snr_ref_db, range_ref, pfa, period):
    """1 - prod(1 - Pd) over looks at k * period, by a loop: interpolation, rotation and Pd written out here."""
    time = track["time"]
    survive = 1.0
    k = 0
    looks = 0
    while k * period <= time[-1]:
        t = k * period
        i = max(j for j in range(len(time)) if time[j] <= t)
        i = min(i, len(time) - 2)
        f = (t - time[i]) / (time[i + 1] - time[i])
        state = {}
        for name in ("east", "north", "up"):
            state[name] = track[name][i] + f * (track[name][i + 1] - track[name][i])
        for name in ("heading", "pitch", "bank"):
            step = (track[name][i + 1] - track[name][i] + math.pi) % (2 * math.pi) - math.pi  # the short way
            state[name] = track[name][i] + f * step
        d_enu = np.array([radar.east - state["east"], radar.north - state["north"], radar.up - state["up"]])
        ned = np.array([d_enu[1], d_enu[0], -d_enu[2]])
        body = Rotation.from_euler("ZYX", [state["heading"], state["pitch"], state["bank"]]).inv().apply(ned)
        r = float(np.linalg.norm(d_enu))
        sigma = float(signature.rcs(body / r))
        snr = 10 ** (snr_ref_db / 10) * sigma * (range_ref / r) ** 4
        pd = pfa ** (1 / (1 + snr))  # Swerling 1
        survive *= 1 - pd
        k += 1
        looks += 1
    return 1 - survive, looks


@pytest.mark.parametrize("signature", [g.EllipsoidRCS((4.1, 0.55, 0.7)), g.example_table()],
                         ids=["ellipsoid", "table"])
def test_cumulative_matches_a_hand_loop_over_the_looks(signature):
    track = _turning_track()
    radar = g.Radar(east=2e3, north=6e3, up=300.0)
    detector = g.Detector(snr_db=-22.0, range_ref=30e3, pfa=1e-6, model="swerling1", scan_period=4.0)
    expected, looks = _hand_cumulative(track, radar, signature, -22.0, 30e3, 1e-6, 4.0)
    assert 0.05 < expected < 0.95  # a case that tells: neither certain nor hopeless
    times, pd = detector.scans(track, radar, signature)
    assert times.size == looks and times[0] == 0.0 and times[-1] <= track["time"][-1]
    # the same quantities by different routes (np.interp and unwrap vs the loop, two rotations, the power
    # form vs dB): a few ulp per look, amplified by the product over 14 looks; 1e-11 relative
    assert detector.cumulative(track, radar, signature) == pytest.approx(expected, rel=1e-11)
    # the same track as an object with attributes
    assert detector.cumulative(SimpleNamespace(**track), radar, signature) == pytest.approx(expected, rel=1e-11)


def test_cumulative_unwraps_the_heading_before_interpolating():
    # two samples heading 179 deg and -179 deg: halfway the aircraft heads south (180 deg), not north
    track = {"time": np.array([0.0, 2.0]), "east": np.zeros(2), "north": np.zeros(2), "up": np.full(2, 1000.0),
             "heading": np.radians([179.0, -179.0]), "pitch": np.zeros(2), "bank": np.zeros(2)}
    radar = g.Radar(east=0.0, north=-20e3, up=1000.0)  # due south, level: on the nose when heading south
    detector = g.Detector(snr_db=10.0, range_ref=20e3, pfa=1e-6, model="swerling0", scan_period=1.0)
    times, pd = detector.scans(track, radar, g.EllipsoidRCS((4.0, 1.0, 0.5)))
    np.testing.assert_array_equal(times, [0.0, 1.0, 2.0])
    nose_on = detector.pd(g.EllipsoidRCS((4.0, 1.0, 0.5)).rcs((1.0, 0.0, 0.0)), 20e3)
    assert pd[1] == pytest.approx(float(nose_on), rel=1e-12)  # exactly on the nose: the nose-on sigma


def test_looks_fall_at_whole_scan_periods_within_the_track():
    base = {"east": np.zeros(2), "north": np.zeros(2), "up": np.full(2, 500.0), "heading": np.zeros(2),
            "pitch": np.zeros(2), "bank": np.zeros(2)}
    radar = g.Radar(east=5e3, north=0.0)
    detector = g.Detector(snr_db=10.0, range_ref=20e3, pfa=1e-6, model="swerling3", scan_period=0.1)
    times, _ = detector.scans(base | {"time": np.array([0.0, 10.0])}, radar, g.SphereRCS(1.0))
    assert times.size == 101 and times[-1] == pytest.approx(10.0)  # 10.0 / 0.1 < 100 in floats: still counted
    times, _ = detector.scans(base | {"time": np.array([0.35, 1.0])}, radar, g.SphereRCS(1.0))
    np.testing.assert_allclose(times, np.arange(4, 11) * 0.1)  # no look before the track starts
    assert detector.cumulative(base | {"time": np.array([0.31, 0.39])}, radar, g.SphereRCS(1.0)) == 0.0


@pytest.mark.parametrize("change, error, words", [
    ({"time": np.array([0.0, 0.0])}, ValueError, "strictly increasing"),
    ({"up": np.zeros(3)}, ValueError, "track.up has 3 samples"),
    ({"bank": np.array([0.0, np.nan])}, ValueError, "track.bank must be finite"),
    ({"heading": None}, ValueError, "no column 'heading'"),
])
def test_a_bad_track_is_refused_by_column(change, error, words):
    track = {"time": np.array([0.0, 5.0]), "east": np.zeros(2), "north": np.zeros(2), "up": np.full(2, 500.0),
             "heading": np.zeros(2), "pitch": np.zeros(2), "bank": np.zeros(2)} | change
    track = {k: v for k, v in track.items() if v is not None}
    detector = g.Detector(10.0, 20e3, 1e-6, "swerling1", 1.0)
    with pytest.raises(error, match=words):
        detector.cumulative(track, g.Radar(east=5e3, north=0.0), g.SphereRCS(1.0))


def test_a_radar_without_a_position_is_refused():
    track = {"time": np.array([0.0, 5.0]), "east": np.zeros(2), "north": np.zeros(2), "up": np.full(2, 500.0),
             "heading": np.zeros(2), "pitch": np.zeros(2), "bank": np.zeros(2)}
    with pytest.raises(TypeError, match="radar must have east, north and up"):
        g.Detector(10.0, 20e3, 1e-6, "swerling1", 1.0).cumulative(track, SimpleNamespace(east=1.0), g.SphereRCS(1.0))


def test_combine_is_one_minus_the_product_of_misses():
    assert float(g.combine([0.5, 0.5])) == pytest.approx(0.75, rel=1e-15)  # 1 - 0.25: exact in binary
    assert float(g.combine([0.2, 0.3, 0.1])) == pytest.approx(1 - 0.8 * 0.7 * 0.9, rel=1e-14)  # a few ulp
    assert float(g.combine([])) == 0.0
    assert float(g.combine([0.3, 1.0])) == 1.0
    assert float(g.combine([1e-12, 2e-12])) == pytest.approx(3e-12, rel=1e-9)  # log1p keeps tiny chances
    np.testing.assert_allclose(g.combine([[0.5, 0.1], [0.5, 0.2]]), [0.75, 1 - 0.9 * 0.8], rtol=1e-14)
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        g.combine([0.5, 1.5])
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        g.combine([math.nan])
