"""A campaign's report: statistics.json, histograms and empirical CDFs (PNG), links to the best, median and
worst runs' logs, pictures and Rerun recordings, and report.md.

The report reads records and logs only: the campaign (:mod:`rosefly.sim.runs.campaign`) flies, and flies
the ranked runs again with their logs (:func:`rosefly.sim.runs.ranked.fly_ranked_runs`) before the
report is written.

The statistics (:mod:`rosefly.sim.reports.campaign_stats`) are taken over the vehicle records whose
flight ended (arrived, missed or timed out); failed runs are counted apart. The runs are ranked by
their largest realised/planned exposure over their vehicles (a run is as good as its worst
vehicle): *best* is the lowest, *worst* the highest, *median* the lower median of that ranking
(ties by run index).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..logs.files import atomic_output
from ..logs.status import Status
from ..logs.summary import RunRecord
from .campaign_stats import (METRICS, PERCENTILES, REPLANNING_METRICS, SENSED_METRICS, MetricStats, metric_stats,
                             metrics_of)

__all__ = ["ENDED", "campaign_statistics", "ranked_runs", "write_campaign_report", "STATISTICS_JSON"]

ENDED = tuple(s for s in Status if s.ended)
"""The statuses of a flight that ended (the statistics are over these)."""
STATISTICS_JSON = "statistics.json"


def campaign_statistics(records: Sequence[RunRecord]) -> dict[str, Any]:
    """Counts by status and the statistics of each metric over the ended flights' records."""
    ended = [r.vehicle for r in records if r.vehicle.status in ENDED]
    statuses: dict[str, int] = {}
    for r in records:
        status = r.vehicle.status
        key = status if status in ENDED or status == Status.INTERRUPTED else Status.FAILED
        if Status.of(status) is Status.GROUND_STRIKE:  # counted apart from the failures: the terrain's doing
            key = Status.GROUND_STRIKE
        statuses[key] = statuses.get(key, 0) + 1
    metrics = {name: metric_stats(name, [v.value(name) for v in ended]) for name in metrics_of(records)}
    return {"records": len(records), "runs": len({r.run for r in records}), "statuses": statuses,
            "metrics": {name: _stats_json(m) for name, m in metrics.items()}}


def _stats_json(m: MetricStats) -> dict[str, Any]:
    finite = lambda x: x if x is not None and math.isfinite(x) else None  # noqa: E731 - strict JSON
    return {"count": m.count, "mean": finite(m.mean),
            "percentiles": {f"P{p:g}": finite(v) for p, v in m.percentiles.items()},
            "p95_upper_bound": finite(m.p95_upper_bound), "wilks_rank": m.wilks_rank}


def ranked_runs(records: Sequence[RunRecord]) -> dict[str, int]:
    """The best, median and worst runs (see the module docstring); empty when no run ended."""
    worst_ratio: dict[int, float] = {}
    complete: dict[int, bool] = {}
    for r in records:
        ratio = r.vehicle.ratio
        ok = r.vehicle.status in ENDED and ratio is not None
        complete[r.run] = complete.get(r.run, True) and ok
        if ok:
            worst_ratio[r.run] = max(worst_ratio.get(r.run, -math.inf), ratio)
    order = sorted((ratio, run) for run, ratio in worst_ratio.items() if complete[run])
    if not order:
        return {}
    return {"best": order[0][1], "median": order[(len(order) - 1) // 2][1], "worst": order[-1][1]}


def _png(figure: Figure, path: Path) -> Path:
    FigureCanvasAgg(figure)
    with atomic_output(path) as stream:
        figure.savefig(stream, format="png", dpi=100)
    return path


def _values(records: Sequence[RunRecord], metric: str) -> np.ndarray:
    x = [r.vehicle.value(metric) for r in records if r.vehicle.status in ENDED and r.vehicle.value(metric) is not None]
    return np.asarray([v for v in x if math.isfinite(v)], dtype=float)


def _degenerate(x: np.ndarray) -> str:
    """Why the finite values ``x`` of a metric cannot be drawn as a distribution ("" when they can): none,
    or every run the same value (a histogram of no width)."""
    if len(x) == 0:
        return "no finite value: every run failed, or none reports this metric"
    low, high = float(np.min(x)), float(np.max(x))
    if high - low <= 1e-12 * max(abs(low), abs(high)) or not np.isfinite(high - low):
        return f"all {len(x)} runs: {low:.6g} (no spread to draw)"
    try:
        np.histogram_bin_edges(x, bins=_bins(len(x)))
    except ValueError:  # a spread too narrow for finite-sized bins at this magnitude
        return f"{len(x)} runs within [{low:.6g}, {high:.6g}]: too narrow a spread to bin"
    return ""


def _bins(n: int) -> int:
    """Histogram bins for ``n`` values: twice the square root, between 5 and 50."""
    return max(5, min(50, int(math.sqrt(n)) * 2))


def _pictures(name: str, records: Sequence[RunRecord], stats: dict[str, Any], folder: Path) -> list[Path]:
    """histograms.png and ecdf.png: one panel per metric, the percentiles and the Wilks bound marked."""
    out = []
    metrics = metrics_of(records)
    for kind in ("histograms", "ecdf"):
        figure = Figure(figsize=(6.0, 3.0 * len(metrics)))
        for k, (metric, label) in enumerate(metrics.items()):
            axes = figure.add_subplot(len(metrics), 1, k + 1)
            x = _values(records, metric)
            degenerate = _degenerate(x)
            if degenerate:  # nothing to bin or to spread along an axis: say what the data are
                axes.text(0.5, 0.5, degenerate, ha="center", va="center", transform=axes.transAxes, fontsize=9)
                axes.set_yticks([])
            else:
                if kind == "histograms":
                    axes.hist(x, bins=_bins(len(x)), color="tab:blue", alpha=0.8)
                    axes.set_ylabel("runs")
                else:
                    xs = np.sort(x)
                    axes.step(xs, np.arange(1, len(xs) + 1) / len(xs), where="post", color="tab:blue")
                    axes.set_ylabel("fraction of runs <= x")
                m = stats["metrics"][metric]
                for p, value in m["percentiles"].items():
                    if value is not None:
                        axes.axvline(value, color="0.4", lw=0.8, ls=":")
                        axes.annotate(p, (value, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                                      ha="center", va="bottom")
                if m["p95_upper_bound"] is not None:
                    axes.axvline(m["p95_upper_bound"], color="tab:red", lw=1.0, label="Wilks 95/95 bound on P95")
                    axes.legend(fontsize=7, loc="center right")
            axes.set_xlabel(label)
        figure.suptitle(f"{name}: {len({r.run for r in records})} runs")
        figure.tight_layout()
        out.append(_png(figure, folder / f"{kind}.png"))
    return out


def _markdown(scenario: Any, stats: dict[str, Any], flown: dict[str, dict[str, Any]], seed: int) -> str:
    lines = [f"# Campaign {scenario.name}", "", f"{stats['runs']} runs (master seed {seed}), {stats['records']} "
             "vehicle records: " + ", ".join(f"{k} {v}" for k, v in sorted(stats["statuses"].items())), "",
             "| metric | n | P5 | P50 | P95 | P99 | mean | P95 upper bound (Wilks 95 %) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    show = lambda x: "n/a" if x is None else f"{x:.6g}"  # noqa: E731
    labels = {**METRICS, **SENSED_METRICS, **REPLANNING_METRICS}
    for metric in stats["metrics"]:
        label, m = labels[metric], stats["metrics"][metric]
        p = m["percentiles"]
        bound = "n/a (fewer than 59 runs)" if m["p95_upper_bound"] is None else \
            f"{show(m['p95_upper_bound'])} ({m['wilks_rank']}. largest)"
        lines.append(f"| {label} | {m['count']} | " + " | ".join(show(p[f"P{q:g}"]) for q in PERCENTILES)
                     + f" | {show(m['mean'])} | {bound} |")
    lines += ["", "![histograms](histograms.png)", "", "![empirical CDFs](ecdf.png)", ""]
    if flown:
        lines += ["| run | index | log | picture | recording |", "| --- | --- | --- | --- | --- |"]
        for label, e in flown.items():
            rel = lambda key: f"[{Path(e[key]).name}](runs/{Path(e[key]).name})" if e.get(key) else "-"  # noqa: E731
            lines.append(f"| {label} | {e['run']} | {rel('log')} | {rel('png')} | {rel('rrd')} |")
    return "\n".join(lines) + "\n"


def write_campaign_report(scenario: Any, records: Sequence[RunRecord], folder: Path, *, seed: int,
                          ranked: Mapping[str, Mapping[str, Any]] | None = None) -> Path:
    """Write statistics.json, histograms.png, ecdf.png and report.md into ``folder``.

    Parameters
    ----------
    scenario : Scenario
        The campaign's scenario.
    records : sequence of RunRecord
        Every record of the campaign.
    folder : pathlib.Path
        The campaign's folder.
    seed : int
        The master seed.
    ranked : mapping, optional
        The ranked runs flown again (:func:`rosefly.sim.runs.ranked.fly_ranked_runs`: by label, the
        run, its log, picture and recording), listed in statistics.json and linked from report.md.

    Returns
    -------
    pathlib.Path
        report.md.
    """
    stats = campaign_statistics(records)
    _pictures(scenario.name, records, stats, folder)
    flown = {label: dict(entry) for label, entry in (ranked or {}).items()}
    stats["ranked_runs"] = flown
    with atomic_output(folder / STATISTICS_JSON) as stream:
        stream.write((json.dumps(stats, indent=2, allow_nan=False) + "\n").encode())
    path = folder / "report.md"
    with atomic_output(path) as stream:
        stream.write(_markdown(scenario, stats, flown, seed).encode())
    return path
