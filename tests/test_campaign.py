"""Campaigns: dispersions drawn from (seed, run) alone, the same records on every executor (the calling
thread, a process pool, a real Dask LocalCluster of 2 worker processes), statistics recomputed from the
Parquet records, Wilks' bound against its classic sample sizes and a Monte Carlo coverage, a real
``rosefly campaign`` killed with SIGKILL and SIGINT then resumed, and the true threats metered.

The campaign flies a c172x 3 km from a radar (about 77 s flown, 0.2 s of CPU per run) with wind,
turbulence, start, heading and threat-position dispersions.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy import integrate, stats

from rosefly import guidance
from rosefly.sim.dispersions import realise, run_seed_sequence
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.reports.campaign_stats import PERCENTILES, wilks_rank, wilks_upper_bound
from rosefly.sim.runs.campaign import CAMPAIGN_PARQUET, fly_runs, read_records, run_campaign
from rosefly.sim.scenario import ScenarioError, parse_scenario

ROSEFLY = [sys.executable, "-c", "import sys; from rosefly.sim.cli import main; sys.exit(main())"]
REPO = Path(__file__).resolve().parent.parent

CAMPAIGN = """\
name = "short_campaign"
[world]
origin = { lat = 39.78, lon = -84.05 }
[[threats]]
kind = "radar"
east = 0.0
north = 0.0
[[vehicles]]
name = "c172"
start = { east = 3000.0, north = 0.0 }
goal = { east = 2121.32, north = 2121.32 }
altitude = 1500.0
speed = 52.0
[environment]
wind = { from = 0.0, speed = 3.0 }
[run]
timeout = 200.0
[dispersions]
runs = RUNS
seed = 7
[dispersions.turbulence]
model = "milspec"
severity = "light"
[[dispersions.vary]]
quantity = "wind.speed"
distribution = "uniform"
low = 0.0
high = 6.0
[[dispersions.vary]]
quantity = "wind.from"
distribution = "uniform"
low = 0.0
high = 360.0
[[dispersions.vary]]
quantity = "start.east"
distribution = "normal"
mean = 0.0
sd = 30.0
[[dispersions.vary]]
quantity = "heading"
distribution = "truncated-normal"
mean = 0.0
sd = 5.0
low = -10.0
high = 10.0
[[dispersions.vary]]
quantity = "threats.north"
distribution = "normal"
mean = 0.0
sd = 200.0
"""
RUNS = 6


def campaign_text(runs: int = RUNS) -> str:
    return CAMPAIGN.replace("RUNS", str(runs))


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("campaign") / "short_campaign.toml"
    path.write_text(campaign_text(), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def serial(campaign_file, tmp_path_factory):
    """The campaign flown in this process, with its report (pictures, re-flown runs, recordings)."""
    folder = tmp_path_factory.mktemp("serial")
    return run_campaign(campaign_file, jobs=1, logs_dir=folder, report=True, replay=True)


def table(folder: Path):
    return pq.read_table(folder / CAMPAIGN_PARQUET)


# --- draws ------------------------------------------------------------------------------------------

def test_a_run_draws_from_the_seed_sequence_child_of_its_index():
    seq = run_seed_sequence(7, 4)
    spawned = np.random.SeedSequence(7).spawn(10)[4]
    assert seq.entropy == spawned.entropy and seq.spawn_key == spawned.spawn_key
    assert np.array_equal(np.random.default_rng(seq).random(5), np.random.default_rng(spawned).random(5))


def test_draws_depend_on_seed_and_index_alone_and_on_nothing_drawn_before():
    scenario = parse_scenario(campaign_text(), "c.toml")
    d = scenario.dispersions
    forward = [realise(scenario, d, i).draws for i in range(5)]
    backward = [realise(scenario, d, i).draws for i in reversed(range(5))][::-1]
    assert forward == backward
    assert len({r["wind_speed"] for r in forward}) == 5  # different runs, different winds
    assert realise(scenario, d, 2, seed=8).draws != forward[2]
    # A quantity added to the file leaves the others' draws as they were (one stream per quantity).
    more = parse_scenario(campaign_text() + '[[dispersions.vary]]\nquantity = "airspeed"\n'
                          'distribution = "truncated-normal"\nmean = 0.0\nsd = 1.0\nlow = -3.0\nhigh = 3.0\n', "c.toml")
    again = realise(more, more.dispersions, 2).draws
    assert {k: again[k] for k in forward[2]} == forward[2] and "airspeed_error.c172" in again


def _truncated_normal_cdf(x: float, mean: float, sd: float, low: float, high: float) -> float:
    """The truncated normal's CDF by quadrature of the normal density (independent of scipy.stats.truncnorm)."""
    density = lambda t: math.exp(-0.5 * ((t - mean) / sd) ** 2)  # noqa: E731
    total = integrate.quad(density, low, high, epsabs=0.0, epsrel=1e-12)[0]
    return integrate.quad(density, low, min(max(x, low), high), epsabs=0.0, epsrel=1e-12)[0] / total


def test_drawn_quantities_follow_their_named_distributions():
    scenario = parse_scenario(campaign_text(), "c.toml")
    runs = [realise(scenario, scenario.dispersions, i) for i in range(2000)]
    heading = np.array([r.draws["heading_error.c172"] for r in runs])
    assert heading.min() >= -10.0 and heading.max() <= 10.0
    ks = stats.kstest(heading, np.vectorize(lambda x: _truncated_normal_cdf(x, 0.0, 5.0, -10.0, 10.0)))
    # p-values of a correct sampler are uniform: below 1e-3 one time in a thousand
    assert ks.pvalue > 1e-3, ks
    wind = np.array([r.draws["wind_speed"] for r in runs])
    assert stats.kstest(wind, lambda x: np.clip(x / 6.0, 0.0, 1.0)).pvalue > 1e-3
    north = np.array([r.threats[0].north for r in runs])  # the nominal radar is at north = 0
    assert stats.kstest(north, lambda x: 0.5 * (1.0 + np.vectorize(math.erf)(x / (200.0 * math.sqrt(2))))).pvalue > 1e-3
    seeds = {r.turbulence.seed for r in runs}
    assert len(seeds) == len(runs)  # a JSBSim seed per run


@pytest.mark.parametrize("addition, field, words", [
    ('[[dispersions.vary]]\nquantity = "heading"\ndistribution = "normal"\nmean = 0.0\nsd = 1.0\n',
     "dispersions.vary[5].quantity", "'heading' is dispersed twice"),
    ('[[dispersions.vary]]\nquantity = "airspeed"\ndistribution = "normal"\nmean = 0.0\n',
     "dispersions.vary[5].sd", "needs mean, sd"),
    ('[[dispersions.vary]]\nquantity = "airspeed"\ndistribution = "uniform"\nlow = 0.0\nhigh = 1.0\nsd = 1.0\n',
     "dispersions.vary[5].sd", "takes low, high only"),
    ('[[dispersions.vary]]\nquantity = "airspeed"\ndistribution = "uniform"\nlow = 1.0\nhigh = 0.0\n',
     "dispersions.vary[5].high", "below low"),
    ('[[dispersions.vary]]\nquantity = "airspeed"\ndistribution = "gamma"\nmean = 1.0\n',
     "dispersions.vary[5].distribution", "'gamma' is not allowed"),
    ('[[dispersions.vary]]\nquantity = "altitude"\ndistribution = "normal"\nmean = 1.0\nsd = 1.0\n',
     "dispersions.vary[5].quantity", "'altitude' is not allowed"),
])
def test_bad_dispersions_are_scenario_errors_naming_the_field(addition, field, words):
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(campaign_text() + addition, "c.toml")
    assert caught.value.field == field and words in caught.value.reason, caught.value


def test_a_wind_speed_that_can_be_negative_or_too_strong_is_refused():
    text = campaign_text().replace('distribution = "uniform"\nlow = 0.0\nhigh = 6.0',
                                   'distribution = "normal"\nmean = 3.0\nsd = 1.0', 1)
    with pytest.raises(ScenarioError, match=r"dispersions.vary\[0\].distribution: the wind speed can be drawn in "
                                            r"\[-inf, inf\] m/s; allowed: a bounded distribution"):
        parse_scenario(text, "c.toml")
    with pytest.raises(ScenarioError, match=r"within \[0, 41.6\] m/s"):
        parse_scenario(campaign_text().replace("high = 6.0", "high = 45.0"), "c.toml")
    with pytest.raises(ScenarioError, match="runs"):
        parse_scenario(campaign_text(0), "c.toml")


# --- records, executors, reproducibility ----------------------------------------------------------

def test_the_same_runs_give_bit_identical_records_on_every_executor(campaign_file, serial, tmp_path):
    from rosefly.sim.runs.executors import dask_executor

    reference = table(serial.folder)
    assert reference.num_rows == RUNS and serial.failed == 0
    pool = run_campaign(campaign_file, jobs=2, chunk=2, logs_dir=tmp_path / "pool", report=False)
    assert table(pool.folder).equals(reference)
    with dask_executor("local", 2) as executor:
        dask = run_campaign(campaign_file, executor=executor, chunk=4, logs_dir=tmp_path / "dask", report=False)
        # a batch takes the same executor (the file's nominal flight: a batch ignores [dispersions])
        from rosefly.sim.runs.batch import run_batch

        batch = run_batch([campaign_file], executor=executor, logs_dir=tmp_path / "batch", pictures=False)
    assert dask.jobs == 2 and table(dask.folder).equals(reference)
    assert batch.ok and batch.outcomes[0].vehicles[0].status == "arrived"
    # A campaign of fewer runs holds the same first runs: a run is its (seed, index) alone.
    fewer = run_campaign(campaign_file, runs=3, jobs=1, logs_dir=tmp_path / "fewer", report=False)
    assert table(fewer.folder).equals(reference.slice(0, 3))


def test_records_hold_one_row_per_vehicle_and_run_with_the_draws(serial):
    rows = read_records(serial.folder / CAMPAIGN_PARQUET)
    assert [r["run"] for r in rows] == list(range(RUNS)) and {r["vehicle"] for r in rows} == {"c172"}
    assert all(r["status"] == "arrived" and r["error"] is None for r in rows)
    scenario = parse_scenario(campaign_text(), "c.toml")
    for r in rows:
        draws = realise(scenario, scenario.dispersions, r["run"]).draws
        assert {k: r[f"draw.{k}"] for k in draws} == draws
        assert r["ratio"] == r["realised_planar"] / r["planned_cost"]


def test_the_exposure_is_metered_against_the_true_threats(serial):
    """The kept worst run's logged track, integrated against the drawn (true) radar position by quadrature."""
    from tests.quadrature import quadrature_exposure

    stats_json = json.loads((serial.folder / "statistics.json").read_text())
    worst = stats_json["ranked_runs"]["worst"]
    log = read_flight_log(Path(worst["log"]))
    track = log.vehicles["c172"].states
    path = np.column_stack([track["east"], track["north"]])
    row = next(r for r in read_records(serial.folder / CAMPAIGN_PARQUET) if r["run"] == worst["run"])
    true_radar = guidance.Radar(0.0, row["draw.threat_north_error.0"])
    true_exposure = quadrature_exposure(path, [true_radar])
    nominal_exposure = quadrature_exposure(path, [guidance.Radar(0.0, 0.0)])
    # The meter integrates the same straight chords exactly; 8-point Gauss-Legendre on 10 m chords 3 km out
    # agrees to 4e-15 (observed on three runs): 1e-12 is a margin of 200.
    assert row["realised_planar"] == pytest.approx(true_exposure, rel=1e-12, abs=0.0)
    assert abs(nominal_exposure / true_exposure - 1.0) > 1e-3  # the radar moved enough to tell them apart


def test_a_run_flies_and_meters_its_realised_world_in_this_process(tmp_path):
    """fly() with a realisation, called here (no campaign, no worker process: mutation testing sees the
    call): the plan is the nominal one, the exposure the logged track's against the drawn radar."""
    from tests.quadrature import quadrature_exposure
    from rosefly.sim.flight import fly
    from rosefly.sim.missions import plan_scenario

    scenario = parse_scenario(campaign_text(2), source="short campaign (test)")
    realisation = realise(scenario, scenario.dispersions, 1)
    result = fly(scenario, logs_dir=tmp_path, realisation=realisation)
    (v,) = result.vehicles
    assert v.planned_cost == plan_scenario(scenario)[0].plan.cost  # planned against the nominal radar
    track = read_flight_log(result.log_path).vehicles["c172"].states
    path = np.column_stack([track["east"], track["north"]])
    true_radar = guidance.Radar(0.0, realisation.draws["threat_north_error.0"])
    assert v.realised_planar == pytest.approx(quadrature_exposure(path, [true_radar]), rel=1e-12, abs=0.0)
    nominal = quadrature_exposure(path, [guidance.Radar(0.0, 0.0)])
    assert abs(nominal / v.realised_planar - 1.0) > 1e-3  # the drawn radar is far enough to tell


def _type7_percentile(values: list[float], p: float) -> float:
    """Hyndman and Fan's type 7 by hand: h = (n - 1) p, between the floor(h)-th and next order statistics."""
    x = sorted(values)
    h = (len(x) - 1) * p / 100.0
    lo = math.floor(h)
    hi = min(lo + 1, len(x) - 1)
    return x[lo] + (h - lo) * (x[hi] - x[lo])


def test_campaign_statistics_match_an_independent_computation_from_the_parquet_records(serial):
    statistics = json.loads((serial.folder / "statistics.json").read_text())
    columns = table(serial.folder).to_pydict()
    for metric in ("ratio", "miss_distance", "flight_time"):
        values = [v for v, s in zip(columns[metric], columns["status"]) if s == "arrived"]
        got = statistics["metrics"][metric]
        assert got["count"] == len(values) == RUNS
        for p in PERCENTILES:
            assert got["percentiles"][f"P{p:g}"] == pytest.approx(_type7_percentile(values, p), rel=1e-12, abs=0.0)
        assert got["mean"] == pytest.approx(math.fsum(values) / len(values), rel=1e-12, abs=0.0)
        assert got["p95_upper_bound"] is None  # 6 runs: Wilks needs 59
    assert statistics["statuses"] == {"arrived": RUNS}


def test_best_median_and_worst_runs_are_reflown_with_the_same_records_pictures_and_recordings(serial):
    statistics = json.loads((serial.folder / "statistics.json").read_text())
    ratios = {r["run"]: r["ratio"] for r in read_records(serial.folder / CAMPAIGN_PARQUET)}
    order = sorted(ratios, key=lambda run: (ratios[run], run))
    ranked = statistics["ranked_runs"]
    assert [ranked[k]["run"] for k in ("best", "median", "worst")] == [order[0], order[(RUNS - 1) // 2], order[-1]]
    for entry in ranked.values():
        assert entry["same_record"] is True
        for key in ("log", "png", "rrd"):
            assert Path(entry[key]).is_file() and Path(entry[key]).stat().st_size > 1000
    for name in ("histograms.png", "ecdf.png", "report.md"):
        assert (serial.folder / name).stat().st_size > 1000
    assert not list((serial.folder / "runs").glob("*.partial"))
    # only the ranked runs keep logs
    assert len(list((serial.folder / "runs").glob("*.mcap"))) == len({e["run"] for e in ranked.values()})


# --- Wilks ------------------------------------------------------------------------------------------

def test_wilks_rank_gives_the_classic_sample_sizes():
    # One-sided 95/95: 59 runs for the maximum, 93 for the second largest, 124 for the third (Wilks 1941).
    assert [wilks_rank(n) for n in (58, 59, 92, 93, 123, 124)] == [None, 1, 1, 2, 2, 3]


def test_wilks_bound_covers_the_p95_with_95_percent_confidence():
    """Coverage by simulation: the bound from 100 uniform draws is above the true P95 (0.95) in >= 95 % of trials."""
    rng = np.random.default_rng(1)
    trials = 4000
    covered = sum(wilks_upper_bound(rng.random(100)) >= 0.95 for _ in range(trials))
    k = wilks_rank(100)
    exact = stats.binom.sf(k - 1, 100, 0.05)  # the confidence the rank was chosen for
    assert exact >= 0.95
    # 4000 trials: the binomial sd of the fraction is 0.0034; 4 sd either side of the exact coverage
    assert abs(covered / trials - exact) < 4 * math.sqrt(exact * (1 - exact) / trials)


# --- a real process killed and resumed ------------------------------------------------------------

def _start(campaign_file: Path, logs: Path, *extra: str, tmpdir: Path | None = None) -> subprocess.Popen:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    if tmpdir is not None:  # the campaign's own temporary folder, to see what it leaves there
        env["TMPDIR"] = str(tmpdir)
    return subprocess.Popen([*ROSEFLY, "campaign", str(campaign_file), "-j", "1", "--logs", str(logs),
                             "--no-replay", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)


def _wait_for_parts(logs: Path, count: int, process: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while len(list((logs / "parts").glob("*.parquet"))) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the campaign wrote no records in time"
        time.sleep(0.05)


def test_a_task_in_flight_holds_its_work_folder_against_the_temporary_sweep(tmp_path, monkeypatch):
    """A sweep made while a task flies (here by a meter of the run itself, after ageing the folder past
    the grace time) leaves the task's work folder alone: the task holds its lock."""
    import tempfile

    from rosefly.sim.logs.files import sweep_stale_temporary
    from rosefly.sim.meters import NullMeter, register_meter, unregister_meter

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the task's folders go here
    seen: dict[str, object] = {}

    class Sweeper(NullMeter):
        def measure(self, block) -> dict:
            if "removed" in seen:
                return {}
            seen["work"] = [p for p in tmp_path.iterdir() if p.name.startswith(".rosefly-task-")]
            old = time.time() - 60
            for p in seen["work"]:
                os.utime(p, (old, old))
            seen["removed"] = sweep_stale_temporary()
            return {}

    factory = register_meter(lambda context: Sweeper())
    try:
        path = tmp_path / "c.toml"
        path.write_text(campaign_text(1), encoding="utf-8")
        rows, stopped = fly_runs(path.read_text(), str(path), [0], 7)
    finally:
        unregister_meter(factory)
    assert len(seen["work"]) == 1 and seen["removed"] == []
    assert stopped == [] and rows[0].vehicle.status == "arrived"
    assert not seen["work"][0].exists()  # removed by the task itself when it was done


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_a_killed_campaign_resumed_equals_an_uninterrupted_one_run_for_run(campaign_file, serial, tmp_path, sig):
    logs, tmpdir = tmp_path / "killed", tmp_path / "tmp"
    tmpdir.mkdir()
    process = _start(campaign_file, logs, tmpdir=tmpdir)
    _wait_for_parts(logs, 2, process)
    os.killpg(process.pid, sig)
    out, err = process.communicate(timeout=60)
    left = sorted(p.name for p in tmpdir.iterdir())
    if sig == signal.SIGINT:
        assert process.returncode == 130 and "interrupted by SIGINT" in err, (out, err)
        assert left == []  # it cleaned up after itself
    else:
        assert process.returncode == -signal.SIGKILL
        # SIGKILL runs no clean-up: the worker's aircraft folder and its task's work folder stay
        assert any(n.startswith("rosefly-holds-") for n in left), left
        assert any(n.startswith(".rosefly-task-") for n in left), left
        time.sleep(2.1)  # past the sweep's grace time (a folder that young may be a process starting)
    assert not (logs / CAMPAIGN_PARQUET).exists()
    kept = {r["run"] for r in read_records(logs / "parts")}
    assert 2 <= len(kept) < RUNS
    resumed = _start(campaign_file, logs, "--resume", tmpdir=tmpdir)
    out, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, (out, err)
    assert f"{RUNS - len(kept)} runs flown, {len(kept)} resumed, 0 failed" in out
    assert table(logs).equals(table(serial.folder))
    assert list(tmpdir.iterdir()) == []  # the resumed campaign swept what the killed one left, then its own


def test_resume_into_the_folder_of_another_campaign_is_refused(campaign_file, serial):
    from rosefly.sim.cli import main

    status = main(["campaign", str(campaign_file), "--logs", str(serial.folder), "--resume", "--seed", "8"])
    assert status == 2


def test_command_line_errors_name_what_is_wrong(tmp_path, capsys):
    from rosefly.sim.cli import main

    assert main(["campaign", str(REPO / "scenarios" / "radar_symmetric.toml"), "--logs", str(tmp_path)]) == 2
    assert "dispersions: a campaign needs a [dispersions] table" in capsys.readouterr().err
    path = tmp_path / "c.toml"
    path.write_text(campaign_text(), encoding="utf-8")
    assert main(["campaign", str(path), "--scheduler", "nowhere", "--logs", str(tmp_path / "x")]) == 2
    assert "not a scheduler address; allowed: 'local'" in capsys.readouterr().err


# --- the shipped campaigns ------------------------------------------------------------------------

SHIPPED = sorted((REPO / "campaigns").glob("*.toml"))


def test_the_shipped_campaigns_are_the_ones_documented():
    assert [p.stem for p in SHIPPED] == ["popup_transit", "radar_crosswind_feedback", "radar_crosswind_open_loop",
                                         "radar_detection", "radar_symmetric_turbulence", "radar_threat_position_error",
                                         "terrain_jacksboro"]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_each_shipped_campaign_has_only_schema_keys_and_flies_its_first_run(path, tmp_path):
    import tomllib

    from tests.test_schema import _walk

    schema = json.loads((REPO / "scenarios" / "scenario.schema.json").read_text(encoding="utf-8"))
    _walk(schema, tomllib.loads(path.read_text(encoding="utf-8")), schema, path.name)
    result = run_campaign(path, runs=1, jobs=1, logs_dir=tmp_path, report=False)
    (row,) = read_records(tmp_path / CAMPAIGN_PARQUET)
    assert result.failed == 0 and row["status"] == "arrived", row


def test_the_two_crosswind_campaigns_fly_the_same_worlds():
    from rosefly.sim.scenario import load_scenario

    a, b = (load_scenario(REPO / "campaigns" / f"radar_crosswind_{law}.toml") for law in ("feedback", "open_loop"))
    assert a.run.guidance_law == "feedback" and b.run.guidance_law == "open-loop"
    for i in range(3):
        assert realise(a, a.dispersions, i) == realise(b, b.dispersions, i)


# --- regression ---------------------------------------------------------------------------------------

def test_the_baseline_holds_every_shipped_campaign_as_the_file_declares_it():
    """`make campaigns` compares each shipped campaign with its entry: one per file, with the file's own
    runs and seed (the comparison refuses any other), percentiles in the order P5 <= P50 <= P95 <= P99."""
    from rosefly.sim.reports.baseline import load_baseline
    from rosefly.sim.scenario import load_scenario

    baseline = load_baseline(REPO / "scenarios" / "baseline.json")
    assert sorted(baseline.campaigns) == [p.relative_to(REPO).as_posix() for p in SHIPPED]  # keys relative to the repository
    for path in SHIPPED:
        entry = baseline.campaigns[path.relative_to(REPO).as_posix()]
        dispersions = load_scenario(path).dispersions
        assert (entry.scenario, entry.runs, entry.seed) == (path.stem, dispersions.runs, dispersions.seed)
        for metric in ("ratio", "miss_distance", "flight_time"):
            p = getattr(entry.metrics, metric)
            assert p.P5 <= p.P50 <= p.P95 <= p.P99, (path.stem, metric)


def test_a_campaign_baseline_entry_is_written_compared_and_catches_a_moved_percentile(serial, campaign_file, tmp_path,
                                                                                       capsys):
    from rosefly.sim.reports.baseline import load_baseline, write_baseline
    from rosefly.sim.reports.campaign_regress import compare_campaign, update_campaign_baseline
    from rosefly.sim.reports.regress import RegressError

    statistics = json.loads((serial.folder / "statistics.json").read_text())
    path = tmp_path / "baseline.json"
    shipped = REPO / "scenarios" / "baseline.json"
    path.write_text(shipped.read_text())
    update_campaign_baseline(path, str(campaign_file), statistics, "short_campaign", RUNS, 7)
    baseline = load_baseline(path)
    assert len(baseline.scenarios) == len(load_baseline(shipped).scenarios)  # the scenarios' entries kept
    changes = compare_campaign(baseline, str(campaign_file), statistics, RUNS, 7)
    assert len(changes) == 12 and all(c.within for c in changes)
    # the P95 of the ratio moved by 2e-6 relative, twice its default tolerance
    data = json.loads(path.read_text())
    (key,) = set(data["campaigns"]) - set(json.loads(shipped.read_text()).get("campaigns", {}))  # beside the shipped
    data["campaigns"][key]["metrics"]["ratio"]["P95"] *= 1.0 + 2e-6
    data["campaigns"][key]["note"] = "kept"
    path.write_text(json.dumps(data))
    moved = [c for c in compare_campaign(load_baseline(path), str(campaign_file), statistics, RUNS, 7) if not c.within]
    assert [(c.metric, c.percentile) for c in moved] == [("ratio", "P95")]
    with pytest.raises(RegressError, match="recorded with runs = 6, seed = 7, this campaign has runs = 6, seed = 8"):
        compare_campaign(load_baseline(path), str(campaign_file), statistics, RUNS, 8)
    # rewriting keeps the entry's tolerances and note, and a baseline with campaigns reads back as written
    update_campaign_baseline(path, str(campaign_file), statistics, "short_campaign", RUNS, 7)
    again = load_baseline(path)
    assert again.campaigns[key].note == "kept"
    assert write_baseline(tmp_path / "b2.json", again).read_text() == path.read_text()


def test_the_command_line_writes_and_compares_a_campaign_baseline(tmp_path, capsys):
    from rosefly.sim.cli import main

    path = tmp_path / "c.toml"
    path.write_text(campaign_text(), encoding="utf-8")
    baseline = tmp_path / "baseline.json"
    common = ["campaign", str(path), "--runs", "2", "-j", "1", "--no-replay", "--logs", str(tmp_path / "logs"),
              "--baseline", str(baseline)]
    assert main([*common, "--update-baseline"]) == 0
    assert "wrote the campaign's percentiles to" in capsys.readouterr().out
    assert main(common) == 0
    assert "nothing moved beyond its tolerance" in capsys.readouterr().out
    data = json.loads(baseline.read_text())
    (entry,) = data["campaigns"].values()
    assert (entry["runs"], entry["seed"], entry["tolerances"]["ratio"]) == (2, 7, {"rel": 1e-6})
    entry["metrics"]["miss_distance"]["P50"] += 0.6  # beyond the default 0.5 m
    baseline.write_text(json.dumps(data))
    assert main(common) == 1
    out = capsys.readouterr().out
    assert "MOVED" in out and "1 percentile moved beyond tolerance" in out


def test_the_example_campaign_shows_every_dispersions_field_with_a_comment():
    import tomllib

    from rosefly.sim.file_schema import field_docs
    from rosefly.sim.scenario import ScenarioFile

    text = (REPO / "campaigns" / "radar_symmetric_turbulence.toml").read_text()
    data = tomllib.loads(text)["dispersions"]
    shown = {f"dispersions.{k}" for k in data} | {f"dispersions.turbulence.{k}" for k in data["turbulence"]}
    shown |= {f"dispersions.vary.{k}" for table in data["vary"] for k in table}
    assert shown == {p for p in field_docs(ScenarioFile) if p.startswith("dispersions.")}
    section = text[text.index("[dispersions]"):]
    for line in section.splitlines():
        if "=" in line and not line.startswith("#"):
            assert "#" in line, f"no comment on: {line}"


def test_a_worker_killed_mid_campaign_costs_no_run(campaign_file, serial, tmp_path):
    """kill -9 of a pool worker: its chunk and the others in the broken pool are flown again, one run a task."""
    import threading

    import psutil

    logs = tmp_path / "dead"
    result: dict = {}
    started = time.time()
    thread = threading.Thread(target=lambda: result.update(r=run_campaign(
        campaign_file, jobs=2, chunk=2, logs_dir=logs, report=False)))
    thread.start()
    deadline = time.monotonic() + 120
    while not (logs / "parts").is_dir() or not list((logs / "parts").glob("*.parquet")):
        assert time.monotonic() < deadline and thread.is_alive()
        time.sleep(0.02)
    # the pool's workers: forked by this process since the campaign started (same command line; not the
    # resource tracker, which multiprocessing execs, nor processes of earlier tests)
    me = psutil.Process()
    victims = [p for p in me.children() if p.create_time() >= started - 1.0 and p.cmdline() == me.cmdline()]
    assert len(victims) == 2
    for victim in victims:  # both busy: their chunks break the pool
        victim.kill()
    thread.join(timeout=300)
    assert result["r"].failed == 0
    assert table(logs).equals(table(serial.folder))
    # three chunks of two runs on two busy workers, both killed: their runs came back one run a part
    singles = [p for p in (logs / "parts").glob("*.parquet") if p.stem.split("-")[1] == p.stem.split("-")[2]]
    assert singles


@pytest.mark.accept  # 13 s (a scheduler and a worker process): make accept; make test runs a LocalCluster above
def test_a_campaign_runs_on_a_scheduler_and_worker_started_with_the_dask_command_line(campaign_file, serial, tmp_path):
    """What the README says: `dask scheduler`, `dask worker ADDRESS --nthreads 1`, `rosefly campaign --scheduler`."""
    dask = str(Path(sys.executable).parent / "dask")
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    info = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", str(info)], env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL, start_new_session=True)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text().strip():
            assert time.monotonic() < deadline and scheduler.poll() is None, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        worker = subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers", "2", "--no-dashboard"],
                                  env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        logs = tmp_path / "cluster"
        done = subprocess.run([*ROSEFLY, "campaign", str(campaign_file), "--scheduler", address, "--logs", str(logs),
                               "--no-replay"], env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, (done.stdout, done.stderr)
        assert table(logs).equals(table(serial.folder))
    finally:
        for process in (worker, scheduler):
            if process is not None:
                os.killpg(process.pid, signal.SIGTERM)
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(process.pid, signal.SIGKILL)


def test_a_run_flown_with_tasks_made_earlier_has_its_missions_meter_and_law(tmp_path):
    """A campaign plans its scenario once and sends every chunk of runs those tasks: a classification
    mission's look meter and law travel in its tasks, not in a process-wide registry, so a run flown
    with the tasks given flies the same records as one that plans, and flying registers nothing."""
    from rosefly.guidance import laws
    from rosefly.sim import meters
    from rosefly.sim.runs.campaign_runs import nominal_tasks

    text = (REPO / "scenarios" / "classify_two_looks.toml").read_text(encoding="utf-8") + (
        "\n[dispersions]\nruns = 2\nseed = 3\n[[dispersions.vary]]\nquantity = \"wind.speed\"\n"
        "distribution = \"uniform\"\nlow = 0.0\nhigh = 2.0\n")
    source = str(tmp_path / "classify.toml")
    registered = (list(meters.meter_factories()), list(laws._registered))
    first, _ = fly_runs(text, source, [0], 3)  # planned in the call
    tasks = nominal_tasks(parse_scenario(text, source))
    assert tasks[0].meters and "feedback" in tasks[0].laws  # the look meter and the mission's law
    again, _ = fly_runs(text, source, [0], 3, tasks=tasks)  # as a campaign's worker flies: the tasks given
    assert (list(meters.meter_factories()), list(laws._registered)) == registered
    assert again == first
    assert [r.vehicle.guidance_law for r in first] == ["path-follower"]  # the mission's follower (its own name)
