"""The terrain under a flight's picture and the stretches of its track the terrain hid (issue 24).

A flight log carries its scenario file; when that file has a ``[terrain]`` table the picture draws the
elevation model as a hillshade with contours (:func:`draw_terrain`), and over each track the stretches a
threat saw and those the terrain hid from every threat, from the terrain meter's logged ``visible_<j>``
columns (:func:`draw_masking`): what the flight received, not a recomputation.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from rosefly.guidance.terrain import Terrain

from ..logs.reader import FlightLog

__all__ = ["log_terrain", "draw_terrain", "draw_masking", "SEEN_LABEL", "HIDDEN_LABEL", "CONTOUR_STEP"]

SEEN_LABEL = "seen by a threat"
"""Label of the stretches of a track that some threat saw (the track's line, overdrawn)."""
HIDDEN_LABEL = "hidden by the terrain from every threat"
"""Label of the stretches of a track the terrain hid from every threat."""
CONTOUR_STEP = 100.0
"""Height between two contours of the terrain, m."""

_KM = 1000.0


def log_terrain(log: FlightLog) -> tuple[Terrain | None, str]:
    """The terrain of the log's scenario (its ``[terrain]`` table), and why not when it cannot be had.

    Returns
    -------
    terrain : Terrain or None
        None when the scenario has no terrain, or its elevation file is not found beside the log or in
        the working directory (the log carries the scenario's text, not its files).
    note : str
        Empty, or why the terrain is not drawn.
    """
    from ..scenario.model import ScenarioError
    from ..scenario.terrain_table import TerrainTable, terrain_of

    try:
        data = tomllib.loads(log.scenario_text)
    except tomllib.TOMLDecodeError:
        return None, ""
    table = data.get("terrain")
    if not isinstance(table, dict) or "source" not in table:
        return None, ""
    origin = data.get("world", {}).get("origin", {})
    folders = [Path(log.path).parent, Path.cwd()]
    reason = ""
    for folder in folders:
        try:
            spec = terrain_of(TerrainTable(source=str(table["source"])), log.scenario_name, folder,
                              (float(origin.get("lat", 0.0)), float(origin.get("lon", 0.0))))
        except ScenarioError as exc:
            reason = exc.reason
            continue
        return spec.terrain, ""
    return None, f"terrain not drawn: {reason}"


def draw_terrain(axes: Any, terrain: Terrain) -> None:
    """A hillshade of the terrain (light from the north-west) with contours every :data:`CONTOUR_STEP` m, km."""
    from matplotlib import colormaps
    from matplotlib.colors import LightSource

    h = terrain.heights
    low, high = float(np.nanmin(h)), float(np.nanmax(h))
    filled = np.where(np.isnan(h), low, h)
    west, east, south, north = (b / _KM for b in terrain.bounds)
    # LightSource reads row 0 as the top of the image: the grid's rows run south to north, so it is shaded
    # (and drawn) flipped, and the light comes from the north-west of the map
    shade = LightSource(azdeg=315.0, altdeg=45.0).shade(filled[::-1], cmap=colormaps["gist_earth"],
                                                        vert_exag=2.0, dx=terrain.d_east, dy=terrain.d_north,
                                                        blend_mode="soft", vmin=low - 0.3 * (high - low),
                                                        vmax=high)
    axes.imshow(shade, extent=(west, east, south, north), origin="upper", zorder=0, alpha=0.75,
                interpolation="bilinear")
    rows, cols = terrain.shape
    e = (terrain.east0 + terrain.d_east * np.arange(cols)) / _KM
    n = (terrain.north0 + terrain.d_north * np.arange(rows)) / _KM
    levels = np.arange(math.ceil(low / CONTOUR_STEP), math.floor(high / CONTOUR_STEP) + 1) * CONTOUR_STEP
    if levels.size:
        axes.contour(e, n, filled, levels=levels, colors="0.3", linewidths=0.3, alpha=0.6, zorder=1)


def draw_masking(axes: Any, states: dict[str, np.ndarray], labelled: bool) -> bool:
    """Overdraw a track's seen stretches (red) and hidden ones (white), from its ``visible_<j>`` columns.

    Returns
    -------
    bool
        Whether anything was drawn (a track without the terrain meter's columns draws nothing).
    """
    columns = sorted(k for k in states if k.startswith("visible_") and k[len("visible_"):].isdigit())
    if not columns or len(states["time"]) == 0:
        return False
    seen = np.any(np.stack([states[c] == 1.0 for c in columns]), axis=0)
    e, n = states["east"] / _KM, states["north"] / _KM
    for mask, colour, label in ((seen, "tab:red", SEEN_LABEL), (~seen, "white", HIDDEN_LABEL)):
        # a stretch runs from a sample of its kind to the next, so each is drawn with its end points
        keep = mask | np.concatenate([[False], mask[:-1]])
        axes.plot(np.where(keep, e, np.nan), np.where(keep, n, np.nan), "-", color=colour, linewidth=1.0,
                  zorder=3.5, label=None if labelled else label)
    return True
