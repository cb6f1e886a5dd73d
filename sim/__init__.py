"""The flight testbed: scenarios, the closed loop, exposure metering, logs, batches and replay.

The only package that touches files. Typical use::

    from rosefly.sim import fly, load_scenario
    result = fly(load_scenario("scenarios/radar_symmetric.toml"), logs_dir="logs")
    for v in result.vehicles:
        print(v.name, v.status, v.realised_planar / v.planned_cost)
"""

from .runs.batch import BatchResult, ScenarioOutcome, run_batch
from .flight import FlightResult, VehicleReport, fly, plan_scenario
from .logs.flight_log import FlightLog, FlightLogError, FlightLogWriter, read_flight_log
from .scenario import Scenario, ScenarioError, find_scenarios, load_scenario, parse_scenario, plan_vehicle

__all__ = [
    "Scenario", "ScenarioError", "load_scenario", "parse_scenario", "find_scenarios", "plan_vehicle",
    "fly", "plan_scenario", "FlightResult", "VehicleReport",
    "FlightLog", "FlightLogWriter", "FlightLogError", "read_flight_log",
    "run_batch", "BatchResult", "ScenarioOutcome",
]
