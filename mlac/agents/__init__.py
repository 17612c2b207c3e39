"""Agents: SAC, MLAC and RMAC, built from a configuration and a task description."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mlac.agents.base import Agent, DivergenceError, read_agent_file
from mlac.agents.mlac import MLAC
from mlac.agents.rmac import RMAC
from mlac.agents.sac import SAC
from mlac.approximators.factory import make_approximator
from mlac.config import ExperimentConfig
from mlac.spec import TaskInfo

AGENTS: dict[str, type[Agent]] = {"sac": SAC, "mlac": MLAC, "rmac": RMAC}

__all__ = ["AGENTS", "MLAC", "RMAC", "SAC", "Agent", "DivergenceError", "load_agent", "make_agent"]


def make_agent(config: ExperimentConfig, task: TaskInfo, rng: np.random.Generator) -> Agent:
    """The agent of ``config.agent.algo`` with freshly initialised approximators.

    Args:
      config: The resolved experiment configuration.
      task: Action bounds, angle mask and reward gradient of the task.
      rng: The generator of the agent's exploration.
    """
    cls = AGENTS[config.agent.algo]
    n, m, gamma = task.state_dim, task.action_dim, config.agent.gamma
    # The process and reference models output states whose angles continue the input's
    # (x_{k+1} unwrapped from x_k): not periodic in the input angle, so they see the wrapped
    # angle as a plain input and local fits never straddle the +-pi seam (as the authors' code).
    shapes = {
        "critic": dict(angle_dims=task.angle_mask, out_dim=1),
        "actor": dict(
            angle_dims=task.angle_mask,
            out_dim=m,
            output_bounds=(task.action_low, task.action_high),
        ),
        "process": dict(
            angle_dims=np.concatenate((task.angle_mask, np.zeros(m, np.bool_))),
            periodic=False,
            out_dim=n,
            action_low=task.action_low,
            action_high=task.action_high,
        ),
        "reference": dict(angle_dims=task.angle_mask, out_dim=n, periodic=False),
    }
    approximators = {
        role: make_approximator(getattr(config, role), name=role, gamma=gamma, **shapes[role])
        for role in cls.ROLES
    }
    return cls(config, task, approximators, rng)


def load_agent(path: str | Path, task: TaskInfo | None = None, seed: int = 0) -> Agent:
    """An agent saved by ``Agent.save``, ready to act (greedily: ``exploring`` is False).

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
        agent.load_state(arrays)
    except (KeyError, ValueError) as e:
        raise ValueError(
            f"{path}: the agent's arrays do not match its configuration ({e})"
        ) from None
    agent.exploring = False
    return agent
