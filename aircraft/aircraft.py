"""An aircraft: one JSBSim model, initialised, trimmed and flown by turn-rate, altitude and speed.

This is the only place that drives an ``FGFDMExec``. Its inputs and outputs are SI, with
horizontal positions in the planning plane, the azimuthal equidistant projection about the world
origin (:class:`rosefly.aircraft.geodesy.MapProjection`), and heights geodetic (above the WGS84 ellipsoid,
JSBSim's sea level). Directions in and out (heading, course, wind) are bearings in that plane,
clockwise from its north axis, wrapped to (-pi, pi]; JSBSim's true directions, clockwise from true
north where the aircraft is, stay behind this class with feet, knots and degrees.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from types import TracebackType

import jsbsim

from .envelope import envelope_problems, setup_problems
from .errors import TrimError, UnknownAircraftError
from .geodesy import MapProjection, wrap_angle
from .holds import Holds, TrimmedControls
from .limits import TurnLimits, turn_limits
from .loading import available_models, new_executive
from .models import SUPPORTED_MODELS, ModelSpec
from .properties import (GEODETIC_HEIGHT, LATITUDE, LONGITUDE, AILERON_CMD, ALTITUDE_AGL, ALTITUDE_SL, CALIBRATED_AIRSPEED, ECEF_X, ECEF_Y, ECEF_Z,
                         ELEVATOR_CMD, ENGINE_SET_RUNNING, GEAR_CMD, GEAR_POSITION, HEADING, HEADING_RATE,
                         IC_ALTITUDE, IC_ANGLE_OF_ATTACK, IC_BANK, IC_FLIGHT_PATH_ANGLE, IC_HEADING, IC_LATITUDE,
                         IC_LONGITUDE, IC_PITCH, IC_PITCH_RATE, IC_ROLL_RATE, IC_SIDESLIP, IC_TERRAIN_ELEVATION,
                         IC_TRUE_AIRSPEED, IC_VELOCITY_DOWN, IC_VELOCITY_EAST, IC_VELOCITY_NORTH, IC_WIND_SPEED,
                         IC_YAW_RATE, ROLL_RATE, PITCH_RATE, YAW_RATE, WEIGHT_ON_WHEELS, MIXTURE_CMD, PITCH, ROLL, RUDDER_CMD, SIM_TIME,
                         THROTTLE_CMD, TRUE_AIRSPEED, VELOCITY_DOWN, VELOCITY_EAST, VELOCITY_NORTH, WIND_DOWN,
                         WIND_EAST, WIND_NORTH, BoundProperties)
from .state import RAW_FIELDS, AircraftState

__all__ = ["Aircraft", "DEFAULT_MAX_BANK", "DEFAULT_INNER_LOOP_RATE"]

DEFAULT_MAX_BANK = math.radians(30.0)
"""Default bank limit, rad."""
DEFAULT_INNER_LOOP_RATE = 10.0
"""Default rate of the inner loops, Hz (every 12th FDM step at dt = 1/120 s): the holds inside JSBSim hold
the shipped scenarios as closely at 10 Hz as at 20 Hz (realised/planned within 0.0007, the same altitude
and airspeed errors) at half the cost."""

# What one state read takes from JSBSim, in the order Aircraft.state unpacks it.
_STATE_ENTRIES = (ECEF_X, ECEF_Y, ECEF_Z, VELOCITY_NORTH, VELOCITY_EAST, VELOCITY_DOWN, SIM_TIME, ALTITUDE_SL,
                  ALTITUDE_AGL, HEADING, ROLL, PITCH, TRUE_AIRSPEED, CALIBRATED_AIRSPEED, HEADING_RATE,
                  WEIGHT_ON_WHEELS, LATITUDE, LONGITUDE, GEODETIC_HEIGHT)


# How a failure message names the values of a raw state read (RAW_FIELDS, in order)
_RAW_NAMES = ("ecef x", "ecef y", "ecef z", "v north", "v east", "v down", "time", "altitude", "altitude agl",
              "heading", "bank", "pitch", "airspeed", "calibrated airspeed", "heading rate", "weight on wheels",
              "latitude", "longitude", "height")
if len(_RAW_NAMES) != len(RAW_FIELDS):  # pragma: no cover - a guard against the two drifting apart
    raise ImportError(f"aircraft.aircraft names {len(_RAW_NAMES)} raw state values, RAW_FIELDS has {len(RAW_FIELDS)}")


def _require_finite(**values: float) -> None:
    for name, value in values.items():
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{name} must be a finite number, got {value!r}")


class Aircraft:
    """One JSBSim aircraft flying in a local frame.

    Parameters
    ----------
    model : str
        A supported JSBSim model name (``SUPPORTED_MODELS``).
    origin_lat_deg, origin_lon_deg : float
        Geodetic latitude and longitude of the world origin (at sea level), degrees.
    output_dir : path-like
        Existing folder of the run; JSBSim writes nothing anywhere else.
    dt : float
        FDM time step, s (default 1/120).
    inner_loop_rate : float
        Rate of the inner loops (rosefly's holds inside JSBSim, :mod:`rosefly.aircraft.holds`), Hz;
        they run every ``round(1 / (dt * inner_loop_rate))`` FDM steps.

    Raises
    ------
    UnknownAircraftError
        If ``model`` is not bundled with JSBSim (lists the bundled ones) or not supported (lists
        the supported ones).
    ValueError
        For a non-finite or out-of-range origin, ``dt`` or ``inner_loop_rate``.
    """

    def __init__(self, model: str, origin_lat_deg: float, origin_lon_deg: float,
                 output_dir: os.PathLike[str] | str, dt: float = 1.0 / 120.0,
                 inner_loop_rate: float = DEFAULT_INNER_LOOP_RATE) -> None:
        _require_finite(origin_lat_deg=origin_lat_deg, origin_lon_deg=origin_lon_deg, dt=dt,
                        inner_loop_rate=inner_loop_rate)
        for problem in setup_problems(model, dt, origin_lat_deg):
            if problem.quantity == "model" and model in available_models():
                raise UnknownAircraftError(model, tuple(SUPPORTED_MODELS),
                                           "bundled with JSBSim but rosefly has no tuned inner loops for it")
            if problem.quantity == "model":
                raise UnknownAircraftError(model, tuple(available_models()),
                                           f"not an aircraft bundled with JSBSim {jsbsim.__version__}")
            raise ValueError(problem.message)
        if not 0.0 < inner_loop_rate <= 1.0 / dt:
            raise ValueError(f"inner_loop_rate must be within (0, 1/dt = {1.0 / dt:g}] Hz, got {inner_loop_rate!r}")
        self.spec: ModelSpec = SUPPORTED_MODELS[model]
        self.frame = MapProjection(origin_lat_deg, origin_lon_deg)
        self.dt = float(dt)
        self.decimation = max(1, round(1.0 / (dt * inner_loop_rate)))
        """FDM steps per inner-loop update."""
        self._fdm: jsbsim.FGFDMExec | None = new_executive(model, output_dir, dt, self.decimation)
        self._engines = self._fdm.get_propulsion().get_num_engines()
        self.properties = BoundProperties(self._fdm, self._engines)
        self._holds = Holds(self.properties, self.inner_loop_period)
        self._initialised = False
        self._run = self._fdm.run
        self._max_bank = DEFAULT_MAX_BANK
        self._airspeed = 0.0
        self._start_time = 0.0
        self._read_state: Callable[[], list[float]] | None = None

    @property
    def model(self) -> str:
        """JSBSim model name."""
        return self.spec.name

    @property
    def inner_loop_period(self) -> float:
        """Time between inner-loop updates, s."""
        return self.decimation * self.dt

    def _executive(self) -> jsbsim.FGFDMExec:
        if self._fdm is None:
            raise RuntimeError(f"Aircraft {self.model} is closed")
        return self._fdm

    def _check_start(self, altitude: float, airspeed: float, wind_east: float, wind_north: float,
                     max_bank: float) -> None:
        problems = envelope_problems(self.model, altitude=altitude, airspeed=airspeed, max_bank=max_bank,
                                     wind_speed=math.hypot(wind_east, wind_north))
        if problems:
            raise ValueError("; ".join(p.message for p in problems))

    def initialise(self, east: float, north: float, altitude: float, airspeed: float, heading: float,
                   wind_east: float = 0.0, wind_north: float = 0.0,
                   max_bank: float = DEFAULT_MAX_BANK) -> AircraftState:
        """Place the aircraft, start its engines and trim it in straight and level flight.

        May be called again to restart the flight (the model stays loaded). A restart trims as a
        fresh aircraft does, but JSBSim keeps the fuel burned and the engine's own state: after a
        short flight it flies within 1e-3 m of a fresh start over 20 s, after two minutes of turns
        within about 0.6 m, its pitch within 3e-4 rad.

        Parameters
        ----------
        east, north : float
            Start position in the planning plane, m.
        altitude : float
            Altitude above sea level (geodetic height), m.
        airspeed : float
            True airspeed, m/s.
        heading : float
            Heading, rad clockwise from the plane's north axis.
        wind_east, wind_north : float
            Constant wind, the velocity of the air mass (the direction it blows towards), m/s, on
            the plane's axes at the start. JSBSim holds it constant on true north and east
            wherever the aircraft is, so seen in the plane it turns with the grid convergence
            away from the start (0.08 deg per 10 km east or west at 40 deg latitude).
        max_bank : float
            Bank limit of the inner loops, rad.

        Returns
        -------
        AircraftState
            The trimmed state.

        Raises
        ------
        ValueError
            For non-finite or out-of-envelope inputs (checked before JSBSim sees them).
        TrimError
            If JSBSim cannot trim the aircraft there.
        """
        _require_finite(east=east, north=north, altitude=altitude, airspeed=airspeed, heading=heading,
                        wind_east=wind_east, wind_north=wind_north, max_bank=max_bank)
        self._check_start(altitude, airspeed, wind_east, wind_north, max_bank)
        fdm = self._executive()
        props = self.properties
        self._initialised = False
        self._holds.stop()  # JSBSim runs every channel on every trim frame: the holds would fight the trim
        lat_deg, lon_deg, azimuth_out, azimuth_here = self.frame.inverse(east, north)
        latitude, longitude = math.radians(lat_deg), math.radians(lon_deg)
        scale = self.frame.transverse_scale(east, north)
        # JSBSim wants directions from true north at the start: the plane's, turned back
        true_heading = math.atan2(*self.frame.from_grid(math.sin(heading), math.cos(heading), azimuth_out,
                                                        azimuth_here, scale))
        wind_east, wind_north = self.frame.from_grid(wind_east, wind_north, azimuth_out, azimuth_here, scale)

        # Trim in still air; a constant wind only moves the frame, so it is added afterwards
        # (JSBSim's run_ic and trim both reset the atmosphere's wind).
        props.set(IC_WIND_SPEED, 0.0)
        props.set(IC_TERRAIN_ELEVATION, 0.0)
        props.set(IC_LATITUDE, latitude)
        props.set(IC_LONGITUDE, longitude)
        props.set(IC_ALTITUDE, altitude)
        for angle_or_rate in (IC_ANGLE_OF_ATTACK, IC_SIDESLIP, IC_BANK, IC_ROLL_RATE, IC_PITCH_RATE, IC_YAW_RATE):
            props.set(angle_or_rate, 0.0)  # nothing left over from an earlier start
        props.set(IC_HEADING, true_heading % (2.0 * math.pi))
        # JSBSim sets the airspeed along the direction of the initial velocity it has: after an
        # earlier start (its wind, its track) that was a sideslip or another heading, so restarts
        # trimmed with a climb rate growing at each one, or failed. The velocity is first laid
        # along the nose, level (as a fresh executive's is), then given its airspeed.
        props.set(IC_VELOCITY_NORTH, airspeed * math.cos(true_heading))
        props.set(IC_VELOCITY_EAST, airspeed * math.sin(true_heading))
        props.set(IC_VELOCITY_DOWN, 0.0)
        props.set(IC_TRUE_AIRSPEED, airspeed)
        props.set(IC_FLIGHT_PATH_ANGLE, 0.0)
        if self.spec.retract_gear:
            props.set(GEAR_CMD, 0.0)
        for surface in (AILERON_CMD, ELEVATOR_CMD, RUDDER_CMD):
            props.set(surface, 0.0)
        fdm.run_ic()
        if self.spec.retract_gear:
            props.set(GEAR_POSITION, 0.0)
        props.set(ENGINE_SET_RUNNING, -1.0)
        props.set(MIXTURE_CMD, 1.0)
        props.set(THROTTLE_CMD, self.spec.throttle_guess)
        try:
            fdm.do_trim(1)  # full trim: straight and level
        except jsbsim.TrimFailureError as error:
            raise TrimError(self.model, altitude, airspeed, f"JSBSim's trim failed ({error})") from None
        self._add_wind(wind_east, wind_north)
        self._check_trim(altitude, airspeed)

        trim = TrimmedControls(aileron=props.get(AILERON_CMD), elevator=props.get(ELEVATOR_CMD),
                               rudder=props.get(RUDDER_CMD), throttle=props.get(THROTTLE_CMD),
                               pitch=props.get(PITCH))
        self._max_bank = max_bank
        self._airspeed = airspeed
        self._holds.start(self.spec.gains, trim, max_bank, altitude, airspeed)
        self._initialised = True
        self._start_time = props.get(SIM_TIME)
        return self.state

    def _add_wind(self, wind_east: float, wind_north: float) -> None:
        """Restart from the trimmed state with the ground velocity shifted by the wind, and set the wind.

        The air-relative state, hence the trim, is unchanged: a constant wind is a moving frame.
        """
        props = self.properties
        props.set(IC_WIND_SPEED, 0.0)
        props.set(IC_PITCH, props.get(PITCH))
        props.set(IC_BANK, props.get(ROLL))
        props.set(IC_HEADING, props.get(HEADING))
        props.set(IC_ROLL_RATE, props.get(ROLL_RATE))
        props.set(IC_PITCH_RATE, props.get(PITCH_RATE))
        props.set(IC_YAW_RATE, props.get(YAW_RATE))
        props.set(IC_VELOCITY_NORTH, props.get(VELOCITY_NORTH) + wind_north)
        props.set(IC_VELOCITY_EAST, props.get(VELOCITY_EAST) + wind_east)
        props.set(IC_VELOCITY_DOWN, props.get(VELOCITY_DOWN))
        self._executive().run_ic()
        props.set(WIND_NORTH, wind_north)
        props.set(WIND_EAST, wind_east)
        props.set(WIND_DOWN, 0.0)
        if self.spec.retract_gear:
            props.set(GEAR_POSITION, 0.0)
        # One step with integration suspended (dt = 0) recomputes the air data with the wind
        # without moving the aircraft.
        fdm = self._executive()
        fdm.suspend_integration()
        fdm.run()
        fdm.resume_integration()

    def _check_trim(self, altitude: float, airspeed: float) -> None:
        """JSBSim's trim can report success on a state that is not the one asked for."""
        props = self.properties
        got_airspeed = props.get(TRUE_AIRSPEED)
        got_altitude = props.get(ALTITUDE_SL)
        climb = -props.get(VELOCITY_DOWN)
        throttles = [node.get_double_value() for node in props.nodes(THROTTLE_CMD)]
        problems = []
        if not all(math.isfinite(v) for v in (got_airspeed, got_altitude, climb, *throttles)):
            problems.append("the trimmed state is not finite")
        else:
            if abs(got_airspeed - airspeed) > 0.01 * airspeed:
                problems.append(f"trimmed airspeed {got_airspeed:.2f} m/s")
            if abs(got_altitude - altitude) > 1.0:
                problems.append(f"trimmed altitude {got_altitude:.1f} m")
            if abs(climb) > 0.5:
                problems.append(f"trimmed climb rate {climb:.2f} m/s")
            if any(not 0.0 <= t <= 1.0 for t in throttles):
                problems.append(f"trimmed throttle {throttles} outside 0..1")
        if problems:
            raise TrimError(self.model, altitude, airspeed, "; ".join(problems))

    @property
    def limits(self) -> TurnLimits:
        """Turn limits at the commanded (or initial) true airspeed and the bank limit."""
        if not self._initialised:
            raise RuntimeError(f"Aircraft {self.model} is not initialised: call initialise() first")
        return turn_limits(self._airspeed, self._max_bank)

    def step(self, turn_rate: float, altitude: float, airspeed: float, steps: int = 1) -> None:
        """Run ``steps`` FDM steps with the inner loops (inside JSBSim) holding the commands.

        Parameters
        ----------
        turn_rate : float
            Commanded heading rate, rad/s, + right; beyond ``limits.max_turn_rate`` the bank is
            held just inside the bank limit (the turn rate reached is then about 0.96 of it).
        altitude : float
            Commanded altitude above sea level, m.
        airspeed : float
            Commanded true airspeed, m/s.
        steps : int
            Number of FDM steps of ``dt`` to run (>= 1).
        """
        if not self._initialised:
            self._executive()  # a closed aircraft says so
            raise RuntimeError(f"Aircraft {self.model} is not initialised: call initialise() first")
        # one check for the three (a NaN or infinity makes the sum so; commands are far from overflow)
        if not math.isfinite(turn_rate + altitude + airspeed):
            raise ValueError(f"commands must be finite, got turn_rate={turn_rate!r}, altitude={altitude!r}, "
                             f"airspeed={airspeed!r}")
        if not isinstance(steps, int) or steps < 1:
            raise ValueError(f"steps must be an int >= 1, got {steps!r}")
        self._airspeed = airspeed
        self._holds.command(turn_rate, altitude, airspeed)
        run = self._run
        for _ in range(steps):
            run()

    def follow_terrain(self, reference: float) -> None:
        """Terrain following: from now on the altitude command of :meth:`step` is a height above
        ``reference`` (m above sea level: the terrain ahead, written at each guidance tick), held by
        the altitude hold inside JSBSim. Without this call the command is above sea level."""
        if not math.isfinite(reference):
            raise ValueError(f"the terrain reference is a finite height above sea level in m, got {reference!r}")
        self._holds.follow(reference)

    @property
    def max_climb_rate(self) -> float:
        """The altitude hold's climb-rate limit, m/s (the model's gains)."""
        return self.spec.gains.max_climb_rate

    @property
    def state(self) -> AircraftState:
        """The current state, SI units, in the planning plane (``failed`` says if the flight is over).

        The position is JSBSim's geodetic one projected (:class:`rosefly.aircraft.geodesy.MapProjection`),
        ``up`` its height above the ellipsoid; JSBSim's true course and heading are carried into
        the plane by the projection's differential there, so that a course held by the guidance
        laws moves the projected position along that course.
        """
        return self.state_of(*self.fix())

    def fix(self) -> tuple[list[float], str | None]:
        """The lean state read of a guidance tick: a record, and why the flight has failed (or None).

        Returns
        -------
        record : list of float
            :data:`rosefly.aircraft.state.RECORD_FIELDS`: JSBSim's raw values in SI, then the
            projected east and north (m), course (rad, in the plane), ground speed (m/s) and the
            projection's azimuths and scale there (NaN for a non-finite state). What the guidance
            law needs is computed here; the rest of the state is made from many records at once
            by :func:`rosefly.aircraft.state.state_block` (or from one by :meth:`state_of`).
        failed : str or None
            A crash, a stall or a non-finite state.
        """
        self._executive()
        if self._read_state is None:
            self._read_state = self.properties.reader(_STATE_ENTRIES)
        raw = self._read_state()
        (_, _, _, v_north, v_east, _, _, _, altitude_agl, _, _, _, _, calibrated_airspeed, _, weight_on_wheels,
         latitude, longitude, _) = raw
        if not math.isfinite(sum(raw)):  # any NaN or infinity poisons the sum (the values are far from overflow)
            bad = [n for n, v in zip(_RAW_NAMES, raw) if not math.isfinite(v)]
            raw += (math.nan,) * 7
            return raw, f"the JSBSim state is not finite ({', '.join(bad)})"
        # JSBSim's own geodetic latitude, longitude and height of its WGS84 ECEF position (within
        # 1e-4 m of aircraft.geodesy.ecef_to_geodetic's; its altitude above sea level, which the
        # altitude hold holds, is about 1 cm above that height); reading them costs less than
        # converting again
        frame = self.frame
        east, north, azimuth_out, azimuth_here = frame.forward(math.degrees(latitude), math.degrees(longitude))
        scale = frame.transverse_scale(east, north)
        # frame.to_grid of the ground velocity (its rotations written out: this runs at every tick)
        su, cu = math.sin(azimuth_here), math.cos(azimuth_here)
        so, co = math.sin(azimuth_out), math.cos(azimuth_out)
        along, across = v_east * su + v_north * cu, (v_east * cu - v_north * su) * scale
        course = math.atan2(along * so + across * co, along * co - across * so)
        raw += (east, north, math.pi if course == -math.pi else course, math.hypot(v_east, v_north),
                azimuth_out, azimuth_here, scale)
        failed = None
        if altitude_agl <= 0.0 or weight_on_wheels > 0.0:
            failed = f"crashed: touched the ground (height above ground {altitude_agl:.1f} m)"
        elif calibrated_airspeed < self.spec.stall_speed:
            failed = (f"stalled: calibrated airspeed {calibrated_airspeed:.1f} m/s below the "
                      f"{self.model} limit {self.spec.stall_speed:.1f} m/s")
        return raw, failed

    def state_of(self, record: list[float], failed: str | None = None) -> AircraftState:
        """The :class:`AircraftState` of one record of :meth:`fix` (and its failure)."""
        (x, y, z, _, _, v_down, sim_time, altitude, altitude_agl, heading, bank, pitch, airspeed,
         calibrated_airspeed, heading_rate, _, latitude, longitude, height, east, north, course, ground_speed,
         azimuth_out, azimuth_here, scale) = record
        if math.isnan(east):
            nan = math.nan
            return AircraftState(time=sim_time - self._start_time, east=nan, north=nan, up=nan, altitude=altitude,
                                 altitude_agl=altitude_agl, latitude=nan, longitude=nan, course=nan,
                                 heading=wrap_angle(heading), bank=bank, pitch=pitch, airspeed=airspeed,
                                 calibrated_airspeed=calibrated_airspeed, ground_speed=nan,
                                 vertical_speed=-v_down, turn_rate=heading_rate, failed=failed)
        heading = math.atan2(*self.frame.to_grid(math.sin(heading), math.cos(heading), azimuth_out, azimuth_here,
                                                 scale))  # the heading's direction in the plane
        # positional, in field order (the fastest way to make the tuple)
        return AircraftState(sim_time - self._start_time, east, north, height, altitude, altitude_agl,
                             math.degrees(latitude), math.degrees(longitude), course, wrap_angle(heading), bank,
                             pitch, airspeed, calibrated_airspeed, ground_speed, -v_down, heading_rate, failed,
                             (x, y, z))

    @property
    def start_time(self) -> float:
        """JSBSim's clock at the start of the flight (after trim), s: states count time from it."""
        return self._start_time

    def close(self) -> None:
        """Release the JSBSim executive. Idempotent."""
        self._fdm = None
        self._run = None
        self._initialised = False
        self.properties = None  # type: ignore[assignment]

    def __enter__(self) -> "Aircraft":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()
