"""The results store of ``reproduce`` and ``sweep``: one result file per (configuration,
seed), ``<out>/<name>/seed-SS.npz``, written atomically as each experiment arrives; the jobs
still missing, and the results on disk.

A study (``mlac reproduce``) then consolidates its results into one file, ``returns.npz``
(one (experiments, episodes) array per configuration, NaN after the last episode of a
diverged experiment), with a ``results`` entry per configuration in its manifest
``study.json`` (the configuration's digest, the experiments held, why each diverged one
stopped, the wall times); the per-seed files are a working format, removed once
consolidated (``consolidate``).  A study resumes from both: an experiment held by the
consolidated file of its configuration's digest, or by a valid per-seed file, is done.
"""

from __future__ import annotations

import json
import os
import sys
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mlac.app.execute import Executor, Job
from mlac.app.results import CorruptResult, atomic_write_text, config_hash, read_experiment
from mlac.config import ExperimentConfig, to_dict

#: A study's consolidated results file and its manifest.
RESULTS, MANIFEST = "returns.npz", "study.json"


@dataclass(frozen=True)
class Stored:
    """A configuration's consolidated results (``read_consolidated``).

    Attributes:
      digest: The configuration's digest (``config_hash``) they were computed for.
      returns: (experiments, episodes), a diverged experiment's row NaN after its last
        episode.
      errors: Seed -> why that experiment diverged.
      wall_times: Seconds per experiment.
    """

    digest: str
    returns: np.ndarray
    errors: dict[int, str]
    wall_times: tuple[float, ...] = ()

    def holds(self, config: ExperimentConfig, digest: str | None = None) -> int:
        """How many experiments (seeds 0..n-1) of ``config`` these results hold (0 for
        another configuration)."""
        digest = config_hash(config) if digest is None else digest
        if digest != self.digest or self.returns.shape[1:] != (config.episodes,):
            return 0
        return self.returns.shape[0]

    def experiment(self, seed: int) -> tuple[np.ndarray, str | None]:
        """(returns of the episodes completed, why it diverged or None) of one seed."""
        row = self.returns[seed]
        return row[np.isfinite(row)], self.errors.get(seed)


def pending(
    out: Path,
    configs: dict[str, ExperimentConfig],
    experiments: int,
    stream=None,
    cost: Callable[[ExperimentConfig], float] | None = None,
    stored: dict[str, Stored] | None = None,
) -> tuple[list[Job], dict[str, Path]]:
    """The jobs of the (name, seed) pairs that are neither in ``stored`` (consolidated
    results, ``read_consolidated``) nor in result files on disk (a corrupt one is reported
    on ``stream`` and run again), and each job's file.  Creates the folders of the jobs and
    removes the temporary files a killed run left."""
    stream = stream or sys.stderr
    jobs, paths = [], {}
    for name, config in configs.items():
        folder = out / name
        for stale in folder.glob(".*.tmp.npz"):  # left by a killed run
            stale.unlink()
        digest = config_hash(config)
        data = to_dict(config)
        held = stored[name].holds(config, digest) if stored and name in stored else 0
        for seed in range(held, experiments):
            path = folder / f"seed-{seed:02d}.npz"
            if path.exists():
                try:
                    read_experiment(path, config.episodes, digest)
                    continue
                except CorruptResult as e:
                    print(f"mlac: recomputing {e}", file=stream)
            key = f"{name}/{path.stem}"
            folder.mkdir(exist_ok=True)
            jobs.append(Job(key, data, seed, cost=cost(config) if cost else 1.0))
            paths[key] = path
    return jobs, paths


def collect(
    out: Path,
    configs: dict[str, ExperimentConfig],
    experiments: int,
    stored: dict[str, Stored] | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, dict[int, str]]]:
    """(returns, errors) of every configuration whose experiments 0..experiments-1 are all on
    disk (in ``stored``, consolidated results, or in result files): (experiments, episodes)
    arrays, a diverged experiment's row padded with NaN after the episodes it completed, and
    name -> seed -> why it diverged."""
    returns, errors = {}, {}
    for name, config in configs.items():
        digest = config_hash(config)
        rows = np.full((experiments, config.episodes), np.nan)
        diverged = {}
        held = stored[name].holds(config, digest) if stored and name in stored else 0
        for seed in range(experiments):
            path = out / name / f"seed-{seed:02d}.npz"
            try:
                if seed < held:
                    values, error = stored[name].experiment(seed)
                else:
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


# ----------------------------------------------------------------------------- consolidated


def read_consolidated(out: Path, stream=None) -> dict[str, Stored]:
    """A study's consolidated results (``RESULTS`` with the ``results`` entries of its
    manifest ``MANIFEST``): name -> ``Stored``.  An unreadable file is reported on
    ``stream`` and read as none (its experiments run again unless per-seed files hold
    them)."""
    out = Path(out)
    try:
        entries = json.loads((out / MANIFEST).read_text()).get("results", {})
    except (OSError, ValueError):
        return {}
    if not entries:
        return {}
    found = {}
    try:
        with np.load(out / RESULTS, allow_pickle=False) as data:
            for name, entry in entries.items():
                if name not in data.files:
                    continue
                rows = np.asarray(data[name], np.float64)
                n = int(entry["experiments"])
                if rows.ndim != 2 or rows.shape[0] < n:
                    continue
                errors = {int(k): str(v) for k, v in entry.get("errors", {}).items()}
                walls = tuple(float(w) for w in entry.get("wall_time_s", ()))
                found[name] = Stored(str(entry["hash"]), rows[:n], errors, walls)
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as e:
        print(
            f"mlac: {out / RESULTS} is unreadable ({e}); its results are not used",
            file=stream or sys.stderr,
        )
        return {}
    return found


def consolidate(out: Path, names: Iterable[str] | None = None) -> Path:
    """Consolidates a study's results: for each configuration of ``names`` (default: every
    one of the manifest), the experiments 0..n-1 held by ``RESULTS`` or by per-seed files
    become one array of ``RESULTS`` and an entry of the manifest's ``results``; then the
    per-seed files of those experiments are removed.  Arrays of other configurations are
    kept; the file is rewritten only when an array changes.  Returns the file's path.

    The order makes it safe to interrupt: the arrays are written first (atomically), then the
    manifest (atomically), and only then are the per-seed files removed.
    """
    out = Path(out)
    manifest = out / MANIFEST
    data = json.loads(manifest.read_text())
    configs = data.get("configs", {})
    stored = read_consolidated(out)
    path = out / RESULTS
    arrays: dict[str, np.ndarray] = {}
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as old:
                arrays = {k: old[k] for k in old.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            arrays = {}
    results = data.setdefault("results", {})
    changed, held = False, {}
    for name in configs if names is None else names:
        if name not in configs:
            continue
        digest = configs[name]["hash"]
        episodes = int(configs[name]["config"]["episodes"])
        rows, errors, walls = [], {}, []
        previous = stored.get(name)
        if previous is not None and previous.digest == digest:
            if previous.returns.shape[1:] == (episodes,):
                rows = list(previous.returns)
                errors = dict(previous.errors)
                walls = list(previous.wall_times)
        while True:
            seed = len(rows)
            try:
                values, wall, error = read_experiment(
                    out / name / f"seed-{seed:02d}.npz", episodes, digest
                )
            except CorruptResult:
                break
            row = np.full(episodes, np.nan)
            row[: values.size] = values
            rows.append(row)
            walls.append(wall)
            if error:
                errors[seed] = error
        if not rows:
            continue
        array = np.array(rows, dtype=np.float64)
        if name not in arrays or not np.array_equal(arrays[name], array, equal_nan=True):
            arrays[name], changed = array, True
        results[name] = {
            "hash": digest,
            "experiments": len(rows),
            "errors": {str(k): v for k, v in sorted(errors.items())},
            "wall_time_s": walls if len(walls) == len(rows) else [],
        }
        held[name] = len(rows)
    if changed:
        tmp = out / f".{RESULTS}.{os.getpid()}.tmp.npz"
        np.savez_compressed(tmp, **arrays)
        tmp.replace(path)
    atomic_write_text(manifest, json.dumps(data, indent=1) + "\n")
    for name, n in held.items():
        folder = out / name
        for seed in range(n):
            (folder / f"seed-{seed:02d}.npz").unlink(missing_ok=True)
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()
    return path
