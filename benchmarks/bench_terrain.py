"""Benchmark: terrain masking in flight (issue 24): the masking-altitude raster, its lookup per tick and radar,
and the visibility gate against the full ray test, with the bare ``fdm.run()`` reference in the same run.

On the track of a real flight over the Jacksboro sample DEM (``tests/data/terrain_jacksboro.toml``, one radar
on a 10 m mast in a valley, a c172 crossing the hills at 1000 m), in the loop's blocks of 512 ticks, CPU time,
repeats interleaved with the bare step rate:

* the raster of the sample DEM (:func:`rosefly.guidance.line_of_sight.masking_altitude`), target < 2 s, and
  the measurement of its error band (:func:`~rosefly.guidance.line_of_sight.masking_band`), made with it
  once per radar per flight;
* the masking lookup (one bilinear lookup of the raster and the two comparisons with the band), per tick
  and radar, vectorised over the blocks: target <= 1 us;
* the screened gate (the lookup, then the ray test of the ticks within the band) and the full ray test
  of every tick, per tick and radar;
* what the loop itself adds per tick over a terrain: the ground-strike check (``Terrain.height_at``) and,
  for a terrain-following vehicle, its reference (``terrain_ahead`` over 60 s of track at 52 m/s, computed
  once a second);
* for scale, the bare ``fdm.run()`` steps of one guidance tick.

``python -m benchmarks terrain`` runs it; ``python -m benchmarks.bench_terrain --repeats N`` sets the repeats.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_aircraft import bare_rate
from benchmarks.timing import cpu_time
from rosefly.guidance.line_of_sight import line_of_sight, masking_altitude, masking_band
from rosefly.guidance.terrain_following import terrain_ahead
from rosefly.sim.flight import TerrainFollowing, fly
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.meters import SampleBlock, Visibility
from rosefly.sim.meters.visibility import SCREEN_AFTER
from rosefly.sim.scenario import load_scenario

__all__ = ["main"]

SCENARIO = Path(__file__).resolve().parent.parent / "tests" / "data" / "terrain_jacksboro.toml"
RASTER_TARGET_S = 2.0
LOOKUP_TARGET_US = 1.0
REPEATS = 7
_BLOCK = 512  # the loop's block of ticks (sim.flight._LOG_BLOCK)


def main(repeats: int = REPEATS) -> None:
    """Print the raster's, the lookup's and the gate's costs against their targets and the bare steps."""
    scenario = load_scenario(SCENARIO)
    terrain, k = scenario.terrain.terrain, scenario.terrain.refraction
    (radar,) = scenario.threats
    position = (radar.east, radar.north, radar.up)
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-terrain-") as folder:
        st = read_flight_log(fly(scenario, logs_dir=folder).log_path).vehicles["c172"].states
        track = [np.asarray(st[c], dtype=float) for c in ("time", "east", "north", "up")]
        ticks = len(track[0])
        blocks = [SampleBlock(*(a[i:i + _BLOCK] for a in track)) for i in range(0, ticks, _BLOCK)]
        mask = masking_altitude(terrain, position, k=k)
        band = masking_band(terrain, position, mask, k=k)
        raster, bands, lookup, gated, full, bare, tested = [], [], [], [], [], [], 0
        strike, ahead = [], []
        course = np.asarray(st["course"], dtype=float)

        def strikes():
            height_at = terrain.height_at
            for e, n in zip(track[1].tolist(), track[2].tolist()):
                height_at(e, n)

        def follows():
            for e, n, c in zip(track[1].tolist(), track[2].tolist(), course.tolist()):
                terrain_ahead(terrain, e, n, c, 52.0 * 60.0, 0.029)

        def look():
            for b in blocks:
                m = mask.elevation(b.east, b.north)
                _ = (b.up >= m + band) | (b.up < m - band)

        def gate():
            nonlocal tested
            g = Visibility(scenario.threats, terrain, k, screen=True)
            for b in blocks:
                g.seen(b)
            tested = g.ray_tested

        def rays():
            for b in blocks:
                line_of_sight(terrain, position, np.column_stack([b.east, b.north, b.up]), k=k)

        gate()  # the screen's raster and band, made and cached for the gate's repeats
        steps = scenario.run.steps_per_guidance
        for i in range(repeats):
            raster.append(cpu_time(lambda: masking_altitude(terrain, position, k=k)))
            bands.append(cpu_time(lambda: masking_band(terrain, position, mask, k=k)))
            lookup.append(cpu_time(look) / ticks * 1e6)
            gated.append(cpu_time(gate) / ticks * 1e6)
            if i < 3:  # the full ray test takes seconds a repeat
                full.append(cpu_time(rays) / ticks * 1e6)
            strike.append(cpu_time(strikes) / ticks * 1e6)
            ahead.append(cpu_time(follows) / ticks * 1e6)
            bare.append(steps / bare_rate(Path(folder), repeats=1, clock=time.process_time) * 1e6)
    med = statistics.median
    print(f"terrain masking ({SCENARIO.stem}: {ticks} ticks of a real flight in {len(blocks)} blocks, 1 radar, "
          f"DEM {terrain.shape[0]} x {terrain.shape[1]} nodes of {terrain.spacing:.1f} m; {repeats} repeats, CPU time)")
    print(f"  raster (masking_altitude): median {med(raster):.3f} s (repeats {min(raster):.3f}-{max(raster):.3f})   "
          f"target < {RASTER_TARGET_S} s; its error band ({band:.1f} m, 4000 points): median {med(bands):.3f} s")
    print(f"  masking lookup: median {med(lookup):.3f} us per tick per radar (repeats {min(lookup):.3f}-"
          f"{max(lookup):.3f})   target <= {LOOKUP_TARGET_US} us")
    print(f"  screened gate: median {med(gated):.2f} us per tick per radar ({tested} of {ticks} ticks "
          f"ray-tested, {100 * tested / ticks:.1f} %); full ray test: median {med(full):.1f} us "
          f"({med(full) / med(gated):.0f} x the gate)")
    period = TerrainFollowing.PERIOD * scenario.run.guidance_rate  # ticks between two references
    setup = med(raster) + med(bands)
    print(f"  a screen pays for itself after {setup / (med(full) - med(gated)) * 1e6:.0f} ticks ray-tested (its "
          f"set-up {setup:.2f} s; this flight's full ray test {med(full) * ticks * 1e-6:.3f} s): the gate makes one "
          f"after SCREEN_AFTER = {SCREEN_AFTER} ticks, or uses one already made in the process")
    print(f"  the loop's own terrain work per tick: ground-strike check {med(strike):.2f} us; terrain-following "
          f"reference {med(ahead):.1f} us a computation, once every {period:.0f} ticks: {med(ahead) / period:.1f} us")
    print(f"  for scale: the bare fdm.run() steps of one tick cost {med(bare):.0f} us (median); the lookup is "
          f"{100 * med(lookup) / med(bare):.3f} % of them, the screened gate {100 * med(gated) / med(bare):.2f} %")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=REPEATS)
    main(parser.parse_args().repeats)
