"""``mlac train``: learning experiments over seeds, in parallel, with their results on disk."""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mlac.app.experiment import run_experiment
from mlac.app.parallel import Progress, run_jobs
from mlac.app.plots import DO_NOTHING_RETURN, learning_curve
from mlac.app.results import atomic_write_text
from mlac.config import ExperimentConfig, from_dict, to_dict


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


def _run_seed(config_data: dict, seed: int, out: str, report: Callable) -> tuple:
    config = from_dict(config_data)
    result = run_experiment(config, seed, lambda r: report(r.episode_return))
    result.save_agent(Path(out) / f"agent-seed{seed}.npz")
    return seed, result.returns, result.wall_time, result.error


def train(
    config: ExperimentConfig,
    seeds: Sequence[int],
    out: str | Path,
    workers: int | None = None,
    progress: bool = True,
) -> TrainResult:
    """Runs one learning experiment per seed and writes the run folder.

    Writes ``returns.csv`` (seed, episode, return), ``config.json`` (the resolved
    configuration, seeds, versions, wall time, errors), ``curve.png`` (mean and 95 % CI over
    seeds) and ``agent-seed<S>.npz`` per seed.  Seeds run in parallel processes; each
    experiment is a pure function of (config, seed), so the results do not depend on
    ``workers``.

    Args:
      config: The resolved configuration.
      seeds: The experiments' seeds.
      out: The output folder (created).
      workers: Parallel processes (default: all cores, at most one per seed).
      progress: Show a progress line on stderr.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(seeds)
    workers = max(1, min(workers or os.cpu_count() or 1, len(seeds)))
    data = to_dict(config)
    bar = Progress(config.episodes * len(seeds), enabled=progress)
    start = time.perf_counter()
    jobs = [(data, seed, str(out)) for seed in seeds]
    outcomes = sorted(run_jobs(_run_seed, jobs, workers, bar), key=lambda o: o[0])
    wall = time.perf_counter() - start
    returns = {seed: r for seed, r, _, _ in outcomes}
    errors = {seed: e for seed, _, _, e in outcomes if e}
    _write_outputs(out, config, returns, errors, wall, {s: t for s, _, t, _ in outcomes})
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
        title = f"{name} on {config.domain}/{config.task}"
        learning_curve(
            {title: np.stack(complete)},
            out / "curve.png",
            title=title,
            yardsticks={"doing nothing": DO_NOTHING_RETURN}
            if config.domain == "pendulum"
            else None,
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
