"""The scheduler of batches and campaigns (sim.runs.scheduler) on its own: real worker processes, a real
SIGINT, a worker killed by its own task, and the progress display on a real pseudo-terminal and off one.
The reports read and never fly: no module of sim/reports imports the flight or the runs."""

from __future__ import annotations

import ast
import io
import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil

from rosefly.sim.runs import interrupts
from rosefly.sim.runs.scheduler import Progress, Tally, Task, Why, run_tasks

REPO = Path(__file__).resolve().parent.parent
ROSEFLY = [sys.executable, "-c", "import sys; from rosefly.sim.cli import main; sys.exit(main())"]


def squares_slowly(ks: list[int], seconds: float) -> dict[int, int]:
    """``k * k`` for each ``k``, ``seconds`` apiece; the ones not reached when a stop is requested are left out.
    A task holding 13 kills its own worker process (as a crash in JSBSim would)."""
    if 13 in ks:
        os.kill(os.getpid(), signal.SIGKILL)
    out = {}
    for k in ks:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if interrupts.stop_requested():
                return out
            time.sleep(0.005)
        out[k] = k * k
    return out


class Collected:
    """What came back of a run of tasks, through the scheduler's two callbacks."""

    def __init__(self, interrupt_after: int | None = None) -> None:
        self.results: dict[int, int] = {}
        self.failures: dict[tuple[int, ...], Why] = {}
        self.interrupt_after = interrupt_after
        self.workers: list[psutil.Process] = []

    def on_result(self, task: Task, result: dict[int, int]) -> Tally:
        self.results.update(result)
        if self.interrupt_after is not None and len(self.results) >= self.interrupt_after:
            self.interrupt_after = None
            self.workers = [p for p in psutil.Process().children() if "resource_tracker" not in _cmdline(p)]
            os.kill(os.getpid(), signal.SIGINT)  # a real Ctrl-C, to this process
        return Tally(len(result))

    def on_failure(self, task: Task, exc: BaseException | None, why: Why) -> Tally:
        self.failures[tuple(task.args[0])] = why
        return Tally(len(task.args[0]), len(task.args[0]))


def _cmdline(process: psutil.Process) -> str:
    try:
        return " ".join(process.cmdline())
    except psutil.Error:
        return ""


def _tasks(ks: list[int], seconds: float, size: int = 1) -> list[Task]:
    return [Task(ks[i], (ks[i:i + size], seconds), units=len(ks[i:i + size])) for i in range(0, len(ks), size)]


def _split(task: Task) -> list[Task]:
    return [Task(k, ([k], task.args[1])) for k in task.args[0]]


def test_a_run_stopped_by_a_real_sigint_resumes_to_the_same_results():
    ks = list(range(8))
    stopped = Collected(interrupt_after=2)
    signame = run_tasks(_tasks(ks, 0.4), squares_slowly, on_result=stopped.on_result,
                        on_failure=stopped.on_failure, jobs=2)
    assert signame == "SIGINT" and not stopped.failures
    assert 2 <= len(stopped.results) < len(ks)
    assert not interrupts.stop_requested()  # cleared for what comes next in this process
    assert len(stopped.workers) >= 2
    assert not psutil.wait_procs(stopped.workers, timeout=5)[1]  # the pool's workers ended with the run
    resumed = Collected()
    todo = [k for k in ks if k not in stopped.results]
    assert run_tasks(_tasks(todo, 0.0), squares_slowly, on_result=resumed.on_result,
                     on_failure=resumed.on_failure, jobs=2) is None
    whole = Collected()
    run_tasks(_tasks(ks, 0.0), squares_slowly, on_result=whole.on_result, on_failure=whole.on_failure, jobs=2)
    assert {**stopped.results, **resumed.results} == whole.results == {k: k * k for k in ks}


def test_a_worker_that_dies_fails_only_its_own_task_and_the_pool_is_rebuilt():
    """Chunks of two on two workers; the chunk holding 13 kills its worker: every chunk in the broken pool
    is split in its parts, the part that kills again is flown alone and failed, all the others come back."""
    ks = [10, 11, 12, 13, 14, 15, 16, 17]
    got = Collected()
    assert run_tasks(_tasks(ks, 0.05, size=2), squares_slowly, on_result=got.on_result, on_failure=got.on_failure,
                     jobs=2, split=_split) is None
    assert got.failures == {(13,): Why.WORKER_DIED}
    assert got.results == {k: k * k for k in ks if k != 13}


def test_a_caller_s_executor_that_breaks_is_not_retried():
    from concurrent.futures import ProcessPoolExecutor

    got = Collected()
    with ProcessPoolExecutor(max_workers=1) as pool:
        run_tasks(_tasks([1, 13], 0.0), squares_slowly, on_result=got.on_result, on_failure=got.on_failure,
                  jobs=1, executor=pool)
    assert got.results == {1: 1} and got.failures == {(13,): Why.NOT_OURS}


def test_the_progress_display_is_silent_off_a_terminal():
    buffer = io.StringIO()
    progress = Progress(buffer, 10, initial=2, failed=1, unit="run")
    progress.advance(Tally(3, 1), "x.toml")
    progress.tick()
    progress.close()
    assert buffer.getvalue() == "" and (progress.done, progress.failed) == (5, 2)
    Progress(None, 3).close()  # no stream at all: nothing to write to


def _read_terminal(master: int, until: float, process: subprocess.Popen | None = None) -> str:
    chunks = []
    while time.monotonic() < until:
        ready, _, _ = select.select([master], [], [], 0.1)
        if ready:
            try:
                data = os.read(master, 4096)
            except OSError:  # the terminal's other end closed
                break
            if not data:
                break
            chunks.append(data)
        elif process is not None and process.poll() is not None:
            break
    return b"".join(chunks).decode(errors="replace")


def test_the_progress_display_shows_count_rate_and_eta_on_a_terminal():
    master, slave = os.openpty()
    try:
        stream = os.fdopen(slave, "w", encoding="utf-8", closefd=False)
        progress = Progress(stream, 4, initial=1, unit="run")
        time.sleep(0.3)
        progress.advance(Tally(2, 1), "c.toml")
        progress.close()
        stream.flush()
        text = _read_terminal(master, time.monotonic() + 2.0)
    finally:
        os.close(master)
        os.close(slave)
    last = text.replace("\r", "\n").strip().splitlines()[-1]
    assert "3/4" in last and "failed=1" in last, last
    assert re.search(r"\d\d:\d\d<\d\d:\d\d", last), last  # elapsed < ETA
    assert re.search(r"(run/s|s/run)", last), last  # the rate


def test_rosefly_batch_on_a_terminal_shows_the_progress_line(tmp_path):
    """The command line's stderr a real pseudo-terminal: the progress line counts the scenarios done."""
    master, slave = os.openpty()
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    try:
        process = subprocess.Popen([*ROSEFLY, "batch", str(REPO / "scenarios" / "radar_asymmetric_ov10.toml"),
                                    "-j", "1", "--no-report", "--logs", str(tmp_path / "logs")], stdin=subprocess.DEVNULL,
                                   stdout=subprocess.DEVNULL, stderr=slave, env=env, cwd=tmp_path)
        os.close(slave)
        text = _read_terminal(master, time.monotonic() + 240.0, process)
        assert process.wait(timeout=60) == 0, text
    finally:
        os.close(master)
    assert "1/1" in text and "scenario" in text and "failed=0" in text, text


def test_the_reports_only_read_they_never_import_the_flight_or_the_runs():
    """No module of sim/reports imports sim.flight or sim.runs (rendezvous_report, being moved, aside)."""
    flying = ("rosefly.sim.flight", "rosefly.sim.runs")
    for path in sorted((REPO / "sim" / "reports").glob("*.py")):
        if path.name == "rendezvous_report.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = "rosefly.sim.reports" if node.level == 1 else "rosefly.sim" if node.level == 2 else ""
                module = ".".join(filter(None, (base, node.module))) if node.level else node.module or ""
                names = [f"{module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                module, names = "", [a.name for a in node.names]
            else:
                continue
            for name in [module, *names]:
                assert not name.startswith(flying), f"{path.name} imports {name}"
