"""Sign-SAC's fast agent."""

from __future__ import annotations

import numpy as np

from mlac.agents.base import Agent


class SignSAC(Agent):
    """The step of ``SignSACReference`` on the fast approximators."""

    NAME = "sign-sac"  # its name in mlac.registry

    def __init__(self, settings, task, approximators, rng, spec=None) -> None:
        super().__init__(settings, task, approximators, rng, spec)
        self.actor = self.approximators["actor"]
        self._sign = settings.actor_error == "sign"

    def _policy(self, x: np.ndarray) -> np.ndarray:
        return self.actor.value(x)

    def _learn(self) -> None:
        delta = self._critic_step()
        if self.policy_learns:
            scale = np.sign(delta) if self._sign else delta
            self.actor.update(self._x_tm1, scale * self._du, self._u)
        self._next_policy = self.actor.value(self._x_t)
