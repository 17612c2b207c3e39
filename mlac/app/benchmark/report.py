"""The benchmark's report: ``BENCHMARK.md``, ``results.csv`` and the figures.

Per task: each learner's and each baseline's mean, median and IQM of the experiments'
results (the mean return of 10 evaluation episodes) with 95 % bootstrap intervals
(``mlac.app.stats``, seeded BCa), failures counted by the task's failure level
(``mlac.app.yardsticks.failure_level`` from the baselines measured here), the paired
differences from doing nothing and from random actions (the baselines are evaluated from
the same initial states on the same seeds), the published 100k levels beside them, and the
CPU seconds per experiment.

Over tasks (``rliable``, Agarwal et al., NeurIPS 2021): the normalized score, 0 for random
actions and 1 for the best published return at 100k steps (where none is published, the
task's best known return: the pendulum's optimum J*, a suite task's bound), aggregated by
IQM, mean, median and optimality gap with stratified-bootstrap intervals, and performance
profiles.  A task without a reference level is left out of the aggregate (and named).
"""

from __future__ import annotations

import csv
import datetime as dt
import json
import math
import platform
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mlac import registry
from mlac.app import stats, yardsticks
from mlac.app.benchmark import published
from mlac.app.benchmark.run import (
    EVALUATION_EPISODES,
    Cell,
    Experiment,
    agent_path,
    read_baselines,
    read_cell,
    stored_cells,
)
from mlac.app.benchmark.tasks import HOLDS, BenchmarkTask, Hold, budget_of, learners
from mlac.app.results import atomic_write_text

__all__ = ["TaskResults", "collect", "write_report"]

#: The report's files.
MARKDOWN, CSV_FILE = "BENCHMARK.md", "results.csv"
#: The baselines' labels in the tables.
BASELINE_LABELS = {"nothing": "doing nothing", "random": "random actions"}
#: The deep-SAC peer run here (``benchmarks/peer_sac.py``): its folder under the benchmark's.
PEER = "peer-sac"
PEER_LABEL = "SB3 SAC (here)"
#: Bootstrap resamples of the aggregate (rliable's stratified bootstrap).
AGGREGATE_REPS = 5000
#: Bootstrap resamples of the performance profiles' bands.
PROFILE_REPS = 1000
#: What a diverged experiment scores, in words (``TaskResults.scores``).
DIVERGED = "a diverged experiment scores the random actions' mean and counts as a failure"


@dataclass
class TaskResults:
    """A task's results on disk.

    Attributes:
      task: The task.
      steps: Its budget in environment steps.
      learners: Learner -> its experiments (seeds 0, 1, ...).
      cells: Learner -> its cell (the configuration).
      baselines: "nothing" / "random" -> the mean evaluation return per seed.
      peer: The deep-SAC peer's records (``benchmarks/peer_sac.py``), if any.
      failure: The failure level, and its rule in words.
      reference: The normalized score's 1 (and where it comes from), or None.
    """

    task: BenchmarkTask
    steps: int
    learners: dict[str, list[Experiment]] = field(default_factory=dict)
    cells: dict[str, Cell] = field(default_factory=dict)
    baselines: dict[str, np.ndarray] = field(default_factory=dict)
    peer: list[dict] = field(default_factory=list)
    failure: tuple[float, str] = (math.nan, "")
    reference: tuple[float, str] | None = None
    holds: dict[str, tuple[int, int]] = field(default_factory=dict)

    def scores(self, learner: str) -> np.ndarray:
        """The experiments' results (mean evaluation returns).  A diverged experiment has
        none: it scores the random actions' mean (``DIVERGED``), everywhere alike, and is
        counted in ``diverged``."""
        if learner in BASELINE_LABELS:
            return self.baselines.get(learner, np.empty(0))
        if learner == PEER:
            return np.array([float(r["evaluation_mean"]) for r in self.peer])
        random = self.baselines.get("random", np.empty(0))
        fallback = float(np.mean(random)) if random.size else math.nan
        return np.array([fallback if e.error else e.score for e in self.learners.get(learner, [])])

    def diverged(self, learner: str) -> int:
        """The experiments of a learner that diverged."""
        return sum(1 for e in self.learners.get(learner, []) if e.error)

    @property
    def rows(self) -> list[str]:
        """The learners, then the peer (if any), then the baselines."""
        return [*self.learners, *([PEER] if self.peer else []), *BASELINE_LABELS]


def collect(out: str | Path) -> list[TaskResults]:
    """Every task's results in a benchmark folder (the manifest's cells, the baselines and
    the peer's records)."""
    out = Path(out)
    results: dict[str, TaskResults] = {}
    for cell in stored_cells(out):
        env = cell.task.env
        if env not in results:
            results[env] = TaskResults(cell.task, budget_of(cell.config))
        task = results[env]
        task.learners[cell.learner] = read_cell(out, cell)
        task.cells[cell.learner] = cell
        if env in HOLDS:
            task.holds[cell.learner] = holds(out, cell, len(task.learners[cell.learner]))
    for task in results.values():
        task.baselines = read_baselines(out / task.task.slug)
        task.peer = read_peer(out / PEER, task.task.env)
        config = next(iter(task.cells.values())).config
        nothing = task.baselines.get("nothing", np.empty(0))
        random = task.baselines.get("random", np.empty(0))
        optimum = yardsticks.optimum_of(config)
        best = optimum if optimum is not None else yardsticks.suite_bound(config)
        task.failure = yardsticks.failure_level(
            float(np.mean(nothing)) if nothing.size else math.nan,
            float(np.mean(random)) if random.size else math.nan,
            best,
            yardsticks.stated_level(config, "FAILURE_LEVELS"),
        )
        top = published.best_100k(task.task.env)
        if top is not None:
            task.reference = (top, "the best published return at 100k steps")
        elif optimum is not None:
            task.reference = (optimum, "the task's optimum J*")
        elif best is not None:
            task.reference = (best, "the suite task's bound")
    return list(results.values())


def holds(out: Path, cell: Cell, experiments: int) -> tuple[int, int]:
    """(held, tested): the experiments whose greedy final episode passes the task's
    ``Hold`` test, replayed from their agent files (``replay_final_episode``); a diverged
    experiment is tested and does not hold; one without an agent file (of an earlier
    version) is not tested."""
    test = HOLDS[cell.task.env]
    held = tested = 0
    for seed, experiment in enumerate(read_cell(out, cell)[:experiments]):
        path = agent_path(out / cell.folder / f"seed-{seed:02d}.npz")
        if experiment.error:  # diverged: tested, and not held
            tested += 1
            continue
        if not path.is_file():
            continue
        held += final_holds(path, test)
        tested += 1
    return held, tested


def final_holds(path: Path, test: Hold) -> bool:
    """Whether the greedy final episode of an agent file passes ``test``, replayed
    (``replay_final_episode``)."""
    from mlac.app.experiment import replay_final_episode

    values: list[float] = []

    def record(_agent, _action, timestep) -> None:
        values.append(abs(float(np.ravel(timestep.observation[test.element])[0])))

    _, _, environment = replay_final_episode(path, step_hooks=[record])
    last = max(1, round(test.seconds / environment.control_timestep()))
    return bool(max(values[-last:]) < test.limit)


#: The fields of a peer's record the report reads.
PEER_FIELDS = ("seed", "steps", "evaluation_mean", "cpu_seconds")


def read_peer(folder: Path, env: str, stream=None) -> list[dict]:
    """The peer's records of a task, by seed (``benchmarks/peer_sac.py`` writes them); an
    unreadable or incomplete record is reported on ``stream`` and left out."""
    import sys

    from mlac.app.benchmark.tasks import slug

    records = []
    for path in sorted((folder / slug(env)).glob("seed-*.json")):
        try:
            record = json.loads(path.read_text())
            if not all(k in record for k in PEER_FIELDS):
                raise ValueError(f"it lacks one of {', '.join(PEER_FIELDS)}")
            peer_cpu(record)
        except (OSError, ValueError, TypeError, AttributeError) as e:
            print(f"mlac: {path} is left out of the report ({e})", file=stream or sys.stderr)
            continue
        records.append(record)
    return records


def _peer_budget(task: TaskResults) -> str:
    """ " (N steps)" where the peer's budget is not the task's."""
    budgets = sorted({int(r["steps"]) for r in task.peer})
    if budgets == [task.steps] or not budgets:
        return ""
    return " (" + ", ".join(f"{b:,}" for b in budgets) + " steps)"


def peer_cpu(record: dict) -> float:
    """A peer experiment's CPU seconds, learning and evaluation."""
    return float(sum(record["cpu_seconds"].values()))


# ----------------------------------------------------------------------------- statistics


def label(row: str) -> str:
    """A row's label: ``MLAC-LLR``, ``doing nothing``, ``SB3 SAC (here)``."""
    if row in BASELINE_LABELS:
        return BASELINE_LABELS[row]
    if row == PEER:
        return PEER_LABEL
    pair = learners().get(row)
    if pair is None:  # a learner no longer registered
        return row
    return f"{registry.algorithm(pair[0]).label}-{registry.approximator(pair[1]).label}"


def interval_text(point: float, ci) -> str:
    if not math.isfinite(point):
        return "–"
    if not (math.isfinite(ci.low) and math.isfinite(ci.high)):
        return f"{point:.1f}"
    return f"{point:.1f} [{ci.low:.1f}, {ci.high:.1f}]"


def paired_difference(a: np.ndarray, b: np.ndarray):
    """mean(a - b) over the seeds both have, and its bootstrap interval."""
    n = min(a.size, b.size)
    return stats.bootstrap_interval(a[:n] - b[:n])


def task_rows(task: TaskResults) -> list[dict[str, object]]:
    """One record per row of a task's table."""
    level = task.failure[0]
    rows = []
    for row in task.rows:
        scores = task.scores(row)
        finite = scores[np.isfinite(scores)]
        mean, mean_ci = stats.bootstrap_interval(scores)
        iqm, iqm_ci = stats.bootstrap_interval(scores, stats.iqm)
        record: dict[str, object] = {
            "row": row,
            "label": label(row) + _peer_budget(task) * (row == PEER),
            "n": int(scores.size),
            "mean": mean,
            "mean_ci": mean_ci,
            "median": float(np.median(finite)) if finite.size else math.nan,
            "iqm": iqm,
            "iqm_ci": iqm_ci,
            "failures": failures(task, row, scores, level),
        }
        if row not in BASELINE_LABELS and row != PEER:
            record["diverged"] = task.diverged(row)
            for name in BASELINE_LABELS:
                baseline = task.baselines.get(name, np.empty(0))
                record[f"vs_{name}"] = paired_difference(scores, baseline)
            experiments = task.learners[row]
            cpu = np.array([e.cpu_time for e in experiments])
            record["cpu_s"] = float(np.mean(cpu)) if cpu.size else math.nan
        elif row == PEER:
            cpu = np.array([peer_cpu(r) for r in task.peer])
            record["cpu_s"] = float(np.mean(cpu)) if cpu.size else math.nan
        if "cpu_s" in record and math.isfinite(record["cpu_s"]):
            steps = task.peer[0]["steps"] if row == PEER else task.steps
            record["steps_per_cpu_s"] = steps / record["cpu_s"]
        rows.append(record)
    return rows


def failures(task: TaskResults, row: str, scores: np.ndarray, level: float) -> int | None:
    """Results below the failure level, a diverged experiment always one (None without a
    level)."""
    if not math.isfinite(level):
        return None
    below = ~(scores >= level)
    if row in task.learners:
        below |= np.array([e.error is not None for e in task.learners[row]], dtype=bool)
    return int(below.sum())


def normalized(task: TaskResults, row: str) -> np.ndarray:
    """A row's scores normalized: 0 random actions (their mean), 1 the reference level."""
    random = task.baselines.get("random", np.empty(0))
    if task.reference is None or not random.size:
        return np.empty(0)
    low = float(np.mean(random))
    return (task.scores(row) - low) / (task.reference[0] - low)


def aggregate_scores(results: Sequence[TaskResults]) -> tuple[dict[str, np.ndarray], list[str]]:
    """(learner -> (runs, tasks) normalized scores, the tasks used): the tasks with a
    reference level and both baselines, the learners with results on every one of them (a
    learner run on fewer tasks is left out: ``aggregate_left_out``), and the runs (seeds
    0..n-1) every used task has for it (rliable's matrices are rectangular)."""
    used = [
        t
        for t in results
        if t.reference is not None and all(t.scores(b).size for b in BASELINE_LABELS)
    ]
    rows = [*aggregate_learners(results, used), *BASELINE_LABELS]
    matrices = {}
    for row in rows:
        columns = [normalized(t, row) for t in used]
        if not columns:
            continue
        n = min(c.size for c in columns)
        matrices[label(row)] = np.stack([c[:n] for c in columns], axis=1)
    return matrices, [t.task.env for t in used]


def aggregate_learners(results: Sequence[TaskResults], used: Sequence[TaskResults]) -> list[str]:
    """The learners with results on every task of the aggregate, in registry order."""
    every = sorted({r for t in results for r in t.learners}, key=_order)
    return [r for r in every if all(t.scores(r).size for t in used)]


def aggregate_left_out(results: Sequence[TaskResults], used: Sequence[str]) -> list[str]:
    """The learners run on some task but not on every task of the aggregate."""
    tasks = [t for t in results if t.task.env in used]
    every = sorted({r for t in results for r in t.learners}, key=_order)
    kept = aggregate_learners(results, tasks)
    return [label(r) for r in every if r not in kept]


def _order(learner: str) -> tuple[int, str]:
    names = list(learners())
    return (names.index(learner) if learner in names else len(names), learner)


def aggregates(matrices: dict[str, np.ndarray]) -> tuple[dict, dict, list[str]]:
    """rliable's IQM, mean, median and optimality gap of the normalized scores, with
    stratified-bootstrap 95 % intervals (seeded)."""
    from rliable import library as rly
    from rliable import metrics

    names = ["IQM", "mean", "median", "optimality gap"]

    def functions(scores):
        return np.array(
            [
                metrics.aggregate_iqm(scores),
                metrics.aggregate_mean(scores),
                metrics.aggregate_median(scores),
                metrics.aggregate_optimality_gap(scores),
            ]
        )

    points, intervals = {}, {}
    for name, matrix in matrices.items():  # one seeded generator each: rows are independent
        np.random.seed(0)  # noqa: NPY002 - arch draws from numpy's global generator too
        with warnings.catch_warnings():  # arch's notice that random_state is deprecated
            warnings.simplefilter("ignore", FutureWarning)
            point, interval = rly.get_interval_estimates(
                {name: matrix},
                functions,
                reps=AGGREGATE_REPS,
                random_state=np.random.RandomState(0),
            )
        points[name], intervals[name] = point[name], interval[name]
    return points, intervals, names


# ----------------------------------------------------------------------------- figures


def plot_aggregates(matrices, points, intervals, names, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import plot_utils

    fig, _ = plot_utils.plot_interval_estimates(
        points, intervals, metric_names=names, algorithms=list(matrices), xlabel="normalized score"
    )
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def plot_profiles(matrices, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import plot_utils

    taus = np.linspace(-0.25, 1.25, 61)
    np.random.seed(0)  # noqa: NPY002 - rliable's profile bootstrap draws from numpy's global one
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        profiles, cis = rly.create_performance_profile(matrices, taus, reps=PROFILE_REPS)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    plot_utils.plot_performance_profiles(
        profiles, taus, performance_profile_cis=cis, ax=ax, xlabel="normalized score (τ)"
    )
    ax.legend(list(matrices), loc="lower left", fontsize=8)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def plot_curves(results: Sequence[TaskResults], path: Path) -> None:
    """Per task: each learner's learning returns (mean and 95 % band over seeds) against
    environment steps, the baselines' evaluation means and the published SAC level."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = 3
    rows = max(1, math.ceil(len(results) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.0 * rows), squeeze=False)
    for ax, task in zip(axes.ravel(), results, strict=False):
        for learner, experiments in task.learners.items():
            full = [e.returns for e in experiments if e.error is None]
            if not full:
                continue
            curves = np.array(full)
            x = np.arange(1, curves.shape[1] + 1) * (task.steps / curves.shape[1])
            mean, low, high = stats.bootstrap_band(curves)
            algo = learners().get(learner, (None, None))[0]
            colour = registry.algorithm(algo).colour if algo else None
            ax.plot(x, mean, lw=1.0, color=colour, label=label(learner))
            ax.fill_between(x, low, high, color=colour, alpha=0.2, lw=0)
        for name, values in task.baselines.items():
            if values.size:
                style = yardsticks.STYLES["nothing" if name == "nothing" else "random"]
                ax.axhline(float(np.mean(values)), label=BASELINE_LABELS[name], **style)
        sac = published.level(task.task.env, "SAC")
        if sac is not None:
            ax.plot([100_000], [sac], "k^", ms=6, label="SAC published (100k)")
        ax.set_title(task.task.env, fontsize=9)
        ax.set_xlabel("environment steps", fontsize=8)
        ax.set_ylabel("episode return", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(results) :]:
        ax.axis("off")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=8)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- the report


def write_csv(results: Sequence[TaskResults], path: Path) -> None:
    """One row per experiment: task, learner, seed, its result, final greedy return, CPU
    seconds and environment steps per CPU-second; baselines and the peer too."""
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["task", "learner", "seed", "evaluation_mean", "final_greedy_return", "cpu_s",
             "env_steps", "env_steps_per_cpu_s", "error"]
        )  # fmt: skip
        for task in results:
            for learner, experiments in task.learners.items():
                for seed, e in enumerate(experiments):
                    final = e.returns[-1] if e.returns.size else math.nan
                    rate = task.steps / e.cpu_time if e.cpu_time > 0 else math.nan
                    w.writerow(
                        [task.task.env, learner, seed, _g(e.score), _g(final), _g(e.cpu_time),
                         task.steps, _g(rate), e.error or ""]
                    )  # fmt: skip
            for r in task.peer:
                cpu = peer_cpu(r)
                w.writerow(
                    [task.task.env, PEER, r["seed"], _g(r["evaluation_mean"]), "", _g(cpu),
                     r["steps"], _g(float(r["steps"]) / cpu), ""]
                )  # fmt: skip
            for name, values in task.baselines.items():
                for seed, v in enumerate(values):
                    w.writerow([task.task.env, name, seed, _g(v), "", "", "", "", ""])


def _g(value: float) -> str:
    return f"{float(value):.6g}"


def write_report(out: str | Path, command: str = "mlac benchmark") -> Path:
    """Writes ``BENCHMARK.md``, ``results.csv``, ``aggregate.png``, ``profiles.png`` and
    ``curves.png`` into the benchmark folder ``out``; returns the markdown's path."""
    out = Path(out)
    results = collect(out)
    write_csv(results, out / CSV_FILE)
    lines = [
        "# Benchmark: the paper's learners on suite tasks and plants",
        "",
        f"Written by `{command}` on {dt.date.today().isoformat()} ({platform.machine()}, "
        f"{_cpu_name()}). Each experiment's result is the mean return of "
        f"{EVALUATION_EPISODES} evaluation episodes (greedy, learning nothing, from fresh "
        "initial states of an evaluation environment seeded per experiment, the same for "
        "every learner and baseline on a seed) after its budget of environment steps. "
        f"Intervals: {stats.LEVEL:.0%} bootstrap ({stats.METHOD}, {stats.RESAMPLES:,} "
        "resamples); differences from the baselines are paired by seed. Failures: results "
        f"below the task's failure level (`mlac.app.yardsticks`); {DIVERGED}. CPU seconds "
        "per experiment: learning and evaluation, in one worker process. Defaults only: no "
        "per-task settings.",
        "",
    ]
    from mlac.app.benchmark import targets

    lines += targets.section(results)
    for task in results:
        lines += _task_section(task)
    matrices, used = aggregate_scores(results)
    lines += _aggregate_section(out, results, matrices, used)
    plot_curves(results, out / "curves.png")
    lines += ["## Learning curves", "", "![learning curves](curves.png)", ""]
    path = out / MARKDOWN
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def _task_section(task: TaskResults) -> list[str]:
    env = task.task.env
    episodes = next(iter(task.cells.values())).config.episodes
    top = published.PUBLISHED.get(env)
    levels = ", ".join(f"{m} {v[0]:.1f}" for m, v in top.items()) if top else "none published"
    lines = [
        f"## `{env}`",
        "",
        f"Budget {task.steps:,} environment steps ({episodes} episodes). Failure level "
        f"{task.failure[0]:.1f}: {task.failure[1]}. Published at 100k steps: {levels}.",
        "",
        "| learner | n | mean [95 % CI] | median | IQM [95 % CI] | failures | vs doing nothing "
        "(paired) | vs random (paired) | CPU s / experiment | env steps / CPU s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    test = HOLDS.get(env)
    if test is not None:
        lines.insert(
            -2,
            f"Greedy final episodes that hold ({test.element} within {test.limit:g} of 0 for "
            f"the last {test.seconds:g} s), replayed from the agent files: "
            + ", ".join(
                f"{label(k)} {h} of {n}" if n else f"{label(k)} not replayed (no agent files)"
                for k, (h, n) in task.holds.items()
            )
            + ".\n",
        )
    for r in task_rows(task):
        failures = "–" if r["failures"] is None else f"{r['failures']} of {r['n']}"
        if r.get("diverged"):
            failures += f" ({r['diverged']} diverged)"
        diffs = [interval_text(*r[f"vs_{n}"]) if f"vs_{n}" in r else "" for n in BASELINE_LABELS]
        cpu = f"{r['cpu_s']:.0f}" if "cpu_s" in r and math.isfinite(r["cpu_s"]) else ""
        rate = f"{r['steps_per_cpu_s']:.0f}" if "steps_per_cpu_s" in r else ""
        lines.append(
            f"| {r['label']} | {r['n']} | {interval_text(r['mean'], r['mean_ci'])} | "
            f"{r['median']:.1f} | {interval_text(r['iqm'], r['iqm_ci'])} | {failures} | "
            f"{diffs[0]} | {diffs[1]} | {cpu} | {rate} |"
        )
    lines.append("")
    return lines


def _aggregate_section(out, results, matrices, used) -> list[str]:
    lines = ["## Over tasks", ""]
    left = [t.task.env for t in results if t.task.env not in used]
    if not matrices:
        return [*lines, "No task has every learner, the baselines and a reference level.", ""]
    points, intervals, names = aggregates(matrices)
    runs = {name: m.shape[0] for name, m in matrices.items()}
    lines += [
        "Normalized score: 0 = random actions (their mean), 1 = the best published return at "
        "100k steps (else the task's optimum or the suite bound). Aggregates by `rliable` "
        f"(stratified bootstrap, {AGGREGATE_REPS} resamples) over {len(used)} tasks: "
        + ", ".join(f"`{t}`" for t in used)
        + "."
        + (
            f" Left out (no reference level or baselines missing): {', '.join(left)}."
            if left
            else ""
        )
        + (
            f" Learners not run on every one of them, left out: {', '.join(absent)}."
            if (absent := aggregate_left_out(results, used))
            else ""
        ),
        "",
        "| learner | runs per task | " + " | ".join(names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for name in matrices:
        cells = [
            f"{points[name][i]:.3f} [{intervals[name][0][i]:.3f}, {intervals[name][1][i]:.3f}]"
            for i in range(len(names))
        ]
        lines.append(f"| {name} | {runs[name]} | " + " | ".join(cells) + " |")
    plot_aggregates(matrices, points, intervals, names, out / "aggregate.png")
    plot_profiles(matrices, out / "profiles.png")
    lines += [
        "",
        "![aggregates](aggregate.png)",
        "",
        "![performance profiles](profiles.png)",
        "",
    ]
    return lines


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"
