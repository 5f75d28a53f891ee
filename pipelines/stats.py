"""Confidence intervals used by every table, figure and claim (library implementations only).

* means: percentile bootstrap of the mean, ``scipy.stats.bootstrap`` (2,000 resamples, fixed
  seed so that regenerated tables are identical);
* differences of means: the same bootstrap over two independent samples;
* success counts: the exact (Clopper–Pearson) interval of ``scipy.stats.binomtest``.

A sample of one value has no interval (NaN bounds); a sample whose values are all equal has the
degenerate interval [v, v] (every resample is the same).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from adapt.core.evaluation import NEAR_OPTIMAL, near_optimal_threshold  # noqa: F401  (the core's)

CONFIDENCE = 0.95
N_RESAMPLES = 2000
SEED = 0


@dataclass(frozen=True)
class Estimate:
    """A mean (or proportion) with its 95% interval and the sample size."""

    value: float
    low: float
    high: float
    n: int

    def text(self, digits: int = 3) -> str:
        if not np.isfinite(self.value):
            return "n/a"
        if not (np.isfinite(self.low) and np.isfinite(self.high)):
            return f"{self.value:.{digits}g} (n={self.n}, no CI)"
        return f"{self.value:.{digits}g} [{self.low:.{digits}g}, {self.high:.{digits}g}]"


def _finite(values) -> np.ndarray:
    array = np.asarray(values, dtype=float).ravel()
    return array[np.isfinite(array)]


def mean_ci(values) -> Estimate:
    """Mean of the finite values with a 95% percentile-bootstrap interval."""
    x = _finite(values)
    if len(x) == 0:
        return Estimate(np.nan, np.nan, np.nan, 0)
    mean = float(x.mean())
    if len(x) == 1:
        return Estimate(mean, np.nan, np.nan, 1)
    if np.ptp(x) == 0:
        return Estimate(mean, mean, mean, len(x))
    result = stats.bootstrap(
        (x,),
        np.mean,
        confidence_level=CONFIDENCE,
        n_resamples=N_RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(SEED),
    )
    ci = result.confidence_interval
    return Estimate(mean, float(ci.low), float(ci.high), len(x))


def _difference(a, b, axis=-1):
    return np.mean(a, axis=axis) - np.mean(b, axis=axis)


def diff_ci(a, b) -> Estimate:
    """mean(a) − mean(b) for independent samples, with a 95% percentile-bootstrap interval."""
    x, y = _finite(a), _finite(b)
    if len(x) == 0 or len(y) == 0:
        return Estimate(np.nan, np.nan, np.nan, 0)
    value = float(x.mean() - y.mean())
    n = min(len(x), len(y))
    if len(x) < 2 or len(y) < 2:
        return Estimate(value, np.nan, np.nan, n)
    if np.ptp(x) == 0 and np.ptp(y) == 0:
        return Estimate(value, value, value, n)
    result = stats.bootstrap(
        (x, y),
        _difference,
        confidence_level=CONFIDENCE,
        n_resamples=N_RESAMPLES,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(SEED),
    )
    ci = result.confidence_interval
    return Estimate(value, float(ci.low), float(ci.high), n)


def paired_diff_ci(a, b) -> Estimate:
    """mean(a − b) of paired values (same run), with a 95% bootstrap interval."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return mean_ci(x - y)


def curve_band(matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over rows (seeds) of a (seeds × points) array and its pointwise 95% bootstrap band.

    Columns whose values are all equal get a degenerate band; a single row gets no band (NaN).
    """
    data = np.asarray(matrix, dtype=float)
    mean = data.mean(axis=0)
    low = np.full_like(mean, np.nan)
    high = np.full_like(mean, np.nan)
    if data.shape[0] < 2:
        return mean, low, high
    varying = np.ptp(data, axis=0) > 0
    low[~varying] = high[~varying] = mean[~varying]
    if varying.any():
        result = stats.bootstrap(
            (data[:, varying],),
            np.mean,
            confidence_level=CONFIDENCE,
            n_resamples=N_RESAMPLES,
            method="percentile",
            axis=0,
            rng=np.random.default_rng(SEED),
        )
        low[varying] = result.confidence_interval.low
        high[varying] = result.confidence_interval.high
    return mean, low, high


def binomial_ci(successes: int, trials: int) -> Estimate:
    """Success proportion with the exact (Clopper–Pearson) 95% interval of ``binomtest``."""
    if trials == 0:
        return Estimate(np.nan, np.nan, np.nan, 0)
    ci = stats.binomtest(int(successes), int(trials)).proportion_ci(CONFIDENCE, method="exact")
    return Estimate(successes / trials, float(ci.low), float(ci.high), int(trials))


def area_under_curve(steps, values) -> float:
    """Normalised area under a learning curve: the trapezoidal mean of the values over the steps
    (the mean return over training, whatever the evaluation grid)."""
    x, y = np.asarray(steps, dtype=float), np.asarray(values, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(x) == 0:
        return np.nan
    if len(x) == 1 or x[-1] == x[0]:
        return float(y.mean())
    return float(np.trapezoid(y, x) / (x[-1] - x[0]))
