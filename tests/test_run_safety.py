"""One writer per file and runs that can be trusted: distinct log names, a file given twice flown
once, a locked logs folder, summaries renamed into place, ``-j`` validated, ``--resume``. Real
flights of a shipped scenario moved to 3 km from its radar (80 s flown, well under a second of
wall time each), real files, real processes."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rosefly.sim.cli import main
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.summary import read_summary, write_summary
from rosefly.sim.runs.batch import log_stems, run_batch
from rosefly.sim.runs.lock import LogsFolderBusy, logs_lock

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
ROSEFLY = [sys.executable, "-c", "import sys; from rosefly.sim.cli import main; sys.exit(main())"]


def _scenario(path: Path, name: str, east: float = 3000.0) -> Path:
    """radar_symmetric renamed, its start ``east`` m east of the radar and its goal as far at 45 deg."""
    path.parent.mkdir(parents=True, exist_ok=True)
    text = (SCENARIOS / "radar_symmetric.toml").read_text().replace('name = "radar_symmetric"', f'name = "{name}"')
    goal = east / 2 ** 0.5
    text = re.sub(r"^start = .*$", f"start = {{ east = {east}, north = 0.0 }}", text, flags=re.M)
    text = re.sub(r"^goal = .*$", f"goal = {{ east = {goal:.2f}, north = {goal:.2f} }}", text, flags=re.M)
    text = re.sub(r"^timeout = .*$", "timeout = 20000.0", text, flags=re.M)
    path.write_text(re.sub(r"^max_length = .*$", f"max_length = {3 * east}", text, flags=re.M))
    return path


def test_log_names_that_meet_when_joined_are_kept_apart(tmp_path):
    # a/b__c.toml and a__b/c.toml both join to a__b__c; x/c.toml makes the stems clash at all
    one = _scenario(tmp_path / "a" / "b__c.toml", "one")
    two = _scenario(tmp_path / "a__b" / "c.toml", "two")
    three = _scenario(tmp_path / "x" / "b__c.toml", "three")
    stems = log_stems([str(one), str(two), str(three)])
    assert len(set(stems.values())) == 3, stems
    result = run_batch([one, two], jobs=1, logs_dir=tmp_path / "logs", pictures=False)
    logs = [Path(o.log) for o in result.outcomes]
    assert len(set(logs)) == 2 and all(o.ok for o in result.outcomes)
    # each log holds its own flight: nothing was overwritten
    assert [read_flight_log(p).scenario_name for p in logs] == ["one", "two"]
    assert sorted(p.name for p in (tmp_path / "logs").glob("*.mcap")) == sorted(p.name for p in logs)


def test_a_file_given_relative_and_absolute_is_flown_once(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _scenario(tmp_path / "s" / "once.toml", "once")
    os.symlink(tmp_path / "s" / "once.toml", tmp_path / "link.toml")
    result = run_batch(["s/once.toml", str(tmp_path / "s" / "once.toml"), "link.toml"], jobs=1,
                       logs_dir="logs", pictures=False)
    # one flight, under the first spelling in file order (the absolute path sorts first)
    assert [o.file for o in result.outcomes] == [str(tmp_path / "s" / "once.toml")] and result.ok
    assert [p.name for p in (tmp_path / "logs").glob("*.mcap")] == ["once.mcap"]
    assert read_summary(tmp_path / "logs" / "summary.json").batch.scenarios == 1


def test_a_second_batch_into_a_running_batchs_folder_is_refused(tmp_path):
    logs = tmp_path / "logs"
    first = _scenario(tmp_path / "s" / "first.toml", "first", east=150000.0)  # about 3800 s flown
    second = _scenario(tmp_path / "t" / "second.toml", "second")
    running = subprocess.Popen([*ROSEFLY, "batch", str(first), "--logs", str(logs), "-j", "1", "--no-report"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        end = time.monotonic() + 60
        while not (logs / "first.mcap.partial").exists():
            assert running.poll() is None and time.monotonic() < end, "the first batch never flew"
            time.sleep(0.05)
        refused = subprocess.run([*ROSEFLY, "batch", str(second), "--logs", str(logs), "-j", "1"],
                                 capture_output=True, text=True, timeout=120)
        with pytest.raises(LogsFolderBusy, match=f"in use by another batch \\(process {running.pid}\\)"):
            run_batch([second], jobs=1, logs_dir=logs, pictures=False)
        running.send_signal(signal.SIGTERM)  # done with it: it writes what it has and ends
        running.communicate(timeout=60)
    finally:
        if running.poll() is None:
            running.kill()
            running.wait()
    assert refused.returncode == 2 and refused.stdout == ""
    assert refused.stderr == (f"rosefly: error: {logs}: the logs folder is in use by another batch (process "
                              f"{running.pid}); wait for it to end or choose another --logs folder\n")
    # nothing of the second batch was written; the first one's summary is its own
    assert not list(logs.glob("second*")) and running.returncode == 130
    assert [e.file for e in read_summary(logs / "summary.json").scenarios] == [str(first)]


def test_the_lock_of_a_killed_batch_does_not_block_the_next(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from pathlib import Path; "
                               "from rosefly.sim.runs.lock import logs_lock\n"
                               f"with logs_lock(Path({str(logs)!r})):\n print('held', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LogsFolderBusy, match=f"process {holder.pid}"):
            with logs_lock(logs):
                pass
    finally:
        holder.kill()
        holder.wait()
    with logs_lock(logs):  # kill -9 released it
        pass


def test_summaries_are_renamed_into_place(tmp_path):
    scenario = _scenario(tmp_path / "s" / "atomic.toml", "atomic")
    result = run_batch([scenario], jobs=1, logs_dir=tmp_path / "logs", pictures=False)
    inodes = {name: (tmp_path / "logs" / name).stat().st_ino for name in ("summary.json", "summary.csv")}
    write_summary(result.summary(), tmp_path / "logs")
    for name, inode in inodes.items():  # a new file renamed over the old one, not the old one rewritten
        assert (tmp_path / "logs" / name).stat().st_ino != inode
    assert not [p for p in (tmp_path / "logs").iterdir() if p.name.endswith((".tmp", ".partial"))]
    assert read_summary(tmp_path / "logs" / "summary.json") == result.summary()


@pytest.mark.parametrize("command", ["batch", "regress"])
@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5"])
def test_jobs_must_be_a_whole_number_of_at_least_one(command, value, capsys, tmp_path):
    argv = [command, *(["baseline.json"] if command == "regress" else []), "-j", value, "--logs", str(tmp_path)]
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert f"argument -j/--jobs: must be a whole number >= 1, got '{value}'" in capsys.readouterr().err


@pytest.mark.parametrize("jobs", [0, -1, 1.5, True])
def test_run_batch_refuses_a_bad_number_of_jobs(jobs, tmp_path):
    with pytest.raises(ValueError, match="jobs must be a whole number >= 1"):
        run_batch([SCENARIOS / "radar_symmetric.toml"], jobs=jobs, logs_dir=tmp_path / "logs")
    assert not (tmp_path / "logs").exists()  # refused before anything was written


def test_resume_skips_complete_flights_only(tmp_path):
    folder = tmp_path / "s"
    kept, edited, damaged = (_scenario(folder / f"{n}.toml", n) for n in ("kept", "edited", "damaged"))
    logs = tmp_path / "logs"
    first = run_batch([folder], jobs=1, logs_dir=logs, pictures=False)
    assert first.ok and first.resumed == 0
    stamps = {p.name: p.stat().st_mtime_ns for p in logs.glob("*.mcap")}
    edited.write_text(edited.read_text() + "# edited\n")  # its log no longer holds this file's text
    log = logs / "damaged.mcap"
    log.write_bytes(log.read_bytes()[: log.stat().st_size // 2])  # truncated: does not read back
    second = run_batch([folder], jobs=1, logs_dir=logs, pictures=False, resume=True)
    assert second.ok and second.resumed == 1
    assert (logs / "kept.mcap").stat().st_mtime_ns == stamps["kept.mcap"]  # not flown again
    assert (logs / "edited.mcap").stat().st_mtime_ns != stamps["edited.mcap"]
    assert read_flight_log(logs / "damaged.mcap").statuses == {"c172": "arrived"}
    # the summary lists all three, the resumed one with its earlier results
    assert second.outcomes == (read_summary(logs / "summary.json").scenarios)
    assert second.outcomes[2] == first.outcomes[2]  # sorted: damaged, edited, kept
    data = json.loads((logs / "summary.json").read_text())
    assert data["batch"]["scenarios"] == 3 and data["batch"]["failed"] == 0


def test_resume_from_the_command_line(tmp_path):
    scenario = _scenario(tmp_path / "s" / "cli.toml", "cli")
    logs = tmp_path / "logs"
    assert main(["batch", str(scenario), "--logs", str(logs), "-j", "1", "--no-report"]) == 0
    done = subprocess.run([*ROSEFLY, "batch", str(scenario), "--logs", str(logs), "-j", "1", "--no-report",
                           "--resume"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "resumed: 1 scenario already complete" in done.stdout
