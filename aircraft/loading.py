"""Creating a silent JSBSim executive for one bundled aircraft model.

JSBSim prints about 1,300 lines per model load unless its debug level is 0 before the first
``FGFDMExec`` exists, and some messages ignore the debug level and go to its logger. Some models
(c172x among them) also open CSV output files in the output path as they load, so the path is set
to the run's folder before ``load_model``. A second ``load_model`` on one executive crashes the
process, so each executive loads exactly one model, here. Every executive carries rosefly's
holds (:mod:`.holds`): the model is loaded from an aircraft folder built for it once per process
(:func:`.holds.aircraft_path`).
"""

from __future__ import annotations

import functools
import os
import pathlib

import jsbsim

from .errors import UnknownAircraftError
from .holds import aircraft_path, engine_count

__all__ = ["silence_jsbsim", "available_models", "new_executive"]

_silenced = False


class _SilentLogger(jsbsim.FGLogger):
    """An ``FGLogger`` that drops every record."""

    def set_level(self, level: jsbsim.LogLevel) -> None:  # noqa: D102 - FGLogger interface
        pass

    def file_location(self, filename: str, line: int) -> None:  # noqa: D102
        pass

    def message(self, message: str) -> None:  # noqa: D102
        pass

    def format(self, format: jsbsim.LogFormat) -> None:  # noqa: D102
        pass

    def flush(self) -> None:  # noqa: D102
        pass


_logger = _SilentLogger()  # kept alive here: JSBSim holds only a reference


def silence_jsbsim() -> None:
    """Make JSBSim print nothing: debug level 0 and a logger that drops every record.

    Idempotent; must run before the first ``FGFDMExec`` is created (``new_executive`` calls it).
    """
    global _silenced
    if _silenced:
        return
    jsbsim.FGJSBBase().debug_lvl = 0
    jsbsim.set_logger(_logger)
    _silenced = True


@functools.cache
def available_models() -> tuple[str, ...]:
    """Names of the aircraft models bundled with the installed JSBSim, sorted.

    A model is a folder ``<root>/aircraft/<name>`` holding ``<name>.xml``. Listed once per process
    (the installed JSBSim does not change under it; a campaign loads a model for every run).
    """
    root = pathlib.Path(jsbsim.get_default_root_dir()) / "aircraft"
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


def new_executive(model: str, output_dir: os.PathLike[str] | str, dt: float, execrate: int = 6) -> jsbsim.FGFDMExec:
    """A silent ``FGFDMExec`` with ``model`` and rosefly's holds loaded, writing only into ``output_dir``.

    Parameters
    ----------
    model : str
        A bundled JSBSim model name (see :func:`available_models`).
    output_dir : path-like
        Existing folder for whatever files JSBSim opens (some models declare CSV outputs).
    dt : float
        FDM time step, s.
    execrate : int
        FDM steps per run of the holds (>= 1).

    Raises
    ------
    UnknownAircraftError
        If ``model`` is not bundled with JSBSim.
    FileNotFoundError
        If ``output_dir`` is not an existing folder.
    """
    models = available_models()
    if model not in models:
        raise UnknownAircraftError(model, models, "not an aircraft bundled with JSBSim "
                                   f"{jsbsim.__version__}")
    folder = pathlib.Path(output_dir)
    if not folder.is_dir():
        raise FileNotFoundError(f"JSBSim output folder {str(folder)!r} does not exist (create the run's folder first)")
    silence_jsbsim()
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_output_path(str(folder.resolve()))  # before load_model: outputs open while loading
    fdm.set_dt(dt)
    fdm.set_aircraft_path(str(aircraft_path(model, execrate)))
    if not fdm.load_model(model):
        raise UnknownAircraftError(model, models, "JSBSim failed to load it")
    engines = fdm.get_propulsion().get_num_engines()
    if engines != engine_count(model):
        raise UnknownAircraftError(model, models, f"JSBSim loaded {engines} engines where its file declares "
                                   f"{engine_count(model)} (the holds drive that many throttles)")
    fdm.disable_output()
    return fdm
