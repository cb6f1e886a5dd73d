"""Cost-length curves J*(L) of a scenario's vehicles (``rosefly plan SCENARIO --curve``).

For each single-threat vehicle: the optimal exposure against the exact path length between the
straight-line distance and the longest minimising path (or three times the distance where no
unconstrained optimum exists), as in Hebert Fig. 5.10 and 6.2, printed as a table and drawn to
``<out>/<scenario>-<vehicle>-curve.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from rosefly.guidance.planners.constrained import CostLengthCurve, cost_length_curve, length_bounds

from ..logs.files import atomic_output
from ..scenario import Scenario

__all__ = ["vehicle_curve", "curve_figure", "write_cost_length_curves"]

CURVE_POINTS = 50


def vehicle_curve(scenario: Scenario, index: int, points: int = CURVE_POINTS) -> CostLengthCurve:
    """J*(L) of vehicle ``index`` over its feasible lengths (one threat only)."""
    spec = scenario.vehicles[index]
    if len(scenario.threats) != 1:
        raise ValueError(f"{scenario.source}: vehicles[{index}]: a cost-length curve needs exactly one threat, "
                         f"the scenario has {len(scenario.threats)}")
    threat = scenario.threats[0]
    shortest, longest = length_bounds(spec.start, spec.goal, threat)
    top = longest if math.isfinite(longest) else 3.0 * shortest
    lengths = shortest + (top - shortest) * np.linspace(0.002, 0.998, points)
    return cost_length_curve(spec.start, spec.goal, threat, lengths)


def curve_figure(curve: CostLengthCurve, title: str, marked_length: float | None = None) -> Figure:
    """The curve J*(L) (km on the axis) with the unconstrained optimum and a constraint marked."""
    fig = Figure(figsize=(7.0, 4.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(curve.lengths / 1000.0, curve.costs, "-", label="J*(L), exact length L")
    ax.axvline(curve.min_length / 1000.0, color="grey", ls=":", label="straight-line distance")
    if math.isfinite(curve.unconstrained_length):
        ax.axvline(curve.unconstrained_length / 1000.0, color="green", ls="--", label="unconstrained optimum l*")
    if marked_length is not None:
        ax.axvline(marked_length / 1000.0, color="red", ls="-.", label="scenario constraint")
    ax.set_xlabel("path length L (km)")
    ax.set_ylabel("optimal exposure J*")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def write_cost_length_curves(scenario: Scenario, out_dir: Path) -> list[str]:
    """Print lines (a table per vehicle) and write each vehicle's curve PNG into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    for i, spec in enumerate(scenario.vehicles):
        curve = vehicle_curve(scenario, i)
        marked = spec.plan.length if spec.plan.length is not None else spec.plan.max_length
        png = out_dir / f"{scenario.name}-{spec.name}-curve.png"
        fig = curve_figure(curve, f"{scenario.name}: {spec.name}", marked)
        with atomic_output(png) as stream:  # png.partial, renamed when complete
            fig.savefig(stream, format="png")
        lines.append(f"{spec.name}: feasible lengths {curve.min_length:.1f} m .. "
                     f"{curve.max_length:.1f} m, unconstrained optimum {curve.unconstrained_length:.1f} m")
        lines.append(f"{'length_m':>12}  {'cost':>12}  {'lambda':>12}")
        for length, cost, lam in zip(curve.lengths[::5], curve.costs[::5], curve.lambdas[::5]):
            lines.append(f"{length:12.1f}  {cost:12.6g}  {lam:12.4g}")
        lines.append(f"picture: {png}")
    return lines
