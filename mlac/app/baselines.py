"""Yardsticks measured by the same loop as learning: doing nothing, and random actions."""

from __future__ import annotations

from collections.abc import Sequence

import dm_env
import numpy as np

from mlac.app.tasks import make_environment, task_info
from mlac.config import ExperimentConfig
from mlac.loop import EnvironmentLoop

POLICIES = ("zero", "random")


class FixedPolicy:
    """An actor of the loop's protocol that learns nothing: the zero action ("zero"; clipped
    into the action box where the box does not hold zero), or one drawn uniformly from the
    box at every step ("random")."""

    def __init__(self, policy: str, low: np.ndarray, high: np.ndarray, seed: int) -> None:
        if policy not in POLICIES:
            raise ValueError(f"unknown baseline policy {policy!r}; allowed: {', '.join(POLICIES)}")
        self.policy = policy
        self.exploring = False
        self._low, self._high = low, high
        self._rest = np.clip(np.zeros_like(low), low, high)
        self._rng = np.random.default_rng(seed)

    def observe_first(self, timestep: dm_env.TimeStep) -> None:
        del timestep

    def select_action(self, observation) -> np.ndarray:
        del observation
        if self.policy == "zero":
            return self._rest.copy()
        return self._rng.uniform(self._low, self._high)

    def observe(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        del action, next_timestep

    def update(self) -> None:
        pass


def baseline_returns(
    config: ExperimentConfig, policy: str, seeds: Sequence[int], episodes: int = 1
) -> np.ndarray:
    """Returns of ``policy`` ("zero" or "random") on the configuration's environment, one
    row per seed (the environment of ``run_experiment`` for that seed), shape
    (len(seeds), episodes)."""
    rows = []
    for seed in seeds:
        environment = make_environment(config, seed)
        task = task_info(environment)
        actor = FixedPolicy(policy, task.action_low, task.action_high, seed)
        loop = EnvironmentLoop(environment, actor)
        rows.append(
            [loop.run_episode(greedy=True, learn=False).episode_return for _ in range(episodes)]
        )
    return np.array(rows, dtype=np.float64)
