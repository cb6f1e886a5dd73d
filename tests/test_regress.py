"""Regression on realised exposure: baselines written, compared, overridden and rejected, on real flights."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from rosefly.sim.runs.batch import run_batch
from rosefly.sim.cli import main as rosefly
from rosefly.sim.reports.baseline import parse_baseline, write_baseline
from rosefly.sim.reports.regress import (DEFAULT_TOLERANCES, QUANTITIES, RegressError, Tolerance, compare, load_baseline,
                                         read_records, scenario_key)

REPO = Path(__file__).resolve().parent.parent
SHIPPED_BASELINE = REPO / "scenarios" / "baseline.json"
SCENARIO = "scenarios/radar_asymmetric_ov10.toml"  # ~135 s of flight, a fraction of a second of CPU
VEHICLE = "OV10"


@pytest.fixture(autouse=True)
def at_repository(monkeypatch: pytest.MonkeyPatch) -> None:
    """Baseline keys are relative to the working directory: run every test from the repository."""
    monkeypatch.chdir(REPO)


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """One real flight of SCENARIO through the batch: its summary.json path and its vehicle's report."""
    logs = tmp_path_factory.mktemp("flown")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(REPO)
        result = run_batch([SCENARIO], jobs=1, logs_dir=logs, pictures=False, progress=None)
    summary = result.summary().to_dict()
    assert result.ok, summary
    (vehicle,) = summary["scenarios"][0]["vehicles"]
    return {"summary": logs / "summary.json", "vehicle": vehicle}


def baseline_of(flown: dict, **edits: object) -> dict:
    """A baseline (as JSON) holding exactly the flown vehicle, with some of its fields replaced."""
    v = flown["vehicle"]
    entry = {"status": v["status"], **{q: v[q] for q in QUANTITIES}, **edits}
    return {"version": 1, "tolerances": {q: t.to_dict() for q, t in DEFAULT_TOLERANCES.items()},
            "scenarios": {SCENARIO: {"scenario": "radar_asymmetric_ov10", "vehicles": {VEHICLE: entry}}}}


def write_json(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    return path


def run_against(baseline: Path, paths: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture,
                update: bool = False) -> tuple[int, str, str]:
    status = rosefly(["regress", *(["--update"] if update else []), str(baseline), *map(str, paths),
                      "--jobs", "1", "--logs", str(tmp_path / "logs")])
    out, err = capsys.readouterr()
    return status, out, err


def row_of(out: str, quantity: str) -> list[str]:
    """The cells of the table row of the flown vehicle's ``quantity``."""
    rows = [line.split() for line in out.splitlines() if line.startswith(SCENARIO)]
    found = [r for r in rows if r[1] == VEHICLE and r[2] == quantity]
    assert len(found) == 1, out
    return found[0]


def test_update_then_compare_flies_and_reports_no_change(tmp_path, capsys):
    baseline = tmp_path / "baseline.json"
    status, out, _ = run_against(baseline, [Path(SCENARIO)], tmp_path, capsys, update=True)
    assert status == 0, out
    # The baseline holds what the batch reported for this flight (its summary.json), bit for bit.
    reported = json.loads((tmp_path / "logs" / "summary.json").read_text())["scenarios"][0]["vehicles"][0]
    written = json.loads(baseline.read_text())
    assert written["tolerances"] == {"realised_planar": {"rel": 1e-6}, "realised_slant": {"rel": 1e-6},
                                     "miss_distance": {"abs": 0.5}, "flight_time": {"abs": 0.05},
                                     "detection_probability": {"rel": 1e-6}, "signature_exposure": {"rel": 1e-6}}
    assert written["scenarios"][SCENARIO]["vehicles"][VEHICLE] == {
        "status": reported["status"], **{q: reported[q] for q in QUANTITIES}}
    # A second real flight is deterministic: nothing moves.
    status, out, _ = run_against(baseline, [Path(SCENARIO)], tmp_path, capsys)
    assert status == 0, out
    assert "no change: 1 scenarios, 1 vehicles" in out
    assert "REGRESSION" not in out


def test_summary_json_is_read_instead_of_flying(flown, tmp_path, capsys):
    baseline = write_json(tmp_path / "b.json", baseline_of(flown))
    status, out, _ = run_against(baseline, [flown["summary"]], tmp_path, capsys)
    assert status == 0, out
    assert "no change" in out
    assert not (tmp_path / "logs").exists()  # nothing was flown
    records = read_records(flown["summary"])
    assert list(records) == [SCENARIO]
    assert records[SCENARIO].vehicle_map()[VEHICLE].flight_time == flown["vehicle"]["flight_time"]


def test_command_line_wiring(flown, tmp_path, capsys):
    baseline = tmp_path / "b.json"
    assert rosefly(["regress", "--update", str(baseline), str(flown["summary"])]) == 0
    assert rosefly(["regress", str(baseline), str(flown["summary"])]) == 0
    assert "no change" in capsys.readouterr().out


@pytest.mark.parametrize(("quantity", "factor", "offset", "direction"), [
    ("realised_planar", 1.0 + 1e-4, 0.0, "better"),   # the baseline was higher: the run is better
    ("realised_slant", 1.0 - 1e-4, 0.0, "worse"),
    ("miss_distance", 1.0, -0.6, "worse"),             # the run misses by 0.6 m more than the baseline
    ("flight_time", 1.0, 0.2, "shorter"),
    ("flight_time", 1.0, -0.2, "longer"),
])
def test_change_beyond_tolerance_fails_with_a_table_of_what_moved(flown, tmp_path, capsys, quantity, factor,
                                                                   offset, direction):
    new = flown["vehicle"][quantity]
    old = new * factor + offset
    baseline = write_json(tmp_path / "b.json", baseline_of(flown, **{quantity: old}))
    status, out, _ = run_against(baseline, [flown["summary"]], tmp_path, capsys)
    assert status == 1, out
    cells = row_of(out, quantity)
    assert cells[3] == format(old, ".10g") and cells[4] == format(new, ".10g")
    assert float(cells[5]) == pytest.approx(new - old, rel=1e-2, abs=0.0)
    assert float(cells[6]) == pytest.approx((new - old) / abs(old), rel=1e-2, abs=0.0)
    assert cells[7] == direction and cells[-1] == "REGRESSION"
    assert out.splitlines()[-1].startswith("REGRESSION: 1 problems")
    # The same comparison as values: the allowance is max(abs, rel * |old|) of the default tolerance.
    (change,) = compare(load_baseline(baseline), read_records(flown["summary"])).changes
    expected_allowed = {"realised_planar": 1e-6 * old, "realised_slant": 1e-6 * old,
                        "miss_distance": 0.5, "flight_time": 0.05}[quantity]
    assert change.allowed == pytest.approx(expected_allowed, rel=1e-12, abs=0.0)
    assert abs(change.delta) > change.allowed and not change.within


def test_change_within_tolerance_passes_and_is_shown(flown, tmp_path, capsys):
    v = flown["vehicle"]
    baseline = write_json(tmp_path / "b.json", baseline_of(
        flown, realised_planar=v["realised_planar"] * (1 + 4e-7), miss_distance=v["miss_distance"] + 0.4))
    status, out, _ = run_against(baseline, [flown["summary"]], tmp_path, capsys)
    assert status == 0, out
    assert row_of(out, "realised_planar")[-1] == "ok" and row_of(out, "miss_distance")[-1] == "ok"
    assert row_of(out, "miss_distance")[7] == "better"
    assert out.splitlines()[-1].startswith("within tolerance: 2 values moved")


def test_status_change_is_always_a_regression(flown, tmp_path, capsys):
    baseline = write_json(tmp_path / "b.json", baseline_of(flown, status="missed"))
    status, out, _ = run_against(baseline, [flown["summary"]], tmp_path, capsys)
    assert status == 1, out
    cells = row_of(out, "status")
    assert cells[3:5] == ["missed", "arrived"] and cells[-1] == "REGRESSION"


def test_per_scenario_override_replaces_the_default(flown, tmp_path, capsys):
    v = flown["vehicle"]
    data = baseline_of(flown, miss_distance=v["miss_distance"] + 1.5, flight_time=v["flight_time"] + 0.1)
    data["scenarios"][SCENARIO]["tolerances"] = {"miss_distance": {"abs": 2.0}}
    baseline = write_json(tmp_path / "b.json", data)
    status, out, _ = run_against(baseline, [flown["summary"]], tmp_path, capsys)
    assert status == 1, out  # flight_time keeps its default of 0.05 s
    assert row_of(out, "miss_distance")[-1] == "ok" and row_of(out, "flight_time")[-1] == "REGRESSION"
    data["scenarios"][SCENARIO]["tolerances"]["flight_time"] = {"abs": 0.01, "rel": 1e-3}  # 0.135 s here
    status, out, _ = run_against(write_json(tmp_path / "b.json", data), [flown["summary"]], tmp_path, capsys)
    assert status == 0, out
    assert float(row_of(out, "flight_time")[8]) == pytest.approx(1e-3 * (v["flight_time"] + 0.1), rel=1e-2, abs=0.0)


def test_update_keeps_tolerances_and_overrides_and_drops_what_was_not_run(flown, tmp_path, capsys):
    data = baseline_of(flown, realised_planar=1.0)
    data["tolerances"]["miss_distance"] = {"abs": 0.25}
    data["scenarios"][SCENARIO]["tolerances"] = {"realised_slant": {"rel": 1e-3}}
    data["scenarios"][SCENARIO]["note"] = "why the override"
    data["scenarios"]["scenarios/gone.toml"] = {"scenario": "gone", "vehicles": {}}
    baseline = write_json(tmp_path / "b.json", data)
    status, out, _ = run_against(baseline, [flown["summary"]], tmp_path, capsys, update=True)
    assert status == 0, out
    assert "removed from baseline: scenarios/gone.toml" in out
    written = json.loads(baseline.read_text())
    assert written["tolerances"]["miss_distance"] == {"abs": 0.25}
    assert written["scenarios"][SCENARIO]["tolerances"] == {"realised_slant": {"rel": 1e-3}}
    assert written["scenarios"][SCENARIO]["note"] == "why the override"
    assert written["scenarios"][SCENARIO]["vehicles"][VEHICLE]["realised_planar"] == \
        flown["vehicle"]["realised_planar"]
    assert list(written["scenarios"]) == [SCENARIO]


def test_missing_scenarios_and_vehicles_are_reported_both_ways(flown, tmp_path, capsys):
    data = baseline_of(flown)
    data["scenarios"]["scenarios/nowhere.toml"] = {"scenario": "nowhere", "vehicles": {}}
    status, out, _ = run_against(write_json(tmp_path / "b.json", data), [flown["summary"]], tmp_path, capsys)
    assert status == 1, out
    assert "NOT IN RUN scenarios/nowhere.toml" in out and "--update" in out

    data = baseline_of(flown)
    data["scenarios"] = {}
    status, out, _ = run_against(write_json(tmp_path / "b.json", data), [flown["summary"]], tmp_path, capsys)
    assert status == 1, out
    assert f"NOT IN BASELINE {SCENARIO} " in out

    data = baseline_of(flown)
    vehicles = data["scenarios"][SCENARIO]["vehicles"]
    vehicles["ghost"] = vehicles.pop(VEHICLE)
    status, out, _ = run_against(write_json(tmp_path / "b.json", data), [flown["summary"]], tmp_path, capsys)
    assert status == 1, out
    assert f"NOT IN RUN {SCENARIO}: ghost" in out and f"NOT IN BASELINE {SCENARIO}: {VEHICLE}" in out
    assert "2 missing" in out.splitlines()[-1]


def test_a_scenario_that_cannot_be_flown_fails_and_is_never_recorded(tmp_path, capsys):
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "broken"\n', encoding="utf-8")  # no world, threats or vehicles
    baseline = tmp_path / "b.json"
    status, out, _ = run_against(baseline, [broken], tmp_path, capsys, update=True)
    assert status == 1 and "FAILED" in out and str(broken) in out
    assert not baseline.exists()
    write_json(baseline, {"version": 1, "tolerances": {q: t.to_dict() for q, t in DEFAULT_TOLERANCES.items()},
                          "scenarios": {}})
    status, out, _ = run_against(baseline, [broken], tmp_path, capsys)
    assert status == 1 and f"FAILED {scenario_key(broken)}: " in out


def _edit(data: dict, where: str, value: object) -> dict:
    """``data`` with the field at dotted path ``where`` (scenario key written as SCN) set; DELETE removes it."""
    parts = [SCENARIO if p == "SCN" else p for p in where.split(".")]
    node = data
    for p in parts[:-1]:
        node = node[p]
    if value == "DELETE":
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return data


# (edited field, new value, field the message names, fragments of what is allowed)
MALFORMED = [
    ("version", 2, "version", ["2 is out of range", "one of 1"]),
    ("version", True, "version", ["expected the baseline format version, one of 1", "got boolean True"]),
    ("note", 3, "note", ["expected a string", "got number 3"]),
    ("tolerances.flight_time", "DELETE", "tolerances.flight_time", ["missing required table", "keys abs, rel"]),
    ("tolerances.miss_distance", {"abs": -1.0}, "tolerances.miss_distance.abs", ["-1.0 is out of range", ">= 0"]),
    ("tolerances.miss_distance", {"abs": math.inf}, "tolerances.miss_distance.abs", ["inf is out of range", ">= 0"]),
    ("tolerances.miss_distance", {"absolute": 1.0}, "tolerances.miss_distance.absolute",
     ["unknown key 'absolute'", "allowed keys here: abs, rel"]),
    ("tolerances.miss_distance", {}, "tolerances.miss_distance", ['{"rel": 1e-6} or {"abs": 0.5}', "empty table"]),
    ("tolerance", {}, "tolerance", ["unknown key 'tolerance'", "version, note, tolerances, scenarios"]),
    ("scenarios", [], "scenarios", ["expected a table of scenario file to entry", "got array []"]),
    ("scenarios.SCN.scenario", 5, f"scenarios.{SCENARIO}.scenario", ["expected a scenario name", "got number 5"]),
    ("scenarios.SCN.tolerances", {"exposure": {"rel": 1e-3}}, f"scenarios.{SCENARIO}.tolerances.exposure",
     ["unknown key 'exposure'", "realised_planar, realised_slant, miss_distance, flight_time"]),
    ("scenarios.SCN.vehicles.OV10.status", "DELETE", f"scenarios.{SCENARIO}.vehicles.OV10.status",
     ["missing required key", "a status such as 'arrived'"]),
    ("scenarios.SCN.vehicles.OV10.flight_time", "135 s", f"scenarios.{SCENARIO}.vehicles.OV10.flight_time",
     ["expected a number or null", "got string '135 s'"]),
    ("scenarios.SCN.vehicles.OV10.realised_slant", "DELETE",
     f"scenarios.{SCENARIO}.vehicles.OV10.realised_slant", ["missing required key", "a number or null"]),
    ("scenarios.SCN.vehicles", "DELETE", f"scenarios.{SCENARIO}.vehicles",
     ["missing required key", "vehicle name to results"]),
]


@pytest.mark.parametrize(("where", "value", "field", "allowed"), MALFORMED)
def test_malformed_baseline_is_a_clear_error_naming_file_and_field(flown, tmp_path, capsys, where, value, field,
                                                                   allowed):
    baseline = write_json(tmp_path / "bad.json", _edit(baseline_of(flown), where, value))
    with pytest.raises(RegressError) as caught:
        load_baseline(baseline)
    assert caught.value.source == str(baseline) and caught.value.field == field
    for fragment in allowed:
        assert fragment in caught.value.reason, (fragment, caught.value.reason)
    before = baseline.read_text()
    for update in (False, True):
        status, _, err = run_against(baseline, [flown["summary"]], tmp_path, capsys, update=update)
        assert status == 2 and err.startswith(f"rosefly: error: {baseline}: {field}: "), err
    assert baseline.read_text() == before  # --update never overwrites a baseline it cannot read


def test_unreadable_or_absent_baseline_and_bad_summary(flown, tmp_path, capsys):
    not_json = tmp_path / "b.json"
    not_json.write_text("{ not json", encoding="utf-8")
    status, _, err = run_against(not_json, [flown["summary"]], tmp_path, capsys)
    assert status == 2 and f"{not_json}: not valid JSON" in err
    status, _, err = run_against(tmp_path / "absent.json", [flown["summary"]], tmp_path, capsys)
    assert status == 2 and "no such baseline file" in err and "--update" in err
    bad_summary = write_json(tmp_path / "summary.json", {"scenarios": [{"file": SCENARIO, "vehicles": [{}]}]})
    status, _, err = run_against(write_json(tmp_path / "b.json", baseline_of(flown)), [bad_summary], tmp_path,
                                 capsys)
    assert status == 2 and f"{bad_summary}: scenarios[0].vehicles[0].name: " in err
    twice = tmp_path / "again" / "summary.json"
    twice.parent.mkdir()
    shutil.copy(flown["summary"], twice)
    status, _, err = run_against(tmp_path / "b.json", [flown["summary"], twice], tmp_path, capsys)
    assert status == 2 and f"scenario {SCENARIO} is also in {flown['summary']}" in err


def test_scenario_keys_are_posix_paths_relative_to_the_repository(tmp_path):
    assert scenario_key("./scenarios/a.toml") == "scenarios/a.toml"
    assert scenario_key(REPO / "scenarios" / "a.toml") == "scenarios/a.toml"
    assert scenario_key("scenarios\\sub\\a.toml") == "scenarios/sub/a.toml"
    assert scenario_key("scenarios/sub/../a.toml") == "scenarios/a.toml"
    assert scenario_key(tmp_path / "a.toml") == (tmp_path / "a.toml").as_posix()
    assert scenario_key("a.toml", root=tmp_path) == "a.toml"


def test_the_same_scenario_under_two_keys_is_rejected(flown):
    data = baseline_of(flown)
    data["scenarios"]["./" + SCENARIO] = data["scenarios"][SCENARIO]
    with pytest.raises(RegressError) as caught:
        parse_baseline(data, "b.json")
    assert caught.value.field == f"scenarios../{SCENARIO}"
    assert f"the same scenario as another entry ({SCENARIO}); allowed: each scenario file once" in str(caught.value)


def test_committed_baseline_loads_and_is_written_back_unchanged(tmp_path):
    baseline = load_baseline(SHIPPED_BASELINE)
    assert len(baseline.scenarios) == len(list((REPO / "scenarios").glob("*.toml")))
    entry = baseline.scenarios["scenarios/two_vehicles.toml"]
    assert list(entry.vehicles) == ["c172", "ov10"] and entry.vehicles["ov10"].status == "arrived"
    assert isinstance(entry.vehicles["ov10"].flight_time, float)
    written = write_baseline(tmp_path / "b.json", baseline)
    assert written.read_text(encoding="utf-8") == SHIPPED_BASELINE.read_text(encoding="utf-8")


def test_tolerance_allows_the_larger_of_absolute_and_relative():
    t = Tolerance(abs=0.5, rel=1e-2)
    assert t.within(100.0, 101.0) and not t.within(100.0, 101.01)  # 1 % of 100 beats 0.5
    assert t.within(1.0, 1.5) and not t.within(1.0, 1.51)          # 0.5 beats 1 % of 1
    assert t.within(math.nan, math.nan) and not t.within(1.0, math.nan)
    assert t.within(math.inf, math.inf) and not t.within(math.inf, 1e300)
    assert t.within(None, None) and not t.within(None, 0.0)


@pytest.mark.slow
def test_shipped_scenarios_match_the_committed_baseline(tmp_path, capsys):
    """Every shipped scenario flown again: a change that moves realised exposure fails here, with the table."""
    status = rosefly(["regress", str(SHIPPED_BASELINE), "scenarios", "--jobs", "2", "--logs", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 0, ("realised results moved against scenarios/baseline.json (if intended, regenerate "
                         "it with: rosefly regress --update scenarios/baseline.json):\n" + out)
    # ... and every file's flown plans are the ones `rosefly plan` prints (a rendezvous's too): all but the four
    # that take a second or more to plan (14 s of 24 s of planning; each of their missions has a cheaper file
    # checked here), which the acceptance test below checks too
    flown = json.loads((tmp_path / "summary.json").read_text())["scenarios"]
    assert len(flown) == len(list((REPO / "scenarios").glob("*.toml")))
    _plans_are_the_flown_ones([s for s in flown if Path(s["file"]).stem not in SLOW_TO_PLAN], capsys)


# planned in 1.4-9.8 s each (radar_field_direct: a direct-method transit; the others have cheaper files of
# their missions: rendezvous_two_ship, classify_two_looks, radar_field_minimax)
SLOW_TO_PLAN = ("radar_field_direct", "rendezvous_three_two_radars", "classify_cooperative", "minimax_trap")


@pytest.mark.accept  # plans the four slow files again (about 14 s) and flies them
def test_the_slow_to_plan_scenarios_plan_as_they_fly(tmp_path, capsys):
    files = [str(REPO / "scenarios" / f"{name}.toml") for name in SLOW_TO_PLAN]
    assert rosefly(["batch", *files, "--jobs", "2", "--logs", str(tmp_path)]) == 0
    capsys.readouterr()
    flown = json.loads((tmp_path / "summary.json").read_text())["scenarios"]
    assert sorted(Path(s["file"]).stem for s in flown) == sorted(SLOW_TO_PLAN)
    _plans_are_the_flown_ones(flown, capsys)


def _plans_are_the_flown_ones(flown: list[dict], capsys) -> None:
    """Each flown scenario's plans (a run summary's records) are the ones ``rosefly plan --json`` prints."""
    for scenario in flown:
        assert rosefly(["plan", scenario["file"], "--json"]) == 0
        planned = json.loads(capsys.readouterr().out)
        assert [(r["vehicle"], r["length"], r["cost"]) for r in planned] == [
            (v["name"], v["planned_length"], v["planned_cost"]) for v in scenario["vehicles"]], scenario["file"]


def test_the_detection_meters_quantities_are_compared_when_the_baseline_records_them():
    """detection_probability and signature_exposure (a scenario with a signature or a detector): the
    baseline holds them for the vehicles that reported them and regress compares them like the others."""
    from rosefly.sim.logs.summary import ScenarioRecord, VehicleRecord
    from rosefly.sim.reports.baseline import SENSED_QUANTITIES

    numbers = {"realised_planar": 6.2e-13, "realised_slant": 6.0e-13, "miss_distance": 0.5, "flight_time": 254.8}
    recorded = {"status": "arrived", **numbers, "detection_probability": 0.25, "signature_exposure": 1.2e-12}
    baseline = parse_baseline({"version": 1, "tolerances": {q: t.to_dict() for q, t in DEFAULT_TOLERANCES.items()},
                               "scenarios": {"a.toml": {"vehicles": {"c172": recorded}}}})
    assert set(baseline.scenarios["a.toml"].vehicles["c172"].extra) == set(SENSED_QUANTITIES)

    def run(**sensed):
        vehicle = VehicleRecord(name="c172", status="arrived", **numbers, extra=sensed)
        return compare(baseline, {"a.toml": ScenarioRecord(file="a.toml", scenario="a", vehicles=(vehicle,))})

    assert run(detection_probability=0.25, signature_exposure=1.2e-12).ok
    moved = run(detection_probability=0.25 * (1 + 1e-7), signature_exposure=1.2e-12)  # within rel 1e-6
    assert moved.ok and [c.quantity for c in moved.changes] == ["detection_probability"]
    worse = run(detection_probability=0.3, signature_exposure=1.2e-12)
    assert not worse.ok and [c.quantity for c in worse.regressions] == ["detection_probability"]
    # a baseline written before the meter (no sensed quantities) compares the others only
    old = parse_baseline({"version": 1, "tolerances": {q: DEFAULT_TOLERANCES[q].to_dict() for q in QUANTITIES},
                          "scenarios": {"a.toml": {"vehicles": {"c172": {"status": "arrived", **numbers}}}}})
    vehicle = VehicleRecord(name="c172", status="arrived", **numbers, extra={"detection_probability": 0.9})
    assert compare(old, {"a.toml": ScenarioRecord(file="a.toml", scenario="a", vehicles=(vehicle,))}).ok
