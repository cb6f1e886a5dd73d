"""Fly a shipped scenario on JSBSim, then read the result and the log back.

Run from any folder: ``python examples/fly_and_read.py``; it writes ``logs/`` there (the MCAP log and
the flight's picture, as ``rosefly fly`` draws it).
"""

from pathlib import Path

import numpy as np

from rosefly.sim import fly, load_scenario
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.reports.pictures import flight_png

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

result = fly(load_scenario(SCENARIOS / "radar_symmetric.toml"), logs_dir="logs")
v = result.vehicles[0]
print(f"{v.name}: {v.status}, planned {v.planned_cost:.4e}, realised {v.realised_planar:.4e}, "
      f"ratio {v.ratio:.4f}, miss {v.miss_distance:.1f} m")

log = read_flight_log(result.log_path)                          # every state the flight logged
states = log.vehicles[v.name].states
print(f"log {result.log_path.name}: {len(states['east'])} states, largest bank "
      f"{np.degrees(np.max(np.abs(states['bank']))):.1f} deg, last logged exposure {states['exposure_planar'][-1]:.4e}")
assert np.isclose(states["exposure_planar"][-1], v.realised_planar, rtol=1e-9, atol=0.0)  # the log holds the result
print("picture:", flight_png(result.log_path, Path("logs") / "radar_symmetric.png"))  # plan, track, exposure field
