"""Measure where each supported model trims and flies: writes ``aircraft/envelope_table.py``.

Run ``python -m rosefly.aircraft.measure_envelope`` (960 points; 157 s with 2 jobs on 2 busy cores; ``--models``
and ``--jobs`` narrow or spread it). For every model of :data:`~rosefly.aircraft.models.SUPPORTED_MODELS`
and every point of a grid of altitude and true airspeed inside its sanity box it

1. trims straight and level at the point (``Aircraft.initialise``),
2. flies :data:`SEGMENT` s straight with the inner loops holding altitude and speed,
3. restarts at the point and flies :data:`SEGMENT` s in a turn held at each bank of :data:`BANKS`
   (a commanded turn rate far beyond the limit keeps the bank at the limit),

and records whether it trimmed, the largest bank at which it held (no stall or crash, altitude
within :data:`ALTITUDE_TOLERANCE` of the start over the whole segment, airspeed within
:data:`SPEED_TOLERANCE` of the start over the last half of it), and the worst deviations seen. The
scenario loader (:mod:`rosefly.aircraft.envelope`) accepts only starts inside the measured envelope.

The grid is coarse by design (the run must stay short); the loader interpolates conservatively
between its points (see :func:`rosefly.aircraft.envelope.measured_speed_ranges`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from .aircraft import Aircraft
from .errors import TrimError
from .models import SUPPORTED_MODELS

TABLE_PATH = Path(__file__).with_name("envelope_table.py")
SEGMENT = 30.0
"""Length of each flown segment, s: a few roll and phugoid time constants of the slowest model."""
BANKS = (30.0, 45.0, 60.0)
"""Bank limits flown, deg (the scenario's ``max_bank`` may be up to 60 deg)."""
ALTITUDE_TOLERANCE = 60.0
"""Largest altitude deviation from the start during a held segment, m."""
SPEED_TOLERANCE = 0.05
"""Largest true-airspeed deviation, as a fraction of the start's, over the last half of a segment."""
ALTITUDES = 12
"""Grid altitudes per model (from 100 m to the model's max_altitude)."""
SPEEDS = 20
"""Grid speeds per model (from min_airspeed to max_airspeed)."""
LOWEST_ALTITUDE = 100.0
"""Lowest grid altitude, m: the lowest altitude a scenario accepts."""


def grid(model: str) -> tuple[list[float], list[float]]:
    """The grid altitudes (m) and true airspeeds (m/s) measured for ``model``."""
    spec = SUPPORTED_MODELS[model]
    altitudes = [round(LOWEST_ALTITUDE + (spec.max_altitude - LOWEST_ALTITUDE) * i / (ALTITUDES - 1), 1)
                 for i in range(ALTITUDES)]
    speeds = [round(spec.min_airspeed + (spec.max_airspeed - spec.min_airspeed) * i / (SPEEDS - 1), 2)
              for i in range(SPEEDS)]
    return altitudes, speeds


def _fly(aircraft: Aircraft, altitude: float, airspeed: float, bank_deg: float | None) -> dict:
    """Trim at the point and fly one segment; ``bank_deg`` None is straight. Returns the outcome."""
    max_bank = math.radians(bank_deg if bank_deg is not None else 30.0)
    aircraft.initialise(0.0, 0.0, altitude, airspeed, 0.0, max_bank=max_bank)
    turn_rate = 0.0 if bank_deg is None else 10.0 * aircraft.limits.max_turn_rate
    steps = max(1, round(0.5 / aircraft.dt))  # check every 0.5 s
    altitude_error = speed_error = 0.0
    elapsed = 0.0
    while elapsed < SEGMENT:
        aircraft.step(turn_rate, altitude, airspeed, steps)
        elapsed += steps * aircraft.dt
        state = aircraft.state
        if state.failed:
            return {"held": False, "why": state.failed, "time": round(elapsed, 1)}
        altitude_error = max(altitude_error, abs(state.altitude - altitude))
        if elapsed >= SEGMENT / 2:
            speed_error = max(speed_error, abs(state.airspeed - airspeed) / airspeed)
    held = altitude_error <= ALTITUDE_TOLERANCE and speed_error <= SPEED_TOLERANCE
    return {"held": held, "altitude_error": round(altitude_error, 1), "speed_error": round(speed_error, 4)}


def measure_point(model: str, altitude: float, airspeed: float) -> dict:
    """Trim and fly one grid point of ``model``; the table entry of the point."""
    with tempfile.TemporaryDirectory(prefix="rosefly-envelope-") as work, Aircraft(model, 0.0, 0.0, work) as aircraft:
        entry: dict = {"altitude": altitude, "airspeed": airspeed}
        try:
            straight = _fly(aircraft, altitude, airspeed, None)
        except (TrimError, ValueError) as error:  # ValueError: outside the sanity box (e.g. below the stall speed)
            entry.update(trims=False, max_bank=0.0, why=str(error))
            return entry
        entry.update(trims=True, straight=straight, max_bank=0.0)
        if not straight["held"]:
            return entry
        turns = {}
        for bank in BANKS:
            try:
                turns[f"{bank:g}"] = outcome = _fly(aircraft, altitude, airspeed, bank)
            except (TrimError, ValueError) as error:
                turns[f"{bank:g}"] = outcome = {"held": False, "why": str(error)}
            if not outcome["held"]:
                break
            entry["max_bank"] = bank
        entry["turns"] = turns
        return entry


def _measure(args: tuple[str, float, float]) -> dict:
    return measure_point(*args)


def capability(entry: dict) -> float:
    """The table's value of a measured point: the largest bank held (deg), 0 for straight flight
    only, -1 when it trims but does not hold straight flight, -2 when it does not trim."""
    if not entry["trims"]:
        return -2.0
    if not entry["straight"]["held"]:
        return -1.0
    return entry["max_bank"]


def build_table(models: list[str], points: list[tuple[str, float, float]], entries: list[dict]) -> dict:
    """The envelope table (see :mod:`rosefly.aircraft.envelope_table`) of the measured points."""
    table: dict = {
        "about": "Measured by aircraft/measure_envelope.py; see its docstring for the method.",
        "segment_s": SEGMENT, "banks_deg": list(BANKS), "altitude_tolerance_m": ALTITUDE_TOLERANCE,
        "speed_tolerance": SPEED_TOLERANCE, "models": {}}
    for model in models:
        altitudes, speeds = grid(model)
        by_point = {(a, v): e for (m, a, v), e in zip(points, entries) if m == model}
        table["models"][model] = {
            "altitudes": altitudes, "airspeeds": speeds,
            "max_bank": [[capability(by_point[a, v]) for v in speeds] for a in altitudes]}
    return table


def write_table(table: dict, output: Path) -> None:
    """Write ``table`` as the Python data module ``output`` (a temporary name, then renamed)."""
    lines = ['"""The measured envelope of the supported models: generated by aircraft/measure_envelope.py, do not edit.',
             "",
             "``TABLE['models'][model]['max_bank'][i][j]`` is what the model did at ``altitudes[i]`` (m above sea",
             "level) and ``airspeeds[j]`` (m/s true): the largest bank of ``banks_deg`` at which it held a level",
             "turn for ``segment_s`` (deg), 0 if it held straight flight only, -1 if it trimmed but did not hold",
             "straight flight, -2 if it did not trim.",
             '"""', "", "TABLE = {"]
    for key in ("about", "segment_s", "banks_deg", "altitude_tolerance_m", "speed_tolerance"):
        lines.append(f"    {key!r}: {table[key]!r},")
    lines.append("    'models': {")
    for model, entry in table["models"].items():
        lines.append(f"        {model!r}: {{")
        lines.append(f"            'altitudes': {entry['altitudes']!r},")
        lines.append(f"            'airspeeds': {entry['airspeeds']!r},")
        lines.append("            'max_bank': [")
        lines.extend(f"                {row!r},  # {a:g} m" for row, a in zip(entry["max_bank"], entry["altitudes"]))
        lines.append("            ],")
        lines.append("        },")
    lines += ["    },", "}", ""]
    partial = output.with_name(output.name + ".partial")
    partial.write_text("\n".join(lines))
    partial.replace(output)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="*", default=sorted(SUPPORTED_MODELS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("-o", "--output", type=Path, default=TABLE_PATH)
    parser.add_argument("--details", type=Path, help="also write every point's measurements to this JSON file")
    args = parser.parse_args(argv)
    started = time.monotonic()
    points = [(model, a, v) for model in args.models for a in grid(model)[0] for v in grid(model)[1]]
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        entries = list(pool.map(_measure, points, chunksize=4))
    write_table(build_table(args.models, points, entries), args.output)
    if args.details:
        args.details.write_text(json.dumps(entries, indent=1) + "\n")
    print(f"wrote {args.output} ({len(points)} points, {time.monotonic() - started:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
