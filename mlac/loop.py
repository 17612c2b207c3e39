"""The environment loop: runs episodes of an agent in a dm_env environment."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import dm_env
import numpy as np


class Actor(Protocol):
    """What the loop asks of an agent: the acme actor protocol and an ``exploring`` switch."""

    exploring: bool

    def observe_first(self, timestep: dm_env.TimeStep) -> None: ...

    def select_action(self, observation: Any) -> np.ndarray: ...

    def observe(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None: ...

    def update(self) -> None: ...


@dataclass(frozen=True)
class EpisodeResult:
    """One episode.

    Attributes:
      episode: Its index in the experiment (0-based).
      episode_return: The undiscounted sum of its rewards.
      steps: Its number of control steps.
      wall_time: Seconds it took.
      greedy: Whether it ran without exploration.
    """

    episode: int
    episode_return: float
    steps: int
    wall_time: float
    greedy: bool


class EnvironmentLoop:
    """Drives an agent through episodes with the acme actor protocol.

    Per episode: ``observe_first(reset())``, then per step ``select_action``, ``step``,
    ``observe`` and (when learning) ``update``, until the time step is the last.

    Args:
      environment: Any ``dm_env.Environment``.
      agent: An ``Actor``: ``observe_first``, ``select_action``, ``observe``, ``update``
        and an ``exploring`` attribute (e.g. ``mlac.agents.MLAC``).
      hooks: Called with each ``EpisodeResult`` (progress, logging).
      step_hooks: Called with (agent, action, timestep) after every step (e.g. recording).
    """

    def __init__(
        self,
        environment: dm_env.Environment,
        agent: Actor,
        hooks: Sequence[Callable[[EpisodeResult], None]] = (),
        step_hooks: Sequence[Callable[[Actor, np.ndarray, dm_env.TimeStep], None]] = (),
    ) -> None:
        self.environment = environment
        self.agent = agent
        self.hooks = list(hooks)
        self.step_hooks = list(step_hooks)
        self.episodes_done = 0

    def run_episode(self, greedy: bool = False, learn: bool = True) -> EpisodeResult:
        """Runs one episode; ``greedy`` turns exploration off, ``learn=False`` all updates."""
        env, agent = self.environment, self.agent
        agent.exploring = not greedy
        start = time.perf_counter()
        timestep = env.reset()
        agent.observe_first(timestep)
        total, steps = 0.0, 0
        while not timestep.last():
            action = agent.select_action(timestep.observation)
            timestep = env.step(action)
            agent.observe(action, timestep)
            if learn:
                agent.update()
            total += timestep.reward
            steps += 1
            for hook in self.step_hooks:
                hook(agent, action, timestep)
        result = EpisodeResult(
            self.episodes_done, float(total), steps, time.perf_counter() - start, greedy
        )
        self.episodes_done += 1
        for hook in self.hooks:
            hook(result)
        return result

    def run(self, episodes: int, greedy_final_episode: bool = True) -> list[EpisodeResult]:
        """Runs a learning experiment's episodes; the last one greedy if asked."""
        return [
            self.run_episode(greedy=greedy_final_episode and i == episodes - 1)
            for i in range(episodes)
        ]
