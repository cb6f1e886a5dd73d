"""Benchmark: the Gymnasium environment's ``step`` against bare ``fdm.run()`` and against ``fly``'s own loop.

One episode of ``rosefly/radar_symmetric-v0`` (c172x, dt 1/120 s, 5 Hz guidance: 24 FDM steps a step),
its actions those the feedback heading law chose in a first episode (replayed: the policy's cost is
not the environment's), no log; in alternation with the bare stock model (``benchmarks.bench_aircraft``)
and with ``fly`` of the same scenario without a log. Rates in CPU time (``time.process_time``), medians of
the pairs; the overhead is the step loop's CPU time beyond the bare steps it runs, as a fraction of them.

``python -m benchmarks gym`` runs it; ``python -m benchmarks.bench_gym --pairs N`` sets the pairs.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_aircraft import bare_rate
from benchmarks.timing import median_interval

__all__ = ["main", "interleaved"]

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
SCENARIO = "radar_symmetric"
TARGET_OVERHEAD = 0.03  # issue 28: Env.step <= 3 % beyond the bare JSBSim steps it runs
PAIRS = 7


def _actions(env) -> list[np.ndarray]:
    """The feedback heading law's actions over one episode (the episode arrives)."""
    from rosefly.sim.gym import LawPolicy

    obs, _ = env.reset()
    policy, actions, done = LawPolicy(env), [], False
    while not done:
        actions.append(policy(obs))
        obs, _, terminated, truncated, info = env.step(actions[-1])
        done = terminated or truncated
    if info["status"] != "arrived":
        raise RuntimeError(f"the benchmark's episode did not arrive: {info['status']}")
    return actions


def _episode_rate(env, actions: list[np.ndarray]) -> tuple[float, int]:
    """FDM steps per CPU second of the step calls of one episode (reset and the end's close not counted)."""
    env.reset()
    step = env.step
    start = time.process_time()
    for action in actions[:-1]:
        step(action)
    seconds = time.process_time() - start
    step(actions[-1])  # the last step closes the flight: not a step's cost
    steps = env.result.fdm_steps - env.scenario.run.steps_per_guidance  # all but the last step's
    return steps / seconds, len(actions)


def interleaved(folder: Path, pairs: int = PAIRS) -> dict[str, object]:
    """Bare, environment and fly-loop rates measured in alternation; the medians of the per-pair ratios."""
    from rosefly.sim.flight import fly
    from rosefly.sim.gym import RoseflyEnv
    from rosefly.sim.scenario import load_scenario

    scenario = load_scenario(SCENARIO_DIR / f"{SCENARIO}.toml")
    env = RoseflyEnv(scenario)
    actions = _actions(env)
    per_tick = scenario.run.steps_per_guidance
    bare, envs, loops, env_over_bare, env_over_loop, loop_over_bare, extra_us = [], [], [], [], [], [], []
    for _ in range(pairs):
        before = bare_rate(folder, repeats=1, clock=time.process_time)
        rate, n = _episode_rate(env, actions)
        result = fly(scenario, logs_dir=folder, log=False)
        loop = result.fdm_steps / result.loop_cpu_seconds
        after = bare_rate(folder, repeats=1, clock=time.process_time)
        reference = 0.5 * (before + after)
        bare.append(reference)
        envs.append(rate)
        loops.append(loop)
        env_over_bare.append(reference / rate - 1.0)  # the step loop's time beyond the bare steps, / them
        loop_over_bare.append(reference / loop - 1.0)
        env_over_loop.append(loop / rate - 1.0)
        extra_us.append(per_tick * (1.0 / rate - 1.0 / loop) * 1e6)
    env.close()
    return {"bare": statistics.median(bare), "env": statistics.median(envs), "loop": statistics.median(loops),
            "env_over_bare": env_over_bare, "loop_over_bare": statistics.median(loop_over_bare),
            "env_over_loop": statistics.median(env_over_loop), "extra_us": statistics.median(extra_us),
            "steps": n, "per_tick": per_tick}


def main(pairs: int = PAIRS) -> None:
    """Print the measurements against the target."""
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-gym-") as folder:
        m = interleaved(Path(folder), pairs)
    print(f"Env.step of rosefly/{SCENARIO}-v0 ({m['steps']} steps of {m['per_tick']} FDM steps, no log) against bare "
          f"fdm.run() (c172x, dt 1/120 s) and fly's loop (no log); {pairs} pairs in alternation, CPU time, medians:")
    print(f"  bare fdm.run()          {m['bare']:10.0f} steps/s ({m['bare'] / m['per_tick']:.0f} guidance ticks/s)")
    print(f"  fly's loop              {m['loop']:10.0f} steps/s")
    print(f"  Env.step                {m['env']:10.0f} steps/s ({m['env'] / m['per_tick']:.0f} env steps/s)")
    overhead = statistics.median(m["env_over_bare"])
    interval = median_interval(m["env_over_bare"])
    trust = "too few pairs for a 95 % interval" if interval is None else (
        f"{100 * interval[2]:.1f} % interval {100 * interval[0]:.1f}-{100 * interval[1]:.1f} %")
    print(f"  Env.step beyond the bare steps it runs: {100 * overhead:.1f} % ({trust})   target <= "
          f"{100 * TARGET_OVERHEAD:.0f} %")
    print(f"    of which fly's own loop (the holds inside JSBSim, state reads, meters): {100 * m['loop_over_bare']:.1f} %;"
          f" the environment beyond fly's loop: {100 * m['env_over_loop']:.1f} % ({m['extra_us']:.1f} us a step)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS)
    main(parser.parse_args().pairs)
