"""Batches on any executor: a thread pool passed in, the inline default for one job, the process pool for
more; a scenario that fails keeps its traceback in the record and in summary.json. Real flights."""

from __future__ import annotations

import json
import shutil
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import pytest

from rosefly.sim.logs.summary import read_summary
from rosefly.sim.runs.batch import run_batch
from rosefly.sim.runs.executors import InlineExecutor, default_executor

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
FILES = ("radar_asymmetric_ov10.toml", "radar_symmetric.toml")  # about 135 s and 250 s of flight


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """Two shipped scenarios and a file that cannot be loaded (no world, threats or vehicles)."""
    folder = tmp_path_factory.mktemp("scenarios")
    for name in FILES:
        shutil.copy(SCENARIOS / name, folder / name)
    (folder / "broken.toml").write_text('name = "broken"\n')
    return folder


@pytest.fixture(scope="module")
def inline(folder, tmp_path_factory):
    """The batch with one job: flown in this process."""
    return run_batch([folder], jobs=1, logs_dir=tmp_path_factory.mktemp("inline"), pictures=False)


def _without_paths(summary: dict) -> dict:
    """summary.json less what differs between two batches of the same files: wall time and log folders."""
    out = json.loads(json.dumps(summary))
    out["batch"].pop("wall_time")
    for entry in out["scenarios"]:
        entry.pop("log")
        for vehicle in entry["vehicles"]:
            vehicle.pop("log_path")
    return out


def test_a_thread_pool_passed_as_executor_flies_the_batch(folder, inline, tmp_path):
    with ThreadPoolExecutor(max_workers=2) as pool:
        result = run_batch([folder], logs_dir=tmp_path, pictures=False, executor=pool)
        assert not pool._shutdown  # the caller's executor is left to the caller
    assert result.jobs == 2
    assert [Path(o.file).name for o in result.outcomes] == ["broken.toml", *FILES]
    flown = result.outcomes[1:]
    assert all(o.ok for o in flown) and all(o.log and Path(o.log).parent == tmp_path for o in flown)
    # flights are deterministic, in a thread as in this thread: the same records to the last bit
    assert _without_paths(result.summary().to_dict()) == {**_without_paths(inline.summary().to_dict()),
                                                          "batch": {"scenarios": 3, "failed": 1, "jobs": 2}}
    assert read_summary(tmp_path / "summary.json").scenarios[1].vehicles[0].realised_planar == \
        inline.outcomes[1].vehicles[0].realised_planar


def test_a_failed_scenario_keeps_its_traceback(inline):
    broken = inline.outcomes[0]
    assert broken.scenario is None and broken.vehicles == () and not broken.ok
    assert broken.error.startswith("ScenarioError: ") and "world: missing" in broken.error
    # the whole traceback, down to the loader that raised, ending with the message
    assert broken.traceback.startswith("Traceback (most recent call last):")
    assert "load_scenario" in broken.traceback and "fly_and_record" in broken.traceback
    assert broken.traceback.rstrip().endswith(broken.error.split(": ", 1)[1])
    (entry, *_) = json.loads((inline.logs_dir / "summary.json").read_text())["scenarios"]
    assert entry["traceback"] == broken.traceback and entry["error"] == broken.error
    assert read_summary(inline.logs_dir / "summary.json").scenarios[0] == broken


def test_an_executor_that_cannot_run_a_call_fails_that_scenario_only(folder, tmp_path):
    class Refusing(InlineExecutor):
        """Refuses the OV10 scenario, as an executor that cannot send a call would."""

        def submit(self, fn, /, *args, **kwargs):
            if str(args[0]).endswith("ov10.toml"):
                return super().submit(_refuse)  # a future that holds the executor's exception
            return super().submit(fn, *args, **kwargs)

    result = run_batch([folder / FILES[0], folder / FILES[1]], logs_dir=tmp_path, pictures=False,
                       executor=Refusing())
    refused, flown = result.outcomes
    assert refused.error == "ConnectionError: the cluster is down" and "_refuse" in refused.traceback
    assert flown.ok and not result.ok


def _refuse() -> None:
    raise ConnectionError("the cluster is down")


def test_default_executors():
    assert isinstance(default_executor(1), InlineExecutor)
    pool = default_executor(2)
    try:
        assert isinstance(pool, ProcessPoolExecutor) and pool._max_workers == 2
    finally:
        pool.shutdown()
    with pytest.raises(ValueError, match="jobs must be >= 1"):
        default_executor(0)
    future = InlineExecutor().submit(divmod, 7, 2)
    assert future.done() and future.result() == (3, 1)


def test_a_planner_that_stopped_early_is_recorded_in_the_summary(tmp_path):
    """Plan.converged and Plan.message reach the summary (a batch has no warning display)."""
    from rosefly.sim.logs.summary import BatchInfo, RunSummary, ScenarioRecord, VehicleRecord, read_summary, write_summary

    cut_short = VehicleRecord(name="a", status="arrived", plan_converged=False,
                              plan_message="the direct planner stopped before converging")
    fine = VehicleRecord(name="b", status="arrived", plan_converged=True, plan_message="")
    records = {}
    for key, vehicle in (("cut.toml", cut_short), ("fine.toml", fine)):
        records[key] = ScenarioRecord(file=key, vehicles=(vehicle,))
    info = BatchInfo(scenarios=2, failed=0, wall_time=1.0, jobs=1)
    summary_json, summary_csv = write_summary(RunSummary(batch=info, scenarios=tuple(records.values())), tmp_path)
    back = read_summary(summary_json)
    flags = {v.name: (v.plan_converged, v.plan_message) for s in back.scenarios for v in s.vehicles}
    assert flags == {"a": (False, "the direct planner stopped before converging"), "b": (True, "")}
    assert "plan_converged" in summary_csv.read_text().splitlines()[0]
