"""``mlac train``: learning experiments over seeds, in parallel, with their results on disk."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import platform
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mlac.app import store
from mlac.app.curve import X_AXES, write_curve
from mlac.app.execute import DaskExecutor, Job, JobOutput, run_jobs
from mlac.app.experiment import write_agent_file
from mlac.app.results import atomic_write_text, config_hash, read_experiment, write_result
from mlac.app.tasks import resolve_config
from mlac.config import ExperimentConfig, to_dict


@dataclass
class TrainResult:
    """What ``train`` produced.

    Attributes:
      returns: Seed -> episode returns (shorter than ``episodes`` if it stopped early).
      errors: Seed -> why that experiment stopped early.
      wall_time: Seconds this call ran experiments.
      out: The output folder.
      missing: The seeds without a result (an interrupted run): ``config.json`` says
        ``"finished": false``, and the same call again runs them.
      resumed: The seeds whose results an earlier, unfinished call had written.
      video: The first seed's video (``video``), else None.
    """

    returns: dict[int, np.ndarray]
    errors: dict[int, str]
    wall_time: float
    out: Path
    missing: list[int] = field(default_factory=list)
    resumed: list[int] = field(default_factory=list)
    video: Path | None = None


#: The files a run folder holds (``train`` writes them; ``force`` removes earlier ones).
RUN_FILES = ("returns.csv", "config.json", "curve.png")
#: The run folder's results store (``mlac.app.store``): ``<out>/seeds/seed-SS.npz``, one
#: result file per seed, written as each experiment finishes; a rerun resumes from it.
STORE = "seeds"
#: The default output folder of ``mlac train`` (``run_folder``).
RUN_FOLDER = "runs/train/ENV/ALGO-APPROX-TUNING[-CONFIG]"


class RunFolderError(ValueError):
    """The output folder holds the results of another run (another configuration, or files
    of no run this version can resume)."""


def train(
    config: ExperimentConfig,
    seeds: Sequence[int],
    out: str | Path,
    workers: int | None = None,
    progress: bool = True,
    force: bool = False,
    scheduler: str | None = None,
    video: bool = False,
    stream=None,
    x_axis: str = "episode",
) -> TrainResult:
    """Runs one learning experiment per seed and writes the run folder.

    Writes ``returns.csv`` (seed, episode, return), ``config.json`` (the resolved
    configuration and its results digest, the seeds done and missing, versions, wall times,
    errors), ``curve.png`` (mean and 95 %
    bootstrap band over seeds, with the task's measured zero-action return and, where known,
    its optimum) and ``agent-seed<S>.npz`` per seed (the agent as it was at the start of its
    final episode, which ``mlac render`` replays).  The seeds are jobs of the execution layer
    (``mlac.app.execute``); each experiment is a pure function of (config, seed), so the
    results do not depend on the executor, ``workers`` or the order in which seeds finish.

    A run resumes: each seed's result is written to the run folder's results store as it
    arrives (``seeds/seed-SS.npz``, ``mlac.app.store``), and a call with the same
    configuration on the same folder runs only the seeds not there (the others, diverged
    ones included, are kept).  The folder's results are all the seeds of its store: a call
    with other seeds adds them (``returns.csv`` and the curve hold every seed).
    ``config.json`` is written first: until every seed has its result it says
    ``"finished": false`` and names the ``"missing_seeds"``, and an interrupted call says so
    on ``stream``.

    Args:
      config: The configuration; the fields its task implies are filled first
        (``mlac.app.tasks.resolve_config``) and recorded in ``config.json``.
      seeds: The experiments' seeds.
      out: The output folder (created).
      workers: Worker processes of the local Dask cluster, >= 1 (default: all cores, at
        most one per seed); 1 runs the seeds in this process.
      progress: Show a progress bar on stderr.
      force: Replace an earlier run's results in ``out``, also one of this configuration
        (which is otherwise resumed); without it, a run of another configuration is refused.
      scheduler: The address of a Dask scheduler to run the seeds on instead.
      video: Also render the first seed's final greedy episode (``agent-seed<S>.mp4``).
      stream: Where progress and notes go (stderr).
      x_axis: The curve's x axis: "episode", or "minutes" of simulated time (the paper's
        figures; ``mlac.app.curve.X_AXES``).

    Raises:
      RunFolderError: When ``out`` holds another run's results and ``force`` is not set.
      ValueError: For ``workers`` < 1, no seeds or an unknown ``x_axis``.
      SchedulerUnreachable: When ``scheduler`` does not answer.
    """
    out = Path(out)
    seeds = list(dict.fromkeys(seeds))
    stream = stream or sys.stderr
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if not seeds:
        raise ValueError("no seeds to run")
    if min(seeds) < 0:
        raise ValueError(f"seeds must be >= 0, got {min(seeds)}")
    if x_axis not in X_AXES:
        raise ValueError(f"unknown x axis {x_axis!r}; allowed: {', '.join(X_AXES)}")
    config = resolve_config(config)
    digest = config_hash(config)
    resumable, earlier = _earlier_run(out, digest)
    if earlier and not (resumable or force):
        raise RunFolderError(
            f"{out} holds the results of another run ({earlier[0].name}, ...: "
            f"{'another configuration' if resumable is False else 'not resumable'}); use "
            f"--force to replace them, or another --out"
        )
    # A scheduler is reached before anything on disk changes (--force discards a run).
    connected = DaskExecutor(scheduler) if scheduler is not None else None
    try:
        for path in earlier if force else ():
            shutil.rmtree(path) if path.is_dir() else path.unlink()
        out.mkdir(parents=True, exist_ok=True)
        # The folder's results are every seed in its store: those of earlier calls too.
        held = sorted(set(seeds) | _stored_seeds(out))
        found, paths = store.pending(out, {STORE: config}, max(held) + 1, stream)
        jobs = [dataclasses.replace(j, agent=True) for j in found if j.seed in set(held)]
        waiting = {job.seed for job in jobs}
        done = {
            s: read_experiment(_result(out, s), config.episodes, digest)
            for s in held
            if s not in waiting
        }
        earlier_wall = _earlier_wall_time(out) if done else 0.0  # a resumed run's calls
        _write_config(out, config, held, done, earlier_wall)  # "finished": false until all ran
    except BaseException:
        if connected is not None:
            connected.close()
        raise
    if done and jobs:
        print(
            f"mlac: resuming {out}: {len(done)} of {len(held)} seed(s) on disk, running "
            f"{len(jobs)}",
            file=stream,
        )
    start = time.perf_counter()
    outcomes: dict[int, JobOutput] = {}

    def keep(job: Job, output: JobOutput) -> None:
        outcomes[job.seed] = output
        if output.agent is not None:  # a diverged agent is no agent to replay
            write_agent_file(out / f"agent-seed{job.seed}.npz", output.agent)
        write_result(paths[job.key], output.result)  # last: a result means its agent is there

    interrupted: KeyboardInterrupt | None = None
    try:
        run_jobs(jobs, keep, workers, scheduler, progress, stream, connected)
    except KeyboardInterrupt as e:  # Ctrl-C, SIGTERM: the command's last line says it
        interrupted = e
        raise
    finally:  # an error stops the run; the seeds finished before it keep their results
        wall = time.perf_counter() - start
        total_wall = earlier_wall + wall
        for seed, output in outcomes.items():
            done[seed] = (output.returns, output.wall_time, output.error)
        returns = {seed: done[seed][0] for seed in sorted(done)}
        errors = {seed: done[seed][2] for seed in sorted(done) if done[seed][2]}
        missing = [seed for seed in held if seed not in done]
        if returns:
            _write_outputs(out, config, returns, x_axis)
            _write_config(out, config, held, done, total_wall)
        if missing:
            done_note = (
                f'{len(returns)} of {len(held)} seed(s) done; config.json says "finished": false'
            )
            if interrupted is not None:
                interrupted.kept = f"{out} is unfinished and kept ({done_note})"
            else:
                print(
                    f"mlac: {out} is unfinished ({done_note}); the same command runs the rest",
                    file=stream,
                )
    resumed = sorted(set(done) - set(outcomes))
    result = TrainResult(returns, errors, wall, out, missing, resumed)
    first = out / f"agent-seed{seeds[0]}.npz"
    if video and first.is_file():
        from mlac.app.render import render_agent

        result.video = render_agent(first, first.with_suffix(".mp4")).path
    return result


def _earlier_wall_time(out: Path) -> float:
    """The seconds the earlier calls of a resumed run spent (``config.json``), else 0."""
    try:
        wall = json.loads((out / "config.json").read_text()).get("wall_time_s", 0.0)
        return float(wall) if isinstance(wall, (int, float)) and math.isfinite(wall) else 0.0
    except (OSError, ValueError, AttributeError):
        return 0.0


def _stored_seeds(out: Path) -> set[int]:
    """The seeds with a result file in the run folder's store (valid or not)."""
    names = (path.stem for path in (out / STORE).glob("seed-*.npz"))
    return {int(name[5:]) for name in names if name[5:].isdigit()}


def _result(out: Path, seed: int) -> Path:
    """A seed's result file in the run folder's store (``mlac.app.store``'s naming)."""
    return out / STORE / f"seed-{seed:02d}.npz"


def _earlier_run(out: Path, digest: str) -> tuple[bool | None, list[Path]]:
    """(whether ``out`` holds a run of the configuration ``digest`` to resume -- True, of
    another -- False, or files of no readable run -- None; the files of that run)."""
    earlier = [out / name for name in (*RUN_FILES, STORE) if (out / name).exists()]
    earlier += sorted(out.glob("agent-seed*.*"))
    if not earlier:
        return True, []
    try:
        meta = json.loads((out / "config.json").read_text())
        return meta["config_hash"] == digest, earlier
    except (OSError, ValueError, KeyError, TypeError):  # an earlier version's, or none
        return None, earlier


def run_folder(
    config: ExperimentConfig,
    tuning: str,
    root: str | Path = "runs/train",
    config_file: str | Path | None = None,
) -> Path:
    """The default output folder of ``mlac train`` (``RUN_FOLDER``):
    ``<root>/ENV/ALGO-APPROX-TUNING[-FILE]``, from the resolved configuration.

    ENV is the environment as a folder name (``pendulum-swingup``,
    ``dm_control-cartpole-balance``, a model file's stem); ALGO the algorithm; APPROX the
    approximator kind of its roles (kinds joined by "+" where they differ, in role order);
    TUNING the preset the configuration started from; FILE the stem of the ``--config``
    file applied, if any (``best.toml``: ``mlac-llr-quick-best``), so that a tuning's
    result never meets the untuned run.
    """
    kinds = dict.fromkeys(getattr(config, role).kind for role in config.roles)
    name = f"{config.algo}-{'+'.join(kinds)}-{tuning}"
    if config_file is not None:
        name += f"-{Path(config_file).stem}"
    return Path(root) / env_folder(config.env) / name


def env_folder(env: str) -> str:
    """A folder name for an environment name."""
    import envs

    parsed = envs.registry.parse(env)
    if parsed.source == "mjcf":
        return Path(parsed.path).stem
    prefix = "dm_control-" if parsed.source == "dm_control" else ""
    return f"{prefix}{parsed.domain}-{parsed.task}"


def _write_config(out, config, seeds, done, wall) -> None:
    """``config.json``: the resolved configuration and its results digest, the seeds with a
    result, whether every seed has one (``finished``) and which do not (``missing_seeds``),
    wall times, why seeds diverged, and the versions."""
    meta = {
        "config": to_dict(config),
        "config_hash": config_hash(config),
        "finished": all(seed in done for seed in seeds),
        "seeds": sorted(done),
        "missing_seeds": [seed for seed in seeds if seed not in done],
        "wall_time_s": wall,  # every call's, a resumed run's earlier ones too
        "seed_wall_time_s": {str(s): done[s][1] for s in sorted(done)},
        "errors": {str(s): done[s][2] for s in sorted(done) if done[s][2]},
        "versions": versions(),
    }
    atomic_write_text(out / "config.json", json.dumps(meta, indent=2) + "\n")


def _write_outputs(out: Path, config: ExperimentConfig, returns, x_axis: str) -> None:
    """``returns.csv`` and ``curve.png`` of the seeds done."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["seed", "episode", "return"])
    for seed in sorted(returns):
        for episode, value in enumerate(returns[seed]):
            writer.writerow([seed, episode, repr(float(value))])
    atomic_write_text(out / "returns.csv", buffer.getvalue())
    write_curve(out / "curve.png", config, returns, x_axis)


def versions() -> dict[str, str]:
    """Versions of Python and the packages a result depends on."""
    from importlib import metadata

    found = {"python": platform.python_version()}
    for package in (__package__.partition(".")[0], "numpy", "numba", "mujoco", "dm-control"):
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[package] = "not installed"
    return found
