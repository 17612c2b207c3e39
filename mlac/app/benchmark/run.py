"""``mlac benchmark``: every (task, learner, seed) as one job of the execution layer, one
result file each, and the baselines measured by the same loop on the same seeds.

Layout of the output folder (``runs/benchmark`` by default)::

    benchmark.json                    the manifest: per task, its budget and each learner's
                                      resolved configuration and digest
    TASK/LEARNER/seed-SS.npz          one experiment: learning returns, the 10 evaluation
                                      returns, CPU and wall seconds (written atomically)
    TASK/baselines.json               doing nothing and random actions: evaluation returns
                                      per seed
    TASK/LEARNER/agent-seed-SS.npz    the agent at its greedy final episode, for a task whose
                                      final episodes the report tests (``tasks.HOLDS``)
    BENCHMARK.md, results.csv, *.png  the report (``mlac.app.benchmark.report``)

The manifest also records the evaluation episodes per experiment and the last run (its
experiments, executor, workers and wall time).

A rerun runs only what is missing (a killed run loses only its unfinished experiments) and
adds tasks, learners and seeds to a folder; a cell whose configuration changed (a revised
default) is refused unless ``force``, which recomputes that cell.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mlac import defaults, registry
from mlac.app import results, store
from mlac.app.benchmark.tasks import (
    HOLDS,
    BenchmarkTask,
    budget_of,
    configuration,
    learner_pair,
)
from mlac.app.execute import DaskExecutor, Job, JobOutput, run_jobs
from mlac.app.experiment import write_agent_file
from mlac.app.results import atomic_write_text, config_hash, write_result
from mlac.config import ExperimentConfig, to_dict

__all__ = [
    "EVALUATION_EPISODES",
    "MANIFEST",
    "BenchmarkError",
    "Cell",
    "read_cell",
    "run_benchmark",
]

#: Evaluation episodes per experiment (greedy, learning nothing, fresh initial states).
EVALUATION_EPISODES = 10
MANIFEST = "benchmark.json"
BASELINES = "baselines.json"
#: The baselines, as ``mlac.app.baselines`` names their policies.
BASELINE_POLICIES = {"nothing": "zero", "random": "random"}


class BenchmarkError(ValueError):
    """A benchmark that cannot run as asked (an output folder of something else, a changed
    configuration without ``force``)."""


@dataclass(frozen=True)
class Cell:
    """One (task, learner) of a benchmark: its configuration and where its results lie."""

    task: BenchmarkTask
    learner: str
    config: ExperimentConfig

    @property
    def folder(self) -> Path:
        return Path(self.task.slug) / self.learner

    @property
    def digest(self) -> str:
        return config_hash(self.config)


def cells(
    tasks: Sequence[BenchmarkTask],
    learners: Sequence[str],
    steps: int | None = None,
    rules: defaults.Rules = defaults.RULES,
) -> list[Cell]:
    """The resolved cells of a benchmark (each configuration built once, here), carried over
    by ``rules`` (``mlac.defaults``).

    Raises:
      ValueError: For a budget shorter than one episode or a task that cannot be built.
    """
    return [
        Cell(t, name, configuration(t, name, steps, rules=rules))
        for t in tasks
        for name in learners
    ]


def run_benchmark(
    tasks: Sequence[BenchmarkTask],
    learners: Sequence[str],
    out: str | Path = "runs/benchmark",
    steps: int | None = None,
    experiments: int = 10,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: bool = True,
    stream=None,
    rules: defaults.Rules = defaults.RULES,
) -> list[Cell]:
    """Runs every (task, learner, seed 0..experiments-1) not on disk, and the baselines of
    every task on those seeds; returns the cells.  ``rules`` are the carry-over rules
    (``mlac.defaults.RULE_SETS``: another set measures a rule's effect).

    Raises:
      BenchmarkError: For an output folder of something else, or a cell whose stored
        results belong to another configuration (unless ``force``).
      ValueError: For bad tasks or budgets (before anything is written).
      SchedulerUnreachable: When ``scheduler`` does not answer.
    """
    if experiments < 1:
        raise BenchmarkError(f"--experiments must be >= 1, got {experiments}")
    stream = stream or sys.stderr
    out = Path(out)
    found = cells(tasks, learners, steps, rules)
    connected = DaskExecutor(scheduler) if scheduler is not None else None
    try:
        _claim(out, found, force)
        jobs, paths = _pending(out, found, experiments, stream)
    except BaseException:
        if connected is not None:
            connected.close()
        raise

    def write(job: Job, output: JobOutput) -> None:
        path = paths[job.key]
        if output.agent is not None:  # first the agent, then the result that marks it done
            write_agent_file(agent_path(path), output.agent)
        write_result(path, output.result)

    start = time.perf_counter()
    used = run_jobs(jobs, write, workers, scheduler, progress, stream, connected)
    if jobs:
        store.record_run(out / MANIFEST, len(jobs), used, time.perf_counter() - start)
    for task in dict.fromkeys(c.task for c in found):
        first = next(c for c in found if c.task == task)
        measure_baselines(out / task.slug, first.config, range(experiments))
    return found


def _claim(out: Path, found: list[Cell], force: bool) -> None:
    """Adds the cells to the manifest; refuses a folder that is not a benchmark's, or a cell
    stored for another configuration, unless ``force`` (which removes that cell's files)."""
    manifest = out / MANIFEST
    data: dict = {"kind": "benchmark", "tasks": {}}
    if manifest.is_file():
        data = _read_manifest(out)
    elif out.is_dir() and any(out.iterdir()) and not force:
        raise BenchmarkError(
            f"{out} holds files that are not a benchmark's ({next(out.iterdir()).name}, ...); "
            f"use another --out, or --force to write there anyway"
        )
    changed = []
    for cell in found:
        task = data["tasks"].setdefault(cell.task.slug, {"env": cell.task.env, "learners": {}})
        earlier = task["learners"].get(cell.learner)
        if earlier is not None and earlier["hash"] != cell.digest:
            changed.append(cell)
    if changed and not force:
        names = ", ".join(f"{c.task.env} {c.learner}" for c in changed)
        raise BenchmarkError(
            f"{out} holds results of other configurations for {names} (another budget, or "
            f"a changed default); use another --out, or --force to recompute those cells"
        )
    for cell in changed:
        shutil.rmtree(out / cell.folder, ignore_errors=True)
    for cell in found:
        task = data["tasks"][cell.task.slug]
        task["steps"] = budget_of(cell.config)
        task["learners"][cell.learner] = {"hash": cell.digest, "config": to_dict(cell.config)}
    data["evaluation_episodes"] = EVALUATION_EPISODES
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise BenchmarkError(f"cannot create the output folder {out}: {e.strerror}") from None
    atomic_write_text(manifest, json.dumps(data, indent=1) + "\n")


def _read_manifest(out: Path) -> dict:
    """The manifest of a benchmark folder, checked.

    Raises:
      BenchmarkError: When it is unreadable or not a benchmark's.
    """
    manifest = out / MANIFEST
    try:
        data = json.loads(manifest.read_text())
    except (OSError, ValueError) as e:
        raise BenchmarkError(f"{manifest} is not a readable benchmark manifest ({e})") from None
    if not (
        isinstance(data, dict)
        and data.get("kind") == "benchmark"
        and isinstance(data.get("tasks"), dict)
    ):
        raise BenchmarkError(f"{manifest} is not a benchmark's manifest")
    return data


def _pending(
    out: Path, found: list[Cell], experiments: int, stream
) -> tuple[list[Job], dict[str, Path]]:
    jobs, paths = [], {}
    for cell in found:
        folder = out / cell.folder
        folder.mkdir(parents=True, exist_ok=True)
        for stale in [*folder.glob(".*.tmp.npz"), *folder.glob("*.tmp.npz")]:  # a killed run's
            stale.unlink()
        data = to_dict(cell.config)
        keep = cell.task.env in HOLDS  # the greedy final episode is replayed and tested
        algo, _ = learner_pair(cell.learner)
        cost = registry.algorithm(algo).cost * budget_of(cell.config) / cell.config.action_repeat
        for seed in range(experiments):
            path = folder / f"seed-{seed:02d}.npz"
            if path.exists():
                try:
                    stored = read_experiment(path, cell.config.episodes, cell.digest)
                    if not keep or stored.error or agent_path(path).is_file():
                        continue
                    print(f"mlac: recomputing {path}: its agent file is missing", file=stream)
                except ValueError as e:
                    print(f"mlac: recomputing {e}", file=stream)
            key = f"{cell.folder.as_posix()}/{path.stem}"
            jobs.append(Job(key, data, seed, keep, cost, EVALUATION_EPISODES))
            paths[key] = path
    return jobs, paths


def agent_path(result: Path) -> Path:
    """The agent file beside a result file: ``seed-SS.npz`` -> ``agent-seed-SS.npz``."""
    return result.with_name(f"agent-{result.name}")


def _record(out: Path, jobs: int, used, wall: float) -> None:
    manifest = out / MANIFEST
    data = json.loads(manifest.read_text())
    data["last_run"] = {
        "experiments": jobs,
        "executor": used.name,
        "workers": used.workers,
        "wall_time_s": wall,
    }
    atomic_write_text(manifest, json.dumps(data, indent=1) + "\n")


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class Experiment:
    """One stored experiment of a cell.

    Attributes:
      returns: The learning episodes' returns (the last one the greedy final episode).
      evaluation: The evaluation episodes' returns (empty for a diverged experiment).
      cpu_time: CPU seconds (learning and evaluation).
      error: Why it diverged, or None.
    """

    returns: np.ndarray
    evaluation: np.ndarray
    cpu_time: float
    error: str | None

    @property
    def score(self) -> float:
        """The experiment's result: the mean evaluation return (NaN when it diverged)."""
        return float(self.evaluation.mean()) if self.evaluation.size else float("nan")


def read_experiment(path: Path, episodes: int, digest: str) -> Experiment:
    """Reads one benchmark result file.

    Raises:
      ValueError: When it is unreadable, of another configuration or incomplete.
    """
    returns, _, error = results.read_experiment(path, episodes, digest)  # the study's checks
    try:
        with np.load(path, allow_pickle=False) as data:
            evaluation = np.asarray(data["evaluation"], np.float64)
            cpu = float(data["cpu_time"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise ValueError(f"{path}: unreadable ({e})") from None
    if error is None and evaluation.size != EVALUATION_EPISODES:
        raise ValueError(f"{path}: incomplete ({evaluation.size} evaluation episodes)")
    return Experiment(returns, evaluation, cpu, error)


def read_cell(out: Path, cell: Cell) -> list[Experiment]:
    """The experiments of a cell on disk, seeds 0, 1, ... up to the first missing one."""
    found = []
    while True:
        path = out / cell.folder / f"seed-{len(found):02d}.npz"
        try:
            found.append(read_experiment(path, cell.config.episodes, cell.digest))
        except ValueError:
            return found


def stored_cells(out: str | Path) -> list[Cell]:
    """The cells of a benchmark folder's manifest, in the default task order."""
    from mlac.app.benchmark.tasks import DEFAULT
    from mlac.config import from_dict

    out = Path(out)
    data = _read_manifest(out)
    order = {t.slug: i for i, t in enumerate(DEFAULT)}
    found = []
    for _, task in sorted(data["tasks"].items(), key=lambda kv: order.get(kv[0], 99)):
        bench_task = BenchmarkTask(task["env"], task.get("steps"))
        for learner, entry in task["learners"].items():
            found.append(Cell(bench_task, learner, from_dict(entry["config"])))
    return found


# ----------------------------------------------------------------------------- baselines


def measure_baselines(folder: Path, config: ExperimentConfig, seeds) -> dict[str, dict[int, list]]:
    """Doing nothing and random actions on ``config``'s task: the evaluation returns of each
    seed (``mlac.app.experiment.evaluate``, the learners' evaluation episodes, from the same
    initial states), stored in the task's ``folder`` as ``baselines.json`` and reused where it
    holds them."""
    from mlac.app.baselines import FixedPolicy
    from mlac.app.experiment import evaluate
    from mlac.app.tasks import make_environment, task_info
    from mlac.app.yardsticks import Task

    path = folder / BASELINES
    key = Task.of(config).key()
    data = {}
    if path.is_file():
        try:
            data = json.loads(path.read_text())
        except ValueError:
            data = {}
    if data.get("key") != key:
        data = {"key": key}
    task = task_info(make_environment(config, 0))
    changed = False
    for name, policy in BASELINE_POLICIES.items():
        stored = data.setdefault(name, {})
        for seed in seeds:
            if len(stored.get(str(seed), ())) != EVALUATION_EPISODES:
                actor = FixedPolicy(policy, task.action_low, task.action_high, seed)
                stored[str(seed)] = evaluate(actor, config, seed, EVALUATION_EPISODES).tolist()
                changed = True
    if changed:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps(data, indent=1) + "\n")
    return {n: {int(s): v for s, v in data[n].items()} for n in BASELINE_POLICIES}


def read_baselines(folder: Path) -> dict[str, np.ndarray]:
    """The stored baselines of a task's folder: name -> mean evaluation return per seed
    (0, 1, ...)."""
    try:
        data = json.loads((folder / BASELINES).read_text())
    except (OSError, ValueError):
        return {}
    found = {}
    for name in BASELINE_POLICIES:
        values = data.get(name, {})
        seeds = sorted(int(s) for s in values)
        seeds = [s for i, s in enumerate(seeds) if s == i]  # 0..n-1
        found[name] = np.array([np.mean(values[str(s)]) for s in seeds])
    return found
