"""One learning experiment as a pure function of (resolved config, seed), and agent files."""

from __future__ import annotations

import json
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from dm_control.rl.control import PhysicsError

from mlac.agents import Agent, DivergenceError, make_agent
from mlac.app.tasks import make_environment, resolve_config, task_info
from mlac.config import ExperimentConfig, from_dict, to_dict, upgrade
from mlac.errors import ConfigError
from mlac.loop import EnvironmentLoop, EpisodeResult
from mlac.spec import TaskInfo


@dataclass
class ExperimentResult:
    """The outcome of one learning experiment.

    Attributes:
      config: Its configuration.
      seed: Its seed.
      returns: Return of each episode, shape (episodes,).
      wall_time: Seconds it took.
      agent: The trained agent.
      error: Why it stopped early (e.g. divergence), or None; ``returns`` then holds the
        episodes completed.
    """

    config: ExperimentConfig
    seed: int
    returns: np.ndarray
    wall_time: float
    agent: Agent
    error: str | None = None

    def save_agent(self, path: str | Path) -> Path:
        """Writes the trained agent and its configuration to one ``.npz`` (``save_agent``)."""
        return save_agent(path, self.agent, self.config)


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
    start = time.perf_counter()
    config = resolve_config(config)  # a resolved configuration stays as it is
    environment = make_environment(config, seed)
    agent_stream = np.random.SeedSequence(seed).spawn(2)[0]
    agent = make_agent(config, task_info(environment), np.random.default_rng(agent_stream))
    returns: list[float] = []
    hooks = [lambda episode: returns.append(episode.episode_return)]
    loop = EnvironmentLoop(environment, agent, hooks=hooks + ([on_episode] if on_episode else []))
    error = None
    try:
        loop.run(config.episodes, config.agent.greedy_final_episode)
    except ConfigError:  # a configuration error stops the run with its message
        raise
    except (DivergenceError, PhysicsError, ValueError, FloatingPointError) as e:
        error = f"seed {seed} stopped in episode {len(returns)}: {e}"
    wall = time.perf_counter() - start
    return ExperimentResult(config, seed, np.array(returns), wall, agent, error)


# ------------------------------------------------------------------ agent files


def save_agent(path: str | Path, agent: Agent, config: ExperimentConfig) -> Path:
    """Writes an agent to one ``.npz`` file: its approximators' arrays and, as JSON, the
    experiment's resolved configuration and the task's bounds (no pickle)."""
    path = Path(path)
    meta = json.dumps({"config": to_dict(config), "task": agent.task.to_json()})
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, __meta__=np.array(meta), **agent.state_dict())
    tmp.replace(path)
    return path


def read_agent_file(path: str | Path) -> tuple[ExperimentConfig, TaskInfo, dict[str, np.ndarray]]:
    """Reads a file written by ``save_agent``: (config, task info, arrays).

    Raises:
      ValueError: When the file is missing, not an agent file or corrupt.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"agent file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        meta = json.loads(str(arrays.pop("__meta__")))
        config = from_dict(upgrade(meta["config"]))  # files of earlier versions load too
        task = TaskInfo.from_json(meta["task"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise ValueError(f"{path} is not a readable mlac agent file ({e})") from None
    return config, task, arrays


def load_agent(
    path: str | Path, task: TaskInfo | None = None, seed: int = 0
) -> tuple[Agent, ExperimentConfig]:
    """An agent saved by ``save_agent``, ready to act greedily (``exploring`` is False), and
    its experiment's configuration.

    Args:
      path: The ``.npz`` file.
      task: The task description to learn with (it carries the reward gradient, which is
        not saved); default: the saved bounds and angle mask.
      seed: Seed of the exploration generator, should learning continue.

    Raises:
      ValueError: When the file is missing or not a readable agent file.
    """
    config, saved_task, arrays = read_agent_file(path)
    agent = make_agent(config, task or saved_task, np.random.default_rng(seed))
    try:
        agent.load_state_dict(arrays)
    except (KeyError, ValueError) as e:
        raise ValueError(
            f"{path}: the agent's arrays do not match its configuration ({e})"
        ) from None
    agent.exploring = False
    return agent, config
