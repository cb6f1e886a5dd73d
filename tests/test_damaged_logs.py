"""Damaged, truncated and unfinished flight logs, and the sweep of what killed runs leave behind.

Real logs of real JSBSim flights, damaged for real: single bit flips at hundreds of positions,
truncation at many lengths, a flight killed with SIGKILL in the middle. Every flipped bit must be
found (the reader checks the data-section and summary CRCs, which together cover every byte) or
leave every decoded value unchanged; the old reader replayed a flipped bit as an airspeed of
4330 m/s.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rosefly.sim.logs.files import open_partial, sweep_stale
from rosefly.sim.logs.reader import FlightLog, read_flight_log, recover_partial_log
from rosefly.sim.logs.schema import FlightLogError

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
ROSEFLY = [sys.executable, "-m", "rosefly.sim.cli"]
ENV = {**os.environ, "CI": "1", "OPENBLAS_NUM_THREADS": "1"}

# Seeded: the same positions every run. 400 random bits plus every bit of the first and last
# 64 bytes (magic, header, DataEnd, summary offsets, footer) take ~2 s.
FLIPS = 400


def _scenario(folder: Path) -> Path:
    """A copy of radar_symmetric (a real 255 s flight, ~9 chunks of log) in ``folder``."""
    path = folder / "radar_symmetric.toml"
    path.write_text((SCENARIOS / "radar_symmetric.toml").read_text())
    return path


@pytest.fixture(scope="module")
def real_log(tmp_path_factory) -> Path:
    """A real flight's log: radar_symmetric, 255 s of flight in ~9 chunks of 64 KiB."""
    from rosefly.sim.flight import fly
    from rosefly.sim.scenario import load_scenario

    folder = tmp_path_factory.mktemp("real")
    result = fly(load_scenario(_scenario(folder)), logs_dir=folder)
    return result.log_path


def _same_values(a: FlightLog, b: FlightLog) -> bool:
    if (a.metadata, a.statuses, a.threats, a.scenario_text) != (b.metadata, b.statuses, b.threats, b.scenario_text):
        return False
    if a.vehicles.keys() != b.vehicles.keys():
        return False
    for name, track in a.vehicles.items():
        other = b.vehicles[name]
        if track.states.keys() != other.states.keys():
            return False
        if not all(np.array_equal(track.states[k], other.states[k], equal_nan=True) for k in track.states):
            return False
        if (track.plan is None) != (other.plan is None):
            return False
        if track.plan is not None and not (np.array_equal(track.plan.path, other.plan.path)
                                           and track.plan.cost == other.plan.cost):
            return False
    return True


def test_every_flipped_bit_is_found_or_changes_nothing(real_log, tmp_path):
    data = real_log.read_bytes()
    good = read_flight_log(real_log)
    rng = random.Random(9)
    positions = sorted({rng.randrange(len(data)) for _ in range(FLIPS)} | set(range(64))
                       | set(range(len(data) - 64, len(data))))
    damaged = tmp_path / "damaged.mcap"
    unseen = []
    for position in positions:
        for bit in ((rng.randrange(8),) if 64 <= position < len(data) - 64 else range(8)):
            flipped = bytearray(data)
            flipped[position] ^= 1 << bit
            damaged.write_bytes(flipped)
            try:
                log = read_flight_log(damaged)
            except FlightLogError as error:
                message = str(error)
                assert message.startswith(str(damaged)) and "\n" not in message, message
                continue
            if not _same_values(log, good):
                unseen.append((position, bit))
    assert unseen == [], f"flipped bits read back as different values: {unseen[:10]}"


def test_truncated_logs_are_a_clear_error_at_every_length(real_log, tmp_path):
    data = real_log.read_bytes()
    lengths = sorted({0, 1, 7, 8, 9, 100, len(data) - 1, len(data) - 8, len(data) - 9}
                     | {len(data) * k // 37 for k in range(1, 37)})
    truncated = tmp_path / "truncated.mcap"
    for length in lengths:
        truncated.write_bytes(data[:length])
        with pytest.raises(FlightLogError) as error:
            read_flight_log(truncated)
        message = str(error.value)
        assert message.startswith(str(truncated)) and "\n" not in message
        assert ("truncated" in message) or ("no MCAP magic" in message), message
        if length >= 8:  # the same bytes named as a killed flight leaves them
            partial = truncated.with_name("truncated.mcap.partial")
            partial.write_bytes(data[:length])
            with pytest.raises(FlightLogError, match=r"truncated\.mcap\.partial: an unfinished flight log"):
                read_flight_log(partial)


def test_replay_of_a_damaged_log_exits_2_with_one_line(real_log, tmp_path):
    data = bytearray(real_log.read_bytes())
    data[len(data) // 2] ^= 0x10  # in the middle of the states' chunk
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(data)
    done = subprocess.run([*ROSEFLY, "replay", str(damaged)], capture_output=True, text=True, env=ENV,
                          cwd=tmp_path, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(damaged) in lines[0] and "fails its CRC" in lines[0], done.stderr
    assert not (tmp_path / "damaged.rrd").exists() and not list(tmp_path.glob("*.partial"))


def _fly_and_kill(scenario: Path, logs: Path) -> Path:
    """Start ``rosefly fly`` and SIGKILL it once its .partial log holds a few complete chunks of states."""
    process = subprocess.Popen([*ROSEFLY, "fly", str(scenario), "--logs", str(logs)], env=ENV,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    partial = logs / "radar_symmetric.mcap.partial"
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and process.poll() is None:
            # the first chunk holds the plan (~116 kB compressed), each next one ~140 ticks (~38 kB)
            if partial.exists() and partial.stat().st_size > 250_000:
                break
            time.sleep(0.02)
        assert process.poll() is None, "the flight ended before it could be killed"
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait(timeout=60)
        process.stderr.close()
    assert partial.exists() and not (logs / "radar_symmetric.mcap").exists()
    return partial


def test_a_killed_flight_leaves_a_partial_log_that_is_recognised_recovered_and_swept(tmp_path):
    logs = tmp_path / "logs"
    scenario = _scenario(tmp_path)
    partial = _fly_and_kill(scenario, logs)
    work = [p for p in logs.iterdir() if p.name.startswith(".radar_symmetric-jsbsim-")]
    assert len(work) == 1 and work[0].is_dir()

    with pytest.raises(FlightLogError, match=r"radar_symmetric\.mcap\.partial: an unfinished flight log .*"
                                             r"recover_partial_log"):
        read_flight_log(partial)
    recovered = recover_partial_log(partial)
    assert recovered.metadata["flight_status"] == "partial" and recovered.failed
    assert recovered.scenario_text == scenario.read_text()
    track = recovered.vehicles["c172"]
    assert track.plan is not None and len(recovered.threats) == 1
    time_s = track.states["time"]
    # a 64 KiB chunk holds ~140 ticks of 0.2 s: at least one complete chunk was on disk
    assert len(time_s) >= 100 and np.all(np.diff(time_s) > 0) and np.all(np.isfinite(track.states["airspeed"]))

    # The next run in that folder removes what the killed one left, and says so.
    os.utime(partial, (time.time() - 10, time.time() - 10))  # older than the sweep's grace time
    os.utime(work[0], (time.time() - 10, time.time() - 10))
    done = subprocess.run([*ROSEFLY, "fly", str(scenario), "--logs", str(logs)],
                          capture_output=True, text=True, env=ENV, timeout=300)
    assert done.returncode in (0, 1), done.stderr
    assert f"removed {partial}, left by a run that died" in done.stderr
    assert f"removed {work[0]}, left by a run that died" in done.stderr
    assert not partial.exists() and not work[0].exists()
    assert not [p for p in logs.iterdir() if p.name.startswith(".") or p.name.endswith(".partial")]


def test_sweep_spares_what_a_live_process_is_writing(tmp_path):
    old = time.time() - 10
    stale = tmp_path / "dead.mcap.partial"
    stale.write_bytes(b"\x89MCAP0\r\n")
    stale_work = tmp_path / ".dead-jsbsim-abc123"
    stale_work.mkdir()
    (stale_work / "output.csv").write_text("x")
    # A live writer: another process holds the lock of its partial and of its work folder.
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from pathlib import Path; from rosefly.sim.logs.files import open_partial, lock_folder\n"
        f"f = open_partial(Path({str(tmp_path / 'live.mcap')!r})); f.write(b'x'); f.flush()\n"
        f"Path({str(tmp_path / '.live-jsbsim-xyz')!r}).mkdir(); lock = lock_folder(Path({str(tmp_path / '.live-jsbsim-xyz')!r}))\n"
        "print('ready', flush=True); sys.stdin.read()")], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        env=ENV)
    try:
        assert holder.stdout.readline().strip() == "ready"
        for path in (stale, stale_work, tmp_path / "live.mcap.partial", tmp_path / ".live-jsbsim-xyz"):
            os.utime(path, (old, old))
        assert sweep_stale(tmp_path) == [tmp_path / ".dead-jsbsim-abc123", stale]
        assert (tmp_path / "live.mcap.partial").exists() and (tmp_path / ".live-jsbsim-xyz").is_dir()
        # and a second writer of the same file is refused while the first lives
        with pytest.raises(OSError, match="live.mcap.partial cannot be written: another running process"):
            open_partial(tmp_path / "live.mcap")
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    # once its writer is gone, it is stale
    assert sweep_stale(tmp_path) == [tmp_path / ".live-jsbsim-xyz", tmp_path / "live.mcap.partial"]
    assert sweep_stale(tmp_path / "missing") == []


def test_the_temporary_sweep_takes_what_dead_processes_left_and_spares_a_live_aircraft_folder(tmp_path):
    """A killed process leaves its aircraft folder (with the holds) and its campaign work folder in
    the temporary folder; a live one holds a lock on its own (here a real JSBSim aircraft folder,
    built by a child process whose TMPDIR is ``tmp_path``)."""
    from rosefly.sim.logs.files import sweep_stale_temporary

    old = time.time() - 10
    dead = [tmp_path / "rosefly-jsbsim-aircraft-dead1", tmp_path / ".rosefly-campaign-dead2"]
    for folder in dead:
        (folder / "inner").mkdir(parents=True)
        os.utime(folder, (old, old))
    young = tmp_path / ".rosefly-campaign-young"
    young.mkdir()  # within the grace time: perhaps a process that has not taken its lock yet
    other = tmp_path / "someone-elses-folder"
    other.mkdir()
    os.utime(other, (old, old))
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys; from rosefly.aircraft.holds import aircraft_path\n"
        "print(aircraft_path('c172x', 12).parent.parent, flush=True); sys.stdin.read()")],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env={**ENV, "TMPDIR": str(tmp_path)})
    try:
        live = Path(holder.stdout.readline().strip())
        assert live.parent == tmp_path and live.name.startswith("rosefly-jsbsim-aircraft-")
        os.utime(live, (old, old))
        assert sweep_stale_temporary(tmp_path) == sorted(dead)
        assert live.is_dir() and young.is_dir() and other.is_dir()
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    assert not live.exists()  # its process removed it on the way out
    os.utime(young, (old, old))
    assert sweep_stale_temporary(tmp_path) == [young] and other.is_dir()
    assert sweep_stale_temporary(tmp_path / "missing") == []


def _prefix_of(recovered: FlightLog, good: FlightLog) -> bool:
    """Every recovered column is the start of the complete log's column, value for value."""
    for name, track in recovered.vehicles.items():
        states = good.vehicles[name].states
        for key, column in track.states.items():
            if not np.array_equal(column, states[key][:len(column)], equal_nan=True):
                return False
    return True


def test_a_partial_log_recovers_a_prefix_of_the_flight_and_never_a_damaged_value(real_log, tmp_path):
    # The first 60% of a real log, as a killed flight leaves it: what is recovered is exactly the
    # start of the complete flight, named after its attachment. Then bits flipped at 300 seeded
    # places in it: each recovery is refused or still an exact prefix (the chunk CRCs stop it at
    # the first damaged chunk; unchecked, a flipped bit in a chunk is read as a wrong value).
    data = real_log.read_bytes()
    good = read_flight_log(real_log)
    partial = tmp_path / "radar_symmetric.mcap.partial"
    cut = data[:len(data) * 6 // 10]
    partial.write_bytes(cut)
    recovered = recover_partial_log(partial)
    assert recovered.metadata == {"scenario": "radar_symmetric", "scenario_file": "radar_symmetric.toml",
                                  "flight_status": "partial"}
    assert len(recovered.vehicles["c172"].states["time"]) > 100 and _prefix_of(recovered, good)
    rng = random.Random(13)
    damaged_values = []
    for position in sorted(rng.randrange(64, len(cut)) for _ in range(300)):
        flipped = bytearray(cut)
        flipped[position] ^= 1 << rng.randrange(8)
        partial.write_bytes(flipped)
        try:
            log = recover_partial_log(partial)
        except FlightLogError as error:
            assert str(error).startswith(f"{partial}: ") and "\n" not in str(error)
            continue
        if not _prefix_of(log, good):
            damaged_values.append(position)
    assert damaged_values == [], f"flipped bits recovered as wrong values at {damaged_values[:10]}"


@pytest.mark.parametrize("content, message", [
    (None, r": no such flight log$"),  # as read_flight_log says it
    (b"PK\x03\x04 not a log", r": not an MCAP file \(no MCAP magic at its start\); nothing can be recovered$"),
    (b"\x89MCAP0\r\n", r": an unfinished flight log too short to hold its scenario; nothing can be recovered$"),
])
def test_what_cannot_be_recovered_says_why(tmp_path, content, message):
    partial = tmp_path / "gone.mcap.partial"
    if content is not None:
        partial.write_bytes(content)
    with pytest.raises(FlightLogError, match="^" + str(partial).replace(".", r"\.") + message):
        recover_partial_log(partial)


def test_a_file_that_is_not_mcap_is_named_so_whatever_its_length(real_log, tmp_path):
    # shorter and longer than the 8-byte magic; the log's own bytes with its magic changed
    data = real_log.read_bytes()
    for content in (b"PK\x03", b"PK\x03\x04" + bytes(96), b"\x89MCAQ0\r\n" + data[8:]):
        other = tmp_path / "other.mcap"
        other.write_bytes(content)
        with pytest.raises(FlightLogError) as error:
            read_flight_log(other)
        assert str(error.value) == f"{other}: not an MCAP file (no MCAP magic at its start)"


def test_what_a_log_gives_back_cannot_be_changed_by_accident(real_log):
    # read-only arrays: a caller that writes into a column gets an error, not a silently edited log
    log = read_flight_log(real_log)
    track = log.vehicles["c172"]
    arrays = [*track.states.values(), track.plan.path]
    assert arrays and all(not a.flags.writeable for a in arrays)
    with pytest.raises(ValueError, match="read-only"):
        track.states["airspeed"][0] = 0.0
