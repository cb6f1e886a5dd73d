"""The planning plane against PROJ, and the extent over which its planar exposure holds.

References never go through rosefly's geodesy: positions against pyproj's transformer for
``+proj=aeqd +ellps=WGS84``, directions against a 1 m step along a geodesic (pyproj's ``Geod``)
projected by that transformer, exposures on the ellipsoid with geodesic ranges and lengths.
"""

from __future__ import annotations

import math

import numpy as np
import pyproj
import pytest

from rosefly.aircraft.geodesy import PLANAR_EXPOSURE_TOLERANCE, MapProjection, planar_extent
from rosefly.sim.scenario import ScenarioError, parse_scenario

GEOD = pyproj.Geod(ellps="WGS84")
# origins: mid-latitude, far north, beside and at a pole, on the equator at the antimeridian
ORIGINS = [(39.78, -84.05), (60.0, 10.0), (89.5, 30.0), (90.0, 0.0), (-89.9, 45.0), (0.3, 179.9), (-33.0, -179.95)]
POINTS = [(300e3, 0.0), (0.0, 300e3), (-200e3, 150e3), (1e3, -2e3), (4e5, -4e5), (0.0, 0.0), (0.3, -0.2)]


def _proj(origin: tuple[float, float]) -> pyproj.Transformer:
    return pyproj.Transformer.from_crs("EPSG:4326", MapProjection(*origin).definition, always_xy=True)


@pytest.mark.parametrize("origin", ORIGINS)
def test_projection_is_proj_aeqd(origin):
    projection, proj = MapProjection(*origin), _proj(origin)
    for east, north in POINTS:
        lat, lon, _, _ = projection.inverse(east, north)
        x, y = proj.transform(lon, lat)
        assert math.hypot(x - east, y - north) < 1e-6  # observed <= 4e-9 m
        e2, n2, _, _ = projection.forward(lat, lon)
        assert math.hypot(e2 - east, n2 - north) < 1e-6


@pytest.mark.parametrize("origin", ORIGINS)
def test_directions_in_the_plane_follow_the_projected_track(origin):
    """A 1 m step along a true course, projected by PROJ: its bearing in the plane is to_grid's."""
    projection, proj = MapProjection(*origin), _proj(origin)
    for east, north in POINTS[:5]:
        lat, lon, out, here = projection.inverse(east, north)
        scale = projection.transverse_scale(east, north)
        x, y = proj.transform(lon, lat)
        for course in (0.3, 1.2, 2.5, -2.0, math.pi):
            lon2, lat2, _ = GEOD.fwd(lon, lat, math.degrees(course), 1.0)
            x2, y2 = proj.transform(lon2, lat2)
            g_east, g_north = projection.to_grid(math.sin(course), math.cos(course), out, here, scale)
            # observed <= 2.4e-7 rad, the step's own curvature and PROJ's rounding
            assert abs(math.remainder(math.atan2(g_east, g_north) - math.atan2(x2 - x, y2 - y), 2 * math.pi)) < 1e-6
            assert math.hypot(g_east, g_north) == pytest.approx(math.hypot(x2 - x, y2 - y), abs=1e-6)
            back = projection.from_grid(g_east, g_north, out, here, scale)
            assert back == pytest.approx((math.sin(course), math.cos(course)), abs=1e-12)


def _planar_error(lat0: float, distance: float, bearing: float, direction: float, exponent: int) -> float:
    """Planar over ellipsoidal exposure minus 1 of a straight 60 km path passing 3 km from a threat.

    The threat lies ``distance`` (m) from the origin on ``bearing``; the path runs on ``direction``
    (rad, in the plane). On the ellipsoid the path's points are the projection's inverse, ranges and
    lengths geodesic.
    """
    projection = MapProjection(lat0, 0.0)
    te, tn = distance * math.sin(bearing), distance * math.cos(bearing)
    ue, un = math.sin(direction), math.cos(direction)
    s = np.linspace(-30e3, 30e3, 2001)
    pe, pn = te + 3e3 * un + s * ue, tn - 3e3 * ue + s * un
    f = np.hypot(pe - te, pn - tn) ** -exponent
    planar = np.sum(0.5 * (f[1:] + f[:-1]) * np.hypot(np.diff(pe), np.diff(pn)))
    lat, lon = np.array([projection.inverse(e, n)[:2] for e, n in zip(pe, pn)]).T
    t_lat, t_lon, _, _ = projection.inverse(te, tn)
    _, _, r = GEOD.inv(np.full(len(s), t_lon), np.full(len(s), t_lat), lon, lat)
    _, _, ds = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    f = r ** -exponent
    return planar / np.sum(0.5 * (f[1:] + f[:-1]) * ds) - 1.0


@pytest.mark.parametrize("exponent", [2, 4])
def test_planar_exposure_holds_to_0p1_percent_within_the_extent(exponent):
    """Worst over origin latitudes, threat bearings and path directions, at and beyond the limit."""
    limit = planar_extent(exponent)
    cases = [(lat0, bearing, direction) for lat0 in (0.0, 45.0, 89.5) for bearing in (0.0, 2.5)
             for direction in np.linspace(0.0, math.pi, 5)[:-1]]

    def worst(distance: float) -> float:
        return max(abs(_planar_error(lat0, distance, b, d, exponent)) for lat0, b, d in cases)

    at_limit = worst(limit)
    assert at_limit < PLANAR_EXPOSURE_TOLERANCE  # observed 7.7e-4 (radar, 250 km), 8.5e-4 (passive, 440 km)
    assert at_limit > 0.6 * PLANAR_EXPOSURE_TOLERANCE  # the limit is not needlessly tight
    assert worst(1.2 * limit) > PLANAR_EXPOSURE_TOLERANCE  # and beyond it the error is too large


def _scenario_text(threat_east: float, kind: str = "radar", start_east: float | None = None) -> str:
    start = threat_east + 10000.0 if start_east is None else start_east
    return f"""
name = "far"
[world]
origin = {{ lat = 60.0, lon = 10.0 }}
[[threats]]
kind = "{kind}"
east = {threat_east}
north = 0.0
[[vehicles]]
name = "c172"
start = {{ east = {start}, north = 0.0 }}
goal = {{ east = {threat_east + 7071.068}, north = 7071.068 }}
altitude = 1500.0
speed = 52.0
"""


def test_scenarios_beyond_the_planar_extent_are_rejected_naming_the_field():
    parse_scenario(_scenario_text(235e3))
    with pytest.raises(ScenarioError, match=r"far: threats\[0\]: .*255 km from world\.origin.*within 250 km") as info:
        parse_scenario(_scenario_text(255e3), source="far")
    assert info.value.field == "threats[0]"
    with pytest.raises(ScenarioError, match=r"vehicles\[0\]\.start: .*260 km.*within 250 km"):
        parse_scenario(_scenario_text(235e3, start_east=260e3), source="far")
    # a passive sensor's exposure (exponent 2) holds farther out
    parse_scenario(_scenario_text(420e3, kind="passive"))
    with pytest.raises(ScenarioError, match=r"threats\[0\]: .*450 km.*exponent 2.*within 440 km"):
        parse_scenario(_scenario_text(450e3, kind="passive"), source="far")
