"""``rosefly export``'s function: a scenario (or a flight log, for ACMI) written in one of the export formats.

Formats: ``qgc`` (QGroundControl ``.plan``), ``wpl`` (``QGC WPL 110``), ``geojson``, ``kml`` and
``acmi`` (Tacview, from a flown ``.mcap`` log). A mission format (qgc, wpl) holds one vehicle: a
scenario of several needs ``vehicle``. Every file is written atomically
(:func:`rosefly.sim.logs.files.atomic_output`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..logs.files import atomic_output
from ..scenario.model import ScenarioError
from .decimation import DEFAULT_MAX_WAYPOINTS, Decimation

__all__ = ["FORMATS", "SUFFIXES", "Export", "export"]

FORMATS = ("qgc", "wpl", "geojson", "kml", "acmi")
SUFFIXES = {"qgc": ".plan", "wpl": ".waypoints", "geojson": ".geojson", "kml": ".kml", "acmi": ".txt.acmi"}
_MISSION_FORMATS = ("qgc", "wpl")


@dataclass(frozen=True)
class Export:
    """What :func:`export` wrote.

    Attributes
    ----------
    path : pathlib.Path
    format : str
    decimations : dict[str, Decimation]
        Vehicle name -> its decimation (empty for ACMI, which writes the flown track).
    """

    path: Path
    format: str
    decimations: dict[str, Decimation]

    @property
    def within_bound(self) -> bool:
        """Whether every vehicle's decimation met its bound."""
        return all(d.within_bound for d in self.decimations.values())


def export(source: Path, fmt: str, output: Path | None = None, max_waypoints: int = DEFAULT_MAX_WAYPOINTS,
           vehicle: str | None = None) -> Export:
    """Write ``source`` (a scenario ``.toml``; for ``acmi`` a flight log ``.mcap``) in format ``fmt``.

    Parameters
    ----------
    source : pathlib.Path
    fmt : str
        One of :data:`FORMATS`.
    output : pathlib.Path, optional
        The file to write; default ``<source stem><suffix>`` next to ``source`` (:data:`SUFFIXES`).
    max_waypoints : int
        Each route's budget, start and goal included, within [2, 500].
    vehicle : str, optional
        The vehicle to export (required for qgc and wpl when the scenario has several).

    Raises
    ------
    ScenarioError
        A bad scenario, an unknown vehicle, a mission format without ``vehicle`` for several vehicles,
        or a source of the wrong kind for the format.
    FlightLogError
        A damaged log (acmi).
    ValueError
        An unknown format or a budget outside [2, 500].
    OutputError
        The file cannot be written.
    """
    source = Path(source)
    if fmt not in FORMATS:
        raise ValueError(f"unknown export format {fmt!r}; known: {', '.join(FORMATS)}")
    output = Path(output) if output is not None else source.with_name(source.name.split(".")[0] + SUFFIXES[fmt])
    if fmt == "acmi":
        text, decimations = _acmi(source), {}
    else:
        text, decimations = _scenario_text(source, fmt, max_waypoints, vehicle)
    with atomic_output(output) as stream:
        stream.write(text.encode("utf-8"))
    return Export(output, fmt, decimations)


def _acmi(source: Path) -> str:
    if source.suffix != ".mcap":
        raise ScenarioError(str(source), None, "--format acmi exports a flown track: give a flight log (.mcap), "
                            "e.g. one written by rosefly fly")
    import tomllib

    from ..file_schema import FieldError, decode
    from ..logs.reader import read_flight_log
    from ..scenario.file_format import World
    from .acmi import acmi_text

    log = read_flight_log(source)
    # the track and the threats are the log's; of the attached scenario only the origin is needed (its
    # threat, terrain or signature files need not lie beside the log)
    label = f"{source} (its attached scenario)"
    try:
        world = decode(tomllib.loads(log.scenario_text).get("world"), World, prefix=("world",))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(label, None, f"TOML syntax error: {exc}") from None
    except FieldError as exc:
        raise ScenarioError(label, exc.field, exc.reason) from None
    return acmi_text(log, world.origin.lat, world.origin.lon)


def _scenario_text(source: Path, fmt: str, max_waypoints: int,
                   vehicle: str | None) -> tuple[str, dict[str, Decimation]]:
    if source.suffix == ".mcap":
        raise ScenarioError(str(source), None, f"--format {fmt} exports a scenario's plan: give the scenario file "
                            "(.toml); a flight log exports as --format acmi")
    from rosefly.aircraft.geodesy import MapProjection

    from ..scenario import load_scenario
    from .routes import scenario_routes

    scenario = load_scenario(source)
    names = [v.name for v in scenario.vehicles]
    if fmt in _MISSION_FORMATS and vehicle is None and len(names) > 1:
        raise ScenarioError(scenario.source, "vehicles", f"--format {fmt} holds one vehicle's mission and the "
                            f"scenario has {len(names)} ({', '.join(names)}): choose one with --vehicle")
    routes = scenario_routes(scenario, max_waypoints, None if vehicle is None else [vehicle])
    decimations = {r.vehicle: r.decimation for r in routes}
    if fmt == "qgc":
        from .qgc import plan_text

        return plan_text(routes[0], scenario.name), decimations
    if fmt == "wpl":
        from .wpl import wpl_text

        return wpl_text(routes[0]), decimations
    from .rings import rate_rings

    projection = MapProjection(scenario.origin_lat, scenario.origin_lon)
    rings = rate_rings(scenario.threats, [r.decimation.waypoints for r in routes])
    if fmt == "geojson":
        from .geojson import feature_collection, geojson_text

        return geojson_text(feature_collection(scenario.name, projection, routes, scenario.threats, rings)), decimations
    from .kml import kml_text

    return kml_text(scenario.name, projection, routes, scenario.threats, rings), decimations

