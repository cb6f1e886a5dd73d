"""Benchmark: a campaign of short flights on all cores against the ideal, parallel efficiency next to a
CPU-burn reference, Dask's overhead, per-flight overhead and a worker's memory over many runs.

The campaign is tests/test_campaign.py's short one (a c172x 3 km from a radar, about 77 s flown,
9,400 FDM steps, with wind, turbulence, start, heading and threat-position dispersions). Measured in
this one run:

* issue 21's restated targets (:func:`restated_targets`): the campaign against a bare-JSBSim
  reference doing the same per-run loads, trims and steps on the same cores (target >= 0.85), and a
  Dask LocalCluster against the process pool (target >= 0.9), each the median of rounds in rotating
  order with its interval;
* the *ideal*: the FDM steps the campaign flew (its records' flight times / dt, summed) at the
  bare ``fdm.run()`` rate of this machine now (CPU time, best of a few), divided by the cores;
  the campaign's wall time on a process pool of one worker per core, against it (issue 13's target
  0.8, restated by issue 21 against a reference that loads and trims as a campaign does, below);
  and the same ideal at the bare rate each process gets while every core runs bare ``fdm.run()``
  at once (what all the cores can give JSBSim; less than one process alone on hyperthreads);
* one worker process flying all the runs, then two: the parallel efficiency ``T1 / (2 T2)``
  (target >= 0.9), next to the same ratio for a pure-Python CPU burn run just before, which shows
  how much of two cores the machine gives now (another tenant drops it);
* the same campaign on a Dask LocalCluster of one worker per core, and the scheduler's overhead:
  its tasks times the round trip of a no-op task, as a share of the campaign (target < 1 %);
* the single worker's RSS after its first chunk and at the end (target: growth < 50 MB over 1000 runs);
* per-flight overhead in one process: set-up (loading, trim, log closing; the plan is made once per
  campaign, as the campaign does) and the campaign's own work per run (drawing, records), CPU time.

``ROSEFLY_BENCH_CAMPAIGN_RUNS`` (default 1000) sets the number of runs.
"""

from __future__ import annotations

import math
import os
import statistics
import tempfile
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import psutil

from benchmarks.bench_aircraft import bare_rate

__all__ = ["main"]

RUNS = int(os.environ.get("ROSEFLY_BENCH_CAMPAIGN_RUNS", "1000"))
DT = 1.0 / 120.0


def _campaign_file(folder: Path, runs: int) -> Path:
    from tests.test_campaign import campaign_text

    path = folder / "short_campaign.toml"
    path.write_text(campaign_text(runs), encoding="utf-8")
    return path


def _burn(n: int) -> float:
    """A pure-Python CPU burn (no memory traffic to speak of)."""
    x = 0.0
    for i in range(n):
        x += math.sin(i) * 1e-9
    return x


def _burn_ratio(items: int = 8, n: int = 1_500_000) -> float:
    """Speed-up of ``items`` burns on a 2-process pool against one process, now."""
    with ProcessPoolExecutor(1) as one:
        start = time.perf_counter()
        list(one.map(_burn, [n] * items))
        t1 = time.perf_counter() - start
    with ProcessPoolExecutor(2) as two:
        list(two.map(_burn, [1000] * 2))  # start both workers first
        start = time.perf_counter()
        list(two.map(_burn, [n] * items))
        t2 = time.perf_counter() - start
    return t1 / t2


def _bare_busy(folder: str, barrier: "threading.Barrier | None" = None, steps: int = 100_000) -> float:
    """Bare ``fdm.run()`` steps per CPU second in this process, started at the barrier if given."""
    from benchmarks.bench_aircraft import stock_executive

    run = stock_executive(Path(folder)).run
    if barrier is not None:
        barrier.wait()  # every worker's executive loaded: the loops overlap
    start = time.process_time()
    for _ in range(steps):
        run()
    return steps / (time.process_time() - start)


def _bare_alone_and_busy(folder: Path, cores: int, rounds: int = 3) -> tuple[float, float]:
    """Bare ``fdm.run()`` steps per CPU second of one process alone, and of each while every core runs one.

    The same loop and statistic both ways (median over ``rounds`` of alternating measurements; the
    busy rate is the mean of the workers, which a barrier starts together): what the cores give
    JSBSim when all are busy, less than one process alone gets on cores that are hyperthreads of
    fewer physical cores or share a cache.
    """
    import multiprocessing

    alone, busy = [], []
    with multiprocessing.Manager() as manager, ProcessPoolExecutor(cores) as pool:
        list(pool.map(_burn, [200_000] * cores))  # every worker started and warm
        for _ in range(rounds):
            alone.append(pool.submit(_bare_busy, str(folder)).result())
            barrier = manager.Barrier(cores)
            busy.append(statistics.mean(f.result() for f in [pool.submit(_bare_busy, str(folder), barrier)
                                                             for _ in range(cores)]))
    return statistics.median(alone), statistics.median(busy)


class _RssWatch:
    """Samples the resident set size of an executor's worker processes every 0.5 s."""

    def __init__(self, executor: ProcessPoolExecutor) -> None:
        self.executor, self.samples = executor, {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        from rosefly.sim.runs.executors import worker_pids

        while not self._stop.wait(0.5):
            for pid in worker_pids(self.executor):
                try:
                    self.samples.setdefault(pid, []).append((time.monotonic(), psutil.Process(pid).memory_info().rss))
                except psutil.Error:
                    pass

    def __enter__(self) -> "_RssWatch":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def _workers_cpu(executor: ProcessPoolExecutor) -> float:
    """CPU time (user + system) of a pool's live workers so far, s."""
    from rosefly.sim.runs.executors import worker_pids

    total = 0.0
    for pid in worker_pids(executor):
        t = psutil.Process(pid).cpu_times()
        total += t.user + t.system
    return total


def _dask_cpu() -> float:
    """This (Dask worker) process's CPU time so far, s."""
    t = psutil.Process().cpu_times()
    return t.user + t.system


def _pool(workers: int) -> ProcessPoolExecutor:
    from rosefly.sim.runs.interrupts import worker_init

    return ProcessPoolExecutor(max_workers=workers, initializer=worker_init, initargs=(os.getpid(),))


def _steps(folder: Path) -> int:
    from rosefly.sim.runs.campaign import CAMPAIGN_PARQUET, read_records

    return round(sum(r["flight_time"] / DT for r in read_records(folder / CAMPAIGN_PARQUET)))


def _overhead(path: Path, folder: Path, k: int = 20) -> dict[str, float]:
    """Per-flight set-up CPU (the fly call less its loop) and the campaign's own CPU per run."""
    from rosefly.sim.dispersions import realise
    from rosefly.sim.flight import fly
    from rosefly.sim.missions import plan_scenario
    from rosefly.sim.runs.campaign import campaign_scenario, fly_runs

    scenario = campaign_scenario(path)
    tasks = plan_scenario(scenario)  # once, as a campaign's worker does
    setup, direct, campaign, draw, flies = [], [], [], [], []
    for _ in range(3):  # interleaved: a busy machine slows both alike; the least of each
        calls = 0.0
        for i in range(k):
            start = time.process_time()
            r = realise(scenario, scenario.dispersions, i)
            drawn = time.process_time()
            result = fly(scenario, logs_dir=folder, log_name=f"o{i}.mcap", realisation=r, log=False, tasks=tasks)
            end = time.process_time()
            calls += end - start
            draw.append(drawn - start)
            flies.append(end - drawn)
            setup.append(end - drawn - result.loop_cpu_seconds)
        direct.append(calls / k)
        start = time.process_time()
        fly_runs(scenario.text, str(path), list(range(k)), scenario.dispersions.seed)
        campaign.append((time.process_time() - start) / k)
    return {"setup": min(setup), "call": statistics.median(flies), "draw": statistics.median(draw),
            "campaign": min(campaign) - min(direct)}


RESTATED_RUNS = int(os.environ.get("ROSEFLY_BENCH_RESTATED_RUNS", "200"))
"""Runs of each campaign of the restated targets' rounds."""
ROUNDS = 7  # pairs for the medians: their distribution-free interval is then the 1st to 7th, 98.4 %
REFERENCE_TARGET = 0.85
DASK_TARGET = 0.9


def _bare_runs(folder: str, steps: list[int]) -> int:
    """The bare-JSBSim reference of a campaign task: per run, load and trim the stock c172x and step
    ``fdm.run()`` as often as that run flew (no guidance, holds, meters, records)."""
    from benchmarks.bench_aircraft import stock_executive

    for n in steps:
        run = stock_executive(Path(folder)).run
        for _ in range(n):
            run()
    return len(steps)


def _interval_text(values: list[float]) -> str:
    from benchmarks.timing import median_interval

    interval = median_interval(values)
    if interval is None:
        return f"median {statistics.median(values):.3f} (too few rounds for an interval)"
    return (f"median {statistics.median(values):.3f}, {100 * interval[2]:.1f} % interval {interval[0]:.3f}-"
            f"{interval[1]:.3f} (rounds {min(values):.3f}-{max(values):.3f})")


def restated_targets(folder: Path, cores: int, runs: int = RESTATED_RUNS, rounds: int = ROUNDS) -> dict[str, list[float]]:
    """Issue 21's targets, each a ratio of wall times measured in interleaved rounds on all cores.

    Every round flies the campaign of ``runs`` runs on a process pool of one worker per core,
    runs its bare-JSBSim reference (:func:`_bare_runs`: the same loads, trims and FDM steps per
    run, in tasks of the same size) on the same pool, and flies the campaign again on a Dask
    LocalCluster of as many workers, in an order that rotates from round to round. Returns the
    per-round ratios: ``reference`` (reference / campaign, target >= 0.85) and ``dask`` (pool /
    Dask, target >= 0.9).
    """
    from rosefly.sim.runs.campaign import CAMPAIGN_PARQUET, chunk_size, read_records, run_campaign
    from rosefly.sim.runs.executors import dask_executor

    (folder / "restated").mkdir(parents=True, exist_ok=True)
    path = _campaign_file(folder / "restated", runs)
    chunk = chunk_size(runs, cores)
    ratios: dict[str, list[float]] = {"reference": [], "dask": []}
    with _pool(cores) as pool, dask_executor("local", cores) as dask:
        list(pool.map(_burn, [200_000] * cores))  # every worker started
        first = run_campaign(path, executor=pool, jobs=cores, chunk=chunk, logs_dir=folder / "restated" / "warm",
                             report=False)
        records = sorted(read_records(folder / "restated" / "warm" / CAMPAIGN_PARQUET), key=lambda r: r["run"])
        steps = [round(r["flight_time"] / DT) if math.isfinite(r["flight_time"]) else 0 for r in records]
        tasks = [steps[i:i + chunk] for i in range(0, len(steps), chunk)]
        run_campaign(path, executor=dask, logs_dir=folder / "restated" / "dask-warm", report=False)  # Dask warm

        def campaign(executor, name: str, i: int) -> float:
            return run_campaign(path, executor=executor, jobs=cores, chunk=chunk, report=False,
                                logs_dir=folder / "restated" / f"{name}-{i}").wall_time

        def reference() -> float:
            start = time.perf_counter()
            list(pool.map(_bare_runs, [str(folder)] * len(tasks), tasks))
            return time.perf_counter() - start

        for i in range(rounds):
            order = ["pool", "reference", "dask"][i % 3:] + ["pool", "reference", "dask"][:i % 3]
            times = {}
            for name in order:
                times[name] = reference() if name == "reference" else campaign(pool if name == "pool" else dask, name, i)
            ratios["reference"].append(times["reference"] / times["pool"])
            ratios["dask"].append(times["pool"] / times["dask"])
    print(f"restated targets (issue 21): {rounds} rounds of a {runs}-run campaign ({first.wall_time:.1f} s on a pool "
          f"of {cores}), each round's variants in rotating order, wall times on all {cores} cores:")
    print(f"  campaign against its bare-JSBSim reference (same loads, trims, steps, tasks; same pool): "
          f"{_interval_text(ratios['reference'])}   target >= {REFERENCE_TARGET}")
    print(f"  Dask LocalCluster against the process pool (pool time / Dask time): "
          f"{_interval_text(ratios['dask'])}   target >= {DASK_TARGET}")
    return ratios


def main() -> None:
    """Print the measurements against the targets."""
    from rosefly.sim.runs.campaign import chunk_size, run_campaign
    from rosefly.sim.runs.executors import dask_executor

    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-campaign-") as tmp:
        restated_targets(Path(tmp), cores)
    with tempfile.TemporaryDirectory(prefix="rosefly-bench-campaign-") as tmp:
        folder = Path(tmp)
        path = _campaign_file(folder, RUNS)
        bare = bare_rate(folder, clock=time.process_time)  # steps per CPU second
        over = _overhead(path, folder)
        burn = _burn_ratio()
        with _pool(1) as one, _RssWatch(one) as watch_one:
            one.submit(_burn, 10).result()
            t1 = run_campaign(path, executor=one, jobs=1, chunk=chunk_size(RUNS, 2), logs_dir=folder / "one",
                              report=False).wall_time
        steps = _steps(folder / "one")
        with _pool(2) as two:
            list(two.map(_burn, [10, 10]))
            t2 = run_campaign(path, executor=two, jobs=2, logs_dir=folder / "two", report=False).wall_time
            cpu2 = _workers_cpu(two)
        if cores != 2:
            with _pool(cores) as pool:
                tn = run_campaign(path, executor=pool, jobs=cores, logs_dir=folder / "all", report=False).wall_time
                cpun = _workers_cpu(pool)
        else:
            tn, cpun = t2, cpu2
        bare_after = bare_rate(folder, clock=time.process_time)
        bare_alone, bare_busy = _bare_alone_and_busy(folder, cores)
        with dask_executor("local", cores) as executor:
            client = executor._client
            client.submit(_burn, 10).result()
            start = time.perf_counter()
            for f in [client.submit(_burn, 10, pure=False) for _ in range(200)]:
                f.result()
            per_task = (time.perf_counter() - start) / 200
            before = sum(client.run(_dask_cpu).values())
            result = run_campaign(path, executor=executor, logs_dir=folder / "dask", report=False)
            cpud = sum(client.run(_dask_cpu).values()) - before
            td, tasks = result.wall_time, math.ceil(RUNS / result.chunk)
    rss = max(watch_one.samples.values(), key=len) if watch_one.samples else []
    bare = max(bare, bare_after)
    ideal = steps / bare / cores
    print(f"campaign ({RUNS} short flights: c172x, 3 km from a radar, {steps / RUNS:.0f} FDM steps each; "
          f"bare fdm.run() {bare:.0f} steps per CPU s, best of the start and the end):")
    bare_cpu = steps / bare
    print(f"  ideal on {cores} cores (summed bare time / cores)  {ideal:8.1f} s")
    print(f"  process pool of {cores}                            {tn:8.1f} s   ideal/actual {ideal / tn:.3f}"
          f"   (no target: see the reference above); in CPU time: bare {bare_cpu:.1f} s / workers' {cpun:.1f} s = {bare_cpu / cpun:.3f}")
    busy_ideal = steps / bare_busy / cores
    print(f"  bare fdm.run() with all {cores} cores running it: {bare_busy:.0f} steps per CPU s per process, "
          f"{bare_busy / bare_alone:.3f} of one alone ({bare_alone:.0f}; medians of 3 alternating rounds): "
          f"ideal {busy_ideal:.1f} s, ideal/actual {busy_ideal / tn:.3f}")
    print(f"  Dask LocalCluster of {cores}                       {td:8.1f} s   ideal/actual {ideal / td:.3f}; "
          f"in CPU time {bare_cpu / cpud:.3f}; {tasks} tasks x {per_task * 1e3:.2f} ms no-op round trip = "
          f"{100 * tasks * per_task / td:.3f} % of the campaign (target < 1 %)")
    print(f"  1 worker {t1:.1f} s, 2 workers {t2:.1f} s: parallel efficiency {t1 / (2 * t2):.3f} (target >= 0.9); "
          f"a CPU burn on 2 processes, just before: {burn / 2:.3f}")
    print(f"  per flight, one process, CPU: fly() {over['call'] * 1e3:.1f} ms of which set-up {over['setup'] * 1e3:.1f}"
          f" ms (JSBSim load, trim; the plan made once); drawing the run's world {over['draw'] * 1e3:.2f} ms; "
          f"the campaign's own records and task {over['campaign'] * 1e3:.2f} ms")
    if len(rss) >= 3:
        first = rss[min(len(rss) - 1, max(1, len(rss) // 20))][1]  # after the first ~5 % (imports, caches)
        print(f"  one worker's RSS over its {RUNS} runs: {first / 2**20:.1f} MB after warm-up, {rss[-1][1] / 2**20:.1f}"
              f" MB at the end, growth {(rss[-1][1] - first) / 2**20:.1f} MB (target < 50 MB)")


if __name__ == "__main__":
    main()
