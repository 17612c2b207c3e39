"""The results store of ``reproduce`` and ``sweep``: one result file per (configuration,
seed), ``<out>/<name>/seed-SS.npz``, written atomically as each experiment arrives; the jobs
still missing, and the results on disk."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mlac.app.execute import Executor, Job
from mlac.app.results import CorruptResult, atomic_write_text, config_hash, read_experiment
from mlac.config import ExperimentConfig, to_dict


def pending(
    out: Path,
    configs: dict[str, ExperimentConfig],
    experiments: int,
    stream=None,
    cost: Callable[[ExperimentConfig], float] | None = None,
) -> tuple[list[Job], dict[str, Path]]:
    """The jobs of the (name, seed) pairs whose result files are not on disk (a corrupt one
    is reported on ``stream`` and run again), and each job's file.  Creates the folders and
    removes the temporary files a killed run left."""
    stream = stream or sys.stderr
    jobs, paths = [], {}
    for name, config in configs.items():
        folder = out / name
        folder.mkdir(exist_ok=True)
        for stale in folder.glob(".*.tmp.npz"):  # left by a killed run
            stale.unlink()
        digest = config_hash(config)
        data = to_dict(config)
        for seed in range(experiments):
            path = folder / f"seed-{seed:02d}.npz"
            if path.exists():
                try:
                    read_experiment(path, config.episodes, digest)
                    continue
                except CorruptResult as e:
                    print(f"mlac: recomputing {e}", file=stream)
            key = f"{name}/{path.stem}"
            jobs.append(Job(key, data, seed, cost=cost(config) if cost else 1.0))
            paths[key] = path
    return jobs, paths


def collect(
    out: Path, configs: dict[str, ExperimentConfig], experiments: int
) -> tuple[dict[str, np.ndarray], dict[str, dict[int, str]]]:
    """(returns, errors) of every configuration whose experiments 0..experiments-1 are all on
    disk: (experiments, episodes) arrays, a diverged experiment's row padded with NaN after
    the episodes it completed, and name -> seed -> why it diverged."""
    returns, errors = {}, {}
    for name, config in configs.items():
        digest = config_hash(config)
        rows = np.full((experiments, config.episodes), np.nan)
        diverged = {}
        for seed in range(experiments):
            path = out / name / f"seed-{seed:02d}.npz"
            try:
                values, _, error = read_experiment(path, config.episodes, digest)
            except CorruptResult:
                break
            rows[seed, : values.size] = values
            if error:
                diverged[seed] = error
        else:
            returns[name], errors[name] = rows, diverged
    return returns, errors


def record_run(manifest: Path, experiments: int, used: Executor, wall: float) -> None:
    """Notes the last run (experiments, executor, workers, wall time) in a JSON manifest."""
    data = json.loads(manifest.read_text())
    data["last_run"] = {
        "experiments": experiments,
        "executor": used.name,
        "workers": used.workers,
        "wall_time_s": wall,
    }
    atomic_write_text(manifest, json.dumps(data, indent=1) + "\n")
