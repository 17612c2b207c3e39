"""One episode of Algorithm 1 around any algorithm's reference step (``mlac.registry``)."""

from __future__ import annotations

import dm_env
import numpy as np

from mlac import registry
from mlac.agents.settings import AgentConfig
from mlac.noise import ColoredNoise, sequence_length
from mlac.reference.common import (
    Function,
    ReferenceStep,
    Transition,
    exploration,
    select_action,
)
from mlac.rules import explores, greedy_learning, learned_reward, saturate
from mlac.spec import TaskInfo, flatten_observation


def reference_step(
    algo: str, settings: AgentConfig, task: TaskInfo, approximators: dict[str, Function]
) -> ReferenceStep:
    """The reference step of the registered algorithm ``algo`` on these approximators."""
    return registry.algorithm(algo).reference_class()(settings, task, approximators)


def run_episode(
    algo: str,
    settings: AgentConfig,
    task: TaskInfo,
    approximators: dict[str, Function],
    environment: dm_env.Environment,
    rng: np.random.Generator,
    exploring: bool = True,
    episode: int = 0,
    step: ReferenceStep | None = None,
) -> float:
    """Runs one episode of the registered algorithm ``algo`` and returns its return.

    Args:
      algo: The algorithm's name in ``mlac.registry``.
      settings: Its settings.
      task: Action bounds, angles and the reward's input derivative.
      approximators: Role -> function (the algorithm's roles), initialised by the caller
        (line 2).
      environment: The dm_env environment.
      rng: The generator of the exploration.
      exploring: False for a greedy episode: no exploration, and what learns is
        ``settings.greedy_learning`` (the authors' code: ``AlgorithmSpec.greedy_learning``).
      episode: The episode's index in the experiment (RMAC's shifted schedule explores u_0
        only in episode 0).
      step: The algorithm's reference step, to carry its state across episodes (default: a
        new one on ``approximators``).
    """
    spec = registry.algorithm(algo)
    step = step or reference_step(algo, settings, task, approximators)
    step.start_episode(episode, exploring)
    code_rule = step.code_rule or spec.greedy_learning
    learning = "all" if exploring else greedy_learning(code_rule, settings.greedy_learning)
    sigma, interval = settings.exploration.sigma, settings.exploration.interval
    low, high, m = task.action_low, task.action_high, task.action_dim
    explore = settings.exploration  # the colored kind: a fresh sequence each episode
    colored = (
        ColoredNoise(explore.beta, m, sequence_length(explore.length), rng)
        if explore.kind == "colored"
        else None
    )
    # Line 1: z_0 = 0 (the eligibility traces start every episode at zero).
    for function in approximators.values():
        function.reset_traces()
    # Line 2: x_0.
    timestep = environment.reset()
    x_tm1 = flatten_observation(timestep.observation)
    # Line 3: u_0 is chosen as every later action: the policy's plus exploration (RMAC's
    # inverse model starts from u_{-1} = 0).
    u_tm1 = saturate(np.zeros(m), low, high)
    policy = step.next_policy(x_tm1, x_tm1, u_tm1)
    episode_return = 0.0
    k = 0  # line 4
    while not timestep.last():  # line 5
        # Lines 21-22 (3 for k = 0): exploration and the applied, saturated action.
        explored = exploring and explores(k, episode, interval, step.shifted_exploration)
        du = exploration(explored, sigma, rng, m, colored)
        u_pol, u = select_action(policy, du, low, high)
        # Line 6: measure x_{k+1} and r_{k+1}.
        timestep = environment.step(u)
        x_t = flatten_observation(timestep.observation)
        r_t = float(timestep.reward)
        episode_return += r_t
        r_t = learned_reward(r_t, settings.reward_scale, settings.reward_shift)  # c (r - b)
        discount_t = 1.0 if timestep.discount is None else float(timestep.discount)
        # Lines 7-20: learn, and choose u_{k+1}.
        if learning == "none":  # only lines 9 / 12-13: the next action
            policy = step.next_policy(x_t, x_tm1, u)
        else:
            transition = Transition(x_tm1, u_pol, u, du, r_t, discount_t, x_t, k == 0)
            policy = step.learn(transition, learning == "all").policy_t
        x_tm1 = x_t
        k += 1  # line 23
    step.end_episode(episode_return, exploring)
    return episode_return
