"""Sign-SAC's learning step in plain numpy."""

from __future__ import annotations

import numpy as np

from mlac.reference.common import ReferenceStep, StepResult, Transition, critic_update
from mlac.rules import td_error


class SignSACReference(ReferenceStep):
    """TD error, critic update, then the actor along sign(delta) Delta u; the next action
    from the updated actor."""

    def next_policy(self, x_t: np.ndarray, x_tm1: np.ndarray, u_tm1: np.ndarray) -> np.ndarray:
        return self.approximators["actor"].value(x_t)

    def learn(self, t: Transition, policy_learns: bool = True) -> StepResult:
        critic, actor = self.approximators["critic"], self.approximators["actor"]
        v_tm1, v_t = critic.value(t.x_tm1)[0], critic.value(t.x_t)[0]
        delta = td_error(t.r_t, t.discount_t, self.settings.gamma, v_tm1, v_t)
        critic_update(critic, t.x_tm1, delta, v_tm1)
        if policy_learns:
            scale = np.sign(delta) if self.settings.actor_error == "sign" else delta
            actor.update(t.x_tm1, scale * t.du_tm1, t.u_tm1)
        return StepResult(delta, actor.value(t.x_t))
