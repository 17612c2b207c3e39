"""One learning step of the standard actor-critic (SAC, Sec. III-A), top to bottom."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mlac.reference.common import Function, ReferenceStep, Transition, critic_update
from mlac.rules import td_error

if TYPE_CHECKING:
    from mlac.agents.sac.settings import SACConfig


class SACStep(NamedTuple):
    """What a SAC step produces besides the updates.

    Attributes:
      td_error: delta_k (line 7).
      policy_t: pi(x_{k+1}) (line 9), the unsaturated output for the next action.
    """

    td_error: float
    policy_t: np.ndarray


def sac_step(
    settings: SACConfig,
    critic: Function,
    actor: Function,
    x_tm1: np.ndarray,
    u_tm1: np.ndarray,
    du_tm1: np.ndarray,
    r_t: float,
    discount_t: float,
    x_t: np.ndarray,
    policy_learns: bool = True,
) -> SACStep:
    """Learns from (x_k, u_k, r_{k+1}, x_{k+1}) and chooses pi(x_{k+1}) (Algorithm 1, SAC).

    Args:
      settings: ``SACConfig`` (gamma, update_order).
      critic: V(x).
      actor: pi(x).
      x_tm1: x_k.
      u_tm1: u_k, the applied (saturated) action.
      du_tm1: Delta u_k, the exploration term added at x_k (unclipped).
      r_t: r_{k+1}.
      discount_t: 0 at a termination, else 1.
      x_t: x_{k+1}.
      policy_learns: False for a step whose actor does not learn (a greedy episode
        under ``greedy_learning`` "models"; ``greedy_learning`` says which).
    """
    # Line 7, eq. (1a): the TD error of the critic before its update.
    v_tm1 = critic.value(x_tm1)[0]
    v_t = critic.value(x_t)[0]
    delta = td_error(r_t, discount_t, settings.gamma, v_tm1, v_t)
    # Line 9: u_{k+1} <- pi(x_{k+1}), from the actor before its update (Algorithm 1's order).
    next_before_update = settings.update_order == "algorithm1"
    policy_before = actor.value(x_t) if next_before_update else None
    # Line 10, eq. (2): the actor moves along the explored direction,
    # theta_a <- theta_a + alpha_a delta_k Delta u_k grad pi(x_k) (an LLR actor stores u_k).
    if policy_learns:
        actor.update(x_tm1, delta * du_tm1, u_tm1)
    # The authors' code ("code") chooses the next action only after line 10.
    policy_t = policy_before if next_before_update else actor.value(x_t)
    # Lines 19-20, eqs. (1b)-(1c): the critic.
    critic_update(critic, x_tm1, delta, v_tm1)
    return SACStep(delta, policy_t)


class SACReference(ReferenceStep):
    """SAC's step for ``mlac.reference.episode.run_episode``: ``sac_step`` on the critic and
    the actor."""

    def next_policy(self, x_t: np.ndarray, x_tm1: np.ndarray, u_tm1: np.ndarray) -> np.ndarray:
        return self.approximators["actor"].value(x_t)

    def learn(self, t: Transition, policy_learns: bool = True) -> SACStep:
        f = self.approximators
        return sac_step(
            self.settings, f["critic"], f["actor"], t.x_tm1, t.u_tm1, t.du_tm1, t.r_t,
            t.discount_t, t.x_t, policy_learns,
        )  # fmt: skip
