"""Benchmark: the whole closed loop (guidance, the holds inside JSBSim, meters, full MCAP logging)
against a bare ``fdm.run()`` loop on the stock model with the same time step, for a closed-form
plan and for a polyline plan; and a batch on all cores against one.

``python -m benchmarks flight`` runs it; ``python -m benchmarks.bench_flight --pairs N`` sets the
number of interleaved pairs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.bench_aircraft import bare_rate
from benchmarks.timing import median_interval
from rosefly.sim.flight import fly
from rosefly.sim.runs.batch import run_batch
from rosefly.sim.scenario import load_scenario

__all__ = ["main", "interleaved_rates"]

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
# c172x at dt 1/120 s both, as the bare loop: a closed-form plan (427 s of flight) and a polyline
# (the length-constrained optimum, 6941 segments, 331 s)
PLANS = {"closed form": "passive_90", "polyline": "radar_exact_length"}
TARGET_RATIO = 0.88  # issue 21 (issue 13's findings accepted)
PAIRS = 15  # the median ratio's distribution-free interval (benchmarks.timing) is then the 4th to 12th
# pair, 96.5 % (6 pairs are the fewest with a 95 % interval, the 1st to 6th: too wide on this machine)


def interleaved_rates(scenario_name: str, folder: Path, pairs: int = PAIRS) -> dict[str, float]:
    """Bare and closed-loop step rates measured in alternation (machine load hits both alike).

    Rates in CPU time (``time.process_time``), which other tenants of a shared machine do not
    inflate, and in wall time; each flight against the mean of the bare rates measured just before
    and just after it. Returns the best of each, the median of the per-pair CPU-time
    ratios, the flight time (s) and the loop's CPU time per guidance tick beyond the bare steps (us).
    """
    scenario = load_scenario(SCENARIO_DIR / f"{scenario_name}.toml")
    bare, bare_wall, loop, loop_wall, ratios, extra, sim_time = [], [], [], [], [], [], 0.0
    unlogged_ratios, log_cost, call_saving = [], [], []
    per_tick = scenario.run.steps_per_guidance

    def bare_now() -> float:
        bare.append(bare_rate(folder, repeats=1, clock=time.process_time))
        return bare[-1]

    for i in range(pairs):
        bare_wall.append(bare_rate(folder, repeats=1))
        # the flight with its log, and the same flight without one (what a campaign flies for the
        # runs it keeps no log of), in alternating order: what the logging costs, pair by pair; each
        # flight's reference is the bare rate measured just before and just after it (their mean),
        # so that a machine whose speed drifts over the seconds of a pair slows both alike
        flown, before = {}, bare_now()
        for logged in ((True, False) if i % 2 == 0 else (False, True)):
            start = time.process_time()
            result = fly(scenario, logs_dir=folder, log_name=f"bench-{scenario_name}-{i}.mcap", log=logged)
            if not result.ok:
                raise RuntimeError(f"benchmark flight {scenario_name} did not arrive: {result.vehicles}")
            after = bare_now()
            flown[logged] = (result, time.process_time() - start, 0.5 * (before + after))
            before = after
        (result, call, reference), (quiet, quiet_call, quiet_reference) = flown[True], flown[False]
        sim_time = result.vehicles[0].flight_time
        loop.append(result.fdm_steps / result.loop_cpu_seconds)
        loop_wall.append(result.fdm_steps / result.loop_seconds)
        ratios.append(loop[-1] / reference)
        extra.append(per_tick * (1.0 / loop[-1] - 1.0 / reference) * 1e6)
        unlogged = quiet.fdm_steps / quiet.loop_cpu_seconds
        unlogged_ratios.append(unlogged / quiet_reference)
        log_cost.append(per_tick * (1.0 / loop[-1] - 1.0 / unlogged) * 1e6)
        call_saving.append(1.0 - quiet_call / call)
    return {"bare": max(bare), "loop": max(loop), "bare_wall": max(bare_wall), "loop_wall": max(loop_wall),
            "median_ratio": statistics.median(ratios), "ratios": ratios, "sim_time": sim_time,
            "extra_us": statistics.median(extra), "unlogged_ratio": statistics.median(unlogged_ratios),
            "log_cost_us": statistics.median(log_cost), "call_saving": statistics.median(call_saving)}


def main(pairs: int = PAIRS, batch: bool = True) -> None:
    """Print the measurements against the targets."""
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-flight-") as folder:
        folder = Path(folder)
        print(f"closed loop against bare fdm.run() (c172x, dt 1/120 s, {pairs} bare/closed pairs run in alternation; "
              "rates in CPU time, wall time in brackets; full MCAP logging):")
        for kind, name in PLANS.items():
            m = interleaved_rates(name, folder, pairs)
            print(f"  {kind} plan ({name}, {m['sim_time']:.0f} s of flight at "
                  f"{load_scenario(SCENARIO_DIR / f'{name}.toml').run.guidance_rate:g} Hz):")
            print(f"    bare fdm.run(), best        {m['bare']:10.0f} steps/s  ({m['bare_wall']:.0f})")
            print(f"    closed loop, best           {m['loop']:10.0f} steps/s  ({m['loop_wall']:.0f}; "
                  f"{m['loop'] / 120.0:.0f} x real time)")
            interval = median_interval(m["ratios"])
            trust = "too few pairs for a 95 % interval" if interval is None else (
                f"{100 * interval[2]:.1f} % interval of the median {interval[0]:.3f}-{interval[1]:.3f}")
            print(f"    ratio closed loop / bare: median of pairs {m['median_ratio']:.3f} ({trust}; "
                  f"pairs {min(m['ratios']):.3f}-{max(m['ratios']):.3f}), of the bests {m['loop'] / m['bare']:.3f}"
                  f"   target >= {TARGET_RATIO}")
            print(f"    the loop's own CPU time per guidance tick (median) {m['extra_us']:.1f} us")
            print(f"    the same flight without a log: ratio {m['unlogged_ratio']:.3f}; the log costs "
                  f"{m['log_cost_us']:.1f} us a tick, and {100 * m['call_saving']:.1f} % of the whole fly() call "
                  "(set-up and close included; medians of the pairs)")
        if batch:
            t1 = run_batch([str(SCENARIO_DIR)], jobs=1, logs_dir=folder / "one", pictures=False,
                           progress=None).wall_time
            cores = os.cpu_count() or 1
            tn = run_batch([str(SCENARIO_DIR)], jobs=cores, logs_dir=folder / "all", pictures=False,
                           progress=None).wall_time
            print(f"batch of {SCENARIO_DIR}: 1 process {t1:.2f} s, {cores} processes {tn:.2f} s, "
                  f"speed-up {t1 / tn:.2f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS)
    parser.add_argument("--no-batch", action="store_true")
    args = parser.parse_args()
    main(args.pairs, batch=not args.no_batch)
