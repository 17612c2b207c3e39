"""The benchmark's targets (issue 21), judged on the results on disk, so that
``BENCHMARK.md`` says which are reached and which are not, with the numbers behind each.

- **T1**: on every task, MLAC-LLR's result beats doing nothing and random actions, each
  paired difference's 95 % interval above 0;
- **T2**: this package's cart-pole swing-up: the greedy final episode holds the pole in at
  least 7 of 10 experiments;
- **T3**: ``dm_control:pendulum/swingup``: the better of MLAC-LLR and SAC-LLR has a mean of
  at least deep SAC's published 96, and MLAC-LLR is above 0 (its mean's interval);
- **T4**: MLAC-LLR's mean at or above deep SAC's published 100k level on at least 3 suite
  tasks; on the paper's pendulum it beats SB3's SAC run here (the interval of the difference
  above 0); its CPU time per experiment at most a tenth of SB3 SAC's wherever both ran;
- **T5**: the paper's study bit-identical: not a benchmark measurement
  (``tests/test_regression.py``, ``benchmarks/study_identity.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mlac.app import stats
from mlac.app.benchmark import published
from mlac.app.benchmark.report import PEER, TaskResults, paired_difference, peer_cpu

LEARNER = "mlac-llr"
#: T2's task and count, T3's task and level, T4's count.
HOLD_TASK, HOLDS_NEEDED = "cartpole/swingup", 7
SPARSE_TASK, SAC_LEVEL = "dm_control:pendulum/swingup", 96.0
SUITE_NEEDED = 3
PAPER_TASK = "pendulum/swingup"


def _ci(point: float, ci) -> str:
    if not math.isfinite(ci.low):
        return f"{point:+.1f} (no interval)"
    return f"{point:+.1f} [{ci.low:+.1f}, {ci.high:+.1f}]"


def _verdict(reached: bool | None) -> str:
    return {True: "**reached**", False: "**not reached**", None: "**not measured**"}[reached]


def t1(results: Sequence[TaskResults]) -> tuple[bool | None, str]:
    passed, failed = [], []
    for task in results:
        if LEARNER not in task.learners:
            continue
        scores = task.scores(LEARNER)
        beats = []
        for name in ("nothing", "random"):
            _, ci = paired_difference(scores, task.baselines.get(name, np.empty(0)))
            beats.append(math.isfinite(ci.low) and ci.low > 0)
        (passed if all(beats) else failed).append(f"`{task.task.env}`")
    if not passed and not failed:
        return None, "no MLAC-LLR results"
    text = f"beats both baselines on {len(passed)} of {len(passed) + len(failed)} tasks"
    text += f" ({', '.join(passed) or 'none'})"
    if failed:
        text += f"; not on {', '.join(failed)}"
    return not failed, text


def t2(results: Sequence[TaskResults]) -> tuple[bool | None, str]:
    task = next((t for t in results if t.task.env == HOLD_TASK), None)
    if task is None or LEARNER not in task.holds:
        return None, f"no `{HOLD_TASK}` MLAC-LLR cell"
    held, tested = task.holds[LEARNER]
    if tested == 0:  # agent files are not committed: a fresh clone has none to replay
        return None, "no MLAC-LLR agent files here to replay the greedy final episodes from"
    return held >= HOLDS_NEEDED and tested >= 10, (
        f"MLAC-LLR holds the pole in {held} of {tested} greedy final episodes (needed: "
        f"{HOLDS_NEEDED} of 10)"
    )


def t3(results: Sequence[TaskResults]) -> tuple[bool | None, str]:
    task = next((t for t in results if t.task.env == SPARSE_TASK), None)
    if task is None or LEARNER not in task.learners:
        return None, f"no `{SPARSE_TASK}` MLAC-LLR cell"
    means = {name: float(np.mean(task.scores(name))) for name in task.learners}
    best = max(means, key=means.get)
    mean, ci = stats.bootstrap_interval(task.scores(LEARNER))
    above = math.isfinite(ci.low) and ci.low > 0
    reached = means[best] >= SAC_LEVEL and above
    return reached, (
        f"best mean {means[best]:.1f} ({best.upper()}; needed ≥ {SAC_LEVEL:g}); MLAC-LLR "
        f"{mean:.1f} [{ci.low:.1f}, {ci.high:.1f}], {'above' if above else 'not above'} 0"
    )


def t4(results: Sequence[TaskResults]) -> tuple[bool | None, str]:
    at_level = []
    for task in results:
        level = published.level(task.task.env, "SAC")
        if level is None or LEARNER not in task.learners:
            continue
        if float(np.mean(task.scores(LEARNER))) >= level:
            at_level.append(f"`{task.task.env}`")
    parts = [f"at or above deep SAC's published 100k level on {len(at_level)} suite task(s)"
             f"{' (' + ', '.join(at_level) + ')' if at_level else ''} (needed: "
             f"{SUITE_NEEDED})"]  # fmt: skip
    verdicts: list[bool | None] = [len(at_level) >= SUITE_NEEDED]
    paper = next((t for t in results if t.task.env == PAPER_TASK), None)
    if paper is not None and paper.peer and LEARNER in paper.learners:
        peer = paper.scores(PEER)
        point, ci = stats.bootstrap_difference(paper.scores(LEARNER), peer)
        parts.append(f"on `{PAPER_TASK}` MLAC-LLR - SB3 SAC = {_ci(point, ci)} over "
                     f"{peer.size} SB3 seed(s)")  # fmt: skip
        verdicts.append(bool(ci.low > 0) if math.isfinite(ci.low) else None)
    else:
        parts.append(f"no SB3 SAC result on `{PAPER_TASK}` yet")
        verdicts.append(None)
    ratios = []
    for task in results:
        if not task.peer or LEARNER not in task.learners:
            continue
        ours = np.mean([e.cpu_time for e in task.learners[LEARNER]])
        theirs = np.mean([peer_cpu(r) for r in task.peer])
        ratios.append((task.task.env, float(ours / theirs)))
    if ratios:
        shown = ", ".join(f"`{env}` 1/{1 / r:.0f}" for env, r in ratios)
        parts.append(f"CPU time per experiment, MLAC-LLR / SB3 SAC: {shown} (needed ≤ 1/10)")
        verdicts.append(max(r for _, r in ratios) <= 0.1)
    reached = False if False in verdicts else None if None in verdicts else True
    return reached, "; ".join(parts)


def section(results: Sequence[TaskResults]) -> list[str]:
    """The markdown section of the targets."""
    lines = [
        "## Targets",
        "",
        "Judged on the results below (issue 21), defaults only. Ten seeds decide little: "
        "an interval is a verdict only where it excludes the level.",
        "",
    ]
    for name, judge in (("T1", t1), ("T2", t2), ("T3", t3), ("T4", t4)):
        reached, text = judge(results)
        lines.append(f"- **{name}** {_verdict(reached)}: {text}.")
    lines.append(
        "- **T5** (the paper's study bit-identical) is not measured here: "
        "`tests/test_regression.py` and `benchmarks/study_identity.py`."
    )
    return [*lines, ""]
