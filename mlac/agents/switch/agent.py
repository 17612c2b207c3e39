"""The fast switching agent: RMAC acts first, MLAC once RMAC's learning stops rising."""

from __future__ import annotations

from collections.abc import Mapping

import dm_env
import numpy as np

from mlac import registry
from mlac.agents.base import Agent
from mlac.agents.mlac.agent import MLAC
from mlac.agents.rmac.agent import RMAC
from mlac.agents.switch.rule import switch_due
from mlac.agents.switch.settings import SwitchConfig
from mlac.approximators.base import Approximator
from mlac.registry import AlgorithmSpec
from mlac.spec import TaskInfo


class Switch(Agent):
    """RMAC -> MLAC switching (Section VI): an RMAC agent and an MLAC agent on one critic and
    one process model (and one exploration generator); the RMAC agent acts until
    ``switch_due`` (``mlac.agents.switch.rule``) at the start of an episode, the MLAC agent
    from then on.

    Each protocol call goes to the acting agent, which runs its own Algorithm 1 step (the
    critic, the process model and its policy).  While RMAC acts and its policy learns, the
    switching agent adds, after each step, the actor's regression onto RMAC's saturated
    policy action at x_k (``actor_start = "regression"``: ``actor.update_towards(x_k, u_pol)``)
    and, where MLAC learns its reward model, that model's update on (x_k, u_k) -> r_{k+1}, so
    that everything MLAC needs carries over.  It keeps the returns of its learning episodes
    (``returns``) and the episode MLAC started in (``switched_at``, -1 before).
    """

    NAME = "switch"  # its name in mlac.registry

    def __init__(
        self,
        settings: SwitchConfig,
        task: TaskInfo,
        approximators: dict[str, Approximator],
        rng: np.random.Generator,
        spec: AlgorithmSpec | None = None,
    ) -> None:
        super().__init__(settings, task, approximators, rng, spec)
        self.rmac = RMAC(settings, task, approximators, rng, registry.algorithm("rmac"))
        self.mlac = MLAC(settings, task, approximators, rng, registry.algorithm("mlac"))
        self.rmac.exploration = self.mlac.exploration = self.exploration  # one generator
        self.actor = self.approximators["actor"]
        self.reward_model = self.approximators.get("reward")
        self.acting: RMAC | MLAC = self.rmac
        self.switched_at = -1
        self.returns: list[float] = []
        self._regress = settings.actor_start == "regression"
        self._return = 0.0
        self._exploring = True

    @property
    def exploring(self) -> bool:  # type: ignore[override]
        """Whether the episode explores (and learns as a learning episode): both agents'."""
        return self._exploring

    @exploring.setter
    def exploring(self, value: bool) -> None:
        self._exploring = value
        for agent in ("rmac", "mlac"):
            if agent in self.__dict__:
                self.__dict__[agent].exploring = value

    @property
    def td_error(self) -> float:  # type: ignore[override]
        """The acting agent's last TD error."""
        return self.acting.td_error if "acting" in self.__dict__ else float("nan")

    @td_error.setter
    def td_error(self, value: float) -> None:  # the base class's initial NaN
        pass

    @property
    def switched(self) -> bool:
        """Whether MLAC acts."""
        return self.acting is self.mlac

    # ------------------------------------------------------------------ the acme protocol

    def observe_first(self, timestep: dm_env.TimeStep) -> None:
        """Starts an episode: switches to MLAC first if ``switch_due`` -- only at the start of
        a learning episode (a greedy or evaluation episode acts with the policy learning
        ended with)."""
        self.episode += 1
        due = self.exploring and not self.switched  # greedy and evaluation episodes: never
        if due and switch_due(self.settings, self.episode, self.returns):
            self.acting, self.switched_at = self.mlac, self.episode
        for approximator in self.approximators.values():
            approximator.reset_traces()  # the roles the acting agent does not have too
        self.acting.episode = self.episode - 1  # its observe_first counts this one
        self.acting.observe_first(timestep)
        self._return = 0.0

    def select_action(self, observation: Mapping[str, np.ndarray] | np.ndarray) -> np.ndarray:
        return self.acting.select_action(observation)

    def observe(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        self.acting.observe(action, next_timestep)
        self._return += float(next_timestep.reward)
        if next_timestep.last() and self.exploring:
            self.returns.append(self._return)

    def update(self) -> None:
        """The acting agent's step; while RMAC acts, then the actor's regression onto RMAC's
        policy action (where the policy learns) and the reward model's update (where the
        models learn)."""
        agent = self.acting
        if agent is self.mlac:
            agent.update()
            return
        x, u_pol, u, r = agent._x_tm1, agent._u_pol, agent._u, agent._r
        policy_learns = agent.policy_learns
        models_learn = agent.exploring or agent.greedy_learning != "none"
        agent.update()
        if self._regress and policy_learns:
            self.actor.update_towards(x, u_pol)
        if self.reward_model is not None and models_learn:
            self.reward_model.update_towards(np.concatenate((x, u)), np.array([r]))

    def _policy(self, x: np.ndarray) -> np.ndarray:
        return self.acting._policy(x)

    def _learn(self) -> None:  # update() runs the acting agent's step
        raise NotImplementedError

    # ------------------------------------------------------------------ persistence

    def state_dict(self) -> dict[str, np.ndarray]:
        """The approximators' arrays, the learning returns and the switching episode."""
        arrays = super().state_dict()
        arrays["switch/returns"] = np.array(self.returns, dtype=np.float64)
        arrays["switch/switched_at"] = np.array(self.switched_at)
        return arrays

    def load_state_dict(self, arrays: dict[str, np.ndarray]) -> None:
        super().load_state_dict(arrays)
        self.returns = [float(r) for r in arrays["switch/returns"]]
        self.switched_at = int(arrays["switch/switched_at"])
        self.acting = self.mlac if self.switched_at >= 0 else self.rmac
