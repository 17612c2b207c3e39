"""``mlac train``: learning experiments over seeds, in parallel, with their results on disk."""

from __future__ import annotations

import csv
import io
import json
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mlac.app.baselines import baseline_returns
from mlac.app.execute import DaskExecutor, Job, JobOutput, run_jobs
from mlac.app.experiment import write_agent_file
from mlac.app.plots import learning_curve
from mlac.app.results import atomic_write_text
from mlac.app.tasks import resolve_config
from mlac.config import ExperimentConfig, to_dict


@dataclass
class TrainResult:
    """What ``train`` produced.

    Attributes:
      returns: Seed -> episode returns (shorter than ``episodes`` if it stopped early).
      errors: Seed -> why that experiment stopped early.
      wall_time: Seconds for the whole run.
      out: The output folder.
    """

    returns: dict[int, np.ndarray]
    errors: dict[int, str]
    wall_time: float
    out: Path


#: The files a run folder holds (``train`` writes them; ``force`` removes earlier ones).
RUN_FILES = ("returns.csv", "config.json", "curve.png")


class RunFolderError(ValueError):
    """The output folder holds an earlier run's results."""


def train(
    config: ExperimentConfig,
    seeds: Sequence[int],
    out: str | Path,
    workers: int | None = None,
    progress: bool = True,
    force: bool = False,
    scheduler: str | None = None,
) -> TrainResult:
    """Runs one learning experiment per seed and writes the run folder.

    Writes ``returns.csv`` (seed, episode, return), ``config.json`` (the resolved
    configuration, seeds, versions, wall time, errors), ``curve.png`` (mean and 95 %
    bootstrap band over seeds, with the task's measured zero-action return and, where known,
    its optimum) and ``agent-seed<S>.npz`` per seed (the agent as it was at the start of its
    final episode, which ``mlac render`` replays).  The seeds are jobs of the execution layer
    (``mlac.app.execute``); each experiment is a pure function of (config, seed), so the
    results do not depend on the executor, ``workers`` or the order in which seeds finish.

    Args:
      config: The configuration; the fields its task implies are filled first
        (``mlac.app.tasks.resolve_config``) and recorded in ``config.json``.
      seeds: The experiments' seeds.
      out: The output folder (created).
      workers: Worker processes of the local Dask cluster, >= 1 (default: all cores, at
        most one per seed); 1 runs the seeds in this process.
      progress: Show a progress bar on stderr.
      force: Replace an earlier run's results in ``out`` (else refused).
      scheduler: The address of a Dask scheduler to run the seeds on instead.

    Raises:
      RunFolderError: When ``out`` holds results and ``force`` is not set.
      ValueError: For ``workers`` < 1 or no seeds.
      SchedulerUnreachable: When ``scheduler`` does not answer.
    """
    out = Path(out)
    seeds = list(seeds)
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if not seeds:
        raise ValueError("no seeds to run")
    config = resolve_config(config)
    earlier = [out / name for name in RUN_FILES if (out / name).exists()]
    earlier += sorted(out.glob("agent-seed*.npz"))
    if earlier and not force:
        raise RunFolderError(
            f"{out} holds the results of an earlier run ({earlier[0].name}, ...); use --force "
            f"to replace them, or another --out"
        )
    # A scheduler is reached before anything on disk changes (--force discards a run).
    connected = DaskExecutor(scheduler) if scheduler is not None else None
    try:
        for path in earlier:
            path.unlink()
        out.mkdir(parents=True, exist_ok=True)
    except BaseException:
        if connected is not None:
            connected.close()
        raise
    data = to_dict(config)
    start = time.perf_counter()
    outcomes: dict[int, JobOutput] = {}

    def keep(job: Job, output: JobOutput) -> None:
        outcomes[job.seed] = output
        if output.agent is not None:  # a diverged agent is no agent to replay
            write_agent_file(out / f"agent-seed{job.seed}.npz", output.agent)

    jobs = [Job(f"seed-{seed}", data, seed, agent=True) for seed in seeds]
    try:
        run_jobs(jobs, keep, workers, scheduler, progress, connected=connected)
    finally:  # an error stops the run; the seeds finished before it keep their results
        wall = time.perf_counter() - start
        returns = {seed: outcomes[seed].returns for seed in sorted(outcomes)}
        errors = {seed: o.error for seed, o in sorted(outcomes.items()) if o.error}
        if outcomes:
            seed_times = {seed: o.wall_time for seed, o in sorted(outcomes.items())}
            _write_outputs(out, config, returns, errors, wall, seed_times)
    return TrainResult(returns, errors, wall, out)


def _write_outputs(out, config, returns, errors, wall, seed_times) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["seed", "episode", "return"])
    for seed in sorted(returns):
        for episode, value in enumerate(returns[seed]):
            writer.writerow([seed, episode, repr(float(value))])
    atomic_write_text(out / "returns.csv", buffer.getvalue())
    meta = {
        "config": to_dict(config),
        "seeds": sorted(returns),
        "wall_time_s": wall,
        "seed_wall_time_s": {str(s): t for s, t in sorted(seed_times.items())},
        "errors": {str(s): e for s, e in errors.items()},
        "versions": versions(),
    }
    atomic_write_text(out / "config.json", json.dumps(meta, indent=2) + "\n")
    complete = [r for r in returns.values() if len(r) == config.episodes]
    if complete:
        name = f"{config.algo.upper()}-{config.critic.kind.upper()}"
        title = f"{name} on {config.env}"
        nothing = float(baseline_returns(config, "zero", sorted(returns)).mean())
        yardsticks = {f"doing nothing ({nothing:.1f})": nothing}
        optimum = _optimum(config)
        if optimum is not None:
            yardsticks[f"optimum ({optimum:.1f})"] = optimum
        learning_curve(
            {title: np.stack(complete)}, out / "curve.png", title=title, yardsticks=yardsticks
        )


def _optimum(config: ExperimentConfig) -> float | None:
    """The task's best achievable return (``mlac optimum``) where it applies."""
    from mlac.app.analysis import optimum_of

    return optimum_of(
        config.env, config.task_kwargs, config.environment_kwargs, config.action_repeat
    )


def versions() -> dict[str, str]:
    """Versions of Python and the packages a result depends on."""
    from importlib import metadata

    found = {"python": platform.python_version()}
    for package in ("mlac", "numpy", "numba", "mujoco", "dm-control"):
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[package] = "not installed"
    return found
