"""The rosefly command line, in-process and as the installed console script."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sim.cli import main

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_plan_json(capsys):
    assert main(["plan", str(SCENARIOS / "radar_symmetric.toml"), "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["vehicle"] == "c172" and row["method"] == "closed-form"
    assert row["length"] == pytest.approx(13229.0, abs=1.0)


def test_fly_json_writes_log_and_picture(tmp_path, capsys):
    assert main(["fly", str(SCENARIOS / "radar_asymmetric_ov10.toml"), "--json", "--logs", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    (v,) = out["vehicles"]
    assert v["status"] == "arrived" and set(v) >= {"planned_cost", "realised_planar", "realised_slant", "ratio",
                                                   "flown_length", "flight_time", "miss_distance",
                                                   "max_saturation_time", "log_path"}
    assert Path(out["log"]).exists() and Path(out["png"]).exists()


def test_batch_reports_a_failing_scenario_and_goes_on(tmp_path, capsys):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(SCENARIOS / "radar_asymmetric_ov10.toml", folder)
    (folder / "broken.toml").write_text('name = "broken"\n')
    logs = tmp_path / "logs"
    assert main(["batch", str(folder), "-j", "2", "--logs", str(logs)]) == 1
    captured = capsys.readouterr()
    assert "FAILED" in captured.out and "broken.toml" in captured.out and "world" in captured.out
    summary = json.loads((logs / "summary.json").read_text())
    by_file = {Path(s["file"]).name: s for s in summary["scenarios"]}
    assert by_file["broken.toml"]["error"] and by_file["radar_asymmetric_ov10.toml"]["vehicles"][0]["status"] == "arrived"
    assert (logs / "summary.csv").read_text().count("\n") == 3  # header + one row per scenario
    assert (logs / "report.md").exists() and (logs / "radar_asymmetric_ov10.png").exists()
    assert "[" in captured.err  # the progress bar goes to stderr


def test_bad_input_exits_2_with_the_file_named(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text((SCENARIOS / "radar_symmetric.toml").read_text().replace("speed = 52.0 ", "speed = -5.0 "))
    assert main(["fly", str(bad), "--logs", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "vehicles[0].speed" in err
    assert main(["plan", str(tmp_path / "missing.toml")]) == 2


def test_console_script_is_installed():
    script = Path(sys.executable).with_name("rosefly")
    out = subprocess.run([str(script), "--help"], capture_output=True, text=True, check=True).stdout
    for command in ("plan", "fly", "batch", "replay", "figures", "regress"):
        assert command in out


def test_batch_gives_files_with_the_same_name_their_own_logs(tmp_path):
    from sim.batch import run_batch

    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        shutil.copy(SCENARIOS / "radar_asymmetric_ov10.toml", tmp_path / sub / "same.toml")
    result = run_batch([tmp_path], jobs=2, logs_dir=tmp_path / "logs", pictures=False)
    assert result.ok
    logs = sorted(Path(o.log).name for o in result.outcomes)
    assert logs == ["a__same.mcap", "b__same.mcap"]
