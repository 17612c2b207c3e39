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


# What the authors' code learns in its greedy final episode (``greedy_learning = "code"``):
# SAC everything, MLAC all but the actor, RMAC nothing (reference/libacrl.md sections 6, 8).
GREEDY_LEARNING_OF_THE_CODE = {"sac": "all", "mlac": "models", "rmac": "none"}


def greedy_learning(algo: str, setting: str) -> str:
    """What learns in a greedy episode: "all", "models" (the critic and the process and
    reward models, not the actor or the reference model) or "none"; ``setting`` "code" is
    the authors' code's rule for ``algo``."""
    return GREEDY_LEARNING_OF_THE_CODE[algo] if setting == "code" else setting


def explores(k: int, episode: int, interval: int, shifted: bool = False) -> bool:
    """Whether step k of an episode gets a fresh exploration draw (Algorithm 1, lines 3 and
    21, on the authors' schedule).

    Every ``interval`` steps, from step 0 (k mod interval == 0; interval 1 is Algorithm 1
    literally); ``shifted`` is RMAC's schedule in the authors' code: the action chosen at
    step k - 1 with k - 1 mod interval == 0 is explored (steps 1, 4, ..., 97 of 100 at
    interval 3), and the first action u_0 only in the experiment's first episode (0).
    """
    if not shifted:
        return k % interval == 0
    return episode == 0 if k == 0 else (k - 1) % interval == 0


def exploration(explored: bool, sigma: float, rng: np.random.Generator, m: int) -> np.ndarray:
    """Algorithm 1, line 21: Delta u_k ~ N(0, sigma^2) on a step that ``explores``, and
    exactly zero on the others (the draw is not held)."""
    if not explored or sigma == 0.0:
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
