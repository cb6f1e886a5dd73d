"""The inner loops, run inside JSBSim: turn-rate, altitude and true-airspeed holds.

The loops are a JSBSim system, ``holds.xml`` (shipped with this package), that JSBSim's own
flight-control system runs in C++ every ``execrate`` FDM frames; Python only writes the three
commands at the guidance rate (:meth:`Holds.command`), which keeps a closed-loop flight nearly
as fast as a bare ``fdm.run()`` loop (a Python loop between the FDM steps cost 18 us per
5 Hz tick and slowed JSBSim's own steps).

- Turn rate ``omega`` (rad/s, + right): the coordinated-turn bank ``atan(V omega / g)``
  (feed-forward, limited to the bank limit) through a reference model (first order, rate-limited:
  a smooth roll-in) tracked by the ailerons with a PI on bank error and roll-rate damping, a
  bank protection past the limit less 1 deg, a turn-rate integral that trims out the slow
  heading drift of the spiral mode, and a yaw damper on the rudder.
- Altitude (m above sea level, or m above a reference the caller writes at the guidance rate: the
  terrain ahead of a terrain-following aircraft, :meth:`Holds.follow`; the reference is 0 otherwise,
  which adds nothing): a climb-rate command proportional to the altitude error (limited), tracked
  by a PI on climb rate that sets a pitch attitude about the trimmed one, tracked by the elevator
  with pitch-rate damping.
- True airspeed (m/s): PI on throttle (all engines) with conditional integration.

Every loop starts from the trimmed control values (aileron and rudder trims are not zero after
trim; the pitch trim stays in ``fcs/pitch-trim-cmd-norm``). The gains are the model's
:class:`~rosefly.aircraft.models.LoopGains`, written into the system's properties at each start.

JSBSim cannot add a system to a loaded model, and a model file cannot include the stock one; so
:func:`build_aircraft_folder` makes an aircraft folder of our own: ``aircraft/<model>/`` links
every stock file of the model and holds a copy of ``<model>.xml`` with ``<system
file="rosefly_holds"/>`` added before its ``<flight_control>``, and the system file itself (its
``execrate`` and its throttle outputs filled in). Engines and shared systems still resolve to
JSBSim's own folders. JSBSim runs every channel on every frame while it trims, so the holds stay
off (``rosefly/holds/on`` = 0) until trim is done.
"""

from __future__ import annotations

import atexit
import fcntl
import functools
import math
import multiprocessing.util
import os
import pathlib
import re
import shutil
import tempfile
from dataclasses import dataclass, fields

import jsbsim

from .models import LoopGains
from .properties import (AIRSPEED_COMMAND, ALTITUDE_COMMAND, BANK_APPROACH, BANK_INTEGRAL, BANK_REFERENCE, BANK_STEP,
                         CLIMB_INTEGRAL, CLIMB_INTEGRAL_LIMIT, HOLD_GAINS, HOLDS_DT, HOLDS_ON, MAX_LATERAL_ACCELERATION,
                         PROTECTED_BANK, ROLL, SPEED_INTEGRAL, TAN_MAX_BANK, TRIM_AILERON, TRIM_ELEVATOR, TRIM_PITCH,
                         TERRAIN_REFERENCE, TRIM_RUDDER, TRIM_THROTTLE, TURN_INTEGRAL, TURN_RATE_COMMAND,
                         BoundProperties)
from .units import GRAVITY

__all__ = ["SYSTEM_FILE", "SYSTEM_NAME", "TrimmedControls", "Holds", "build_aircraft_folder", "aircraft_path",
           "engine_count"]

SYSTEM_FILE = pathlib.Path(__file__).with_name("holds.xml")
"""The holds as a JSBSim system (package data)."""
SYSTEM_NAME = "rosefly_holds"
"""The system's file name (without ``.xml``) in the aircraft folder, as the model's ``<system file>`` names it."""

_EXECRATE = 'execrate="6"'  # the attribute as holds.xml ships it
_PROTECTION_MARGIN = math.radians(1.0)  # rad below the bank limit where the bank protection starts
_THROTTLE_OUTPUT = "<output>fcs/throttle-cmd-norm[0]</output>"
_ENGINE = re.compile(r"<engine\b")
_FLIGHT_CONTROL = re.compile(r"<flight_control\b")


@dataclass(frozen=True)
class TrimmedControls:
    """Control positions and attitude at trim: the loops' operating point.

    Parameters
    ----------
    aileron, elevator, rudder : float
        Normalised surface commands after trim.
    throttle : float
        Throttle after trim (of engine 0; all engines are driven alike), 0..1.
    pitch : float
        Pitch attitude at trim, rad.
    """

    aileron: float
    elevator: float
    rudder: float
    throttle: float
    pitch: float


def _stock_folder(model: str) -> pathlib.Path:
    return pathlib.Path(jsbsim.get_default_root_dir()) / "aircraft" / model


@functools.cache
def _model_text(model: str) -> str:
    """The stock ``<model>.xml`` with the holds' ``<system file>`` added before ``<flight_control>``."""
    text = (_stock_folder(model) / f"{model}.xml").read_text(encoding="utf-8")
    places = [m.start() for m in _FLIGHT_CONTROL.finditer(text)]
    if len(places) != 1:
        raise ValueError(f"JSBSim model {model!r}: expected one <flight_control> element in {model}.xml to add "
                         f"rosefly's holds before, found {len(places)}")
    at = places[0]
    return f'{text[:at]}<system file="{SYSTEM_NAME}"/>\n    {text[at:]}'


@functools.cache
def engine_count(model: str) -> int:
    """Number of ``<engine>`` elements of a stock model's file (its throttles)."""
    return len(_ENGINE.findall((_stock_folder(model) / f"{model}.xml").read_text(encoding="utf-8")))


@functools.cache
def _system_text(execrate: int, engines: int) -> str:
    """``holds.xml`` run every ``execrate`` frames and driving ``engines`` throttles."""
    text = SYSTEM_FILE.read_text(encoding="utf-8")
    if text.count(_EXECRATE) != 1 or text.count(_THROTTLE_OUTPUT) != 1:
        raise ValueError(f"{SYSTEM_FILE}: expected one {_EXECRATE} and one {_THROTTLE_OUTPUT}")
    outputs = "\n      ".join(f"<output>fcs/throttle-cmd-norm[{i}]</output>" for i in range(max(engines, 1)))
    return text.replace(_EXECRATE, f'execrate="{execrate}"').replace(_THROTTLE_OUTPUT, outputs)


def build_aircraft_folder(model: str, folder: os.PathLike[str] | str, execrate: int) -> pathlib.Path:
    """Make a JSBSim aircraft folder in which ``model`` carries rosefly's holds.

    Parameters
    ----------
    model : str
        A bundled JSBSim model.
    folder : path-like
        An existing, empty folder; ``aircraft/<model>/`` is made in it.
    execrate : int
        FDM frames per run of the holds (>= 1).

    Returns
    -------
    pathlib.Path
        ``<folder>/aircraft``, for ``FGFDMExec.set_aircraft_path``.
    """
    if not isinstance(execrate, int) or execrate < 1:
        raise ValueError(f"execrate must be an int >= 1, got {execrate!r}")
    stock = _stock_folder(model)
    aircraft = pathlib.Path(folder) / "aircraft"
    target = aircraft / model
    target.mkdir(parents=True)
    for entry in stock.iterdir():
        if entry.name != f"{model}.xml":
            (target / entry.name).symlink_to(entry)
    (target / f"{model}.xml").write_text(_model_text(model), encoding="utf-8")
    (target / f"{SYSTEM_NAME}.xml").write_text(_system_text(execrate, engine_count(model)), encoding="utf-8")
    return aircraft


# The aircraft folders of this process: (model, execrate) -> <root>/<model>-<execrate>/aircraft, all
# in one temporary root made by the process that first needed one and removed when it exits.
# Made once per process, not per executive: creating and removing the files costs tens of ms.
_folders: dict[tuple[str, int], pathlib.Path] = {}
_root: pathlib.Path | None = None
ROOT_PREFIX = "rosefly-holds-"
"""How the root is named in the system's temporary folder (``sim.logs.files.sweep_stale_temporary``
removes the roots of processes that were killed: SIGKILL runs no clean-up)."""
# The open root, flocked (shared) while this process and its forked children live: the sweep
# takes a folder only when it can lock it exclusively, as sim.logs.files.FolderLock's folders
_root_lock: int | None = None


def _remove_root(root: pathlib.Path, owner: int) -> None:
    if os.getpid() == owner:  # a forked child uses its parent's folders and leaves them alone
        shutil.rmtree(root, ignore_errors=True)


def _process_root() -> pathlib.Path:
    global _root, _root_lock
    if _root is None or not _root.is_dir():
        _root = pathlib.Path(tempfile.mkdtemp(prefix=ROOT_PREFIX))
        _folders.clear()
        if _root_lock is not None:
            os.close(_root_lock)
        _root_lock = os.open(_root, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        try:
            fcntl.flock(_root_lock, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:  # no flock on this file system: the sweep cannot lock it either and leaves it
            pass
        pid = os.getpid()
        atexit.register(_remove_root, _root, pid)
        # a multiprocessing worker leaves by os._exit (no atexit) but runs its finalizers
        multiprocessing.util.Finalize(None, _remove_root, args=(_root, pid), exitpriority=0)
    return _root


def aircraft_path(model: str, execrate: int) -> pathlib.Path:
    """The aircraft folder (for ``FGFDMExec.set_aircraft_path``) in which ``model`` carries the holds.

    Built on first use in a temporary folder of the process (:func:`build_aircraft_folder`) and
    reused; removed when the process that built it exits.

    Parameters
    ----------
    model : str
        A bundled JSBSim model.
    execrate : int
        FDM frames per run of the holds (>= 1).
    """
    key = (model, execrate)
    path = _folders.get(key)
    if path is None or not (path / model / f"{model}.xml").is_file():
        root = _process_root()
        folder = pathlib.Path(tempfile.mkdtemp(prefix=f"{model}-{execrate}-", dir=root))
        path = _folders[key] = build_aircraft_folder(model, folder, execrate)
    return path


class Holds:
    """The holds of one loaded executive: start, stop and command them.

    Parameters
    ----------
    properties : BoundProperties
        The aircraft's bound catalogue (its executive loaded through :func:`build_aircraft_folder`).
    period : float
        Time between runs of the holds, s (``execrate * dt``).
    """

    def __init__(self, properties: BoundProperties, period: float) -> None:
        self._properties = properties
        self.period = period
        properties.set(HOLDS_DT, period)
        self._on = properties.node(HOLDS_ON).set_double_value
        # Bound setters: written at every guidance tick.
        self._turn_rate = properties.node(TURN_RATE_COMMAND).set_double_value
        self._altitude = properties.node(ALTITUDE_COMMAND).set_double_value
        self._airspeed = properties.node(AIRSPEED_COMMAND).set_double_value
        self._reference = properties.node(TERRAIN_REFERENCE).set_double_value
        self._commanded = (math.nan, math.nan)  # the altitude and airspeed last written, m and m/s
        self.stop()

    def stop(self) -> None:
        """Hold the loops off (before a trim: JSBSim would run them on every trim frame)."""
        self._on(0.0)

    def start(self, gains: LoopGains, trim: TrimmedControls, max_bank: float, altitude: float,
              airspeed: float) -> None:
        """Restart the loops from a trimmed state: integrators at zero, the bank reference at the bank.

        Parameters
        ----------
        gains : LoopGains
        trim : TrimmedControls
            The operating point the loops start from.
        max_bank : float
            Bank limit, rad (0 < max_bank < pi/2).
        altitude, airspeed : float
            The first commands: altitude above sea level (m) and true airspeed (m/s); the turn
            rate starts at 0.
        """
        if not 0.0 < max_bank < math.pi / 2:
            raise ValueError(f"max_bank must lie in (0, pi/2) rad, got {max_bank!r}")
        p = self._properties
        dt = self.period
        for field in fields(LoopGains):
            p.set(HOLD_GAINS[field.name], getattr(gains, field.name))
        limit = gains.max_pitch_offset / gains.climb_ki if gains.climb_ki > 0.0 else 1e30
        tan_max_bank = math.tan(max_bank)
        # constants of this start, computed once here rather than at every run of the channel
        for entry, value in ((CLIMB_INTEGRAL_LIMIT, limit), (TAN_MAX_BANK, tan_max_bank),
                             (MAX_LATERAL_ACCELERATION, GRAVITY * tan_max_bank),
                             (PROTECTED_BANK, max_bank - _PROTECTION_MARGIN),
                             (BANK_STEP, gains.max_roll_rate * dt),
                             (BANK_APPROACH, min(1.0, dt / gains.bank_time_constant)),
                             (TRIM_AILERON, trim.aileron), (TRIM_ELEVATOR, trim.elevator), (TRIM_RUDDER, trim.rudder),
                             (TRIM_THROTTLE, trim.throttle), (TRIM_PITCH, trim.pitch),
                             # the states: integrators at zero, the bank reference at the present bank
                             (TURN_INTEGRAL, 0.0), (BANK_INTEGRAL, 0.0), (CLIMB_INTEGRAL, 0.0), (SPEED_INTEGRAL, 0.0),
                             (BANK_REFERENCE, p.get(ROLL)), (TERRAIN_REFERENCE, 0.0)):
            p.set(entry, value)
        self._commanded = (math.nan, math.nan)  # a restart writes every command
        self.command(0.0, altitude, airspeed)
        self._on(1.0)

    def follow(self, reference: float) -> None:
        """Set the altitude command's reference, m above sea level: the terrain ahead of a terrain-following
        aircraft, whose altitude command (:meth:`command`) is then its height above it. It stays 0 (the
        command above sea level) unless this is called; a restart (:meth:`start`) sets it to 0."""
        self._reference(reference)

    def command(self, turn_rate: float, altitude: float, airspeed: float) -> None:
        """Set the commands the loops hold until the next call.

        Parameters
        ----------
        turn_rate : float
            Heading rate, rad/s, + right (clockwise seen from above).
        altitude : float
            Altitude above sea level, m.
        airspeed : float
            True airspeed, m/s.
        """
        self._turn_rate(turn_rate)
        if altitude != self._commanded[0]:  # the altitude and airspeed commands rarely change: not written again
            self._altitude(altitude)
        if airspeed != self._commanded[1]:
            self._airspeed(airspeed)
        self._commanded = (altitude, airspeed)
