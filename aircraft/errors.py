"""Errors raised by the aircraft package."""

from __future__ import annotations

from .units import FOOT, KNOT

__all__ = ["AircraftError", "UnknownAircraftError", "UnknownPropertyError", "TrimError", "PicklableError"]


def _rebuilt(cls: type[BaseException], args: tuple, state: dict) -> BaseException:
    """An exception of ``cls`` with these ``args`` and attributes, made without calling its ``__init__``."""
    error = cls.__new__(cls, *args)
    error.args = args
    error.__dict__.update(state)
    return error


class PicklableError:
    """Mixin (first among the bases) of an exception whose ``__init__`` takes other arguments than its
    ``args``: it pickles by its ``args`` and attributes, not by calling ``__init__`` again.

    Python pickles an exception as ``type(e)(*e.args)``, which fails for ``ScenarioError(source, field,
    reason)`` (its ``args`` is the one message): a process pool's worker that raised one broke the pool
    (``BrokenProcessPool``) instead of handing the parent the error and its message. The sim package's
    errors use this one (a light module: importing it loads no SciPy); guidance's have their own
    (:class:`rosefly.guidance.errors.PicklableError`: guidance imports nothing of the aircraft package).
    """

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, dict(self.__dict__))


class AircraftError(PicklableError, Exception):
    """Base class of the aircraft package's errors (:class:`PicklableError`: they cross process boundaries)."""


class UnknownAircraftError(AircraftError, ValueError):
    """A model name that is not a JSBSim aircraft, or not one rosefly supports.

    Attributes
    ----------
    model : str
        The name asked for.
    available : tuple of str
        The names that would have been accepted.
    """

    def __init__(self, model: str, available: tuple[str, ...], reason: str) -> None:
        self.model = model
        self.available = available
        super().__init__(f"unknown aircraft model {model!r}: {reason}; available: {', '.join(available)}")


class UnknownPropertyError(AircraftError, KeyError):
    """A JSBSim property name that is not in the catalogue, or not in the loaded model.

    Raised when the catalogue is bound to an ``FGFDMExec``, before any value is read or written:
    JSBSim itself would silently create a new, useless property for a misspelt name.
    """

    def __str__(self) -> str:  # KeyError would print the repr of the message
        return str(self.args[0])


class TrimError(AircraftError, RuntimeError):
    """JSBSim could not trim the aircraft at the requested state.

    Attributes
    ----------
    model : str
        JSBSim model name.
    altitude : float
        Requested altitude above sea level, m.
    airspeed : float
        Requested true airspeed, m/s.
    """

    def __init__(self, model: str, altitude: float, airspeed: float, reason: str) -> None:
        self.model = model
        self.altitude = altitude
        self.airspeed = airspeed
        super().__init__(
            f"cannot trim {model} at altitude {altitude:.1f} m ({altitude / FOOT:.0f} ft) and true "
            f"airspeed {airspeed:.2f} m/s ({airspeed / KNOT:.1f} kt): {reason}")
