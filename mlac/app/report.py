"""The study's figures (the paper's Figs. 1-2), metrics.csv and REPORT.md."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from mlac.app import analysis
from mlac.app.analysis import EPISODE_MINUTES, FAIL_LEVEL, MUCH, RULES, SWUNG_UP, Windows
from mlac.app.plots import DO_NOTHING_RETURN, learning_curve
from mlac.app.results import atomic_write_text

COLOURS = {"sac": "tab:blue", "mlac": "tab:red", "rmac": "tab:green"}
LINES = {"llr": "-", "rbf": "--"}
TUNING_TEXT = {
    "quick": "tuned for quick initial learning",
    "best": "tuned for best final performance",
}
FIGURES = {
    # name: (tuning, what it shows: "all", "first50" or "last50")
    "fig1a": ("quick", "all"),
    "fig1b": ("quick", "first50"),
    "fig2a": ("best", "all"),
    "fig2b": ("best", "last50"),
}
PAPER_EXPERIMENTS, PAPER_EPISODES = 30, 600
#: The schedule fields of a run's configuration that the authors'-code comparison needs to
#: match the library's defaults: field -> (algorithms it exists for, its value in a
#: configuration saved before it was an option).
SCHEDULE_FIELDS = {
    "greedy_learning": (("sac", "mlac", "rmac"), "models"),
    "exploration_steps": (("rmac",), "aligned"),
}
REFERENCE_EPISODES = (50, 200)  # the authors' per-episode numbers


def _label(name: str) -> str:
    _, algo, approx = name.split("_")
    return f"{algo.upper()}-{approx.upper()}"


def _greedy(greedy_final: bool | Mapping[str, bool], name: str) -> bool:
    if isinstance(greedy_final, Mapping):
        return bool(greedy_final.get(name, True))
    return bool(greedy_final)


def yardsticks(optimum: float | None) -> dict[str, float]:
    """The figures' yardsticks: doing nothing and, where known, the optimum."""
    found = {f"doing nothing ({DO_NOTHING_RETURN})": DO_NOTHING_RETURN}
    if optimum is not None:
        found[f"optimum ({optimum:.1f})"] = optimum
    return found


def figures(
    returns: dict[str, np.ndarray],
    out: Path,
    yardsticks: dict[str, float],
    greedy_final: bool | Mapping[str, bool] = True,
) -> list[Path]:
    """Writes the figures of the tunings the study's returns hold; deletes a figure of a
    tuning they do not hold (a stale one of an earlier study).  Curves: the learning
    episodes of the finished experiments; the greedy final episode as a marker of its own."""
    out = Path(out)
    paths = []
    for fig, (tuning, shows) in FIGURES.items():
        names = [n for n in returns if n.startswith(f"{tuning}_")]
        target = out / f"{fig}.png"
        if not names:
            target.unlink(missing_ok=True)
            continue
        curves, finals, spans = {}, {}, []
        for n in names:
            r = np.atleast_2d(returns[n])
            g = _greedy(greedy_final, n)
            curves[_label(n)] = analysis.learning_curves(r, g)
            if g and shows != "first50":
                finals[_label(n)] = analysis.window(r[analysis.finished(r)], "final", True)
            spans.append(analysis.windows(r.shape[1], g))
        w = max(spans, key=lambda s: s.episodes)
        if shows == "all":
            xlim, part = None, "learning curves"
        else:
            span = w.span(shows) or (1, 1)
            xlim = ((span[0] - 1) * EPISODE_MINUTES, span[1] * EPISODE_MINUTES)
            first_or_last = "first" if shows == "first50" else "last"
            part = f"{first_or_last} {span[1] - span[0] + 1} learning episodes"
        styles = {
            label: {"color": COLOURS[label.split("-")[0].lower()], "ls": LINES[label[-3:].lower()]}
            for label in curves
        }
        title = f"{fig[3:]}: {TUNING_TEXT[tuning]}, {part}"
        paths.append(
            learning_curve(
                curves,
                target,
                title=f"Fig. {title}",
                x_scale=EPISODE_MINUTES,
                x_label="simulated time (minutes)",
                yardsticks=yardsticks,
                styles=styles,
                xlim=xlim,
                finals=finals,
            )
        )
    return paths


def _optimum(env: str | None) -> float | None:
    return None if env is None else analysis.task_optimum(env)


def metrics_table(
    returns: dict[str, np.ndarray],
    errors: Mapping[str, Mapping[int, str]] | None = None,
    greedy_final: bool | Mapping[str, bool] = True,
    env: str | None = "pendulum/swingup",
    optimum: float | None = None,
) -> tuple[str, dict[str, dict]]:
    """metrics.csv text and the metrics per configuration (``analysis.metrics``).

    ``errors``: name -> seed -> why it diverged (listed in the "diverged_seeds" column).
    ``optimum``: the task's best return; None: looked up for ``env``
    (``analysis.task_optimum``).
    """
    if optimum is None:
        optimum = _optimum(env)
    table = {
        name: analysis.metrics(r, _greedy(greedy_final, name), optimum)
        for name, r in returns.items()
    }
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    header = None
    for name, m in table.items():
        record = analysis.metrics_record(m)
        record["diverged_seeds"] = _diverged_text(m["failures"], (errors or {}).get(name))
        record[f"below_{FAIL_LEVEL:.0f}_seeds"] = " ".join(map(str, m["failures"].below))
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


def _env_from_manifest(data: dict, returns: dict) -> str:
    for n in returns:
        config = data.get("configs", {}).get(n, {}).get("config", {})
        if "env" in config:
            return config["env"]
        if "domain" in config:
            return f"{config['domain']}/{config.get('task', 'swingup')}"
    return "pendulum/swingup"


def _study_optimum(data: dict, returns: dict, env: str) -> float | None:
    """The optimum where every configuration of the study runs the task as it was computed
    for (``analysis.optimum_of``), else None."""
    configs = [data.get("configs", {}).get(n, {}).get("config", {}) for n in returns] or [{}]
    found = {
        analysis.optimum_of(
            env, c.get("task_kwargs"), c.get("environment_kwargs"), c.get("action_repeat", 1)
        )
        for c in configs
    }
    return found.pop() if len(found) == 1 else None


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
    under a heading that says so.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _study_manifest(out)
    if greedy_final is None:
        greedy_final = _greedy_from_manifest(manifest, returns)
    env = _env_from_manifest(manifest, returns)
    optimum = _study_optimum(manifest, returns, env)
    sticks = yardsticks(optimum)
    figures(returns, out, sticks, greedy_final)
    text, table = metrics_table(returns, errors, greedy_final, env, optimum)
    atomic_write_text(out / "metrics.csv", text)
    lines = [
        "# Reproduction of Grondman, Buşoniu and Babuška (CDC 2012)",
        "",
        "Generated by `mlac reproduce`; do not edit.",
        "",
        "## What this study holds",
        "",
        *_what_was_run(returns, table, manifest, env),
        "",
        "## How it is measured",
        "",
        *_statistics_text(optimum),
        "",
        "## Metrics",
        "",
        "Over the finished experiments (n); failures: diverged plus finished ones whose last-50 "
        f"mean is below {FAIL_LEVEL:.0f}; gap: of the final greedy mean to the optimum.",
        "",
        _metrics_markdown(table),
        "",
        "Medians and interquartile means (IQM, the mean of the middle 50 %):",
        "",
        _robust_markdown(table),
        "",
        "## Failures",
        "",
        *_failures_markdown(table, errors),
        "",
    ]
    lines += ["## The paper's findings", ""]
    missing = [n for n in analysis.CONFIGURATIONS if n not in returns]
    if not missing:
        findings = analysis.check_findings(returns, greedy_final)
        lines += _findings_markdown(findings)
    else:
        lines += [
            "The findings C1-C8 need both tunings' six configurations; this study lacks "
            f"{', '.join(missing)}.",
            "",
        ]
    if reference:
        lines += _reference_markdown(reference)
    notes = out / NOTES
    if notes.is_file():  # the analysis a person wrote about these results, kept verbatim
        lines += [f"## Notes (written by hand in `{NOTES}`, not generated)", ""]
        lines += [notes.read_text().strip(), ""]
    lines += _figures_markdown(out, returns, greedy_final, optimum)
    path = out / "REPORT.md"
    atomic_write_text(path, "\n".join(lines))
    return path


_GREEDY_LEARNING = {
    "code": "what the authors' code learns (SAC: critic and actor; MLAC: all but the actor; "
    "RMAC: nothing)",
    "all": "everything, as in a learning episode",
    "models": "the critic and the process model, not the actor or the reference model",
    "none": "nothing",
}


def _schedule_text(manifest: dict) -> list[str]:
    """The exploration schedule and the greedy episode's learning rule the study ran under."""
    configs = [c.get("config", {}) for c in manifest.get("configs", {}).values()]
    agents = [c.get("agent", {}) for c in configs]
    if not agents or not all("exploration" in a for a in agents):
        return []

    def one(values: set) -> str:
        return str(next(iter(values))) if len(values) == 1 else "(differs by configuration)"

    interval = one({a["exploration"]["interval"] for a in agents})
    sigma = one({a["exploration"]["sigma"] for a in agents})
    rmac = {_schedule_value(c, "exploration_steps") for c in configs if c.get("algo") == "rmac"}
    rmac_text = {
        "code": "the authors' RMAC schedule, the step after each (1, 4, ... at interval 3), and "
        "u_0 only in the first episode",
        "aligned": "the same steps as SAC and MLAC",
    }.get(one(rmac), "differs by configuration")
    learning = {_schedule_value(c, "greedy_learning") for c in configs}
    greedy = _GREEDY_LEARNING.get(one(learning), "differs by configuration")
    return [
        f"Schedule: a fresh exploration draw N(0, {sigma}²) every {interval} step(s) of a "
        f"learning episode, zero in between (SAC and MLAC: from step 0; RMAC: {rmac_text}); "
        f"in the greedy final episode learns {greedy}."
    ]


def _what_was_run(returns, table, manifest, env) -> list[str]:
    tunings = [t for t in ("quick", "best") if any(n.startswith(f"{t}_") for n in returns)]
    experiments = _counts(m["experiments"] for m in table.values())
    episodes = _counts(m["windows"].episodes for m in table.values())
    greedy = {m["windows"].greedy_final for m in table.values()}
    w: Windows = max((m["windows"] for m in table.values()), key=lambda w: w.episodes)
    lines = [
        f"{len(returns)} configuration{'s' if len(returns) != 1 else ''} "
        f"({' and '.join(tunings)} tuning of Table I) × "
        f"{experiments} experiments × {episodes} episodes on `{env}` (the paper: 12 "
        f"configurations × {PAPER_EXPERIMENTS} experiments × {PAPER_EPISODES} episodes).  "
        "An episode is 3 s of simulated time (100 steps); a return is the undiscounted sum "
        "of its rewards.",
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
    lines += [
        "",
        "Windows (learning episodes only): "
        f"first 50 = {w.describe('first50')}; last 50 = {w.describe('last50')}; "
        f"C5's start = {w.describe('first10')}; final greedy = {w.describe('final')}; "
        f'"at {SWUNG_UP:.0f}": the first learning episode at which the mean curve of the '
        f"finished experiments reaches {SWUNG_UP:.0f} (swung up and balancing).",
    ]
    if w.short:
        lines.append(
            f"This study has only {w.learning} learning episodes, fewer than the "
            f"{2 * analysis.WINDOW} that two separate 50-episode windows need: "
            + (
                "the windows shrink to the episodes that exist (first 50 and last 50 are "
                "the same episodes)."
                if w.learning <= analysis.WINDOW
                else "the first and the last 50 overlap."
            )
        )
    lines += ["", *_schedule_text(manifest)]
    last = manifest.get("last_run")
    if last:
        lines += [
            "",
            f"The last call of `mlac reproduce` that ran experiments ran {last['experiments']} "
            f"of them in {last['wall_time_s'] / 60:.1f} min with {last['workers']} worker "
            "processes.",
        ]
    return lines


def _statistics_text(optimum: float | None) -> list[str]:
    lines = [
        f"Every interval is a {analysis.LEVEL * 100:.0f} % bootstrap interval from "
        f"`scipy.stats.bootstrap`, method {analysis.METHOD} (bias-corrected and accelerated), "
        f"{analysis.RESAMPLES:,} resamples, seeded, over the finished experiments "
        "(a diverged experiment is left out of every mean and interval and counted as a "
        "failure).  A difference between two configurations is bootstrapped from both "
        "samples, each resampled on its own (`paired=False`).  Degenerate samples: fewer than "
        "two values give no interval; values all alike give the value itself; where BCa is "
        "undefined the percentile interval is used.",
        "",
        f"Thresholds: MUCH = {MUCH:.0f} (return units); failure: a last-50 mean below "
        f"{FAIL_LEVEL:.0f}; swung up: {SWUNG_UP:.0f}.  Each part of a finding is the "
        "difference of means A - B with its interval, judged by its rule, never by the "
        "point estimate:",
        "",
    ]
    lines += [f'- "{rule}": {text}.' for rule, (_, text) in RULES.items()]
    lines += [
        "",
        "A finding holds if all its parts hold, is contradicted if any part is contradicted, "
        "and is otherwise not confirmed.",
        "",
        f"Yardsticks, in the text and in every figure: doing nothing (u = 0) scores "
        f"{DO_NOTHING_RETURN} (100 steps hanging down at rest); "
        + (
            f"the optimum, the best achievable return of the task, is J* = {optimum:.1f} "
            "(`mlac.app.optimum`); gap = (J* - J) / |J*| × 100 %."
            if optimum is not None
            else "the task's optimum is unknown here (no gap to it is given)."
        ),
    ]
    return lines


def _metrics_markdown(table: dict[str, dict]) -> str:
    rows = [
        "| configuration | n | failures (diverged) | first 50: mean | last 50: mean "
        f"| final greedy: mean | gap to optimum | mean curve at {SWUNG_UP:.0f} |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, m in table.items():
        gap = m["final_gap_percent"]
        gap_text = "n/a" if gap is None else _percent(gap)
        rows.append(
            f"| {name} | {m['finished']} of {m['experiments']} | {m['failures'].count} "
            f"({m['diverged']}) | {m['first50_mean']} | {m['last50_mean']} | "
            f"{m['final_mean'] or 'n/a'} | {gap_text} | {m['episode_at_-1000'] or 'never'} |"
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


def _failures_markdown(table, errors) -> list[str]:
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
                f"last-50 mean below {FAIL_LEVEL:.0f}: seed{'s' if len(f.below) > 1 else ''} "
                + ", ".join(map(str, f.below))
            )
        lines.append(f"- {name}: {f.count} of {f.experiments} — " + "; ".join(parts) + ".")
    return lines or ["No experiment diverged or ended below the failure level."]


def _findings_markdown(findings: list[analysis.Finding]) -> list[str]:
    lines = [
        f"**{analysis.tally_line(findings)}.**",
        "",
        "| | finding | verdict | part (A - B) | rule | measured: difference of means "
        "[95 % CI] | part |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in findings:
        mark = f"**{f.verdict}**" if f.verdict != analysis.HOLDS else f.verdict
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


def _display(folder: Path) -> str:
    """A folder's name as the report prints it: relative to the working directory (the
    repository's root when run there), never a path outside it."""
    try:
        shown = Path(os.path.relpath(folder.resolve(), Path.cwd())).as_posix()
    except ValueError:  # another drive
        return folder.name
    return folder.name if shown.startswith("..") else shown


def _reference_markdown(reference: dict[str, dict]) -> list[str]:
    folder = next(iter(reference.values())).get("folder", "runs/libacrl")
    lines = [
        "## Against the authors' code",
        "",
        f"Our runs of the authors' example configurations (`{folder}/<name>/config.json`, "
        "run by `mlac train`) against the numbers their code gave for the same "
        f"configurations (`{folder}/reference.json`).  A row is comparable only where our "
        "run's schedule (what learns in the greedy final episode, RMAC's exploration steps) "
        "is the library's current default and the run has the episodes compared; else it "
        "is marked not comparable, with why.",
        "",
        "| configuration | our run: schedule | runs | final episode, ours [95 % CI] "
        "| authors' code | ep. 50 ours | ep. 50 authors | ep. 200 ours | ep. 200 authors |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in reference.items():
        authors = (r["paper_final"], r["paper_ep50"], r["paper_ep200"])
        if r.get("comparable") is None:
            ours = (str(r["final"]), f"{r['ep50']:.0f}", f"{r['ep200']:.0f}")
        else:
            ours = (f"not comparable ({r['comparable']})", "—", "—")
        lines.append(
            f"| {name} | {r.get('schedule', '')} | {r['runs']} | {ours[0]} | {authors[0]} | "
            f"{ours[1]} | {authors[1]} | {ours[2]} | {authors[2]} |"
        )
    return [*lines, ""]


def _figures_markdown(out: Path, returns, greedy_final, optimum) -> list[str]:
    shown = [k for k in FIGURES if (out / f"{k}.png").is_file()]
    if not shown:
        return []
    greedy = any(_greedy(greedy_final, n) for n in returns)
    sticks = f"doing nothing ({DO_NOTHING_RETURN})" + (
        f" and the optimum ({optimum:.1f})" if optimum is not None else ""
    )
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
        + f"Dotted lines: the yardsticks {sticks}; the legend names a yardstick that lies "
        "outside a zoomed figure's range.",
        "",
    ]
    for k in shown:
        tuning, shows = FIGURES[k]
        what = {"all": "all episodes", "first50": "first 50", "last50": "last 50"}[shows]
        lines += [f"{k}: {TUNING_TEXT[tuning]}, {what}.", "", f"![{k}]({k}.png)", ""]
    return lines


def _library_default(algo: str, field: str, fallback: str = "code") -> str:
    try:
        from mlac import config as cfg

        return getattr(cfg.preset(algo, "llr").agent, field, fallback)
    except Exception:  # a preset that cannot be built: the documented default
        return fallback


def _schedule_value(config: dict, field: str) -> str:
    """A schedule field of a saved configuration; absent, the rule it ran under before the
    field was an option (``SCHEDULE_FIELDS``)."""
    return config.get("agent", {}).get(field, SCHEDULE_FIELDS[field][1])


def _schedule(config: dict) -> tuple[str, str | None]:
    """A run's schedule as text, and why it is not comparable (None: it is)."""
    algo = config.get("algo", "sac")
    agent = config.get("agent", {})
    text, why = [], []
    for field, (algos, _) in SCHEDULE_FIELDS.items():
        if algo not in algos:
            continue
        value = _schedule_value(config, field)
        default = _library_default(algo, field)
        text.append(f'{field} "{value}"' + ("" if field in agent else " (saved before the option)"))
        if value != default:
            why.append(f'{field} "{value}", the library\'s default is "{default}"')
    exploration = agent.get("exploration", {})
    text.append(
        f"{config.get('episodes', '?')} episodes, exploration every "
        f"{exploration.get('interval', '?')} steps, "
        + ("greedy final episode" if agent.get("greedy_final_episode", True) else "no greedy final")
    )
    return ", ".join(text), ("; ".join(why) or None)


def load_reference_runs(folder: Path) -> dict[str, dict]:
    """Summaries of ``<folder>/<name>/returns.csv`` runs (our runs of the authors' example
    configurations, ``config.json`` beside) next to the numbers the authors' code gave for
    the same configurations (``<folder>/reference.json``).

    Each row holds "runs", "final" (``Estimate`` of the final episode over the finished
    runs), "ep50", "ep200", the authors' "paper_final", "paper_ep50", "paper_ep200",
    "schedule" (text), "comparable" (None, or why the run is not comparable: a schedule
    other than the library's defaults, or too few episodes) and "folder".
    """
    folder = Path(folder)
    paper = (
        json.loads((folder / "reference.json").read_text())
        if (folder / "reference.json").is_file()
        else {}
    )
    found = {}
    for name, numbers in paper.items():
        csv_path = folder / name / "returns.csv"
        if not csv_path.is_file():
            continue
        config_path = folder / name / "config.json"
        config = (
            json.loads(config_path.read_text()).get("config", {}) if config_path.is_file() else {}
        )
        with open(csv_path) as f:
            rows = list(csv.DictReader(f))
        seeds = sorted({int(r["seed"]) for r in rows})
        per_seed = [[float(x["return"]) for x in rows if int(x["seed"]) == s] for s in seeds]
        episodes = int(config.get("episodes", max(map(len, per_seed))))
        r = np.full((len(seeds), episodes), np.nan)
        for i, values in enumerate(per_seed):
            r[i, : min(len(values), episodes)] = values[:episodes]
        done = r[analysis.finished(r)]
        schedule, why = (
            _schedule(config) if config else ("unknown (no config.json)", "no config.json")
        )
        if episodes < max(REFERENCE_EPISODES):
            why = f"{episodes} episodes, fewer than the {max(REFERENCE_EPISODES)} compared"
        found[name] = {
            "runs": f"{done.shape[0]} of {len(seeds)}"
            if done.shape[0] < len(seeds)
            else len(seeds),
            "final": analysis.estimate(done[:, -1]) if episodes else None,
            "ep50": done[:, 49].mean() if episodes >= 50 and done.size else float("nan"),
            "ep200": done[:, 199].mean() if episodes >= 200 and done.size else float("nan"),
            "paper_final": numbers["final"],
            "paper_ep50": numbers["ep50"],
            "paper_ep200": numbers["ep200"],
            "schedule": schedule,
            "comparable": why,
            "folder": _display(folder),
        }
    return found
