"""Before and after a change of the defaults: two benchmark folders, paired by seed.

    python benchmarks/before_after.py runs/benchmark-before runs/benchmark [--out FILE.md]

For every (task, learner) both folders hold: n (the seeds both have), each side's mean
result, and the mean of the per-seed differences (after - before) with its 95 % bootstrap
interval (``mlac.app.stats``, BCa, seeded).  The seeds' evaluation episodes start from the
same initial states on both sides (``mlac.app.tasks.evaluation_seed``), so the pairing
removes the spread of the initial states; the learners' own randomness differs.  A
difference whose interval excludes 0 is marked.  Few seeds decide little: n is beside
every line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mlac.app import stats
from mlac.app.benchmark import report


def compare(before: Path, after: Path) -> list[str]:
    """The markdown table of the paired differences."""
    old = {t.task.env: t for t in report.collect(before)}
    new = {t.task.env: t for t in report.collect(after)}
    lines = [
        f"Before: `{before}`; after: `{after}`. Mean results (10 evaluation episodes each) and "
        "the paired difference after - before over the seeds both hold.",
        "",
        "| task | learner | n | before | after | after - before [95 % CI] |",
        "|---|---|---|---|---|---|",
    ]
    for env, task in new.items():
        if env not in old:
            continue
        for learner in task.learners:
            if learner not in old[env].learners:
                continue
            a, b = old[env].scores(learner), task.scores(learner)
            n = min(a.size, b.size)
            if n == 0:
                continue
            diff, ci = stats.bootstrap_interval(b[:n] - a[:n])
            mark = " **" if np.isfinite(ci.low) and (ci.low > 0 or ci.high < 0) else ""
            interval = f"{diff:+.1f} [{ci.low:+.1f}, {ci.high:+.1f}]"
            lines.append(
                f"| `{env}` | {report.label(learner)} | {n} | {np.mean(a[:n]):.1f} | "
                f"{np.mean(b[:n]):.1f} | {interval}{mark.strip() and ' (excludes 0)'} |"
            )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--out", type=Path, help="also write the table to this file")
    args = parser.parse_args()
    text = "\n".join(compare(args.before, args.after)) + "\n"
    print(text, end="")
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
