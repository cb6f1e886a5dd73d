"""The dissertation's characteristic figures (Hebert chapters III-VI and VIII), redrawn from our planners.

Every figure is a function that draws into a :class:`matplotlib.figure.Figure`; :data:`FIGURES`
registers them with their file names, and :func:`write_figures` writes them all. A later planner
adds its figure by appending ``(file name, function)`` to the registry (or by passing its own
registry to :func:`write_figures`).

Distances are normalised by the start range ``Ro`` (the threat at the origin, the start at polar
angle 0), as in the dissertation; angles on axes are in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy.optimize import brentq

from rosefly import guidance
from rosefly.guidance import single_threat

from ..logs.files import atomic_output

__all__ = ["FigureFunction", "FIGURES", "RANGE_RATIOS", "THETA_F_DEG", "write_figures",
           "radar_paths", "passive_paths", "radar_r_max", "radar_length", "radar_versus_passive",
           "constrained_paths", "cost_length", "two_radar_decision", "two_radar_classes", "minimax_paths",
           "two_radar_off_edge", "OFF_EDGE_BUDGET", "voronoi_paths", "variable_end_paths", "VORONOI_SEED",
           "exposure_maximisation",
           "r_max_label",
           "length_label"]

FigureFunction = Callable[[Figure], None]
"""Draws one figure into an empty Figure (labelled axes and a legend)."""

RANGE_RATIOS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0)
"""Rf/Ro of the curves in Figs. 3.13 and 3.15 (and of the path families)."""

THETA_F_DEG = np.linspace(0.25, 59.0, 236)
"""theta_f samples of Figs. 3.13 and 3.15, deg: the interval (0, 59 deg]."""

_PATH_THETAS_RADAR = (15.0, 30.0, 45.0, 59.0)  # deg, one panel each (Fig. 3.7 is 45 deg, Fig. 3.14 20 deg)
_PATH_THETAS_PASSIVE = (30.0, 60.0, 120.0, 170.0)  # deg (Fig. 4.2 is 60 deg)
_PATH_SAMPLES = 400
_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def r_max_label(range_ratio: float) -> str:
    """Legend label of the Rf/Ro curve in :func:`radar_r_max` and :func:`radar_length`."""
    return f"Rf/Ro = {range_ratio:g}"


length_label = r_max_label


def _path_xy(range_ratio: float, theta_f: float, exponent: int) -> np.ndarray:
    """Optimal path from (1, 0) to Rf/Ro at theta_f, in Cartesian units of Ro, shape (N, 2)."""
    solution = single_threat(1.0, range_ratio, theta_f, exponent)
    r, theta = solution.polar_points(np.linspace(0.0, 1.0, _PATH_SAMPLES))
    if theta_f > 0.0:  # equal steps of angle too (Eq. 3.4 / 4.4): smooth far from the threat
        theta_even = np.linspace(0.0, theta_f, _PATH_SAMPLES)
        theta = np.concatenate([theta, theta_even])
        r = np.concatenate([r, solution.radius(theta_even)])
        order = np.argsort(theta, kind="stable")
        theta, r = theta[order], r[order]
    return np.column_stack([r * np.cos(theta), r * np.sin(theta)])


def _path_panels(fig: Figure, exponent: int, thetas_deg: Sequence[float], what: str, equation: str) -> None:
    axes = fig.subplots(2, 2).ravel()
    for ax, theta_deg in zip(axes, thetas_deg):
        theta_f = math.radians(theta_deg)
        for colour, ratio in zip(_COLOURS, RANGE_RATIOS):
            xy = _path_xy(ratio, theta_f, exponent)
            ax.plot(xy[:, 0], xy[:, 1], color=colour, label=r_max_label(ratio))
            ax.plot(xy[-1, 0], xy[-1, 1], "o", color=colour, markersize=4)
        ax.plot(0.0, 0.0, "^", color="black", markersize=8, label=what)
        ax.plot(1.0, 0.0, "s", color="black", markersize=4, label="start (Ro = 1)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"θf = {theta_deg:g}°", fontsize="medium")
        ax.set_xlabel("x / Ro")
        ax.set_ylabel("y / Ro")
        ax.grid(True, linewidth=0.4, alpha=0.5)
    axes[0].legend(fontsize="x-small", loc="best")
    fig.suptitle(f"Optimal paths around a {what}, {equation}", fontsize="medium")


def radar_paths(fig: Figure) -> None:
    """Optimal radar paths for Rf/Ro = 1..4 at several theta_f (as Figs. 3.7 and 3.14; Eq. 3.4)."""
    _path_panels(fig, 4, _PATH_THETAS_RADAR, "radar", "R(θ) = Ro (sin(3θ + φ) / sin φ)^(1/3) (Eq. 3.4)")


def passive_paths(fig: Figure) -> None:
    """Optimal passive-sensor paths for Rf/Ro = 1..4 (circles through sensor, start, goal; Fig. 4.2)."""
    _path_panels(fig, 2, _PATH_THETAS_PASSIVE, "passive sensor", "R(θ) = Ro sin(θ + φ) / sin φ (Thm. 4.2.1)")


def _against_theta_f(fig: Figure, quantity: Callable[[guidance.SingleThreatSolution], float], ylabel: str,
                     title: str) -> None:
    ax = fig.subplots()
    for colour, ratio in zip(_COLOURS, RANGE_RATIOS):
        values = [quantity(single_threat(1.0, ratio, math.radians(t), 4)) for t in THETA_F_DEG]
        ax.plot(THETA_F_DEG, values, color=colour, label=r_max_label(ratio))
    ax.set_xlim(0.0, 60.0)
    ax.set_xlabel("θf (deg)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(loc="upper left")


def radar_r_max(fig: Figure) -> None:
    """R*max/Ro against theta_f for Rf/Ro = 1..4 (Fig. 3.13; Eq. 3.46)."""
    _against_theta_f(fig, lambda s: s.r_max, "R*max / Ro",
                     "Largest range of the optimal radar path (Fig. 3.13, Eq. 3.46)")


def radar_length(fig: Figure) -> None:
    """l*/Ro against theta_f for Rf/Ro = 1..4 (Fig. 3.15; elliptic integrals of Remark 3.8.2)."""
    _against_theta_f(fig, lambda s: s.length, "l* / Ro",
                     "Length of the optimal radar path (Fig. 3.15, Remark 3.8.2)")


def _finish_map(ax, title: str, xlabel: str, ylabel: str, legend_size: str) -> None:
    """Equal axes, title, labels, a light grid and the legend below a map panel."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title, fontsize="medium")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(fontsize=legend_size, loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)


def radar_versus_passive(fig: Figure) -> None:
    """Radar and passive-sensor optima between the same end points, from :func:`rosefly.guidance.plan`."""
    axes = fig.subplots(1, 3)
    start = (0.0, 1.0)  # Ro = 1, due north of the threat
    for ax, (ratio, theta_deg) in zip(axes, ((1.0, 45.0), (2.0, 30.0), (3.0, 55.0))):
        theta_f = math.radians(theta_deg)
        goal = (ratio * math.sin(theta_f), ratio * math.cos(theta_f))  # clockwise from the start
        for threat, colour, name in ((guidance.Radar(0.0, 0.0), "tab:red", "radar (1/r⁴)"),
                                     (guidance.PassiveSensor(0.0, 0.0), "tab:olive", "passive (1/r²)")):
            p = guidance.plan(start, goal, [threat], method="closed-form")
            ax.plot(p.path[:, 0], p.path[:, 1], color=colour, label=f"{name}, l* = {p.length:.3f} Ro")
        direct = np.array([start, goal])
        ax.plot(direct[:, 0], direct[:, 1], ":", color="0.5", label=f"straight, l = {math.dist(start, goal):.3f} Ro")
        ax.plot(0.0, 0.0, "^", color="black", markersize=8, label="threat")
        ax.plot(*start, "s", color="black", markersize=4)
        ax.plot(*goal, "o", color="black", markersize=4)
        _finish_map(ax, f"Rf/Ro = {ratio:g}, θf = {theta_deg:g}°", "east / Ro", "north / Ro", "small")
    fig.suptitle("Radar versus passive-sensor optimum for the same end points", fontsize="medium")


def _unit_problem(theta_deg: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Start (1, 0) and goal at unit range and ``theta_deg`` counter-clockwise (Ro = Rf = 1)."""
    theta = math.radians(theta_deg)
    return (1.0, 0.0), (math.cos(theta), math.sin(theta))


def constrained_paths(fig: Figure) -> None:
    """Length-constrained optima (Fig. 5.7 analogue): exact lengths at 45 deg, fuel limits at 130 deg."""
    radar = guidance.Radar(0.0, 0.0)
    axes = fig.subplots(1, 2)
    cases = ((45.0, "length", (1.0, 1.1, 1.2, 1.3)), (130.0, "max_length", (3.0, 5.0, 8.0, 12.667841)))
    for ax, (theta_deg, option, factors) in zip(axes, cases):
        start, goal = _unit_problem(theta_deg)
        scale = single_threat(1.0, 1.0, math.radians(theta_deg)).length if option == "length" else 1.0
        for factor, colour in zip(factors, _COLOURS):
            p = guidance.plan(start, goal, [radar], **{option: factor * scale})
            label = (f"L = {factor:g} l*" if option == "length" else f"L ≤ {factor:g} Ro") + \
                f", J = {p.cost:.4f}, λ = {p.diagnostics.get('lambda', 0.0):.3g}"
            ax.plot(p.path[:, 0], p.path[:, 1], color=colour, label=label)
        ax.plot(0.0, 0.0, "^", color="black", markersize=8, label="radar")
        _finish_map(ax, f"Ro = Rf = 1, θf = {theta_deg:g}°", "x / Ro", "y / Ro", "x-small")
    fig.suptitle("Minimum radar exposure with a path-length constraint (Eq. 5.11)", fontsize="medium")


def cost_length(fig: Figure) -> None:
    """Optimal cost against the exact path length, J*(L) (Fig. 5.10 analogue), Ro = Rf = 1."""
    radar = guidance.Radar(0.0, 0.0)
    ax = fig.subplots(1, 1)
    for theta_deg, colour in zip((30.0, 45.0, 55.0, 90.0), _COLOURS):
        start, goal = _unit_problem(theta_deg)
        shortest, longest = guidance.length_bounds(start, goal, radar)
        top = longest if math.isfinite(longest) else 4.0
        curve = guidance.cost_length_curve(start, goal, radar, shortest + (top - shortest) * np.linspace(0.01, 0.99, 50))
        ax.plot(curve.lengths, curve.costs, color=colour, label=f"θf = {theta_deg:g}°")
        if math.isfinite(curve.unconstrained_length):
            best = single_threat(1.0, 1.0, math.radians(theta_deg))
            ax.plot(best.length, best.cost, "o", color=colour)
    ax.set_xlabel("path length L / Ro")
    ax.set_ylabel("optimal exposure J* Ro³")
    ax.set_title("J*(L): dots are the unconstrained optima (λ = 0); beyond 60° J* falls towards "
                 "the go-around value", fontsize="small")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(fontsize="small")


def two_radar_decision(fig: Figure) -> None:
    """Go between or go around two radars (Sec. 6.3.1): the critical angle against the power ratio
    (Lemma 6.3.1, Table 6.1 recomputed) and the break-even loci of Fig. 6.17."""
    left, right = fig.subplots(1, 2)
    ratios = np.geomspace(1.02, 30.0, 120)
    left.plot(ratios, [math.degrees(guidance.critical_angle(a)) for a in ratios], color=_COLOURS[0],
              label="θB − θA at the Apollonius centre (ds = r dθ)")
    table = (2.0, 3.0, 4.0, 10.0)
    left.plot(table, [math.degrees(guidance.critical_angle(a)) for a in table], "o", color=_COLOURS[0])
    left.plot(table, (14.37, 21.91, 27.05, 43.40), "x", color=_COLOURS[3], label="transcript's Table 6.1")
    left.axhline(math.degrees(guidance.critical_angle(1.0)), color="black", linestyle="--", linewidth=0.8,
                 label="equal powers: θo + θf at a radar (Lemma 6.3.1)")
    left.set_xscale("log")
    left.set_xlabel("power ratio α")
    left.set_ylabel("critical angle (deg)")
    left.set_title("symmetric end points on the Voronoi edge: between is cheaper below", fontsize="small")
    left.grid(True, linewidth=0.4, alpha=0.5)
    left.legend(fontsize="x-small")
    theta_b = np.linspace(math.pi + 0.02, 2.0 * math.pi - 0.02, 40)
    for alpha, colour in zip(table, _COLOURS):
        theta_a = [guidance.break_even_angle(tb, alpha) for tb in theta_b]
        right.plot(np.degrees(theta_b), np.degrees(theta_a), color=colour, label=f"α = {alpha:g}")
    right.set_xlabel("θB (deg)")
    right.set_ylabel("θA (deg)")
    right.set_title("break-even D = 1 (Fig. 6.17): between above a curve, around below", fontsize="small")
    right.grid(True, linewidth=0.4, alpha=0.5)
    right.legend(fontsize="small")


def two_radar_classes(fig: Figure) -> None:
    """Cost against exact length between and around two radars (Figs. 6.11, 6.12): radars at (0, 0)
    and (1, 0), A = (-0.5, 0), B = (0.5, 0.5), each class's Euler-Lagrange extremals."""
    threats = (guidance.Radar(0.0, 0.0), guidance.Radar(1.0, 0.0))
    start, goal = (-0.5, 0.0), (0.5, 0.5)
    guesses = {"around": np.array([start, (-0.45, 0.4), goal]),
               "between": np.array([start, (-0.3, -0.4), (0.3, -0.4), (0.5, 0.0), goal])}
    paths, costs = fig.subplots(1, 2)
    lengths = np.linspace(1.3, 6.0, 20)
    for (name, guess), colour in zip(guesses.items(), _COLOURS):
        curve = guidance.class_cost_length_curve(start, goal, threats, guess, lengths)
        costs.plot(curve.lengths, curve.costs, color=colour, label=f"go {name}")
        for i in (0, 3, 19):
            paths.plot(curve.plans[i].path[:, 0], curve.plans[i].path[:, 1], color=colour, linewidth=0.9,
                       label=f"go {name}" if i == 0 else None)
    for t in threats:
        paths.plot(t.east, t.north, "^", color="black", markersize=8)
    paths.plot(*start, "s", color="black", markersize=4)
    paths.plot(*goal, "o", color="black", markersize=4)
    _finish_map(paths, "extremals of length 1.3, 2.04 and 6", "x", "y", "small")
    costs.set_yscale("log")
    costs.set_xlabel("path length")
    costs.set_ylabel("exposure")
    costs.set_title("cost against length of each class (Fig. 6.12)", fontsize="small")
    costs.grid(True, linewidth=0.4, alpha=0.5)
    costs.legend(fontsize="small")


def minimax_paths(fig: Figure) -> None:
    """The minimax baseline between two equal radars (Figs. 6.18, 6.19): radars at (0, 0) and (1, 0),
    A = (0.5, -0.5), B = (0.5, 0.5), budget 1.5; it chatters about the Voronoi edge, within a step."""
    threats = (guidance.Radar(0.0, 0.0), guidance.Radar(1.0, 0.0))
    start, goal = (0.5, -0.5), (0.5, 0.5)
    ax = fig.subplots(1, 1)
    for step, colour in zip((0.2, 0.05, 0.02), _COLOURS):
        p = guidance.plan_minimax(start, goal, threats, max_length=1.5, step=step)
        ax.plot(p.path[:, 0], p.path[:, 1], color=colour, linewidth=0.9,
                label=f"Δl = {step:g}: exposure {p.cost:.2f}")
    ax.axvline(0.5, color="black", linestyle="--", linewidth=0.8, label="Voronoi edge (exposure 20.57 straight)")
    for t in threats:
        ax.plot(t.east, t.north, "^", color="black", markersize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("minimax (Sec. 6.4): re-planned against the worse radar every Δl; the budget is spent "
                 "in the chatter, then flown straight", fontsize="small")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(fontsize="small", loc="upper left")


VORONOI_SEED = 5
"""Seed of Fig. 6.5's 12 random radars (uniform in a 10 x 10 square, as the dissertation's)."""


def voronoi_paths(fig: Figure) -> None:
    """The Voronoi-graph baseline among 12 random radars (Fig. 6.5), against the global planner: the graph, its
    least-exposure path from A to B within a budget of 1.6 times the distance, refined in its class, and the
    global optimum, each with its exact exposure."""
    rng = np.random.default_rng(VORONOI_SEED)
    threats = tuple(guidance.Radar(float(x), float(y)) for x, y in rng.uniform(0.0, 10.0, (12, 2)))
    start, goal = (1.0, 1.0), (9.0, 9.0)
    problem = guidance.PlanningProblem(start, goal, threats, max_length=1.6 * math.dist(start, goal))
    graph = guidance.voronoi_graph(problem)
    ax = fig.subplots(1, 1)
    for k, (a, b) in enumerate(graph.edges):
        ax.plot(*graph.nodes[[a, b]].T, color="tab:gray", linewidth=0.5, label="Voronoi graph" if k == 0 else None)
    for p, colour, label in ((guidance.plan(problem, method="voronoi"), "tab:red", "Voronoi path"),
                             (guidance.plan(problem, method="voronoi", options={"refine": True}), "tab:orange",
                              "Voronoi + refinement"),
                             (guidance.plan(problem, method="global"), "tab:green", "global")):
        ax.plot(p.path[:, 0], p.path[:, 1], color=colour, linewidth=1.4, label=f"{label}: exposure {p.cost:.4g}")
    for t in threats:
        ax.plot(t.east, t.north, "^", color="black", markersize=6)
    ax.annotate("A", start, xytext=(-12, -4), textcoords="offset points")
    ax.annotate("B", goal, xytext=(6, -4), textcoords="offset points")
    ax.set_xlim(-0.5, 10.5)
    ax.set_ylim(-0.5, 10.5)
    _finish_map(ax, "Voronoi-graph planning (Fig. 6.5), 12 random radars, budget 1.6 x |AB|", "x", "y", "small")


def variable_end_paths(fig: Figure) -> None:
    """Variable end points (Figs. 8.1-8.2): one radar at the origin; paths from A to a border y = 2 and out of
    the circle of radius 2, each meeting its curve orthogonally (the transversality condition). (A start below
    the radar has no optimum to the border without a length term: every end point lies beyond 60 deg.)"""
    border, escape = fig.subplots(1, 2)
    radar = guidance.Radar(0.0, 0.0)
    for start, colour in zip(((1.0, 0.5), (-1.0, 1.0), (0.2, 1.2)), _COLOURS):
        p = guidance.plan(start, guidance.GoalLine((0.0, 2.0), (1.0, 0.0)), [radar])
        border.plot(p.path[:, 0], p.path[:, 1], color=colour,
                    label=f"A = {start}: exposure {p.cost:.4g}, cos = {p.details['transversality']:.1e}")
        q = guidance.plan(start, guidance.GoalCircle((0.0, 0.0), 2.0), [radar])
        escape.plot(q.path[:, 0], q.path[:, 1], color=colour, label=f"A = {start}: exposure {q.cost:.4g}")
        for ax in (border, escape):
            ax.plot(*start, "s", color=colour, markersize=4)
    border.axhline(2.0, color="black", linestyle="--", linewidth=0.8, label="border (Fig. 8.1)")
    circle = np.linspace(0.0, 2.0 * math.pi, 200)
    escape.plot(2.0 * np.cos(circle), 2.0 * np.sin(circle), "k--", linewidth=0.8, label="lethality circle")
    for ax in (border, escape):
        ax.plot(0.0, 0.0, "^", color="black", markersize=8)
    _finish_map(border, "to a border: the path meets it orthogonally", "x", "y", "x-small")
    _finish_map(escape, "out of the circle: radial, (1/r0³ - 1/R³)/3", "x", "y", "x-small")


def exposure_maximisation(fig: Figure) -> None:
    """Radar exposure maximisation (App. B, Fig. B.2): the extremals of Eq. B.5 at theta_f = 45 deg, Ro = Rf = 1,
    for several multipliers lambda > 0 (both branches; they merge at lambda_c = 8.093), and the lambda = -8.9
    extremal as Eq. B.5 prints it, which is the length-priced minimiser (see
    :mod:`rosefly.guidance.analysis.exposure_max`)."""
    from rosefly.guidance.analysis.exposure_max import FIG_B2_THETA_F, exposure_extremals

    ax = fig.subplots(1, 1)
    for lam, colour in zip((8.1, 8.242, 8.9, 12.0), _COLOURS):
        for e, style in zip(exposure_extremals(FIG_B2_THETA_F, lam), ("-", "--")):
            ax.plot(e.path[:, 0], e.path[:, 1], style, color=colour,
                    label=f"λ = {lam:g}, Rm = {e.r_min:.4f}: l = {e.length:.4f}, J = {e.exposure:.4f}")
    for e in exposure_extremals(FIG_B2_THETA_F, -8.9):
        ax.plot(e.path[:, 0], e.path[:, 1], color="black", linewidth=0.8,
                label=f"λ = -8.9 (as printed): minimiser, l = {e.length:.4f}")
    chord = np.array([[1.0, 0.0], [math.cos(FIG_B2_THETA_F), math.sin(FIG_B2_THETA_F)]])
    ax.plot(chord[:, 0], chord[:, 1], ":", color="gray", label=f"chord, l = {2 * math.sin(FIG_B2_THETA_F / 2):.4f}")
    ax.plot(0.0, 0.0, "^", color="black", markersize=8)
    _finish_map(ax, "exposure maximisation (App. B): printed l ≈ 0.8418 at λ = -8.9 is the far branch at λ = 8.242",
                "x", "y", "x-small")


OFF_EDGE_BUDGET = 4.0
"""Length budget of the off-edge decision map, in units of the radar separation."""


def _on_edge_break_even(theta_o: float) -> float:
    """Goal angle ``theta_f`` on the bisector at which ``D(theta_o, theta_f) = 1`` (Eq. 6.30), rad."""
    return brentq(lambda tf: guidance.decision_variable(theta_o, tf) - 1.0, 0.0, math.pi / 2 - 1e-9, xtol=1e-14)


def _edge_boundary(start: tuple[float, float], threats: tuple, theta_o: float, low: float) -> float:
    """North of the goal on the edge where Eq. 6.27's between cost equals the best around extremal within
    :data:`OFF_EDGE_BUDGET` (above ``low``, the infinite-budget point: a finite budget only raises around)."""
    guess: list = [None]

    def excess(y: float) -> float:
        around = guidance.best_in_class(start, (0.5, y), threats, OFF_EDGE_BUDGET, 1, guess=guess[0])
        guess[0] = around.path
        return guidance.bisector_costs(theta_o, math.atan(y / 0.5))[0] - around.cost

    return brentq(excess, low, 1.5, xtol=1e-6)


def two_radar_off_edge(fig: Figure) -> None:
    """Go between or go around for goals off the Voronoi edge (Sec. 8.3's open question), budget 4.

    Radars at (0, 0) and (1, 0); the start on the edge at the symmetric break-even point of Lemma
    6.3.1 (half the critical angle); every goal of the grid gets the best extremal of each class
    within the budget (:func:`rosefly.guidance.decision_map`), coloured by ``ln(J_between / J_around)``.
    """
    threats = (guidance.Radar(0.0, 0.0), guidance.Radar(1.0, 0.0))
    theta_o = guidance.critical_angle(1.0) / 2.0
    start = (0.5, -0.5 * math.tan(theta_o))
    east, north = np.linspace(-0.75, 1.75, 15), np.linspace(0.1, 1.0, 8)
    m = guidance.decision_map(start, threats, OFF_EDGE_BUDGET, east, north)
    ax = fig.subplots(1, 1)
    ratio = np.clip(m.log_ratio, -1.0, 1.0)
    mesh = ax.pcolormesh(east, north, np.ma.masked_invalid(ratio), cmap="coolwarm", vmin=-1.0, vmax=1.0,
                         shading="nearest")
    fig.colorbar(mesh, ax=ax, label="ln(J_between / J_around): between cheaper below 0")
    if np.nanmin(ratio) < 0.0 < np.nanmax(ratio):
        ax.contour(east, north, np.nan_to_num(ratio, nan=1.0, posinf=1.0, neginf=-1.0), levels=[0.0],
                   colors="black", linewidths=1.2)
    ax.plot([], [], color="black", label="boundary (between = around)")
    neither = ~np.isfinite(m.between) & ~np.isfinite(m.around)
    if neither.any():
        gx, gy = np.meshgrid(east, north)
        ax.plot(gx[neither], gy[neither], "x", color="0.4", markersize=4, label="beyond the budget")
    # On the edge the between optimum is the edge segment: the map's column there against Eq. 6.27.
    column = int(np.argmin(np.abs(east - 0.5)))
    closed = np.array([guidance.bisector_costs(theta_o, math.atan(y / 0.5))[0] for y in north])
    agreement = float(np.max(np.abs(m.between[:, column] / closed - 1.0)))
    ax.axvline(0.5, color="black", linestyle="--", linewidth=0.8,
               label=f"Voronoi edge: the map's between cost is Eq. 6.27 to {agreement:.0e}")
    edge_goal = 0.5 * math.tan(_on_edge_break_even(theta_o))
    ax.plot(0.5, edge_goal, "*", color="gold", markeredgecolor="black", markersize=12,
            label="on-edge D = 1 (Eq. 6.30: around along the edge through infinity)")
    ax.plot(0.5, _edge_boundary(start, threats, theta_o, edge_goal), "D", color="white", markeredgecolor="black",
            markersize=7, label=f"on-edge boundary within the budget (Eq. 6.27 = best around extremal)")
    for t in threats:
        ax.plot(t.east, t.north, "^", color="black", markersize=8)
    ax.plot(*start, "s", color="black", markersize=5, label="start")
    _finish_map(ax, f"goals off the edge, length budget {OFF_EDGE_BUDGET:g} (radar separation 1); "
                f"{m.solves} extremal solves, {m.unresolved} unresolved", "x", "y", "small")


FIGURES: tuple[tuple[str, FigureFunction], ...] = (
    ("radar_paths.png", radar_paths),
    ("radar_r_max.png", radar_r_max),
    ("radar_length.png", radar_length),
    ("passive_paths.png", passive_paths),
    ("radar_versus_passive.png", radar_versus_passive),
    ("constrained_paths.png", constrained_paths),
    ("cost_length.png", cost_length),
    ("two_radar_decision.png", two_radar_decision),
    ("two_radar_classes.png", two_radar_classes),
    ("minimax_paths.png", minimax_paths),
    ("two_radar_off_edge.png", two_radar_off_edge),
    ("voronoi_paths.png", voronoi_paths),
    ("variable_end_paths.png", variable_end_paths),
    ("exposure_maximisation.png", exposure_maximisation),
)
"""The registry: ``(file name, function drawing into a Figure)``, written in this order."""

_SIZES = {"two_radar_off_edge.png": (9.0, 6.5), "two_radar_decision.png": (12.0, 5.0), "two_radar_classes.png": (12.0, 5.0),
          "radar_versus_passive.png": (13.0, 5.0), "constrained_paths.png": (12.0, 7.0), "radar_paths.png": (10.0, 9.0),
          "passive_paths.png": (10.0, 9.0), "voronoi_paths.png": (8.0, 8.0),
          "variable_end_paths.png": (12.0, 6.0)}
_DEFAULT_SIZE = (8.0, 5.5)  # in


def write_figures(out_dir: Path, figures: Sequence[tuple[str, FigureFunction]] = FIGURES, *,
                  dpi: int = 100) -> list[Path]:
    """Draw every registered figure to a PNG in ``out_dir``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Folder for the PNGs (created if needed).
    figures : sequence of (str, callable)
        The registry to draw; :data:`FIGURES` by default.
    dpi : int
        Resolution, dots per inch.

    Returns
    -------
    list of pathlib.Path
        The files written, in registry order.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = [name for name, _ in figures]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"figure file names must be unique, repeated: {', '.join(duplicates)}")
    written = []
    for name, draw in figures:
        if not name.endswith(".png") or Path(name).name != name:
            raise ValueError(f"figure file name {name!r} must be a plain file name ending in .png")
        fig = Figure(figsize=_SIZES.get(name, _DEFAULT_SIZE), dpi=dpi, layout="constrained")
        FigureCanvasAgg(fig)
        draw(fig)
        path = out_dir / name
        with atomic_output(path) as stream:  # path.partial, renamed when complete
            fig.savefig(stream, format="png")
        written.append(path)
    return written
