"""Full disks and I/O errors: every output stops its command at once with one line and exit status 3.

Real full file systems: a small tmpfs mounted for each test (needs root and mount(8); skipped
with the reason otherwise, always unmounted), and /dev/full put under an open file. Real JSBSim
flights and the real command line. What must hold: no traceback, one line naming the file and
the cause, exit status 3, nothing truncated (or empty) under a final name, a flight that hit a
full disk stops at that write instead of flying on, and a flight whose log was complete keeps its
results when only its picture fails.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from rosefly.sim.logs.files import OutputError
from rosefly.sim.logs.reader import read_flight_log, recover_partial_log

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "radar_symmetric.toml"
ROSEFLY = [sys.executable, "-m", "rosefly.sim.cli"]
ENV = {**os.environ, "CI": "1", "OPENBLAS_NUM_THREADS": "1"}
NO_SPACE = os.strerror(28)  # "No space left on device"


@contextlib.contextmanager
def _tmpfs(folder: Path, size: int) -> Iterator[Path]:
    """A tmpfs of ``size`` bytes mounted on ``folder`` (skips the test where it cannot be mounted)."""
    folder.mkdir(parents=True, exist_ok=True)
    mount = shutil.which("mount")
    if mount is None or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root and mount(8)")
    done = subprocess.run([mount, "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield folder
    finally:  # lazily if something still holds a file open
        if subprocess.run(["umount", str(folder)], capture_output=True).returncode != 0:
            subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def _link(path: Path) -> str | None:
    try:
        return os.readlink(path)
    except OSError:  # the descriptor of the listing itself is gone by now
        return None


def _files(folder: Path) -> dict[str, int]:
    """Every file below ``folder`` (hidden ones too) and its size, bytes."""
    return {str(p.relative_to(folder)): p.stat().st_size for p in folder.rglob("*") if p.is_file()}


def _one_error_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr[-3000:]
    assert lines[0].startswith("rosefly: error: ") and "Traceback" not in stderr, stderr[-3000:]
    return lines[0]


@pytest.fixture(scope="module")
def real_log(tmp_path_factory) -> Path:
    """radar_symmetric flown on a normal disk: its log (~480 kB) and picture (~80 kB)."""
    from rosefly.sim.flight import fly
    from rosefly.sim.scenario import load_scenario

    return fly(load_scenario(SCENARIO), logs_dir=tmp_path_factory.mktemp("real")).log_path


def test_fly_on_a_full_disk_stops_at_the_failed_write_with_exit_3(tmp_path, real_log):
    with _tmpfs(tmp_path / "disk", 160 * 1024) as disk:  # the first chunks fit, not the log
        done = subprocess.run([*ROSEFLY, "fly", str(SCENARIO), "--logs", str(disk)], capture_output=True,
                              text=True, env=ENV, timeout=300)
        assert done.returncode == 3, done.stderr[-3000:]
        line = _one_error_line(done.stderr)  # no storage warning per message, no traceback
        assert f"{disk / 'radar_symmetric.mcap'}" in line and NO_SPACE in line, line
        files = _files(disk)
        assert "radar_symmetric.mcap" not in files and "radar_symmetric.png" not in files, files
        assert all(size > 0 for size in files.values()), files
        # it stopped at the write that failed: the partial holds the start of the flight only
        flown = recover_partial_log(disk / "radar_symmetric.mcap.partial").vehicles["c172"].states["time"]
        full = read_flight_log(real_log).vehicles["c172"].states["time"]
        assert len(flown) < 0.5 * len(full), (len(flown), len(full))


def test_replay_on_a_full_disk_exits_3_and_leaves_no_recording(tmp_path, real_log):
    with _tmpfs(tmp_path / "disk", 64 * 1024) as disk:
        out = disk / "flight.rrd"
        done = subprocess.run([*ROSEFLY, "replay", str(real_log), "-o", str(out)], capture_output=True, text=True,
                              env=ENV, timeout=300)
        assert done.returncode == 3, done.stderr[-3000:]
        line = _one_error_line(done.stderr)
        assert str(out) in line and NO_SPACE in line, line
        assert _files(disk) == {}


def test_a_picture_on_a_full_disk_is_an_output_error_and_leaves_nothing(tmp_path, real_log):
    from rosefly.sim.reports.pictures import flight_png

    with _tmpfs(tmp_path / "disk", 32 * 1024) as disk:
        with pytest.raises(OutputError, match=f"flight.png cannot be written: {NO_SPACE}"):
            flight_png(real_log, disk / "flight.png")
        assert _files(disk) == {}
        done = subprocess.run([*ROSEFLY, "figures", "--out", str(disk)], capture_output=True, text=True, env=ENV,
                              timeout=300)
        assert done.returncode == 3, done.stderr[-3000:]
        assert NO_SPACE in _one_error_line(done.stderr)
        assert all(size > 0 and not name.endswith(".partial") for name, size in _files(disk).items())


def test_a_complete_flight_keeps_its_results_when_its_picture_does_not_fit(tmp_path, real_log):
    from rosefly.sim.runs.batch import fly_and_record

    room = real_log.stat().st_size + 32 * 1024  # the log fits, its ~80 kB picture does not
    with _tmpfs(tmp_path / "disk", room) as disk:
        record = fly_and_record(str(SCENARIO), str(disk), replay=False, pictures=True, log_stem="radar_symmetric")
        assert [v.status for v in record.vehicles] == ["arrived"], record.error
        assert record.log == str(disk / "radar_symmetric.mcap") and record.png is None
        assert read_flight_log(Path(record.log)).statuses == {"c172": "arrived"}
        assert record.error.startswith("output: ") and "radar_symmetric.png" in record.error and NO_SPACE in record.error
        assert set(_files(disk)) == {"radar_symmetric.mcap"}  # no empty or partial picture

        # the command line: the results first, then the picture's error, exit status 3
        (disk / "radar_symmetric.mcap").unlink()
        done = subprocess.run([*ROSEFLY, "fly", str(SCENARIO), "--logs", str(disk)], capture_output=True, text=True,
                              env=ENV, timeout=300)
        assert done.returncode == 3, done.stderr[-3000:]
        assert "arrived" in done.stdout and f"log: {disk / 'radar_symmetric.mcap'}" in done.stdout
        line = _one_error_line(done.stderr)
        assert "radar_symmetric.png" in line and NO_SPACE in line, line
        assert set(_files(disk)) == {"radar_symmetric.mcap"}


def test_a_write_that_fails_mid_flight_stops_the_log_at_once(tmp_path, real_log):
    """/dev/full under the open log: the next state after the failed chunk raises (the old writer
    only printed a Rust warning per message and flew on)."""
    from rosefly.sim.logs.writer import FlightLogWriter

    log = read_flight_log(real_log)
    track = log.vehicles["c172"]
    writer = FlightLogWriter(tmp_path / "flight.mcap", scenario_name="s", scenario_file=None,
                             scenario_text=log.scenario_text, metadata={}, state_fields=tuple(track.states))
    fd_dir = Path("/proc/self/fd")
    if not fd_dir.is_dir():
        pytest.skip("needs /proc/self/fd to find the writer's file")
    target = str(writer.partial_path.resolve())
    fds = [int(e) for e in os.listdir(fd_dir) if _link(fd_dir / e) == target]
    assert len(fds) == 1, fds
    fd = fds[0]  # the writer's own open file
    full = os.open("/dev/full", os.O_WRONLY)
    os.dup2(full, fd)
    os.close(full)
    rows = list(zip(*(track.states[name] for name in writer.state_fields)))
    logged = 0
    with pytest.raises(OutputError, match=f"flight.mcap.partial \\(flight log\\) cannot be written: {NO_SPACE}"):
        for row in rows:
            writer.log_state("c172", row)
            logged += 1
    assert 0 < logged < 0.5 * len(rows)  # at the first chunk (~140 ticks), not at the end
    with pytest.raises(OutputError, match="could not be finished"):
        writer.close()
    assert not (tmp_path / "flight.mcap").exists()
