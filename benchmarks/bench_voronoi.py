"""Benchmark: the comparison Sec. 8.3 asks for, the Voronoi-graph baseline against minimax and the global planner.

On seeded fields of 3, 5, 10 and 20 radars (``guidance.analysis.planner_comparison.seeded_field``, seeds
0-2, a fuel limit of 1.5 times the 20 km start-goal distance), every method's plan is scored by the same
exact evaluator and timed (CPU s): ``voronoi`` (Fig. 6.5), ``voronoi+refine`` (the graph path refined in
its class), ``minimax`` (Sec. 6.4) and ``global``. The check: the global planner never loses to the
graph (a row where it does is a bug); printed as ``global/voronoi`` (the cost ratio, < 1 where the global
planner wins).

``python -m benchmarks.bench_voronoi --plot docs/images/planner_comparison.png --markdown`` also draws the
docs' figure (each method's cost over the global planner's against the number of radars, and its CPU
time) and prints the docs' table, both from the same run.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
from pathlib import Path

__all__ = ["main", "measure", "plot", "markdown", "SEEDS", "COUNTS", "BUDGET_RATIO"]

SEEDS = (0, 1, 2)
COUNTS = (3, 5, 10, 20)
BUDGET_RATIO = 1.5

# One field's rows: (radars, seed, {method: ComparisonRow}).
Result = tuple[int, int, dict]


def measure(counts=COUNTS, seeds=SEEDS, *, echo: bool = True) -> list[Result]:
    """Every method on every seeded field (printed as it goes when ``echo``)."""
    from rosefly.guidance.analysis.planner_comparison import COMPARED, compare_planners, seeded_field

    if echo:
        print("Voronoi-graph baseline vs minimax and global (exact exposure m^-3, CPU s); "
              f"fuel limit {BUDGET_RATIO} x 20 km")
        print(f"{'radars':>6} {'seed':>4} " + " ".join(f"{m:>22}" for m in COMPARED) + "  global/voronoi")
    results = []
    for count in counts:
        for seed in seeds:
            rows = {r.method: r for r in compare_planners(seeded_field(seed, count, budget_ratio=BUDGET_RATIO))}
            results.append((count, seed, rows))
            if echo:
                cells = " ".join(f"{r.cost:>12.4e} ({r.cpu_seconds:5.2f} s)" for r in rows.values())
                print(f"{count:>6} {seed:>4} {cells}  {rows['global'].cost / rows['voronoi'].cost:.3f}", flush=True)
    return results


def _losses(results: list[Result]) -> int:
    """Rows where the global planner costs more than the best graph path (by more than 1e-6)."""
    losses = 0
    for _, _, rows in results:
        graph = [rows[m].cost for m in ("voronoi", "voronoi+refine") if math.isfinite(rows[m].cost)]
        losses += int(bool(graph) and rows["global"].cost > min(graph) * (1 + 1e-6))
    return losses


def markdown(results: list[Result]) -> str:
    """The docs' table (docs/guides/voronoi.md) of one run."""
    methods = list(results[0][2])
    lines = ["| radars | seed | " + " | ".join(m.replace("+", " + ") for m in methods) + " | global / voronoi |",
             "| --- | --- | " + " | ".join("---" for _ in methods) + " | --- |"]
    for count, seed, rows in results:
        cells = [f"{r.cost:.4e} ({r.cpu_seconds:.2f} s)" if math.isfinite(r.cost) else
                 f"no graph path ({r.cpu_seconds:.2f} s)" for r in rows.values()]
        lines.append(f"| {count} | {seed} | " + " | ".join(cells) + f" | {rows['global'].cost / rows['voronoi'].cost:.3f} |")
    return "\n".join(lines)


def plot(results: list[Result], path: Path) -> Path:
    """Each method's cost over the global planner's, and its CPU time, against the number of radars.

    One marker per seed, the line through the medians over the seeds (a field without a graph path
    within the fuel limit has no marker for the graph methods).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    methods = list(results[0][2])
    counts = sorted({c for c, _, _ in results})
    seeds = sorted({s for _, s, _ in results})
    colours = dict(zip(methods, ("tab:blue", "tab:cyan", "tab:orange", "tab:green")))
    fig, (ratio_ax, time_ax) = plt.subplots(1, 2, figsize=(11.0, 4.4), layout="constrained")
    for k, method in enumerate(methods):
        medians_r, medians_t = [], []
        for count in counts:
            rows = [rows for c, _, rows in results if c == count]
            ratios = [r[method].cost / r["global"].cost for r in rows if math.isfinite(r[method].cost)]
            times = [r[method].cpu_seconds for r in rows]
            x = count * (1.0 + 0.03 * (k - 1.5))  # methods side by side at each count
            ratio_ax.scatter([x] * len(ratios), ratios, color=colours[method], s=14, alpha=0.7)
            time_ax.scatter([x] * len(times), times, color=colours[method], s=14, alpha=0.7)
            medians_r.append(float(np.median(ratios)) if ratios else math.nan)
            medians_t.append(float(np.median(times)))
        ratio_ax.plot(counts, medians_r, color=colours[method], label=method, marker="o", ms=3)
        time_ax.plot(counts, medians_t, color=colours[method], label=method, marker="o", ms=3)
    ratio_ax.axhline(1.0, color="0.4", lw=0.8, ls="--")
    for ax in (ratio_ax, time_ax):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(counts, [str(c) for c in counts])
        ax.minorticks_off()
        ax.set_xlabel("radars")
        ax.grid(alpha=0.3)
    ratio_ax.set_ylabel("exposure / global planner's (exact evaluator)")
    ratio_ax.set_title("cost over the global planner's")
    time_ax.set_ylabel("CPU s (one core)")
    time_ax.set_title(f"planning time ({platform.machine()})")
    ratio_ax.legend(fontsize="small")
    fig.suptitle(f"seeded_field(seed, radars, budget_ratio={BUDGET_RATIO}), seeds {', '.join(map(str, seeds))}: "
                 "start (0, 0), goal (20 km, 0), fuel limit 30 km; markers per seed, lines through the medians",
                 fontsize="medium")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    """The benchmark (``python -m benchmarks voronoi``); with ``--plot PATH`` / ``--markdown`` the docs' figure and table."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_voronoi")
    parser.add_argument("--plot", type=Path, help="write the comparison figure (PNG) here")
    parser.add_argument("--markdown", action="store_true", help="print the docs' table")
    args = parser.parse_args([] if argv is None else argv)
    results = measure()
    print(f"rows where the global planner loses to the graph: {_losses(results)} (target 0)")
    if args.markdown:
        print(markdown(results))
    if args.plot is not None:
        print(f"wrote {plot(results, args.plot)}")


if __name__ == "__main__":
    main(sys.argv[1:])
