"""The report's text that belongs to the paper's findings: the thresholds, the rules and the
table of verdicts."""

from __future__ import annotations

from mlac.app.paper.findings import HOLDS, RULES, Finding, tally_line
from mlac.app.paper.study import MUCH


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


def findings_markdown(findings: list[Finding]) -> list[str]:
    """The verdicts of C1-C8, part by part."""
    lines = [
        f"**{tally_line(findings)}.**",
        "",
        "| | finding | verdict | part (A - B) | rule | measured: difference of means "
        "[95 % CI] | part |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in findings:
        mark = f"**{f.verdict}**" if f.verdict != HOLDS else f.verdict
        for i, p in enumerate(f.parts):
            head = f"| {f.key} | {f.statement} | {mark} " if i == 0 else "| | | "
            lines.append(f"{head}| {p.label} | {p.rule} | {p.estimate} | {p.verdict} |")
    lines += [
        "",
        "C8 compares each approximator's start across the two tunings (Fig. 1a against "
        "Fig. 2a), as the paper's sentence does; its LLR parts give the measured "
        "degradation of the LLR variants' first 50 episodes.",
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
