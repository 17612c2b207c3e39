"""The benchmark's tasks and learners: the default task set (defined here, once), the
budgets in environment steps, and the configuration each (task, learner) runs.

The default set (``DEFAULT``) is the paper's pendulum, this package's cart-pole and eight
low-dimensional dm-control suite tasks.  Budgets are counted in **environment steps**, the
suite's control steps, as in the published curves (``mlac.app.benchmark.published``): an
action repeat's held steps each count.  A suite task's default is 100,000 steps (100
episodes of 1,000 steps); this package's tasks keep the paper's 600 episodes (the pendulum:
60,000 steps of 0.03 s; the cart-pole: 60,000 of 0.05 s).

Each learner is a registered (algorithm, approximator) pair, named ``ALGO-APPROX``
(``mlac-llr``).  On the paper's pendulum it runs Table I's best preset as it is; anywhere
else the preset ``mlac train --env`` gives (``TUNING``, carried over by ``mlac.defaults``):
defaults only, no per-task file.
"""

from __future__ import annotations

from dataclasses import dataclass

from mlac import config as cfg
from mlac import defaults, registry
from mlac.app.tasks import PAPER_TASKS, configure

__all__ = [
    "DEFAULT",
    "HOLDS",
    "SETS",
    "SUITE_STEPS",
    "TUNING",
    "BenchmarkTask",
    "Hold",
    "configuration",
    "learner_pair",
    "learners",
    "parse_learners",
    "parse_tasks",
    "slug",
]

#: A suite task's budget in environment steps: 100 episodes of 1,000 steps.
SUITE_STEPS = 100_000
#: The episodes of this package's tasks: the paper's budget.
PAPER_EPISODES = 600
#: The Table I tuning a learner starts from: the paper's best on the paper's tasks, the
#: quick preset carried over elsewhere (what ``mlac train --env NAME`` gives).
TUNING = {"paper": "best", "other": "quick"}
#: The learners of a benchmark by default.
DEFAULT_LEARNERS = ("mlac-llr", "sac-llr", "rmac-llr")


@dataclass(frozen=True)
class Hold:
    """A task's test of its greedy final episode: the observation ``element``'s absolute
    value stays below ``limit`` over the episode's last ``seconds`` (the cart-pole: the
    pole within 0.2 rad of upright for the last second)."""

    element: str
    limit: float
    seconds: float


#: The tasks whose greedy final episodes the report tests (``Hold``); their experiments also
#: keep their agent files (``agent-seed-SS.npz``), from which the episode is replayed.
HOLDS: dict[str, Hold] = {"cartpole/swingup": Hold("angle", 0.2, 1.0)}


@dataclass(frozen=True)
class BenchmarkTask:
    """One task of the benchmark.

    Attributes:
      env: Its environment's name (``envs.make``).
      steps: Its default budget in environment steps (None: ``PAPER_EPISODES`` episodes).
    """

    env: str
    steps: int | None = SUITE_STEPS

    @property
    def slug(self) -> str:
        return slug(self.env)


#: The default task set, in the order of the report.
DEFAULT: tuple[BenchmarkTask, ...] = (
    BenchmarkTask("pendulum/swingup", None),
    BenchmarkTask("cartpole/swingup", None),
    BenchmarkTask("dm_control:pendulum/swingup"),
    BenchmarkTask("dm_control:cartpole/balance"),
    BenchmarkTask("dm_control:cartpole/balance_sparse"),
    BenchmarkTask("dm_control:cartpole/swingup"),
    BenchmarkTask("dm_control:acrobot/swingup"),
    BenchmarkTask("dm_control:point_mass/easy"),
    BenchmarkTask("dm_control:reacher/easy"),
    BenchmarkTask("dm_control:ball_in_cup/catch"),
)
#: Named task sets for ``--tasks``.
SETS: dict[str, tuple[BenchmarkTask, ...]] = {
    "default": DEFAULT,
    "paper": tuple(t for t in DEFAULT if not t.env.startswith("dm_control:")),
    "suite": tuple(t for t in DEFAULT if t.env.startswith("dm_control:")),
}


def slug(env: str) -> str:
    """A task's folder name: ``dm_control:cartpole/balance`` -> ``dm_control-cartpole-balance``."""
    return env.replace(":", "-").replace("/", "-")


def parse_tasks(text: str | None) -> tuple[BenchmarkTask, ...]:
    """The tasks of ``--tasks``: a set's name (``SETS``) or comma-separated environment
    names (a default task keeps its budget; any other gets ``SUITE_STEPS``).

    Raises:
      ValueError: For an unknown set or environment name, listing the valid ones.
    """
    import envs

    if not text:
        return DEFAULT
    if text in SETS:
        return SETS[text]
    known = {t.env: t for t in DEFAULT}
    tasks = []
    for name in (part.strip() for part in text.split(",")):
        if not name:
            continue
        if name not in known:
            try:
                if envs.registry.parse(name).source != "mjcf":
                    valid = envs.names()
                    if name not in valid:
                        raise ValueError(f"not a known task; known tasks: {', '.join(valid)}")
            except ValueError as e:
                raise ValueError(
                    f"--tasks: unknown task {name!r} ({e}); or a set: {', '.join(SETS)}"
                ) from None
        tasks.append(known.get(name, BenchmarkTask(name)))
    if not tasks:
        raise ValueError(f"--tasks names no task; give names or a set: {', '.join(SETS)}")
    return tuple(dict.fromkeys(tasks))


def learners() -> dict[str, tuple[str, str]]:
    """Every registered (algorithm, approximator) pair by its name ``ALGO-APPROX``."""
    kinds = registry.approximator_names()
    return {f"{a}-{k}": (a, k) for a in registry.algorithm_names() for k in kinds}


def learner_pair(learner: str) -> tuple[str, str]:
    """(algorithm, approximator) of a learner's name.

    Raises:
      ValueError: For a name no registered pair has.
    """
    found = learners()
    if learner not in found:
        raise ValueError(f"unknown learner {learner!r}; allowed: {', '.join(found)}")
    return found[learner]


def parse_learners(text: str | None) -> tuple[str, ...]:
    """The learners of ``--algos`` (comma-separated ``ALGO-APPROX`` names).

    Raises:
      ValueError: For an unknown name, listing the valid ones.
    """
    if not text:
        return DEFAULT_LEARNERS
    names = tuple(dict.fromkeys(part.strip() for part in text.split(",") if part.strip()))
    valid = learners()
    unknown = [n for n in names if n not in valid]
    if unknown or not names:
        raise ValueError(
            f"--algos: unknown learner {', '.join(map(repr, unknown)) or '(none given)'}; "
            f"allowed: {', '.join(valid)}"
        )
    return names


def configuration(
    task: BenchmarkTask,
    learner: str,
    steps: int | None = None,
    overrides=None,
    rules: defaults.Rules = defaults.RULES,
) -> cfg.ExperimentConfig:
    """The resolved configuration of ``learner`` on ``task`` for a budget of ``steps``
    environment steps (default: the task's): whole episodes, as many as fit; elsewhere than
    the paper's tasks carried over by ``rules`` (``mlac.defaults``).

    Raises:
      ValueError: For a budget shorter than one episode, an unbounded action spec, or an
        environment that cannot be built.
    """
    algo, approx = learner_pair(learner)
    tuning = TUNING["paper" if task.env in PAPER_TASKS else "other"]

    def with_env(config: cfg.ExperimentConfig) -> cfg.ExperimentConfig:
        config = cfg.set_field(config, "env", task.env)
        return overrides(config) if overrides else config

    config = configure(algo, approx, tuning, with_env, rules)
    per_episode = episode_steps(config)
    budget = steps if steps is not None else task.steps
    if budget is None:
        config.episodes = PAPER_EPISODES
        return config
    if budget < per_episode:
        raise ValueError(
            f"--steps {budget} is shorter than one episode of {task.env} ({per_episode} "
            f"environment steps)"
        )
    config.episodes = budget // per_episode
    return config


def episode_steps(config: cfg.ExperimentConfig) -> int:
    """Environment steps per episode (the inner environment's control steps: an action
    repeat's held steps each count)."""
    from mlac.app import yardsticks

    return yardsticks.environment_steps(config)


def budget_of(config: cfg.ExperimentConfig) -> int:
    """A configuration's budget in environment steps."""
    return config.episodes * episode_steps(config)
