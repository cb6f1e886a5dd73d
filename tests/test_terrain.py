"""rosefly.guidance.terrain and line_of_sight: the grid, its sources, the line of sight, the horizon and
the masking altitude, each against a value computed another way."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from rosefly.aircraft.geodesy import MapProjection
from rosefly.guidance.line_of_sight import (EARTH_RADIUS, clearance, line_of_sight, masking_altitude,
                                            masking_band, radar_horizon, visible_height)
from rosefly.guidance.terrain import Terrain, TerrainError

from terrain_rays import sphere_ray_visible

TWO_KR = 2.0 * 4.0 / 3.0 * EARTH_RADIUS


@pytest.fixture(scope="module")
def jacksboro() -> Terrain:
    return Terrain.sample("jacksboro")


def test_bilinear_by_hand():
    # rows south to north: row 0 at north 0, row 1 at north 100
    t = Terrain(np.array([[0.0, 10.0, 20.0], [30.0, 40.0, 50.0], [60.0, 70.0, 80.0]]), 0.0, 0.0, 100.0, 100.0)
    assert t.elevation(50.0, 50.0) == pytest.approx(20.0, abs=1e-12)  # mean of 0, 10, 30, 40
    assert t.elevation(150.0, 25.0) == pytest.approx(22.5, abs=1e-12)  # 15 + 0.25 * (45 - 15)
    assert t.elevation(200.0, 200.0) == pytest.approx(80.0, abs=1e-12)  # the far corner node itself
    z = t.elevation(np.array([[0.0, 100.0], [250.0, -1.0]]), np.array([[100.0, 100.0], [0.0, 0.0]]))
    assert z.shape == (2, 2)
    assert z[0, 0] == 30.0 and z[0, 1] == 40.0
    assert np.isnan(z[1]).all()  # beyond the grid: unknown
    assert t.offset(1000.0, 0.0).elevation(1150.0, 25.0) == pytest.approx(22.5, abs=1e-12)


def _write_npz(path, elevation, north_first: bool):
    rows, cols = elevation.shape
    d = 1.0 / 1200.0  # 3 arc-seconds
    north, south = 36.0 + rows * d, 36.0
    np.savez(path, elevation=elevation, dx=d, dy=d, xmin=-84.0, xmax=-84.0 + cols * d,
             ymin=north if north_first else south, ymax=south if north_first else north)


@pytest.mark.parametrize("north_first", [True, False])
def test_npz_row_order(tmp_path, north_first):
    """ymin is row 0's edge: the Jacksboro layout (ymin north) and the other order both land north up."""
    h = np.zeros((40, 30), dtype=np.int16)
    h[0, :] = 1000  # row 0: the northern edge when ymin holds the northern latitude
    _write_npz(tmp_path / "t.npz", h, north_first)
    t = Terrain.from_npz(tmp_path / "t.npz")
    west, east, south, north = t.bounds
    top, bottom = t.elevation(0.0, north), t.elevation(0.0, south)
    high, low = (top, bottom) if north_first else (bottom, top)
    assert high > 900.0 and low == pytest.approx(0.0, abs=1e-9)


def test_jacksboro_file_layout():
    """Read from the file itself: ymin is the northern latitude and the edges hold whole cells."""
    from matplotlib import cbook

    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as d:
        assert float(d["ymin"]) > float(d["ymax"])
        assert (float(d["ymin"]) - float(d["ymax"])) / float(d["dy"]) == pytest.approx(344, abs=1e-6)
        assert (float(d["xmax"]) - float(d["xmin"])) / float(d["dx"]) == pytest.approx(403, abs=1e-6)


def test_jacksboro_sample(jacksboro):
    west, east, south, north = jacksboro.bounds
    assert east - west == pytest.approx(30.0e3, rel=0.02) and north - south == pytest.approx(31.8e3, rel=0.02)
    assert jacksboro.spacing == pytest.approx(74.5, abs=0.5)  # 3 arc-seconds of longitude at 36.6 deg
    h = jacksboro.heights
    assert not np.isnan(h).any()  # the rectangle lies inside the source
    # bilinear resampling stays within the source's range, and reaches near its extremes (a cell's slope)
    assert 236.0 <= h.min() < 250.0 and 1060.0 < h.max() <= 1076.0


def test_projection_agrees_with_map_projection(tmp_path):
    """A field linear in latitude and longitude is reproduced exactly by bilinear interpolation; sampled
    through the aircraft's own MapProjection (not pyproj), the plane grid gives it back."""
    rows, cols = 120, 100
    d = 1.0 / 1200.0
    lat = 36.0 + rows * d - (np.arange(rows) + 0.5) * d  # north to south, as Jacksboro
    lon = -84.0 + (np.arange(cols) + 0.5) * d
    field = 1e4 * (lat[:, None] - 36.0) + 3e3 * (lon[None, :] + 84.0)
    _write_npz(tmp_path / "lin.npz", field, north_first=True)
    origin = (36.05, -83.96)
    t = Terrain.from_npz(tmp_path / "lin.npz", origin=origin)
    projection = MapProjection(*origin)
    rng = np.random.default_rng(3)
    for la, lo in zip(rng.uniform(36.01, 36.09, 50), rng.uniform(-83.99, -83.93, 50)):
        east, north = projection.forward(la, lo)[:2]
        # the field moves 1e4 m per deg: 1 mm of projection difference is 1e-7 m; the plane grid's
        # own bilinear error on a field curved only by the map's curvature is far below 1e-3 m
        assert t.elevation(east, north) == pytest.approx(1e4 * (la - 36.0) + 3e3 * (lo + 84.0), abs=1e-3)


def test_npz_errors(tmp_path):
    np.savez(tmp_path / "bad.npz", elevation=np.zeros((4, 4)))
    with pytest.raises(TerrainError, match=r"bad\.npz: missing .*xmin"):
        Terrain.from_npz(tmp_path / "bad.npz")
    d = 1.0 / 1200.0
    np.savez(tmp_path / "edges.npz", elevation=np.zeros((4, 4)), dx=d, dy=d, xmin=0.0, xmax=5 * d, ymin=0.0,
             ymax=4 * d)
    with pytest.raises(TerrainError, match=r"edges\.npz: edges disagree.*5 for 4 columns"):
        Terrain.from_npz(tmp_path / "edges.npz")
    with pytest.raises(TerrainError, match="no sample terrain 'alps'; allowed: 'jacksboro'"):
        Terrain.sample("alps")


def test_geotiff_needs_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "rasterio", None)  # as if it were not installed
    with pytest.raises(TerrainError, match=r"dem\.tif: .*rasterio.*rosefly\[terrain\]"):
        Terrain.from_geotiff(tmp_path / "dem.tif")


@pytest.mark.parametrize("k", [4.0 / 3.0, 1.0])
@pytest.mark.parametrize("ground", [0.0, 250.0])
def test_flat_horizon(k, ground):
    """On level terrain the line of sight switches at sqrt(2 k R)(sqrt h1 + sqrt h2) within 0.1 %."""
    flat = Terrain.flat(ground, half_width=200e3, spacing=500.0)
    for h1, h2 in [(10.0, 150.0), (100.0, 300.0), (30.0, 1000.0)]:
        d = float(radar_horizon(h1, h2, k))
        pts = [(d * 0.999, 0.0, ground + h2), (d * 1.001, 0.0, ground + h2),
               (0.0, -d * 0.999, ground + h2), (-d * 0.7071 * 1.001, d * 0.7071 * 1.001, ground + h2)]
        seen = line_of_sight(flat, (0.0, 0.0, ground + h1), pts, k=k, step=20.0)
        assert seen.tolist() == [True, False, True, False]
    assert float(radar_horizon(100.0, 0.0)) == pytest.approx(math.sqrt(2 * 4 / 3 * EARTH_RADIUS * 100.0))


def _ridge() -> Terrain:
    """A straight north-south ridge 500 m high at east = 5000 m (triangular, 1 km either side), 0 elsewhere."""
    east = np.arange(0.0, 12001.0, 100.0)
    profile = np.clip(500.0 * (1.0 - np.abs(east - 5000.0) / 1000.0), 0.0, None)
    return Terrain(np.tile(profile, (41, 1)), 0.0, -2000.0, 100.0, 100.0, "ridge")


def test_ridge_shadow():
    """Behind the ridge the grazing ray over its crest sets the shadow: from a radar at 10 m, a point at
    10 km is visible above h = 10 + 2 (500 - 10) + (d^2 - d x) / (2 k R) = 990 + 5e7 / (2 k R) m."""
    ridge = _ridge()
    radar = (0.0, 0.0, 10.0)
    shadow = 990.0 + 5e7 / TWO_KR  # 992.943 m
    # a sample falls on the crest (d / 200 steps of 50 m): the clearance is exact, 0.5 h - 495 - x(d-x)/2kR
    c = clearance(ridge, radar, [(10000.0, 0.0, 1000.0)], step=50.0)
    assert c[0] == pytest.approx(0.5 * 1000.0 - 495.0 - 2.5e7 / TWO_KR, abs=1e-9)
    assert line_of_sight(ridge, radar, [(10000.0, 0.0, shadow + 0.01), (10000.0, 0.0, shadow - 0.01)],
                         step=50.0).tolist() == [True, False]
    assert line_of_sight(ridge, radar, (4000.0, 0.0, 1.0))  # in front of the ridge: seen down to the ground
    mask = masking_altitude(ridge, radar, spacing=50.0)
    # the sweep's samples are 25 m apart along the ray: the crest sample is exact on the ray due east
    assert mask.elevation(10000.0, 0.0) == pytest.approx(shadow, abs=0.05)
    assert mask.elevation(4000.0, 0.0) == pytest.approx(0.0, abs=1e-9)  # the ground itself


def test_summit_visible_fraction(jacksboro):
    """From a radar 10 m above the summit, points 150 m above the ground: the visible fraction by the
    ray test, by the masking raster and by the independent sphere ray test agree."""
    i, j = np.unravel_index(np.argmax(jacksboro.heights), jacksboro.shape)
    radar = (jacksboro.east0 + j * jacksboro.d_east, jacksboro.north0 + i * jacksboro.d_north,
             float(jacksboro.heights[i, j]) + 10.0)
    rng = np.random.default_rng(24)
    west, east, south, north = jacksboro.bounds
    n = 400
    pts = np.column_stack([rng.uniform(west, east, n), rng.uniform(south, north, n), np.zeros(n)])
    pts[:, 2] = jacksboro.elevation(pts[:, 0], pts[:, 1]) + 150.0
    seen = line_of_sight(jacksboro, radar, pts)
    independent = np.array([sphere_ray_visible(jacksboro, radar, p) for p in pts])
    mask = masking_altitude(jacksboro, radar)
    raster = pts[:, 2] >= mask.elevation(pts[:, 0], pts[:, 1])
    assert 0.2 < seen.mean() < 0.9  # the hills hide part of the map and not all of it
    # the two ray tests differ only where a ray grazes a crest within the sampling's error (a few cm):
    # at most 1 point in 200; the raster interpolates across rays one cell apart: 2 in 100
    assert np.mean(seen != independent) <= 0.005
    assert np.mean(seen != raster) <= 0.02
    assert abs(seen.mean() - raster.mean()) <= 0.01


def test_refusals():
    flat = Terrain.flat(0.0, 1000.0, 100.0)
    with pytest.raises(ValueError, match="effective-Earth factor k"):
        line_of_sight(flat, (0, 0, 10), (100, 0, 10), k=0.0)
    with pytest.raises(ValueError, match="non-negative"):
        radar_horizon(-1.0, 10.0)
    with pytest.raises(TerrainError, match="d_east is a positive spacing"):
        Terrain(np.zeros((2, 2)), 0.0, 0.0, 0.0, 1.0)
    assert not line_of_sight(flat, (0, 0, 10), (100, 0, -5.0))  # below the ground


def test_a_ray_test_does_not_depend_on_the_other_points_of_the_call(jacksboro):
    # each ray is sampled as if it were tested alone: a near point gives the same clearance with a far one
    radar = (0.0, 0.0, float(jacksboro.elevation(0.0, 0.0)) + 10.0)
    near, far = (1234.5, -876.0, 700.0), (12000.0, 9000.0, 900.0)
    assert clearance(jacksboro, radar, [near, far])[0] == clearance(jacksboro, radar, near)
    assert clearance(jacksboro, radar, [far, near])[1] == clearance(jacksboro, radar, near)


def test_visible_height_is_the_ray_tests_threshold(jacksboro):
    # a millimetre above the lowest visible height the ray test sees the point, a millimetre below it does not
    radar = (3000.0, -11000.0, float(jacksboro.elevation(3000.0, -11000.0)) + 10.0)
    rng = np.random.default_rng(7)
    west, east, south, north = jacksboro.bounds
    n = 500
    pts = np.column_stack([rng.uniform(west, east, n), rng.uniform(south, north, n), np.zeros(n)])
    h = visible_height(jacksboro, radar, pts)
    assert np.all(np.isfinite(h)) and np.all(h >= jacksboro.elevation(pts[:, 0], pts[:, 1]))
    for offset, seen in ((1e-3, True), (-1e-3, False)):
        pts[:, 2] = h + offset
        assert np.all(line_of_sight(jacksboro, radar, pts) == seen)


def test_the_masking_band_bounds_the_rasters_error_at_other_points(jacksboro):
    # the band is measured at 4000 seeded points; at 4000 others the raster's lookup lies within it of the
    # exact lowest visible height (measured there: the largest error is about half the band)
    radar = (3000.0, -11000.0, float(jacksboro.elevation(3000.0, -11000.0)) + 10.0)
    mask = masking_altitude(jacksboro, radar)
    band = masking_band(jacksboro, radar, mask)
    assert 1.0 < band < 60.0
    rng = np.random.default_rng(99)
    west, east, south, north = jacksboro.bounds
    pts = np.column_stack([rng.uniform(west, east, 4000), rng.uniform(south, north, 4000), np.zeros(4000)])
    error = np.abs(mask.elevation(pts[:, 0], pts[:, 1]) - visible_height(jacksboro, radar, pts))
    assert np.nanmax(error) < band


def test_height_at_is_elevation_for_one_point(jacksboro):
    rng = np.random.default_rng(3)
    west, east, south, north = jacksboro.bounds
    e, n = rng.uniform(west - 500.0, east + 500.0, 300), rng.uniform(south - 500.0, north + 500.0, 300)
    by_array = jacksboro.elevation(e, n)
    by_point = np.array([jacksboro.height_at(float(a), float(b)) for a, b in zip(e, n)])
    np.testing.assert_array_equal(by_point, by_array)  # the same formula in the same order: to the bit
    assert np.isnan(by_point).any()  # some beyond the grid
