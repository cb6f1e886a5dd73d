"""Cost-length curves of a scenario (``rosefly plan --curve``) and the chapter V figures."""

import math
from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance as g
from rosefly.sim.cli import main
from rosefly.sim.reports.curves import curve_figure, vehicle_curve
from rosefly.sim.scenario import load_scenario

pytestmark = pytest.mark.filterwarnings("error::rosefly.guidance.PlanningWarning")

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_curve_of_a_scenario_matches_constrained_plans():
    scenario = load_scenario(SCENARIOS / "radar_exact_length.toml")
    curve = vehicle_curve(scenario, 0, points=12)
    spec, radar = scenario.vehicles[0], scenario.threats[0]
    assert curve.min_length == pytest.approx(math.dist(spec.start, spec.goal), rel=1e-12, abs=0.0)
    i = 5
    p = g.plan(spec.start, spec.goal, [radar], length=float(curve.lengths[i]))
    # the curve (continuation along the lengths) and a plan solved at one length: the same extremal,
    # observed 0 relative at i = 5 (at most 1.5e-14 over the curve); and the plan's polyline 1.1e-8 above
    assert p.diagnostics["exact_cost"] == pytest.approx(curve.costs[i], rel=1e-14, abs=0.0)
    assert p.diagnostics["lambda"] == pytest.approx(curve.lambdas[i], rel=1e-13, abs=0.0)
    assert p.cost == pytest.approx(curve.costs[i], rel=1e-7, abs=0.0)
    # no length does better than the free optimum, |w_goal - w_start| / 3 by hand (Sec. 3.3)
    z0, zf = (complex(q[0] - radar.east, q[1] - radar.north) for q in (spec.start, spec.goal))
    free = radar.power * abs(zf**-3 - z0**-3) / 3.0
    assert np.min(curve.costs) > free
    assert curve.unconstrained_length == pytest.approx(g.plan(spec.start, spec.goal, [radar]).length, rel=1e-15,
                                                       abs=0.0)
    figure = curve_figure(curve, "test", spec.plan.length)
    line = figure.axes[0].lines[0]
    np.testing.assert_allclose(line.get_xdata(), curve.lengths / 1000.0, rtol=1e-15)  # the data, as drawn
    np.testing.assert_allclose(line.get_ydata(), curve.costs, rtol=1e-15)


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

    from rosefly.sim.reports.figures import constrained_paths

    fig = Figure()
    FigureCanvasAgg(fig)
    constrained_paths(fig)
    exact, fuel = fig.axes[:2]
    l_star = g.single_threat(1.0, 1.0, math.radians(45.0)).length
    for line, factor in zip(exact.lines, (1.0, 1.1, 1.2, 1.3)):
        xy = np.stack([line.get_xdata(), line.get_ydata()], axis=1)
        assert g.path_length(xy) == pytest.approx(factor * l_star, rel=1e-6, abs=0.0)
        np.testing.assert_allclose(xy[-1], (math.cos(math.pi / 4), math.sin(math.pi / 4)), atol=1e-9)
    for line, limit in zip(fuel.lines, (3.0, 5.0, 8.0, 12.667841)):
        xy = np.stack([line.get_xdata(), line.get_ydata()], axis=1)
        assert g.path_length(xy) == pytest.approx(limit, rel=1e-6, abs=0.0)  # beyond 60 deg the limit is active
