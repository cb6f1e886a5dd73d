"""Cost-length curves of a scenario (``rosefly plan --curve``) and the chapter V figures."""

import math
from pathlib import Path

import numpy as np
import pytest

import guidance as g
from sim.cli import main
from sim.curves import curve_figure, vehicle_curve
from sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_curve_of_a_scenario_matches_constrained_plans():
    scenario = load_scenario(SCENARIOS / "radar_exact_length.toml")
    curve = vehicle_curve(scenario, 0, points=12)
    spec, radar = scenario.vehicles[0], scenario.threats[0]
    assert curve.min_length == pytest.approx(math.dist(spec.start, spec.goal), rel=1e-12)
    i = 5
    p = g.plan(spec.start, spec.goal, [radar], length=float(curve.lengths[i]))
    assert p.cost == pytest.approx(curve.costs[i], rel=1e-6)
    assert p.diagnostics["lambda"] == pytest.approx(curve.lambdas[i], rel=1e-5, abs=1e-25)
    # the minimum of the curve is the closed form at l*
    assert np.min(curve.costs) >= g.plan(spec.start, spec.goal, [radar]).cost * (1 - 1e-6)
    figure = curve_figure(curve, "test", spec.plan.length)
    line = figure.axes[0].lines[0]
    np.testing.assert_allclose(line.get_xdata(), curve.lengths / 1000.0)
    np.testing.assert_allclose(line.get_ydata(), curve.costs)


def test_plan_curve_command_writes_the_picture(tmp_path, capsys):
    assert main(["plan", str(SCENARIOS / "radar_symmetric.toml"), "--curve", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    png = tmp_path / "radar_symmetric-c172-curve.png"
    assert f"picture: {png}" in out and "feasible lengths" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_curve_needs_one_threat():
    scenario = load_scenario(SCENARIOS / "radar_symmetric.toml")
    two = type(scenario)(**{**scenario.__dict__, "threats": scenario.threats * 2})
    with pytest.raises(ValueError, match="exactly one threat"):
        vehicle_curve(two, 0)


def test_constrained_figure_paths_meet_their_constraints():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sim.figures import constrained_paths

    fig = Figure()
    FigureCanvasAgg(fig)
    constrained_paths(fig)
    exact, fuel = fig.axes[:2]
    l_star = g.single_threat(1.0, 1.0, math.radians(45.0)).length
    for line, factor in zip(exact.lines, (1.0, 1.1, 1.2, 1.3)):
        xy = np.stack([line.get_xdata(), line.get_ydata()], axis=1)
        assert g.path_length(xy) == pytest.approx(factor * l_star, rel=1e-6)
        np.testing.assert_allclose(xy[-1], (math.cos(math.pi / 4), math.sin(math.pi / 4)), atol=1e-9)
    for line, limit in zip(fuel.lines, (3.0, 5.0, 8.0, 12.667841)):
        xy = np.stack([line.get_xdata(), line.get_ydata()], axis=1)
        assert g.path_length(xy) == pytest.approx(limit, rel=1e-6)  # beyond 60 deg the limit is active
