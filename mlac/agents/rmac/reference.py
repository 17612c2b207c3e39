"""One learning step of the reference-model actor-critic (RMAC, Sec. III-C), top to bottom."""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from mlac.angles import wrap_angle
from mlac.reference.common import (
    Function,
    ReferenceStep,
    Transition,
    critic_update,
    process_model_update,
)
from mlac.rules import saturate, td_error
from mlac.spec import TaskInfo

if TYPE_CHECKING:
    from mlac.agents.rmac.settings import RMACConfig


class RMACStep(NamedTuple):
    """What an RMAC step produces besides the updates.

    Attributes:
      td_error: delta_k (line 7).
      policy_t: The saturated action for x_{k+1} from the inverse model (line 13).
      reference_t: R(x_{k+1}), the desired next state (line 12).
    """

    td_error: float
    policy_t: np.ndarray
    reference_t: np.ndarray


def wrapped(error: np.ndarray, angle_mask: np.ndarray) -> np.ndarray:
    """A state difference with its angle entries wrapped to [-pi, pi)."""
    return np.where(angle_mask, wrap_angle(error), error)


def least_squares(b: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares v of b v = rhs (0 where b is zero)."""
    if not b.any():
        return np.zeros(b.shape[1])
    return np.linalg.lstsq(b, rhs, rcond=None)[0]


def rmac_policy(
    settings: RMACConfig,
    task: TaskInfo,
    process: Function,
    reference: Function,
    x_t: np.ndarray,
    x_tm1: np.ndarray,
    u_tm1: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1, lines 12-13: (R(x_{k+1}), u_{k+1}), the action from the inverse process
    model that reaches the reference model's desired state, saturated.

    ``settings.inverse = "taylor"`` (the paper): the first-order Taylor expansion of f around
    (x_{k+1}, u_k), f + df/du (u - u_k) = R(x_{k+1}), solved for the increment u - u_k.
    "code" (the authors' LLR variant): the model around the previous pair (x_k, u_k),
    extrapolated to x_{k+1}, solved for the absolute action.
    """
    n = task.state_dim
    x_desired = reference.value(x_t)  # line 12: x^_{k+2} = R(x_{k+1})
    if settings.inverse == "taylor":
        f0, df = process.value_and_jacobian(np.concatenate((x_t, u_tm1)))
        du = least_squares(df[:, n:], wrapped(x_desired - f0, task.angle_mask))
        u = u_tm1 + du
    else:
        f0, df = process.value_and_jacobian(np.concatenate((x_tm1, u_tm1)))
        b = df[:, n:]
        dx = wrapped(x_t - x_tm1, task.angle_mask)
        rhs = wrapped(x_desired - f0, task.angle_mask) - df[:, :n] @ dx + b @ u_tm1
        u = least_squares(b, rhs)
    return x_desired, saturate(u, task.action_low, task.action_high)


def best_reachable_state(
    task: TaskInfo, critic: Function, process: Function, x: np.ndarray
) -> np.ndarray:
    """Algorithm 1, line 14: x_r, the predicted next state of highest value V over the
    corners of the action box (the reachable set's extremes; ties to the first corner)."""
    corners = itertools.product(*zip(task.action_low, task.action_high, strict=True))
    predictions = [process.value(np.concatenate((x, corner))) for corner in corners]
    values = [critic.value(p)[0] for p in predictions]
    return predictions[int(np.argmax(values))]


def rmac_step(
    settings: RMACConfig,
    task: TaskInfo,
    critic: Function,
    process: Function,
    reference: Function,
    x_tm1: np.ndarray,
    u_tm1: np.ndarray,
    reference_tm1: np.ndarray,
    r_t: float,
    discount_t: float,
    x_t: np.ndarray,
    policy_learns: bool = True,
) -> RMACStep:
    """Learns from (x_k, u_k, r_{k+1}, x_{k+1}) and chooses u_{k+1} (Algorithm 1, RMAC).

    Args:
      settings: ``RMACConfig``.
      task: Action bounds and angles.
      critic: V(x).
      process: The process model f(x, u) -> x'.
      reference: The reference model R(x) -> desired next state.
      x_tm1: x_k.
      u_tm1: u_k, the applied (saturated) action.
      reference_tm1: R(x_k) as computed when u_k was chosen (line 12 of the last step).
      r_t: r_{k+1}.
      discount_t: 0 at a termination, else 1.
      x_t: x_{k+1}.
      policy_learns: False for a step whose reference model does not learn (a greedy episode
        under ``greedy_learning`` "models"; ``greedy_learning`` says which).
    """
    # Line 7, eq. (1a): the TD error of the critic before its update.
    v_tm1 = critic.value(x_tm1)[0]
    v_t = critic.value(x_t)[0]
    delta = td_error(r_t, discount_t, settings.gamma, v_tm1, v_t)
    # Lines 12-13: u_{k+1} from R and f as they are before this step's updates.
    reference_t, policy_t = rmac_policy(settings, task, process, reference, x_t, x_tm1, u_tm1)
    if policy_learns:
        # Line 14: the best reachable state from x_k.
        x_r = best_reachable_state(task, critic, process, x_tm1)
        # Line 15, eq. (5): eta <- eta + alpha_r (x_r - x^_{k+1}) grad R(x_k), with
        # x^_{k+1} = R(x_k) of the current reference model ("fresh") or as line 12 of the
        # last step computed it, before that step's update ("stale": Algorithm 1 as written,
        # and the authors' code).
        if settings.reference_error == "stale":
            reference.update(x_tm1, x_r - reference_tm1, x_r)
        else:
            reference.update_towards(x_tm1, x_r)
    # Line 17: the process model, with the applied action.
    process_model_update(process, x_tm1, u_tm1, x_t, task.angle_mask)
    # Lines 19-20, eqs. (1b)-(1c): the critic.
    critic_update(critic, x_tm1, delta, v_tm1)
    return RMACStep(delta, policy_t, reference_t)


class RMACReference(ReferenceStep):
    """RMAC's step for ``mlac.reference.episode.run_episode``: ``rmac_step`` on the critic,
    the process model and the reference model, carrying R(x_k) from the step that chose u_k
    (``reference_tm1``)."""

    def __init__(self, settings: RMACConfig, task: TaskInfo, approximators: dict) -> None:
        super().__init__(settings, task, approximators)
        self.shifted_exploration = settings.exploration_steps == "code"
        self.reference_tm1 = np.zeros(task.state_dim)

    def next_policy(self, x_t: np.ndarray, x_tm1: np.ndarray, u_tm1: np.ndarray) -> np.ndarray:
        f = self.approximators
        self.reference_tm1, policy = rmac_policy(
            self.settings, self.task, f["process"], f["reference"], x_t, x_tm1, u_tm1
        )
        return policy

    def learn(self, t: Transition, policy_learns: bool = True) -> RMACStep:
        f = self.approximators
        step = rmac_step(
            self.settings, self.task, f["critic"], f["process"], f["reference"], t.x_tm1,
            t.u_tm1, self.reference_tm1, t.r_t, t.discount_t, t.x_t, policy_learns,
        )  # fmt: skip
        self.reference_tm1 = step.reference_t
        return step
