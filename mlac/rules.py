"""The small rules of Algorithm 1 that every algorithm shares, one pure function each.

Both paths import them: the reference steps (``mlac/agents/*/reference.py``, plain numpy) and
the fast agents (``mlac/agents/*/agent.py``).  Where the fast path computes a rule in a
compiled kernel or in plain floats for speed (``mlac.agents._kernels.process_sample``, the
MLAC agent's saturation test), the kernel cites the rule here and the parity tests
(``tests/test_reference_agents.py``) hold the two equal.
"""

from __future__ import annotations

import numpy as np

from mlac.angles import wrap_angle

__all__ = [
    "GREEDY_LEARNING",
    "explores",
    "greedy_learning",
    "learned_reward",
    "near_bounds",
    "process_target",
    "reward_gradient_source",
    "saturate",
    "saturation_limits",
    "td_error",
]

#: What may learn in a greedy episode: everything, the critic and the process and reward
#: models (not the actor or the reference model), or nothing.
GREEDY_LEARNING = ("all", "models", "none")


def saturate(u: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """u clipped to the action bounds [low, high] (two ufuncs: ``np.clip``'s wrapper costs
    microseconds per call)."""
    return np.minimum(np.maximum(u, low), high)


def learned_reward(r: float, scale: float, shift: float) -> float:
    """The reward the agent learns from: c (r - b), c = ``agent.reward_scale``, b =
    ``agent.reward_shift`` (returns are reported in the task's own r)."""
    return (r - shift) * scale


def td_error(r_t: float, discount_t: float, gamma: float, v_tm1: float, v_t: float) -> float:
    """Algorithm 1, line 7, eq. (1a): delta_k = r_{k+1} + gamma V(x_{k+1}) - V(x_k).

    ``discount_t`` is 0 at a termination (no bootstrap) and 1 otherwise, a time-limit
    truncation included.
    """
    return r_t + gamma * discount_t * v_t - v_tm1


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


def greedy_learning(code_rule: str, setting: str) -> str:
    """What learns in a greedy episode ("all", "models" or "none"): ``setting``, where
    "code" means the authors' code's rule for the algorithm (``AlgorithmSpec.greedy_learning``:
    SAC everything, MLAC all but the actor, RMAC nothing)."""
    return code_rule if setting == "code" else setting


def process_target(x_tm1: np.ndarray, x_t: np.ndarray, angle_mask: np.ndarray) -> np.ndarray:
    """Algorithm 1, line 17: the process model's target for the input (x_k, u_k), the measured
    x_{k+1} with its angles continued from x_k (x_k + wrap(x_{k+1} - x_k)): the model predicts
    the change of an angle, not a jump across the +-pi seam."""
    return np.where(angle_mask, x_tm1 + wrap_angle(x_t - x_tm1), x_t)


def saturation_limits(
    low: np.ndarray, high: np.ndarray, threshold: float
) -> tuple[np.ndarray, np.ndarray]:
    """(centre, limit) of the action box: an input u_j is near its bound where
    |u_j - centre_j| > limit_j = threshold (high_j - centre_j) (Sec. IV-A; the code: 0.92)."""
    centre = 0.5 * (low + high)
    return centre, threshold * (high - centre)


def near_bounds(u: np.ndarray, centre: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """The inputs of u beyond their ``saturation_limits``: where MLAC zeroes df/du (Sec. IV-A)."""
    return np.abs(u - centre) > limit


def reward_gradient_source(setting: str, task_gives_gradient: bool) -> str:
    """Where MLAC takes dr/du from: ``setting`` ("task" or "learned"), where "auto" means the
    task's derivative where it gives one, else a learned reward model."""
    if setting != "auto":
        return setting
    return "task" if task_gives_gradient else "learned"
