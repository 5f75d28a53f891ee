"""Statistics of the tables (pipelines/stats.py): intervals, bands, AUC."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as scipy_stats

from pipelines.stats import (
    Estimate,
    area_under_curve,
    binomial_ci,
    curve_band,
    diff_ci,
    mean_ci,
    near_optimal_threshold,
)

# --- statistics -----------------------------------------------------------------------------


def test_mean_ci_brackets_the_mean_and_handles_degenerate_samples() -> None:
    estimate = mean_ci([1.0, 2.0, 3.0, 4.0, 10.0])
    assert estimate.low <= estimate.value <= estimate.high
    assert estimate.value == pytest.approx(4.0)
    assert mean_ci([2.0, 2.0, 2.0]) == Estimate(2.0, 2.0, 2.0, 3)
    single = mean_ci([5.0, np.nan])
    assert single.value == 5.0 and np.isnan(single.low) and single.n == 1
    assert mean_ci([]).n == 0
    assert mean_ci([1.0, 2.0, 3.0]) == mean_ci([1.0, 2.0, 3.0])  # fixed seed: reproducible


def test_binomial_ci_is_scipys_exact_interval() -> None:
    ci = scipy_stats.binomtest(6, 10).proportion_ci(0.95, method="exact")
    estimate = binomial_ci(6, 10)
    assert (estimate.value, estimate.low, estimate.high) == (0.6, ci.low, ci.high)
    assert binomial_ci(10, 10).high == 1.0 and binomial_ci(0, 10).low == 0.0


def test_diff_ci_and_curve_band() -> None:
    d = diff_ci([5.0, 6.0, 7.0, 6.0], [1.0, 2.0, 1.5, 2.5])
    assert d.low > 0 and d.value == pytest.approx(4.25)
    assert diff_ci([1.0, 1.0], [1.0, 1.0]) == Estimate(0.0, 0.0, 0.0, 2)
    data = np.array([[0.0, 1.0, 2.0], [0.0, 3.0, 2.5], [0.0, 2.0, 3.0]])
    mean, low, high = curve_band(data)
    assert mean.tolist() == pytest.approx([0.0, 2.0, 2.5])
    assert low[0] == high[0] == 0.0  # all seeds equal: a degenerate band
    assert np.all(low[1:] <= mean[1:]) and np.all(mean[1:] <= high[1:])
    assert np.isnan(curve_band(data[:1])[1]).all()


def test_area_under_curve_and_near_optimal_threshold() -> None:
    assert area_under_curve([0, 1, 2], [0.0, 1.0, 1.0]) == pytest.approx(0.75)
    assert area_under_curve([0, 10], [2.0, 2.0]) == 2.0
    assert near_optimal_threshold(0.99) == pytest.approx(0.891)
    assert near_optimal_threshold(-13.0) == pytest.approx(-14.3)
