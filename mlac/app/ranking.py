"""What a sweep found: its points ranked by the paper's criteria with 95 % intervals, the best
point of each criterion as a TOML file for ``mlac train --config``, heat-maps over two grid
parameters, and the sensitivity table and plot."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac import registry, toml
from mlac.app import analysis as an
from mlac.app import yardsticks as ys
from mlac.app.results import atomic_write_text
from mlac.app.sweep import CRITERIA, Point, SweepResult, base_config

#: What each criterion means, in words.
CRITERION_TEXT = {
    "first50": "mean return of the first 50 learning episodes",
    "last50": "mean return of the last 50 learning episodes",
    "final": "return of the greedy final episode",
}
_WINDOWS = (*CRITERIA, "final")


@dataclass
class Scores:
    """One point's criteria over its experiments.

    Attributes:
      point: The point.
      n: Experiments.
      estimates: Window ("first50", "last50", "final") -> mean with its 95 % interval.
      medians: Window -> median over experiments.
      samples: Window -> per-experiment values (NaN for a diverged experiment).
      failures: Who failed (diverged, or last-50 mean below the task's failure level).
      versus_base: Window -> mean(point) - mean(base) with its interval (None for the base,
        or where the sweep has no base point).
      yardsticks: The point's task's yardsticks on its seeds (``mlac.app.yardsticks``).
    """

    point: Point
    n: int
    estimates: dict[str, an.Estimate]
    medians: dict[str, float]
    samples: dict[str, np.ndarray]
    failures: an.Failures
    versus_base: dict[str, an.Estimate] | None = None
    yardsticks: ys.Yardsticks | None = None


def scores(result: SweepResult) -> list[Scores]:
    """Every complete point's scores, in the sweep's order."""
    greedy = {p.name: c.agent.greedy_final_episode for p, c in result.points}
    base = base_point(result)
    found = []
    for point, config in result.points:
        if point.name not in result.returns:
            continue
        rows = result.returns[point.name]
        sticks = ys.measure(config, range(rows.shape[0]))  # the seeds 0..n-1 of the point
        samples = {w: an.window(rows, w, greedy[point.name]) for w in _WINDOWS}
        estimates = {w: an.estimate(samples[w]) for w in _WINDOWS}
        medians = {
            w: float(np.median(s[np.isfinite(s)])) if np.isfinite(s).any() else float("nan")
            for w, s in samples.items()
        }
        failures = an.failures(rows, sticks.failure, greedy[point.name])
        found.append(
            Scores(point, rows.shape[0], estimates, medians, samples, failures, yardsticks=sticks)
        )
    by_name = {s.point.name: s for s in found}
    if base is not None and base.name in by_name:
        reference = by_name[base.name]
        for s in found:
            if s.point.name != base.name:
                s.versus_base = {w: _versus(s.samples[w], reference.samples[w]) for w in _WINDOWS}
    return found


def _versus(point: np.ndarray, base: np.ndarray) -> an.Estimate:
    """Δ of a point from the base: paired by seed where both ran the same seeds 0..n-1 (a
    sweep's points do), over the seeds both finished; unpaired where their counts differ."""
    if point.shape == base.shape:
        return an.paired_difference(point, base)
    return an.difference(point, base)


def base_point(result: SweepResult) -> Point | None:
    """The point that is the sweep's base configuration: the sensitivity's base, or the grid
    point whose values all equal the base's (Table I's values, when the grid holds them)."""
    if result.sweep.kind == "sensitivity":
        return result.points[0][0]
    if not result.points:
        return None
    base = base_config(result.sweep, result.points[0][1].episodes)
    for point, _ in result.points:
        if all(_plain(cfg.get_field(base, k)) == _plain(v) for k, v in point.values.items()):
            return point
    return None


def _plain(value: object) -> object:
    """A value as JSON has it (a tuple of the configuration and a list of the file alike)."""
    return json.loads(json.dumps(value))


def _ranked(found: list[Scores], criterion: str) -> list[Scores]:
    """The points by the criterion's mean, highest first; the points where some experiment
    diverged after all others (their means are over the survivors only)."""

    def key(s: Scores) -> tuple[bool, float]:
        v = s.estimates[criterion].value
        return bool(s.failures.diverged), -v if np.isfinite(v) else np.inf

    return sorted(found, key=key)


def _label(sweep) -> str:
    """E.g. "MLAC-LLR": the sweep's algorithm and approximator by the registry's labels."""
    return f"{registry.algorithm(sweep.algo).label}-{registry.approximator(sweep.approx).label}"


def failure_text(found: list[Scores]) -> str:
    """What a failure is in these points: "diverged, or a last-50 mean below L (how the
    task's level L is set)"."""
    levels = {(s.yardsticks.failure, s.yardsticks.rule) for s in found if s.yardsticks}
    if len(levels) == 1:
        level, rule = levels.pop()
        return f"diverged, or a last-50 mean below {level:.0f} (the task's failure level: {rule})"
    return "diverged, or a last-50 mean below the failure level of the point's task"


def _warnings(result: SweepResult, n: int) -> list[str]:
    """The warnings of a sweep's report: fewer than ``an.FEW`` experiments per point, and
    first and last 50 that overlap."""
    lines = an.few_text(n)
    if result.points:
        first = result.points[0][1]
        lines += an.overlap_text(an.windows(first.episodes, first.agent.greedy_final_episode))
    return lines


def _eligible(s: Scores, criterion: str) -> bool:
    """Whether a point can be called best: every experiment finished, a finite mean."""
    return not s.failures.diverged and bool(np.isfinite(s.estimates[criterion].value))


def write_ranking(result: SweepResult, out: str | Path) -> Path:
    """Writes ``ranking.md`` (the points by each criterion), ``ranking.csv`` (every number)
    and ``best-<criterion>.toml`` (the best point's overrides, for ``mlac train --config``).
    Returns the Markdown file."""
    out = Path(out)
    found = scores(result)
    sweep = result.sweep
    base = base_point(result)
    n = max((s.n for s in found), default=0)
    name = _label(sweep)
    lines = [
        f"# Sweep of {name} around Table I's {sweep.tuning!r} tuning",
        "",
        f"{len(found)} of {len(result.points)} points complete, {n} experiments each, "
        f"{result.points[0][1].episodes if result.points else 0} episodes per experiment. "
        "Every interval is a 95 % BCa bootstrap interval over experiments "
        f"({an.RESAMPLES} resamples); failures: {failure_text(found)}. A point where an "
        "experiment diverged has its means over the finished experiments only, and ranks "
        "after every point without a divergence.",
    ]
    lines += _warnings(result, n)
    if sweep.fixed:
        fixed = ", ".join(f"{k} = {v}" for k, v in sweep.fixed.items())
        lines += ["", f"Fixed at every point: {fixed}."]
    if base is not None:
        lines += [
            "",
            f"Base (Table I with the fixed values): {base.label}. Δ is the point's "
            "difference from the base paired by seed (the points share seeds 0..n-1): the "
            "mean of the per-seed differences over the seeds both finished, with its 95 % BCa "
            "interval.",
        ]
    if n < 30:
        lines += [
            "",
            f"With {n} experiments per point the intervals are wide: read the Δ intervals, "
            "not the order, and take the best point as a candidate to confirm with 30 "
            "experiments (the paper's protocol) on fresh seeds.",
        ]
    for criterion in CRITERIA:
        ranked = _ranked(found, criterion)
        lines += ["", f"## By the {CRITERION_TEXT[criterion]}", ""]
        lines += [_verdict(ranked, criterion, base, n)]
        lines += ["", _table(ranked, criterion, base)]
        best = out / f"best-{criterion}.toml"
        if ranked and _eligible(ranked[0], criterion):
            _write_best(result, ranked[0], criterion, out)
            lines += ["", f"Best point written to `{best.name}`."]
        else:
            best.unlink(missing_ok=True)
            lines += ["", "No point finished all its experiments: no best point written."]
    path = out / "ranking.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    _write_csv(found, out / "ranking.csv")
    return path


def _verdict(ranked: list[Scores], criterion: str, base: Point | None, n: int = an.FEW) -> str:
    """What the ranking supports: is the best point better than the runner-up, and than the
    base?  (With fewer than ``FEW`` experiments per point, each interval says that it means
    little.)"""
    few = f" (from {n} experiments per point: an interval that means little)" if n < an.FEW else ""
    if not ranked:
        return "No point is complete yet."
    best = ranked[0]
    text = f"Best: {best.point.label}, {best.estimates[criterion]}."
    if not _eligible(best, criterion):
        return text + " An experiment of every point diverged: no point is called best."
    if len(ranked) > 1:
        second = ranked[1]
        d = an.difference(best.samples[criterion], second.samples[criterion])
        verdict = "above" if d.has_interval and d.low > 0 else "not distinguishable from"
        text += f" It is {verdict} the runner-up ({second.point.label}): Δ {d}{few}."
    if base is not None and best.point.name != base.name and best.versus_base is not None:
        d = best.versus_base[criterion]
        beats = d.has_interval and d.low > 0
        text += f" Against the base: Δ {d}{few}, " + (
            "an interval above 0." if beats else "an interval that holds 0."
        )
    elif base is not None and best.point.name == base.name:
        text += " The base itself is the best point."
    return text + (
        f" These intervals are per comparison: the best of {len(ranked)} points is chosen on "
        "the same experiments, so an interval above 0 is a candidate to confirm on fresh "
        "seeds, not a finding."
    )


def _table(ranked: list[Scores], criterion: str, base: Point | None) -> str:
    other = "last50" if criterion == "first50" else "first50"
    head = (
        f"| rank | point | {criterion} mean [95 % CI] | median | Δ vs base [95 % CI] | "
        f"{other} mean | final mean [95 % CI] | finished | failures |"
    )
    rows = [head, "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for i, s in enumerate(ranked, 1):
        label = s.point.label + (" (base)" if base is not None and s.point == base else "")
        delta = "" if s.versus_base is None else str(s.versus_base[criterion])
        rows.append(
            f"| {i} | {label} | {s.estimates[criterion]} | {s.medians[criterion]:.0f} | "
            f"{delta} | {s.estimates[other].value:.0f} | {s.estimates['final']} | "
            f"{s.failures.finished}/{s.n} | {s.failures.count}/{s.n} |"
        )
    return "\n".join(rows)


def _write_best(result: SweepResult, best: Scores, criterion: str, out: Path) -> None:
    sweep = result.sweep
    values = {**sweep.fixed, **best.point.values}
    header = [
        f"The best point of the sweep in {out} by the {CRITERION_TEXT[criterion]}: "
        f"{best.point.label}, {best.estimates[criterion]} (95 % CI, {best.n} experiments).",
        f"mlac train --algo {sweep.algo} --approx {sweep.approx} --tuning {sweep.tuning} "
        f"--episodes {result.points[0][1].episodes} --config {out / f'best-{criterion}.toml'}",
    ]
    atomic_write_text(out / f"best-{criterion}.toml", toml.dumps(values, header))


def _write_csv(found: list[Scores], path: Path) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    names = sorted({k for s in found for k in s.point.values})
    head = ["point", "label", *names, "experiments", "failures", "diverged"]
    for w in _WINDOWS:
        head += [f"{w}_mean", f"{w}_low", f"{w}_high", f"{w}_median"]
        head += [f"{w}_vs_base", f"{w}_vs_base_low", f"{w}_vs_base_high"]
    writer.writerow(head)
    for s in found:
        row = [s.point.name, s.point.label, *(s.point.values.get(k, "") for k in names)]
        row += [s.n, s.failures.count, len(s.failures.diverged)]
        for w in _WINDOWS:
            e = s.estimates[w]
            row += [f"{e.value:.2f}", f"{e.low:.2f}", f"{e.high:.2f}", f"{s.medians[w]:.2f}"]
            d = None if s.versus_base is None else s.versus_base[w]
            row += (
                ["", "", ""] if d is None else [f"{d.value:.2f}", f"{d.low:.2f}", f"{d.high:.2f}"]
            )
        writer.writerow(row)
    atomic_write_text(path, buffer.getvalue())


# ----------------------------------------------------------------------------- heat-map


def check_heatmap(sweep, a: str, b: str, criterion: str = "last50") -> None:
    """Refuses a heat-map over parameters that are not two of the grid's, or an unknown
    criterion (``ValueError``, naming what is allowed)."""
    for name in (a, b):
        if name not in sweep.grid:
            raise ValueError(
                f"--plot {name!r} is not a parameter of this grid; its parameters: "
                f"{', '.join(sweep.grid)}"
            )
    if a == b:
        raise ValueError(f"--plot needs two different grid parameters, got {a!r} twice")
    if criterion not in _WINDOWS:
        raise ValueError(f"unknown criterion {criterion!r}; allowed: {', '.join(_WINDOWS)}")


def heatmap(
    result: SweepResult, a: str, b: str, out: str | Path, criterion: str = "last50"
) -> Path:
    """Writes ``heatmap-<criterion>-<a>-<b>.png``: the criterion's mean over the values of
    grid parameters ``a`` (rows) and ``b`` (columns).  Where the grid has other parameters a
    cell shows the best point over them (its label says so).

    Raises:
      ValueError: For a parameter that is not one of the grid's, or a criterion not known.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = result.sweep.grid
    check_heatmap(result.sweep, a, b, criterion)
    found = scores(result)
    rows, cols = grid[a], grid[b]
    cell = np.full((len(rows), len(cols)), np.nan)
    for s in found:
        i, j = rows.index(s.point.values[a]), cols.index(s.point.values[b])
        v = s.estimates[criterion].value
        if np.isfinite(v) and not (v <= cell[i, j]):
            cell[i, j] = v
    fig, ax = plt.subplots(figsize=(1.4 * len(cols) + 2.5, 1.0 * len(rows) + 1.8), dpi=120)
    image = ax.imshow(cell, cmap="viridis", aspect="auto")
    for i in range(len(rows)):
        for j in range(len(cols)):
            text = "n/a" if not np.isfinite(cell[i, j]) else f"{cell[i, j]:.0f}"
            light = np.isfinite(cell[i, j]) and image.norm(cell[i, j]) > 0.6
            ax.text(j, i, text, ha="center", va="center", color="k" if light else "w")
    ax.set_xticks(range(len(cols)), [str(v) for v in cols])
    ax.set_yticks(range(len(rows)), [str(v) for v in rows])
    ax.set_xlabel(b)
    ax.set_ylabel(a)
    others = [k for k in grid if k not in (a, b)]
    title = f"{CRITERION_TEXT[criterion]}"
    if others:
        title += f"\n(best over {', '.join(others)})"
    ax.set_title(title, fontsize=9)
    fig.colorbar(image, ax=ax, label="return")
    fig.tight_layout()
    path = Path(out) / f"heatmap-{criterion}-{a}-{b}.png"
    fig.savefig(path)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- sensitivity


def write_sensitivity(result: SweepResult, out: str | Path) -> tuple[Path, Path]:
    """Writes ``sensitivity.md`` (each parameter x factor: the criteria with intervals and
    their difference from the base) and ``sensitivity.png`` (the criteria against the factor,
    one line per parameter).  Returns both paths."""
    out = Path(out)
    found = scores(result)
    sweep = result.sweep
    by_name = {s.point.name: s for s in found}
    base = result.points[0][0]
    n = max((s.n for s in found), default=0)
    name = _label(sweep)
    lines = [
        f"# Sensitivity of {name} ({sweep.tuning!r} tuning) to mistuning",
        "",
        "One parameter at a time times each factor, the others at the base values; "
        f"{n} experiments per point, 95 % BCa bootstrap intervals. Δ: the difference from "
        "the base paired by seed (the points share seeds 0..n-1): the mean of the per-seed "
        "differences over the seeds both finished. Each interval is per comparison, "
        "uncorrected for the "
        "number of rows: among 20 rows about one interval excludes 0 by chance. Failures: "
        f"{failure_text(found)}.",
    ]
    lines += _warnings(result, n)
    if n < 30:
        lines += [
            "",
            f"{n} experiments per point decide only large effects: a Δ interval that holds 0 "
            "says the data cannot tell, not that the parameter does not matter.",
        ]
    if sweep.fixed:
        lines += ["", "Fixed: " + ", ".join(f"{k} = {v}" for k, v in sweep.fixed.items()) + "."]
    head = (
        "| parameter | factor | value | first50 mean [95 % CI] | Δ first50 [95 % CI] | "
        "last50 mean [95 % CI] | Δ last50 [95 % CI] | final mean | failures |"
    )
    lines += ["", head, "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    if base.name in by_name:
        b = by_name[base.name]
        lines.append(
            f"| base | 1 | | {b.estimates['first50']} | | {b.estimates['last50']} | | "
            f"{b.estimates['final'].value:.0f} | {b.failures.count}/{b.n} |"
        )
    for s in found:
        p = s.point
        if p.name == base.name:
            continue
        d = s.versus_base or {}
        lines.append(
            f"| {p.parameter} | {p.factor:g} | {p.values[p.parameter]:.4g} | "
            f"{s.estimates['first50']} | {d.get('first50', '')} | {s.estimates['last50']} | "
            f"{d.get('last50', '')} | {s.estimates['final'].value:.0f} | "
            f"{s.failures.count}/{s.n} |"
        )
    table = out / "sensitivity.md"
    atomic_write_text(table, "\n".join(lines) + "\n")
    _write_csv(found, out / "sensitivity.csv")
    return table, _sensitivity_plot(result, found, out / "sensitivity.png")


def _ratio(s: Scores, base) -> float:
    """A deviation's value over the base's (the factor, after rounding an integer)."""
    if s.point.parameter is None:
        return 1.0
    return float(s.point.values[s.point.parameter]) / float(cfg.get_field(base, s.point.parameter))


def _sensitivity_plot(result: SweepResult, found: list[Scores], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_name = {s.point.name: s for s in found}
    base = by_name.get(result.points[0][0].name)
    reference = result.points[0][1]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), dpi=120, sharey=False)
    for ax, criterion in zip(axes, CRITERIA, strict=True):
        for k, parameter in enumerate(result.sweep.parameters):
            mine = sorted(
                (s for s in found if s.point.parameter == parameter), key=lambda s: s.point.factor
            )
            if base is not None:
                mine = sorted([*mine, base], key=lambda s: s.point.factor)
            if not mine:
                continue
            x = np.array([_ratio(s, reference) for s in mine]) * (1 + 0.015 * (k - 2))
            e = [s.estimates[criterion] for s in mine]
            y = np.array([v.value for v in e])
            low = np.array([v.low if v.has_interval else v.value for v in e])
            high = np.array([v.high if v.has_interval else v.value for v in e])
            ax.errorbar(
                x, y, yerr=[y - low, high - y], marker="o", ms=4, capsize=3, label=parameter
            )
        ax.set_xscale("log")
        factors = sorted({1.0, *result.sweep.factors})
        ax.set_xticks(factors, [f"{f:g}" for f in factors])
        ax.minorticks_off()
        ax.axvline(1.0, color="0.7", lw=0.8, ls=":")
        ax.set_xlabel("value / base value (the factor, after rounding an integer)")
        ax.set_ylabel("return")
        ax.set_title(CRITERION_TEXT[criterion], fontsize=9)
    axes[1].legend(fontsize=7, loc="best")
    sweep = result.sweep
    n = max((s.n for s in found), default=0)
    fig.suptitle(
        f"{_label(sweep)} ({sweep.tuning}): one-at-a-time "
        f"deviations, mean and 95 % interval over {n} experiments",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
