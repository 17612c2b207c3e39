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


def bootstrap_band(
    samples: np.ndarray, level: float = 0.95, resamples: int = 2000, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and percentile-bootstrap interval of the mean of each column of (n, T) samples
    (a learning curve's band; seeded).  Unlike a t interval it never leaves the range of the
    data, so it stays below the highest possible return at any n.

    Returns:
      (mean, low, high), each shape (T,); with one sample the interval is the mean itself.
    """
    samples = np.asarray(samples, dtype=np.float64)
    mean = samples.mean(axis=0)
    n = samples.shape[0]
    if n < 2:
        return mean, mean.copy(), mean.copy()
    rng = np.random.default_rng(seed)
    means = np.empty((resamples, samples.shape[1]))
    for start in range(0, resamples, 250):  # bounded memory for long curves
        rows = rng.integers(0, n, (min(250, resamples - start), n))
        means[start : start + rows.shape[0]] = samples[rows].mean(axis=1)
    tail = 50 * (1 - level)
    low, high = np.percentile(means, [tail, 100 - tail], axis=0)
    return mean, low, high
