"""The reference steps' shared glue, in plain numpy: what a learned function offers, the
exploration draw, action selection, and the critic and process-model updates (the small
rules themselves are ``mlac.rules``, shared with the fast agents)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from mlac.noise import ColoredNoise
from mlac.rules import process_target, saturate
from mlac.spec import TaskInfo

if TYPE_CHECKING:
    from mlac.agents.settings import AgentConfig


class Function(Protocol):
    """What the algorithms ask of a learned function (``ReferenceRBF``, ``ReferenceLLR``)."""

    def value(self, x: np.ndarray) -> np.ndarray: ...

    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def update(
        self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float
    ) -> None: ...

    def update_towards(self, x: np.ndarray, target: np.ndarray) -> None: ...

    def reset_traces(self) -> None: ...


def exploration(
    explored: bool,
    sigma: float,
    rng: np.random.Generator,
    m: int,
    colored: ColoredNoise | None = None,
) -> np.ndarray:
    """Algorithm 1, line 21: Delta u_k ~ N(0, sigma^2) on a step that ``explores`` (white),
    or sigma times the next value of the episode's ``colored`` sequence; exactly zero on the
    other steps (the draw is not held)."""
    if not explored or sigma == 0.0:
        return np.zeros(m)
    if colored is not None:
        return sigma * colored.draw()
    return sigma * rng.standard_normal(m)


def select_action(
    policy_output: np.ndarray, du: np.ndarray, low: np.ndarray, high: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1, line 22: (u_pol, u) = the saturated policy output and the applied action,
    the exploration added to the unsaturated output and the sum saturated."""
    return saturate(policy_output, low, high), saturate(policy_output + du, low, high)


def critic_update(critic: Function, x_tm1: np.ndarray, delta: float, v_tm1: float) -> None:
    """Algorithm 1, lines 19-20, eqs. (1b)-(1c): z_k = lambda gamma z_{k-1} + grad V(x_k),
    theta_{k+1} = theta_k + alpha_c delta_k z_k (a memory-based critic stores (x_k, V(x_k)))."""
    critic.update(x_tm1, delta, v_tm1)


def process_model_update(
    process: Function,
    x_tm1: np.ndarray,
    u_tm1: np.ndarray,
    x_t: np.ndarray,
    angle_mask: np.ndarray,
) -> None:
    """Algorithm 1, line 17: the process model f(x_k, u_k) moves towards the measured x_{k+1}.

    The target's angles continue x_k's (x_k + wrap(x_{k+1} - x_k)): the model predicts the
    change of an angle, not a jump across the +-pi seam.
    """
    process.update_towards(np.concatenate((x_tm1, u_tm1)), process_target(x_tm1, x_t, angle_mask))


class Transition(NamedTuple):
    """One step's experience, as Algorithm 1 names it.

    Attributes:
      x_tm1: x_k.
      u_pol_tm1: The saturated policy action selected at x_k (before exploration).
      u_tm1: u_k, the applied (saturated) action.
      du_tm1: Delta u_k, the exploration term added at x_k (unclipped).
      r_t: r_{k+1}, as the agent learns it (``mlac.rules.learned_reward``: c (r - b)).
      discount_t: 0 at a termination, else 1.
      x_t: x_{k+1}.
      first_step: Whether k = 0.
    """

    x_tm1: np.ndarray
    u_pol_tm1: np.ndarray
    u_tm1: np.ndarray
    du_tm1: np.ndarray
    r_t: float
    discount_t: float
    x_t: np.ndarray
    first_step: bool


class ReferenceStep(ABC):
    """One algorithm's learning step (Algorithm 1, lines 7-20) and its choice of the next
    action, in plain numpy: what ``run_episode`` drives, and what the fast agent is tested
    against (``AlgorithmSpec.reference``).  It holds what the algorithm carries from step
    to step (RMAC's R(x_k)).

    Args:
      settings: The algorithm's settings.
      task: Action bounds, angles and the reward's input derivative.
      approximators: Role -> function, initialised by the caller (line 2).
    """

    #: Whether the algorithm explores on RMAC's shifted schedule (``mlac.rules.explores``).
    shifted_exploration = False
    #: What learns in a greedy episode under the code's rule, where the step decides it (a
    #: switching agent: its acting algorithm's); None: ``AlgorithmSpec.greedy_learning``.
    code_rule: str | None = None

    def __init__(
        self, settings: AgentConfig, task: TaskInfo, approximators: dict[str, Function]
    ) -> None:
        self.settings = settings
        self.task = task
        self.approximators = approximators

    def start_episode(self, episode: int, exploring: bool) -> None:  # noqa: B027 - a hook
        """Called before an episode starts (its index, whether it explores); nothing here."""

    def end_episode(self, episode_return: float, exploring: bool) -> None:  # noqa: B027
        """Called when an episode has ended, with its (unscaled) return; nothing here."""

    @abstractmethod
    def next_policy(self, x_t: np.ndarray, x_tm1: np.ndarray, u_tm1: np.ndarray) -> np.ndarray:
        """The policy's output for x_{k+1} without learning (Algorithm 1, line 9; RMAC:
        lines 12-13 from x_k and u_k); at the start of an episode x_t = x_tm1 = x_0 and
        u_tm1 = u_{-1}, the saturated zero action."""

    @abstractmethod
    def learn(self, t: Transition, policy_learns: bool = True) -> StepResult:
        """Learns from the transition and chooses the policy output for x_{k+1};
        ``policy_learns`` False leaves the actor or the reference model as it is."""


class StepResult(NamedTuple):
    """What every learning step produces besides the updates.

    Attributes:
      td_error: delta_k (line 7).
      policy_t: The policy output for x_{k+1} (line 9; RMAC: line 13, saturated).
    """

    td_error: float
    policy_t: np.ndarray
