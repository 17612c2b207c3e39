"""The paper's findings C1-C8: each part a difference of means with its 95 % bootstrap
interval, judged by a rule (``RULES``), never by the point estimate: "holds", "contradicted"
or "not confirmed".

Each part's verdict is a claim at 95 % on its own.  Over the parts together, some claims
at 95 % hold by chance; ``holm`` judges the same parts under Holm's step-down correction
(Holm 1979, "A simple sequentially rejective multiple test procedure") with a family-wise
error of 5 %: each part's p-value is that of its verdict, read off the same seeded BCa
intervals at every level (``mlac.app.stats.p_value``)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from mlac.app import stats as st
from mlac.app.analysis import (
    RESAMPLES,
    Estimate,
    difference,
    finished,
    paired_difference,
    window,
)
from mlac.app.paper.study import (
    ALGORITHMS,
    END_MARGIN,
    MUCH,
    START_MARGIN,
    VARIANTS,
    label,
    label_of,
)

HOLDS, CONTRADICTED, NOT_CONFIRMED = "holds", "contradicted", "not confirmed"
VERDICTS = (HOLDS, CONTRADICTED, NOT_CONFIRMED)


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


def _within_start_margin(e: Estimate) -> str:
    if e.low > -START_MARGIN:
        return HOLDS
    if e.high < -START_MARGIN:
        return CONTRADICTED
    return NOT_CONFIRMED


def _not_worse_by_end_margin(e: Estimate) -> str:
    if e.low > -END_MARGIN:
        return HOLDS
    if e.high < -END_MARGIN:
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
    f"at most {START_MARGIN:.0f} worse": (
        _within_start_margin,
        f"holds if the low end > -{START_MARGIN:.0f}; contradicted if the high end < "
        f"-{START_MARGIN:.0f}",
    ),
    f"not {END_MARGIN:.0f} worse": (
        _not_worse_by_end_margin,
        f"holds if the low end > -{END_MARGIN:.0f} (a shortfall of {END_MARGIN:.0f} or more is "
        f"excluded: non-inferiority); contradicted if the high end < -{END_MARGIN:.0f}",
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
    of means with its interval, and the verdict; the samples A and B it was measured on,
    and (under ``holm``) the p-value of its verdict."""

    label: str
    rule: str
    estimate: Estimate
    verdict: str
    a: np.ndarray | None = field(default=None, repr=False, compare=False)
    b: np.ndarray | None = field(default=None, repr=False, compare=False)
    p_value: float | None = None
    paired: bool = False

    def verdict_p_value(self) -> float:
        """The p-value of this part's verdict: the smallest α at which the two-sided
        (1 - α) interval of A - B (the same seeded bootstrap) gives the same verdict; 1.0
        for "not confirmed" (no claim to correct)."""
        if self.verdict == NOT_CONFIRMED or self.a is None or self.b is None:
            return 1.0

        def supports(alpha: float) -> bool:
            if self.paired:  # a and b are per-seed values of the same seeds
                value, ci = st.bootstrap_interval(self.a - self.b, st.mean, 1.0 - alpha, RESAMPLES)
            else:
                value, ci = st.bootstrap_difference(self.a, self.b, st.mean, 1.0 - alpha, RESAMPLES)
            return verdict(self.rule, Estimate(value, ci.low, ci.high, ci.method)) == self.verdict

        return st.p_value(supports)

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


#: The family-wise error rate of ``holm``, and the correction's name in the report.
FAMILY_ALPHA = 0.05
CORRECTION = "Holm–Bonferroni"


def holm(findings: list[Finding], alpha: float = FAMILY_ALPHA) -> list[Finding]:
    """The findings under Holm's step-down correction over every part that enters a
    verdict: with m parts sorted by the p-value of their verdict, the k-th smallest (k = 1,
    2, ...) keeps its verdict while p_(k) <= alpha / (m - k + 1); from the first that fails
    on, every part is "not confirmed".  The findings are combined again from the corrected
    parts; each part carries its p-value."""
    parts = [p for f in findings for p in f.parts]
    p_values = [p.verdict_p_value() for p in parts]
    m, kept = len(parts), set()
    for k, i in enumerate(sorted(range(m), key=lambda i: p_values[i])):
        if parts[i].verdict == NOT_CONFIRMED or p_values[i] > alpha / (m - k):
            break
        kept.add(i)
    corrected, i = [], 0
    for f in findings:
        judged = []
        for p in f.parts:
            judged.append(replace(p, verdict=p.verdict if i in kept else NOT_CONFIRMED,
                                  p_value=p_values[i]))  # fmt: skip
            i += 1
        corrected.append(Finding(f.key, f.statement, combine(q.verdict for q in judged),
                                 tuple(judged)))  # fmt: skip
    return corrected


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


def _greedy(greedy_final: bool | Mapping[str, bool], name: str) -> bool:
    if isinstance(greedy_final, Mapping):
        return bool(greedy_final.get(name, True))
    return bool(greedy_final)


def _window(
    returns: dict[str, np.ndarray], greedy_final: bool | Mapping[str, bool], name: str, which: str
) -> np.ndarray:
    """A window's per-experiment means of configuration ``name``'s finished experiments."""
    r = np.atleast_2d(returns[name])
    return window(r[finished(r)], which, _greedy(greedy_final, name))


def _part(label: str, a: np.ndarray, b: np.ndarray, rule: str) -> Part:
    e = difference(a, b)
    return Part(label, rule, e, verdict(rule, e), a, b)


def _finished_or_nan(returns: np.ndarray) -> np.ndarray:
    """The returns with every row of an experiment that did not finish set to NaN (its seed
    then drops out of a paired comparison, as a diverged experiment drops out of C1-C8's)."""
    r = np.array(np.atleast_2d(returns), dtype=np.float64)
    r[~finished(r)] = np.nan
    return r


def _paired_part(
    label_text: str,
    returns: dict[str, np.ndarray],
    greedy_final: bool | Mapping[str, bool],
    a: str,
    b: str,
    which: str,
    rule: str,
) -> Part:
    """A part on the seeds both configurations finished: the mean of the per-seed
    differences of their windows, with its interval (``analysis.estimate``)."""
    wa = window(_finished_or_nan(returns[a]), which, _greedy(greedy_final, a))
    wb = window(_finished_or_nan(returns[b]), which, _greedy(greedy_final, b))
    n = min(wa.size, wb.size)  # seeds 0..n-1 of both
    both = np.isfinite(wa[:n]) & np.isfinite(wb[:n])
    e = paired_difference(wa[:n], wb[:n])
    return Part(label_text, rule, e, verdict(rule, e), wa[:n][both], wb[:n][both], paired=True)


def _judged_mix(tuning: str) -> str:
    """The configuration F1 judges for ``tuning``: the mixed MLAC tuned by ``mlac tune``
    (``paper.TUNED``) where the study has it, else its carried-over preset."""
    tuned = f"{tuning}_mlac_rbf+llr@tuned"
    return tuned if tuned in VARIANTS else f"{tuning}_mlac_rbf+llr"


def f1_parts(
    returns: dict[str, np.ndarray],
    greedy_final: bool | Mapping[str, bool] = True,
    tuned: bool = True,
) -> list[Part]:
    """F1's four parts (``future_findings``): the mixed MLAC against MLAC-RBF and MLAC-LLR in
    each tuning's own window; the mix tuned (``_judged_mix``), or with ``tuned`` False its
    carried-over preset."""
    w = lambda name, which: _window(returns, greedy_final, name, which)  # noqa: E731
    parts = []
    for tuning, which in (("quick", "first50"), ("best", "last50")):
        span = "first 50" if which == "first50" else "last 50"
        mix = _judged_mix(tuning) if tuned else f"{tuning}_mlac_rbf+llr"
        text = label_of(mix)
        parts.append(
            _part(
                f"{tuning}, {span}: {text} - MLAC-RBF",
                w(mix, which),
                w(f"{tuning}_mlac_rbf", which),
                "better",
            )
        )
        parts.append(_part(f"{tuning}, {span}: MLAC-LLR - {text}",
                           w(f"{tuning}_mlac_llr", which), w(mix, which),
                           "not much better"))  # fmt: skip
    return parts


def f2_parts(
    returns: dict[str, np.ndarray],
    greedy_final: bool | Mapping[str, bool] = True,
    switch: str = "best_switch_llr",
    mlac: str = "best_mlac_llr",
) -> list[Part]:
    """F2's two parts (``future_findings``) for the switching configuration ``switch``,
    paired by seed: its first 50 against quick RMAC-LLR's, its last 50 against those of
    ``mlac`` (best MLAC-LLR)."""
    return [
        _paired_part(f"{label_of(switch)} - RMAC-LLR (quick), first 50, paired", returns,
                     greedy_final, switch, "quick_rmac_llr", "first50",
                     f"at most {START_MARGIN:.0f} worse"),
        _paired_part(f"{label_of(switch)} - {label_of(mlac)} (best), last 50, paired",
                     returns, greedy_final, switch, mlac, "last50",
                     f"not {END_MARGIN:.0f} worse"),
    ]  # fmt: skip


def future_findings(
    returns: dict[str, np.ndarray], greedy_final: bool | Mapping[str, bool] = True
) -> list[Finding]:
    """F1 and F2, the paper's future work (Section VI), stated before they were measured
    (issue 23):

    F1: the mixed MLAC (RBF actor and critic, LLR process model) learns better than
    MLAC-RBF and approaches MLAC-LLR -- in each tuning's own window (quick: first 50; best:
    last 50), better than MLAC-RBF and not much worse than MLAC-LLR (MLAC-LLR not much
    better, < ``MUCH``).  Independent samples, as C1-C8.  The mix is judged tuned, as Table
    I's configurations were, where the study has its tuning (``_judged_mix``).

    F2: switching keeps quick RMAC-LLR's start (first 50 at most ``START_MARGIN`` worse) and
    reaches best MLAC-LLR's last 50 (not ``END_MARGIN`` worse: the interval's low end above
    -``END_MARGIN``, a non-inferiority test; issue 23's weaker target, the high end above
    -``END_MARGIN``, is reported beside it by ``mlac.app.paper.future``).  Paired by seed:
    switching shares its parts' seeds, and up to its switch its episodes are quick RMAC-LLR's,
    exactly.
    """
    f1, f2 = f1_parts(returns, greedy_final), f2_parts(returns, greedy_final)
    return [
        Finding(
            "F1",
            "A mixed MLAC (RBF actor and critic, LLR process model) learns better than "
            f"MLAC-RBF and approaches MLAC-LLR (within {MUCH:.0f}): first 50 under the quick "
            "tuning, last 50 under the best.",
            combine(p.verdict for p in f1),
            tuple(f1),
        ),
        Finding(
            "F2",
            "Switching (best tuning) keeps quick RMAC-LLR's start (first 50 at most "
            f"{START_MARGIN:.0f} worse) and reaches best MLAC-LLR's last 50 (not "
            f"{END_MARGIN:.0f} worse).",
            combine(p.verdict for p in f2),
            tuple(f2),
        ),
    ]


def c8_second_reading(
    returns: dict[str, np.ndarray], greedy_final: bool | Mapping[str, bool] = True
) -> Finding:
    """C8's sentence read the other way ("whereas the LLR implementations still achieve
    quick initial learning", Section V): with the best tuning, each LLR variant's first 50
    episodes better than its RBF counterpart's.  ``check_findings``'s C8 reads it as the
    change from quick to best tuning of each approximator's start."""
    parts = [
        _part(
            f"{a.upper()}, best tuning: LLR - RBF",
            _window(returns, greedy_final, f"best_{a}_llr", "first50"),
            _window(returns, greedy_final, f"best_{a}_rbf", "first50"),
            "better",
        )
        for a in ALGORITHMS
    ]
    return Finding(
        "C8 (second reading)",
        "First 50, best tuning: the LLR variants still learn quickly, better than their RBF "
        "counterparts.",
        combine(p.verdict for p in parts),
        tuple(parts),
    )


def check_findings(
    returns: dict[str, np.ndarray], greedy_final: bool | Mapping[str, bool] = True
) -> list[Finding]:
    """Evaluates C1-C8 on the study's returns (``<tuning>_<algo>_<approx>`` arrays, all 12
    configurations); each part is a difference of means over the finished experiments with
    its 95 % bootstrap interval and the verdict of its rule (``RULES``).

    ``greedy_final``: whether the last episode is greedy (one flag, or one per name).
    """

    def w(tuning, algo, approx, which):
        return _window(returns, greedy_final, f"{tuning}_{algo}_{approx}", which)

    part = _part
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
            for a in ALGORITHMS
        ],
    )
    add(
        "C2",
        "Quick tuning, first 50: MLAC-LLR and RMAC-LLR better than SAC-LLR.",
        [
            part(
                f"{label(a, 'llr')} - SAC-LLR",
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
                f"{label(a, 'rbf')} - SAC-RBF",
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
    others = [(a, x) for a in ALGORITHMS for x in ("rbf", "llr") if (a, x) != ("rmac", "llr")]
    start = [
        part(
            f"RMAC-LLR - {label(a, x)}, first 10",
            w("quick", "rmac", "llr", "first10"),
            w("quick", a, x, "first10"),
            "better",
        )
        for a, x in others
    ]
    last = {k: w("quick", *k, "last50") for k in others}
    best = max(others, key=lambda k: np.nanmean(last[k]) if np.isfinite(last[k]).any() else -1e300)
    end = part(
        f"{label(*best)} (the best other last-50 mean) - RMAC-LLR, last 50",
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
                f"{label(a, 'rbf')} - SAC-RBF",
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
                f"{label(a, 'rbf')}: quick - best",
                w("quick", a, "rbf", "first50"),
                w("best", a, "rbf", "first50"),
                "much better",
            )
            for a in ALGORITHMS
        ]
        + [
            part(
                f"{label(a, 'llr')}: quick - best",
                w("quick", a, "llr", "first50"),
                w("best", a, "llr", "first50"),
                "not much better",
            )
            for a in ALGORITHMS
        ],
    )
    return findings
