"""Campaign statistics: percentiles of each metric over the runs, and Wilks' tolerance bound on the P95.

Percentiles are NumPy's default (linear interpolation between order statistics, Hyndman and Fan's
type 7). The tolerance bound is distribution-free (Wilks 1941): with ``n`` independent runs, the
``k``-th largest value is at or above the true ``p``-quantile with probability
``P(B >= k)``, ``B ~ Binomial(n, 1 - p)`` (``B`` counts the runs above the quantile); the bound
reported is the ``k``-th largest value for the largest ``k`` whose probability is at least the
confidence (the tightest such bound). At p = 0.95 and 95 % confidence it needs at least 59 runs
(k = 1), 93 for k = 2 and 124 for k = 3, the classic sample sizes of Wilks' formula.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["PERCENTILES", "METRICS", "SENSED_METRICS", "REPLANNING_METRICS", "metrics_of", "MetricStats", "wilks_rank",
           "wilks_upper_bound", "metric_stats"]

PERCENTILES = (5.0, 50.0, 95.0, 99.0)
"""The percentiles a campaign reports."""

METRICS = {"ratio": "realised/planned exposure", "miss_distance": "miss distance (m)",
           "flight_time": "flight time (s)"}
"""The per-run metrics a campaign reports (record column -> label)."""

SENSED_METRICS = {"detection_probability": "probability of detection", "signature_exposure": "signature exposure"}
"""The detection meter's metrics, reported when the campaign's flights report them (a scenario with a
signature or a detector)."""


REPLANNING_METRICS = {"replanning_fraction": "(a - b)/(a - c): share of the clairvoyant saving re-planning makes",
                      "replans": "re-plans switched to", "realised_ignoring": "(a) exposure ignoring what is learnt",
                      "realised_clairvoyant": "(c) exposure of the clairvoyant plan"}
"""A re-planning campaign's metrics (:mod:`rosefly.sim.runs.replanning_value`), reported when its records hold them."""


def metrics_of(records: Sequence[Any]) -> dict[str, str]:
    """:data:`METRICS`, then the :data:`SENSED_METRICS` and :data:`REPLANNING_METRICS` some record holds
    (record column -> label)."""
    optional = {**SENSED_METRICS, **REPLANNING_METRICS}
    sensed = {m: label for m, label in optional.items() if any(m in r.vehicle.extra for r in records)}
    return {**METRICS, **sensed}

TOLERANCE_QUANTILE = 0.95
TOLERANCE_CONFIDENCE = 0.95


def wilks_rank(n: int, quantile: float = TOLERANCE_QUANTILE, confidence: float = TOLERANCE_CONFIDENCE) -> int | None:
    """The largest ``k`` such that the ``k``-th largest of ``n`` runs bounds the ``quantile`` from above
    with at least ``confidence``; None when even the largest value (k = 1) does not.

    Parameters
    ----------
    n : int
        Number of runs (>= 0).
    quantile, confidence : float
        In (0, 1).
    """
    if not (0.0 < quantile < 1.0 and 0.0 < confidence < 1.0):
        raise ValueError(f"quantile and confidence must lie in (0, 1), got {quantile!r}, {confidence!r}")
    if n < 1:
        return None
    # P(B >= k) = sf(k - 1) falls as k grows: the first k where it drops below the confidence, minus one.
    k = np.arange(1, n + 1)
    ok = stats.binom.sf(k - 1, n, 1.0 - quantile) >= confidence
    return int(k[ok][-1]) if ok.any() else None


def wilks_upper_bound(values: Sequence[float], quantile: float = TOLERANCE_QUANTILE,
                      confidence: float = TOLERANCE_CONFIDENCE) -> float | None:
    """Wilks' distribution-free upper tolerance bound of the ``quantile`` (None with too few values)."""
    x = np.sort(np.asarray(values, dtype=float))
    k = wilks_rank(len(x), quantile, confidence)
    return None if k is None else float(x[len(x) - k])


@dataclass(frozen=True)
class MetricStats:
    """One metric over a campaign's runs.

    Attributes
    ----------
    metric : str
        The record column.
    count : int
        Finite values used.
    percentiles : dict of float to float
        Percentile (of :data:`PERCENTILES`) -> value (nan without values).
    mean : float
    p95_upper_bound : float or None
        Wilks' 95 %-confidence upper bound of the P95 (None with fewer than 59 values).
    wilks_rank : int or None
        Which largest value that bound is (1 = the maximum).
    """

    metric: str
    count: int
    percentiles: dict[float, float]
    mean: float
    p95_upper_bound: float | None
    wilks_rank: int | None


def metric_stats(metric: str, values: Sequence[float | None]) -> MetricStats:
    """Percentiles, mean and the Wilks bound of the finite ``values`` of ``metric`` (None and nan left out)."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if len(x) == 0:
        return MetricStats(metric, 0, {p: math.nan for p in PERCENTILES}, math.nan, None, None)
    q = np.percentile(x, PERCENTILES)
    return MetricStats(metric, len(x), {p: float(v) for p, v in zip(PERCENTILES, q)}, float(np.mean(x)),
                       wilks_upper_bound(x), wilks_rank(len(x)))
