"""Interrupts and dead workers: real signals sent to a real ``rosefly batch`` of real flights.

A batch of four scenarios on two workers: one short flight (3 km from the radar, about 80 s
flown, well under a second of wall time) and three long ones (150 km from the radar, about 3800 s
flown). The signal is sent
once the short flight has finished and two long ones are flying, so the summary holds all three
kinds of record: finished, interrupted in flight, never started.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from rosefly.sim.logs.reader import read_flight_log

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
ROSEFLY = [sys.executable, "-c", "import sys; from rosefly.sim.cli import main; sys.exit(main())"]
# Observed: the batch ends about 1 s after the signal (the flights stop at their next guidance
# tick; the rest is the pool's shutdown and the summary); 15 s leaves room for a loaded machine.
PROMPT = 15.0


def _long(text: str, name: str, east: float) -> str:
    """radar_symmetric moved out to ``east`` m from the radar (the goal at 45 deg), renamed."""
    text = text.replace('name = "radar_symmetric"', f'name = "{name}"')
    text = re.sub(r"^start = .*$", f"start = {{ east = {east}, north = 0.0 }}", text, flags=re.M)
    goal = east / 2 ** 0.5
    text = re.sub(r"^goal = .*$", f"goal = {{ east = {goal:.2f}, north = {goal:.2f} }}", text, flags=re.M)
    text = re.sub(r"^max_length = .*$", f"max_length = {3 * east}", text, flags=re.M)
    return re.sub(r"^timeout = .*$", "timeout = 20000.0", text, flags=re.M)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("scenarios")
    text = (SCENARIOS / "radar_symmetric.toml").read_text()
    (folder / "a_short.toml").write_text(_long(text, "a_short", 3000.0))
    for i in range(3):
        (folder / f"long_{i}.toml").write_text(_long(text, f"long_{i}", 150000.0))
    return folder


def _start(folder: Path, logs: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen([*ROSEFLY, "batch", str(folder), "-j", "2", "--logs", str(logs), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)  # its own process group: a Ctrl-C is sent to the group


def _wait_for(condition, timeout: float, what: str, batch: subprocess.Popen) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if batch.poll() is not None:
            raise AssertionError(f"the batch ended (status {batch.returncode}) before {what}: {batch.stderr.read()}")
        if time.monotonic() > end:
            raise AssertionError(f"no {what} within {timeout} s")
        time.sleep(0.05)


def _descendants(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


@pytest.mark.parametrize("how", ["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_batch_and_writes_what_finished(folder, tmp_path, how):
    """SIGINT to the batch's process group (what Ctrl-C does), SIGTERM to the batch alone (``kill``)."""
    logs = tmp_path / "logs"
    batch = _start(folder, logs)
    try:
        _wait_for(lambda: (logs / "a_short.png").exists() and (logs / "long_1.mcap.partial").exists(), 60,
                  "finished short flight and two long flights started", batch)
        # flying, not still loading and trimming (a busy machine can take longer than the 50 ms
        # poll for that): its log has grown by a block of ticks since it was opened
        opened = (logs / "long_1.mcap.partial").stat().st_size
        _wait_for(lambda: (logs / "long_1.mcap.partial").stat().st_size > opened, 60, "long_1 flying", batch)
        workers = _descendants(batch.pid)
        assert len(workers) >= 2
        sent = time.monotonic()
        if how == "SIGINT":
            os.killpg(batch.pid, signal.SIGINT)
        else:
            os.kill(batch.pid, signal.SIGTERM)
        out, err = batch.communicate(timeout=PROMPT)
        took = time.monotonic() - sent
    finally:
        if batch.poll() is None:
            os.killpg(batch.pid, signal.SIGKILL)
            batch.wait()
    assert batch.returncode == 130, err
    assert "Traceback" not in err, err
    assert err.rstrip().endswith(f"rosefly: interrupted by {how}; the summary lists what finished")
    print(f"{how}: the batch ended {took:.2f} s after the signal")
    # no worker outlives the batch
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive
    summary = json.loads((logs / "summary.json").read_text())
    assert summary["batch"]["interrupted"] == how and summary["batch"]["scenarios"] == 4
    entries = {Path(e["file"]).stem: e for e in summary["scenarios"]}
    assert entries["a_short"]["error"] is None and entries["a_short"]["vehicles"][0]["status"] == "arrived"
    for name in ("long_0", "long_1"):  # flying when the signal came: stopped, their logs closed as such
        entry = entries[name]
        assert entry["error"].startswith(f"interrupted: the batch was stopped by {how}")
        assert [v["status"] for v in entry["vehicles"]] == ["interrupted"]
        log = read_flight_log(Path(entry["log"]))
        assert log.statuses == {"c172": "interrupted"} and not log.failed
        # stopped long before the end of the flight (about 3800 s flown if left alone)
        assert 0 < entry["vehicles"][0]["flight_time"] < 3000
    assert entries["long_2"]["error"] == f"not started: the batch was interrupted by {how}"
    assert entries["long_2"]["vehicles"] == [] and not (logs / "long_2.mcap").exists()
    assert not list(logs.glob("*.partial")) and (logs / "report.md").exists()
    assert f"interrupted by {how}" in (logs / "report.md").read_text()
    assert took < PROMPT


def test_a_killed_worker_fails_only_the_scenario_it_was_flying(folder, tmp_path):
    """``kill -9`` of the worker flying long_0, each time it flies it: long_0 fails after its retry
    alone; the scenario flying beside it is flown again, and every other one flies."""
    logs = tmp_path / "logs"
    files = tmp_path / "scenarios"
    files.mkdir()
    text = (SCENARIOS / "radar_symmetric.toml").read_text()
    for name in ("a_short", "long_0"):
        shutil.copy(folder / f"{name}.toml", files)
    for name in ("m_short", "z_short"):
        (files / f"{name}.toml").write_text(_long(text, name, 3000.0))
    batch = _start(files, logs, "--no-report")
    kills = 0
    try:
        while batch.poll() is None:
            for worker in _descendants(batch.pid):
                try:
                    flying = any(f.path.endswith("long_0.mcap.partial") for f in worker.open_files())
                except psutil.Error:
                    continue
                if flying:
                    worker.kill()
                    worker.wait(5)
                    kills += 1
            time.sleep(0.05)
        out, err = batch.communicate(timeout=60)
    finally:
        if batch.poll() is None:
            os.killpg(batch.pid, signal.SIGKILL)
            batch.wait()
    assert kills == 2  # once beside another flight, once alone: then it is not tried again
    assert batch.returncode == 1 and "Traceback" not in err  # a scenario failed
    summary = json.loads((logs / "summary.json").read_text())
    entries = {Path(e["file"]).stem: e for e in summary["scenarios"]}
    assert entries["long_0"]["error"].startswith("the worker process flying it died when it flew alone")
    assert entries["long_0"]["vehicles"] == []
    for name in ("a_short", "m_short", "z_short"):
        assert entries[name]["error"] is None, entries[name]
        assert [v["status"] for v in entries[name]["vehicles"]] == ["arrived"]
        assert read_flight_log(Path(entries[name]["log"])).statuses == {"c172": "arrived"}
    assert summary["batch"]["failed"] == 1 and "interrupted" not in summary["batch"]
    assert not _descendants(batch.pid)


def test_workers_die_with_a_batch_killed_outright(folder, tmp_path):
    """``kill -9`` of the batch itself (nothing it can catch): its workers are told by the kernel
    (PR_SET_PDEATHSIG), stop their flights, close their logs as interrupted and end."""
    logs = tmp_path / "logs"
    files = tmp_path / "scenarios"
    files.mkdir()
    for name in ("long_0", "long_1"):
        shutil.copy(folder / f"{name}.toml", files)
    batch = _start(files, logs, "--no-report")
    try:
        _wait_for(lambda: len(list(logs.glob("long_*.partial"))) == 2, 60, "two long flights flying", batch)
        workers = _descendants(batch.pid)
        assert len(workers) == 2
        batch.kill()
        batch.communicate(timeout=PROMPT)
        gone, alive = psutil.wait_procs(workers, timeout=PROMPT)
    finally:
        if batch.poll() is None:
            os.killpg(batch.pid, signal.SIGKILL)
            batch.wait()
    assert not alive
    closed = sorted(logs.glob("long_*.mcap"))
    assert [p.name for p in closed] == ["long_0.mcap", "long_1.mcap"] and not list(logs.glob("*.partial"))
    assert [read_flight_log(p).statuses for p in closed] == [{"c172": "interrupted"}] * 2


@pytest.mark.parametrize("how", ["SIGINT", "SIGTERM"])
def test_a_signal_stops_fly_and_closes_its_log_as_interrupted(folder, tmp_path, how):
    """``rosefly fly`` of a long flight: the flight stops at its next tick, the log is final and says
    interrupted, the results are printed and the exit status is 130."""
    logs = tmp_path / "logs"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    run = subprocess.Popen([*ROSEFLY, "fly", str(folder / "long_0.toml"), "--logs", str(logs)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                           start_new_session=True)
    _wait_for(lambda: (logs / "long_0.mcap.partial").exists(), 60.0, "log being written", run)
    time.sleep(0.5)  # well into the flight (about 3800 s of flight in all)
    if how == "SIGINT":
        os.killpg(run.pid, signal.SIGINT)
    else:
        run.send_signal(signal.SIGTERM)
    sent = time.monotonic()
    out, err = run.communicate(timeout=PROMPT)
    assert time.monotonic() - sent < PROMPT
    assert run.returncode == 130, err
    assert f"interrupted by {how}" in err and "Traceback" not in err
    assert "interrupted" in out  # the results table
    log = read_flight_log(logs / "long_0.mcap")
    assert log.statuses == {"c172": "interrupted"} and not log.failed
    assert not (logs / "long_0.mcap.partial").exists()
    assert 0.0 < log.vehicles["c172"].states["time"][-1] < 3000.0
