"""What the fast agents share: the acme actor protocol, the TD error step, exploration."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping

import dm_env
import numpy as np

from mlac import registry
from mlac.agents._kernels import process_sample
from mlac.agents.settings import AgentConfig
from mlac.approximators.base import Approximator
from mlac.errors import DivergenceError
from mlac.noise import ColoredNoise, sequence_length
from mlac.rules import explores, greedy_learning, learned_reward, saturate, td_error
from mlac.spec import TaskInfo, flatten_observation

__all__ = ["Agent", "DivergenceError", "Exploration"]


class Exploration:
    """The exploration term Delta u, drawn fresh on the steps that explore: N(0, sigma^2)
    independently ("white", the paper's), or sigma times 1/f^beta noise ("colored",
    ``mlac.noise.ColoredNoise``, a fresh sequence each episode).

    Which steps explore is the agent's schedule (``Agent._explores``: every ``interval``
    steps, the authors' code); between them the term is exactly zero (the draw is not held).
    White normals are taken from the generator in blocks (the same numbers, in the same
    order, as one draw at a time, at a fraction of the cost).
    """

    BLOCK = 4096

    def __init__(
        self,
        sigma: float,
        interval: int,
        action_dim: int,
        rng: np.random.Generator,
        kind: str = "white",
        beta: float = 1.0,
        length: int = 0,
    ):
        self.sigma = float(sigma)
        self.interval = int(interval)
        self.kind = kind
        self._rng = rng
        self._m = action_dim
        self._block = np.empty(0)
        self._next = 0
        self._colored = ColoredNoise(beta, action_dim, length, rng) if kind == "colored" else None
        self.zero = np.zeros(action_dim)  # returned (shared, not to be modified) between draws

    def restart(self) -> None:
        """A new episode: the colored kind's next draw starts a fresh sequence."""
        if self._colored is not None:
            self._colored.restart()

    def draw(self) -> np.ndarray:
        """A fresh exploration term (a new array; ``zero`` when sigma is 0)."""
        if self.sigma == 0.0:
            return self.zero
        if self._colored is not None:
            return self.sigma * self._colored.draw()
        if self._next + self._m > self._block.size:
            rest = self._block[self._next :]
            fresh = self._rng.standard_normal(self.BLOCK * self._m)
            self._block, self._next = np.concatenate((rest, fresh)), 0
        start = self._next
        self._next += self._m
        return self.sigma * self._block[start : self._next]


class Agent(ABC):
    """An actor-critic agent driven through dm_env time steps (the acme actor protocol).

    The environment loop calls ``observe_first(timestep)`` at the start of an episode, then
    per step ``select_action(observation)``, ``observe(action, next_timestep)`` and
    ``update()``.  ``update`` learns from the last transition (x_k, u_k, r_{k+1}, x_{k+1}) as
    in the paper's Algorithm 1 and chooses the policy output for x_{k+1}, which the next
    ``select_action`` returns: the agent holds it keyed by the step, so a loop may pass
    copies of the observations.  A loop that does not learn may leave ``update`` out.

    Set ``exploring = False`` for a greedy episode: no exploration, and what learns is
    ``settings.greedy_learning`` (by default the authors' code's rule per algorithm).

    The algorithm's spec (``mlac.registry``: its roles and greedy-episode rule) is the one
    ``make_agent`` passes, else the one registered under the class's ``NAME``.  Subclasses
    set ``NAME`` and define ``_policy(x)`` (the policy's output) and
    ``_learn()``.

    Attributes:
      settings: The algorithm's settings (``SACConfig``, ``MLACConfig``, ``RMACConfig``).
      task: The task as the agent sees it.
      approximators: Role -> approximator (critic, actor, process, reference).
      td_error: The TD error delta_k of the last learning step (eq. (1a)).
    """

    NAME = ""

    def __init__(
        self,
        settings: AgentConfig,
        task: TaskInfo,
        approximators: dict[str, Approximator],
        rng: np.random.Generator,
        spec: registry.AlgorithmSpec | None = None,
    ) -> None:
        spec = spec or registry.algorithm(self.NAME)
        missing = [r for r in spec.roles if r not in approximators]
        if missing:
            raise ValueError(f"{spec.label} needs approximators for {', '.join(missing)}")
        self.settings = settings
        self.task = task
        roles = spec.roles + tuple(r for r in spec.optional_roles if r in approximators)
        self.approximators = {r: approximators[r] for r in roles}
        self.critic = approximators["critic"]
        self.gamma = float(settings.gamma)
        self._reward_scale = float(settings.reward_scale)
        self._reward_shift = float(settings.reward_shift)
        explore = settings.exploration
        self.exploration = Exploration(
            explore.sigma,
            explore.interval,
            task.action_dim,
            rng,
            explore.kind,
            explore.beta,
            sequence_length(explore.length),
        )
        self.exploring = True
        self.greedy_learning = greedy_learning(spec.greedy_learning, settings.greedy_learning)
        self.episode = -1  # the agent's episode (counted by observe_first)
        self.td_error = math.nan
        self._low, self._high = task.action_low, task.action_high
        self._angles = task.angle_mask
        self._pair = np.empty((2, task.state_dim))  # (x_k+1, x_k) for one batched critic call
        self._z_process = np.empty(task.state_dim + task.action_dim)  # (x_k, u_k)
        self._n, self._m = task.state_dim, task.action_dim
        self._k = 0  # the step whose action is selected next
        self._x_tm1: np.ndarray | None = None  # x_k
        self._x_t: np.ndarray | None = None  # x_{k+1}
        self._observed = False  # observe() has recorded x_{k+1}, update() has not yet run
        self._u_pol = np.zeros(self._m)  # saturated policy action at x_k
        self._du = np.zeros(self._m)  # exploration term at step k
        self._explored = False  # whether _du is a fresh draw (not zero)
        self._u = np.zeros(self._m)  # applied (saturated) action u_k
        self._r = 0.0
        self._discount = 1.0
        self._action: np.ndarray | None = None  # the array select_action returned last
        self._next_policy: np.ndarray | None = None  # the policy output chosen for x_{k+1}
        self._next_step = -1  # the step _next_policy belongs to

    # ------------------------------------------------------------------ the acme protocol

    def observe_first(self, timestep: dm_env.TimeStep) -> None:
        """Starts an episode: resets the eligibility traces and records x_0."""
        for approximator in self.approximators.values():
            approximator.reset_traces()
        self._k = 0
        self.episode += 1
        self.exploration.restart()
        self._x_tm1 = self._state(timestep.observation)
        self._observed = False
        self._next_step = -1
        self._start_episode()

    def select_action(self, observation: Mapping[str, np.ndarray] | np.ndarray) -> np.ndarray:
        """The policy output at the observation plus exploration, saturated to the bounds.

        At a step for which the last ``update`` chose the policy output (Algorithm 1, line 9)
        that output is used; the observation is then x_{k+1} of the last ``observe``.  The
        saturated policy output is kept as the policy action u_pol (MLAC's gradient is taken
        there); the exploration is added to the unsaturated output, as in the code.
        """
        if self._observed:  # a loop that does not learn: choose for x_{k+1} as update would
            self._next_policy = self._policy(self._state(observation))
            self._advance()
        if self._next_step == self._k:
            output = self._next_policy
        else:
            output = self._policy(self._state(observation))
        self._u_pol = self._saturate(output)
        zero = self.exploration.zero
        self._du = self.exploration.draw() if self.exploring and self._explores() else zero
        self._explored = self._du is not zero
        action = self._saturate(output + self._du) if self._explored else self._u_pol.copy()
        self._action = action
        return action

    def observe(self, action: np.ndarray, next_timestep: dm_env.TimeStep) -> None:
        """Records the applied action u_k (saturated), the reward r_{k+1} and x_{k+1}."""
        if action is self._action:  # the array select_action returned: saturated already
            self._u = action.copy()
        else:
            self._u = self._saturate(np.asarray(action, np.float64).reshape(-1))
        reward = float(next_timestep.reward)
        self._r = learned_reward(reward, self._reward_scale, self._reward_shift)
        self._discount = 1.0 if next_timestep.discount is None else float(next_timestep.discount)
        self._x_t = self._state(next_timestep.observation)
        self._observed = True

    def update(self) -> None:
        """Learns from the last transition (Algorithm 1) and moves on to x_{k+1}; in a greedy
        episode under ``greedy_learning`` "none" it only chooses the next action."""
        if self.exploring or self.greedy_learning != "none":
            self._learn()
        else:
            self._next_policy = self._policy(self._x_t)
        self._advance()

    @property
    def policy_learns(self) -> bool:
        """Whether this step updates the actor or the reference model: in a learning
        episode, and in a greedy one under ``greedy_learning`` "all"."""
        return self.exploring or self.greedy_learning == "all"

    def _advance(self) -> None:
        """Moves on to x_{k+1}, holding ``_next_policy`` as the policy output for step k + 1."""
        self._next_step = self._k + 1
        self._x_tm1 = self._x_t
        self._k += 1
        self._observed = False

    # ------------------------------------------------------------------ shared pieces

    def _explores(self) -> bool:
        """Whether the current step k draws exploration: k mod interval == 0 (the code)."""
        return explores(self._k, self.episode, self.exploration.interval)

    def _start_episode(self) -> None:  # noqa: B027 - optional hook
        """Per-episode set-up of a subclass (none by default)."""

    def _state(self, observation: Mapping[str, np.ndarray] | np.ndarray) -> np.ndarray:
        x = flatten_observation(observation)
        if x.size != self._n:
            raise ValueError(f"observation has {x.size} elements, the task info says {self._n}")
        if not all(map(math.isfinite, x.tolist())):  # faster than numpy for a few elements
            raise DivergenceError(f"the state became non-finite: {x}")
        return x

    def _saturate(self, u: np.ndarray) -> np.ndarray:
        """u clipped to the action bounds (``mlac.rules.saturate``)."""
        return saturate(u, self._low, self._high)

    def _critic_step(self, values: tuple[float, float] | None = None) -> float:
        """Eqs. (1a)-(1c): the TD error of the current critic, then the critic's update.

        Args:
          values: (V(x_k+1), V(x_k)) of the current critic when the caller has them, with
            x_k its last query (an LLR critic's update then reuses the search).

        Returns:
          The TD error delta_k (computed before the update).
        """
        if values is None:
            pair = self._pair
            pair[0] = self._x_t
            pair[1] = self._x_tm1  # queried last: an LLR critic's update reuses the search
            values = self.critic.predict(pair)[:, 0].tolist()
        v_t, v_tm1 = values
        if not (math.isfinite(v_tm1) and math.isfinite(v_t)):
            raise DivergenceError(f"the critic diverged: V(x_k) = {v_tm1}, V(x_k+1) = {v_t}")
        delta = td_error(self._r, self._discount, self.gamma, v_tm1, v_t)
        if not math.isfinite(delta):
            raise DivergenceError(f"the TD error became non-finite: {delta}")
        self.critic.update(self._x_tm1, delta, v_tm1)
        self.td_error = delta
        return delta

    def _process_step(self, process: Approximator, prediction: np.ndarray | None = None) -> None:
        """The process-model update: target x_{k+1} (unwrapped) at the input (x_k, u_k)
        (``mlac.rules.process_target``, compiled).

        ``prediction`` is f(x_k, u_k) when the caller has it already.
        """
        z = self._z_process
        target = np.empty(self._n)
        process_sample(self._x_tm1, self._u, self._x_t, self._angles, z, target)
        if prediction is None:
            process.update_towards(z, target)
        else:
            process.update(z, target - prediction, target)

    @abstractmethod
    def _policy(self, x: np.ndarray) -> np.ndarray:
        """The policy's output at the state x (the loop saturates it)."""

    @abstractmethod
    def _learn(self) -> None:
        """One learning step from (x_k, u_k, r_{k+1}, x_{k+1}); sets ``_next_policy``."""

    # ------------------------------------------------------------------ persistence

    def state_dict(self) -> dict[str, np.ndarray]:
        """The approximators' learned arrays, named ``<role>/<key>``."""
        return {
            f"{role}/{key}": value
            for role, approximator in self.approximators.items()
            for key, value in approximator.state_dict().items()
        }

    def load_state_dict(self, arrays: dict[str, np.ndarray]) -> None:
        """Restores the approximators' arrays as returned by ``state_dict``."""
        for role, approximator in self.approximators.items():
            prefix = f"{role}/"
            approximator.load_state_dict(
                {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
            )
