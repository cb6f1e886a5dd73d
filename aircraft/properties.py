"""The catalogue of every JSBSim property rosefly reads or writes.

JSBSim's property tree is forgiving in the wrong way: writing a misspelt name creates a new
property that nothing reads, ``get_property_value`` returns 0.0 for a name that does not exist
and writes to read-only properties are ignored. So every property is declared here once, with
its unit and whether we write it, and :class:`BoundProperties` checks each one against the
loaded model when it is bound, then reads and writes through cached property nodes (about six
times faster than ``fdm[name]``), converting to and from SI with the declared unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable, Iterable, Sequence

import jsbsim

from .errors import UnknownPropertyError
from .models import LoopGains
from .units import DEGREE, FOOT

__all__ = [
    "Property",
    "CATALOGUE",
    "catalogue_entry",
    "BoundProperties",
    # initial conditions
    "IC_LATITUDE",
    "IC_LONGITUDE",
    "IC_ALTITUDE",
    "IC_TRUE_AIRSPEED",
    "IC_HEADING",
    "IC_FLIGHT_PATH_ANGLE",
    "IC_BANK",
    "IC_PITCH",
    "IC_ANGLE_OF_ATTACK",
    "IC_SIDESLIP",
    "IC_VELOCITY_NORTH",
    "IC_VELOCITY_EAST",
    "IC_VELOCITY_DOWN",
    "IC_ROLL_RATE",
    "IC_PITCH_RATE",
    "IC_YAW_RATE",
    "IC_WIND_SPEED",
    "IC_TERRAIN_ELEVATION",
    # environment
    "WIND_NORTH",
    "WIND_EAST",
    "WIND_DOWN",
    "TURBULENCE_TYPE",
    "TURBULENCE_SEVERITY",
    "TURBULENCE_WIND_20FT",
    "ATMOSPHERE_RANDOM_SEED",
    # controls
    "AILERON_CMD",
    "ELEVATOR_CMD",
    "RUDDER_CMD",
    "THROTTLE_CMD",
    "MIXTURE_CMD",
    "ENGINE_SET_RUNNING",
    "GEAR_CMD",
    "GEAR_POSITION",
    # state
    "SIM_TIME",
    "ECEF_X",
    "ECEF_Y",
    "ECEF_Z",
    "LATITUDE",
    "LONGITUDE",
    "ALTITUDE_SL",
    "GEODETIC_HEIGHT",
    "ALTITUDE_AGL",
    "ROLL",
    "PITCH",
    "HEADING",
    "ROLL_RATE",
    "PITCH_RATE",
    "YAW_RATE",
    "HEADING_RATE",
    "TRUE_AIRSPEED",
    "CALIBRATED_AIRSPEED",
    "VELOCITY_NORTH",
    "VELOCITY_EAST",
    "VELOCITY_DOWN",
    "WEIGHT_ON_WHEELS",
    # rosefly's holds (aircraft/holds.xml, a JSBSim system)
    "HOLDS_ON",
    "HOLDS_DT",
    "TURN_RATE_COMMAND",
    "ALTITUDE_COMMAND",
    "TERRAIN_REFERENCE",
    "AIRSPEED_COMMAND",
    "TAN_MAX_BANK",
    "MAX_LATERAL_ACCELERATION",
    "PROTECTED_BANK",
    "BANK_STEP",
    "BANK_APPROACH",
    "TURN_INTEGRAL",
    "BANK_REFERENCE",
    "BANK_INTEGRAL",
    "CLIMB_INTEGRAL",
    "SPEED_INTEGRAL",
    "TRIM_AILERON",
    "TRIM_ELEVATOR",
    "TRIM_RUDDER",
    "TRIM_THROTTLE",
    "TRIM_PITCH",
    "CLIMB_INTEGRAL_LIMIT",
    "HOLD_GAINS",
]


@dataclass(frozen=True)
class Property:
    """One JSBSim property.

    Parameters
    ----------
    name : str
        JSBSim property path, e.g. ``"attitude/phi-rad"``.
    unit : str
        JSBSim's unit of the value (``"ft"``, ``"deg"``, ``"rad/s"``, ``"norm"``, ...).
    description : str
        What the value is, in words.
    writable : bool
        True if rosefly writes it; only writable entries can be set.
    to_si : float
        Factor from the JSBSim unit to SI (e.g. 0.3048 for ft); 1 for dimensionless values.
    per_engine : bool
        True for per-engine properties (``name[i]`` for each engine ``i``).
    """

    name: str
    unit: str
    description: str
    writable: bool = False
    to_si: float = 1.0
    per_engine: bool = False

    def node_names(self, engines: int) -> tuple[str, ...]:
        """The JSBSim names this entry stands for in a model with ``engines`` engines."""
        if self.per_engine:
            return tuple(f"{self.name}[{i}]" for i in range(engines))
        return (self.name,)


_FPS = FOOT  # ft/s -> m/s

IC_LATITUDE = Property("ic/lat-geod-deg", "deg", "initial geodetic latitude", True, DEGREE)
IC_LONGITUDE = Property("ic/long-gc-deg", "deg", "initial longitude", True, DEGREE)
IC_ALTITUDE = Property("ic/h-sl-ft", "ft", "initial altitude above sea level", True, FOOT)
IC_TRUE_AIRSPEED = Property("ic/vt-fps", "ft/s", "initial true airspeed", True, _FPS)
IC_HEADING = Property("ic/psi-true-rad", "rad", "initial true heading", True)
IC_FLIGHT_PATH_ANGLE = Property("ic/gamma-rad", "rad", "initial flight path angle", True)
IC_BANK = Property("ic/phi-rad", "rad", "initial bank angle", True)
IC_PITCH = Property("ic/theta-rad", "rad", "initial pitch angle", True)
IC_ANGLE_OF_ATTACK = Property("ic/alpha-rad", "rad", "initial angle of attack", True)
IC_SIDESLIP = Property("ic/beta-rad", "rad", "initial sideslip angle", True)
IC_VELOCITY_NORTH = Property("ic/vn-fps", "ft/s", "initial ground velocity, north", True, _FPS)
IC_VELOCITY_EAST = Property("ic/ve-fps", "ft/s", "initial ground velocity, east", True, _FPS)
IC_VELOCITY_DOWN = Property("ic/vd-fps", "ft/s", "initial ground velocity, down", True, _FPS)
IC_ROLL_RATE = Property("ic/p-rad_sec", "rad/s", "initial body roll rate", True)
IC_PITCH_RATE = Property("ic/q-rad_sec", "rad/s", "initial body pitch rate", True)
IC_YAW_RATE = Property("ic/r-rad_sec", "rad/s", "initial body yaw rate", True)
IC_WIND_SPEED = Property("ic/vw-mag-fps", "ft/s", "initial-condition wind speed (kept 0: the wind is set "
                         "in the atmosphere after trim)", True, _FPS)
IC_TERRAIN_ELEVATION = Property("ic/terrain-elevation-ft", "ft", "terrain elevation above sea level", True, FOOT)

WIND_NORTH = Property("atmosphere/wind-north-fps", "ft/s", "wind towards north (air-mass velocity)", True, _FPS)
WIND_EAST = Property("atmosphere/wind-east-fps", "ft/s", "wind towards east (air-mass velocity)", True, _FPS)
WIND_DOWN = Property("atmosphere/wind-down-fps", "ft/s", "wind downwards (air-mass velocity)", True, _FPS)
# Turbulence (JSBSim's FGWinds; aircraft/turbulence.py): the model, its MIL-F-8785C parameters and the seed
# of the generator that drives it (FGWinds's own, not simulation/randomseed).
TURBULENCE_TYPE = Property("atmosphere/turb-type", "index", "turbulence model (0 none, 3 milspec, 4 tustin)", True)
TURBULENCE_SEVERITY = Property("atmosphere/turbulence/milspec/severity", "index",
                               "MIL-F-8785C probability-of-exceedance row (1..7)", True)
TURBULENCE_WIND_20FT = Property("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", "ft/s",
                                "wind speed 20 ft above ground (the low-altitude turbulence intensity)", True, _FPS)
ATMOSPHERE_RANDOM_SEED = Property("atmosphere/randomseed", "index", "seed of the turbulence generator", True)

AILERON_CMD = Property("fcs/aileron-cmd-norm", "norm", "aileron command, + rolls right", True)
ELEVATOR_CMD = Property("fcs/elevator-cmd-norm", "norm", "elevator command, + pitches nose down", True)
RUDDER_CMD = Property("fcs/rudder-cmd-norm", "norm", "rudder command, + yaws left", True)
THROTTLE_CMD = Property("fcs/throttle-cmd-norm", "norm", "throttle command, 0..1", True, per_engine=True)
MIXTURE_CMD = Property("fcs/mixture-cmd-norm", "norm", "mixture command, 0..1", True, per_engine=True)
ENGINE_SET_RUNNING = Property("propulsion/set-running", "index", "engine to start (-1: all)", True)
GEAR_CMD = Property("gear/gear-cmd-norm", "norm", "landing gear command (0 up, 1 down)", True)
GEAR_POSITION = Property("gear/gear-pos-norm", "norm", "landing gear position (0 up, 1 down)", True)

SIM_TIME = Property("simulation/sim-time-sec", "s", "simulation time")
ECEF_X = Property("position/ecef-x-ft", "ft", "WGS84 ECEF x", to_si=FOOT)
ECEF_Y = Property("position/ecef-y-ft", "ft", "WGS84 ECEF y", to_si=FOOT)
ECEF_Z = Property("position/ecef-z-ft", "ft", "WGS84 ECEF z", to_si=FOOT)
LATITUDE = Property("position/lat-geod-rad", "rad", "geodetic latitude (WGS84)")
LONGITUDE = Property("position/long-gc-rad", "rad", "longitude")
ALTITUDE_SL = Property("position/h-sl-ft", "ft", "altitude above sea level", to_si=FOOT)
GEODETIC_HEIGHT = Property("position/geod-alt-ft", "ft", "height above the WGS84 ellipsoid", to_si=FOOT)
ALTITUDE_AGL = Property("position/h-agl-ft", "ft", "altitude above ground", to_si=FOOT)
ROLL = Property("attitude/phi-rad", "rad", "bank (roll) angle, + right wing down")
PITCH = Property("attitude/theta-rad", "rad", "pitch angle, + nose up")
HEADING = Property("attitude/psi-rad", "rad", "true heading, clockwise from north")
ROLL_RATE = Property("velocities/p-rad_sec", "rad/s", "body roll rate")
PITCH_RATE = Property("velocities/q-rad_sec", "rad/s", "body pitch rate")
YAW_RATE = Property("velocities/r-rad_sec", "rad/s", "body yaw rate")
HEADING_RATE = Property("velocities/psidot-rad_sec", "rad/s", "rate of change of true heading")
TRUE_AIRSPEED = Property("velocities/vtrue-fps", "ft/s", "true airspeed", to_si=_FPS)
CALIBRATED_AIRSPEED = Property("velocities/vc-fps", "ft/s", "calibrated airspeed", to_si=_FPS)
VELOCITY_NORTH = Property("velocities/v-north-fps", "ft/s", "ground velocity, north", to_si=_FPS)
VELOCITY_EAST = Property("velocities/v-east-fps", "ft/s", "ground velocity, east", to_si=_FPS)
VELOCITY_DOWN = Property("velocities/v-down-fps", "ft/s", "ground velocity, down", to_si=_FPS)
WEIGHT_ON_WHEELS = Property("gear/wow", "bool", "1 when any landing gear touches the ground")

# rosefly's holds: properties of aircraft/holds.xml, which every executive of ours carries
# (rosefly.aircraft.holds); SI, as the system computes in SI.
HOLDS_ON = Property("rosefly/holds/on", "bool", "1 while the holds run (0 while JSBSim trims)", True)
HOLDS_DT = Property("rosefly/holds/dt-sec", "s", "time between runs of the holds (execrate * dt)", True)
TURN_RATE_COMMAND = Property("rosefly/holds/turn-rate-cmd-rad_sec", "rad/s", "commanded heading rate, + right",
                             True)
ALTITUDE_COMMAND = Property("rosefly/holds/altitude-cmd-m", "m", "commanded altitude above its reference "
                            "(TERRAIN_REFERENCE: 0, sea level, unless terrain following)", True)
TERRAIN_REFERENCE = Property("rosefly/holds/terrain-ref-m", "m", "the altitude command's reference: 0, or the "
                             "terrain ahead of a terrain-following aircraft (m above sea level)", True)
AIRSPEED_COMMAND = Property("rosefly/holds/airspeed-cmd-mps", "m/s", "commanded true airspeed", True)
TAN_MAX_BANK = Property("rosefly/holds/tan-max-bank", "1", "tangent of the bank limit", True)
MAX_LATERAL_ACCELERATION = Property("rosefly/holds/max-lateral-accel", "m/s2",
                                    "g tan(bank limit): the largest V omega of a level turn", True)
PROTECTED_BANK = Property("rosefly/holds/protected-bank-rad", "rad", "bank where the bank protection starts", True)
BANK_STEP = Property("rosefly/holds/bank-step-rad", "rad", "largest step of the bank reference per run", True)
BANK_APPROACH = Property("rosefly/holds/bank-approach", "1", "fraction of the bank reference's error taken per run",
                         True)
TURN_INTEGRAL = Property("rosefly/holds/turn-integral", "rad", "state: turn-rate error integrated (heading lag)", True)
BANK_REFERENCE = Property("rosefly/holds/bank-ref-rad", "rad", "state: the bank reference", True)
BANK_INTEGRAL = Property("rosefly/holds/bank-integral", "rad s", "state: bank error integrated", True)
CLIMB_INTEGRAL = Property("rosefly/holds/climb-integral", "m", "state: climb-rate error integrated", True)
SPEED_INTEGRAL = Property("rosefly/holds/speed-integral", "m", "state: airspeed error integrated", True)
TRIM_AILERON = Property("rosefly/holds/trim/aileron", "norm", "aileron command at trim", True)
TRIM_ELEVATOR = Property("rosefly/holds/trim/elevator", "norm", "elevator command at trim", True)
TRIM_RUDDER = Property("rosefly/holds/trim/rudder", "norm", "rudder command at trim", True)
TRIM_THROTTLE = Property("rosefly/holds/trim/throttle", "norm", "throttle at trim (engine 0)", True)
TRIM_PITCH = Property("rosefly/holds/trim/pitch-rad", "rad", "pitch attitude at trim", True)
CLIMB_INTEGRAL_LIMIT = Property("rosefly/holds/climb-integral-limit", "m",
                                "bound of the climb-rate integral, max_pitch_offset / climb_ki", True)
HOLD_GAINS: dict[str, Property] = {
    name: Property(f"rosefly/holds/gains/{name}", "SI", f"inner-loop gain LoopGains.{name}", True)
    for name in LoopGains.__dataclass_fields__}
"""One property per field of :class:`~rosefly.aircraft.models.LoopGains`, by field name."""

CATALOGUE: tuple[Property, ...] = tuple(
    value for name, value in list(globals().items()) if isinstance(value, Property) and name.isupper()
) + tuple(HOLD_GAINS.values())
"""Every property rosefly uses."""

_BY_NAME = {p.name: p for p in CATALOGUE}
if len(_BY_NAME) != len(CATALOGUE):
    raise RuntimeError("aircraft.properties: a JSBSim property is declared twice")


def catalogue_entry(name: str) -> Property:
    """The catalogue entry of a JSBSim property name.

    Raises
    ------
    UnknownPropertyError
        If no entry has that name.
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise UnknownPropertyError(
            f"JSBSim property {name!r} is not in the rosefly catalogue (aircraft/properties.py); "
            f"declare it there before use") from None


class BoundProperties:
    """Catalogue entries bound to one ``FGFDMExec``, read and written in SI.

    Parameters
    ----------
    fdm : jsbsim.FGFDMExec
        An executive with its model loaded.
    engines : int
        Number of engines of the model (for per-engine entries).
    entries : iterable of Property, optional
        The entries to bind; the whole catalogue by default.

    Raises
    ------
    UnknownPropertyError
        If an entry's name does not exist in the loaded model, or an entry declared writable is
        read-only there.
    """

    def __init__(self, fdm: jsbsim.FGFDMExec, engines: int, entries: Iterable[Property] = CATALOGUE) -> None:
        manager = fdm.get_property_manager()
        model = fdm.get_model_name()
        self._nodes: dict[Property, tuple[jsbsim.FGPropertyNode, ...]] = {}
        missing: list[str] = []
        read_only: list[str] = []
        for entry in entries:
            names = entry.node_names(engines)
            for name in names:
                if not manager.hasNode(name):
                    missing.append(name)
                elif entry.writable and not manager.get_node(name).get_attribute(jsbsim.Attribute.WRITE):
                    read_only.append(name)
            if not missing and not read_only:
                self._nodes[entry] = tuple(manager.get_node(name) for name in names)
        if missing:
            raise UnknownPropertyError(f"JSBSim model {model!r} has no propert{'y' if len(missing) == 1 else 'ies'} "
                                       f"{', '.join(missing)} (misspelt in the catalogue, or not in this model)")
        if read_only:
            raise UnknownPropertyError(f"JSBSim model {model!r}: {', '.join(read_only)} declared writable "
                                       f"but read-only in JSBSim")

    def _entry_nodes(self, entry: Property) -> tuple[jsbsim.FGPropertyNode, ...]:
        try:
            return self._nodes[entry]
        except KeyError:
            raise UnknownPropertyError(f"JSBSim property {entry.name!r} is not bound") from None

    def node(self, entry: Property, engine: int = 0) -> jsbsim.FGPropertyNode:
        """The cached property node of an entry (of one engine for per-engine entries).

        For the inner loops, which read ``node.get_double_value()`` in JSBSim units.
        """
        nodes = self._entry_nodes(entry)
        if not 0 <= engine < len(nodes):
            raise IndexError(f"{entry.name}: engine {engine} out of range 0..{len(nodes) - 1}")
        return nodes[engine]

    def nodes(self, entry: Property) -> tuple[jsbsim.FGPropertyNode, ...]:
        """All cached nodes of an entry: one per engine for per-engine entries, else one."""
        return self._entry_nodes(entry)

    def reader(self, entries: Sequence[Property]) -> Callable[[], list[float]]:
        """A fast reader of several entries at once (engine 0), in SI units.

        The nodes and unit factors are looked up once here; each call of the returned function
        only reads the cached nodes (the per-tick state read of the flight loop).
        """
        pairs = tuple((self.node(entry).get_double_value, entry.to_si) for entry in entries)
        return lambda: [read() * scale for read, scale in pairs]

    def get(self, entry: Property, engine: int = 0) -> float:
        """Value of an entry in SI units (rad, m, m/s, s; dimensionless as they are)."""
        return self.node(entry, engine).get_double_value() * entry.to_si

    def set(self, entry: Property, value: float) -> None:
        """Write an SI value to a writable entry (to every engine for per-engine entries).

        Raises
        ------
        PermissionError
            If the entry is not declared writable.
        """
        if not entry.writable:
            raise PermissionError(f"JSBSim property {entry.name!r} is read-only in the rosefly catalogue")
        raw = value / entry.to_si
        for node in self._entry_nodes(entry):
            node.set_double_value(raw)
