"""Agents: SAC, MLAC and RMAC, each with its settings, built from approximators and a task."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from mlac.agents.base import Agent, AgentConfig, DivergenceError, ExplorationConfig
from mlac.agents.mlac import MLAC, MLACConfig
from mlac.agents.rmac import RMAC, RMACConfig
from mlac.agents.sac import SAC, SACConfig
from mlac.approximators.base import Approximator
from mlac.approximators.factory import make_approximator
from mlac.spec import TaskInfo

if TYPE_CHECKING:
    from mlac.config import ExperimentConfig

#: The algorithms by name, each with its settings class (``SETTINGS``).
AGENTS: dict[str, type[Agent]] = {"sac": SAC, "mlac": MLAC, "rmac": RMAC}
SETTINGS: dict[str, type[AgentConfig]] = {"sac": SACConfig, "mlac": MLACConfig, "rmac": RMACConfig}

__all__ = [
    "AGENTS",
    "MLAC",
    "RMAC",
    "SAC",
    "SETTINGS",
    "Agent",
    "AgentConfig",
    "DivergenceError",
    "ExplorationConfig",
    "MLACConfig",
    "RMACConfig",
    "SACConfig",
    "make_agent",
    "make_approximators",
]


def make_agent(config: ExperimentConfig, task: TaskInfo, rng: np.random.Generator) -> Agent:
    """The agent of ``config.algo`` with its settings and freshly initialised approximators.

    Args:
      config: The resolved experiment configuration (its ``agent`` settings and the
        configurations of the algorithm's roles).
      task: Action bounds, angle mask and reward gradient of the task.
      rng: The generator of the agent's exploration.
    """
    return AGENTS[config.algo](config.agent, task, make_approximators(config, task), rng)


def make_approximators(
    config: ExperimentConfig, task: TaskInfo, implementations: Mapping[str, type] | None = None
) -> dict[str, Approximator]:
    """The approximators of ``config.algo``'s roles, sized for the task.

    Args:
      config: The resolved experiment configuration.
      task: The task (state and action sizes, angles, action bounds).
      implementations: The classes to build for "rbf" and "llr" (default: the fast ones).
    """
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
        # The reward model r(x, u) is periodic in the angles, as the reward is.
        "reward": dict(
            angle_dims=np.concatenate((task.angle_mask, np.zeros(m, np.bool_))),
            out_dim=1,
            action_low=task.action_low,
            action_high=task.action_high,
        ),
    }
    return {
        role: make_approximator(
            getattr(config, role),
            name=role,
            gamma=gamma,
            implementations=implementations,
            **shapes[role],
        )
        for role in config.roles
    }
