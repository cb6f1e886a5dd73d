"""Benchmark: the Gymnasium environment's ``step`` against bare ``fdm.run()`` and against ``fly``'s own loop.

One episode of ``rosefly/radar_symmetric-v0`` (c172x, dt 1/120 s, 5 Hz guidance: 24 FDM steps a step),
its actions those the feedback heading law chose in a first episode (replayed: the policy's cost is
not the environment's), no log, all its steps but the last; against the bare stock model
(``benchmarks.bench_aircraft.stock_executive``, 24 ``run()`` calls a step) and ``fly``'s loop of the
same scenario (:class:`rosefly.sim.flight.ClosedLoop` with its law, no log, a tick at a time). The three
take turns every :data:`CHUNK` steps over the episode (a shared machine's load changing within an
episode then weighs on all three alike), a pair being one episode of each. Rates in CPU time
(``time.process_time``), medians of the pairs; the overhead is the step loop's CPU time beyond the bare
steps it runs, as a fraction of them.

Then the vector environments of Gymnasium over it (``gymnasium.make_vec``, as a user makes them), in
chunks that take turns likewise: ``SyncVectorEnv(n)``'s CPU time a sub-environment step against the
single environment's step (target <= 5 % beyond it), split into the vector's own machinery (against
the n environments stepped in turn by a plain loop) and the cost of n FDMs in memory instead of one;
and ``AsyncVectorEnv(2)``'s wall-clock rate of env steps against one environment stepped in this
process (target >= 1.8x on 2 quiet cores), next to the same ratio for a pure-Python CPU burn on a
2-process pool measured after each pair: on a shared machine the burn shows how much of the second
core there was to have.

Beside them rosefly's own :class:`rosefly.sim.gym.vector.ParallelVectorEnv`: with ``workers=0`` against
SyncVectorEnv(n) (CPU time), and with one worker against AsyncVectorEnv(2) (wall time), next to two references
of its lock step: the same ParallelVectorEnv(2) over a pure-Python burn as long as one environment step, and
AsyncVectorEnv(2)'s own round trip over environments that do nothing. The first part also times the floor of
any Python step loop (:func:`_minimal_step`): on the bare model, one command, six state reads, a chord's
exposure and the observation array a step.

``python -m benchmarks gym`` runs it; ``python -m benchmarks.bench_gym --pairs N --vector-pairs M`` sets the pairs.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.bench_aircraft import stock_executive
from benchmarks.timing import median_interval

__all__ = ["main", "interleaved", "vector_interleaved"]

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
SCENARIO = "radar_symmetric"
TARGET_OVERHEAD = 0.03  # issue 28: Env.step <= 3 % beyond the bare JSBSim steps it runs
TARGET_SYNC = 0.05  # SyncVectorEnv(n) <= 5 % beyond the environment's own step
TARGET_ASYNC = 1.8  # AsyncVectorEnv(2) >= 1.8x one environment, on 2 quiet cores
SYNC_ENVS = 4
PAIRS = 7
VECTOR_PAIRS = 5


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


def _bare(folder: Path, per_tick: int) -> tuple:
    """Bare ``fdm.run()`` of the stock model, ``per_tick`` steps a step, as a variant of :func:`_chunked_rates`."""
    return _runs(lambda: stock_executive(folder).run, per_tick)


def _runs(make_run, per_tick: int) -> tuple:
    """``per_tick`` calls a step of the ``run()`` that ``make_run()`` gives at each reset, and nothing else."""
    runs = []

    def reset() -> None:
        runs[:] = [make_run()]

    def step(i: int) -> None:
        run = runs[0]
        for _ in range(per_tick):
            run()
    return (reset, step, 1)


def _minimal_step(folder: Path, per_tick: int) -> tuple:
    """The least a Python step loop can do at each tick, as a variant of :func:`_chunked_rates`: on the bare stock
    model, one command written, ``per_tick`` ``run()`` calls, six state values read through their nodes, one chord's
    exposure (:func:`rosefly.guidance.chord_exposure`, a radar) and a 9-value observation array made: the floor of
    any environment's step overhead at this rate, whatever it is written as."""
    from rosefly.guidance import Radar, chord_exposure

    names = ("position/lat-geod-rad", "position/long-gc-rad", "velocities/v-north-fps", "velocities/v-east-fps",
             "velocities/vt-fps", "simulation/sim-time-sec")
    radar = (Radar(0.0, 20_000.0),)
    loop: dict = {}

    def reset() -> None:
        fdm = stock_executive(folder)
        manager = fdm.get_property_manager()
        loop.update(run=fdm.run, reads=tuple(manager.get_node(n).get_double_value for n in names),
                    write=manager.get_node("fcs/aileron-cmd-norm").set_double_value, last=None, fdm=fdm)

    def step(i: int) -> tuple:
        loop["write"](0.0)
        run = loop["run"]
        for _ in range(per_tick):
            run()
        latitude, longitude, v_north, v_east, airspeed, t = [read() for read in loop["reads"]]
        east, north = longitude * 6_371_000.0, latitude * 6_371_000.0  # a projection's cost is not the floor's
        last = loop["last"]
        gained = 0.0 if last is None else chord_exposure(last[0], last[1], east, north, radar)
        loop["last"] = (east, north)
        observation = np.array((1e4 - east, 2e4 - north, -east, 2e4 - north, math.atan2(v_east, v_north),
                                math.hypot(v_east, v_north), airspeed, gained, t))
        return observation, -gained, False, False, {}
    return (reset, step, 1)


def _fly_loop(scenario, folder: Path) -> tuple:
    """``fly``'s loop (:class:`rosefly.sim.flight.ClosedLoop` with the vehicle's law, no log) a tick at a time."""
    from rosefly.sim.flight import ClosedLoop

    loops = []

    def reset() -> None:
        for old in loops:
            old.stop()
            old.close()
        loops[:] = [ClosedLoop(scenario, logs_dir=folder, log=False)]
        loops[0].start()

    def step(i: int) -> None:
        loop = loops[0]
        if not loop.active:
            raise RuntimeError(f"fly's loop ended at tick {i}, before the environment's episode")
        loop.observe()
        loop.command()
    return (reset, step, 1)


def interleaved(folder: Path, pairs: int = PAIRS) -> dict[str, object]:
    """Bare, environment and fly-loop rates (FDM steps per CPU second) over the episode but its last step, in
    chunks that take turns; the medians, and the per-pair ratios."""
    from rosefly.sim.flight import fly
    from rosefly.sim.gym import RoseflyEnv
    from rosefly.sim.scenario import load_scenario

    scenario = load_scenario(SCENARIO_DIR / f"{SCENARIO}.toml")
    env = RoseflyEnv(scenario)
    actions = _actions(env)
    per_tick = scenario.run.steps_per_guidance
    ticks = fly(scenario, logs_dir=folder, log=False).fdm_steps // per_tick  # fly's own episode, the same law
    steps = min(len(actions), ticks) - 1
    variants = [_bare(folder, per_tick), _one(env, actions), _fly_loop(scenario, folder), _minimal_step(folder, per_tick)]
    bare, envs, loops, floors = [], [], [], []
    for _ in range(pairs):
        b, e, f, m = (rate * per_tick for rate in _chunked_rates(variants, steps, time.process_time))
        bare.append(b)
        envs.append(e)
        loops.append(f)
        floors.append(b / m - 1.0)
    variants[2][0]()  # the last loop closed
    env.close()
    return {"bare": statistics.median(bare), "env": statistics.median(envs), "loop": statistics.median(loops),
            "env_over_bare": [b / e - 1.0 for b, e in zip(bare, envs)],  # the step's time beyond the bare steps, / them
            "loop_over_bare": statistics.median([b / f - 1.0 for b, f in zip(bare, loops)]),
            "env_over_loop": statistics.median([f / e - 1.0 for f, e in zip(loops, envs)]),
            "extra_us": statistics.median([per_tick * (1.0 / e - 1.0 / f) * 1e6 for e, f in zip(envs, loops)]),
            "floor_over_bare": floors, "steps": steps, "per_tick": per_tick}


CHUNK = 25  # env steps of one variant before the next takes its turn (5 s of flight)


def _chunked_rates(variants: list, steps: int, clock) -> list[float]:
    """Sub-environment steps per second (``clock``) of each variant over ``steps`` steps, the variants
    taking turns every :data:`CHUNK` steps (a shared machine's load then weighs on all alike).

    A variant is ``(reset, step, width)``: ``step(i)`` makes step ``i`` of its ``width`` sub-environments.
    """
    for reset, _, _ in variants:
        reset()
    seconds = [0.0] * len(variants)
    order = list(enumerate(variants))
    for first in range(0, steps, CHUNK):
        chunk = range(first, min(first + CHUNK, steps))
        # the order reversed every other chunk (A B C, C B A, ...): a variant's place after another's costs
        # all alike (measured: of two identical bare loops in a fixed order the second ran 1.6 % faster)
        for k, (_, step, _) in order if first // CHUNK % 2 == 0 else reversed(order):
            began = clock()
            for i in chunk:
                step(i)
            seconds[k] += clock() - began
    return [steps * width / s for (_, _, width), s in zip(variants, seconds)]


def _one(env, actions: list[np.ndarray]) -> tuple:
    """One environment as a variant of :func:`_chunked_rates`."""
    return (env.reset, lambda i: env.step(actions[i]), 1)


def _in_turn(envs: list, actions: list[np.ndarray]) -> tuple:
    """``envs`` stepped in turn by a plain loop: a vector environment of them without its machinery (the same
    FDMs in memory)."""
    def reset() -> None:
        for env in envs:
            env.reset()

    def step(i: int) -> None:
        action = actions[i]
        for env in envs:
            env.step(action)
    return (reset, step, len(envs))


def _vector(vector, actions: list[np.ndarray]) -> tuple:
    """A vector environment, every sub-environment given the same actions."""
    batches = [np.repeat(a[None, :], vector.num_envs, axis=0) for a in actions]
    return (lambda: vector.reset(seed=0), lambda i: vector.step(batches[i]), vector.num_envs)


class _NullEnv:
    """An environment that does nothing, with a rosefly environment's spaces and step info: AsyncVectorEnv's own
    round trip (a module-level class: spawned workers import it)."""

    def __init__(self) -> None:
        from gymnasium import spaces

        self.observation_space = spaces.Box(-np.inf, np.inf, (9,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.metadata, self.render_mode, self.spec = {}, None, None
        self._obs = np.zeros(9)

    def reset(self, *, seed=None, options=None):
        return self._obs, {}

    def step(self, action):
        return self._obs, 0.0, False, False, {"optimum": 1.0, "exposure": 0.0, "regret": -1.0, "status": None}

    def close(self) -> None:
        pass


class _BurnEnv(_NullEnv):
    """An environment whose step is a pure-Python CPU burn of ``iterations`` loop turns (calibrated to a rosefly
    step's CPU time): :class:`rosefly.sim.gym.vector.ParallelVectorEnv` over it is the same machinery over work that
    is not JSBSim's, the reference of its speed-up on the machine it runs on."""

    def __init__(self, iterations: int = 10_000) -> None:
        super().__init__()
        self.iterations = iterations

    def step(self, action):
        total = 0
        for k in range(self.iterations):
            total += k * k
        return super().step(action)


def _burn_iterations(seconds: float) -> int:
    """Loop turns of :class:`_BurnEnv` that take ``seconds`` of CPU here, now."""
    env = _BurnEnv(100_000)
    began = time.process_time()
    for _ in range(10):
        env.step(None)
    return max(1, round(100_000 * seconds / ((time.process_time() - began) / 10)))


def _round_trip(vector, steps: int = 2000) -> float:
    """Wall-clock us a step of a vector environment of :class:`_NullEnv`: its machinery alone."""
    batch = np.zeros((vector.num_envs, 1), dtype=np.float32)
    vector.reset(seed=0)
    began = time.perf_counter()
    for _ in range(steps):
        vector.step(batch)
    return 1e6 * (time.perf_counter() - began) / steps


def _step_cpu(env, actions: list[np.ndarray], steps: int = 200) -> float:
    """CPU seconds of one of ``env``'s steps, now (the first ``steps`` of an episode)."""
    env.reset()
    began = time.process_time()
    for action in actions[:steps]:
        env.step(action)
    return (time.process_time() - began) / min(steps, len(actions))


def _processes_cpu(pids: list[int]) -> float:
    """CPU seconds (user + system) used so far by the processes ``pids`` (Linux: /proc/<pid>/stat, 10 ms ticks)."""
    import os

    tick = os.sysconf("SC_CLK_TCK")
    total = 0
    for pid in pids:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        total += int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15 of stat(5))
    return total / tick


def _async_cpu(vector, actions: list[np.ndarray], steps: int) -> tuple[float, float]:
    """CPU seconds a step of AsyncVectorEnv: a worker's (per sub-environment step) and the main process's
    (per vector step), over ``steps`` steps (the workers' CPU read from /proc)."""
    pids = [p.pid for p in vector.processes]
    batches = [np.repeat(a[None, :], vector.num_envs, axis=0) for a in actions[:steps]]
    vector.reset(seed=0)
    workers, main = _processes_cpu(pids), time.process_time()
    for batch in batches:
        vector.step(batch)
    main, workers = time.process_time() - main, _processes_cpu(pids) - workers
    return workers / (steps * vector.num_envs), main / steps


def vector_interleaved(pairs: int = VECTOR_PAIRS, sync_envs: int = SYNC_ENVS) -> dict[str, object]:
    """SyncVectorEnv(n) against one environment and against n stepped in turn (CPU time), AsyncVectorEnv(2)
    against one (wall time), each over an episode but its last step in chunks that take turns; and a CPU
    burn's 2-process speed-up after each; per-pair ratios."""
    import gymnasium

    from benchmarks.bench_campaign import _burn_ratio
    from rosefly.sim.gym import ParallelVectorEnv, RoseflyEnv, make_parallel

    env_id = f"rosefly/{SCENARIO}-v0"
    path = SCENARIO_DIR / f"{SCENARIO}.toml"
    env = RoseflyEnv(path)
    actions = _actions(env)
    steps = len(actions) - 1  # every step of the episode but the one that ends it (no autoreset timed)
    envs = [RoseflyEnv(path) for _ in range(sync_envs)]
    sync = gymnasium.make_vec(env_id, num_envs=sync_envs, vectorization_mode="sync")
    parallel = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="async")
    ours = make_parallel(env_id, 2)
    nothing = gymnasium.vector.AsyncVectorEnv([_NullEnv, _NullEnv])
    burn = _BurnEnv(_burn_iterations(_step_cpu(env, actions)))
    burns = ParallelVectorEnv(_BurnEnv, 2, iterations=burn.iterations)
    in_process = ParallelVectorEnv(path, sync_envs, workers=0)  # rosefly's vector machinery, no worker
    cpu_variants = [_one(env, actions), _in_turn(envs, actions), _vector(sync, actions), _vector(in_process, actions)]
    wall_variants = [_one(env, actions), _vector(parallel, actions), _vector(ours, actions), _one(burn, actions),
                     _vector(burns, actions)]
    rows = []
    try:
        for _ in range(pairs):
            one_cpu, turns, vector, lean = _chunked_rates(cpu_variants, steps, time.process_time)
            one_wall, two, our_two, one_burn, two_burns = _chunked_rates(wall_variants, steps, time.perf_counter)
            worker, main = _async_cpu(parallel, actions, steps)
            # on 2 quiet cores a vector step takes a worker's step and the main process's share in series
            projected = 2.0 * (1.0 / one_cpu) / (worker + main)
            rows.append((one_cpu, turns, vector, one_wall, two, our_two, _burn_ratio(), worker, main, projected,
                         _round_trip(nothing), two_burns / one_burn, lean))
    finally:
        for closing in (sync, in_process, parallel, ours, nothing, burns, env, *envs):
            closing.close()
    one_cpu, turns, vector, one_wall, two, our_two, burn, worker, main, projected, trip, lockstep, lean = (
        list(c) for c in zip(*rows))
    return {"sync_over": [o / v - 1.0 for o, v in zip(one_cpu, vector)],
            "sync_over_turns": [t / v - 1.0 for t, v in zip(turns, vector)],  # the vector's own machinery
            "turns_over_one": [o / t - 1.0 for o, t in zip(one_cpu, turns)],  # n FDMs in memory instead of one
            "async_speedup": [t / o for t, o in zip(two, one_wall)], "burn_speedup": burn,
            "parallel_speedup": [t / o for t, o in zip(our_two, one_wall)], "round_trip_us": statistics.median(trip),
            "lockstep_burn": lockstep, "in_process_over": [o / v - 1.0 for o, v in zip(one_cpu, lean)], "burn_step_us": 1e6 / statistics.median(one_cpu),
            "one_cpu": statistics.median(one_cpu), "sync_cpu": statistics.median(vector),
            "one_wall": statistics.median(one_wall), "async_wall": statistics.median(two),
            "worker_us": 1e6 * statistics.median(worker), "main_us": 1e6 * statistics.median(main),
            "projected": projected, "sync_envs": sync_envs, "steps": steps}


def _model_bare(env, per_tick: int) -> tuple:
    """The environment's own JSBSim model (rosefly's holds inside it) run bare from the episode's start,
    ``per_tick`` ``run()`` calls a step and nothing else: the FDM steps' cost with the holds."""
    def make_run():
        env.reset()
        return env._loop.vehicles[0].plane._run
    return _runs(make_run, per_tick)


def _nothing() -> bool:
    return True


def _python_alone(env, actions: list[np.ndarray]) -> tuple:
    """The environment's steps with JSBSim's ``run()`` made a no-op (the aircraft stands still at its start):
    the Python of a step alone, a measurement only (the episode it flies is not a flight)."""
    def reset() -> None:
        env.reset()
        env._loop.vehicles[0].plane._run = _nothing

    return (reset, lambda i: env.step(actions[i]), 1)


def decomposition(pairs: int = PAIRS) -> dict[str, float]:
    """Where a step's time goes, us a step (medians of pairs in chunks that take turns, CPU time): the bare
    stock steps, the same steps of the environment's model with the holds, the environment's step, and its
    Python alone."""
    from rosefly.sim.gym import RoseflyEnv

    path = SCENARIO_DIR / f"{SCENARIO}.toml"
    env, model, alone = RoseflyEnv(path), RoseflyEnv(path), RoseflyEnv(path)
    actions = _actions(env)
    per_tick = env.scenario.run.steps_per_guidance
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-gym-") as folder:
        variants = [_bare(Path(folder), per_tick), _model_bare(model, per_tick), _one(env, actions),
                    _python_alone(alone, actions)]
        rows = [[1e6 / r for r in _chunked_rates(variants, len(actions) - 1, time.process_time)] for _ in range(pairs)]
    for closing in (env, model, alone):
        closing.close()
    bare, holds, step, python = (statistics.median(c) for c in zip(*rows))
    return {"bare": bare, "holds": holds - bare, "step": step, "python": python,
            "rest": statistics.median([s - h - p for _, h, s, p in rows])}


def _trust(values: list[float], percent: bool = True) -> str:
    interval = median_interval(values)
    if interval is None:
        return "too few pairs for a 95 % interval"
    scale, unit = (100.0, " %") if percent else (1.0, "x")
    return f"{100 * interval[2]:.1f} % interval {scale * interval[0]:.2f}-{scale * interval[1]:.2f}{unit}"


def main(pairs: int = PAIRS, vector_pairs: int = VECTOR_PAIRS) -> None:
    """Print the measurements against the target."""
    if pairs >= 1:
        with tempfile.TemporaryDirectory(prefix="rosefly-bench-gym-") as folder:
            m = interleaved(Path(folder), pairs)
        print(f"Env.step of rosefly/{SCENARIO}-v0 ({m['steps']} steps of {m['per_tick']} FDM steps, no log) against bare "
              f"fdm.run() (c172x, dt 1/120 s) and fly's loop (no log); {pairs} pairs, turns every {CHUNK} steps, "
              "CPU time, medians:")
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
        print(f"    the floor, a minimal Python step on the bare model (one command written, six state reads, one chord's "
              f"exposure, the observation array): {100 * statistics.median(m['floor_over_bare']):.1f} % beyond the bare "
              f"steps ({_trust(m['floor_over_bare'])})")
        d = decomposition(pairs)
        print(f"  where a step's {d['step']:.0f} us go (CPU time, medians of {pairs} pairs in turns): the bare stock steps "
              f"{d['bare']:.0f} us; rosefly's holds inside JSBSim {d['holds']:+.1f} us; the step's Python alone (run() a "
              f"no-op) {d['python']:.1f} us; the rest (the FDM's steps slower between Python's, caches) {d['rest']:+.1f} us")
    if vector_pairs < 1:
        return
    v = vector_interleaved(vector_pairs)
    print(f"Vector environments of rosefly/{SCENARIO}-v0 (gymnasium.make_vec, {v['steps']} steps each, no episode "
          f"ends in the timed steps, the variants taking turns every {CHUNK} steps); {vector_pairs} pairs, medians:")
    sync_over = statistics.median(v["sync_over"])
    print(f"  SyncVectorEnv({v['sync_envs']}): {v['sync_cpu']:.0f} sub-env steps per CPU s against one env's "
          f"{v['one_cpu']:.0f}: {100 * sync_over:.1f} % beyond the env's step ({_trust(v['sync_over'])})   "
          f"target <= {100 * TARGET_SYNC:.0f} %")
    print(f"    of which the vector's machinery (against the {v['sync_envs']} envs stepped in turn by a plain loop): "
          f"{100 * statistics.median(v['sync_over_turns']):.1f} % ({_trust(v['sync_over_turns'])}); "
          f"{v['sync_envs']} FDMs in memory instead of one (the loop against one env): "
          f"{100 * statistics.median(v['turns_over_one']):.1f} %")
    print(f"  rosefly's ParallelVectorEnv({v['sync_envs']}, workers=0) (every sub-env in this process, its infos from its "
          f"scalars): {100 * statistics.median(v['in_process_over']):.1f} % beyond the env's step "
          f"({_trust(v['in_process_over'])})   target <= {100 * TARGET_SYNC:.0f} %")
    speedup, burn = statistics.median(v["async_speedup"]), statistics.median(v["burn_speedup"])
    print(f"  AsyncVectorEnv(2): {v['async_wall']:.0f} env steps per wall s against one env's {v['one_wall']:.0f}: "
          f"{speedup:.2f}x ({_trust(v['async_speedup'], percent=False)})   target >= {TARGET_ASYNC}x on 2 quiet cores")
    ours = statistics.median(v["parallel_speedup"])
    print(f"  rosefly's ParallelVectorEnv(2) (this process steps one, a worker the other; shared memory): {ours:.2f}x "
          f"({_trust(v['parallel_speedup'], percent=False)})   target >= {TARGET_ASYNC}x on 2 quiet cores; its speed-up / "
          f"the burn's: {ours / burn:.2f}")
    lockstep = statistics.median(v["lockstep_burn"])
    print(f"    the same ParallelVectorEnv(2) over a pure-Python burn of one env step's CPU ({v['burn_step_us']:.0f} us) "
          f"a step: {lockstep:.2f}x ({_trust(v['lockstep_burn'], percent=False)}): what lockstep steps of that length "
          f"get from this machine's second core; the env's / the burn's: {ours / lockstep:.2f}")
    print(f"    AsyncVectorEnv(2)'s own round trip, over environments that do nothing: {v['round_trip_us']:.0f} us a step")
    print(f"    reference, a pure-Python CPU burn on a 2-process pool in the same pairs: {burn:.2f}x "
          f"(the second core this machine had to give); the env's speed-up / the burn's: {speedup / burn:.2f}")
    print(f"    CPU time a step: a worker's {v['worker_us']:.0f} us a sub-env step (one env in this process "
          f"{1e6 / v['one_cpu']:.0f} us), the main process's {v['main_us']:.0f} us a vector step: at these costs "
          f"at most {statistics.median(v['projected']):.2f}x (2 x one env's step / (a worker's + the main's), "
          "no wake-up latency; a worker that sleeps between steps on a loaded machine wakes to cold caches)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS)
    parser.add_argument("--vector-pairs", type=int, default=VECTOR_PAIRS, help="0: no vector environments")
    arguments = parser.parse_args()
    main(arguments.pairs, arguments.vector_pairs)
