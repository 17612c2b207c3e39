"""A configuration for any environment: its preset carried over, its sizes from the task.

``preset_for`` is Table I on the paper's pendulum tasks and ``mlac.defaults.carry_over`` of
it anywhere else; ``resolve_config`` fills the fields the task implies (``mlac.defaults``),
taking the state's input ranges from the task -- a bounded observation spec, else the
task's stated ranges (``observation_ranges()``: joint ranges, documented velocity bounds),
else a seeded warm-up of random corner actions (``warm_up_ranges``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass

import dm_env
import numpy as np

from mlac import config as cfg
from mlac import defaults
from mlac.config import ExperimentConfig
from mlac.spec import TaskInfo, flatten_observation

#: The paper's tasks, where Table I applies as it is.
PAPER_TASKS = ("pendulum/swingup", "pendulum/balance")
WARMUP_SEED = 0
#: The pendulum's reward per step when it does nothing (hanging at rest): 5 pi^2.
PAPER_REWARD_MAGNITUDE = 5 * math.pi**2
#: The longest a warm-up holds one corner action, in seconds.
WARMUP_HOLD_S = 0.5


def make_environment(
    config: ExperimentConfig, seed: int, evaluation: bool = False
) -> dm_env.Environment:
    """The experiment's environment (the application layer: this is where ``envs`` enters);
    its random state (initial states) derives from ``seed``: the learning episodes' stream,
    or with ``evaluation`` the evaluation episodes' (``evaluation_seed``), so that every
    learner and baseline is evaluated from the same initial states on a seed."""
    import envs

    task_kwargs = dict(config.task_kwargs)
    task_kwargs.setdefault("random", evaluation_seed(seed) if evaluation else task_seed(seed))
    try:
        environment = envs.make(config.env, task_kwargs, dict(config.environment_kwargs))
    except TypeError as e:  # a keyword's value of the wrong type, deep in dm-control
        raise ValueError(f"{config.env}: a task or environment keyword is bad: {e}") from None
    if config.action_repeat == 1:
        return environment
    return envs.ActionRepeat(environment, config.action_repeat)


def task_seed(seed: int) -> int:
    """The seed of an experiment's task (its second stream; the agent has the first)."""
    return int(np.random.SeedSequence(seed).spawn(2)[1].generate_state(1)[0])


def evaluation_seed(seed: int) -> int:
    """The seed of an experiment's evaluation episodes' task (its third stream)."""
    return int(np.random.SeedSequence(seed).spawn(3)[2].generate_state(1)[0])


def task_info(environment: dm_env.Environment) -> TaskInfo:
    """The agent's view of an environment: ``envs``' model info."""
    import envs

    return TaskInfo.from_model_info(envs.model_info(environment))


def preset_for(
    algo: str,
    approx: str,
    tuning: str = "quick",
    env: str = cfg.DEFAULT_ENV,
    task_kwargs: dict | None = None,
    environment_kwargs: dict | None = None,
    action_repeat: int | None = None,
    rules: defaults.Rules = defaults.RULES,
) -> ExperimentConfig:
    """The Table I preset on the paper's tasks; on any other environment, the preset carried
    over (``mlac.defaults.carry_over``, by ``rules``): an action repeat that brings the
    agent's step nearest the paper's 0.03 s (``defaults.action_repeat``), then that step's
    gamma and exploration, the episode length's memories, the action range and the reward
    scale.  ``action_repeat`` given: that repeat, and the rest carried over to its step.

    Raises:
      ConfigError: For an unknown algorithm, approximator or tuning.
      ValueError: For an environment that cannot be built.
    """
    config = cfg.preset(algo, approx, tuning)
    config.env = env
    config.task_kwargs = dict(task_kwargs or {})
    config.environment_kwargs = dict(environment_kwargs or {})
    if env in PAPER_TASKS:
        return config
    if action_repeat is None:  # the repeat nearest the paper's step, from the task's own
        inner = _model_info(make_environment(config, WARMUP_SEED))
        action_repeat = defaults.action_repeat(inner.control_timestep)
    config.action_repeat = action_repeat
    environment = make_environment(config, WARMUP_SEED)
    info = _model_info(environment)
    task = TaskInfo.from_model_info(info)
    scale = reward_scale(environment, task, env, config.action_repeat)
    sparsity = reward_sparsity(environment, task) if rules.sparse != "paper" else 0.0
    return defaults.carry_over(
        config, task, info.control_timestep, info.step_limit, scale, rules, sparsity
    )


def reward_sparsity(environment: dm_env.Environment, task: TaskInfo) -> float:
    """The share of a warm-up's steps (``warm_up``, 5 episodes of random corner actions)
    whose reward is the most frequent one, to 9 decimals: about 1 where a task rewards
    only near its goal (the suite's pendulum swing-up: 0 almost everywhere), about 0 for a
    smooth reward (a quadratic cost, the suite's cart-pole swing-up)."""
    _, rewards = warm_up(environment, task, 5)
    if rewards.size == 0:
        return 0.0
    _, counts = np.unique(np.round(rewards, 9), return_counts=True)
    return float(counts.max() / rewards.size)


def reward_scale(
    environment: dm_env.Environment, task: TaskInfo, env: str, action_repeat: int = 1
) -> float:
    """c = ``PAPER_REWARD_MAGNITUDE`` / m, to 4 significant digits, m the magnitude of the
    agent's reward per step: for a suite task the action repeat R (dm-control's rewards lie
    in [0, 1] per step, R of them summed); else the mean |r| of a zero-action episode (the
    task's doing nothing, as the pendulum's), at least a tenth of the mean |r| of a warm-up
    episode (so that a task starting at its target does not get a huge c); c = 1 where m
    is 0."""
    import envs

    if envs.registry.parse(env).source == "dm_control":
        magnitude = float(action_repeat)
    else:
        timestep, rewards = environment.reset(), []
        rest = np.clip(np.zeros(task.action_dim), task.action_low, task.action_high)
        while not timestep.last():
            timestep = environment.step(rest)
            rewards.append(abs(float(timestep.reward)))
        warm = float(np.abs(warm_up(environment, task, 1)[1]).mean())
        magnitude = max(float(np.mean(rewards)), 0.1 * warm)
    if magnitude == 0 or not math.isfinite(magnitude):
        return 1.0
    return float(f"{PAPER_REWARD_MAGNITUDE / magnitude:.4g}")


def configure(
    algo: str,
    approx: str,
    tuning: str,
    overrides: Callable[[ExperimentConfig], ExperimentConfig] = lambda config: config,
    rules: defaults.Rules = defaults.RULES,
) -> ExperimentConfig:
    """The resolved configuration of a preset with a user's ``overrides`` (a TOML file,
    ``--set``...): applied to the paper's preset, which names the environment, then -- on
    another environment -- again to the preset carried over to it (``preset_for``, with the
    task and environment keywords and the action repeat the overrides give), then
    ``resolve_config``.

    Raises:
      ConfigError: For a bad field or one that does not fit the task.
      ValueError: For an environment that cannot be built.
    """
    preset = cfg.preset(algo, approx, tuning)
    config = overrides(preset)
    if config.env not in PAPER_TASKS:
        preset.action_repeat = 2  # does the user set the repeat? (then it stays theirs)
        repeat = (
            config.action_repeat
            if overrides(preset).action_repeat == config.action_repeat
            else None
        )
        carried = preset_for(
            algo,
            approx,
            tuning,
            config.env,
            config.task_kwargs,
            config.environment_kwargs,
            action_repeat=repeat,
            rules=rules,
        )
        config = overrides(carried)
    return resolve_config(config)  # which also makes a model file's path absolute


@dataclass(frozen=True)
class Resolved:
    """A configuration resolved for its task, once (``resolve``): every field the task
    implies is filled and a model file's path is absolute.  ``run_experiment`` and the jobs of
    the execution layer run it as it is, building the environment only to run it.

    Attributes:
      config: The resolved configuration.
    """

    config: ExperimentConfig


def resolve(config: ExperimentConfig | Resolved) -> Resolved:
    """``config`` resolved (``resolve_config``); a ``Resolved`` is returned as it is."""
    return config if isinstance(config, Resolved) else Resolved(resolve_config(config))


def resolve_config(config: ExperimentConfig) -> ExperimentConfig:
    """``config`` with the fields its task implies filled where empty (``mlac.defaults``):
    one environment is built (seed ``WARMUP_SEED``) for the task's sizes and ranges, and for a
    warm-up where the task states no ranges.

    Raises:
      ConfigError: When a field does not fit the task (``mlac.defaults.resolve``).
      ValueError: For an environment that cannot be built, or an unbounded action spec.
    """
    import envs

    config = copy.deepcopy(config)
    config.env = envs.registry.absolute(config.env)  # a saved agent finds its model file
    environment = make_environment(config, WARMUP_SEED)
    info = _model_info(environment)
    task = TaskInfo.from_model_info(info)
    low, high = np.array(info.observation_low), np.array(info.observation_high)
    unknown = np.isnan(low) | np.isnan(high)
    if not (config.ranges.low or config.ranges.high) and unknown.any():
        seen_low, seen_high = warm_up_ranges(
            environment, task, config.ranges.warmup_episodes, config.ranges.margin
        )
        low[unknown], high[unknown] = seen_low[unknown], seen_high[unknown]
    return defaults.resolve(config, task, low, high, info.step_limit)


def warm_up_ranges(
    environment: dm_env.Environment, task: TaskInfo, episodes: int, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """The range of each flattened observation element over a warm-up (``warm_up``),
    widened by ``margin`` times its span on each side (a constant element gets +-1 around
    its value)."""
    states, _ = warm_up(environment, task, episodes)
    low, high = states.min(axis=0), states.max(axis=0)
    span = high - low
    widen = np.where(span > 0, margin * span, 1.0)
    return low - widen, high + widen


def warm_up(
    environment: dm_env.Environment, task: TaskInfo, episodes: int
) -> tuple[np.ndarray, np.ndarray]:
    """The flattened observations (steps + episodes, n) and rewards (steps,) of ``episodes``
    episodes of random corner actions of the action box, each held for a random 1 step to
    ``WARMUP_HOLD_S`` seconds (seed ``WARMUP_SEED``).

    Raises:
      ValueError: When the simulation fails under those actions.
    """
    from dm_control.rl.control import PhysicsError

    try:
        return _warm_up(environment, task, episodes)
    except PhysicsError as e:
        raise ValueError(
            f"the simulation failed under random corner actions of the action box ({e}); a "
            f"smaller ctrlrange or control timestep helps, or give ranges.low and ranges.high"
        ) from None


def _warm_up(
    environment: dm_env.Environment, task: TaskInfo, episodes: int
) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(WARMUP_SEED)
    hold = max(1, round(WARMUP_HOLD_S / environment.control_timestep()))
    seen, rewards = [], []
    for _ in range(episodes):
        timestep = environment.reset()
        seen.append(flatten_observation(timestep.observation))
        left, action = 0, task.action_low
        while not timestep.last():
            if left == 0:
                corner = rng.integers(0, 2, task.action_dim).astype(bool)
                action = np.where(corner, task.action_high, task.action_low)
                left = int(rng.integers(1, hold + 1))
            timestep = environment.step(action)
            left -= 1
            seen.append(flatten_observation(timestep.observation))
            rewards.append(float(timestep.reward))
    return np.array(seen), np.array(rewards)


def _model_info(environment: dm_env.Environment):
    """The environment's model info, checked: a finite, positive step and episode length
    (learning, the warm-up and the baselines run whole episodes)."""
    import envs

    info = envs.model_info(environment)
    if not math.isfinite(info.control_timestep) or info.control_timestep <= 0:
        raise ValueError(f"the environment's control timestep is {info.control_timestep}")
    if not math.isfinite(info.step_limit):
        raise ValueError(
            "the environment's episodes never end (time_limit is infinite); learning needs "
            "a finite task_kwargs.time_limit"
        )
    return info
