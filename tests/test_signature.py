"""Radar cross-section models (guidance/signature.py) against hand values, rotations built independently, and tables."""

import math
import pickle

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rosefly import guidance as g
from rosefly.guidance import signature as sig

# --- the ellipsoid and the sphere: hand values of sigma = pi a^2 b^2 c^2 / (a^2 u^2 + b^2 v^2 + c^2 w^2)^2 ---

AXES = (4.0, 1.0, 0.5)  # a, b, c (m): a^2 b^2 c^2 = 4, so the numerator is 4 pi


@pytest.mark.parametrize("los, expected", [
    ((1, 0, 0), math.pi / 64),  # nose: pi b^2 c^2 / a^2 = pi * 1 * 0.25 / 16
    ((-1, 0, 0), math.pi / 64),  # tail
    ((0, 1, 0), 4 * math.pi),  # right wing: pi a^2 c^2 / b^2 = pi * 16 * 0.25 / 1
    ((0, -1, 0), 4 * math.pi),
    ((0, 0, 1), 64 * math.pi),  # belly: pi a^2 b^2 / c^2 = pi * 16 / 0.25
    ((0, 0, -1), 64 * math.pi),
    ((1, 1, 0), 4 * math.pi / 8.5 ** 2),  # 45 deg right of the nose: a^2/2 + b^2/2 = 8.5
    ((0, 1, -1), 4 * math.pi / 0.625 ** 2),  # 45 deg up from the right wing: b^2/2 + c^2/2 = 0.625
    ((3, 0, 4), 4 * math.pi / (16 * 0.36 + 0.25 * 0.64) ** 2),  # (0.6, 0, 0.8) after normalising
])
def test_the_ellipsoid_gives_the_formula_at_principal_axes_and_45_degrees(los, expected):
    # a handful of flops on numbers of order 1: a few ulp
    assert float(g.EllipsoidRCS(AXES).rcs(los)) == pytest.approx(expected, rel=1e-14)


def test_an_ellipsoid_with_equal_axes_is_a_sphere_of_pi_r_squared():
    rng = np.random.default_rng(1)
    los = rng.normal(size=(50, 3))
    # pi r^2 exactly in exact arithmetic; the normalised vector's |.|^2 = 1 to a few ulp
    np.testing.assert_allclose(g.EllipsoidRCS((2.0, 2.0, 2.0)).rcs(los), 4 * math.pi, rtol=1e-14)
    np.testing.assert_array_equal(g.SphereRCS(3.5).rcs(los), np.full(50, 3.5))


def test_models_take_any_length_and_keep_the_leading_shape():
    rng = np.random.default_rng(2)
    los = rng.normal(size=(4, 5, 3))
    model = g.EllipsoidRCS(AXES)
    assert model.rcs(los).shape == (4, 5)
    # scaling a vector does not change its direction: the same sigma up to the normalisation's rounding
    np.testing.assert_allclose(model.rcs(7.3 * los), model.rcs(los), rtol=1e-13)
    assert g.SphereRCS(1.0).rcs((1.0, 0.0, 0.0)).shape == ()
    assert isinstance(model, g.Signature) and isinstance(g.SphereRCS(), g.Signature)
    assert isinstance(g.example_table(), g.Signature)


@pytest.mark.parametrize("los, error, words", [
    ((1.0, 0.0), ValueError, "shape (..., 3)"),
    (5.0, ValueError, "shape (..., 3)"),
    ((0.0, 0.0, 0.0), ValueError, "non-zero"),
    ((1.0, np.nan, 0.0), ValueError, "finite"),
    ((1.0, np.inf, 0.0), ValueError, "finite"),
    (("a", "b", "c"), TypeError, "numbers"),
])
def test_a_bad_line_of_sight_is_refused_by_every_model(los, error, words):
    for model in (g.SphereRCS(1.0), g.EllipsoidRCS(AXES), g.example_table()):
        with pytest.raises(error, match="los_body") as raised:
            model.rcs(los)
        assert words in str(raised.value)


@pytest.mark.parametrize("build, error, words", [
    (lambda: g.SphereRCS(0.0), ValueError, "SphereRCS.area"),
    (lambda: g.SphereRCS(-1.0), ValueError, "> 0"),
    (lambda: g.SphereRCS(math.inf), ValueError, "finite"),
    (lambda: g.SphereRCS("1"), TypeError, "SphereRCS.area"),
    (lambda: g.EllipsoidRCS((1.0, 2.0)), ValueError, "three numbers"),
    (lambda: g.EllipsoidRCS((1.0, 0.0, 2.0)), ValueError, "> 0"),
    (lambda: g.EllipsoidRCS((1.0, math.nan, 2.0)), ValueError, "finite"),
    (lambda: g.EllipsoidRCS(("a", 1, 2)), TypeError, "EllipsoidRCS.semi_axes"),
])
def test_bad_model_parameters_are_refused_by_name(build, error, words):
    with pytest.raises(error, match=words.replace("(", r"\(").replace(".", r"\.")):
        build()


# --- the line of sight in body axes: against rotations built independently ---

def _elementary(axis, angle):
    """The frame rotation matrix about one axis (the coordinates of a fixed vector in the rotated frame)."""
    c, s = math.cos(angle), math.sin(angle)
    return {"x": np.array([[1, 0, 0], [0, c, s], [0, -s, c]]),
            "y": np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]]),
            "z": np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])}[axis]


def _brute_force_los(aircraft, radar, heading, pitch, bank):
    d = np.subtract(radar, aircraft)
    ned = np.array([d[1], d[0], -d[2]]) / np.linalg.norm(d)
    return _elementary("x", bank) @ _elementary("y", pitch) @ _elementary("z", heading) @ ned


def test_the_line_of_sight_matches_three_elementary_rotations_and_scipy_for_random_attitudes():
    rng = np.random.default_rng(23)
    n = 300
    aircraft = rng.normal(size=(n, 3)) * [3e4, 3e4, 2e3]
    radar = rng.normal(size=(n, 3)) * [3e4, 3e4, 1e2]
    heading = rng.uniform(-math.pi, math.pi, n)
    pitch = rng.uniform(-math.pi / 2, math.pi / 2, n)
    bank = rng.uniform(-math.pi, math.pi, n)
    got = g.line_of_sight_body(aircraft, radar, heading, pitch, bank)
    assert got.shape == (n, 3)
    brute = np.array([_brute_force_los(*args) for args in zip(aircraft, radar, heading, pitch, bank)])
    d = radar - aircraft
    ned = np.stack([d[:, 1], d[:, 0], -d[:, 2]], axis=1)
    # scipy's intrinsic ZYX (yaw, pitch, roll) rotation takes body axes to NED: its inverse takes NED to body
    scipy = Rotation.from_euler("ZYX", np.stack([heading, pitch, bank], axis=1)).inv().apply(ned)
    scipy /= np.linalg.norm(scipy, axis=1, keepdims=True)
    # unit vectors through three rotations of a dozen flops each: observed ~4e-16, 20x margin
    np.testing.assert_allclose(got, brute, rtol=0, atol=1e-14)
    np.testing.assert_allclose(got, scipy, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), 1.0, rtol=0, atol=1e-14)


@pytest.mark.parametrize("radar, heading, pitch, bank, expected", [
    ((0, 1000, 0), 0.0, 0.0, 0.0, (1, 0, 0)),  # heading north, radar north: on the nose
    ((0, 1000, 0), math.pi / 2, 0.0, 0.0, (0, -1, 0)),  # heading east, radar north: off the left wing
    ((1000, 0, 0), 0.0, 0.0, 0.0, (0, 1, 0)),  # heading north, radar east: off the right wing
    ((0, 0, -1000), 0.3, 0.0, 0.0, (0, 0, 1)),  # radar straight below: under the belly, any heading
    ((1000, 0, 0), 0.0, 0.0, math.pi / 2, (0, 0, -1)),  # banked 90 deg right: the radar on the right is overhead
    ((0, 0, 1000), 0.0, math.pi / 2, 0.0, (1, 0, 0)),  # nose straight up, radar overhead: on the nose
    ((0, -1000, 0), 0.0, 0.0, 0.0, (-1, 0, 0)),  # radar behind
])
def test_the_line_of_sight_in_hand_cases(radar, heading, pitch, bank, expected):
    got = g.line_of_sight_body((0.0, 0.0, 0.0), radar, heading, pitch, bank)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)  # cos(pi/2) = 6e-17 is the only error


def test_the_line_of_sight_broadcasts_positions_against_angles():
    headings = np.linspace(-3, 3, 7)
    got = g.line_of_sight_body((0.0, 0.0, 0.0), (100.0, 200.0, -50.0), headings, 0.1, -0.2)
    assert got.shape == (7, 3)
    for k, h in enumerate(headings):
        np.testing.assert_allclose(got[k], _brute_force_los((0, 0, 0), (100, 200, -50), h, 0.1, -0.2),
                                   rtol=0, atol=1e-15)  # the same arithmetic on unit vectors, a few ulp
    assert g.line_of_sight_body(np.zeros((4, 1, 3)), np.ones((5, 3)), 0.0, 0.0, 0.0).shape == (4, 5, 3)


@pytest.mark.parametrize("args, error, words", [
    (((0, 0, 0), (0, 0, 0), 0, 0, 0), ValueError, "coincide"),
    (((0, 0), (1, 0, 0), 0, 0, 0), ValueError, "aircraft_enu must have shape"),
    (((0, 0, 0), (1, 0, 0), np.nan, 0, 0), ValueError, "heading must be finite"),
    (((0, 0, 0), (1, np.inf, 0), 0, 0, 0), ValueError, "radar_enu must be finite"),
    (((0, 0, 0), (1, 0, 0), 0, "up", 0), TypeError, "pitch"),
])
def test_a_bad_line_of_sight_argument_is_named(args, error, words):
    with pytest.raises(error, match=words):
        g.line_of_sight_body(*args)


def test_azimuth_and_elevation_follow_the_stated_convention():
    los = [(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1), (1, 1, -math.sqrt(2))]
    az, el = g.azimuth_elevation(los)
    np.testing.assert_allclose(az[[0, 1, 2, 3, 6]], [0, 90, 180, -90, 45], atol=1e-13)  # deg, rounding of atan2
    np.testing.assert_allclose(el, [0, 0, 0, 0, -90, 90, 45], atol=1e-13)  # below the belly is -90


# --- tabulated cross-sections ---

def _random_table(azimuths, elevations, seed=5):
    rng = np.random.default_rng(seed)
    rcs = np.exp(rng.normal(size=(len(azimuths), len(elevations))))
    rcs[:, 0], rcs[:, -1] = rcs[0, 0], rcs[0, -1]  # one value at each pole
    return rcs


def test_a_table_is_exact_at_its_nodes():
    az, el = np.arange(0.0, 360.0, 15.0), np.arange(-90.0, 91.0, 10.0)
    rcs = _random_table(az, el)
    table = g.TabulatedRCS(az, el, rcs)
    # at a node the interpolation weight is exactly 0 or 1: only the exp(log(x)) round trip, ~1 ulp
    np.testing.assert_allclose(table.rcs_at(az[:, None], el[None, :]), rcs, rtol=4e-16 * 8)
    # from lines of sight: the trigonometric round trip moves an angle by ~1e-14 deg, a relative change of
    # (slope of log sigma, < 1 per deg here) * 1e-14
    los = sig._los_from_angles(az[:, None], el[None, :])
    np.testing.assert_allclose(table.rcs(los), rcs, rtol=1e-12)


def test_a_table_interpolates_log_sigma_bilinearly():
    az, el = np.arange(0.0, 360.0, 30.0), np.array([-90.0, -30.0, 30.0, 90.0])
    rcs = _random_table(az, el)
    table = g.TabulatedRCS(az, el, rcs)
    # the middle of a cell: the geometric mean of its four corners
    assert float(table.rcs_at(45.0, 0.0)) == pytest.approx((rcs[1, 1] * rcs[1, 2] * rcs[2, 1] * rcs[2, 2]) ** 0.25,
                                                           rel=1e-13)  # a few flops in logs of order 1
    # a quarter along azimuth on an elevation node: sigma0^(3/4) sigma1^(1/4)
    assert float(table.rcs_at(37.5, -30.0)) == pytest.approx(rcs[1, 1] ** 0.75 * rcs[2, 1] ** 0.25, rel=1e-13)


def test_a_table_interpolates_periodically_across_azimuth_180():
    # nodes at -175, -165, ..., 175: the seam between 175 and -175 (= 185) is no node
    az, el = np.arange(-175.0, 180.0, 10.0), np.array([-90.0, 0.0, 90.0])
    rcs = _random_table(az, el, seed=9)
    table = g.TabulatedRCS(az, el, rcs)
    last, first = rcs[-1, 1], rcs[0, 1]  # at 175 and at -175 deg, elevation 0
    # rel=1e-13: a few flops in logs of order 1
    assert float(table.rcs_at(180.0, 0.0)) == pytest.approx(math.sqrt(last * first), rel=1e-13)
    assert float(table.rcs_at(-180.0, 0.0)) == pytest.approx(math.sqrt(last * first), rel=1e-13)
    assert float(table.rcs_at(179.0, 0.0)) == pytest.approx(last ** 0.6 * first ** 0.4, rel=1e-13)
    assert float(table.rcs_at(-179.0, 0.0)) == pytest.approx(last ** 0.4 * first ** 0.6, rel=1e-13)
    assert float(table.rcs_at(181.0, 0.0)) == pytest.approx(float(table.rcs_at(-179.0, 0.0)), rel=1e-13)
    # the tail seen from a line of sight: (-1, 0, 0), and just either side of it
    tail = table.rcs(np.array([(-1.0, 0.0, 0.0), (-1.0, 1e-3, 0.0), (-1.0, -1e-3, 0.0)]))
    assert tail[0] == pytest.approx(math.sqrt(last * first), rel=1e-12)  # atan2 gives exactly 180 deg
    assert np.all(np.abs(np.log(tail[1:] / tail[0])) < 0.01 * abs(math.log(last / first)))  # continuous


def test_a_table_with_the_seam_given_twice_is_the_same_table():
    az_closed, el = np.arange(-180.0, 181.0, 20.0), np.array([-90.0, 0.0, 90.0])
    rcs = _random_table(az_closed, el, seed=3)
    rcs[-1] = rcs[0]  # -180 and 180 are one direction
    closed = g.TabulatedRCS(az_closed, el, rcs)
    open_ = g.TabulatedRCS(az_closed[:-1], el, rcs[:-1])
    queries = np.linspace(-400, 400, 81)
    # the same nodes and weights: the same floating-point operations
    np.testing.assert_array_equal(closed.rcs_at(queries, 10.0), open_.rcs_at(queries, 10.0))
    assert float(closed.rcs_at(170.0, 0.0)) == pytest.approx(math.sqrt(rcs[-2, 1] * rcs[0, 1]), rel=1e-13)
    assert float(closed.rcs_at(-170.0, 0.0)) == pytest.approx(math.sqrt(rcs[0, 1] * rcs[1, 1]), rel=1e-13)
    assert closed.azimuth_deg.size == az_closed.size - 1


def test_a_table_pickles_and_its_arrays_are_read_only():
    table = g.example_table()
    again = pickle.loads(pickle.dumps(table))
    los = np.random.default_rng(4).normal(size=(20, 3))
    np.testing.assert_array_equal(again.rcs(los), table.rcs(los))
    with pytest.raises(ValueError):
        table.rcs_m2[0, 0] = 1.0


def test_the_shipped_table_is_its_stated_model_at_the_nodes():
    table = g.example_table()
    assert table.azimuth_deg.size == 72 and table.elevation_deg.size == 37  # 5 deg grid, the seam once
    los = sig._los_from_angles(table.azimuth_deg[:, None], table.elevation_deg[None, :])
    # the file holds 6 significant digits: a relative rounding error of at most 5e-6
    np.testing.assert_allclose(table.rcs_m2, sig._c172_like_rcs(los), rtol=5e-6)
    # its structure: a nose-on minimum, the wing's specular lobe from above and below, the broadside lobe
    nose, side, belly = (float(table.rcs(v)) for v in ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
    assert nose < 0.1 < side < belly
    wing = 4 * math.pi * (1.5 * 11.0) ** 2 / 2.0 ** 2  # 4 pi A^2 / lambda^2 of the wing at 2 m
    fuselage_below = math.pi * 4.1 ** 2 * 0.55 ** 2 / 0.7 ** 2  # pi a^2 b^2 / c^2
    assert belly == pytest.approx(wing + fuselage_below, rel=5e-6)  # the file's 6 digits


def test_the_example_table_is_package_data_beside_the_module():
    from importlib import resources
    path = resources.files("rosefly.guidance") / "data" / "c172_like_rcs.csv"
    text = path.read_text(encoding="utf-8")
    assert "ILLUSTRATIVE MODEL" in text and "NOT A MEASURED AIRCRAFT" in text


# --- the CSV reader's errors ---

GOOD_ROWS = [(a, e, 2.0 if e == -90 else 3.0 if e == 90 else 1.0 + a / 1000) for a in (0, 90, 180, 270)
             for e in (-90, 0, 90)]


def _write(tmp_path, rows, header="azimuth_deg,elevation_deg,rcs_m2", name="t.csv", comments=("# a test",)):
    path = tmp_path / name
    lines = list(comments) + ([header] if header is not None else []) + [",".join(map(str, r)) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_good_csv_reads_in_any_row_order(tmp_path):
    rows = list(GOOD_ROWS)
    np.random.default_rng(0).shuffle(rows)
    table = g.TabulatedRCS.from_csv(_write(tmp_path, rows))
    np.testing.assert_array_equal(table.azimuth_deg, [0, 90, 180, 270])
    np.testing.assert_array_equal(table.elevation_deg, [-90, 0, 90])
    assert float(table.rcs_at(270.0, 0.0)) == pytest.approx(1.27, rel=1e-15)  # a node: the exp-log round trip


def _bad(rows, k, cell):
    rows = [list(r) for r in GOOD_ROWS]
    rows[k] = cell
    return rows


# line numbers: 1 the comment, 2 the header, 3.. the rows (row k on line k + 3)
@pytest.mark.parametrize("rows, words", [
    (_bad(GOOD_ROWS, 2, (0, 90, "big")), ["line 5", "column 3 (rcs_m2)", "not a number", "'big'"]),
    (_bad(GOOD_ROWS, 4, ("x", 0, 1.0)), ["line 7", "column 1 (azimuth_deg)", "not a number"]),
    (_bad(GOOD_ROWS, 1, (0, 0, -1.0)), ["line 4", "column 3 (rcs_m2)", "> 0"]),
    (_bad(GOOD_ROWS, 1, (0, 0, 0.0)), ["line 4", "column 3 (rcs_m2)", "> 0"]),
    (_bad(GOOD_ROWS, 1, (0, 0, "nan")), ["line 4", "column 3 (rcs_m2)", "finite"]),
    (_bad(GOOD_ROWS, 1, (0, 0, "inf")), ["line 4", "column 3 (rcs_m2)", "finite"]),
    (_bad(GOOD_ROWS, 1, (0, 95, 1.0)), ["line 4", "column 2 (elevation_deg)", "[-90, 90]"]),
    (_bad(GOOD_ROWS, 1, (0, 0)), ["line 4", "expected 3 columns"]),
    (GOOD_ROWS + [(90, 0, 5.0)], ["line 15", "duplicate", "azimuth 90 deg, elevation 0 deg", "first on line 7"]),
    (GOOD_ROWS[:-1], ["misses 1 point", "azimuth 270 deg, elevation 90 deg"]),
    ([r for r in GOOD_ROWS if r[0] in (0, 90)], ["cover one period", "0 to 90 deg"]),
    ([r for r in GOOD_ROWS if r[1] != 90], ["elevation_deg must run from -90 to 90"]),
    (_bad(GOOD_ROWS, 3, (90, -90, 2.5)), ["pole", "line 6 (azimuth 90 deg, elevation -90 deg)"]),
    (GOOD_ROWS + [(360, -90, 2.0), (360, 0, 1.5), (360, 90, 3.0)],
     ["same direction", "line 16 (azimuth 360 deg, elevation 0 deg)"]),
    ([(a * 2, e, s) for a, e, s in GOOD_ROWS], ["cover one period (360 deg)", "0 to 540 deg"]),
    ([], ["no grid points"]),
])
def test_a_malformed_csv_is_refused_naming_file_line_and_column(tmp_path, rows, words):
    path = _write(tmp_path, rows, name="broken_table.csv")
    with pytest.raises(ValueError) as raised:
        g.TabulatedRCS.from_csv(path)
    message = str(raised.value)
    assert str(path) in message
    for word in words:
        assert word in message, message


@pytest.mark.parametrize("header, words", [
    ("azimuth,elevation,rcs", ["line 2", "the header must be azimuth_deg,elevation_deg,rcs_m2"]),
    (None, ["line 2", "the header must be"]),  # the first row is taken for a header and refused
])
def test_a_csv_without_its_header_is_refused(tmp_path, header, words):
    path = _write(tmp_path, GOOD_ROWS, header=header)
    with pytest.raises(ValueError) as raised:
        g.TabulatedRCS.from_csv(path)
    assert str(path) in str(raised.value)
    for word in words:
        assert word in str(raised.value)


def test_an_empty_or_missing_csv_is_refused_by_name(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("# nothing\n\n")
    with pytest.raises(ValueError, match="empty.csv: no header line"):
        g.TabulatedRCS.from_csv(empty)
    with pytest.raises(ValueError, match="absent.csv: cannot read"):
        g.TabulatedRCS.from_csv(tmp_path / "absent.csv")


@pytest.mark.parametrize("az, el, rcs, words", [
    ([0, 90, 180, 270], [-90, 90], np.ones((4, 3)), "shape"),
    ([0, 90, 90, 270], [-90, 90], np.ones((4, 2)), "strictly increasing"),
    ([0, 90, 180, 270], [90, -90], np.ones((4, 2)), "elevation_deg must be strictly increasing"),
    ([0], [-90, 90], np.ones((1, 2)), "at least 2"),
    ([0, 90, 180, 270], [-90, 0, 90], -np.ones((4, 3)), "rcs_m2 must be finite and > 0"),
    ([0, 90, 180, np.nan], [-90, 90], np.ones((4, 2)), "azimuth_deg must be finite"),
])
def test_a_bad_table_is_refused_naming_the_argument(az, el, rcs, words):
    with pytest.raises(ValueError, match=words):
        g.TabulatedRCS(az, el, rcs)
