"""Pictures of flights: a PNG per flight (the map of threats, plans and tracks above, exposure below).

Drawn with matplotlib's object API (``matplotlib.figure.Figure`` on the Agg canvas), never with
pyplot's global state, so nothing needs a display and figures never leak between calls.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from ..logs.files import atomic_output
from ..logs.reader import FlightLog, read_flight_log
from .looks import draw_looks
from .overlays import planned_exposure_at, threat_rings
from .terrain_layer import draw_masking, draw_terrain, log_terrain

__all__ = ["flight_figure", "flight_png", "TRACK_LABEL", "PLAN_LABEL", "GOAL_CURVE_LABEL", "scale_bar_length",
           "candidates_figure", "candidates_png", "CHOSEN_LABEL", "candidate_label"]

TRACK_LABEL = "{vehicle} flown"
"""Label of a vehicle's flown-track line in the map axes (``str.format`` with ``vehicle``)."""

PLAN_LABEL = "{vehicle} planned"
"""Label of a vehicle's planned-path line in the map axes."""

CHOSEN_LABEL = "chosen: cost {cost:.4g}"
"""Label of the chosen plan's line in :func:`candidates_figure` (``str.format`` with ``cost``)."""

_DPI = 100
_FIGSIZE = (8.0, 10.0)  # in
_THREAT_MARKERS = {"radar": ("^", "tab:red"), "passive": ("s", "tab:olive")}
_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")
_KM = 1000.0
_FIELD_POINTS = 201  # nodes per side of a flight picture's exposure field (drawn when a plan has candidates)


def scale_bar_length(extent: float) -> float:
    """A round scale-bar length, km, of about a fifth of ``extent`` (km): 1, 2 or 5 times a power of 10."""
    if not (math.isfinite(extent) and extent > 0.0):
        return 1.0
    target = extent / 5.0
    power = 10.0 ** math.floor(math.log10(target))
    return max(m * power for m in (1.0, 2.0, 5.0) if m * power <= target)


def _title(log: FlightLog) -> str:
    parts = []
    for name, track in log.vehicles.items():
        ratio = track.realised_ratio
        status = log.statuses.get(name, "unknown")
        parts.append(f"{name} ({status}): realised/planned = "
                     + ("n/a" if math.isnan(ratio) else f"{ratio:.4f}"))
    head = log.scenario_name + (" (flight failed)" if log.failed else "")
    return head + "\n" + "; ".join(parts) if parts else head


def _frame(axes: Any, points_km: np.ndarray) -> None:
    """Equal axes around threats, plans and tracks (rings may run off the picture), km."""
    points_km = points_km[np.all(np.isfinite(points_km), axis=1)]
    if len(points_km) == 0:
        axes.set_aspect("equal", adjustable="datalim")
        return
    low, high = points_km.min(axis=0), points_km.max(axis=0)
    half = 0.5 * max(float(np.max(high - low)), 1.0) * 1.3
    centre = 0.5 * (low + high)
    axes.set_xlim(centre[0] - half, centre[0] + half)
    axes.set_ylim(centre[1] - half, centre[1] + half)
    axes.set_aspect("equal", adjustable="box")


GOAL_CURVE_LABEL = "{vehicle} goal"
"""Label of a vehicle's goal line or circle (``goal_line`` / ``goal_circle``) in the map axes."""


def _goal_curves(log: FlightLog) -> dict[str, tuple[str, tuple[float, ...]]]:
    """The goal lines and circles of the logged scenario's vehicles, by name: ("line", (east, north, bearing
    deg)) or ("circle", (east, north, radius)), m; read from the scenario text the log holds."""
    try:
        vehicles = tomllib.loads(log.scenario_text).get("vehicles", [])
    except (tomllib.TOMLDecodeError, AttributeError):
        return {}
    out = {}
    for v in vehicles if isinstance(vehicles, list) else []:
        for key, kind, fields in (("goal_line", "line", ("east", "north", "bearing")),
                                  ("goal_circle", "circle", ("east", "north", "radius"))):
            table = v.get(key) if isinstance(v, dict) else None
            if isinstance(table, dict) and all(isinstance(table.get(f), (int, float)) for f in fields):
                out[str(v.get("name"))] = (kind, tuple(float(table[f]) for f in fields))
    return out


def _draw_goal_curve(axes: Any, name: str, curve: tuple[str, tuple[float, ...]], colour: str) -> None:
    """A goal line across the frame drawn so far, or a goal circle, thin and dotted in the vehicle's colour."""
    kind, (east, north, size) = curve
    if kind == "circle":
        a = np.linspace(0.0, 2.0 * math.pi, 361)
        xy = np.column_stack([east + size * np.cos(a), north + size * np.sin(a)]) / _KM
    else:
        (x0, x1), (y0, y1) = axes.get_xlim(), axes.get_ylim()
        reach = 2.0 * math.hypot(x1 - x0, y1 - y0) + math.hypot(east / _KM - 0.5 * (x0 + x1),
                                                                 north / _KM - 0.5 * (y0 + y1))
        b = math.radians(size)
        t = np.array([-reach, reach])
        xy = np.column_stack([east / _KM + t * math.sin(b), north / _KM + t * math.cos(b)])
    limits = axes.get_xlim(), axes.get_ylim()
    axes.plot(xy[:, 0], xy[:, 1], linestyle=(0, (1, 1.5)), color=colour, linewidth=1.5, zorder=2,
              label=GOAL_CURVE_LABEL.format(vehicle=name))
    axes.set_xlim(*limits[0])
    axes.set_ylim(*limits[1])


def flight_figure(log: FlightLog | Path) -> Figure:
    """The flight picture as a figure: map above, exposure against time below.

    Parameters
    ----------
    log : FlightLog or pathlib.Path
        A flight log, read or to read.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.axes[0]``: plans (dashed) and flown tracks over the threats, east/north in km, equal
        axes, with a scale bar and the rings where each threat's rate equals the planned mean
        rate (the line labelled :data:`TRACK_LABEL` holds the logged positions in km); a vehicle's goal
        line or circle dotted (:data:`GOAL_CURVE_LABEL`).
        ``fig.axes[1]``: cumulative exposure against time, flown (planar range) and planned at
        the flown arc length. A global plan's other candidates (one per homotopy class, read
        from the log) are drawn thin, labelled by :func:`candidate_label`, over the exposure
        field (``log10`` of the summed rate, ``fig.axes[0].images[0]``). When the scenario has
        terrain the map is drawn over its hillshade and contours instead of that field
        (``fig.axes[0].images[0]``), and each track's stretches seen by a threat (red) and hidden from
        every threat (white) are overdrawn from the log's ``visible_<j>`` columns
        (:mod:`.terrain_layer`).
    """
    if not isinstance(log, FlightLog):
        log = read_flight_log(Path(log))
    fig = Figure(figsize=_FIGSIZE, dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    map_axes, exposure_axes = fig.subplots(2, 1, height_ratios=(3.0, 1.4))
    terrain, terrain_note = log_terrain(log)
    if terrain is not None:  # under everything else (issue 24)
        draw_terrain(map_axes, terrain)
    masking_labelled = False

    for i, threat in enumerate(log.threats):
        marker, colour = _THREAT_MARKERS.get(threat.kind, ("o", "black"))
        map_axes.plot(threat.east / _KM, threat.north / _KM, marker=marker, color=colour, markersize=10,
                      linestyle="none", label=f"{threat.to_threat().label} (power {threat.power:g})" if i == 0 else None,
                      zorder=4)
    ring_labelled = False
    extent_points = [np.array([[t.east, t.north] for t in log.threats]).reshape(-1, 2) / _KM]
    for i, (name, track) in enumerate(log.vehicles.items()):
        colour = _COLOURS[i % len(_COLOURS)]
        s = track.states
        if track.plan is not None:
            path = track.plan.path / _KM
            # Drawn above the track, thin and dark, so that a track flown on the plan leaves it visible.
            map_axes.plot(path[:, 0], path[:, 1], "--", color="black", linewidth=1.0, zorder=3,
                          label=PLAN_LABEL.format(vehicle=name))
            extent_points.append(path)
            extent_points += _draw_candidates(map_axes, name, track.plan, i)
            map_axes.plot(path[0, 0], path[0, 1], "o", color=colour, markersize=5)
            map_axes.plot(path[-1, 0], path[-1, 1], "*", color=colour, markersize=10)
            for threat in log.threats:
                for factor_index, (_, ring) in enumerate(threat_rings(threat, track.plan)):
                    map_axes.plot(ring[:, 0] / _KM, ring[:, 1] / _KM, color="0.6",
                                  linestyle=":" if factor_index else "-", linewidth=0.8,
                                  label=None if ring_labelled else "rate = 1x and 10x the mean planned rate")
                    ring_labelled = True
        if len(s["time"]):
            map_axes.plot(s["east"] / _KM, s["north"] / _KM, "-", color=colour, linewidth=2.5,
                          label=TRACK_LABEL.format(vehicle=name))
            masking_labelled |= draw_masking(map_axes, s, masking_labelled)
            extent_points.append(np.column_stack([s["east"], s["north"]]) / _KM)
            exposure_axes.plot(s["time"], s["exposure_planar"], "-", color=colour, linewidth=2.0,
                               label=f"{name} flown")
            if track.plan is not None:
                exposure_axes.plot(s["time"], planned_exposure_at(track.plan, s["arc_length"]), "--",
                                   color="black", linewidth=1.0, label=f"{name} planned at the flown arc length")
    draw_looks(map_axes, log, _COLOURS)  # a classification mission's target and looks; nothing otherwise
    curves = _goal_curves(log)  # goal lines and circles (Sec. 8.3); none for goal points
    _frame(map_axes, np.concatenate(extent_points))
    for i, name in enumerate(log.vehicles):
        if name in curves:
            _draw_goal_curve(map_axes, name, curves[name], _COLOURS[i % len(_COLOURS)])
    if terrain_note:
        map_axes.text(0.01, 0.99, terrain_note, transform=map_axes.transAxes, va="top", fontsize="x-small")
    if terrain is None and log.threats and any(t.plan is not None and len(t.plan.candidates) > 1
                                               for t in log.vehicles.values()):
        # the alternatives a global plan beat, over the field they were weighed in
        (x0, x1), (y0, y1) = map_axes.get_xlim(), map_axes.get_ylim()
        image = _exposure_image(map_axes, [t.to_threat() for t in log.threats],
                                np.linspace(x0, x1, _FIELD_POINTS) * _KM, np.linspace(y0, y1, _FIELD_POINTS) * _KM)
        fig.colorbar(image, ax=map_axes, label="log10 exposure rate (per m)", shrink=0.7)
        map_axes.set_xlim(x0, x1)
        map_axes.set_ylim(y0, y1)
    map_axes.set_xlabel("east (km)")
    map_axes.set_ylabel("north (km)")
    map_axes.grid(True, linewidth=0.4, alpha=0.5)
    # Below the map, never over a threat or a track.
    map_axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncols=2, fontsize="small", frameon=False)
    x0, x1 = map_axes.get_xlim()
    length = scale_bar_length(abs(x1 - x0))
    map_axes.add_artist(AnchoredSizeBar(map_axes.transData, length, f"{length:g} km", loc="lower right",
                                        pad=0.5, frameon=True, size_vertical=0.0))
    exposure_axes.set_xlabel("time (s)")
    exposure_axes.set_ylabel("cumulative exposure")
    exposure_axes.grid(True, linewidth=0.4, alpha=0.5)
    if exposure_axes.lines:
        exposure_axes.legend(loc="upper left", fontsize="small")
    fig.suptitle(_title(log), fontsize="medium")
    return fig


def flight_png(log: FlightLog | Path, out: Path) -> Path:
    """Draw :func:`flight_figure` to a PNG file.

    Parameters
    ----------
    log : FlightLog or pathlib.Path
    out : pathlib.Path
        The PNG to write (parent directories are created), through ``<out>.partial``.

    Returns
    -------
    pathlib.Path
        ``out``.

    Raises
    ------
    sim.logs.files.OutputError
        The file could not be written (full disk, I/O error): nothing is left under either name.
    """
    out = Path(out)
    fig = flight_figure(log)  # drawn before the file is opened: a bad log leaves no file at all
    with atomic_output(out) as stream:  # out.partial, renamed when complete
        fig.savefig(stream, format="png")
    return out


def _side_text(homotopy: Any) -> str:
    if homotopy is None:
        return "class unknown"
    left = ",".join(str(i) for i in homotopy.left) or "-"
    right = ",".join(str(i) for i in homotopy.right) or "-"
    return f"left {left} / right {right}"


def _exposure_image(axes: Any, threats: Any, east: np.ndarray, north: np.ndarray) -> Any:
    """``log10`` of the threats' summed exposure rate at the grid nodes (m), as an image in km below the lines."""
    ee, nn = np.meshgrid(east, north)
    with np.errstate(divide="ignore"):
        rate = sum(t.rate(np.stack([ee, nn], axis=-1)) for t in threats)
        field = np.log10(rate)
    finite = field[np.isfinite(field)]
    vmin, vmax = (np.percentile(finite, 2), np.percentile(finite, 99)) if finite.size else (0.0, 1.0)
    return axes.imshow(field, origin="lower", extent=[e / _KM for e in (east[0], east[-1], north[0], north[-1])],
                       cmap="magma_r", vmin=vmin, vmax=vmax, alpha=0.85, interpolation="bilinear", zorder=0)


def candidate_label(vehicle: str, candidate: Any) -> str:
    """Legend label of a logged candidate other than the chosen plan in :func:`flight_figure`."""
    left = ",".join(str(i) for i in candidate.left) or "-"
    right = ",".join(str(i) for i in candidate.right) or "-"
    return f"{vehicle} candidate, left {left} / right {right}: cost {candidate.cost:.4g}"


def _draw_candidates(map_axes: Any, name: str, plan: Any, first_colour: int) -> list[np.ndarray]:
    """A logged global plan's other candidates, thin; returns their paths (km) for the frame."""
    paths = []
    for k, c in enumerate(plan.candidates[1:]):
        path = np.asarray(c.path) / _KM
        map_axes.plot(path[:, 0], path[:, 1], "-", color=_COLOURS[(first_colour + 1 + k) % len(_COLOURS)],
                      linewidth=1.1, zorder=2, label=candidate_label(name, c))
        paths.append(path)
    return paths


def candidates_figure(plan: Any, *, grid_points: int = 241) -> Figure:
    """A plan among its alternatives: the exposure field, every candidate class and the chosen path.

    Parameters
    ----------
    plan : rosefly.guidance.Plan
        A plan; a global plan's ``candidates`` (one per homotopy class) are all drawn.
    grid_points : int
        Nodes per side of the exposure-field image.

    Returns
    -------
    matplotlib.figure.Figure
        One map axes (east/north km, equal axes): ``log10`` of the summed exposure rate as an image
        (``axes.images[0]``, its array the field), the threats numbered by their index, each
        candidate thin and labelled with its class (threats on its left / right) and cost, the
        chosen path thick (labelled :data:`CHOSEN_LABEL`), and the search region's box when the
        planner reports one.
    """
    fig = Figure(figsize=(9.0, 7.5), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots()
    candidates = tuple(plan.candidates) or (plan,)
    points = np.concatenate([np.asarray(c.path) for c in candidates]
                            + [np.array([[t.east, t.north] for t in plan.threats])])
    low, high = points.min(axis=0), points.max(axis=0)
    half = 0.5 * max(float(np.max(high - low)), 1.0) * 1.25
    centre = 0.5 * (low + high)
    east = np.linspace(centre[0] - half, centre[0] + half, grid_points)
    north = np.linspace(centre[1] - half, centre[1] + half, grid_points)
    image = _exposure_image(axes, plan.threats, east, north)
    fig.colorbar(image, ax=axes, label="log10 exposure rate (per m)", shrink=0.8)
    for i, t in enumerate(plan.threats):
        marker, colour = _THREAT_MARKERS.get(t.kind, ("o", "black"))
        axes.plot(t.east / _KM, t.north / _KM, marker=marker, color=colour, markersize=9, linestyle="none",
                  markeredgecolor="white", zorder=5)
        axes.annotate(str(i), (t.east / _KM, t.north / _KM), textcoords="offset points", xytext=(6, 6),
                      fontsize="small", color="black", zorder=6)
    for k, c in enumerate(candidates[1:] if candidates[0].cost == plan.cost else candidates):
        path = np.asarray(c.path) / _KM
        axes.plot(path[:, 0], path[:, 1], "-", color=_COLOURS[(k + 1) % len(_COLOURS)], linewidth=1.3, zorder=3,
                  label=f"{_side_text(c.homotopy)}: cost {c.cost:.4g}" + ("" if c.converged else " (not refined)"))
    path = np.asarray(plan.path) / _KM
    axes.plot(path[:, 0], path[:, 1], "-", color=_COLOURS[0], linewidth=3.0, zorder=4,
              label=CHOSEN_LABEL.format(cost=plan.cost) + f" ({_side_text(plan.homotopy)})")
    axes.plot(path[0, 0], path[0, 1], "o", color="black", markersize=6, zorder=6)
    axes.plot(path[-1, 0], path[-1, 1], "*", color="black", markersize=11, zorder=6)
    region = getattr(plan.solution, "region", None)
    if region is not None:
        box = np.vstack([region.corners(), region.corners()[:1]]) / _KM
        axes.plot(box[:, 0], box[:, 1], ":", color="0.3", linewidth=0.9, label="search region")
    axes.set_xlim(east[0] / _KM, east[-1] / _KM)
    axes.set_ylim(north[0] / _KM, north[-1] / _KM)
    axes.set_aspect("equal", adjustable="box")
    axes.set_xlabel("east (km)")
    axes.set_ylabel("north (km)")
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncols=2, fontsize="small", frameon=False)
    axes.set_title(f"{plan.method}: {len(candidates)} homotopy class(es), length {plan.length / _KM:.3g} km",
                   fontsize="medium")
    return fig


def candidates_png(plan: Any, out: Path) -> Path:
    """Draw :func:`candidates_figure` to a PNG file (through ``<out>.partial``); returns ``out``.

    Raises
    ------
    sim.logs.files.OutputError
        The file could not be written: nothing is left under either name.
    """
    out = Path(out)
    fig = candidates_figure(plan)
    with atomic_output(out) as stream:
        fig.savefig(stream, format="png")
    return out
