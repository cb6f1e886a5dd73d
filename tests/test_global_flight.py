"""The global planner's shipped scenarios flown on JSBSim, and its pictures (issue 10, part B).

The other flights (two_radars_between, two_radars_around, the radar fields) run in ``make demo``; observed: realised /
planned planar exposure 1.00002 (between), 1.00007 (around), 0.99985 (field by global) and 0.99983 (field by direct).
"""

from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from rosefly import guidance as g
from rosefly.sim import fly, load_scenario
from rosefly.sim.cli import main
from rosefly.sim.reports.pictures import CHOSEN_LABEL, candidates_figure

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.mark.parametrize("name", ["two_radars_unequal"])  # two_radars_between: 1.8e-5, in make demo
def test_calm_global_flights_realise_the_plan(tmp_path, name):
    result = fly(load_scenario(SCENARIOS / f"{name}.toml"), logs_dir=tmp_path)
    (v,) = result.vehicles
    assert v.method == "global" and v.guidance_law == "path-follower" and v.status == "arrived"
    # acceptance: within 2%; observed ratio - 1 = 4.0e-5, miss 0.34 m
    assert v.ratio == pytest.approx(1.0, abs=1e-3)
    assert v.miss_distance < 2.0
    assert v.planned_length <= load_scenario(SCENARIOS / f"{name}.toml").vehicles[0].plan.max_length * (1 + 1e-8)


def test_the_candidates_picture_draws_the_field_every_class_and_the_chosen_path():
    threats = [g.Radar(0.0, 4000.0), g.Radar(0.0, -4000.0), g.Radar(3000.0, 500.0, power=0.3)]
    p = g.plan_global(g.PlanningProblem((-10e3, 0.0), (10e3, 0.0), threats, max_length=30e3), samples=256)
    fig = candidates_figure(p, grid_points=101)
    axes = fig.axes[0]
    # the image is log10 of the summed rate at its nodes (recomputed here from the threats)
    field = axes.images[0].get_array()
    x0, x1, y0, y1 = axes.images[0].get_extent()
    east, north = np.linspace(x0, x1, 101) * 1e3, np.linspace(y0, y1, 101) * 1e3
    ee, nn = np.meshgrid(east, north)
    rate = sum(t.power / ((ee - t.east) ** 2 + (nn - t.north) ** 2) ** 2 for t in threats)
    assert np.allclose(field, np.log10(rate), rtol=1e-12, atol=1e-12)
    lines = {line.get_label(): line for line in axes.lines}
    chosen = [line for label, line in lines.items() if label.startswith(CHOSEN_LABEL.format(cost=p.cost))]
    assert len(chosen) == 1 and np.allclose(chosen[0].get_xydata() * 1e3, p.path)
    for c in p.candidates[1:]:  # each other class, labelled by its sides and cost
        label = next(label for label in lines if f"cost {c.cost:.4g}" in label and not label.startswith("chosen"))
        assert np.allclose(lines[label].get_xydata() * 1e3, c.path)


def test_plan_candidates_writes_the_picture(tmp_path, capsys):
    assert main(["plan", str(SCENARIOS / "two_radars_between.toml"), "--candidates", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    picture = tmp_path / "two_radars_between-c172-candidates.png"
    assert f"picture: {picture}" in out and "global" in out
    assert imread(picture).shape[:2] == (750, 900)
