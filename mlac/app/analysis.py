"""The study's metrics and the paper's findings C1-C8, with bootstrap intervals.

One definition of the windows serves the study, the quality benchmark and the figures
(``windows``): "first 50" = learning episodes 1-50; "last 50" = the 50 learning episodes
before the greedy final one (the last 50 where there is none); "first 10" (C5's start); the
greedy final episode on its own.  A study with fewer episodes shrinks each window to the
learning episodes that exist.

A returns array is (experiments, episodes); a diverged experiment's row holds the episodes
it completed, then NaN.  Every statistic is over the finished experiments (rows without
NaN); a diverged one counts as a failure, as does a finished one whose last-50 mean is
below ``FAIL_LEVEL``.

Each part of a finding gets a verdict from the 95 % interval of a difference of means
(``RULES``), never from the point estimate: "holds", "contradicted" or "not confirmed".
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from mlac.app import stats as st

MUCH = 200.0  # a difference of returns called "much" (and the bound of "slightly")
FAIL_LEVEL = -1500.0  # a finished experiment whose last-50 mean is below this failed
SWUNG_UP = -1000.0  # a return of -1000: swung up and balancing
LEVEL = st.LEVEL
RESAMPLES = st.RESAMPLES
METHOD = st.METHOD
EPISODE_MINUTES = 0.05  # one 3 s episode
WINDOW = 50  # the paper's windows: the first and the last 50 episodes
START = 10  # C5's steepest start: the first 10 episodes

HOLDS, CONTRADICTED, NOT_CONFIRMED = "holds", "contradicted", "not confirmed"
VERDICTS = (HOLDS, CONTRADICTED, NOT_CONFIRMED)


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


def first_episode_reaching(
    returns: np.ndarray, level: float = SWUNG_UP, greedy_final: bool = True
) -> int | None:
    """The first learning episode (1-based) at which the mean curve of the finished
    experiments reaches ``level``; None if it never does."""
    curves = learning_curves(returns, greedy_final)
    if curves.size == 0:
        return None
    hits = np.flatnonzero(curves.mean(axis=0) >= level)
    return int(hits[0]) + 1 if hits.size else None


def task_optimum(env: str = "pendulum/swingup") -> float | None:
    """The task's best achievable return J* (``mlac.app.optimum``), None where unknown (no
    such module, no cached optimum, an environment it does not cover)."""
    try:
        from mlac.app.optimum import optimum_return
    except ImportError:
        return None
    try:
        value = optimum_return(env)
    except ValueError:
        return None
    return None if value is None else float(value)


def optimum_of(
    env: str,
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
    action_repeat: int = 1,
) -> float | None:
    """``task_optimum`` where it applies: the task as its optimum was computed, its keywords
    and action repeat at their defaults (else None)."""
    if task_kwargs or environment_kwargs or action_repeat != 1:
        return None
    return task_optimum(env)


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
      below: Finished rows whose last-50 mean is below ``FAIL_LEVEL``.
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


def failures(returns: np.ndarray, greedy_final: bool = True) -> Failures:
    """The diverged experiments and the finished ones below ``FAIL_LEVEL`` in the last 50."""
    returns = np.atleast_2d(returns)
    done = finished(returns)
    last = window(returns, "last50", greedy_final)
    below = np.flatnonzero(done & (last < FAIL_LEVEL))
    return Failures(
        returns.shape[0],
        tuple(int(i) for i in np.flatnonzero(~done)),
        tuple(int(i) for i in below),
    )


STATS = ("mean", "median", "iqm")
METRIC_WINDOWS = ("first50", "last50", "final")


def metrics(
    returns: np.ndarray, greedy_final: bool = True, optimum: float | None = None
) -> dict[str, object]:
    """A configuration's metrics over its finished experiments.

    Returns:
      "windows" (``Windows``), "experiments", "finished", "diverged", "failures"
      (``Failures``); "<window>_<stat>" ``Estimate`` for window first50, last50, final and
      stat mean, median, iqm (final: None without a greedy final episode);
      "episode_at_-1000"; "optimum" and "final_gap_percent" (an ``Estimate`` of the gap of
      the final greedy mean to the optimum, its interval mapped from the mean's; None where
      the optimum is unknown).
    """
    returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
    w = windows(returns.shape[1], greedy_final)
    done = finished(returns)
    fails = failures(returns, greedy_final)
    out: dict[str, object] = {
        "windows": w,
        "experiments": returns.shape[0],
        "finished": int(done.sum()),
        "diverged": len(fails.diverged),
        "failures": fails,
    }
    for which in METRIC_WINDOWS:
        values = window(returns[done], which, greedy_final)
        for stat in STATS:
            empty = which == "final" and w.final is None
            out[f"{which}_{stat}"] = None if empty else estimate(values, stat)
    out["episode_at_-1000"] = first_episode_reaching(returns, SWUNG_UP, greedy_final)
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
        f"below_{FAIL_LEVEL:.0f}": len(fails.below),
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
    row["episode_at_-1000"] = m["episode_at_-1000"]
    row["optimum"] = None if m["optimum"] is None else round(m["optimum"], 2)
    row.update(_estimate_fields("final_gap_percent", m["final_gap_percent"]))
    return row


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


# ----------------------------------------------------------------------------- findings


def _better(e: Estimate) -> str:
    if e.low > 0:
        return HOLDS
    if e.high < 0:
        return CONTRADICTED
    return NOT_CONFIRMED


def _much_better(e: Estimate) -> str:
    if e.low > MUCH:
        return HOLDS
    if e.high < MUCH:
        return CONTRADICTED
    return NOT_CONFIRMED


def _not_better(e: Estimate) -> str:
    if e.high <= 0:
        return HOLDS
    if e.low > 0:
        return CONTRADICTED
    return NOT_CONFIRMED


def _slightly_worse(e: Estimate) -> str:
    if e.low > -MUCH and e.high <= 0:
        return HOLDS
    if e.high < -MUCH or e.low > 0:
        return CONTRADICTED
    return NOT_CONFIRMED


def _not_much_better(e: Estimate) -> str:
    if e.high < MUCH:
        return HOLDS
    if e.low > MUCH:
        return CONTRADICTED
    return NOT_CONFIRMED


#: Rule -> (verdict of the 95 % interval of a difference A - B, what it means).
RULES: dict[str, tuple[Callable[[Estimate], str], str]] = {
    "better": (_better, "holds if the interval's low end > 0; contradicted if its high end < 0"),
    "much better": (
        _much_better,
        f"holds if the low end > {MUCH:.0f}; contradicted if the high end < {MUCH:.0f}",
    ),
    "not better": (_not_better, "holds if the high end <= 0; contradicted if the low end > 0"),
    "slightly worse": (
        _slightly_worse,
        f"holds if the interval lies inside (-{MUCH:.0f}, 0]; contradicted if it lies entirely "
        f"outside it (high end < -{MUCH:.0f} or low end > 0)",
    ),
    "not much better": (
        _not_much_better,
        f"holds if the high end < {MUCH:.0f}; contradicted if the low end > {MUCH:.0f}",
    ),
}


def verdict(rule: str, e: Estimate) -> str:
    """The verdict of ``rule`` (``RULES``) on the interval of a difference; "not confirmed"
    where there is no interval."""
    if not e.has_interval:
        return NOT_CONFIRMED
    return RULES[rule][0](e)


def combine(verdicts) -> str:
    """A finding holds if every part holds, is contradicted if any part is, else not
    confirmed."""
    verdicts = list(verdicts)
    if verdicts and all(v == HOLDS for v in verdicts):
        return HOLDS
    if any(v == CONTRADICTED for v in verdicts):
        return CONTRADICTED
    return NOT_CONFIRMED


@dataclass(frozen=True)
class Part:
    """One comparison of a finding: "A - B" (its label), the rule, the measured difference
    of means with its interval, and the verdict."""

    label: str
    rule: str
    estimate: Estimate
    verdict: str

    def __str__(self) -> str:
        return f"{self.label} ({self.rule}): {self.estimate} → {self.verdict}"


@dataclass(frozen=True)
class Finding:
    """One of the paper's findings: its parts and the combined verdict."""

    key: str
    statement: str
    verdict: str
    parts: tuple[Part, ...]

    @property
    def holds(self) -> bool:
        return self.verdict == HOLDS

    @property
    def evidence(self) -> str:
        return "; ".join(str(p) for p in self.parts)


def tally(findings: list[Finding]) -> dict[str, int]:
    """How many findings have each verdict."""
    return {v: sum(f.verdict == v for f in findings) for v in VERDICTS}


def tally_line(findings: list[Finding]) -> str:
    """E.g. "5 of 8 findings hold, 2 contradicted, 1 not confirmed"."""
    t = tally(findings)
    return (
        f"{t[HOLDS]} of {len(findings)} findings hold, {t[CONTRADICTED]} contradicted, "
        f"{t[NOT_CONFIRMED]} not confirmed"
    )


ALGOS = ("sac", "mlac", "rmac")
CONFIGURATIONS = tuple(
    f"{t}_{a}_{x}" for t in ("quick", "best") for a in ALGOS for x in ("rbf", "llr")
)


def _greedy(greedy_final: bool | Mapping[str, bool], name: str) -> bool:
    if isinstance(greedy_final, Mapping):
        return bool(greedy_final.get(name, True))
    return bool(greedy_final)


def _label(algo: str, approx: str) -> str:
    return f"{algo.upper()}-{approx.upper()}"


def check_findings(
    returns: dict[str, np.ndarray], greedy_final: bool | Mapping[str, bool] = True
) -> list[Finding]:
    """Evaluates C1-C8 on the study's returns (``<tuning>_<algo>_<approx>`` arrays, all 12
    configurations); each part is a difference of means over the finished experiments with
    its 95 % bootstrap interval and the verdict of its rule (``RULES``).

    ``greedy_final``: whether the last episode is greedy (one flag, or one per name).
    """

    def w(tuning, algo, approx, which):
        name = f"{tuning}_{algo}_{approx}"
        r = np.atleast_2d(returns[name])
        return window(r[finished(r)], which, _greedy(greedy_final, name))

    def part(label, a, b, rule):
        e = difference(a, b)
        return Part(label, rule, e, verdict(rule, e))

    findings = []

    def add(key, statement, parts):
        findings.append(Finding(key, statement, combine(p.verdict for p in parts), tuple(parts)))

    add(
        "C1",
        "Quick tuning, first 50 episodes: LLR better than RBF for each of SAC, MLAC and RMAC.",
        [
            part(
                f"{a.upper()}: LLR - RBF",
                w("quick", a, "llr", "first50"),
                w("quick", a, "rbf", "first50"),
                "better",
            )
            for a in ALGOS
        ],
    )
    add(
        "C2",
        "Quick tuning, first 50: MLAC-LLR and RMAC-LLR better than SAC-LLR.",
        [
            part(
                f"{_label(a, 'llr')} - SAC-LLR",
                w("quick", a, "llr", "first50"),
                w("quick", "sac", "llr", "first50"),
                "better",
            )
            for a in ("mlac", "rmac")
        ],
    )
    add(
        "C3",
        "Quick tuning, first 50: with RBF, MLAC and RMAC not better than SAC.",
        [
            part(
                f"{_label(a, 'rbf')} - SAC-RBF",
                w("quick", a, "rbf", "first50"),
                w("quick", "sac", "rbf", "first50"),
                "not better",
            )
            for a in ("mlac", "rmac")
        ],
    )
    add(
        "C4",
        "Quick tuning, last 50: SAC-LLR and MLAC-LLR much better than their RBF counterparts.",
        [
            part(
                f"{a.upper()}: LLR - RBF",
                w("quick", a, "llr", "last50"),
                w("quick", a, "rbf", "last50"),
                "much better",
            )
            for a in ("sac", "mlac")
        ],
    )
    others = [(a, x) for a in ALGOS for x in ("rbf", "llr") if (a, x) != ("rmac", "llr")]
    start = [
        part(
            f"RMAC-LLR - {_label(a, x)}, first 10",
            w("quick", "rmac", "llr", "first10"),
            w("quick", a, x, "first10"),
            "better",
        )
        for a, x in others
    ]
    last = {k: w("quick", *k, "last50") for k in others}
    best = max(others, key=lambda k: np.nanmean(last[k]) if np.isfinite(last[k]).any() else -1e300)
    end = part(
        f"{_label(*best)} (the best other last-50 mean) - RMAC-LLR, last 50",
        last[best],
        w("quick", "rmac", "llr", "last50"),
        "better",
    )
    add(
        "C5",
        "Quick tuning: RMAC-LLR has the steepest start (first 10 episodes better than every "
        "other configuration's) and does not reach the best final return (last 50).",
        [*start, end],
    )
    add(
        "C6",
        "Best tuning, last 50: LLR better than RBF for SAC and MLAC; RMAC-RBF better than "
        "RMAC-LLR.",
        [
            part(
                f"{a.upper()}: LLR - RBF",
                w("best", a, "llr", "last50"),
                w("best", a, "rbf", "last50"),
                "better",
            )
            for a in ("sac", "mlac")
        ]
        + [
            part(
                "RMAC: RBF - LLR",
                w("best", "rmac", "rbf", "last50"),
                w("best", "rmac", "llr", "last50"),
                "better",
            )
        ],
    )
    add(
        "C7",
        "Best tuning, last 50: MLAC-RBF and RMAC-RBF slightly worse than SAC-RBF.",
        [
            part(
                f"{_label(a, 'rbf')} - SAC-RBF",
                w("best", a, "rbf", "last50"),
                w("best", "sac", "rbf", "last50"),
                "slightly worse",
            )
            for a in ("mlac", "rmac")
        ],
    )
    add(
        "C8",
        "First 50, quick against best tuning: the RBF variants' initial performance degraded "
        f"significantly (quick - best much better, > {MUCH:.0f}), whereas the LLR variants "
        f"still learn quickly (quick - best below {MUCH:.0f}).",
        [
            part(
                f"{_label(a, 'rbf')}: quick - best",
                w("quick", a, "rbf", "first50"),
                w("best", a, "rbf", "first50"),
                "much better",
            )
            for a in ALGOS
        ]
        + [
            part(
                f"{_label(a, 'llr')}: quick - best",
                w("quick", a, "llr", "first50"),
                w("best", a, "llr", "first50"),
                "not much better",
            )
            for a in ALGOS
        ],
    )
    return findings
