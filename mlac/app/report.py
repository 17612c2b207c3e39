"""The study's figures (the paper's Figs. 1-2), metrics.csv and REPORT.md."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from mlac import registry
from mlac.app import analysis, paper
from mlac.app import yardsticks as ys
from mlac.app.analysis import Windows
from mlac.app.paper.reference import load_reference_runs, reference_markdown, schedule_text
from mlac.app.plots import learning_curve
from mlac.app.results import atomic_write_text

__all__ = ["figures", "load_reference_runs", "metrics_table", "study_yardsticks", "write_report"]


#: The line style of a mixed approximator's curves ("rbf+llr").
MIXED_LINE_STYLE = "-."


#: The line styles of the future work's variants (``paper.VARIANTS``).
VARIANT_LINE_STYLES: dict[str, str | tuple] = {
    "fixed50": ":",
    "zero": "--",
    "tuned": (0, (3, 1, 1, 1, 1, 1)),  # dash-dot-dot
}


def style(algo: str, approx: str, variant: str = "") -> dict[str, str | tuple]:
    """A curve's style in the figures: the algorithm's colour and the approximator's line
    style (``mlac.registry``); a mixed approximator's is dash-dot, a variant's its own."""
    first, second = registry.mix_parts(approx)
    ls = registry.approximator(first).line_style if first == second else MIXED_LINE_STYLE
    return {"color": registry.algorithm(algo).colour, "ls": VARIANT_LINE_STYLES.get(variant, ls)}


def _greedy(greedy_final: bool | Mapping[str, bool], name: str) -> bool:
    if isinstance(greedy_final, Mapping):
        return bool(greedy_final.get(name, True))
    return bool(greedy_final)


def figures(
    returns: dict[str, np.ndarray],
    out: Path,
    sticks: ys.Yardsticks,
    greedy_final: bool | Mapping[str, bool] = True,
    minutes: float = paper.EPISODE_MINUTES,
) -> list[Path]:
    """Writes the figures of the tunings the study's returns hold; deletes a figure of a
    tuning they do not hold (a stale one of an earlier study).  Curves: the learning
    episodes of the finished experiments, against simulated time (``minutes`` per episode);
    the greedy final episode as a marker of its own; the task's yardsticks (``sticks``)."""
    out = Path(out)
    paths = []
    for fig, (tuning, shows) in paper.FIGURES.items():
        names = [n for n in paper.CONFIGURATIONS if n in returns and n.startswith(f"{tuning}_")]
        target = out / f"{fig}.png"
        if not names:
            target.unlink(missing_ok=True)
            continue
        curves, finals, spans, styles = {}, {}, [], {}
        for n in names:
            r = np.atleast_2d(returns[n])
            g = _greedy(greedy_final, n)
            label = paper.label_of(n)
            curves[label] = analysis.learning_curves(r, g)
            styles[label] = style(*paper.parse(n)[1:])
            if g and shows != "first50":
                finals[label] = analysis.window(r[analysis.finished(r)], "final", True)
            spans.append(analysis.windows(r.shape[1], g))
        w = max(spans, key=lambda s: s.episodes)
        if shows == "all":
            xlim, part = None, "learning curves"
        else:
            span = w.span(shows) or (1, 1)
            xlim = ((span[0] - 1) * minutes, span[1] * minutes)
            first_or_last = "first" if shows == "first50" else "last"
            part = f"{first_or_last} {span[1] - span[0] + 1} learning episodes"
        title = f"{fig[3:]}: {paper.TUNING_TEXT[tuning]}, {part}"
        paths.append(
            learning_curve(
                curves,
                target,
                title=f"Fig. {title}",
                x_scale=minutes,
                x_label="simulated time (minutes)",
                yardsticks=sticks.lines(),
                styles=styles,
                xlim=xlim,
                finals=finals,
            )
        )
    for fig, (title, names) in paper.FUTURE_FIGURES.items():  # Fig. 3: the future work
        target = out / f"{fig}.png"
        if not all(n in returns for n in names):
            target.unlink(missing_ok=True)
            continue
        curves, finals, styles = {}, {}, {}
        for n in names:
            r = np.atleast_2d(returns[n])
            g = _greedy(greedy_final, n)
            label = f"{paper.label_of(n)} ({paper.parse(n)[0]})"
            curves[label] = analysis.learning_curves(r, g)
            styles[label] = style(*paper.parse(n)[1:], variant=n.partition("@")[2])
            if g:
                finals[label] = analysis.window(r[analysis.finished(r)], "final", True)
        paths.append(
            learning_curve(
                curves,
                target,
                title=f"Fig. {fig[3:]}: {title}",
                x_scale=minutes,
                x_label="simulated time (minutes)",
                yardsticks=sticks.lines(),
                styles=styles,
                finals=finals,
            )
        )
    return paths


def study_yardsticks(
    returns: Mapping[str, np.ndarray], manifest: dict | None = None
) -> ys.Yardsticks:
    """The yardsticks of the study's task (its first configuration's, from the manifest
    ``study.json``; without one the paper's task) on seeds 0..n-1, n its most experiments."""
    data = manifest or {}
    config = {}
    for n in returns:
        config = data.get("configs", {}).get(n, {}).get("config", {})
        if config:
            break
    task = ys.Task.of({**config, "env": _env_from_manifest(data, returns)})
    n = max((np.atleast_2d(r).shape[0] for r in returns.values()), default=0)
    return ys.measure(task, range(n))


def metrics_table(
    returns: dict[str, np.ndarray],
    errors: Mapping[str, Mapping[int, str]] | None = None,
    greedy_final: bool | Mapping[str, bool] = True,
    sticks: ys.Yardsticks | None = None,
) -> tuple[str, dict[str, dict]]:
    """metrics.csv text and the metrics per configuration (``analysis.metrics``).

    ``errors``: name -> seed -> why it diverged (listed in the "diverged_seeds" column).
    ``sticks``: the task's yardsticks (its optimum, failure and success levels); None: the
    paper's task's (``study_yardsticks``).
    """
    if sticks is None:
        sticks = study_yardsticks(returns)
    table = {
        name: analysis.metrics(
            r, _greedy(greedy_final, name), sticks.optimum, sticks.failure, sticks.success
        )
        for name, r in returns.items()
    }
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    header = None
    for name, m in table.items():
        record = analysis.metrics_record(m)
        record["diverged_seeds"] = _diverged_text(m["failures"], (errors or {}).get(name))
        record[f"{analysis.below_column(sticks.failure)}_seeds"] = " ".join(
            map(str, m["failures"].below)
        )
        if header is None:
            header = ["configuration", *record]
            writer.writerow(header)
        writer.writerow([name, *("" if v is None else v for v in record.values())])
    return buffer.getvalue(), table


def _diverged_text(fails: analysis.Failures, reasons: Mapping[int, str] | None) -> str:
    reasons = {int(k): v for k, v in (reasons or {}).items()}
    seeds = sorted(set(fails.diverged) | set(reasons))
    return "; ".join(f"{s}: {reasons.get(s, 'stopped early')}" for s in seeds)


def _study_manifest(out: Path) -> dict:
    manifest = out / "study.json"
    try:
        return json.loads(manifest.read_text()) if manifest.is_file() else {}
    except (OSError, ValueError):
        return {}


def _greedy_from_manifest(data: dict, returns: dict) -> dict[str, bool]:
    configs = data.get("configs", {})
    return {
        n: bool(
            configs.get(n, {}).get("config", {}).get("agent", {}).get("greedy_final_episode", True)
        )
        for n in returns
    }


def _env_from_manifest(data: dict, returns: Mapping) -> str:
    for n in returns:
        config = data.get("configs", {}).get(n, {}).get("config", {})
        if "env" in config:
            return config["env"]
        if "domain" in config:
            return f"{config['domain']}/{config.get('task', 'swingup')}"
    return paper.ENV


def _counts(values) -> str:
    values = sorted(set(values))
    return f"{values[0]}" if len(values) == 1 else f"{values[0]}-{values[-1]}"


#: A hand-written file of a study folder that ``write_report`` includes in REPORT.md.
NOTES = "NOTES.md"


def write_report(
    out: Path,
    returns: dict[str, np.ndarray],
    reference: dict[str, dict] | None = None,
    errors: Mapping[str, Mapping[int, str]] | None = None,
    greedy_final: bool | Mapping[str, bool] | None = None,
) -> Path:
    """Writes figures, metrics.csv and REPORT.md into ``out``.

    ``returns``: name -> (experiments, episodes) returns, a diverged experiment's row ending
    in NaN; ``errors``: name -> seed -> why it diverged; ``reference``: from
    ``load_reference_runs``; ``greedy_final``: None reads it from ``out/study.json``
    (``configs[name]["config"]["agent"]["greedy_final_episode"]``, default true).  A
    hand-written ``out/NOTES.md`` (e.g. the analysis of a failure mode) is included verbatim,
    under a heading that says so.  The yardsticks -- doing nothing, random actions, the
    optimum, the failure and swung-up levels -- are the study task's
    (``study_yardsticks``).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _study_manifest(out)
    if greedy_final is None:
        greedy_final = _greedy_from_manifest(manifest, returns)
    env = _env_from_manifest(manifest, returns)
    sticks = study_yardsticks(returns, manifest)
    seconds = ys.episode_seconds(sticks.task)
    figures(returns, out, sticks, greedy_final, seconds / 60.0)
    text, table = metrics_table(returns, errors, greedy_final, sticks)
    atomic_write_text(out / "metrics.csv", text)
    lines = [
        "# Reproduction of Grondman, Buşoniu and Babuška (CDC 2012)",
        "",
        "Generated by `mlac reproduce`; do not edit.",
        "",
        "## What this study holds",
        "",
        *_what_was_run(returns, table, manifest, env, sticks, seconds),
        "",
        "## How it is measured",
        "",
        *_statistics_text(sticks, env),
        "",
        "## Metrics",
        "",
        "Over the finished experiments (n); failures: diverged plus finished ones whose last-50 "
        f"mean is below {sticks.failure:.0f}; gap: of the final greedy mean to the optimum.",
        "",
        _metrics_markdown(table, sticks.success),
        "",
        "Medians and interquartile means (IQM, the mean of the middle 50 %):",
        "",
        _robust_markdown(table),
        "",
        "## Failures",
        "",
        *_failures_markdown(table, errors, sticks.failure),
        "",
    ]
    lines += ["## The paper's findings", ""]
    missing = [n for n in paper.CONFIGURATIONS if n not in returns]
    future_work = all(n in returns for n in paper.FUTURE_CONFIGURATIONS)
    if not missing:
        findings = paper.check_findings(returns, greedy_final)
        second = paper.c8_second_reading(returns, greedy_final)
        future = paper.future_findings(returns, greedy_final) if future_work else []
        # One family: every part that enters a verdict in this report.
        judged, n = paper.holm([*findings, second, *future]), len(findings)
        corrected, second_corrected, future_corrected = judged[:n], judged[n], judged[n + 1 :]
        family = sum(len(f.parts) for f in [*findings, second, *future])
        lines += paper.text.findings_markdown(findings, corrected, second, second_corrected, family)
        if future:  # the tally depends on the family: the table's parts alone, beside it
            alone = paper.holm([*findings, second])[:n]
            lines += [
                f"Under the same correction over the table's own "
                f"{family - sum(len(f.parts) for f in future)} parts (the study without the "
                f"future work): {paper.tally_line(alone)}.",
                "",
            ]
            lines += paper.future.future_markdown(
                future, future_corrected, family, returns, table, manifest, sticks, greedy_final
            )
    else:
        lines += paper.text.missing_text(missing)
    if reference:
        lines += reference_markdown(reference)
    notes = out / NOTES
    if notes.is_file():  # the analysis a person wrote about these results, kept verbatim
        lines += [f"## Notes (written by hand in `{NOTES}`, not generated)", ""]
        lines += [notes.read_text().strip(), ""]
    lines += _figures_markdown(out, returns, greedy_final, sticks)
    path = out / "REPORT.md"
    atomic_write_text(path, "\n".join(lines))
    return path


def _what_was_run(returns, table, manifest, env, sticks, seconds) -> list[str]:
    tunings = [t for t in paper.TUNINGS if any(n.startswith(f"{t}_") for n in returns)]
    experiments = _counts(m["experiments"] for m in table.values())
    episodes = _counts(m["windows"].episodes for m in table.values())
    greedy = {m["windows"].greedy_final for m in table.values()}
    w: Windows = max((m["windows"] for m in table.values()), key=lambda w: w.episodes)
    steps = ys.episode_steps(sticks.task)
    future = sum(n in returns for n in paper.FUTURE_CONFIGURATIONS)
    also = f", and {future} of the paper's future work" if future else ""
    lines = [
        f"{len(returns)} configuration{'s' if len(returns) != 1 else ''} "
        f"({' and '.join(tunings)} tuning of Table I{also}) × "
        f"{experiments} experiments × {episodes} episodes on `{env}` (the paper: "
        f"{len(paper.CONFIGURATIONS)} configurations × {paper.EXPERIMENTS} experiments × "
        f"{paper.EPISODES} episodes).  An episode is {seconds:g} s of simulated time "
        f"({steps} steps); a return is the undiscounted sum of its rewards.",
    ]
    if greedy == {True}:
        lines.append(
            f"The last episode of each experiment ({w.episodes}) is greedy (no exploration): "
            f"it is reported on its own; the other {w.learning} are learning episodes."
        )
    elif greedy == {False}:
        lines.append("The experiments have no greedy final episode; every episode learns.")
    else:
        lines.append("Some configurations end with a greedy final episode, others do not.")
    reach = (
        ""
        if sticks.success is None
        else f'; "at {sticks.success:.0f}": the first learning episode at which the mean '
        f"curve of the finished experiments reaches {sticks.success:.0f} (swung up and "
        "balancing)"
    )
    lines += [
        "",
        "Windows (learning episodes only): "
        f"first 50 = {w.describe('first50')}; last 50 = {w.describe('last50')}; "
        f"C5's start = {w.describe('first10')}; final greedy = {w.describe('final')}{reach}.",
    ]
    lines += analysis.overlap_text(w)
    lines += analysis.few_text(min(m["experiments"] for m in table.values()), "configuration")
    lines += ["", *schedule_text(manifest)]
    last = manifest.get("last_run")
    if last:
        lines += [
            "",
            f"The last call of `mlac reproduce` that ran experiments ran {last['experiments']} "
            f"of them in {last['wall_time_s'] / 60:.1f} min with {last['workers']} worker "
            "processes.",
        ]
    return lines


def _statistics_text(sticks: ys.Yardsticks, env: str) -> list[str]:
    lines = [
        f"Every interval is a {analysis.LEVEL * 100:.0f} % bootstrap interval from "
        f"`scipy.stats.bootstrap`, method {analysis.METHOD} (bias-corrected and accelerated), "
        f"{analysis.RESAMPLES:,} resamples, seeded, over the finished experiments "
        "(a diverged experiment is left out of every mean and interval and counted as a "
        "failure).  A difference between two configurations is bootstrapped from both "
        "samples, each resampled on its own (`paired=False`; the future work's F2, whose "
        "configurations share runs by seed, is paired).  Degenerate samples: fewer than "
        "two values give no interval; values all alike give the value itself; where BCa is "
        "undefined the percentile interval is used.",
        "",
        *paper.text.rules_text(sticks.failure, sticks.success),
        "",
    ]
    at_rest = " (100 steps hanging down at rest)" if env == paper.ENV else ""
    n = len(sticks.seeds)
    lines.append(
        "Yardsticks, in the text and in every figure, from the task (`mlac.app.yardsticks`): "
        f"doing nothing (u = 0) scores {sticks.nothing_mean:.1f}{at_rest}; random actions "
        f"(uniform in the action box at every step) score {sticks.random_mean:.1f} (the mean "
        f"over the seeds 0-{n - 1}, one episode each); "
        + (
            f"the optimum, the best achievable return of the task, is J* = "
            f"{sticks.optimum:.1f} (`mlac.app.optimum`); gap = (J* - J) / |J*| × 100 %.  "
            if sticks.optimum is not None
            else "the task's optimum is unknown here (no gap to it is given).  "
        )
        + f"The failure level, {sticks.failure:.0f}, is {sticks.rule}."
    )
    return lines


def _metrics_markdown(table: dict[str, dict], reach: float | None) -> str:
    at = "n/a" if reach is None else f"{reach:.0f}"
    rows = [
        "| configuration | n | failures (diverged) | first 50: mean | last 50: mean "
        f"| final greedy: mean | gap to optimum | mean curve at {at} |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, m in table.items():
        gap = m["final_gap_percent"]
        gap_text = "n/a" if gap is None else _percent(gap)
        reached = "n/a" if reach is None else (m["episode_at_level"] or "never")
        rows.append(
            f"| {name} | {m['finished']} of {m['experiments']} | {m['failures'].count} "
            f"({m['diverged']}) | {m['first50_mean']} | {m['last50_mean']} | "
            f"{m['final_mean'] or 'n/a'} | {gap_text} | {reached} |"
        )
    return "\n".join(rows)


def _percent(e: analysis.Estimate) -> str:
    if not e.has_interval:
        return f"{e.value:.1f} %"
    return f"{e.value:.1f} % [{e.low:.1f}, {e.high:.1f}]"


def _robust_markdown(table: dict[str, dict]) -> str:
    rows = [
        "| configuration | first 50: median | first 50: IQM | last 50: median | last 50: IQM "
        "| final: median | final: IQM |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, m in table.items():
        cells = [m[f"{w}_{s}"] for w in analysis.METRIC_WINDOWS for s in ("median", "iqm")]
        rows.append(f"| {name} | " + " | ".join(str(c or "n/a") for c in cells) + " |")
    return "\n".join(rows)


def _failures_markdown(table, errors, level: float) -> list[str]:
    lines = []
    for name, m in table.items():
        f: analysis.Failures = m["failures"]
        reasons = {int(k): v for k, v in ((errors or {}).get(name) or {}).items()}
        diverged = sorted(set(f.diverged) | set(reasons))
        if not diverged and not f.below:
            continue
        parts = []
        if diverged:
            parts.append(
                "diverged: "
                + "; ".join(f"seed {s} ({reasons.get(s, 'stopped early')})" for s in diverged)
            )
        if f.below:
            parts.append(
                f"last-50 mean below {level:.0f}: seed{'s' if len(f.below) > 1 else ''} "
                + ", ".join(map(str, f.below))
            )
        lines.append(f"- {name}: {f.count} of {f.experiments} — " + "; ".join(parts) + ".")
    return lines or ["No experiment diverged or ended below the failure level."]


def _figures_markdown(out: Path, returns, greedy_final, sticks: ys.Yardsticks) -> list[str]:
    shown = [k for k in paper.FIGURES if (out / f"{k}.png").is_file()]
    if not shown:
        return []
    greedy = any(_greedy(greedy_final, n) for n in returns)
    lines_text = [
        f"doing nothing (dotted, {sticks.nothing_mean:.1f})",
        f"random actions (dash-dotted, {sticks.random_mean:.1f})",
    ]
    if sticks.optimum is not None:
        lines_text.append(f"the optimum (black, long dashes, {sticks.optimum:.1f})")
    lines = [
        "## Figures",
        "",
        "Learning curves of the learning episodes: the mean over the finished experiments "
        "with its 95 % percentile-bootstrap band (`scipy.stats.bootstrap`, "
        f"{analysis.RESAMPLES:,} resamples). "
        + (
            "The greedy final episode is not part of the curve: it is drawn on its own in "
            "the narrow panel at the right (not in the zoom on the first 50 episodes), the "
            "mean with its 95 % bootstrap interval. "
            if greedy
            else ""
        )
        + f"The yardsticks, each in a line style of its own: {', '.join(lines_text[:-1])} and "
        f"{lines_text[-1]}; the legend names a yardstick that lies outside a zoomed figure's "
        "range.",
        "",
    ]
    for k in shown:
        tuning, shows = paper.FIGURES[k]
        what = {"all": "all episodes", "first50": "first 50", "last50": "last 50"}[shows]
        lines += [f"{k}: {paper.TUNING_TEXT[tuning]}, {what}.", "", f"![{k}]({k}.png)", ""]
    return lines
