"""The report's text that belongs to the paper's findings: the thresholds, the rules and the
table of verdicts."""

from __future__ import annotations

from mlac.app.paper.findings import (
    CORRECTION,
    FAMILY_ALPHA,
    HOLDS,
    NOT_CONFIRMED,
    RULES,
    Finding,
    tally_line,
)
from mlac.app.paper.study import MUCH
from mlac.app.stats import P_FLOOR


def rules_text(failure: float, swung_up: float | None) -> list[str]:
    """The thresholds (``MUCH``, the task's failure and swung-up levels) and the rules by
    which a finding's parts are judged."""
    reach = "" if swung_up is None else f"; swung up: {swung_up:.0f}"
    lines = [
        f"Thresholds: MUCH = {MUCH:.0f} (return units); failure: a last-50 mean below "
        f"{failure:.0f}{reach}.  Each part of a finding is the "
        "difference of means A - B with its interval, judged by its rule, never by the "
        "point estimate:",
        "",
    ]
    lines += [f'- "{rule}": {text}.' for rule, (_, text) in RULES.items()]
    lines += [
        "",
        "A finding holds if all its parts hold, is contradicted if any part is contradicted, "
        "and is otherwise not confirmed.",
    ]
    return lines


def _p(value: float | None) -> str:
    if value is None:
        return "-"
    return f"< {P_FLOOR:g}" if value <= P_FLOOR else f"{value:.2g}"


def verdict_table(findings: list[Finding], corrected: list[Finding]) -> list[str]:
    """The findings part by part: each part's verdict at 95 % on its own, its p-value, and
    the same part under ``findings.holm`` (``corrected``, in the same order)."""
    lines = [
        "| | finding | verdict | corrected | part (A - B) | rule | measured: difference of "
        "means [95 % CI] | part | p | part, corrected |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for f, g in zip(findings, corrected, strict=True):
        mark = f"**{f.verdict}**" if f.verdict != HOLDS else f.verdict
        fixed = f"**{g.verdict}**" if g.verdict != HOLDS else g.verdict
        for i, (p, q) in enumerate(zip(f.parts, g.parts, strict=True)):
            head = f"| {f.key} | {f.statement} | {mark} | {fixed} " if i == 0 else "| | | | "
            lines.append(f"{head}| {p.label} | {p.rule} | {p.estimate} | {p.verdict} | "
                         f"{_p(q.p_value) if p.verdict != NOT_CONFIRMED else '-'} | "
                         f"{q.verdict} |")  # fmt: skip
    return lines


def findings_markdown(
    findings: list[Finding],
    corrected: list[Finding],
    second: Finding,
    second_corrected: Finding,
    family: int | None = None,
) -> list[str]:
    """The verdicts of C1-C8 part by part, and of C8's second reading
    (``findings.c8_second_reading``): each part at 95 % on its own, and beside it the same
    part under ``findings.holm`` (``corrected``, ``second_corrected``: one family of every
    part of the table, and of the future work's findings where ``family``, the number of
    parts in the family, counts them)."""
    parts = family or sum(len(f.parts) for f in [*findings, second])
    where = (
        "of the table"
        if parts == sum(len(f.parts) for f in [*findings, second])
        else ("of the report (this table and the future work's F1 and F2)")
    )
    swapped = [*findings[:-1], second]
    swapped_corrected = [*corrected[:-1], second_corrected]
    lines = [
        f"**{tally_line(findings)}** (each part at 95 % on its own; with C8's second reading "
        f"in its place: {tally_line(swapped)}).",
        "",
        f"**Under the {CORRECTION} correction over all {parts} parts {where} "
        f"(family-wise error {FAMILY_ALPHA * 100:g} %): {tally_line(corrected)}** (with C8's "
        f"second reading: {tally_line(swapped_corrected)}).",
        "",
        *verdict_table([*findings, second], [*corrected, second_corrected]),
        "",
        f"p: the p-value of the part's verdict, the smallest α at which the two-sided "
        f"(1 - α) interval of the same seeded bootstrap gives that verdict ({P_FLOOR:g} is "
        f"the smallest resolved; a dash: a part not confirmed makes no claim).  "
        f"{CORRECTION} (Holm's step-down): with the m = {parts} parts sorted by p, the k-th "
        f"smallest keeps its verdict while p <= {FAMILY_ALPHA:g} / (m - k + 1); from the "
        f'first that fails on, every part is "not confirmed", and each finding is combined '
        f"again from its corrected parts.",
        "",
        "C8's sentence (\"the initial performance of the RBF implementations has degraded "
        "significantly, whereas the LLR implementations still achieve quick initial "
        "learning\") has two readings.  C8 compares each approximator's start across the two "
        "tunings (Fig. 1a against Fig. 2a); its LLR parts give the measured degradation of "
        "the LLR variants' first 50 episodes.  The second reading compares LLR with RBF "
        "within the best tuning.",
        "",
    ]
    return lines


def missing_text(missing: list[str]) -> list[str]:
    """Why the findings are not evaluated: the configurations the study lacks."""
    return [
        "The findings C1-C8 need both tunings' six configurations; this study lacks "
        f"{', '.join(missing)}.",
        "",
    ]
