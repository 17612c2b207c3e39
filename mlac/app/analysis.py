"""The study's metrics and the paper's findings C1-C8, checked with bootstrap intervals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mlac.app.stats import bootstrap_ci, iqm

MUCH = 200.0  # a difference of returns called "much better" (and the bound of "slightly")
LEVEL = 0.95
RESAMPLES = 4000
SWUNG_UP = -1000.0  # a return of -1000: swung up and balancing
EPISODE_MINUTES = 0.05  # one 3 s episode


def window(returns: np.ndarray, which: str) -> np.ndarray:
    """Per-experiment mean return over episodes 1-50 ("first50"), the last 50 ("last50",
    the paper's 551-600), 1-10 ("first10") or the final greedy episode ("final")."""
    slices = {
        "first50": slice(0, 50),
        "first10": slice(0, 10),
        "last50": slice(-50, None),
        "final": slice(-1, None),
    }
    return returns[:, slices[which]].mean(axis=1)


@dataclass(frozen=True)
class Estimate:
    """A statistic of per-experiment values with its 95 % bootstrap interval."""

    value: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.value:.0f} [{self.low:.0f}, {self.high:.0f}]"


def estimate(samples: np.ndarray, statistic=np.mean, seed: int = 0) -> Estimate:
    """Point value and 95 % percentile-bootstrap interval over experiments."""
    low, high = bootstrap_ci(samples, statistic, LEVEL, RESAMPLES, seed)
    return Estimate(float(statistic(samples)), low, high)


def difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> Estimate:
    """mean(a) - mean(b) of two independent samples, with a 95 % bootstrap interval."""
    rng = np.random.default_rng(seed)
    ra = a[rng.integers(0, a.size, (RESAMPLES, a.size))].mean(axis=1)
    rb = b[rng.integers(0, b.size, (RESAMPLES, b.size))].mean(axis=1)
    d = ra - rb
    tail = (1 - LEVEL) / 2 * 100
    return Estimate(float(a.mean() - b.mean()), *map(float, np.percentile(d, [tail, 100 - tail])))


def first_episode_reaching(returns: np.ndarray, level: float = SWUNG_UP) -> int | None:
    """The first episode (1-based) at which the mean curve reaches ``level``."""
    hits = np.flatnonzero(returns.mean(axis=0) >= level)
    return int(hits[0]) + 1 if hits.size else None


def metrics(returns: np.ndarray) -> dict[str, object]:
    """Mean and IQM of the first and last 50 episodes, the final greedy return, and the
    first episode of the mean curve at -1000, each over experiments with 95 % CIs."""
    first, last, final = window(returns, "first50"), window(returns, "last50"), returns[:, -1]
    return {
        "experiments": returns.shape[0],
        "first50_mean": estimate(first),
        "first50_iqm": estimate(first, iqm),
        "last50_mean": estimate(last),
        "last50_iqm": estimate(last, iqm),
        "final_mean": estimate(final),
        "episode_at_-1000": first_episode_reaching(returns),
    }


@dataclass(frozen=True)
class Finding:
    """One of the paper's findings with the measured numbers."""

    key: str
    statement: str
    holds: bool
    evidence: str


def _better(a: np.ndarray, b: np.ndarray) -> tuple[bool, Estimate]:
    d = difference(a, b)
    return d.low > 0, d


def check_findings(returns: dict[str, np.ndarray]) -> list[Finding]:
    """Evaluates C1-C8 on the study's returns (``<tuning>_<algo>_<approx>`` arrays).

    "A better than B": the 95 % bootstrap interval of mean(A) - mean(B) lies above 0;
    "much better": that and a difference of at least ``MUCH``; "not better": the interval
    reaches 0 or below; "slightly worse": mean(A) below mean(B) by less than ``MUCH``.
    """

    def w(tuning, algo, approx, which):
        return window(returns[f"{tuning}_{algo}_{approx}"], which)

    findings = []

    def add(key, statement, parts):
        findings.append(
            Finding(key, statement, all(ok for ok, _ in parts), "; ".join(t for _, t in parts))
        )

    def compare(label, a, b, kind="better"):
        ok, d = _better(a, b)
        if kind == "much":
            ok = ok and d.value >= MUCH
        elif kind == "not better":
            ok = not ok
        elif kind == "slightly worse":
            ok = -MUCH < d.value < 0
        return ok, f"{label}: {d}"

    algos = ("sac", "mlac", "rmac")
    add(
        "C1",
        "Quick tuning, first 50 episodes: LLR better than RBF for each of SAC, MLAC and RMAC.",
        [
            compare(
                f"{a.upper()} LLR-RBF",
                w("quick", a, "llr", "first50"),
                w("quick", a, "rbf", "first50"),
            )
            for a in algos
        ],
    )
    add(
        "C2",
        "Quick tuning, first 50: MLAC-LLR and RMAC-LLR better than SAC-LLR.",
        [
            compare(
                f"{a.upper()}-LLR - SAC-LLR",
                w("quick", a, "llr", "first50"),
                w("quick", "sac", "llr", "first50"),
            )
            for a in ("mlac", "rmac")
        ],
    )
    add(
        "C3",
        "Quick tuning, first 50: with RBF, MLAC and RMAC not better than SAC.",
        [
            compare(
                f"{a.upper()}-RBF - SAC-RBF",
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
            compare(
                f"{a.upper()} LLR-RBF",
                w("quick", a, "llr", "last50"),
                w("quick", a, "rbf", "last50"),
                "much",
            )
            for a in ("sac", "mlac")
        ],
    )
    quick = {(a, x): returns[f"quick_{a}_{x}"] for a in algos for x in ("rbf", "llr")}
    start = {k: window(v, "first10").mean() for k, v in quick.items()}
    steepest = max(start, key=start.get)
    last = {k: window(v, "last50") for k, v in quick.items()}
    best_final = max(last, key=lambda k: last[k].mean())
    parts = [
        (
            steepest == ("rmac", "llr"),
            "mean of episodes 1-10: "
            + ", ".join(f"{a.upper()}-{x.upper()} {v:.0f}" for (a, x), v in start.items()),
        )
    ]
    if best_final == ("rmac", "llr"):
        parts.append((False, "RMAC-LLR has the best last-50 mean"))
    else:
        ok, d = _better(last[best_final], last[("rmac", "llr")])
        parts.append(
            (ok, f"best last-50 ({best_final[0].upper()}-{best_final[1].upper()}) - RMAC-LLR: {d}")
        )
    add("C5", "RMAC-LLR has the steepest start and does not reach the best final return.", parts)
    add(
        "C6",
        "Best tuning, last 50: LLR better than RBF for SAC and MLAC; RMAC-RBF better than "
        "RMAC-LLR.",
        [
            compare(
                f"{a.upper()} LLR-RBF", w("best", a, "llr", "last50"), w("best", a, "rbf", "last50")
            )
            for a in ("sac", "mlac")
        ]
        + [
            compare(
                "RMAC RBF-LLR",
                w("best", "rmac", "rbf", "last50"),
                w("best", "rmac", "llr", "last50"),
            )
        ],
    )
    add(
        "C7",
        "Best tuning, last 50: MLAC-RBF and RMAC-RBF slightly worse than SAC-RBF.",
        [
            compare(
                f"{a.upper()}-RBF - SAC-RBF",
                w("best", a, "rbf", "last50"),
                w("best", "sac", "rbf", "last50"),
                "slightly worse",
            )
            for a in ("mlac", "rmac")
        ],
    )
    add(
        "C8",
        "Best tuning: the RBF variants' initial learning (first 50) much worse than with quick "
        "tuning; the LLR variants still quick (better than the RBF variants under best tuning).",
        [
            compare(
                f"{a.upper()}-RBF quick-best",
                w("quick", a, "rbf", "first50"),
                w("best", a, "rbf", "first50"),
                "much",
            )
            for a in algos
        ]
        + [
            compare(
                f"{a.upper()} best-tuning LLR-RBF",
                w("best", a, "llr", "first50"),
                w("best", a, "rbf", "first50"),
            )
            for a in algos
        ],
    )
    return findings
