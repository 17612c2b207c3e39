"""``mlac tune``'s search: Optuna trials of K learning experiments each, run as jobs of the
execution layer, in a study kept in a real database; then the best configuration and the
starting one confirmed on fresh seeds.

A trial is K experiments (seeds 0..K-1) of one configuration: the starting configuration
with the trial's values (``space.Space``).  Its value is the mean over them of the
criterion -- the mean return of the first or last 50 learning episodes (the paper's
``first50``/``last50``), the greedy final episode (``final``) or the mean of greedy
evaluation episodes after learning (``evaluation``) -- a diverged experiment counting as the
task's failure level (``mlac.app.yardsticks``).  Several trials run at once so that every
worker is busy (``mlac.app.execute.Stream``).

Every experiment is one result file, ``<out>/experiments/<digest>/seed-SSSS.npz``, named by
its configuration's digest and written as it arrives, so a trial asked again (after a kill,
or a configuration sampled twice) reuses what finished.  The study is Optuna's RDB storage:
by default an SQLite file, ``<out>/tuning.db``, that one ``mlac tune`` at a time may use (a
second is refused: SQLite is not for concurrent writers, Optuna's documentation says); any
SQLAlchemy URL (``postgresql://...``) for a shared database, where several processes may
tune one study at once, each trial's heartbeat telling the others that it is alive.  A
killed tuning, restarted with the same output folder, resumes: its finished trials stay,
the trials it left running are failed and asked again with the same values.

With ``prune``, a trial reports intermediate values as its experiments run: step
k * blocks + b is the mean of the criterion of experiments 0..k-1 and the running value of
experiment k after its b-th block of episodes (``block`` episodes each; the mean of its
first 50 episodes for ``first50``, of its latest 50 otherwise); a pruned trial's jobs still
running are cancelled.

The confirmation (``confirm``): the best trial's configuration and the starting one on M
fresh seeds (``CONFIRM_SEED`` onwards, never searched on), compared paired, seed by seed.
The best of N trials was chosen on the seeds it was searched on, so its search value is
biased upwards; the confirmed value is the one to quote.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mlac.app import analysis, execute, yardsticks
from mlac.app.benchmark.tasks import HOLDS
from mlac.app.experiment import write_agent_file
from mlac.app.results import CorruptResult, atomic_write_text, config_hash, write_result
from mlac.app.results import read_experiment as read_result
from mlac.app.tune.space import Space
from mlac.config import ExperimentConfig, to_dict

#: The criteria a trial may be judged by.
CRITERIA = ("first50", "last50", "final", "evaluation")
#: Optuna samplers by name.
SAMPLERS = ("tpe", "cmaes", "random")
#: Evaluation episodes of an experiment judged by ``evaluation``.
EVALUATION_EPISODES = 10
#: The first seed of the confirmation (the search's are 0..K-1).
CONFIRM_SEED = 1000
#: The study's database file in the output folder (the default storage) and the manifest.
DATABASE, MANIFEST = "tuning.db", "tune.json"
#: Seconds between a running trial's heartbeats on a shared (non-SQLite) storage.
HEARTBEAT_S = 60
#: Window of the running value of a trial's experiment (the paper's 50 episodes).
RUNNING_WINDOW = analysis.WINDOW


class TuneError(ValueError):
    """A tuning that cannot run as asked: a bad request, storage or study."""


@dataclass(frozen=True)
class Request:
    """What to tune.

    Attributes:
      label: The starting configuration in words (e.g. ``MLAC-LLR on pendulum/swingup``).
      base: The starting configuration, resolved.
      start: The fields the user set on the preset to get it (dotted name -> value: the
        environment, ``--config``, ``--set``), which ``best.toml`` repeats.
      make: Dotted field name -> value (a trial's) -> the resolved configuration.
      space: The search space.
      trials: Trials of the study (those finished or pruned count; a resumed study runs
        only the rest).
      experiments: Experiments (seeds 0..K-1) per trial.
      criterion: One of ``CRITERIA``.
      sampler: One of ``SAMPLERS``.
      prune: Whether to prune trials on their intermediate values.
      confirm: Fresh seeds of the confirmation (0: none).
      seed: The sampler's seed.
    """

    label: str
    base: ExperimentConfig
    start: dict
    make: Callable[[dict], ExperimentConfig] = field(repr=False)
    space: Space
    trials: int = 20
    experiments: int = 5
    criterion: str = "last50"
    sampler: str = "tpe"
    prune: bool = False
    confirm: int = 30
    seed: int = 0

    @property
    def evaluation(self) -> int:
        return EVALUATION_EPISODES if self.criterion == "evaluation" else 0

    @property
    def block(self) -> int:
        """Episodes per block of a trial's intermediate values (a tenth of the budget)."""
        return max(1, self.base.episodes // 10)

    @property
    def blocks(self) -> int:
        """Blocks per experiment: the steps of one experiment's intermediate values."""
        return math.ceil(self.base.episodes / self.block)

    def identity(self) -> dict:
        """What a study must agree on to be resumed (its ``mlac`` user attribute)."""
        return {
            "start": config_hash(self.base),
            "space": self.space.to_json(),
            "criterion": self.criterion,
            "experiments": self.experiments,
        }

    def check(self) -> None:
        if self.criterion not in CRITERIA:
            raise TuneError(f"criterion must be one of {', '.join(CRITERIA)}, got "
                            f"{self.criterion!r}")  # fmt: skip
        if self.sampler not in SAMPLERS:
            raise TuneError(f"sampler must be one of {', '.join(SAMPLERS)}, got "
                            f"{self.sampler!r}")  # fmt: skip
        for name in ("trials", "experiments"):
            if getattr(self, name) < 1:
                raise TuneError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.confirm < 0:
            raise TuneError(f"confirm must be >= 0, got {self.confirm}")
        if self.criterion in ("first50", "last50") and self.base.episodes < 2:
            raise TuneError(f"{self.criterion} needs at least 2 episodes per experiment")


# ----------------------------------------------------------------------------- results


class Store:
    """The experiments of a tuning: one result file per (configuration digest, seed)."""

    def __init__(self, folder: Path, evaluation: int) -> None:
        self.folder, self.evaluation = folder, evaluation

    def name(self, config: ExperimentConfig) -> str:
        digest = config_hash(config)
        return digest if not self.evaluation else f"{digest}-evaluation{self.evaluation}"

    def path(self, config: ExperimentConfig, seed: int) -> Path:
        return self.folder / self.name(config) / f"seed-{seed:04d}.npz"

    def agent_path(self, config: ExperimentConfig, seed: int) -> Path:
        """The agent file beside a result file (kept where the final episode is tested)."""
        path = self.path(config, seed)
        return path.with_name(f"agent-{path.name}")

    def read(self, config: ExperimentConfig, seed: int, agent: bool = False) -> Outcome | None:
        """The experiment on disk, or None (missing or corrupt, or without the agent file
        asked for: run it again)."""
        path = self.path(config, seed)
        if not path.is_file():
            return None
        try:
            returns, _, error = read_result(path, config.episodes, config_hash(config))
            evaluation = None
            if self.evaluation:
                with np.load(path, allow_pickle=False) as data:
                    evaluation = np.asarray(data["evaluation"], np.float64)
                if error is None and evaluation.size != self.evaluation:
                    return None
        except (CorruptResult, OSError, KeyError, ValueError):
            return None
        if agent and error is None and not self.agent_path(config, seed).is_file():
            return None
        return Outcome(returns, evaluation, error)

    def write(self, config: ExperimentConfig, seed: int, output: execute.JobOutput) -> Outcome:
        path = self.path(config, seed)
        path.parent.mkdir(parents=True, exist_ok=True)
        saved = path.parent / "config.json"
        if not saved.is_file():
            atomic_write_text(saved, json.dumps(to_dict(config), indent=1) + "\n")
        if output.agent is not None:
            write_agent_file(self.agent_path(config, seed), output.agent)
        write_result(path, output.result)
        evaluation = output.result.get("evaluation")
        return Outcome(output.returns, evaluation, output.error)


@dataclass(frozen=True)
class Outcome:
    """One experiment: its returns, evaluation returns (or None), why it diverged (or None)."""

    returns: np.ndarray
    evaluation: np.ndarray | None
    error: str | None


def value_of(criterion: str, outcome: Outcome, failure: float) -> float:
    """An experiment's value by ``criterion``; the failure level for a diverged one."""
    if outcome.error:
        return failure
    if criterion == "evaluation":
        value = float(np.mean(outcome.evaluation))
    else:
        value = float(analysis.window(outcome.returns, criterion)[0])
    return value if math.isfinite(value) else failure


def running_value(criterion: str, returns: np.ndarray) -> float:
    """An unfinished experiment's value so far: the mean of its first 50 episodes
    (``first50``), else of its latest 50."""
    window = returns[:RUNNING_WINDOW] if criterion == "first50" else returns[-RUNNING_WINDOW:]
    return float(np.mean(window))


# ----------------------------------------------------------------------------- storage


def default_storage(out: Path) -> str:
    return f"sqlite:///{(out / DATABASE).resolve()}"


def sqlite_file(url: str) -> Path | None:
    """The database file of an SQLite URL, else None."""
    prefix = "sqlite:///"
    return Path(url[len(prefix) :]) if url.startswith(prefix) else None


def open_storage(url: str):
    """Optuna's RDB storage at ``url`` (a heartbeat on shared databases).

    Raises:
      TuneError: When the database cannot be reached or the URL is malformed.
    """
    import optuna

    kwargs = {}
    if not url.startswith("sqlite:"):  # shared: heartbeats tell stale trials, retried
        retry = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None)
        name = "heartbeat_stale_trial_callback" if retry else "failed_trial_callback"
        retry = retry or optuna.storages.RetryFailedTrialCallback
        kwargs = {
            "heartbeat_interval": HEARTBEAT_S,
            "grace_period": 3 * HEARTBEAT_S,
            name: _quietly(lambda: retry(max_retry=3)),
            "engine_kwargs": {"connect_args": _connect_timeout(url)},
        }
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Optuna's ExperimentalWarning on heartbeats
            return optuna.storages.RDBStorage(url, **kwargs)
    except Exception as e:  # sqlalchemy's errors, a missing driver, a bad URL
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise TuneError(
            f"cannot open the study storage {url!r} ({type(e).__name__}: {reason}); give an "
            f"SQLAlchemy URL of a reachable database, e.g. sqlite:///tuning.db or "
            f"postgresql://USER@HOST/DB"
        ) from None


def _quietly(make: Callable):
    """``make()`` without Optuna's ExperimentalWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return make()


def _connect_timeout(url: str) -> dict:
    if url.startswith(("postgresql", "mysql")):
        return {"connect_timeout": 10}
    return {}


@contextlib.contextmanager
def exclusive(url: str) -> Iterator[None]:
    """Holds the lock of an SQLite study file (``<file>.lock``) for one ``mlac tune`` at a
    time: a second is refused.  Other storages take concurrent processes.

    Raises:
      TuneError: When another process holds it.
    """
    path = sqlite_file(url)
    if path is None:
        yield
        return
    import fcntl

    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.seek(0)
            holder = lock.read().strip() or "another process"
            raise TuneError(
                f"another mlac tune ({holder}) is using the study file {path}; SQLite takes "
                f"one writer at a time: wait for it, or tune many processes at once on a "
                f"shared database (--storage postgresql://...)"
            ) from None
        lock.seek(0)
        lock.truncate()
        lock.write(f"pid {os.getpid()}\n")
        lock.flush()
        yield


def sampler_of(name: str, seed: int):
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, constant_liar=True)
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.RandomSampler(seed=seed)


def check_study(request: Request, storage, name: str) -> bool:
    """Whether the study ``name`` exists in ``storage`` (nothing is written).

    Raises:
      TuneError: When it exists with another space, starting configuration, criterion or
        number of experiments.
    """
    import optuna

    found = {s.study_name: s for s in optuna.get_all_study_summaries(storage)}
    if name not in found:
        return False
    identity = request.identity()
    earlier = found[name].user_attrs.get("mlac")
    if earlier != identity:
        differs = [k for k in identity if (earlier or {}).get(k) != identity[k]]
        raise TuneError(
            f"the study {name!r} exists in this storage with another "
            f"{', '.join(differs) or 'origin (not made by mlac tune)'}; give another --study "
            f"(or --out), or the same space, configuration, criterion and experiments to "
            f"resume it"
        )
    return True


def load_study(request: Request, storage, name: str):
    """The study ``name`` in ``storage``, created (with the starting configuration enqueued
    as its first trial) if it is not there.

    Raises:
      TuneError: When a study of that name exists with another space, starting
        configuration, criterion or number of experiments.
    """
    import optuna

    # Not before the trial's first experiment has run its whole budget (step ``blocks``):
    # a running value a few blocks into one experiment predicts its end too poorly (pruned
    # from step 1, 48 of 60 cart-pole trials were, with every trial after the 30th).
    pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=request.blocks)
    if not request.prune:
        pruner = optuna.pruners.NopPruner()
    sampler = sampler_of(request.sampler, request.seed)
    if check_study(request, storage, name):
        return optuna.load_study(study_name=name, storage=storage, sampler=sampler,
                                 pruner=pruner)  # fmt: skip
    study = optuna.create_study(storage=storage, study_name=name, direction="maximize",
                                sampler=sampler, pruner=pruner)  # fmt: skip
    study.set_user_attr("mlac", request.identity())
    study.set_user_attr("label", request.label)
    start = request.space.params_of(request.base)
    if start:
        study.enqueue_trial(start, user_attrs={"start": True})
    return study


def _resume(study, storage, url: str, stream) -> None:
    """Trials a stopped tuning left running: failed and asked again with their values (an
    SQLite study: this process holds its lock, so they are nobody's), or by their heartbeat
    (a shared database). A trial killed inside Optuna's ask, before its values were
    suggested, is asked again with its enqueued values if it had any (the start, a retry),
    else only failed: the resumed search samples a new one in its place.  A study that
    holds trials already says what it resumes: its finished trials, and how many trials
    an earlier call left unfinished were failed and are asked again."""
    import optuna
    from optuna.trial import TrialState

    if sqlite_file(url) is None:
        optuna.storages.fail_stale_trials(study)
    else:
        for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            study.tell(trial.number, state=TrialState.FAIL)
            # An enqueued trial (the start, a retry) holds its values in fixed_params until
            # Optuna's ask has suggested them one by one into params: a kill may land
            # between.
            values = {**trial.system_attrs.get("fixed_params", {}), **trial.params}
            if values:  # else never sampled nor enqueued: the search samples a new one
                study.enqueue_trial(values, user_attrs=_retry_attrs(trial))
    trials = study.get_trials(deepcopy=False)
    if any(t.state != TrialState.WAITING or "retry_of" in t.user_attrs for t in trials):
        failed = sum(t.state == TrialState.FAIL for t in trials)
        again = sum(t.state == TrialState.WAITING and "retry_of" in t.user_attrs
                    for t in trials)  # fmt: skip
        print(f"mlac: resuming the study: {_finished_trials(study)} finished trial(s) kept; "
              f"{failed} failed (stopped before their end), {again} waiting to be asked "
              f"again with their values (their finished experiments are kept)",
              file=stream)  # fmt: skip


# ----------------------------------------------------------------------------- search


@dataclass
class _Trial:
    """A running trial: its Optuna trial, configuration, job keys and what has come."""

    trial: object
    config: ExperimentConfig
    keys: list[str]
    failure: float
    outcomes: dict[int, Outcome] = field(default_factory=dict)
    step: int = 0


@dataclass
class Result:
    """The outcome of ``tune``.

    Attributes:
      study: The Optuna study.
      ran: Experiments this call ran.
      wall_time: Seconds this call took.
      confirmation: The confirmation (``Confirmation``), or None (``confirm`` 0, or no
        finished trial).
    """

    study: object
    ran: int
    wall_time: float
    confirmation: Confirmation | None = None


@dataclass(frozen=True)
class Confirmation:
    """The best trial's configuration and the starting one on fresh seeds.

    Attributes:
      trial: The best trial's number.
      values: Its values (dotted field -> value).
      seeds: The fresh seeds.
      best, start: Per seed, the criterion's value of each.
      best_final, start_final: Per seed, the greedy final episode's return of each.
      search_value: The best trial's value on the search's seeds.
      best_holds, start_holds: Per seed, whether the greedy final episode passes the task's
        hold test (``mlac.app.benchmark.tasks.HOLDS``: the cart-pole), else empty.
      hold: The hold test in words, else "".
    """

    trial: int
    values: dict
    seeds: tuple[int, ...]
    best: np.ndarray
    start: np.ndarray
    best_final: np.ndarray
    start_final: np.ndarray
    search_value: float
    best_holds: tuple[bool, ...] = ()
    start_holds: tuple[bool, ...] = ()
    hold: str = ""


class _Runner:
    """Jobs on a stream for trials and the confirmation, results into the store."""

    def __init__(self, request: Request, store: Store, stream: execute.Stream) -> None:
        self.request, self.store, self.stream = request, store, stream
        self.configs: dict[str, tuple[ExperimentConfig, int]] = {}
        self.running: dict[str, list[float]] = {}  # key -> returns so far (``Block``s)
        self.ran = 0

    def block(self, event: execute.Block) -> None:
        """Places a block's returns at their episodes (of the current run of its key)."""
        if event.key not in self.configs:
            return
        returns = self.running.setdefault(event.key, [])
        start = event.done - len(event.returns)
        if start <= len(returns):
            returns[start:] = event.returns

    def key(self, config: ExperimentConfig, seed: int) -> str:
        return f"{self.store.name(config)}/seed-{seed:04d}"

    def start(
        self, config: ExperimentConfig, seed: int, agent: bool = False
    ) -> tuple[str, Outcome | None]:
        """Submits an experiment (keeping its agent file if ``agent``) unless it is on disk
        or running; its key and what is on disk."""
        key = self.key(config, seed)
        found = self.store.read(config, seed, agent)
        if found is None and key not in self.configs:
            self.configs[key] = (config, seed)
            self.running.pop(key, None)
            data = to_dict(config)
            self.stream.submit(execute.Job(key, data, seed, agent=agent,
                                           evaluation=self.request.evaluation,
                                           block=self.request.block))  # fmt: skip
        return key, found

    def finished(self, event: execute.Done) -> Outcome | None:
        config, seed = self.configs.pop(event.job.key)
        self.running.pop(event.job.key, None)
        if event.output is None:
            return None
        self.ran += 1
        return self.store.write(config, seed, event.output)


def failure_level(config: ExperimentConfig, experiments: int) -> float:
    """The failure level of ``config``'s task on the search's seeds (``yardsticks``)."""
    return yardsticks.measure(config, range(experiments)).failure


def tune(
    request: Request,
    out: str | Path,
    storage: str | None = None,
    study_name: str = "mlac-tune",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    stream=None,
) -> Result:
    """Runs (or resumes) the study until it holds ``request.trials`` finished trials, then
    the confirmation; writes the manifest (``tune.json``).  The report is
    ``mlac.app.tune.report``'s.

    Raises:
      TuneError: For a bad request, an unreachable storage, a study of another space, or
        an SQLite study another process is using.
      SchedulerUnreachable: When ``scheduler`` does not answer.
    """
    import optuna

    request.check()
    stream = stream or sys.stderr
    out = Path(out)
    url = storage or default_storage(out)
    existing = sqlite_file(url)
    if storage is not None or (existing is not None and existing.is_file()):
        check_study(request, open_storage(url), study_name)  # before anything is written
    connected = execute.DaskExecutor(scheduler) if scheduler is not None else None
    try:
        out.mkdir(parents=True, exist_ok=True)
        with exclusive(url):
            handle = open_storage(url)
            optuna.logging.set_verbosity(optuna.logging.WARNING)
            study = load_study(request, handle, study_name)
            _write_manifest(out, request, url, study_name)
            if any(t.state.name != "WAITING" for t in study.trials):
                # a resumed study draws afresh: seeded by the seed and the trials it holds
                study.sampler = sampler_of(request.sampler, request.seed + len(study.trials))
            _resume(study, handle, url, stream)
            start = time.perf_counter()
            store = Store(out / "experiments", request.evaluation)
            total = _episodes_left(study, request)
            runner = None
            try:
                with execute.stream(workers, None, total, progress, stream, connected) as s:
                    connected = None  # the stream closes it
                    runner = _Runner(request, store, s)
                    _search(study, handle, url, request, runner)
                    confirmation = _confirm(study, request, runner)
            except BaseException as e:  # stopped (Ctrl-C, SIGTERM) or failed: count what ran
                ran = runner.ran if runner is not None else 0
                if runner is not None:
                    _note_run(out, ran, time.perf_counter() - start, None, stopped=True)
                if isinstance(e, KeyboardInterrupt):  # the command's last line (mlac.errors)
                    e.finished = ran
                    e.kept = (
                        f"the study ({_finished_trials(study)} finished trial(s)) and its "
                        f"experiments ({ran} finished by this call) are kept in {out}"
                    )
                raise
            wall = time.perf_counter() - start
            _note_run(out, runner.ran, wall, confirmation)
            return Result(study, runner.ran, wall, confirmation)
    finally:
        if connected is not None:
            connected.close()


def _episodes_left(study, request: Request) -> int:
    runs = max(0, request.trials - _finished_trials(study)) * request.experiments
    return (runs + 2 * request.confirm) * request.base.episodes


def _finished_trials(study) -> int:
    from optuna.trial import TrialState

    states = (TrialState.COMPLETE, TrialState.PRUNED)
    return len(study.get_trials(deepcopy=False, states=states))


def _search(study, storage, url: str, request: Request, runner: _Runner) -> None:
    """Asks trials until the study holds ``request.trials`` finished ones, keeping every
    worker busy.  Interrupted, it fails its running trials and asks them again (enqueued
    with their values) for the next run."""
    from optuna.trial import TrialState

    distributions = request.space.distributions()
    active: list[_Trial] = []
    waiting: dict[str, list[tuple[_Trial, int]]] = {}
    failures: dict[str, float] = {}
    beat = time.monotonic()
    shared = sqlite_file(url) is None

    def tell(t: _Trial, *args, **kwargs) -> None:
        active.remove(t)
        study.tell(t.trial, *args, skip_if_finished=True, **kwargs)  # another process's FAIL

    def finish(t: _Trial) -> None:
        values = [value_of(request.criterion, t.outcomes[i], t.failure)
                  for i in range(request.experiments)]  # fmt: skip
        t.trial.set_user_attr("values", values)
        t.trial.set_user_attr("diverged", sum(1 for o in t.outcomes.values() if o.error))
        tell(t, float(np.mean(values)))

    def prune(t: _Trial) -> None:
        tell(t, state=TrialState.PRUNED)
        orphans = []
        for key in t.keys:
            waiting[key] = [(o, i) for o, i in waiting.get(key, []) if o is not t]
            if not waiting[key]:
                orphans.append(key)
        runner.stream.cancel([k for k in orphans if k in runner.configs])

    def so_far(t: _Trial, k: int, episodes: int) -> float | None:
        """Experiment k's running value after ``episodes`` episodes, if it has them."""
        if k in t.outcomes:
            outcome = t.outcomes[k]
            if outcome.error and outcome.returns.size < episodes:
                return t.failure
            return running_value(request.criterion, outcome.returns[:episodes])
        returns = runner.running.get(t.keys[k], [])
        if len(returns) >= episodes:
            return running_value(request.criterion, np.array(returns[:episodes]))
        return None

    def advance(t: _Trial) -> None:
        """Reports the intermediate values now known; prunes or finishes the trial."""
        if len(t.outcomes) == request.experiments:
            finish(t)
            return
        if not request.prune:
            return
        block, blocks = request.block, request.blocks
        while True:
            k, b = divmod(t.step, blocks)
            if any(i not in t.outcomes for i in range(k)):
                return
            current = so_far(t, k, min((b + 1) * block, request.base.episodes))
            if current is None:
                return
            earlier = [value_of(request.criterion, t.outcomes[i], t.failure) for i in range(k)]
            t.trial.report(float(np.mean([*earlier, current])), t.step)
            t.step += 1
            if t.trial.should_prune():
                prune(t)
                return

    def give(outcome: Outcome, waiters) -> None:
        for t, i in waiters:
            if t in active:
                t.outcomes[i] = outcome
                advance(t)

    def ask() -> None:
        trial = _quietly(lambda: study.ask(distributions))  # heartbeats outside optimize
        if shared:  # alive from the start: a trial killed early is stale, and retried
            storage.record_heartbeat(trial._trial_id)
        config = request.make(request.space.values(trial.params))
        digest = config_hash(config)
        if digest not in failures:
            failures[digest] = failure_level(config, request.experiments)
        t = _Trial(trial, config, [], failures[digest])
        trial.set_user_attr("config_hash", digest)
        active.append(t)
        for i in range(request.experiments):
            key, found = runner.start(config, i)
            t.keys.append(key)
            if found is not None:
                t.outcomes[i] = found
            else:
                waiting.setdefault(key, []).append((t, i))
        advance(t)

    try:
        while True:
            while (
                runner.stream.pending < runner.stream.workers
                and _finished_trials(study) + len(active) < request.trials
            ):
                ask()
            if not active and _finished_trials(study) >= request.trials:
                return
            event = runner.stream.get(timeout=HEARTBEAT_S / 4 if shared else None)
            if shared and time.monotonic() - beat > HEARTBEAT_S / 2:
                beat = time.monotonic()
                for t in active:
                    storage.record_heartbeat(t.trial._trial_id)
                _quietly(lambda: __import__("optuna").storages.fail_stale_trials(study))
            if isinstance(event, execute.Block):
                runner.block(event)
                for t in {id(t): t for t, _ in waiting.get(event.key, [])}.values():
                    if t in active:
                        advance(t)
            elif isinstance(event, execute.Done):
                config, seed = runner.configs[event.job.key]
                outcome = runner.finished(event)
                waiters = [(t, i) for t, i in waiting.pop(event.job.key, []) if t in active]
                if outcome is None and waiters:  # cancelled, then asked for again
                    key, found = runner.start(config, seed)
                    if found is None:
                        waiting[key] = waiters
                        continue
                    outcome = found  # written meanwhile (another process's)
                if outcome is not None:
                    give(outcome, waiters)
    except BaseException:  # interrupted: the trials left are asked again next time
        for t in list(active):
            with contextlib.suppress(Exception):
                tell(t, state=TrialState.FAIL)
                study.enqueue_trial(t.trial.params, user_attrs=_retry_attrs(t.trial))
        raise


def _retry_attrs(trial) -> dict:
    """The user attributes of a trial asked again: which it retries, and the start mark."""
    attrs = {"retry_of": trial.number}
    if trial.user_attrs.get("start"):
        attrs["start"] = True
    return attrs


def _confirm(study, request: Request, runner: _Runner) -> Confirmation | None:
    """Runs the best trial's configuration and the starting one on the fresh seeds."""
    from optuna.trial import TrialState

    if request.confirm == 0 or not study.get_trials(states=(TrialState.COMPLETE,)):
        return None
    best = study.best_trial
    values = request.space.values(best.params)
    configs = {"best": request.make(values), "start": request.base}
    seeds = tuple(range(CONFIRM_SEED, CONFIRM_SEED + request.confirm))
    test = HOLDS.get(request.base.env)  # the cart-pole: is the pole held at the end?
    outcomes: dict[str, Outcome] = {}
    for config in configs.values():
        for seed in seeds:
            key, found = runner.start(config, seed, agent=test is not None)
            outcomes[key] = found
    while any(o is None for o in outcomes.values()):
        event = runner.stream.get()
        if isinstance(event, execute.Done):  # or a search job cancelled before
            outcome = runner.finished(event)
            if event.job.key in outcomes:
                outcomes[event.job.key] = outcome

    def column(which: str, criterion: str) -> np.ndarray:
        config = configs[which]
        failure = failure_level(config, request.experiments)
        return np.array([value_of(criterion, outcomes[runner.key(config, s)], failure)
                         for s in seeds])  # fmt: skip

    def held(which: str) -> tuple[bool, ...]:
        from mlac.app.benchmark.report import final_holds

        if test is None:
            return ()
        config = configs[which]
        return tuple(
            outcomes[runner.key(config, s)].error is None
            and final_holds(runner.store.agent_path(config, s), test)
            for s in seeds
        )

    return Confirmation(
        best.number, values, seeds,
        column("best", request.criterion), column("start", request.criterion),
        column("best", "final"), column("start", "final"), float(best.value),
        held("best"), held("start"),
        f"{test.element} within {test.limit:g} for the last {test.seconds:g} s" if test else "",
    )  # fmt: skip


# ----------------------------------------------------------------------------- manifest


def _write_manifest(out: Path, request: Request, url: str, study_name: str) -> None:
    path = out / MANIFEST
    earlier = {}
    if path.is_file():
        with contextlib.suppress(OSError, ValueError):
            earlier = json.loads(path.read_text())
    data = {
        "kind": "tune",
        "label": request.label,
        "storage": url,
        "study": study_name,
        "trials": request.trials,
        "sampler": request.sampler,
        "prune": request.prune,
        "confirm": request.confirm,
        "seed": request.seed,
        **request.identity(),
        "overrides": request.start,
        "config": to_dict(request.base),
    }
    for key in ("runs", "confirmation"):
        if key in earlier:
            data[key] = earlier[key]
    atomic_write_text(path, json.dumps(data, indent=1) + "\n")


def _note_run(
    out: Path, ran: int, wall: float, confirmation: Confirmation | None, stopped: bool = False
) -> None:
    """Adds this call to the manifest's runs (the experiments it ran, its wall time, whether
    it was stopped before the end) and the confirmation where it has one."""
    path = out / MANIFEST
    data = json.loads(path.read_text())
    run = {"experiments": ran, "wall_time_s": round(wall, 1), "cpu_count": os.cpu_count()}
    data.setdefault("runs", []).append({**run, "stopped": True} if stopped else run)
    if confirmation is not None:
        data["confirmation"] = {
            "trial": confirmation.trial,
            "values": confirmation.values,
            "seeds": list(confirmation.seeds),
            "best": confirmation.best.tolist(),
            "start": confirmation.start.tolist(),
            "best_final": confirmation.best_final.tolist(),
            "start_final": confirmation.start_final.tolist(),
            "search_value": confirmation.search_value,
            "best_holds": list(confirmation.best_holds),
            "start_holds": list(confirmation.start_holds),
            "hold": confirmation.hold,
        }
    atomic_write_text(path, json.dumps(data, indent=1) + "\n")
