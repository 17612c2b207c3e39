"""What agents know of a task besides its time steps: action bounds, angles, dr/du, and
which inputs are translational (for the carry-over of distance weights)."""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TaskInfo:
    """The task as a model-based agent sees it (no MuJoCo, no ``envs``).

    It adapts to the contract ``envs`` states (``envs.ModelInfo``): the application layer
    fills it from the environment's model info (``from_model_info``).

    Attributes:
      action_low: Lower action bounds, shape (m,), finite.
      action_high: Upper action bounds, shape (m,), finite.
      angle_mask: Bool per element of the flattened observation: True for angles.
      reward_input_gradient: ``(x, u) -> dr/du`` of shape (m,), or None (then MLAC takes
        dr/du from a learned reward model, ``agent.reward_gradient``, or uses
        ``agent.gradient = "eq3"``).
      translation_mask: Bool per element of the flattened observation: True for a
        translational coordinate (a slide joint's position or velocity); None: none known
        (all False).  Only the defaults read it (``mlac.defaults.resolve``); agents do not,
        and it is not saved.
    """

    action_low: np.ndarray
    action_high: np.ndarray
    angle_mask: np.ndarray
    reward_input_gradient: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    translation_mask: np.ndarray | None = None

    def __post_init__(self) -> None:
        low = np.asarray(self.action_low, np.float64).reshape(-1)
        high = np.asarray(self.action_high, np.float64).reshape(-1)
        if low.shape != high.shape or low.size == 0:
            raise ValueError(f"action bounds must be two equal-length vectors, got {low}, {high}")
        if not (np.isfinite(low).all() and np.isfinite(high).all()):
            raise ValueError(
                f"the action spec must be bounded (finite minimum and maximum), got "
                f"[{low}, {high}]; agents saturate the action and RMAC uses its corners"
            )
        if np.any(low >= high):
            raise ValueError(f"action bounds must satisfy low < high, got [{low}, {high}]")
        object.__setattr__(self, "action_low", low)
        object.__setattr__(self, "action_high", high)
        object.__setattr__(self, "angle_mask", np.asarray(self.angle_mask, np.bool_).reshape(-1))
        slides = (
            np.zeros_like(self.angle_mask)
            if self.translation_mask is None
            else self.translation_mask
        )
        slides = np.asarray(slides, np.bool_).reshape(-1)
        if slides.shape != self.angle_mask.shape:
            raise ValueError(
                f"translation_mask must have one element per state element "
                f"({self.angle_mask.size}), got {slides.size}"
            )
        object.__setattr__(self, "translation_mask", slides)

    @property
    def state_dim(self) -> int:
        """n, the size of the flattened observation."""
        return int(self.angle_mask.size)

    @property
    def action_dim(self) -> int:
        """m, the number of inputs."""
        return int(self.action_low.size)

    @classmethod
    def from_model_info(cls, info) -> TaskInfo:
        """From any object with ``action_low``, ``action_high``, ``angle_mask`` and
        ``reward_input_gradient`` attributes, and optionally ``translation_mask`` (e.g.
        ``envs.ModelInfo``)."""
        return cls(
            info.action_low,
            info.action_high,
            info.angle_mask,
            info.reward_input_gradient,
            getattr(info, "translation_mask", None),
        )

    def to_json(self) -> str:
        """The bounds and angle mask as JSON (the reward gradient is not saved)."""
        return json.dumps(
            {
                "action_low": self.action_low.tolist(),
                "action_high": self.action_high.tolist(),
                "angle_mask": self.angle_mask.tolist(),
            }
        )

    @classmethod
    def from_json(cls, text: str, reward_input_gradient=None) -> TaskInfo:
        """Inverse of ``to_json``."""
        d = json.loads(text)
        return cls(d["action_low"], d["action_high"], d["angle_mask"], reward_input_gradient)


def flatten_observation(observation: Mapping[str, np.ndarray] | np.ndarray) -> np.ndarray:
    """An observation dictionary's entries, each raveled, concatenated in the dictionary's
    order as float64 (arrays pass through): the order ``envs.ModelInfo`` states."""
    if isinstance(observation, np.ndarray):
        return observation.astype(np.float64, copy=False).reshape(-1)
    x = np.concatenate(tuple(observation.values()), axis=None)
    return x if x.dtype == np.float64 else x.astype(np.float64)
