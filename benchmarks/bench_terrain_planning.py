"""Benchmark: the terrain-aware global plan of the shipped example (scenarios/terrain_jacksboro_aware.toml).

Three variants, interleaved round by round, CPU time (``time.process_time``):

* **aware, cold**: ``plan_scenario`` of the aware file with the masking rasters' cache cleared, so the
  plan pays for its raster (one radial sweep of the 426 x 402 sample DEM per radar) -- what
  ``rosefly plan`` costs in a fresh process; the target: under 5 s (issue 24);
* **aware, warm**: the same with the raster cached (a campaign's runs, a batch planning one file twice);
* **reference**: ``plan_scenario`` of the blind twin (the constrained planner around the same radar), the
  yardstick the ratios are measured against in this run.

The terrain is loaded once before the rounds (its resampling is the scenario loader's, cached per
process). ``python -m benchmarks terrain_planning`` runs it; ``ROSEFLY_BENCH_ROUNDS`` sets the rounds (5).
"""

from __future__ import annotations

import os
import statistics
from pathlib import Path

from benchmarks.timing import cpu_of, median_interval

__all__ = ["main", "plan_times"]

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
TARGET = 5.0  # s of CPU for the aware plan, raster included (issue 24)


def plan_times(rounds: int) -> dict[str, list[float]]:
    """CPU seconds of each variant, round by round (interleaved)."""
    from rosefly.guidance import masking
    from rosefly.sim.missions import plan_scenario
    from rosefly.sim.scenario import load_scenario

    aware = load_scenario(SCENARIOS / "terrain_jacksboro_aware.toml")
    blind = load_scenario(SCENARIOS / "terrain_jacksboro_blind.toml")
    times: dict[str, list[float]] = {"cold": [], "warm": [], "reference": []}
    for _ in range(rounds):
        masking._rasters.cache_clear()
        t, (task,) = cpu_of(lambda: plan_scenario(aware))
        assert task.plan.method == "global"
        times["cold"].append(t)
        times["warm"].append(cpu_of(lambda: plan_scenario(aware))[0])
        times["reference"].append(cpu_of(lambda: plan_scenario(blind))[0])
    return times


def main() -> None:
    rounds = int(os.environ.get("ROSEFLY_BENCH_ROUNDS", "5"))
    times = plan_times(rounds)
    cold, warm, ref = (statistics.median(times[k]) for k in ("cold", "warm", "reference"))
    ratios = [c / r for c, r in zip(times["cold"], times["reference"])]
    print(f"terrain-aware global plan of terrain_jacksboro_aware ({rounds} interleaved rounds, CPU s, medians)")
    print(f"  aware, cold (raster made): {cold:.3f} s   target {TARGET:g} s: {cold / TARGET:.2f} of it")
    print(f"  aware, warm (raster cached): {warm:.3f} s   raster's share {max(cold - warm, 0.0):.3f} s")
    print(f"  reference, the blind twin's constrained plan: {ref:.3f} s")
    interval = median_interval(ratios)
    spread = "" if interval is None else f" (95% interval {interval[0]:.1f}-{interval[1]:.1f})"
    print(f"  cold / reference: median {statistics.median(ratios):.1f}{spread}")


if __name__ == "__main__":
    main()
