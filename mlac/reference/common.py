"""The pieces of Algorithm 1 that SAC, MLAC and RMAC share, in plain numpy."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from mlac.angles import wrap_angle


class Function(Protocol):
    """What the algorithms ask of a learned function (``ReferenceRBF``, ``ReferenceLLR``)."""

    def value(self, x: np.ndarray) -> np.ndarray: ...

    def value_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def update(
        self, x: np.ndarray, error: np.ndarray | float, target: np.ndarray | float
    ) -> None: ...

    def update_towards(self, x: np.ndarray, target: np.ndarray) -> None: ...

    def reset_traces(self) -> None: ...


def saturate(u: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """u clipped to the action bounds [low, high]."""
    return np.minimum(np.maximum(u, low), high)


def exploration(
    k: int, sigma: float, interval: int, rng: np.random.Generator, m: int
) -> np.ndarray:
    """Algorithm 1, line 21: Delta u_k ~ N(0, sigma^2), drawn fresh every ``interval`` steps
    (k mod interval == 0) and zero in between (the authors' schedule; interval 1 draws on
    every step)."""
    if k % interval or sigma == 0.0:
        return np.zeros(m)
    return sigma * rng.standard_normal(m)


def select_action(
    policy_output: np.ndarray, du: np.ndarray, low: np.ndarray, high: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1, line 22: (u_pol, u) = the saturated policy output and the applied action,
    the exploration added to the unsaturated output and the sum saturated."""
    return saturate(policy_output, low, high), saturate(policy_output + du, low, high)


def td_error(r_t: float, discount_t: float, gamma: float, v_tm1: float, v_t: float) -> float:
    """Algorithm 1, line 7, eq. (1a): delta_k = r_{k+1} + gamma V(x_{k+1}) - V(x_k).

    ``discount_t`` is 0 at a termination (no bootstrap) and 1 otherwise, a time-limit
    truncation included.
    """
    return r_t + gamma * discount_t * v_t - v_tm1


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
    x_target = np.where(angle_mask, x_tm1 + wrap_angle(x_t - x_tm1), x_t)
    process.update_towards(np.concatenate((x_tm1, u_tm1)), x_target)
