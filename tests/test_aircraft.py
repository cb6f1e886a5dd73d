"""Tests of the aircraft package against the real JSBSim: loading, catalogue, geodesy, trim, flights."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import jsbsim
import numpy as np
import pyproj
import pytest

from rosefly import aircraft as aircraft_package
from rosefly.aircraft import (SUPPORTED_MODELS, Aircraft, AircraftState, TrimError, UnknownAircraftError,
                              UnknownPropertyError, available_models, envelope_problems, turn_limits)
from rosefly.aircraft import properties as catalogue_module
from rosefly.aircraft.atmosphere import calibrated_airspeed, isa
from rosefly.aircraft.geodesy import (WGS84_A, WGS84_B, WGS84_E2, LocalFrame, ecef_to_geodetic, geodetic_to_ecef,
                                      wrap_angle)
from rosefly.aircraft.loading import new_executive
from rosefly.aircraft.properties import CATALOGUE, BoundProperties, Property, catalogue_entry
from rosefly.guidance.frame import wrap_angle as guidance_wrap_angle

ORIGIN = (45.0, -100.0)  # deg
G = 9.80665


def fly(plane: Aircraft, seconds: float, turn_rate: float, altitude: float, airspeed: float,
        hz: float = 10.0) -> list[AircraftState]:
    """States sampled at ``hz`` while holding the commands, as a 10 Hz guidance loop would."""
    chunk = round(1.0 / (plane.dt * hz))
    states = []
    for _ in range(round(seconds * hz)):
        plane.step(turn_rate, altitude, airspeed, chunk)
        states.append(plane.state)
        assert states[-1].failed is None, states[-1].failed
    return states


def column(states: list[AircraftState], name: str) -> np.ndarray:
    return np.array([getattr(s, name) for s in states])


# --- geodesy -------------------------------------------------------------------------------------

def test_geodesy_known_points() -> None:
    assert geodetic_to_ecef(0.0, 0.0, 0.0) == pytest.approx((WGS84_A, 0.0, 0.0), abs=1e-6)
    assert geodetic_to_ecef(0.0, math.pi / 2, 100.0) == pytest.approx((0.0, WGS84_A + 100.0, 0.0), abs=1e-6)
    assert geodetic_to_ecef(math.pi / 2, 0.0, 0.0) == pytest.approx((0.0, 0.0, WGS84_B), abs=1e-6)
    assert ecef_to_geodetic(0.0, 0.0, -WGS84_B - 50.0) == pytest.approx((-math.pi / 2, 0.0, 50.0), abs=1e-9)
    # WGS84 semi-minor axis from its definition: b = 6356752.314245 m.
    assert WGS84_B == pytest.approx(6356752.314245, abs=1e-6)


def test_geodesy_round_trips() -> None:
    rng = np.random.default_rng(7)
    for lat, lon, h in zip(rng.uniform(-math.pi / 2, math.pi / 2, 500), rng.uniform(-math.pi, math.pi, 500),
                           rng.uniform(-1000.0, 50000.0, 500)):
        lat2, lon2, h2 = ecef_to_geodetic(*geodetic_to_ecef(lat, lon, h))
        assert lat2 == pytest.approx(lat, abs=1e-12)
        assert math.remainder(lon2 - lon, 2 * math.pi) * math.cos(lat) == pytest.approx(0.0, abs=1e-12)
        assert h2 == pytest.approx(h, abs=1e-6)
    frame = LocalFrame(*ORIGIN)
    for e, n, u in rng.uniform(-50000.0, 50000.0, (200, 3)):
        assert frame.ecef_to_enu(*frame.enu_to_ecef(e, n, u)) == pytest.approx((e, n, u), abs=1e-6)
        lat, lon, up = frame.geodetic_at(e, n, 1500.0)
        assert ecef_to_geodetic(*frame.enu_to_ecef(e, n, up))[2] == pytest.approx(1500.0, abs=1e-5)


def test_enu_matches_local_radii_of_curvature() -> None:
    """A small step in latitude/longitude is M dlat north and N cos(lat) dlon east."""
    frame = LocalFrame(*ORIGIN)
    lat0 = math.radians(ORIGIN[0])
    w = math.sqrt(1.0 - WGS84_E2 * math.sin(lat0) ** 2)
    meridian, prime = WGS84_A * (1.0 - WGS84_E2) / w**3, WGS84_A / w
    d = 1e-5  # rad, about 64 m
    east, north, up = frame.geodetic_to_enu(lat0 + d, math.radians(ORIGIN[1]), 0.0)
    assert north == pytest.approx(meridian * d, rel=1e-4, abs=0.0) and abs(east) < 1e-6 and abs(up) < 0.01
    east, north, up = frame.geodetic_to_enu(lat0, math.radians(ORIGIN[1]) + d, 0.0)
    assert east == pytest.approx(prime * math.cos(lat0) * d, rel=1e-4, abs=0.0)


def test_geodesy_agrees_with_jsbsim(tmp_path) -> None:
    plane = Aircraft("c172x", *ORIGIN, tmp_path)
    plane.initialise(3000.0, -2000.0, 1200.0, 50.0, 0.0)
    fdm = plane._executive()
    ecef = [fdm[f"position/ecef-{c}-ft"] * 0.3048 for c in "xyz"]
    lat, lon, h = ecef_to_geodetic(*ecef)
    assert math.degrees(lat) == pytest.approx(fdm["position/lat-geod-deg"], abs=1e-9)
    assert math.degrees(lon) == pytest.approx(fdm["position/long-gc-deg"], abs=1e-9)
    assert h == pytest.approx(fdm["position/geod-alt-ft"] * 0.3048, abs=1e-3)
    state = plane.state  # the state's latitude and longitude are those of its ECEF position
    assert (state.latitude, state.longitude) == pytest.approx((math.degrees(lat), math.degrees(lon)), abs=1e-9)
    plane.close()


def test_convergence_is_the_direction_of_true_north_in_the_frame() -> None:
    """Against a step of 1 m along a true course at the point, carried through ECEF into the frame."""
    for origin_lat in (39.78, 88.0, -60.0):
        frame = LocalFrame(origin_lat, -84.05)
        for east, north in ((10000.0, 0.0), (-7000.0, 7000.0), (3000.0, -9000.0), (0.0, 10000.0)):
            lat, lon, up = frame.geodetic_at(east, north, 1500.0)
            there = LocalFrame(math.degrees(lat), math.degrees(lon), 1500.0)
            base = frame.ecef_to_enu(*there.enu_to_ecef(0.0, 0.0, 0.0))
            for course in (0.0, 1.0, -2.5, math.pi):
                step = frame.ecef_to_enu(*there.enu_to_ecef(math.sin(course), math.cos(course), 0.0))
                seen = math.atan2(step[0] - base[0], step[1] - base[1])
                # 1e-6 rad: the two tangent planes are tilted by d / R, which bends angles by ~(d / R)**2
                assert abs(wrap_angle(seen - course - frame.convergence(lat, lon))) < 1e-6
    dayton = LocalFrame(39.78, -84.05)
    assert dayton.convergence(*dayton.geodetic_at(0.0, 10000.0, 0.0)[:2]) == pytest.approx(0.0, abs=1e-12)
    assert math.degrees(dayton.convergence(*dayton.geodetic_at(10000.0, 0.0, 0.0)[:2])) == pytest.approx(
        -0.0747, abs=1e-4)  # 10 km east: -sin(lat) * d / (N cos(lat))


def test_aircraft_and_guidance_wrap_angles_alike() -> None:
    """Both packages wrap to (-pi, pi]: +-pi (and odd multiples) to +pi, everything else the same."""
    for angle in (math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 5 * math.pi):
        assert wrap_angle(angle) == guidance_wrap_angle(angle) == math.pi
    rng = np.random.default_rng(3)
    for angle in rng.uniform(-20.0, 20.0, 2000):
        wrapped = wrap_angle(angle)
        assert -math.pi < wrapped <= math.pi
        assert wrapped == pytest.approx(guidance_wrap_angle(angle), abs=1e-14)
        assert math.remainder(wrapped - angle, 2 * math.pi) == pytest.approx(0.0, abs=1e-14)
    for inside in (0.3, -1e-300, math.nextafter(-math.pi, 0.0), 2.0):
        assert wrap_angle(inside) == inside  # unchanged to the bit


def test_state_directions_are_wrapped_to_minus_pi_exclusive(tmp_path) -> None:
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        start = plane.initialise(0.0, 0.0, 1500.0, 52.0, -math.pi)  # due south, named from the other side
        assert start.heading == pytest.approx(math.pi, abs=1e-9) and start.heading <= math.pi
        states = [start] + fly(plane, 10.0, 0.0, 1500.0, 52.0)
    for state in states:
        assert -math.pi < state.heading <= math.pi and -math.pi < state.course <= math.pi
        assert abs(wrap_angle(state.course - math.pi)) < math.radians(1.0)


def test_course_heading_and_wind_are_directions_in_the_planning_plane(tmp_path) -> None:
    """10 km east of an origin at 88 deg N true north is 2.6 deg left of the plane's north axis.

    A course held there must move the projected position along that course (else a flight aimed
    at a goal misses it: 9.4 km near 89 deg with true courses), and a start's heading and wind are
    on the plane's axes too. References: PROJ's aeqd through pyproj, and pyproj's geodesics.
    """
    origin = (88.0, -84.05)
    aeqd = pyproj.Transformer.from_crs("EPSG:4326", f"+proj=aeqd +lat_0={origin[0]} +lon_0={origin[1]} +ellps=WGS84",
                                       always_xy=True)
    geod = pyproj.Geod(ellps="WGS84")

    def plane_bearing(lat: float, lon: float, true_direction: float) -> float:
        """Bearing in the plane (rad) of a 1 m step along a true direction (rad) from a point (deg)."""
        lon2, lat2, _ = geod.fwd(lon, lat, math.degrees(true_direction), 1.0)
        (x, x2), (y, y2) = aeqd.transform([lon, lon2], [lat, lat2])
        return math.atan2(x2 - x, y2 - y)

    wind_east, wind_north = 6.0, -3.0
    with Aircraft("c172x", *origin, tmp_path) as plane:
        start = plane.initialise(10000.0, 0.0, 1500.0, 52.0, 0.3, wind_east=wind_east, wind_north=wind_north)
        assert start.heading == pytest.approx(0.3, abs=1e-6)
        true_heading = plane.properties.get(catalogue_entry("attitude/psi-rad"))
        assert math.degrees(wrap_angle(true_heading - 0.3)) == pytest.approx(2.56, abs=0.02)  # the convergence
        assert plane_bearing(start.latitude, start.longitude, true_heading) == pytest.approx(0.3, abs=1e-6)
        # ground velocity = air velocity along the heading + the wind, all on the plane's axes
        v_east, v_north = 52.0 * math.sin(0.3) + wind_east, 52.0 * math.cos(0.3) + wind_north
        assert start.course == pytest.approx(math.atan2(v_east, v_north), abs=1e-3)
        states = [start] + fly(plane, 6.0, 0.0, 1500.0, 52.0)
    for before, after in zip(states, states[1:]):
        track = math.atan2(after.east - before.east, after.north - before.north)
        assert wrap_angle(track - (before.course + after.course) / 2) == pytest.approx(0.0, abs=1e-4)


# --- the standard atmosphere and the stall check of a start ---------------------------------------

@pytest.mark.parametrize("model, altitude, airspeed", [
    ("c172x", 4000.0, 30.0), ("c172x", 100.0, 50.0), ("OV10", 7000.0, 60.0),
    ("787-8", 9000.0, 200.0), ("787-8", 13000.0, 230.0),  # Mach 0.78 in the stratosphere
])
def test_calibrated_airspeed_is_jsbsims(tmp_path, model, altitude, airspeed) -> None:
    fdm = new_executive(model, tmp_path, 1.0 / 120.0)
    fdm["ic/terrain-elevation-ft"] = 0.0
    fdm["ic/h-sl-ft"] = altitude / 0.3048
    fdm["ic/vt-fps"] = airspeed / 0.3048
    fdm.run_ic()
    assert calibrated_airspeed(airspeed, altitude) == pytest.approx(fdm["velocities/vc-fps"] * 0.3048, rel=1e-5)
    temperature, pressure = isa(altitude)
    assert temperature == pytest.approx(fdm["atmosphere/T-R"] / 1.8, rel=1e-7)
    assert pressure == pytest.approx(fdm["atmosphere/P-psf"] * 47.880258980, rel=1e-5)
    assert calibrated_airspeed(airspeed, 0.0) == pytest.approx(airspeed, rel=1e-12, abs=0.0)  # one at sea level


def test_a_start_slower_than_the_stall_speed_calibrated_is_refused(tmp_path) -> None:
    """The c172x at 4000 m and 30 m/s true trims, but at 24.5 m/s calibrated it is stalled at t = 0."""
    stall = SUPPORTED_MODELS["c172x"].stall_speed  # 49 kt = 25.2 m/s calibrated
    (problem,) = envelope_problems("c172x", altitude=4000.0, airspeed=30.0, max_bank=0.5, wind_speed=0.0)
    assert problem.quantity == "airspeed"
    assert "24.5 m/s calibrated" in problem.message and f"stall speed {stall:.1f} m/s" in problem.message
    assert envelope_problems("c172x", altitude=1000.0, airspeed=30.0, max_bank=0.5, wind_speed=0.0) == []
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        with pytest.raises(ValueError, match="below the c172x stall speed"):
            plane.initialise(0.0, 0.0, 4000.0, 30.0, 0.0)
        state = plane.initialise(0.0, 0.0, 4000.0, 31.0, 0.0)  # accepted: 25.4 m/s calibrated
        assert state.failed is None and state.calibrated_airspeed >= stall
        assert state.calibrated_airspeed == pytest.approx(calibrated_airspeed(31.0, 4000.0), rel=1e-4)


def test_checking_a_start_does_not_load_jsbsim(tmp_path) -> None:
    code = ("import sys\n"
            "from rosefly.aircraft import SUPPORTED_MODELS, envelope_problems, setup_problems, turn_limits\n"
            "envelope_problems('c172x', altitude=4000.0, airspeed=30.0, max_bank=0.5, wind_speed=0.0)\n"
            "setup_problems('c172x', 0.01, 40.0)\n"
            "print('jsbsim' in sys.modules)\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"
    assert aircraft_package.Aircraft is Aircraft and "Aircraft" in dir(aircraft_package)
    with pytest.raises(AttributeError, match="no attribute 'Plane'"):
        aircraft_package.Plane  # noqa: B018 - the attribute access is the test


# --- loading and the property catalogue ----------------------------------------------------------

def test_load_is_silent_and_writes_only_into_output_dir(tmp_path, monkeypatch, capfd) -> None:
    cwd = tmp_path / "cwd"
    out = tmp_path / "out"
    cwd.mkdir()
    out.mkdir()
    monkeypatch.chdir(cwd)
    capfd.readouterr()
    with Aircraft("c172x", *ORIGIN, out) as plane:
        plane.initialise(0.0, 0.0, 1000.0, 50.0, 0.0)
        plane.step(0.0, 1000.0, 50.0, 240)
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""
    assert list(cwd.iterdir()) == []


def test_unknown_model_lists_available(tmp_path) -> None:
    with pytest.raises(UnknownAircraftError) as info:
        Aircraft("c17x", *ORIGIN, tmp_path)
    assert isinstance(info.value, ValueError)
    message = str(info.value)
    assert "'c17x'" in message
    assert all(name in message for name in ("c172x", "OV10", "J3Cub", "787-8", "f16"))
    assert "c172x" in available_models() and "f16" in available_models()
    with pytest.raises(UnknownAircraftError, match="no tuned inner loops.*c172x.*OV10"):
        Aircraft("f16", *ORIGIN, tmp_path)


def test_missing_output_dir_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        Aircraft("c172x", *ORIGIN, tmp_path / "nope")


def test_catalogue_rejects_misspelt_and_misdeclared_properties(tmp_path) -> None:
    fdm = new_executive("c172x", tmp_path, 1.0 / 120.0)
    manager = fdm.get_property_manager()
    typo = Property("fcs/aileron-cmd-nrom", "norm", "misspelt aileron", writable=True)
    with pytest.raises(UnknownPropertyError, match="fcs/aileron-cmd-nrom"):
        BoundProperties(fdm, 1, [typo])
    assert not manager.hasNode("fcs/aileron-cmd-nrom")  # nothing was created
    read_only = Property("attitude/phi-rad", "rad", "bank", writable=True)
    with pytest.raises(UnknownPropertyError, match="read-only"):
        BoundProperties(fdm, 1, [read_only])
    with pytest.raises(UnknownPropertyError, match="not in the rosefly catalogue"):
        catalogue_entry("fcs/aileron-cmd-nrom")
    bound = BoundProperties(fdm, 1)  # the whole catalogue exists in c172x
    with pytest.raises(PermissionError):
        bound.set(catalogue_entry("attitude/phi-rad"), 0.1)
    assert len({p.name for p in CATALOGUE}) == len(CATALOGUE)


def test_every_catalogue_entry_is_read_or_written() -> None:
    """A property declared but never used is a reading nobody makes (the sideslip was one)."""
    folder = Path(catalogue_module.__file__).parent
    users = "\n".join(path.read_text() for path in folder.glob("*.py") if path.name != "properties.py")
    declared = [name for name, value in vars(catalogue_module).items() if isinstance(value, Property)]
    # the holds' gains are one entry per LoopGains field, written by holds.py through HOLD_GAINS
    assert len(declared) + len(catalogue_module.HOLD_GAINS) == len(CATALOGUE)
    assert [name for name in declared if not re.search(rf"\b{name}\b", users)] == []


def test_catalogue_converts_to_si(tmp_path) -> None:
    fdm = new_executive("c172x", tmp_path, 1.0 / 120.0)
    bound = BoundProperties(fdm, 1)
    bound.set(catalogue_entry("ic/h-sl-ft"), 1000.0)
    assert fdm["ic/h-sl-ft"] == pytest.approx(1000.0 / 0.3048)
    assert bound.get(catalogue_entry("ic/h-sl-ft")) == pytest.approx(1000.0)
    bound.set(catalogue_entry("ic/lat-geod-deg"), math.pi / 4)
    assert fdm["ic/lat-geod-deg"] == pytest.approx(45.0)


# --- initialisation and trim ---------------------------------------------------------------------

def test_trim_at_start_state(tmp_path) -> None:
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        state = plane.initialise(east=1234.0, north=-5678.0, altitude=1500.0, airspeed=52.0, heading=-2.0)
        assert math.hypot(state.east - 1234.0, state.north + 5678.0) < 1.0
        assert state.altitude == pytest.approx(1500.0, abs=1.0)
        # up is the geodetic height, not the height above the origin's tangent plane (d**2/(2R)
        # = 2.6 m lower 5.8 km away)
        assert state.up == pytest.approx(1500.0, abs=0.01)
        assert state.heading == pytest.approx(-2.0, abs=1e-3)
        assert state.course == pytest.approx(-2.0, abs=1e-2)
        assert state.airspeed == pytest.approx(52.0, abs=0.05)
        assert state.ground_speed == pytest.approx(52.0, abs=0.1)
        assert abs(state.vertical_speed) < 0.05 and abs(state.bank) < math.radians(1.0)
        assert state.time == 0.0 and state.failed is None
        # the start is placed in the azimuthal equidistant projection about the origin (PROJ's own)
        aeqd = pyproj.Transformer.from_crs(f"+proj=aeqd +lat_0={ORIGIN[0]} +lon_0={ORIGIN[1]} +ellps=WGS84",
                                           "EPSG:4326", always_xy=True)
        lon, lat = aeqd.transform(1234.0, -5678.0)
        assert (state.latitude, state.longitude) == pytest.approx((lat, lon), abs=1e-7)
        # A straight, level minute hands-on: position advances along the heading at the airspeed.
        states = fly(plane, 20.0, 0.0, 1500.0, 52.0)
        d_east, d_north = states[-1].east - state.east, states[-1].north - state.north
        assert math.atan2(d_east, d_north) == pytest.approx(-2.0, abs=math.radians(1.0))
        assert math.hypot(d_east, d_north) == pytest.approx(52.0 * states[-1].time, rel=0.01, abs=0.0)


def test_trim_failure_names_model_altitude_and_speed(tmp_path) -> None:
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        with pytest.raises(TrimError, match=r"c172x.*1500\.0 m.*75\.00 m/s") as info:
            plane.initialise(0.0, 0.0, 1500.0, 75.0, 0.0)  # beyond the c172x's top speed
        assert (info.value.model, info.value.altitude, info.value.airspeed) == ("c172x", 1500.0, 75.0)
        with pytest.raises(RuntimeError, match="not initialised"):
            plane.step(0.0, 1500.0, 75.0)
        plane.initialise(0.0, 0.0, 1500.0, 52.0, 0.0)  # the same aircraft recovers
        fly(plane, 2.0, 0.0, 1500.0, 52.0)


@pytest.mark.parametrize("field, value, message", [
    ("altitude", math.nan, "altitude must be a finite"),
    ("airspeed", math.inf, "airspeed must be a finite"),
    ("east", math.nan, "east must be a finite"),
    ("altitude", 9000.0, r"altitude must be within \(0, 4000\]"),
    ("airspeed", 10.0, r"airspeed must be within \[30, 80\]"),
    ("max_bank", math.radians(75.0), "max_bank"),
    ("wind_east", 45.0, "wind speed"),
])
def test_bad_start_rejected_before_jsbsim(tmp_path, field, value, message) -> None:
    start = dict(east=0.0, north=0.0, altitude=1500.0, airspeed=52.0, heading=0.0)
    start[field] = value
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        before = plane._executive()["ic/h-sl-ft"]
        with pytest.raises(ValueError, match=message):
            plane.initialise(**start)
        assert plane._executive()["ic/h-sl-ft"] == before  # JSBSim untouched


def test_close_is_idempotent(tmp_path) -> None:
    plane = Aircraft("c172x", *ORIGIN, tmp_path)
    plane.initialise(0.0, 0.0, 1500.0, 52.0, 0.0)
    plane.close()
    plane.close()
    with pytest.raises(RuntimeError):
        plane.step(0.0, 1500.0, 52.0)


# --- limits and flights --------------------------------------------------------------------------

def test_turn_limits() -> None:
    limits = turn_limits(52.0, math.radians(30.0))
    # Level turn at the bank limit: lateral acceleration g tan(bank) = V omega = V**2 / R.
    assert 52.0 * limits.max_turn_rate == pytest.approx(G * math.tan(math.radians(30.0)))
    assert 52.0**2 / limits.min_turn_radius == pytest.approx(G * math.tan(math.radians(30.0)))
    assert limits.min_turn_radius == pytest.approx(477.6, abs=0.1)  # 52**2 / (9.80665 * 0.57735)
    with pytest.raises(ValueError):
        turn_limits(0.0, 0.5)


def _circle_radius(east: np.ndarray, north: np.ndarray) -> float:
    """Least-squares circle through points (Kasa fit), m."""
    a = np.column_stack([2 * east, 2 * north, np.ones_like(east)])
    (ce, cn, c), *_ = np.linalg.lstsq(a, east**2 + north**2, rcond=None)
    return math.sqrt(c + ce**2 + cn**2)


def test_c172x_turn_then_straight(tmp_path) -> None:
    rate, altitude, airspeed, max_bank = math.radians(3.0), 1500.0, 52.0, math.radians(30.0)
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, altitude, airspeed, 0.5, max_bank=max_bank)
        assert plane.limits.max_turn_rate == pytest.approx(G * math.tan(max_bank) / airspeed)
        turn = fly(plane, 60.0, rate, altitude, airspeed)
        straight = fly(plane, 30.0, 0.0, altitude, airspeed)
    states = turn + straight
    assert np.max(np.abs(column(states, "altitude") - altitude)) < 15.0
    assert np.max(np.abs(column(states, "airspeed") - airspeed)) < 1.0
    assert np.max(np.abs(column(states, "bank"))) <= max_bank
    steady = [s for s in turn if s.time > 10.0]
    assert np.mean(column(steady, "turn_rate")) == pytest.approx(rate, abs=math.radians(0.1))
    # Heading change from the state's heading, independent of the reported turn rate.
    heading_change = np.unwrap(column(steady, "heading"))
    assert heading_change[-1] - heading_change[0] == pytest.approx(rate * (steady[-1].time - steady[0].time),
                                                                   abs=math.radians(3.0))
    # Coordinated level turn: bank atan(V omega / g), track radius V / omega.
    assert np.mean(column(steady, "bank")) == pytest.approx(math.atan(airspeed * rate / G), abs=math.radians(1.0))
    radius = _circle_radius(column(steady, "east"), column(steady, "north"))
    assert radius == pytest.approx(airspeed / rate, rel=0.03, abs=0.0)
    level = [s for s in straight if s.time > 75.0]
    assert np.max(np.abs(column(level, "turn_rate"))) < math.radians(0.3)
    assert np.max(np.abs(column(level, "bank"))) < math.radians(2.0)


def test_c172x_turn_rate_beyond_limit_holds_bank_limit(tmp_path) -> None:
    max_bank = math.radians(25.0)
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, 2000.0, 50.0, 0.0, max_bank=max_bank)
        states = fly(plane, 25.0, -math.radians(12.0), 2000.0, 50.0)
        limit = plane.limits.max_turn_rate
    assert np.max(np.abs(column(states, "bank"))) <= max_bank
    steady = [s for s in states if s.time > 10.0]
    assert np.mean(column(steady, "turn_rate")) == pytest.approx(-limit, rel=0.08, abs=0.0)
    assert np.max(np.abs(column(states, "altitude") - 2000.0)) < 15.0


def test_wind_changes_ground_speed_and_course(tmp_path) -> None:
    airspeed, wind_east, wind_north = 52.0, 10.0, -4.0
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        start = plane.initialise(0.0, 0.0, 1500.0, airspeed, 0.0, wind_east=wind_east, wind_north=wind_north)
        states = fly(plane, 20.0, 0.0, 1500.0, airspeed)
    end = states[-1]
    # Ground velocity = air velocity along the heading + wind.
    for s in (start, end):
        v_east = airspeed * math.sin(s.heading) + wind_east
        v_north = airspeed * math.cos(s.heading) + wind_north
        assert s.airspeed == pytest.approx(airspeed, abs=0.5)
        assert s.ground_speed == pytest.approx(math.hypot(v_east, v_north), abs=0.5)
        assert s.course == pytest.approx(math.atan2(v_east, v_north), abs=math.radians(1.0))
    assert start.ground_speed == pytest.approx(math.hypot(wind_east, airspeed + wind_north), abs=0.2)
    # The wind carries the aircraft sideways: drift of wind_east * t with the nose still north.
    assert abs(end.heading) < math.radians(2.0)
    assert end.east - start.east == pytest.approx(wind_east * end.time, rel=0.15, abs=0.0)


def test_ov10_holds_a_turn(tmp_path) -> None:
    rate, altitude, airspeed = math.radians(3.0), 2000.0, 90.0
    with Aircraft("OV10", *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, altitude, airspeed, 0.0)
        states = fly(plane, 45.0, rate, altitude, airspeed) + fly(plane, 20.0, 0.0, altitude, airspeed)
    assert np.max(np.abs(column(states, "altitude") - altitude)) < 15.0
    assert np.max(np.abs(column(states, "airspeed") - airspeed)) < 1.0
    assert np.max(np.abs(column(states, "bank"))) <= math.radians(30.0)
    steady = [s for s in states if 10.0 < s.time < 45.0]
    assert np.mean(column(steady, "turn_rate")) == pytest.approx(rate, abs=math.radians(0.1))
    assert _circle_radius(column(steady, "east"), column(steady, "north")) == pytest.approx(airspeed / rate, rel=0.03, abs=0.0)
    assert abs(states[-1].turn_rate) < math.radians(0.3)


@pytest.mark.parametrize("model, altitude, airspeed, rate", [
    ("J3Cub", 1000.0, 33.0, math.radians(3.0)),
    ("787-8", 5000.0, 150.0, math.radians(1.5)),
])
def test_other_models_trim_and_turn(tmp_path, model, altitude, airspeed, rate) -> None:
    with Aircraft(model, *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, altitude, airspeed, 1.0)
        states = fly(plane, 40.0, rate, altitude, airspeed) + fly(plane, 20.0, 0.0, altitude, airspeed)
    assert np.max(np.abs(column(states, "altitude") - altitude)) < 15.0
    assert np.max(np.abs(column(states, "airspeed") - airspeed)) < 1.5
    steady = [s for s in states if 15.0 < s.time < 40.0]
    assert np.mean(column(steady, "turn_rate")) == pytest.approx(rate, abs=math.radians(0.15))
    assert abs(states[-1].turn_rate) < math.radians(0.3)


def test_crash_is_reported_as_failure(tmp_path) -> None:
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, 20.0, 50.0, 0.0)
        for _ in range(400):
            plane.step(0.0, -100.0, 50.0, 12)
            if plane.state.failed:
                break
        assert plane.state.failed is not None and plane.state.failed.startswith("crashed")
        with pytest.raises(ValueError, match="finite"):
            plane.step(math.nan, 0.0, 50.0)
        with pytest.raises(ValueError, match="steps"):
            plane.step(0.0, 0.0, 50.0, steps=0)


def test_stall_is_reported_as_failure(tmp_path) -> None:
    with Aircraft("c172x", *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, 1500.0, 40.0, 0.0)
        for _ in range(400):  # at most 40 s
            plane.step(0.0, 1600.0, 10.0, 12)  # climb while slowing down: the speed decays
            if plane.state.failed:
                break
        state = plane.state
        assert state.failed is not None and state.failed.startswith("stalled")
        assert state.calibrated_airspeed < SUPPORTED_MODELS["c172x"].stall_speed


def test_supported_models_are_bundled() -> None:
    assert set(SUPPORTED_MODELS) <= set(available_models())
    assert jsbsim.__version__ >= "1.3.3"


def test_a_restart_in_wind_is_the_start_of_a_fresh_aircraft(tmp_path) -> None:
    """initialise() may be called again: after a flight on another heading in another wind, the
    restart trims level and flies as a fresh executive started there (JSBSim keeps the direction of
    its initial velocity when given an airspeed: restarts used to trim with a climb rate that grew
    at each one, -0.02, -0.08, ... m/s in a 2.2 m/s wind, then failed)."""
    start = dict(east=3000.0, north=0.0, altitude=1500.0, airspeed=52.0, heading=0.3, wind_east=2.0, wind_north=1.0)
    with Aircraft("c172x", *ORIGIN, tmp_path) as fresh, Aircraft("c172x", *ORIGIN, tmp_path) as again:
        first = fresh.initialise(**start)
        again.initialise(-2000.0, 500.0, 1200.0, 48.0, -1.0, wind_east=-4.0, wind_north=3.0)
        fly(again, 10.0, math.radians(3.0), 1200.0, 48.0)
        for _ in range(6):  # each restart as level as the first
            restarted = again.initialise(**start)
            # JSBSim's trim tolerance: observed 5.3e-6 m/s, as a fresh start's (the bug: 0.02 and growing)
            assert abs(restarted.vertical_speed) < 1e-4 and abs(first.vertical_speed) < 1e-4
        # observed: heading to 7e-16 rad, course to 5e-9 rad, ground speed to 8e-9 m/s, pitch to 2e-6
        # rad (the engine's and the controls' own states are not reset by JSBSim)
        assert restarted.heading == pytest.approx(first.heading, abs=1e-12)
        assert restarted.course == pytest.approx(first.course, abs=1e-7)
        assert restarted.ground_speed == pytest.approx(first.ground_speed, abs=1e-6)
        assert restarted.pitch == pytest.approx(first.pitch, abs=1e-4)
        a, b = fly(fresh, 20.0, 0.03, 1500.0, 52.0)[-1], fly(again, 20.0, 0.03, 1500.0, 52.0)[-1]
        assert math.dist((a.east, a.north, a.up), (b.east, b.north, b.up)) < 0.01  # observed 2e-4 m after 20 s
