"""Benchmark: FDM steps per second of a bare JSBSim loop versus a closed loop through Aircraft.step.

Same model (c172x), same dt (1/120 s), same trimmed start. The closed loop runs the inner loops
at their default rate and holds a 3 deg/s turn, stepping in chunks of 12 FDM steps as a 10 Hz
guidance loop would (guidance and logging themselves are not included).
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

__all__ = ["main", "measure"]

_MODEL = "c172x"
_DT = 1.0 / 120.0
_ALTITUDE = 1500.0  # m
_AIRSPEED = 52.0  # m/s true
_SIM_SECONDS = 120.0
_REPEATS = 3


def stock_executive(output_dir: Path, model: str = _MODEL, dt: float = _DT) -> "jsbsim.FGFDMExec":
    """The stock model as JSBSim ships it (no rosefly holds), trimmed at the benchmarks' start."""
    import jsbsim

    from rosefly.aircraft.loading import silence_jsbsim

    silence_jsbsim()
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_output_path(str(Path(output_dir).resolve()))
    fdm.set_dt(dt)
    if not fdm.load_model(model):
        raise RuntimeError(f"JSBSim could not load its own {model}")
    fdm.disable_output()
    fdm["ic/h-sl-ft"] = _ALTITUDE / 0.3048
    fdm["ic/vt-fps"] = _AIRSPEED / 0.3048
    fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"], fdm["ic/terrain-elevation-ft"] = 45.0, -100.0, 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["fcs/throttle-cmd-norm"] = 0.6
    fdm.do_trim(1)
    return fdm


def bare_rate(output_dir: Path, repeats: int = _REPEATS, clock=time.perf_counter) -> float:
    """Best of ``repeats`` runs of bare ``fdm.run()`` on the stock model from a trimmed state, steps/s.

    The stock model as JSBSim loads it, without rosefly's holds: nothing of rosefly in the loop.
    ``clock`` is the timer: wall time by default, ``time.process_time`` for CPU time (which a
    shared machine's other tenants do not inflate).
    """
    steps = int(_SIM_SECONDS / _DT)
    best = 0.0
    for _ in range(repeats):
        run = stock_executive(output_dir).run
        start = clock()
        for _ in range(steps):
            run()
        best = max(best, steps / (clock() - start))
    return best


def _closed_loop_rate(output_dir: Path) -> tuple[float, float]:
    """Best of a few closed-loop runs, steps/s, and the inner-loop rate, Hz."""
    from rosefly.aircraft import Aircraft

    chunk = 12  # FDM steps per 10 Hz guidance period
    chunks = int(_SIM_SECONDS / _DT) // chunk
    turn_rate = math.radians(3.0)
    best = 0.0
    with Aircraft(_MODEL, 45.0, -100.0, output_dir, dt=_DT) as plane:
        for _ in range(_REPEATS):
            plane.initialise(0.0, 0.0, _ALTITUDE, _AIRSPEED, 0.0)
            step = plane.step
            start = time.perf_counter()
            for _ in range(chunks):
                step(turn_rate, _ALTITUDE, _AIRSPEED, chunk)
            best = max(best, chunks * chunk / (time.perf_counter() - start))
            if plane.state.failed:
                raise RuntimeError(f"benchmark flight failed: {plane.state.failed}")
        loop_rate = 1.0 / plane.inner_loop_period
    return best, loop_rate


def measure() -> dict[str, float]:
    """Bare and closed-loop FDM step rates (steps/s), their ratio and the inner-loop rate (Hz)."""
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-aircraft-") as folder:
        bare = bare_rate(Path(folder))
        closed, loop_rate = _closed_loop_rate(Path(folder))
    return {"bare_steps_per_s": bare, "closed_loop_steps_per_s": closed, "ratio": closed / bare,
            "inner_loop_hz": loop_rate}


def main() -> None:
    """Print the measurements."""
    m = measure()
    print(f"aircraft ({_MODEL}, dt = 1/{round(1 / _DT)} s, {_SIM_SECONDS:.0f} s flights, best of {_REPEATS}):")
    print(f"  bare fdm.run()              {m['bare_steps_per_s']:10.0f} steps/s "
          f"({m['bare_steps_per_s'] * _DT:.0f} x real time)")
    print(f"  Aircraft.step, inner loops  {m['closed_loop_steps_per_s']:10.0f} steps/s "
          f"(loops at {m['inner_loop_hz']:.0f} Hz, {m['closed_loop_steps_per_s'] * _DT:.0f} x real time)")
    print(f"  ratio closed/bare           {m['ratio']:10.3f} (target >= 0.8 including guidance and logging)")


if __name__ == "__main__":
    main()
