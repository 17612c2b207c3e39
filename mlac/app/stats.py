"""Confidence intervals and the interquartile mean."""

from __future__ import annotations

import numpy as np
from scipy import stats


def mean_ci(samples: np.ndarray, axis: int = 0, level: float = 0.95) -> tuple[np.ndarray, ...]:
    """Mean and Student-t confidence interval of the mean along an axis.

    Returns:
      (mean, low, high); with a single sample the interval is the mean itself.
    """
    samples = np.asarray(samples, dtype=np.float64)
    n = samples.shape[axis]
    mean = samples.mean(axis=axis)
    if n < 2:
        return mean, mean.copy(), mean.copy()
    sem = samples.std(axis=axis, ddof=1) / np.sqrt(n)
    half = stats.t.ppf(0.5 + level / 2, n - 1) * sem
    return mean, mean - half, mean + half


def iqm(samples: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50 % (scipy's 25 % trimmed mean)."""
    return float(stats.trim_mean(np.asarray(samples, dtype=np.float64).ravel(), 0.25))


def bootstrap_ci(
    samples: np.ndarray,
    statistic=np.mean,
    level: float = 0.95,
    resamples: int = 2000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of a statistic of 1-D samples (seeded)."""
    samples = np.asarray(samples, dtype=np.float64).ravel()
    if samples.size < 2:
        v = float(statistic(samples))
        return v, v
    result = stats.bootstrap(
        (samples,),
        statistic,
        confidence_level=level,
        n_resamples=resamples,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)
