"""One episode of Algorithm 1 with the reference steps: the loop around a learning step."""

from __future__ import annotations

from typing import TYPE_CHECKING

import dm_env
import numpy as np

from mlac.reference.common import (
    Function,
    exploration,
    explores,
    greedy_learning,
    saturate,
    select_action,
)
from mlac.reference.mlac import MLACStep, mlac_step
from mlac.reference.rmac import RMACStep, rmac_policy, rmac_step
from mlac.reference.sac import SACStep, sac_step
from mlac.spec import TaskInfo, flatten_observation

if TYPE_CHECKING:
    from mlac.agents.base import AgentConfig


def run_episode(
    algo: str,
    settings: AgentConfig,
    task: TaskInfo,
    approximators: dict[str, Function],
    environment: dm_env.Environment,
    rng: np.random.Generator,
    exploring: bool = True,
    episode: int = 0,
) -> float:
    """Runs one episode of ``algo`` ("sac", "mlac" or "rmac") and returns its return.

    Args:
      algo: The algorithm.
      settings: Its settings (``SACConfig``, ``MLACConfig``, ``RMACConfig``).
      task: Action bounds, angles and the reward's input derivative.
      approximators: Role -> function ("critic", and "actor", "process", "reference" as the
        algorithm has them), initialised by the caller (line 2).
      environment: The dm_env environment.
      rng: The generator of the exploration.
      exploring: False for a greedy episode: no exploration, and what learns is
        ``settings.greedy_learning`` (the authors' code: SAC everything, MLAC all but the
        actor, RMAC nothing).
      episode: The episode's index in the experiment (RMAC's shifted schedule explores u_0
        only in episode 0).
    """
    learning = "all" if exploring else greedy_learning(algo, settings.greedy_learning)
    shifted = algo == "rmac" and settings.exploration_steps == "code"
    sigma, interval = settings.exploration.sigma, settings.exploration.interval
    low, high, m = task.action_low, task.action_high, task.action_dim
    # Line 1: z_0 = 0 (the eligibility traces start every episode at zero).
    for function in approximators.values():
        function.reset_traces()
    # Line 2: x_0.
    timestep = environment.reset()
    x_tm1 = flatten_observation(timestep.observation)
    # Line 3: u_0 is chosen as every later action: the policy's plus exploration (RMAC's
    # inverse model starts from u_{-1} = 0).
    u_tm1 = saturate(np.zeros(m), low, high)
    reference_tm1, policy = next_policy(algo, settings, task, approximators, x_tm1, x_tm1, u_tm1)
    episode_return = 0.0
    k = 0  # line 4
    while not timestep.last():  # line 5
        # Lines 21-22 (3 for k = 0): exploration and the applied, saturated action.
        du = exploration(exploring and explores(k, episode, interval, shifted), sigma, rng, m)
        u_pol, u = select_action(policy, du, low, high)
        # Line 6: measure x_{k+1} and r_{k+1}.
        timestep = environment.step(u)
        x_t = flatten_observation(timestep.observation)
        r_t = float(timestep.reward)
        episode_return += r_t
        r_t *= settings.reward_scale  # what the agent learns from
        discount_t = 1.0 if timestep.discount is None else float(timestep.discount)
        # Lines 7-20: learn, and choose u_{k+1}.
        if learning == "none":  # only lines 9 / 12-13: the next action
            reference_tm1, policy = next_policy(algo, settings, task, approximators, x_t, x_tm1, u)
        else:
            step = learning_step(
                algo, settings, task, approximators, x_tm1, u_pol, u, du, reference_tm1, r_t,
                discount_t, x_t, k == 0, learning == "all",
            )  # fmt: skip
            if algo == "rmac":
                reference_tm1 = step.reference_t
            policy = step.policy_t
        x_tm1 = x_t
        k += 1  # line 23
    return episode_return


def next_policy(
    algo: str,
    settings: AgentConfig,
    task: TaskInfo,
    approximators: dict[str, Function],
    x_t: np.ndarray,
    x_tm1: np.ndarray,
    u_tm1: np.ndarray,
) -> tuple[np.ndarray | None, np.ndarray]:
    """Without learning, the policy's output at x_{k+1} (Algorithm 1, line 9; RMAC: lines
    12-13 from x_k and u_k), with RMAC's R(x_{k+1}) (None for SAC and MLAC)."""
    if algo == "rmac":
        return rmac_policy(
            settings, task, approximators["process"], approximators["reference"], x_t, x_tm1,
            u_tm1,
        )  # fmt: skip
    return None, approximators["actor"].value(x_t)


def learning_step(
    algo: str,
    settings: AgentConfig,
    task: TaskInfo,
    approximators: dict[str, Function],
    x_tm1: np.ndarray,
    u_pol_tm1: np.ndarray,
    u_tm1: np.ndarray,
    du_tm1: np.ndarray,
    reference_tm1: np.ndarray | None,
    r_t: float,
    discount_t: float,
    x_t: np.ndarray,
    first_step: bool,
    policy_learns: bool = True,
) -> SACStep | MLACStep | RMACStep:
    """Algorithm 1, lines 7-20, of ``algo``: its step function with the inputs it takes
    (``reference_tm1``, R(x_k), only RMAC's; ``u_pol_tm1`` and ``first_step`` only MLAC's;
    ``du_tm1`` only SAC's); ``policy_learns`` False leaves the actor or the reference
    model as it is."""
    if algo == "sac":
        return sac_step(
            settings, approximators["critic"], approximators["actor"], x_tm1, u_tm1, du_tm1,
            r_t, discount_t, x_t, policy_learns,
        )  # fmt: skip
    if algo == "mlac":
        return mlac_step(
            settings, task, approximators["critic"], approximators["actor"],
            approximators["process"], x_tm1, u_pol_tm1, u_tm1, r_t, discount_t, x_t,
            first_step, policy_learns,
        )  # fmt: skip
    return rmac_step(
        settings, task, approximators["critic"], approximators["process"],
        approximators["reference"], x_tm1, u_tm1, reference_tm1, r_t, discount_t, x_t,
        policy_learns,
    )  # fmt: skip
