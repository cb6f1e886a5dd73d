"""Benchmark: the whole closed loop (guidance, inner loops, exposure metering, MCAP logging)
against a bare ``fdm.run()`` loop on the same model and time step, and a batch on all cores
against one.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.bench_aircraft import bare_rate
from rosefly.sim.runs.batch import run_batch
from rosefly.sim.flight import fly
from rosefly.sim.scenario import load_scenario

__all__ = ["main"]

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "passive_90.toml"  # c172x, dt 1/120, 427 s
TARGET_RATIO = 0.8


def _interleaved_rates(folder: Path, pairs: int = 9) -> dict[str, float]:
    """Bare and closed-loop step rates measured in alternation (machine load hits both alike).

    Rates in CPU time (``time.process_time``), which other tenants of a shared machine do not
    inflate, and in wall time. Returns the best of each, the median of the per-pair CPU-time
    ratios and the flight time (s).
    """
    scenario = load_scenario(SCENARIO)
    bare, bare_wall, loop, loop_wall, call, ratios, sim_time = [], [], [], [], [], [], 0.0
    for i in range(pairs):
        bare.append(bare_rate(folder, repeats=1, clock=time.process_time))
        bare_wall.append(bare_rate(folder, repeats=1))
        start = time.perf_counter()
        result = fly(scenario, logs_dir=folder, log_name=f"bench-{i}.mcap")
        wall = time.perf_counter() - start
        sim_time = result.vehicles[0].flight_time
        loop.append(result.fdm_steps / result.loop_cpu_seconds)
        loop_wall.append(result.fdm_steps / result.loop_seconds)
        call.append(result.fdm_steps / wall)
        ratios.append(loop[-1] / bare[-1])
    return {"bare": max(bare), "loop": max(loop), "bare_wall": max(bare_wall), "loop_wall": max(loop_wall),
            "call": max(call), "median_ratio": statistics.median(ratios), "sim_time": sim_time}


def main() -> None:
    """Print the measurements against the targets."""
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-flight-") as folder:
        folder = Path(folder)
        m = _interleaved_rates(folder)
        scenarios = str(SCENARIO.parent)
        t1 = run_batch([scenarios], jobs=1, logs_dir=folder / "one", pictures=False, progress=None).wall_time
        cores = os.cpu_count() or 1
        tn = run_batch([scenarios], jobs=cores, logs_dir=folder / "all", pictures=False, progress=None).wall_time
    bare, closed = m["bare"], m["loop"]
    print(f"flight ({SCENARIO.name}: c172x, dt 1/120 s, {m['sim_time']:.0f} s of flight; 9 bare/closed pairs "
          "run in alternation; rates in CPU time, wall time in brackets):")
    print(f"  bare fdm.run(), best                  {bare:10.0f} steps/s  ({m['bare_wall']:.0f})")
    print(f"  closed loop (guidance, inner loops, exposure meter, MCAP log at {RATE:g} Hz), best")
    print(f"                                        {closed:10.0f} steps/s  ({m['loop_wall']:.0f}; "
          f"{closed * SCENARIO_DT:.0f} x real time)")
    print(f"  ratio closed loop/bare: of the bests  {closed / bare:10.3f}, median of pairs {m['median_ratio']:.3f}"
          f"   target >= {TARGET_RATIO}   (wall time: {m['loop_wall'] / m['bare_wall']:.3f})")
    print("  whole sim.fly call (planning, loading, trim, log closing too), best, wall time")
    print(f"                                        {m['call']:10.0f} steps/s, ratio {m['call'] / m['bare_wall']:.3f}")
    print(f"batch of {scenarios}: 1 process {t1:.2f} s, {cores} processes {tn:.2f} s, speed-up {t1 / tn:.2f}")


SCENARIO_DT = 1.0 / 120.0
RATE = load_scenario(SCENARIO).run.guidance_rate  # Hz

if __name__ == "__main__":
    main()
