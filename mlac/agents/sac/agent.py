"""The fast SAC agent: the standard actor-critic (Sec. III-A), compiled approximators."""

from __future__ import annotations

import numpy as np

from mlac.agents.base import Agent
from mlac.agents.sac.settings import SACConfig
from mlac.approximators.base import Approximator
from mlac.registry import AlgorithmSpec
from mlac.spec import TaskInfo


class SAC(Agent):
    """SAC: a TD(lambda) critic (eq. (1)) and an actor moved along the explored direction.

    Actor update, eq. (2): theta_a <- theta_a + alpha_a * delta_k * Delta u_k * grad pi(x_k),
    with Delta u_k the (unclipped) exploration draw, as in the authors' code.  The critic
    update and the actor update both use the TD error of the critic before its update.
    """

    NAME = "sac"  # its name in mlac.registry

    def __init__(
        self,
        settings: SACConfig,
        task: TaskInfo,
        approximators: dict[str, Approximator],
        rng: np.random.Generator,
        spec: AlgorithmSpec | None = None,
    ) -> None:
        super().__init__(settings, task, approximators, rng, spec)
        self.actor = self.approximators["actor"]
        self._next_before_update = settings.update_order == "algorithm1"

    def _policy(self, x: np.ndarray) -> np.ndarray:
        return self.actor.value(x)

    def _learn(self) -> None:
        delta = self._critic_step()
        if self._next_before_update:  # Algorithm 1, line 9: u_{k+1} from the actor before line 10
            self._next_policy = self.actor.value(self._x_t)
        if self.policy_learns:  # in the code's greedy episode too: error 0, an LLR stores u_k
            self.actor.update(self._x_tm1, delta * self._du, self._u)
        if not self._next_before_update:
            self._next_policy = self.actor.value(self._x_t)
