"""The benchmarks' interval of a median: its stated coverage against a simulation."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.timing import median_interval


@pytest.mark.parametrize("n", [6, 9, 15, 40])
def test_the_median_interval_covers_the_true_median_as_often_as_it_says(n) -> None:
    # a skewed distribution (lognormal, median 1): 20,000 simulated benchmarks of n pairs
    rng = np.random.default_rng(n)
    samples = rng.lognormal(0.0, 0.5, size=(20_000, n))
    intervals = [median_interval(row) for row in samples]
    coverage = intervals[0][2]
    assert all(i[2] == coverage for i in intervals) and coverage >= 0.95
    covered = np.mean([low <= 1.0 <= high for low, high, _ in intervals])
    # the simulated coverage within 4 standard errors of the stated one
    assert abs(covered - coverage) < 4.0 * np.sqrt(coverage * (1.0 - coverage) / len(samples))


def test_the_median_interval_is_the_tightest_order_statistics_that_keep_the_confidence() -> None:
    values = list(range(9, 0, -1))  # 9 samples: ranks 2 and 8 give 96.1 %, ranks 3 and 7 only 82 %
    low, high, coverage = median_interval(values)
    assert (low, high) == (2, 8) and coverage == pytest.approx(1.0 - 2.0 * 10 / 512)
    assert median_interval(values, confidence=0.8)[:2] == (3, 7)


def test_too_few_samples_give_no_interval_and_a_nan_or_a_bad_confidence_is_refused() -> None:
    assert median_interval([1.0, 2.0, 3.0, 4.0, 5.0]) is None  # 1 - 2/32 = 0.9375 < 0.95
    assert median_interval([]) is None
    with pytest.raises(ValueError, match="confidence must lie in"):
        median_interval([1.0, 2.0], confidence=1.0)
    with pytest.raises(ValueError, match="include NaN"):  # sorted() would put it anywhere
        median_interval([5.0, 4.0, float("nan"), 3.0, 2.0, 1.0])
