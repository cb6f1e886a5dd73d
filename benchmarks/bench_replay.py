"""Benchmark: replaying a 600 s flight (10 Hz, 6000 states per vehicle) into a Rerun recording.

The log is synthetic but complete: a closed-form radar plan flown exactly at 90 m/s for 600 s,
written with the real :class:`rosefly.sim.logs.writer.FlightLogWriter`. Timed separately: reading the MCAP
log, writing the .rrd from the read log, and the whole :func:`rosefly.sim.replay.replay` (target < 2 s).
Also timed: the flight PNG of the same log.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
from benchmarks.timing import best_time

__all__ = ["main", "measure", "write_benchmark_log"]

_FLIGHT_TIME = 600.0  # s
_RATE = 10.0  # Hz
_SPEED = 90.0  # m/s
_REPEATS = 3
_TARGET = 2.0  # s for the whole replay


def write_benchmark_log(path: Path, flight_time: float = _FLIGHT_TIME, rate: float = _RATE) -> int:
    """Write a one-vehicle log of ``flight_time`` s at ``rate`` Hz; returns the number of states."""
    from rosefly import guidance
    from rosefly.sim.logs.schema import STATE_FIELDS
    from rosefly.sim.logs.writer import FlightLogWriter

    radar = guidance.Radar(0.0, 0.0)
    length = _SPEED * flight_time
    # Rf = Ro at 30 deg: choose Ro so that the closed-form optimum is about `length` long.
    unit = guidance.single_threat(1.0, 1.0, math.radians(30.0)).length
    r0 = length / unit
    p = guidance.plan((0.0, r0), (r0 * math.sin(math.radians(30.0)), r0 * math.cos(math.radians(30.0))), [radar])
    steps = int(round(flight_time * rate)) + 1
    t = np.arange(steps) / rate
    s = np.minimum(t * _SPEED, p.length)
    xy = p.point_at(s)
    course = np.interp(s, p.arc_length, np.unwrap(p.course))
    exposure = guidance.cumulative_exposure(xy, [radar])
    ones = np.ones(steps)
    columns = {"time": t, "east": xy[:, 0], "north": xy[:, 1], "up": 2500.0 * ones, "latitude": 39.8 * ones,
               "longitude": -84.0 * ones, "course": course, "course_command": course, "course_rate_command": 0 * ones,
               "heading": course, "bank": 0.1 * ones, "pitch": 0.05 * ones, "airspeed": _SPEED * ones,
               "ground_speed": _SPEED * ones, "vertical_speed": 0 * ones, "exposure_rate": radar.rate(xy),
               "exposure_planar": exposure, "exposure_slant": exposure, "arc_length": s}
    rows = np.column_stack([columns[name] for name in STATE_FIELDS])
    with FlightLogWriter(path, scenario_name="bench_replay", scenario_file=None,
                         scenario_text='name = "bench_replay"\n', metadata={}) as log:
        log.log_threats([radar])
        log.log_plan("uav1", p)
        for row in rows:
            log.log_state("uav1", row.tolist())
        log.set_status("uav1", "arrived")
    return steps


def measure() -> dict[str, float]:
    """Best-of-three times, s: read the log, write the .rrd, whole replay, flight PNG; and the sizes."""
    from rosefly.sim.logs.reader import read_flight_log
    from rosefly.sim.reports.pictures import flight_png
    from rosefly.sim.reports.replay import replay, write_recording

    with tempfile.TemporaryDirectory(prefix="rosefly-bench-replay-") as folder:
        log_path = Path(folder) / "bench.mcap"
        steps = write_benchmark_log(log_path)
        log = read_flight_log(log_path)
        read = best_time(lambda: read_flight_log(log_path))
        write = best_time(lambda: write_recording(log, Path(folder) / "write.rrd"))
        whole = best_time(lambda: replay(log_path))
        picture = best_time(lambda: flight_png(log, Path(folder) / "bench.png"))
        return {"states": float(steps), "read_s": read, "write_rrd_s": write, "replay_s": whole,
                "flight_png_s": picture, "mcap_bytes": float(log_path.stat().st_size),
                "rrd_bytes": float(log_path.with_suffix(".rrd").stat().st_size)}


def main() -> None:
    """Print the measurements."""
    m = measure()
    print(f"replay ({_FLIGHT_TIME:.0f} s flight at {_RATE:.0f} Hz, {m['states']:.0f} states, best of {_REPEATS}):")
    print(f"  read MCAP log          {m['read_s']:8.3f} s  ({m['mcap_bytes'] / 1e6:.2f} MB)")
    print(f"  write Rerun recording  {m['write_rrd_s']:8.3f} s  ({m['rrd_bytes'] / 1e6:.2f} MB)")
    print(f"  replay() in total      {m['replay_s']:8.3f} s  (target < {_TARGET:.0f} s)")
    print(f"  flight_png()           {m['flight_png_s']:8.3f} s")


if __name__ == "__main__":
    main()
