"""A small Monte Carlo campaign of a shipped campaign file, and the statistics of its runs.

Run from any folder: ``python examples/small_campaign.py``; it writes ``campaign/`` there.
"""

from pathlib import Path

import pyarrow.parquet as pq

from rosefly.sim.reports.campaign_stats import metric_stats
from rosefly.sim.runs.campaign import run_campaign

CAMPAIGNS = Path(__file__).resolve().parents[1] / "campaigns"

if __name__ == "__main__":  # a process pool may import this file again
    result = run_campaign(CAMPAIGNS / "radar_symmetric_turbulence.toml", runs=6, seed=7, jobs=2,
                          logs_dir="campaign", report=False, replay=False)
    print(f"{result.scenario}: {result.flown} runs flown, {result.failed} failed, in {result.wall_time:.1f} s")
    table = pq.read_table(result.table).to_pydict()             # one row per vehicle and run
    for metric in ("ratio", "miss_distance"):
        s = metric_stats(metric, table[metric])
        print(f"{metric:14s} n={s.count} P5 {s.percentiles[5]:.4f} P50 {s.percentiles[50]:.4f} "
              f"P95 {s.percentiles[95]:.4f} mean {s.mean:.4f}")
