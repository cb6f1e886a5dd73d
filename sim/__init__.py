"""The flight testbed: scenarios, the closed loop and its meters, logs, batches and reports.

The only package that touches files. The closed loop sits at the top (``scenario``, ``flight``,
``meters``, ``exposure_meter``); the file formats in ``logs/`` (MCAP schema, writer, reader; the
run summary), runs of many flights in ``runs/`` and what runs leave for people in ``reports/``;
``cli`` is the command line. Typical use::

    from rosefly.sim import fly, load_scenario
    result = fly(load_scenario("scenarios/radar_symmetric.toml"), logs_dir="logs")
    for v in result.vehicles:
        print(v.name, v.status, v.realised_planar / v.planned_cost)

The names below are imported on first use, so that importing the package (the command line
does, for every command) loads neither JSBSim nor the log libraries.
"""

from __future__ import annotations

import importlib
from typing import Any

# Exported name -> the module (below this package) that defines it.
_EXPORTS = {
    "Scenario": "scenario", "ScenarioError": "scenario", "load_scenario": "scenario", "parse_scenario": "scenario",
    "find_scenarios": "scenario", "plan_vehicle": "missions", "plan_scenario": "missions", "VehicleTask": "missions",
    "Schedule": "missions", "register_mission": "missions",
    "fly": "flight", "FlightResult": "flight", "VehicleReport": "flight",
    "Meter": "meters", "MeterContext": "meters", "Sample": "meters", "SampleBlock": "meters", "register_meter": "meters",
    "unregister_meter": "meters",
    "FlightLog": "logs.reader", "read_flight_log": "logs.reader", "FlightLogWriter": "logs.writer",
    "FlightLogError": "logs.schema",
    "VehicleRecord": "logs.summary", "ScenarioRecord": "logs.summary", "RunSummary": "logs.summary",
    "read_summary": "logs.summary",
    "run_batch": "runs.batch", "BatchResult": "runs.batch",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Import an exported name's module on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
