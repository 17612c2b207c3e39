"""The statistics of learning experiments: windows, estimates with bootstrap intervals,
failures and metrics (the paper's findings C1-C8 over them: ``mlac.app.paper``).

One definition of the windows serves the study, the quality benchmark and the figures
(``windows``): "first 50" = learning episodes 1-50; "last 50" = the 50 learning episodes
before the greedy final one (the last 50 where there is none); "first 10" (C5's start); the
greedy final episode on its own.  A study with fewer episodes shrinks each window to the
learning episodes that exist.

A returns array is (experiments, episodes); a diverged experiment's row holds the episodes
it completed, then NaN.  Every statistic is over the finished experiments (rows without
NaN); a diverged one counts as a failure, as does a finished one whose last-50 mean is
below the task's failure level (``mlac.app.yardsticks``), which the caller gives.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mlac.app import stats as st

LEVEL = st.LEVEL
RESAMPLES = st.RESAMPLES
METHOD = st.METHOD
WINDOW = 50  # the paper's windows: the first and the last 50 episodes
START = 10  # the paper's steepest start (its finding C5): the first 10 episodes


# ----------------------------------------------------------------------------- windows


@dataclass(frozen=True)
class Windows:
    """The windows of a study of ``episodes`` episodes (0-based slices into a row).

    Attributes:
      episodes: Episodes per experiment.
      greedy_final: Whether the last one is greedy (no exploration).
      learning: The number of learning episodes (all but a greedy final one).
      first50, first10, last50: Slices of the learning episodes.
      final: Index of the greedy final episode, or None.
    """

    episodes: int
    greedy_final: bool

    @property
    def learning(self) -> int:
        return max(0, self.episodes - 1) if self.greedy_final else self.episodes

    @property
    def first50(self) -> slice:
        return slice(0, min(WINDOW, self.learning))

    @property
    def first10(self) -> slice:
        return slice(0, min(START, self.learning))

    @property
    def last50(self) -> slice:
        return slice(max(0, self.learning - WINDOW), self.learning)

    @property
    def final(self) -> int | None:
        return self.episodes - 1 if self.greedy_final and self.episodes >= 1 else None

    @property
    def short(self) -> bool:
        """Fewer learning episodes than the windows need (2 x 50, so they do not overlap)."""
        return self.learning < 2 * WINDOW

    def span(self, which: str) -> tuple[int, int] | None:
        """The 1-based (first, last) episode of a window, None for an empty one."""
        if which == "final":
            return None if self.final is None else (self.final + 1, self.final + 1)
        s = getattr(self, which)
        return (s.start + 1, s.stop) if s.stop > s.start else None

    def describe(self, which: str) -> str:
        """E.g. "learning episodes 550-599", "episode 600", "none"."""
        span = self.span(which)
        if span is None:
            return "none"
        if which == "final":
            return f"episode {span[0]}"
        return f"learning episode{'s' if span[1] > span[0] else ''} " + (
            f"{span[0]}-{span[1]}" if span[1] > span[0] else f"{span[0]}"
        )


#: Fewer experiments than this: the intervals are printed with a warning that they mean
#: little (a bootstrap interval of so few values covers far less than 95 %).
FEW = 5


def few_text(n: int, unit: str = "point") -> list[str]:
    """The warning for fewer than ``FEW`` experiments per ``unit`` (else nothing)."""
    if n >= FEW:
        return []
    return [
        "",
        f"**Warning: {n} experiment{'s' if n != 1 else ''} per {unit}, fewer than {FEW}: the "
        "intervals below mean little.** A bootstrap interval from so few values covers the "
        "true mean far less often than 95 %, and a difference that looks clear (an interval "
        "above 0) is often chance; rerun with more experiments before reading anything into "
        "the order.",
    ]


def overlap_text(w: Windows) -> list[str]:
    """The warning for fewer learning episodes than two separate 50-episode windows need
    (else nothing)."""
    if not w.short:
        return []
    return [
        "",
        f"**Warning: only {w.learning} learning episodes, fewer than the {2 * WINDOW} that two "
        "separate 50-episode windows need:** "
        + (
            "the windows shrink to the episodes that exist (first 50 and last 50 are the same "
            "episodes)."
            if w.learning <= WINDOW
            else "the first and the last 50 overlap."
        ),
    ]


def windows(episodes: int, greedy_final: bool = True) -> Windows:
    """The windows of a study with ``episodes`` episodes per experiment."""
    return Windows(int(episodes), bool(greedy_final))


def window(returns: np.ndarray, which: str, greedy_final: bool = True) -> np.ndarray:
    """Per-experiment mean return over a window: "first50", "first10", "last50" (learning
    episodes, ``Windows``) or "final" (the greedy final episode).  NaN for an experiment
    whose window is incomplete (it diverged) and for an empty window."""
    returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
    w = windows(returns.shape[1], greedy_final)
    if which == "final":
        if w.final is None:
            return np.full(returns.shape[0], np.nan)
        return returns[:, w.final].copy()
    block = returns[:, getattr(w, which)]
    if block.shape[1] == 0:
        return np.full(returns.shape[0], np.nan)
    return block.mean(axis=1)  # NaN where any episode of the window is NaN


def finished(returns: np.ndarray) -> np.ndarray:
    """Boolean mask of the experiments that completed every episode (no NaN)."""
    return ~np.isnan(np.atleast_2d(returns)).any(axis=1)


def learning_curves(returns: np.ndarray, greedy_final: bool = True) -> np.ndarray:
    """The learning episodes of the finished experiments (the greedy final left out)."""
    returns = np.atleast_2d(returns)
    w = windows(returns.shape[1], greedy_final)
    return returns[finished(returns), : w.learning]


# ----------------------------------------------------------------------------- estimates


@dataclass(frozen=True)
class Estimate:
    """A statistic with its 95 % bootstrap interval (NaN bounds: none)."""

    value: float
    low: float
    high: float
    method: str = METHOD

    @property
    def has_interval(self) -> bool:
        return bool(np.isfinite(self.low) and np.isfinite(self.high))

    def __str__(self) -> str:
        if not np.isfinite(self.value):
            return "n/a"
        if not self.has_interval:
            return f"{self.value:.0f} [no interval: {self.method}]"
        return f"{self.value:.0f} [{self.low:.0f}, {self.high:.0f}]"


def estimate(samples: np.ndarray, statistic: str | Callable = "mean", seed: int = 0) -> Estimate:
    """A statistic ("mean", "median", "iqm" or a vectorised f(x, axis)) of per-experiment
    values (NaN dropped) with its seeded 95 % bootstrap interval (``stats``)."""
    f = st.STATISTICS[statistic] if isinstance(statistic, str) else statistic
    value, ci = st.bootstrap_interval(samples, f, LEVEL, RESAMPLES, seed)
    return Estimate(value, ci.low, ci.high, ci.method)


def difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> Estimate:
    """mean(a) - mean(b) of two independent samples (NaN dropped), with the seeded 95 %
    interval of ``scipy.stats.bootstrap`` over both samples (``paired=False``)."""
    value, ci = st.bootstrap_difference(a, b, st.mean, LEVEL, RESAMPLES, seed)
    return Estimate(value, ci.low, ci.high, ci.method)


def paired_difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> Estimate:
    """mean(a - b) of two samples of the same seeds (``a[i]`` and ``b[i]`` share seed i),
    over the pairs where both are finite, with the seeded 95 % interval of that mean
    (``estimate``): the comparison where two configurations ran the same experiments' seeds.

    Raises:
      ValueError: For samples of different lengths (not paired).
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"paired samples need one value per seed each, got {a.shape}, {b.shape}")
    both = np.isfinite(a) & np.isfinite(b)
    return estimate(a[both] - b[both], "mean", seed)


def first_episode_reaching(
    returns: np.ndarray, level: float, greedy_final: bool = True
) -> int | None:
    """The first learning episode (1-based) at which the mean curve of the finished
    experiments reaches ``level``; None if it never does."""
    curves = learning_curves(returns, greedy_final)
    if curves.size == 0:
        return None
    hits = np.flatnonzero(curves.mean(axis=0) >= level)
    return int(hits[0]) + 1 if hits.size else None


def gap_percent(value: float, optimum: float | None) -> float | None:
    """(J* - J) / |J*| x 100: how far a return J lies below the optimum J*, in percent."""
    if optimum is None or optimum == 0 or not np.isfinite(value):
        return None
    return (optimum - value) / abs(optimum) * 100.0


@dataclass(frozen=True)
class Failures:
    """Who failed in a configuration (row indices = seeds).

    Attributes:
      experiments: Rows in all.
      diverged: Rows that stopped early (their returns end in NaN).
      below: Finished rows whose last-50 mean is below the failure level.
    """

    experiments: int
    diverged: tuple[int, ...]
    below: tuple[int, ...]

    @property
    def finished(self) -> int:
        return self.experiments - len(self.diverged)

    @property
    def count(self) -> int:
        return len(self.diverged) + len(self.below)


def failures(returns: np.ndarray, level: float | None, greedy_final: bool = True) -> Failures:
    """The diverged experiments and the finished ones whose last-50 mean is below ``level``
    (the task's failure level, ``mlac.app.yardsticks``; None: only the diverged ones)."""
    returns = np.atleast_2d(returns)
    done = finished(returns)
    last = window(returns, "last50", greedy_final)
    below = np.flatnonzero(done & (last < level)) if level is not None else np.zeros(0, int)
    return Failures(
        returns.shape[0],
        tuple(int(i) for i in np.flatnonzero(~done)),
        tuple(int(i) for i in below),
    )


STATS = ("mean", "median", "iqm")
METRIC_WINDOWS = ("first50", "last50", "final")


def metrics(
    returns: np.ndarray,
    greedy_final: bool = True,
    optimum: float | None = None,
    failure: float | None = None,
    reach: float | None = None,
) -> dict[str, object]:
    """A configuration's metrics over its finished experiments.

    Args:
      returns: (experiments, episodes), a diverged experiment's row ending in NaN.
      greedy_final: Whether the last episode is greedy.
      optimum: The task's optimum (None: unknown).
      failure: The task's failure level (None: only divergences are failures).
      reach: A level whose first episode the mean curve reaches is reported (the
        pendulum: swung up, -1000); None: none.

    Returns:
      "windows" (``Windows``), "experiments", "finished", "diverged", "failures"
      (``Failures``), "failure_level"; "<window>_<stat>" ``Estimate`` for window first50,
      last50, final and stat mean, median, iqm (final: None without a greedy final
      episode); "reach_level" and "episode_at_level" (None where it is never reached, or
      there is no level); "optimum" and "final_gap_percent" (an ``Estimate`` of the gap of
      the final greedy mean to the optimum, its interval mapped from the mean's; None where
      the optimum is unknown).
    """
    returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
    w = windows(returns.shape[1], greedy_final)
    done = finished(returns)
    fails = failures(returns, failure, greedy_final)
    out: dict[str, object] = {
        "windows": w,
        "experiments": returns.shape[0],
        "finished": int(done.sum()),
        "diverged": len(fails.diverged),
        "failures": fails,
        "failure_level": failure,
    }
    for which in METRIC_WINDOWS:
        values = window(returns[done], which, greedy_final)
        for stat in STATS:
            empty = which == "final" and w.final is None
            out[f"{which}_{stat}"] = None if empty else estimate(values, stat)
    out["reach_level"] = reach
    out["episode_at_level"] = (
        None if reach is None else first_episode_reaching(returns, reach, greedy_final)
    )
    out["optimum"] = optimum
    final = out["final_mean"]
    gap = None
    if final is not None and gap_percent(final.value, optimum) is not None:
        gap = Estimate(
            gap_percent(final.value, optimum),
            gap_percent(final.high, optimum) if final.has_interval else float("nan"),
            gap_percent(final.low, optimum) if final.has_interval else float("nan"),
            final.method,
        )
    out["final_gap_percent"] = gap
    return out


def metrics_record(m: dict[str, object]) -> dict[str, object]:
    """``metrics`` as flat JSON/CSV values (rounded), in the order of metrics.csv."""
    w: Windows = m["windows"]
    fails: Failures = m["failures"]
    row: dict[str, object] = {
        "experiments": m["experiments"],
        "finished": m["finished"],
        "diverged": m["diverged"],
        "failures": fails.count,
        below_column(m["failure_level"]): len(fails.below),
        "episodes": w.episodes,
        "greedy_final": w.greedy_final,
        "first50_episodes": _span_text(w, "first50"),
        "last50_episodes": _span_text(w, "last50"),
        "final_episode": _span_text(w, "final"),
    }
    for which in METRIC_WINDOWS:
        for stat in STATS:
            e = m[f"{which}_{stat}"]
            row.update(_estimate_fields(f"{which}_{stat}", e))
    row["ci_method"] = "/".join(
        sorted({m[f"{x}_{s}"].method for x in METRIC_WINDOWS for s in STATS if m[f"{x}_{s}"]})
    )
    if m["reach_level"] is not None:
        row[f"episode_at_{m['reach_level']:.0f}"] = m["episode_at_level"]
    row["optimum"] = None if m["optimum"] is None else round(m["optimum"], 2)
    row.update(_estimate_fields("final_gap_percent", m["final_gap_percent"]))
    return row


def below_column(level: float | None) -> str:
    """The name of the column that counts the finished experiments below the failure level
    ``level``: e.g. "below_-1500" ("below_level" without one)."""
    return "below_level" if level is None else f"below_{level:.0f}"


def _span_text(w: Windows, which: str) -> str:
    span = w.span(which)
    if span is None:
        return ""
    return f"{span[0]}" if span[0] == span[1] else f"{span[0]}-{span[1]}"


def _estimate_fields(name: str, e: Estimate | None) -> dict[str, float | None]:
    def r(v):
        return round(float(v), 2) if e is not None and np.isfinite(v) else None

    if e is None:
        return {name: None, f"{name}_ci_low": None, f"{name}_ci_high": None}
    return {name: r(e.value), f"{name}_ci_low": r(e.low), f"{name}_ci_high": r(e.high)}
