"""One learning step of the model-learning actor-critic (MLAC, Sec. III-B), top to bottom."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mlac.reference.common import (
    Function,
    ReferenceStep,
    Transition,
    critic_update,
    process_model_update,
)
from mlac.rules import near_bounds, reward_gradient_source, saturate, saturation_limits, td_error
from mlac.spec import TaskInfo

if TYPE_CHECKING:
    from mlac.agents.mlac.settings import MLACConfig


class MLACStep(NamedTuple):
    """What an MLAC step produces besides the updates.

    Attributes:
      td_error: delta_k (line 7).
      policy_t: pi(x_{k+1}) (line 9), the unsaturated output for the next action.
      actor_error: g, the actor's error at x_k (eq. (3)); None in a greedy step.
    """

    td_error: float
    policy_t: np.ndarray
    actor_error: np.ndarray | None


def actor_error(
    settings: MLACConfig,
    task: TaskInfo,
    critic: Function,
    process: Function,
    x: np.ndarray,
    u_pol: np.ndarray,
    reward: Function | None = None,
) -> np.ndarray:
    """MLAC's actor error g at state x and saturated policy action u_pol, eq. (3).

    With ``settings.gradient = "reward"`` (the authors' code) g = d/du [r(x, u) + gamma
    V(f(x, u))] = dr/du + gamma dV/dx'(x') df/du; with "eq3", g = dV/dx'(x') df/du, the
    product of eq. (3) without the reward term, where x' = f(x, u_pol) (eq. (3) as printed
    takes V's gradient at x_k).  With ``zero_gradient_near_bounds`` (Sec. IV-A), df/du is
    zero for the inputs beyond ``saturation_threshold`` of the bound.  dr/du is the task's
    derivative, or the input Jacobian of the learned reward model ``reward`` r(x, u) at
    (x, u_pol) (``agent.reward_gradient``, ``mlac.rules.reward_gradient_source``).
    """
    n = task.state_dim
    x_pred, df_dxu = process.value_and_jacobian(np.concatenate((x, u_pol)))  # x' = f(x, u)
    _, dv_dx = critic.value_and_jacobian(x_pred)  # dV/dx' at x', shape (1, n)
    df_du = df_dxu[:, n:].copy()
    if settings.zero_gradient_near_bounds:
        centre, limit = saturation_limits(
            task.action_low, task.action_high, settings.saturation_threshold
        )
        df_du[:, near_bounds(u_pol, centre, limit)] = 0.0
    dv_du = dv_dx[0] @ df_du
    if settings.gradient == "eq3":
        return dv_du
    source = reward_gradient_source(
        settings.reward_gradient, task.reward_input_gradient is not None
    )
    if source == "learned":  # the reward model learns c r already
        dr_du = reward.value_and_jacobian(np.concatenate((x, u_pol)))[1][0, n:]
    else:  # dr/du of the reward the agent learns from, c r (c = settings.reward_scale)
        dr_du = settings.reward_scale * task.reward_input_gradient(x, u_pol)
    return dr_du + settings.gamma * dv_du


def mlac_step(
    settings: MLACConfig,
    task: TaskInfo,
    critic: Function,
    actor: Function,
    process: Function,
    x_tm1: np.ndarray,
    u_pol_tm1: np.ndarray,
    u_tm1: np.ndarray,
    r_t: float,
    discount_t: float,
    x_t: np.ndarray,
    first_step: bool,
    policy_learns: bool = True,
    reward: Function | None = None,
) -> MLACStep:
    """Learns from (x_k, u_k, r_{k+1}, x_{k+1}) and chooses pi(x_{k+1}) (Algorithm 1, MLAC).

    Args:
      settings: ``MLACConfig``.
      task: Action bounds, angles and the reward's input derivative.
      critic: V(x).
      actor: pi(x).
      process: The process model f(x, u) -> x'.
      x_tm1: x_k.
      u_pol_tm1: The saturated policy action selected at x_k (before exploration).
      u_tm1: u_k, the applied (saturated) action.
      r_t: r_{k+1}.
      discount_t: 0 at a termination, else 1.
      x_t: x_{k+1}.
      first_step: Whether k = 0 (the actor has not changed since u_pol_tm1 was selected).
      policy_learns: False for a step whose actor does not learn (a greedy episode
        under ``greedy_learning`` "models"; ``greedy_learning`` says which).
      reward: The learned reward model r(x, u), or None: it gives dr/du where
        ``agent.reward_gradient`` resolves to "learned", and learns (x_k, u_k) -> r_{k+1} as
        the process model learns x_{k+1}.
    """
    # Line 7, eq. (1a): the TD error of the critic before its update.
    v_tm1 = critic.value(x_tm1)[0]
    v_t = critic.value(x_t)[0]
    delta = td_error(r_t, discount_t, settings.gamma, v_tm1, v_t)
    algorithm1 = settings.update_order == "algorithm1"
    # Line 9: u_{k+1} <- pi(x_{k+1}), from the actor before its update (Algorithm 1's order).
    policy_before = actor.value(x_t) if algorithm1 else None
    # Line 10, eq. (3): the actor moves along g, theta_a <- theta_a + alpha_a g grad pi(x_k),
    # with g taken at the current actor's output at x_k (under Algorithm 1's order, u_pol_tm1
    # came from the actor before its last update) or at the selected action.
    g = None
    if policy_learns:
        current = algorithm1 and settings.gradient_at == "current" and not first_step
        u_pol = (
            saturate(actor.value(x_tm1), task.action_low, task.action_high)
            if current
            else u_pol_tm1
        )
        g = actor_error(settings, task, critic, process, x_tm1, u_pol, reward)
        actor.update(x_tm1, g, u_tm1)  # an LLR actor stores the applied action
    # The authors' code ("code") chooses the next action only after line 10.
    policy_t = policy_before if algorithm1 else actor.value(x_t)
    # Line 17: the process model, with the applied action.
    process_model_update(process, x_tm1, u_tm1, x_t, task.angle_mask)
    # The reward model, as the process model: r(x_k, u_k) -> r_{k+1}.
    if reward is not None:
        reward.update_towards(np.concatenate((x_tm1, u_tm1)), np.array([r_t]))
    # Lines 19-20, eqs. (1b)-(1c): the critic.
    critic_update(critic, x_tm1, delta, v_tm1)
    return MLACStep(delta, policy_t, g)


class MLACReference(ReferenceStep):
    """MLAC's step for ``mlac.reference.episode.run_episode``: ``mlac_step`` on the critic,
    the actor, the process model and, where the configuration has one, the reward model."""

    def next_policy(self, x_t: np.ndarray, x_tm1: np.ndarray, u_tm1: np.ndarray) -> np.ndarray:
        return self.approximators["actor"].value(x_t)

    def learn(self, t: Transition, policy_learns: bool = True) -> MLACStep:
        f = self.approximators
        return mlac_step(
            self.settings, self.task, f["critic"], f["actor"], f["process"], t.x_tm1,
            t.u_pol_tm1, t.u_tm1, t.r_t, t.discount_t, t.x_t, t.first_step, policy_learns,
            f.get("reward"),
        )  # fmt: skip
