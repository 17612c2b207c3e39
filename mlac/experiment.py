"""One learning experiment as a pure function of (resolved config, seed), and many in parallel."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mlac.agents import Agent, make_agent
from mlac.config import ExperimentConfig
from mlac.loop import EnvironmentLoop, EpisodeResult
from mlac.spec import TaskInfo


@dataclass
class ExperimentResult:
    """The outcome of one learning experiment.

    Attributes:
      seed: Its seed.
      returns: Return of each episode, shape (episodes,).
      wall_time: Seconds it took.
      agent: The trained agent.
      error: Why it stopped early (e.g. divergence), or None; ``returns`` then holds the
        episodes completed.
    """

    seed: int
    returns: np.ndarray
    wall_time: float
    agent: Agent | None
    error: str | None = None


def make_environment(config: ExperimentConfig, seed: int):
    """The experiment's environment (the application layer: this is where ``envs`` enters)."""
    import envs

    task_kwargs = dict(config.task_kwargs)
    task_kwargs.setdefault("random", _task_seed(seed))
    return envs.load(config.domain, config.task, task_kwargs, dict(config.environment_kwargs))


def task_info(environment) -> TaskInfo:
    """The agent's view of an environment: ``envs``' model info, or the action spec alone."""
    import envs

    return TaskInfo.from_model_info(envs.model_info(environment))


def _task_seed(seed: int) -> int:
    return int(np.random.SeedSequence(seed).spawn(2)[1].generate_state(1)[0])


def run_experiment(
    config: ExperimentConfig,
    seed: int,
    on_episode: Callable[[EpisodeResult], None] | None = None,
) -> ExperimentResult:
    """Runs ``config.episodes`` episodes of a freshly initialised agent.

    The result is a pure function of (config, seed): the exploration generator and the
    task's random state both derive from ``np.random.SeedSequence(seed)``.

    Args:
      config: The resolved configuration.
      seed: The experiment's seed.
      on_episode: Called after every episode (progress).
    """
    from mlac.agents import DivergenceError

    start = time.perf_counter()
    environment = make_environment(config, seed)
    info = task_info(environment)
    agent_stream = np.random.SeedSequence(seed).spawn(2)[0]
    agent = make_agent(config, info, np.random.default_rng(agent_stream))
    loop = EnvironmentLoop(environment, agent, hooks=[on_episode] if on_episode else [])
    returns: list[float] = []
    error = None
    try:
        for i in range(config.episodes):
            greedy = config.agent.greedy_final_episode and i == config.episodes - 1
            returns.append(loop.run_episode(greedy=greedy).episode_return)
    except (DivergenceError, ValueError, FloatingPointError) as e:
        error = f"seed {seed} stopped in episode {len(returns)}: {e}"
    return ExperimentResult(seed, np.array(returns), time.perf_counter() - start, agent, error)
