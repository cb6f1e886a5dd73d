"""Scenario files: a TOML scenario decoded into typed structs, checked, and given as frozen dataclasses in SI units.

A scenario names the threats, the vehicles (each with a start, a goal, flight conditions and
planner options), the wind, the run options and at most one mission (a ``[rendezvous]`` or
``[classification]`` table, or a registered one: :mod:`rosefly.sim.missions`). Four modules, one
concept each:

* :mod:`~rosefly.sim.scenario.model`: what a loaded scenario is (:class:`Scenario`, SI units, radians);
* :mod:`~rosefly.sim.scenario.file_format`: the file format, declared once as msgspec structs
  (``scenarios/scenario.schema.json`` is exported from them, ``scenarios/FORMAT.md`` documents them);
* :mod:`~rosefly.sim.scenario.checks`: the checks that span several fields, the aircraft's envelope
  and the well-posedness of each planning problem;
* :mod:`~rosefly.sim.scenario.loading`: :func:`load_scenario`, :func:`parse_scenario`,
  :func:`find_scenarios`.

Every error is a :class:`ScenarioError` whose message names the file, the field and what is allowed.
Plan a loaded scenario with :func:`rosefly.sim.missions.plan_scenario`.

The names below are imported on first use (PEP 562): the missions import the model, and the file
format imports the missions' tables, so importing the package must not load the format.
"""

from __future__ import annotations

from ..lazy_exports import lazy_exports

_EXPORTS = {
    "ScenarioError": "model", "PlanOptions": "model", "VehicleSpec": "model", "Wind": "model",
    "RunOptions": "model", "Scenario": "model", "MissionSpec": "model",
    "ScenarioFile": "file_format", "GUIDANCE_LAWS": "file_format", "THREAT_KINDS": "file_format",
    "OPEN_LOOP_LAWS": "checks", "POLYLINE_PLANNERS": "checks", "MIN_GUIDANCE_TICKS_PER_QUARTER_TURN": "checks",
    "load_scenario": "loading", "parse_scenario": "loading", "find_scenarios": "loading",
}

__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
