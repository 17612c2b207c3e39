"""``mlac reproduce``: the paper's two Table I studies (``mlac.app.paper``), resumable, then
figures and the report."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mlac import config as cfg
from mlac import registry
from mlac.app import paper, store
from mlac.app.execute import Job, JobOutput, run_jobs
from mlac.app.results import (
    atomic_write_text,
    config_hash,
    write_result,
)
from mlac.app.store import collect, pending, record_run
from mlac.app.tasks import configure
from mlac.config import ExperimentConfig, to_dict

#: The study's (algorithm, approximator) pairs: the paper's own (``mlac.app.paper``), never
#: every registered algorithm.
COMBINATIONS = list(paper.COMBINATIONS)


def _cost(config: ExperimentConfig) -> float:
    """Relative cost per step (the algorithm's, ``mlac.registry``, times the approximator's,
    measured with ``mlac bench``): the slow experiments start first."""
    approx = registry.approximator_of(config.critic).name
    return registry.algorithm(config.algo).cost * paper.APPROXIMATOR_COST.get(approx, 1.0)


class StudyError(ValueError):
    """The output folder holds another study, or the study's options are bad."""


@dataclass
class StudyResult:
    """The outcome of ``run_study``.

    Attributes:
      returns: ``<tuning>_<algo>_<approx>`` -> (experiments, episodes) returns, for the
        configurations whose experiments are all on disk; a diverged experiment's row holds
        the episodes it completed, then NaN.
      errors: ``<tuning>_<algo>_<approx>`` -> seed -> why that experiment diverged.
      wall_time: Seconds this call spent running experiments.
      ran: Number of experiments this call ran (the others were already on disk).
    """

    returns: dict[str, np.ndarray]
    errors: dict[str, dict[int, str]]
    wall_time: float
    ran: int


def study_names(tunings: Sequence[str], future_work: bool = False) -> list[str]:
    """The study's configuration names for ``tunings``: Table I's, then with
    ``future_work`` the paper's future work (``paper.FUTURE_CONFIGURATIONS``)."""
    names = [paper.name(t, a, b) for t in tunings for a, b in COMBINATIONS]
    if future_work:
        names += [n for n in paper.FUTURE_CONFIGURATIONS if paper.parse(n)[0] in tunings]
    return names


def study_configs(
    tunings: Sequence[str],
    episodes: int,
    overrides: Sequence[tuple[str, object]] = (),
    future_work: bool = False,
) -> dict[str, ExperimentConfig]:
    """The study's configurations by name ``<tuning>_<algo>_<approx>`` (``study_names``),
    resolved: Table I (or the future work's presets and a variant's fields), with each
    (dotted name, value) of ``overrides`` set in every configuration that has the field; an
    ``env`` override moves the presets to that environment (``configure``).

    Raises:
      ConfigError: When no configuration has an override's field, or its value is bad.
      ValueError: For an environment that cannot be built.
    """
    names = study_names(tunings, future_work)
    # A field that none of the study's configurations has: one clear error, here.
    cfg.set_where_present({n: cfg.preset(*_algo_approx_tuning(n)) for n in names}, overrides)

    def configured(name: str) -> ExperimentConfig:
        fields = paper.variant_fields(name)

        def apply(config: ExperimentConfig) -> ExperimentConfig:
            config = cfg.set_field(config, "episodes", episodes)
            for field, value in _present(config, overrides):
                config = cfg.set_field(config, field, value)
            for field, value in fields.items():  # a variant's fields last: what its name says
                config = cfg.set_field(config, field, value)
            return config

        return configure(*_algo_approx_tuning(name), apply)

    return {n: configured(n) for n in names}


def _algo_approx_tuning(name: str) -> tuple[str, str, str]:
    tuning, algo, approx = paper.parse(name)
    return algo, approx, tuning


def _present(
    config: ExperimentConfig, overrides: Sequence[tuple[str, object]]
) -> list[tuple[str, object]]:
    """The overrides of fields ``config`` has (an optional role's, such as MLAC's reward
    model, count)."""
    names = set(cfg.field_names(config))
    optional = registry.algorithm(config.algo).optional_roles
    return [(n, v) for n, v in overrides if n in names or n.split(".")[0] in optional]


def _check_manifest(out: Path, configs: dict[str, ExperimentConfig], force: bool) -> None:
    """Refuses a folder that holds results of other configurations (unless ``force``)."""
    manifest = out / "study.json"
    data = json.loads(manifest.read_text()) if manifest.is_file() else {}
    saved = data.get("configs", {})
    different = [
        name
        for name, config in configs.items()
        if name in saved and saved[name]["hash"] != config_hash(config)
    ]
    if different and not force:
        raise StudyError(
            f"{out} holds results of different configurations for {', '.join(different)}; "
            f"use another --out, or --force to discard them"
        )
    for name in different:
        for f in (out / name).glob("seed-*.npz"):
            f.unlink()
        data.get("results", {}).pop(name, None)  # the consolidated results of the old one
    saved.update(
        {name: {"hash": config_hash(c), "config": to_dict(c)} for name, c in configs.items()}
    )
    out.mkdir(parents=True, exist_ok=True)
    data["configs"] = saved
    atomic_write_text(manifest, json.dumps(data, indent=1) + "\n")


def run_study(
    out: str | Path,
    tunings: Sequence[str] = paper.TUNINGS,
    experiments: int = 30,
    episodes: int = 600,
    workers: int | None = None,
    force: bool = False,
    progress: bool = True,
    stream=None,
    overrides: Sequence[tuple[str, object]] = (),
    scheduler: str | None = None,
    future_work: bool = False,
) -> StudyResult:
    """Runs every experiment of the study that is not already on disk.

    ``overrides``: (dotted name, value) pairs set in every configuration (``--set``);
    ``future_work``: the paper's future work too (``paper.FUTURE_CONFIGURATIONS``).
    The experiments are jobs of the execution layer (``mlac.app.execute``): on a local Dask
    cluster of ``workers`` processes (default: all cores), in this process (``workers`` 1),
    or on the Dask scheduler at ``scheduler``; each result file is written here as it
    arrives, and none depends on where or in what order its experiment ran.

    Each finished experiment is one small file ``<out>/<name>/seed-XX.npz`` written
    atomically, so an interrupted study resumes where it stopped; a corrupt or truncated
    file is reported by name and recomputed.  The experiments ``consolidate`` moved into
    ``returns.npz`` count as done (``mlac.app.store``).  An experiment that diverges is a result as
    well: its file holds the episodes it completed and why it stopped, and the report counts
    it.  Any other error (a configuration or programming error) stops the study at once
    with its message; the experiments already written stay.

    Raises:
      StudyError: When ``out`` holds results of other configurations (and not ``force``).
    """
    for t in tunings:
        if t not in paper.TUNINGS:
            raise StudyError(f"unknown tuning {t!r}; allowed: {', '.join(paper.TUNINGS)}")
    if experiments < 1 or episodes < 1:
        raise StudyError(f"experiments and episodes must be >= 1, got {experiments}, {episodes}")
    stream = stream or sys.stderr
    out = Path(out)
    configs = study_configs(tunings, episodes, overrides, future_work)
    _check_manifest(out, configs, force)
    stored = store.read_consolidated(out, stream)
    jobs, paths = pending(out, configs, experiments, stream, _cost, stored)

    def write(job: Job, output: JobOutput) -> None:
        write_result(paths[job.key], output.result)

    start = time.perf_counter()
    used = run_jobs(jobs, write, workers, scheduler, progress, stream)
    wall = time.perf_counter() - start
    if jobs:
        record_run(out / "study.json", len(jobs), used, wall)
    returns, errors = collect(out, configs, experiments, stored)
    return StudyResult(returns, errors, wall, len(jobs))


def consolidate(out: Path, returns: dict[str, np.ndarray] | None = None) -> Path:
    """Consolidates the study's results into ``returns.npz`` (``mlac.app.store.consolidate``):
    one (experiments, episodes) array per configuration of ``returns`` (its names; None:
    every configuration of the study), NaN after the last episode of a diverged experiment,
    holding every experiment on disk (more than ``returns`` where an earlier call ran
    more); the per-seed files it holds are removed.  Returns the file's path."""
    return store.consolidate(Path(out), None if returns is None else list(returns))


def reproduce(
    out: str | Path,
    tunings: Sequence[str] = paper.TUNINGS,
    experiments: int = 30,
    episodes: int = 600,
    reference: str | Path | None = None,
    **options,
) -> tuple[StudyResult, Path | None]:
    """``mlac reproduce``: runs (or resumes) the study (``run_study``, which takes
    ``options``), consolidates its results into ``returns.npz`` and writes the figures,
    ``metrics.csv`` and ``REPORT.md``, compared with the authors' code's runs in the folder
    ``reference`` (None: no comparison).  Returns the study's result and the report's path
    (None when no configuration is complete)."""
    from mlac.app.report import load_reference_runs, write_report

    out = Path(out)
    result = run_study(out, tunings, experiments, episodes, **options)
    if not result.returns:
        return result, None
    consolidate(out, result.returns)
    runs = load_reference_runs(Path(reference)) if reference else None
    return result, write_report(out, result.returns, runs, errors=result.errors)
