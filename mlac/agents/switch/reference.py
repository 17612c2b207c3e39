"""RMAC -> MLAC switching (Section VI) in plain numpy: RMAC's step, then MLAC's."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mlac.agents.mlac.reference import MLACReference
from mlac.agents.rmac.reference import RMACReference
from mlac.agents.switch.rule import switch_due
from mlac.reference.common import Function, ReferenceStep, StepResult, Transition
from mlac.spec import TaskInfo

if TYPE_CHECKING:
    from mlac.agents.switch.settings import SwitchConfig


class SwitchReference(ReferenceStep):
    """The switching agent's step for ``mlac.reference.episode.run_episode``: RMAC's step
    (``rmac_step``) until ``switch_due`` at the start of an episode, MLAC's (``mlac_step``)
    from then on, on the same critic and process model.

    While RMAC acts: after its step, where the policy learns, the actor's regression onto
    RMAC's saturated policy action, pi(x_k) <- u_pol,k (``actor_start = "regression"``), and,
    where the models learn, a learned reward model's update r(x_k, u_k) <- r_{k+1}.
    """

    def __init__(self, settings: SwitchConfig, task: TaskInfo, approximators: dict) -> None:
        super().__init__(settings, task, approximators)
        self.rmac = RMACReference(settings, task, approximators)
        self.mlac = MLACReference(settings, task, approximators)
        self.acting: ReferenceStep = self.rmac
        self.returns: list[float] = []
        self.switched_at = -1

    @property
    def shifted_exploration(self) -> bool:  # type: ignore[override]
        return self.acting.shifted_exploration

    @property
    def code_rule(self) -> str:  # type: ignore[override]
        """The acting algorithm's greedy-episode rule (RMAC: "none", MLAC: "models")."""
        return "models" if self.acting is self.mlac else "none"

    def start_episode(self, episode: int, exploring: bool) -> None:
        due = exploring and self.acting is self.rmac  # only a learning episode switches
        if due and switch_due(self.settings, episode, self.returns):
            self.acting, self.switched_at = self.mlac, episode

    def end_episode(self, episode_return: float, exploring: bool) -> None:
        if exploring:
            self.returns.append(episode_return)

    def next_policy(self, x_t: np.ndarray, x_tm1: np.ndarray, u_tm1: np.ndarray) -> np.ndarray:
        return self.acting.next_policy(x_t, x_tm1, u_tm1)

    def learn(self, t: Transition, policy_learns: bool = True) -> StepResult:
        step = self.acting.learn(t, policy_learns)
        if self.acting is self.rmac:
            f: dict[str, Function] = self.approximators
            if policy_learns and self.settings.actor_start == "regression":
                f["actor"].update_towards(t.x_tm1, t.u_pol_tm1)
            if "reward" in f:  # learn() runs only where the models learn
                f["reward"].update_towards(np.concatenate((t.x_tm1, t.u_tm1)), np.array([t.r_t]))
        return step
