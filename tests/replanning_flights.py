"""The three flights the value of re-planning compares, flown for the re-planning tests: (b) the scenario's own
re-planning flight, (a) its take-off plan ignoring what is learnt in flight, (c) the clairvoyant plan."""

from __future__ import annotations

from pathlib import Path

from rosefly.sim.flight import fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.missions import VehicleTask
from rosefly.sim.missions.replanning import clairvoyant_plan, ignoring_plan


def fly_three(scenario, logs: Path, vehicle: str = "c172") -> dict:
    """``{"b" | "a" | "c": (FlightResult, VehicleTrack of vehicle)}``, each log ``<name>.mcap`` in ``logs``."""
    out = {}
    for name, tasks in (("b", None), ("a", (VehicleTask(ignoring_plan(scenario, 0)),)),
                        ("c", (VehicleTask(clairvoyant_plan(scenario, 0)),))):
        result = fly(scenario, logs_dir=logs, log_name=f"{name}.mcap", tasks=tasks)
        out[name] = (result, read_flight_log(result.log_path).vehicles[vehicle])
    return out
