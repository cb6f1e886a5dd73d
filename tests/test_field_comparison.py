"""One field of radars flown by the global planner, the minimax baseline and the direct method, compared
in the batch report; the global plan's candidates logged, read back and drawn (issue 10).

Real JSBSim flights of a short field (6 radars, start and goal 4.5 km apart, a 5.6 km budget;
at 3 km the minimax plan's chatter is too tight for the c172 to arrive), a real
batch through the CLI, the MCAP logs and report.md read back.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.sim.cli import main
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.reports.comparison import COMPARISON_HEADING, problem_key
from rosefly.sim.reports.pictures import candidate_label, flight_figure

# An acceptance test (make accept), not part of make test: make test stays under 4 minutes on 2 cores.
pytestmark = pytest.mark.accept

FIELD = ((-1125.0, 675.0), (-300.0, -525.0), (225.0, 225.0), (900.0, -750.0), (1275.0, 600.0), (450.0, 1125.0))
START, GOAL, BUDGET = (-2250.0, 0.0), (2250.0, 0.0), 5625.0
METHODS = ("global", "minimax", "direct")


def _scenario(method: str, goal: tuple[float, float] = GOAL) -> str:
    threats = "".join(f'[[threats]]\nkind = "radar"\neast = {e}\nnorth = {n}\n\n' for e, n in FIELD)
    return (f'name = "field_{method}"\n\n[world]\norigin = {{ lat = 39.78, lon = -84.05 }}\n\n{threats}'
            f'[[vehicles]]\nname = "c172"\naircraft = "c172x"\nstart = {{ east = {START[0]}, north = {START[1]} }}\n'
            f'goal = {{ east = {goal[0]}, north = {goal[1]} }}\naltitude = 1500.0\nspeed = 52.0\n\n'
            f'[vehicles.plan]\nmethod = "{method}"\nmax_length = {BUDGET}\n\n[run]\ntimeout = 300.0\n'
            f'capture_radius = 150.0\n')


@pytest.fixture(scope="module")
def field_batch(tmp_path_factory):
    folder = tmp_path_factory.mktemp("field")
    files = []
    for method in METHODS:
        files.append(folder / f"field_{method}.toml")
        files[-1].write_text(_scenario(method))
    logs = folder / "logs"
    assert main(["batch", "-j", "1", "--logs", str(logs), *map(str, files)]) == 0
    return logs


def _log(logs: Path, method: str):
    return read_flight_log(next(logs.glob(f"field_{method}*.mcap")))


def test_the_report_tabulates_planned_and_realised_exposure_of_each_method_on_the_same_field(field_batch):
    report = (field_batch / "report.md").read_text()
    section = report.split(f"## {COMPARISON_HEADING}", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| field_")]
    assert [r.split(" | ")[0][2:] for r in rows] == sorted(
        [f"field_{m}" for m in METHODS],
        key=lambda s: _log(field_batch, s.split("_")[1]).vehicles["c172"].states["exposure_planar"][-1])
    realised = {}
    for method in METHODS:
        log = _log(field_batch, method)
        track = log.vehicles["c172"]
        assert track.plan.method == method and log.statuses["c172"] == "arrived"
        realised[method] = float(track.states["exposure_planar"][-1])
        row = next(r for r in rows if r.startswith(f"| field_{method} |")).split(" | ")
        # the logged values, as the report prints them
        assert row[4] == f"{track.plan.cost:.4g}" and row[5] == f"{realised[method]:.4g}"
        assert row[6] == f"{realised[method] / track.plan.cost:.4f}"
        assert row[3] == (str(len(track.plan.candidates)) if method == "global" else "–")
    plans = {m: _log(field_batch, m).vehicles["c172"].plan for m in METHODS}
    # the global plan is never above the others (acceptance); the minimax baseline is strictly worse
    assert plans["global"].cost <= min(plans["direct"].cost, plans["minimax"].cost) * (1 + 1e-4)
    assert plans["minimax"].cost > plans["global"].cost and realised["minimax"] > realised["global"]


def test_the_global_plans_candidates_are_logged_listed_and_drawn(field_batch):
    log = _log(field_batch, "global")
    logged = log.vehicles["c172"].plan
    threats = [t.to_threat() for t in log.threats]
    again = guidance.plan(guidance.PlanningProblem(START, GOAL, threats, max_length=BUDGET))  # deterministic
    assert len(logged.candidates) == len(again.candidates) >= 2
    for c, p in zip(logged.candidates, again.candidates):
        assert c.cost == p.cost and c.length == p.length and np.array_equal(c.path, p.path)
        assert (c.left, c.right) == (p.homotopy.left, p.homotopy.right)
        # its class, recomputed from the logged path: the angle swept about each threat
        for i, t in enumerate(threats):
            bearing = np.arctan2(c.path[:, 1] - t.north, c.path[:, 0] - t.east)
            swept = float(np.sum(np.angle(np.exp(1j * np.diff(bearing)))))
            assert (i in c.left) == (swept > 0.0) and (i in c.right) == (swept < 0.0)
    assert logged.candidates[0].cost == logged.cost and np.array_equal(logged.candidates[0].path, logged.path)
    # report.md: one row per class under the scenario's picture
    report = (field_batch / "report.md").read_text()
    section = report.split("## field_global", 1)[1].split("\n## ", 1)[0]
    table = [line for line in section.splitlines() if line.startswith("| ") and "class" not in line]
    assert len(table) == len(logged.candidates)
    for line, c in zip(table, logged.candidates):
        assert f"| {c.cost:.6g} |" in line and line.startswith(f"| {', '.join(map(str, c.left)) or '–'} |")
    assert table[0].endswith("| yes |") and not any(line.endswith("| yes |") for line in table[1:])
    # the flight picture: every other class thin, over the exposure field
    fig = flight_figure(log)
    axes = fig.axes[0]
    lines = {line.get_label(): line for line in axes.lines}
    for c in logged.candidates[1:]:
        assert np.allclose(lines[candidate_label("c172", c)].get_xydata() * 1e3, c.path, rtol=0.0, atol=1e-9)
    field = axes.images[0].get_array()
    x0, x1, y0, y1 = axes.images[0].get_extent()
    ee, nn = np.meshgrid(np.linspace(x0, x1, field.shape[1]) * 1e3, np.linspace(y0, y1, field.shape[0]) * 1e3)
    rate = sum(1.0 / ((ee - e) ** 2 + (nn - n) ** 2) ** 2 for e, n in FIELD)
    assert np.allclose(field, np.log10(rate), rtol=1e-12, atol=1e-12)
    # a plan without candidates draws no field
    assert not flight_figure(_log(field_batch, "direct")).axes[0].images
    assert math.isfinite(logged.cost)


def test_the_problem_key_is_the_threats_start_and_goal(field_batch):
    log = _log(field_batch, "minimax")
    plan = log.vehicles["c172"].plan
    key = problem_key(log, plan)
    assert key == problem_key(_log(field_batch, "global"), _log(field_batch, "global").vehicles["c172"].plan)
    moved = np.array(plan.path)
    moved[-1] += (0.0, 400.0)                                  # another goal: another problem
    assert problem_key(log, replace(plan, path=moved)) != key
    fewer = replace(log, threats=log.threats[1:])              # another field
    assert problem_key(fewer, plan) != key


def test_inconsistent_candidate_fields_are_a_named_log_error():
    from rosefly.sim.logs.reader import _plan_record
    from rosefly.sim.logs.schema import FlightLogError, message_types

    plan = message_types().plan
    good = dict(vehicle="c172", path_east=[0.0, 1.0], path_north=[0.0, 0.0], candidate_costs=[1.0],
                candidate_lengths=[1.0], candidate_sizes=[2], candidate_east=[0.0, 1.0], candidate_north=[0.0, 0.0],
                candidate_left=["0,2"], candidate_right=[""])
    (c,) = _plan_record(plan(**good)).candidates
    assert (c.left, c.right) == ((0, 2), ()) and np.array_equal(c.path, [[0.0, 0.0], [1.0, 0.0]])
    assert _plan_record(plan(vehicle="c172", path_east=[0.0, 1.0], path_north=[0.0, 0.0])).candidates == ()
    for bad in (dict(candidate_sizes=[3]), dict(candidate_costs=[1.0, 2.0]), dict(candidate_north=[0.0])):
        with pytest.raises(FlightLogError, match="the plan message of 'c172' holds inconsistent candidate fields"):
            _plan_record(plan(**(good | bad)))
