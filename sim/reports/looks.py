"""The looks of a classification mission drawn on a flight picture's map (no Rerun, no JSBSim).

Read from the log alone: the mission (target, look range, footprint) from the scenario text the log
holds, the looks from the logged ``target_range`` column (the look meter's, :mod:`rosefly.sim.classification`):
each fall of the range through ``look_range`` while heading at the target (within 45 deg) is a look.
"""

from __future__ import annotations

import math
import tomllib
from typing import Any

import numpy as np

from ..logs.reader import FlightLog

__all__ = ["flown_looks", "draw_looks"]

_KM = 1000.0


def _mission(log: FlightLog) -> dict[str, Any] | None:
    try:
        table = tomllib.loads(log.scenario_text).get("classification")
    except (tomllib.TOMLDecodeError, AttributeError):
        return None
    return table if isinstance(table, dict) else None


def flown_looks(log: FlightLog, vehicle: str) -> list[tuple[float, float, float, float]]:
    """Looks of one vehicle: (time s, east m, north m, line of sight rad true), interpolated between ticks."""
    mission = _mission(log)
    s = log.vehicles[vehicle].states
    if mission is None or "target_range" not in s or len(s["time"]) < 2:
        return []
    te, tn = float(mission["target"]["east"]), float(mission["target"]["north"])
    d = float(mission["look_range"])
    r = s["target_range"]
    out = []
    for k in np.nonzero((r[:-1] > d) & (r[1:] <= d))[0]:
        f = (r[k] - d) / (r[k] - r[k + 1])
        t, e, n = (float(s[c][k] + f * (s[c][k + 1] - s[c][k])) for c in ("time", "east", "north"))
        los = math.atan2(te - e, tn - n)
        if abs(math.remainder(los - float(s["course"][k]), 2 * math.pi)) < math.radians(45.0):
            out.append((t, e, n, los))
    return out


def draw_looks(axes: Any, log: FlightLog, colours: tuple[str, ...]) -> None:
    """Draw the target, its look circle and every vehicle's looks (footprint and line of sight) on ``axes`` (km)."""
    mission = _mission(log)
    if mission is None:
        return
    te, tn = float(mission["target"]["east"]), float(mission["target"]["north"])
    d, fr = float(mission["look_range"]), float(mission["footprint_radius"])
    nu = d + fr + float(mission.get("run_in", 0.0))
    ang = np.linspace(0.0, 2 * math.pi, 181)
    axes.plot(te / _KM, tn / _KM, "X", color="black", markersize=9, zorder=5, label="target")
    axes.plot((te + nu * np.sin(ang)) / _KM, (tn + nu * np.cos(ang)) / _KM, ":", color="black", linewidth=0.8,
              label="entry circle")
    for i, name in enumerate(log.vehicles):
        colour = colours[i % len(colours)]
        for j, (_, e, n, los) in enumerate(flown_looks(log, name)):
            axes.plot([e / _KM, te / _KM], [n / _KM, tn / _KM], "-", color=colour, linewidth=1.0, zorder=4)
            ce, cn = e + d * math.sin(los), n + d * math.cos(los)
            axes.plot((ce + fr * np.sin(ang)) / _KM, (cn + fr * np.cos(ang)) / _KM, "-", color=colour,
                      linewidth=0.8, alpha=0.7)
            axes.plot(e / _KM, n / _KM, "D", color=colour, markersize=6, zorder=5,
                      label=f"{name} looks (footprint, line of sight)" if j == 0 else None)
