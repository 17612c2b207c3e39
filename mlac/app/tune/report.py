"""``mlac tune``'s report: ``tuning.md`` (the best trials with their intervals, the
confirmation on fresh seeds, the history, the parameters' importances), ``best.toml`` for
``mlac train --config``, and Optuna's matplotlib plots (``history.png``,
``importances.png``, ``slices.png``)."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from mlac import toml
from mlac.app import stats
from mlac.app.results import atomic_write_text
from mlac.app.tune.search import MANIFEST, Confirmation, Result
from mlac.app.tune.space import Space

#: Trials listed in ``tuning.md``.
LISTED = 10


def _interval(samples, statistic=stats.mean) -> str:
    value, ci = stats.bootstrap_interval(np.asarray(samples, np.float64), statistic)
    if not math.isfinite(ci.low):
        return f"{value:.1f}"
    return f"{value:.1f} [{ci.low:.1f}, {ci.high:.1f}]"


def _value(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v)


def _values(params: dict) -> str:
    return ", ".join(f"{k} = {_value(v)}" for k, v in params.items())


def importances(study) -> dict[str, float]:
    """fANOVA importances of the parameters (seeded), or {} when too few trials finished."""
    import optuna

    evaluator = optuna.importance.FanovaImportanceEvaluator(seed=0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return dict(optuna.importance.get_param_importances(study, evaluator=evaluator))
    except (RuntimeError, ValueError, ZeroDivisionError):
        return {}


def plots(study, out: Path) -> list[Path]:
    """Optuna's history, importance and slice plots as PNG files."""
    import matplotlib
    import optuna

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as views

    evaluator = optuna.importance.FanovaImportanceEvaluator(seed=0)
    made = []
    for name, draw in (
        ("history", lambda: views.plot_optimization_history(study)),
        ("importances", lambda: views.plot_param_importances(study, evaluator=evaluator)),
        ("slices", lambda: views.plot_slice(study)),
    ):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # Optuna's ExperimentalWarning
                axes = draw()
        except (RuntimeError, ValueError, ZeroDivisionError):
            continue
        figure = np.asarray(axes).flat[0].figure if isinstance(axes, np.ndarray) else axes.figure
        path = out / f"{name}.png"
        figure.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(figure)
        made.append(path)
    return made


def write_report(result: Result, out: str | Path, command: str = "mlac tune") -> Path:
    """Writes ``tuning.md``, ``best.toml`` and the plots of a tuning; returns the report."""
    from optuna.trial import TrialState

    out = Path(out)
    manifest = json.loads((out / MANIFEST).read_text())
    study = result.study
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    pruned = [t for t in trials if t.state == TrialState.PRUNED]
    failed = [t for t in trials if t.state == TrialState.FAIL]
    experiments = manifest["experiments"]
    lines = [
        f"# Tuning: {manifest['label']}",
        "",
        f"Command: `{command}`",
        "",
        f"- Criterion: `{manifest['criterion']}`, the mean over {experiments} experiment(s) per "
        f"trial (seeds 0-{experiments - 1}); a diverged experiment counts as the task's failure "
        f"level.",
        f"- Sampler: `{manifest['sampler']}` (seed {manifest['seed']}); pruning: "
        f"{'median pruner' if manifest['prune'] else 'off'}.",
        f"- Trials: {len(complete)} finished, {len(pruned)} pruned, {len(failed)} failed "
        f"(stopped runs, asked again); study `{manifest['study']}` in `{manifest['storage']}`.",
        f"- Experiments run: {sum(r['experiments'] for r in manifest.get('runs', []))} in "
        f"{sum(r['wall_time_s'] for r in manifest.get('runs', [])) / 60:.1f} min over "
        f"{len(manifest.get('runs', []))} call(s)"
        + (
            f" ({stopped} stopped before the end)."
            if (stopped := sum(bool(r.get("stopped")) for r in manifest.get("runs", [])))
            else "."
        ),
        "",
    ]
    confirmation = result.confirmation
    if confirmation is not None:
        lines += _confirmation(confirmation, manifest)
    ranked = sorted(complete, key=lambda t: -t.value)[:LISTED]
    lines += [
        f"## The best trials (of {len(complete)}), on the search's seeds",
        "",
        "Values are means over the trial's experiments with 95 % bootstrap intervals; the best "
        "of many trials is biased upwards on the seeds it was chosen on (the confirmation "
        "above is not).",
        "",
        "| trial | value | values |",
        "|---:|---:|---|",
    ]
    for t in ranked:
        start = " (start)" if t.user_attrs.get("start") else ""
        lines.append(
            f"| {t.number}{start} | {_interval(t.user_attrs.get('values', [t.value]))} | "
            f"{_values(t.params)} |"
        )
    found = importances(study)
    if found:
        lines += ["", "## Importances (fANOVA)", "", "| parameter | importance |", "|---|---:|"]
        lines += [f"| {k} | {v:.3f} |" for k, v in found.items()]
    lines += ["", "## History", "", "| trial | state | value | best so far |"]
    lines.append("|---:|---|---:|---:|")
    best = -math.inf
    for t in trials:
        if t.state == TrialState.COMPLETE:
            best = max(best, t.value)
        value = f"{t.value:.1f}" if t.value is not None else "-"
        shown = f"{best:.1f}" if math.isfinite(best) else "-"
        lines.append(f"| {t.number} | {t.state.name.lower()} | {value} | {shown} |")
    made = plots(study, out)
    if made:
        lines += ["", "Figures: " + ", ".join(f"`{p.name}`" for p in made) + "."]
    if complete:
        _write_best(out, manifest, study.best_trial, result)
        lines += ["", f"`best.toml`: the best trial's configuration, for "
                      f"`mlac train --config {out / 'best.toml'}` with the same --algo and "
                      f"--approx."]  # fmt: skip
    path = out / "tuning.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def verdict(c: Confirmation) -> str:
    """What the confirmation says of the best trial against the start: by the 95 % interval
    of their paired difference in the criterion over the fresh seeds."""
    _, ci = stats.bootstrap_interval(np.asarray(c.best - c.start, np.float64))
    if not (math.isfinite(ci.low) and math.isfinite(ci.high)):
        return "too few fresh seeds for an interval (--confirm 2 or more): no verdict"
    if ci.low > 0:
        return "the best trial improves on the starting configuration: use best.toml"
    if ci.high < 0:
        return "the best trial is worse than the starting configuration: keep the start"
    return (
        "the interval of the difference includes 0: the confirmation shows no improvement "
        "over the starting configuration"
    )


def _confirmation(c: Confirmation, manifest: dict) -> list[str]:
    difference = c.best - c.start
    final_difference = c.best_final - c.start_final
    seeds = f"{c.seeds[0]}-{c.seeds[-1]}"
    return [
        f"## Confirmed on {len(c.seeds)} fresh seeds ({seeds}): quote these",
        "",
        f"The best trial (#{c.trial}: {_values(c.values)}) and the starting configuration, "
        f"each on the same {len(c.seeds)} seeds, none of them searched on; differences are "
        f"paired by seed. Means with 95 % bootstrap intervals, medians beside them.",
        "",
        "| | search value | confirmed mean | median | final greedy return |",
        "|---|---:|---:|---:|---:|",
        f"| best trial | {c.search_value:.1f} | {_interval(c.best)} | "
        f"{float(np.median(c.best)):.1f} | {_interval(c.best_final)} |",
        f"| starting configuration | - | {_interval(c.start)} | "
        f"{float(np.median(c.start)):.1f} | {_interval(c.start_final)} |",
        f"| best - start (paired) | - | {_interval(difference)} | "
        f"{float(np.median(difference)):.1f} | {_interval(final_difference)} |",
        "",
        *(
            [
                f"Greedy final episodes that hold ({c.hold}): best trial {sum(c.best_holds)} of "
                f"{len(c.seeds)}, starting configuration {sum(c.start_holds)} of {len(c.seeds)}.",
                "",
            ]
            if c.hold
            else []
        ),
        f"The search value ({c.search_value:.1f}, `{manifest['criterion']}` on seeds "
        f"0-{manifest['experiments'] - 1}) is the maximum over the trials and so biased "
        f"upwards; the confirmed values are what a reader may quote.",
        "",
        f"Verdict on the fresh seeds: {verdict(c)}.",
        "",
    ]


def _write_best(out: Path, manifest: dict, best, result: Result) -> None:
    confirmation = result.confirmation
    values = dict(manifest.get("overrides", {})) | _trial_values(manifest, best.params)
    header = [
        f"mlac tune: the best trial (#{best.number}) of {manifest['label']}",
        f"search value {best.value:.1f} ({manifest['criterion']}, seeds 0-"
        f"{manifest['experiments'] - 1})",
    ]
    if confirmation is not None:
        header.append(
            f"confirmed on {len(confirmation.seeds)} fresh seeds: "
            f"{_interval(confirmation.best)} (start {_interval(confirmation.start)})"
        )
        header.append(verdict(confirmation))
    atomic_write_text(out / "best.toml", toml.dumps(values, header))


def _trial_values(manifest: dict, params: dict) -> dict:
    """A trial's Optuna parameters as dotted field -> value (list fields gathered, held
    components and tied fields filled in)."""
    return Space.from_json(manifest["space"]).values(params)
