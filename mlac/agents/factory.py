"""An experiment's agent: its algorithm's class with approximators shaped for each role."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from mlac import registry
from mlac.agents.base import Agent
from mlac.approximators.base import Approximator
from mlac.approximators.factory import make_approximator
from mlac.approximators.settings import Shape
from mlac.spec import TaskInfo

if TYPE_CHECKING:
    from mlac.config import ExperimentConfig

__all__ = ["make_agent", "make_approximators", "role_shape"]


def make_agent(config: ExperimentConfig, task: TaskInfo, rng: np.random.Generator) -> Agent:
    """The fast agent of ``config.algo`` (``mlac.registry``) with its settings and freshly
    initialised approximators.

    Args:
      config: The resolved experiment configuration (its ``agent`` settings and the
        configurations of the algorithm's roles).
      task: Action bounds, angle mask and reward gradient of the task.
      rng: The generator of the agent's exploration.
    """
    spec = registry.algorithm(config.algo)
    return spec.agent_class()(config.agent, task, make_approximators(config, task), rng, spec)


def role_shape(role: str, task: TaskInfo, gamma: float) -> Shape:
    """What a role asks of its approximator on a task.

    The critic V(x) and the reference model R(x) read the state; the actor pi(x) outputs a
    saturated action; the process model f(x, u) and the reward model r(x, u) read the state
    and the action.  The process and reference models output states whose angles continue
    the input's (x_{k+1} unwrapped from x_k): not periodic in the input angle, so they see the
    wrapped angle as a plain input and local fits never straddle the +-pi seam (as the
    authors' code); the reward model is periodic in the angles, as the reward is.
    """
    n, m = task.state_dim, task.action_dim
    with_action = np.concatenate((task.angle_mask, np.zeros(m, np.bool_)))
    bounds = {"action_low": task.action_low, "action_high": task.action_high}
    shapes = {
        "critic": dict(angle_dims=task.angle_mask, out_dim=1),
        "actor": dict(
            angle_dims=task.angle_mask,
            out_dim=m,
            output_bounds=(task.action_low, task.action_high),
        ),
        "process": dict(angle_dims=with_action, periodic=False, out_dim=n, **bounds),
        "reference": dict(angle_dims=task.angle_mask, out_dim=n, periodic=False),
        "reward": dict(angle_dims=with_action, out_dim=1, **bounds),
    }
    return Shape(name=role, gamma=gamma, **shapes[role])


def make_approximators(
    config: ExperimentConfig,
    task: TaskInfo,
    implementation: Literal["fast", "reference"] = "fast",
) -> dict[str, Approximator]:
    """The approximators of ``config``'s roles, sized for the task.

    Args:
      config: The resolved experiment configuration.
      task: The task (state and action sizes, angles, action bounds).
      implementation: "fast" or "reference" (plain numpy, for the parity tests and
        ``mlac.reference.episode``).
    """
    gamma = config.agent.gamma
    return {
        role: make_approximator(
            getattr(config, role), role_shape(role, task, gamma), implementation
        )
        for role in config.roles
    }
