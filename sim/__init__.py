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

from .lazy_exports import lazy_exports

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

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
