"""Confidence intervals (all from ``scipy.stats.bootstrap``), the median and the IQM.

Every interval of the study is a seeded ``scipy.stats.bootstrap`` interval with ``RESAMPLES``
resamples at level ``LEVEL``: ``bootstrap_interval`` for a statistic of one sample,
``bootstrap_difference`` for statistic(a) - statistic(b) of two independent samples (both
passed to scipy, ``paired=False``), ``bootstrap_band`` for a learning curve's band.  The
method is ``METHOD`` (BCa: bias-corrected and accelerated, which follows the skew that a few
failed experiments give a sample of returns), with fallbacks on degenerate data: fewer than
two values in a sample give no interval (NaN bounds), a sample without spread gives the
value itself, and where BCa is undefined (its bias correction or acceleration infinite, as
for a median of many tied values) the percentile interval is used.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95
RESAMPLES = 10_000
METHOD = "BCa"
#: The method of the learning curves' bands: BCa is undefined at episodes where every
#: experiment scores alike, and the percentile band never leaves the range of the data.
BAND_METHOD = "percentile"


def mean_ci(samples: np.ndarray, axis: int = 0, level: float = 0.95) -> tuple[np.ndarray, ...]:
    """Mean and Student-t confidence interval of the mean along an axis (not used by the
    study, whose intervals are all bootstrap intervals).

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


def mean(samples: np.ndarray, axis: int | None = None):
    """The mean (a vectorised statistic for ``scipy.stats.bootstrap``)."""
    return np.mean(samples, axis=axis)


def median(samples: np.ndarray, axis: int | None = None):
    """The median (a vectorised statistic for ``scipy.stats.bootstrap``)."""
    return np.median(samples, axis=axis)


def iqm(samples: np.ndarray, axis: int | None = None):
    """Interquartile mean: the mean of the middle 50 % (scipy's 25 % trimmed mean); a float
    of all values with ``axis=None``, else along ``axis`` (vectorised for the bootstrap)."""
    samples = np.asarray(samples, dtype=np.float64)
    if axis is None:
        return float(stats.trim_mean(samples.ravel(), 0.25))
    return stats.trim_mean(samples, 0.25, axis=axis)


STATISTICS: dict[str, Callable] = {"mean": mean, "median": median, "iqm": iqm}


@dataclass(frozen=True)
class Interval:
    """A bootstrap interval and how it was obtained.

    Attributes:
      low, high: The bounds; NaN where there is no interval.
      method: "BCa" or "percentile" (scipy's), "no spread" (every value alike: the value
        itself), "n < 2" (no interval).
    """

    low: float
    high: float
    method: str


def _clean(samples) -> np.ndarray:
    """1-D float values without NaN (a diverged experiment's window)."""
    samples = np.asarray(samples, dtype=np.float64).ravel()
    return samples[np.isfinite(samples)]


def _bootstrap(
    data: tuple[np.ndarray, ...],
    statistic: Callable,
    point: float,
    level: float,
    resamples: int,
    seed: int,
    method: str,
) -> Interval:
    if min(d.size for d in data) < 2 or not np.isfinite(point):
        return Interval(float("nan"), float("nan"), "n < 2")
    if all(np.all(d == d[0]) for d in data):
        return Interval(point, point, "no spread")
    for m in dict.fromkeys((method, "percentile")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # DegenerateDataWarning, NaN from BCa
            ci = stats.bootstrap(
                data,
                statistic,
                n_resamples=resamples,
                vectorized=True,
                paired=False,
                confidence_level=level,
                method=m,
                rng=np.random.default_rng(seed),
            ).confidence_interval
        low, high = float(ci.low), float(ci.high)
        if np.isfinite(low) and np.isfinite(high):
            return Interval(low, high, m)
    return Interval(float("nan"), float("nan"), "undefined")  # no verdict from a point


def bootstrap_interval(
    samples: np.ndarray,
    statistic: Callable = mean,
    level: float = LEVEL,
    resamples: int = RESAMPLES,
    seed: int = 0,
    method: str = METHOD,
) -> tuple[float, Interval]:
    """A statistic of 1-D samples (NaNs dropped) and its seeded bootstrap interval.

    ``statistic(x, axis)`` must be vectorised (``mean``, ``median``, ``iqm``).

    Returns:
      (value, interval); the value is NaN for no samples.
    """
    x = _clean(samples)
    point = float(statistic(x, axis=-1)) if x.size else float("nan")
    return point, _bootstrap((x,), statistic, point, level, resamples, seed, method)


def bootstrap_difference(
    a: np.ndarray,
    b: np.ndarray,
    statistic: Callable = mean,
    level: float = LEVEL,
    resamples: int = RESAMPLES,
    seed: int = 0,
    method: str = METHOD,
) -> tuple[float, Interval]:
    """statistic(a) - statistic(b) of two independent samples (NaNs dropped) and its seeded
    bootstrap interval: both samples go to ``scipy.stats.bootstrap`` (``paired=False``), which
    resamples each on its own, with the vectorised statistic statistic(a) - statistic(b)."""
    a, b = _clean(a), _clean(b)

    def diff(x, y, axis=-1):
        return statistic(x, axis=axis) - statistic(y, axis=axis)

    point = float(diff(a, b)) if a.size and b.size else float("nan")
    return point, _bootstrap((a, b), diff, point, level, resamples, seed, method)


#: The smallest p-value ``p_value`` resolves (the floor of its bisection).
P_FLOOR = 1e-5


def p_value(supports: Callable[[float], bool], steps: int = 12) -> float:
    """The p-value of a claim read off intervals: the smallest α at which ``supports(α)`` --
    the claim judged on the two-sided (1 - α) interval -- holds, by bisection on log α over
    [``P_FLOOR``, 1).  ``supports`` must be monotone in α (the intervals of one seeded
    bootstrap at growing α are nested, so a claim an interval supports stays supported);
    a claim judged at 95 % holds exactly when this is at most 0.05.

    Returns:
      The p-value; 1.0 where the claim holds at no α, ``P_FLOOR`` where it holds at it.
    """
    top = 1.0 - 1e-9
    if not supports(top):
        return 1.0
    if supports(P_FLOOR):
        return P_FLOOR
    low, high = np.log(P_FLOOR), np.log(top)  # supports(exp(low)) false, (exp(high)) true
    for _ in range(steps):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if supports(float(np.exp(middle))) else (middle, high)
    return float(np.exp(high))


def bootstrap_ci(
    samples: np.ndarray,
    statistic: Callable = mean,
    level: float = LEVEL,
    resamples: int = RESAMPLES,
    seed: int = 0,
    method: str = METHOD,
) -> tuple[float, float]:
    """The bounds of ``bootstrap_interval``."""
    _, ci = bootstrap_interval(samples, statistic, level, resamples, seed, method)
    return ci.low, ci.high


def bootstrap_band(
    samples: np.ndarray,
    level: float = LEVEL,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and ``BAND_METHOD`` bootstrap interval of the mean of each column of (n, T)
    samples (a learning curve's band; ``scipy.stats.bootstrap``, seeded).  Unlike a t
    interval it never leaves the range of the data, so it stays below the highest possible
    return at any n.

    Returns:
      (mean, low, high), each shape (T,); with one sample the interval is the mean itself.
    """
    samples = np.asarray(samples, dtype=np.float64)
    mean_ = samples.mean(axis=0)
    n, columns = samples.shape
    if n < 2 or columns == 0:
        return mean_, mean_.copy(), mean_.copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ci = stats.bootstrap(
            (samples,),
            np.mean,
            n_resamples=resamples,
            batch=max(1, 2_000_000 // (n * columns)),  # bounded memory for long curves
            vectorized=True,
            axis=0,
            confidence_level=level,
            method=BAND_METHOD,
            rng=np.random.default_rng(seed),
        ).confidence_interval
    low, high = np.asarray(ci.low, dtype=np.float64), np.asarray(ci.high, dtype=np.float64)
    spread = ~np.isfinite(low) | ~np.isfinite(high)
    low[spread], high[spread] = mean_[spread], mean_[spread]
    return mean_, low, high
