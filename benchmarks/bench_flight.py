"""Benchmark: the whole closed loop (guidance, inner loops, exposure metering, MCAP logging)
against a bare ``fdm.run()`` loop on the same model and time step, and a batch on all cores
against one.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from benchmarks.bench_aircraft import _bare_rate
from sim.batch import run_batch
from sim.flight import fly
from sim.scenario import load_scenario

__all__ = ["main"]

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "passive_90.toml"  # c172x, dt 1/120, 427 s
TARGET_RATIO = 0.8


def _flight_rates(folder: Path, repeats: int = 3) -> tuple[float, float, float]:
    """Best FDM steps per second of sim.fly's closed loop and of the whole call, and the flight time (s)."""
    scenario = load_scenario(SCENARIO)
    best_loop, best_call, sim_time = 0.0, 0.0, 0.0
    for i in range(repeats):
        start = time.perf_counter()
        result = fly(scenario, logs_dir=folder, log_name=f"bench-{i}.mcap")
        wall = time.perf_counter() - start
        sim_time = result.vehicles[0].flight_time
        best_loop = max(best_loop, result.fdm_steps / result.loop_seconds)
        best_call = max(best_call, result.fdm_steps / wall)
    return best_loop, best_call, sim_time


def main() -> None:
    """Print the measurements against the targets."""
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-flight-") as folder:
        folder = Path(folder)
        bare = _bare_rate(folder)
        closed, whole, sim_time = _flight_rates(folder)
        scenarios = str(SCENARIO.parent)
        t1 = run_batch([scenarios], jobs=1, logs_dir=folder / "one", pictures=False, progress=None).wall_time
        cores = os.cpu_count() or 1
        tn = run_batch([scenarios], jobs=cores, logs_dir=folder / "all", pictures=False, progress=None).wall_time
    print(f"flight ({SCENARIO.name}: c172x, dt 1/120 s, {sim_time:.0f} s of flight, best of 3):")
    print(f"  bare fdm.run()                        {bare:10.0f} steps/s")
    print(f"  closed loop (guidance, inner loops, exposure meter, MCAP log at {RATE:g} Hz)")
    print(f"                                        {closed:10.0f} steps/s ({closed * SCENARIO_DT:.0f} x real time)")
    print(f"  ratio closed loop/bare                {closed / bare:10.3f}   target >= {TARGET_RATIO}")
    print("  whole sim.fly call (planning, loading, trim, log closing too)")
    print(f"                                        {whole:10.0f} steps/s, ratio {whole / bare:.3f}")
    print(f"batch of {scenarios}: 1 process {t1:.2f} s, {cores} processes {tn:.2f} s, speed-up {t1 / tn:.2f}")


SCENARIO_DT = 1.0 / 120.0
RATE = load_scenario(SCENARIO).run.guidance_rate  # Hz

if __name__ == "__main__":
    main()
