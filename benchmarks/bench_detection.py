"""Benchmark: what the detection meter (RCS from JSBSim's attitude at every tick, Pd at every scan) adds
to a flight's loop, per guidance tick and radar, against the bare ``fdm.run()`` reference.

Two measurements, in alternation with the bare rate:

* the meter alone: the blocks of ticks of a real ``radar_detection`` flight (recorded by a meter of this
  benchmark's that keeps what it is given) measured again by a fresh DetectionMeter, CPU time per tick
  and radar; the target: at most 2 us (issue 23);
* the whole flight with and without the meter: ``radar_detection`` and the same file without its
  ``detection`` and ``signature`` lines (the same plan and track), unlogged; the difference is the
  meter's share of the loop, but the loop's own scatter on a shared machine (tens of us a tick) hides
  a difference this small, so it is printed for scale, not compared with the target.

``python -m benchmarks detection`` runs it; ``python -m benchmarks.bench_detection --pairs N`` sets the pairs.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.bench_aircraft import bare_rate
from benchmarks.timing import median_interval
from rosefly.sim.flight import fly, meter_context
from rosefly.sim.meters import DetectionMeter, register_meter, unregister_meter
from rosefly.sim.missions import plan_scenario
from rosefly.sim.scenario import load_scenario, parse_scenario

__all__ = ["main", "meter_cost"]

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "radar_detection.toml"
TARGET_US = 2.0  # us of CPU per guidance tick per radar (issue 23)
PAIRS = 9


def meter_cost(folder: Path, pairs: int = PAIRS) -> dict[str, object]:
    """The loop's CPU time per tick with the meter less without it (us), pair by pair, and the bare step's."""
    with_meter = load_scenario(SCENARIO)
    text = SCENARIO.read_text(encoding="utf-8")
    plain = parse_scenario("\n".join(line for line in text.splitlines()
                                     if not line.startswith(("detection", "signature"))), source="plain")
    radars = sum(1 for t in with_meter.threats if t.kind == "radar")
    steps = with_meter.run.steps_per_guidance
    extra, bare_us, ticks = [], [], 0
    for i in range(pairs):
        per_tick = {}
        for name in (("meter", "plain") if i % 2 == 0 else ("plain", "meter")):
            scenario = with_meter if name == "meter" else plain
            result = fly(scenario, logs_dir=folder, log=False)
            if not result.ok:
                raise RuntimeError(f"benchmark flight {scenario.name} did not arrive: {result.vehicles}")
            ticks = result.fdm_steps // steps
            per_tick[name] = result.loop_cpu_seconds / ticks * 1e6
            bare_us.append(steps / bare_rate(folder, repeats=1, clock=time.process_time) * 1e6)
        extra.append((per_tick["meter"] - per_tick["plain"]) / radars)
    return {"extra": extra, "bare_us": statistics.median(bare_us), "ticks": ticks, "radars": radars}


class _Recorder:
    """A meter that keeps the blocks it is given (to measure another meter on them afterwards)."""

    columns: tuple[str, ...] = ()
    blocks: list = []

    def __init__(self, context) -> None:
        self.context = context
        _Recorder.blocks = []

    def measure(self, block):
        _Recorder.blocks.append(block)
        return {}

    def report(self) -> dict[str, float]:
        return {}


def meter_alone(folder: Path, repeats: int = PAIRS) -> dict[str, object]:
    """The DetectionMeter's CPU time per tick and radar on a real flight's blocks (us), each repeat
    against the bare step rate measured just after it."""
    scenario = load_scenario(SCENARIO)
    register_meter(_Recorder)
    try:
        fly(scenario, logs_dir=folder, log=False)
    finally:
        unregister_meter(_Recorder)
    blocks = list(_Recorder.blocks)
    ticks = sum(len(b.time) for b in blocks)
    radars = sum(1 for t in scenario.threats if t.kind == "radar")
    context = meter_context(scenario, 0, plan_scenario(scenario)[0].plan)
    costs, bare_us = [], []
    for _ in range(repeats):
        meter = DetectionMeter(context)
        start = time.process_time()
        for block in blocks:
            meter.measure(block)
        costs.append((time.process_time() - start) / ticks / radars * 1e6)
        bare_us.append(scenario.run.steps_per_guidance / bare_rate(folder, repeats=1, clock=time.process_time) * 1e6)
    return {"costs": costs, "bare_us": statistics.median(bare_us), "ticks": ticks, "blocks": len(blocks)}


def main(pairs: int = PAIRS) -> None:
    """Print the meter's cost per tick and radar against the target."""
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-detection-") as folder:
        alone = meter_alone(Path(folder), pairs)
        m = meter_cost(Path(folder), pairs)
    cost = statistics.median(alone["costs"])
    print(f"detection meter alone ({alone['ticks']} ticks of a real flight in {alone['blocks']} blocks, "
          f"{pairs} repeats, CPU time): median {cost:.2f} us per tick per radar (repeats "
          f"{min(alone['costs']):.2f}-{max(alone['costs']):.2f})   target <= {TARGET_US} us; "
          f"{100 * cost / alone['bare_us']:.2f} % of the bare steps of a tick ({alone['bare_us']:.0f} us)")
    extra = m["extra"]
    median = statistics.median(extra)
    interval = median_interval(extra)
    trust = "too few pairs for a 95 % interval" if interval is None else (
        f"{100 * interval[2]:.1f} % interval {interval[0]:.2f}-{interval[1]:.2f} us")
    print(f"detection meter in flight ({SCENARIO.stem}: {m['ticks']} guidance ticks, {m['radars']} radar; "
          f"{pairs} pairs with and without it, unlogged, CPU time):")
    print(f"  the loop's CPU time per tick with the meter less without, per radar: median {median:.2f} us ({trust}; "
          f"pairs {min(extra):.2f}-{max(extra):.2f}; for scale, see above)")
    print(f"  for scale: the bare fdm.run() steps of one tick cost {m['bare_us']:.0f} us (median)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS)
    main(parser.parse_args().pairs)
